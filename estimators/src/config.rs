//! The `[navigation]` table: the measurements of the truth and the estimator between them and
//! the controller (docs/navigation.md).

use geokeep_model::error::{require_non_negative, require_positive, ConfigError, Validate};
use serde::{Deserialize, Serialize};

/// Which estimator runs (`navigation.estimator`), one variant per registered estimator (its
/// names, help lines and constructors are in [`crate::registry`]). `Default` is the paper's
/// exact knowledge.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum EstimatorKind {
    /// [`crate::perfect::Perfect`]
    #[default]
    Perfect,
    /// [`crate::raw::Raw`]
    Raw,
    /// [`crate::kalman::Kalman`]
    Kalman,
    /// [`crate::ekf::Ekf`]
    Ekf,
}

/// χ² with 3 degrees of freedom at 1 − 10⁻³: a gate that a consistent filter's fixes pass 999
/// times in 1000.
pub const CHI2_3DOF_999: f64 = 16.266;

/// χ² with 3 degrees of freedom at 0.95: the lowest gate accepted (a consistent filter's fixes
/// fail it 5 times in 100).
pub const CHI2_3DOF_95: f64 = 7.815;

/// The `[navigation]` table. `Default` is `perfect` with every sensor off: the controller and
/// the inner attitude loop know the truth exactly, as in the paper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NavigationConfig {
    /// What the controller is handed: `perfect` (the exact state; sensors ignored), `raw`
    /// (each measurement as it is, the rest exact) or `kalman` (the filter of
    /// [`crate::kalman`]).
    pub estimator: EstimatorKind,
    /// One-sigma noise of each position fix per Hill axis (radial, along-track, cross-track;
    /// m), white and independent between fixes.
    pub position_sigma_m: [f64; 3],
    /// Interval between position fixes (s): an integer multiple or an integer fraction of the
    /// control period. The first fix is at t = 0.
    pub position_period_s: f64,
    /// A constant error of every fix per Hill axis (m), unknown to the estimator.
    pub bias_m: [f64; 3],
    /// One-sigma noise of the star tracker about each body axis (p1, p2, p3; deg).
    pub attitude_sigma_deg: [f64; 3],
    /// Interval between the attitude filter's samples (star tracker and gyro, s).
    pub attitude_period_s: f64,
    /// Gyro angle random walk (deg/√h).
    pub gyro_noise_deg_per_sqrt_h: f64,
    /// One-sigma constant gyro bias per axis, drawn once per run (deg/h).
    pub gyro_bias_sigma_deg_per_h: f64,
    /// χ² threshold on a fix's normalised innovation above which the filter rejects it (3
    /// degrees of freedom; 0 accepts every fix, otherwise at least [`CHI2_3DOF_95`]).
    pub outlier_gate: f64,
    /// The MPC's station bounds are tightened by this many standard deviations of the
    /// estimator's steady-state position uncertainty (0: not tightened).
    pub bound_margin_sigma: f64,
    /// The controller plans from the linear model's prediction of the orbit (δr_h, δṙ_h) from
    /// the last period's planned-from state and command while the estimate lies within this
    /// many of its standard deviations of it on every orbit axis, and from the estimate once
    /// it leaves (0: always from the estimate). A plan that does not answer the estimate's
    /// hour-to-hour noise (docs/navigation.md). Not written to the resolved configuration
    /// when 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub plan_deadband_sigma: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Default for NavigationConfig {
    fn default() -> Self {
        Self {
            estimator: EstimatorKind::Perfect,
            position_sigma_m: [0.0; 3],
            position_period_s: 3600.0,
            bias_m: [0.0; 3],
            attitude_sigma_deg: [0.0; 3],
            attitude_period_s: 60.0,
            gyro_noise_deg_per_sqrt_h: 0.0,
            gyro_bias_sigma_deg_per_h: 0.0,
            outlier_gate: 0.0,
            bound_margin_sigma: 0.0,
            plan_deadband_sigma: 0.0,
        }
    }
}

impl NavigationConfig {
    /// `realistic`'s navigation: the `kalman` estimator on
    ///
    /// - hourly position fixes of 10 m radial, 30 m along-track and 10 m cross-track (GEO
    ///   orbit determination of a few to a few tens of metres, GNSS-based or multi-station
    ///   ranging; along-track is the weakest axis of ranging; **assumption** for the split);
    /// - a star tracker of 0.001° (3.6″) about p1 and p2 and 0.003° about p3 (a modern
    ///   tracker's few arcseconds cross-boresight and several times that about the boresight,
    ///   looking along ±p3; **assumption**), sampled with the gyro once a minute;
    /// - a fibre-optic gyro of the class flown on GEO platforms: angle random walk
    ///   0.003°/√h and a constant bias of 0.03°/h (1σ) (**assumption**, within the data-sheet
    ///   ranges of navigation-grade FOG units such as Airbus Astrix 120 or Northrop Grumman's
    ///   SIRU: ARW 0.0005–0.005°/√h, bias stability 0.005–0.05°/h);
    /// - the χ² gate at [`CHI2_3DOF_999`].
    pub fn realistic() -> Self {
        Self {
            estimator: EstimatorKind::Kalman,
            position_sigma_m: [10.0, 30.0, 10.0],
            position_period_s: 3600.0,
            attitude_sigma_deg: [0.001, 0.001, 0.003],
            gyro_noise_deg_per_sqrt_h: 0.003,
            gyro_bias_sigma_deg_per_h: 0.03,
            outlier_gate: CHI2_3DOF_999,
            ..Self::default()
        }
    }

    /// Whether the controller sees anything but the exact state.
    pub fn is_on(&self) -> bool {
        self.estimator != EstimatorKind::Perfect
    }

    /// Whether the inner attitude loop runs on the attitude filter (any attitude sensor error
    /// configured, and an estimator other than `perfect`).
    pub fn filters_attitude(&self) -> bool {
        self.is_on()
            && (self.attitude_sigma_deg.iter().any(|&s| s > 0.0)
                || self.gyro_noise_deg_per_sqrt_h > 0.0
                || self.gyro_bias_sigma_deg_per_h > 0.0)
    }

    /// Checks that the fix period fits the control period `dt_s` (an integer multiple or an
    /// integer fraction of it, to 10⁻⁹ relative): the number of fixes per period, or of
    /// periods per fix, as `(fixes_per_period, periods_per_fix)`.
    pub fn fix_cadence(&self, prefix: &str, dt_s: f64) -> Result<(usize, usize), ConfigError> {
        let p = self.position_period_s;
        let whole = |r: f64| (r - r.round()).abs() <= 1e-9 * r.max(1.0) && r.round() >= 1.0;
        if whole(dt_s / p) {
            Ok(((dt_s / p).round() as usize, 1))
        } else if whole(p / dt_s) {
            Ok((1, (p / dt_s).round() as usize))
        } else {
            Err(ConfigError::invalid(
                format!("{prefix}.position_period_s"),
                p,
                format!(
                    "must be an integer multiple or an integer fraction of controller.dt_s \
                     = {dt_s} s"
                ),
            ))
        }
    }
}

impl Validate for NavigationConfig {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let f = |name: &str| format!("{prefix}.{name}");
        for (i, v) in self.position_sigma_m.iter().enumerate() {
            require_non_negative(&f(&format!("position_sigma_m[{i}]")), *v)?;
        }
        for (i, v) in self.bias_m.iter().enumerate() {
            geokeep_model::error::require_finite(&f(&format!("bias_m[{i}]")), &[*v])?;
        }
        require_positive(&f("position_period_s"), self.position_period_s)?;
        if self.position_period_s < 1.0 {
            return Err(ConfigError::invalid(
                f("position_period_s"),
                self.position_period_s,
                "must be ≥ 1 s",
            ));
        }
        for (i, v) in self.attitude_sigma_deg.iter().enumerate() {
            let field = f(&format!("attitude_sigma_deg[{i}]"));
            require_non_negative(&field, *v)?;
            if *v > 1.0 {
                return Err(ConfigError::invalid(
                    field,
                    v,
                    "must be ≤ 1° (a star tracker)",
                ));
            }
        }
        require_positive(&f("attitude_period_s"), self.attitude_period_s)?;
        if !(0.1..=600.0).contains(&self.attitude_period_s) {
            return Err(ConfigError::invalid(
                f("attitude_period_s"),
                self.attitude_period_s,
                "must be between 0.1 s and 600 s",
            ));
        }
        require_non_negative(
            &f("gyro_noise_deg_per_sqrt_h"),
            self.gyro_noise_deg_per_sqrt_h,
        )?;
        require_non_negative(
            &f("gyro_bias_sigma_deg_per_h"),
            self.gyro_bias_sigma_deg_per_h,
        )?;
        for (name, v, max) in [
            (
                "gyro_noise_deg_per_sqrt_h",
                self.gyro_noise_deg_per_sqrt_h,
                1.0,
            ),
            (
                "gyro_bias_sigma_deg_per_h",
                self.gyro_bias_sigma_deg_per_h,
                10.0,
            ),
        ] {
            if v > max {
                return Err(ConfigError::invalid(
                    f(name),
                    v,
                    format!("must be ≤ {max} (a spacecraft gyro)"),
                ));
            }
        }
        require_non_negative(&f("outlier_gate"), self.outlier_gate)?;
        if self.outlier_gate > 0.0 && self.outlier_gate < CHI2_3DOF_95 {
            return Err(ConfigError::invalid(
                f("outlier_gate"),
                self.outlier_gate,
                format!(
                    "must be 0 (off) or ≥ {CHI2_3DOF_95} (a χ² threshold with 3 degrees of \
                     freedom: a lower one rejects more than 5 % of a consistent filter's \
                     fixes; {CHI2_3DOF_999} rejects 0.1 %)"
                ),
            ));
        }
        require_non_negative(&f("bound_margin_sigma"), self.bound_margin_sigma)?;
        if self.bound_margin_sigma > 10.0 {
            return Err(ConfigError::invalid(
                f("bound_margin_sigma"),
                self.bound_margin_sigma,
                "must be ≤ 10",
            ));
        }
        require_non_negative(&f("plan_deadband_sigma"), self.plan_deadband_sigma)?;
        if self.plan_deadband_sigma > 10.0 {
            return Err(ConfigError::invalid(
                f("plan_deadband_sigma"),
                self.plan_deadband_sigma,
                "must be ≤ 10",
            ));
        }
        let filter = matches!(self.estimator, EstimatorKind::Kalman | EstimatorKind::Ekf);
        if let Some(i) = self.position_sigma_m.iter().position(|&s| s == 0.0) {
            if filter {
                return Err(ConfigError::invalid(
                    f(&format!("position_sigma_m[{i}]")),
                    0,
                    format!(
                        "must be > 0 with estimator = \"{}\" (a filter needs the noise of \
                         its measurements; estimator = \"perfect\" is exact knowledge)",
                        self.estimator
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_values_name_the_field_and_the_value() {
        NavigationConfig::default().validate("navigation").unwrap();
        NavigationConfig::realistic()
            .validate("navigation")
            .unwrap();
        type Case = (fn(&mut NavigationConfig), &'static str, &'static str);
        let cases: [Case; 11] = [
            (
                |c| c.position_sigma_m[1] = -3.0,
                "position_sigma_m[1]",
                "-3",
            ),
            (|c| c.position_period_s = 0.0, "position_period_s", "0"),
            (|c| c.bias_m[2] = f64::NAN, "bias_m[2]", "NaN"),
            (
                |c| c.attitude_sigma_deg[0] = 2.0,
                "attitude_sigma_deg[0]",
                "2",
            ),
            (|c| c.attitude_period_s = 1e4, "attitude_period_s", "10000"),
            (
                |c| c.gyro_noise_deg_per_sqrt_h = -1.0,
                "gyro_noise_deg_per_sqrt_h",
                "-1",
            ),
            (|c| c.outlier_gate = 3.0, "outlier_gate", "3"),
            (|c| c.bound_margin_sigma = 20.0, "bound_margin_sigma", "20"),
            (
                |c| c.plan_deadband_sigma = -1.0,
                "plan_deadband_sigma",
                "-1",
            ),
            (
                |c| c.plan_deadband_sigma = 11.0,
                "plan_deadband_sigma",
                "11",
            ),
            (
                |c| {
                    c.estimator = EstimatorKind::Kalman;
                    c.position_sigma_m = [10.0, 0.0, 10.0];
                },
                "position_sigma_m[1]",
                "0",
            ),
        ];
        for (set, field, value) in cases {
            let mut c = NavigationConfig::default();
            set(&mut c);
            let e = c.validate("navigation").unwrap_err().to_string();
            assert!(
                e.contains(&format!("navigation.{field}")) && e.contains(value),
                "{e}"
            );
        }
    }

    #[test]
    fn the_fix_cadence_is_a_multiple_or_a_fraction_of_the_period() {
        let c = |p| NavigationConfig {
            position_period_s: p,
            ..NavigationConfig::default()
        };
        assert_eq!(c(3600.0).fix_cadence("n", 3600.0).unwrap(), (1, 1));
        assert_eq!(c(300.0).fix_cadence("n", 3600.0).unwrap(), (12, 1));
        assert_eq!(c(7200.0).fix_cadence("n", 3600.0).unwrap(), (1, 2));
        let e = c(1000.0).fix_cadence("navigation", 3600.0).unwrap_err();
        assert!(e
            .to_string()
            .contains("navigation.position_period_s = 1000"));
    }
}

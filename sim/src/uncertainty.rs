//! Uncertainty for Monte Carlo runs: the `[uncertainty]` table. The truth receives imperfect
//! thrusters and a mis-modelled SRP (the measurements of the state are the `[navigation]`
//! table's); the metrics stay on the exact truth. Everything is off by default (every σ zero), and a
//! configuration with every σ zero runs bit-identically to one without the table.
//!
//! What one `seed` draws (standard normals z from SplitMix64 through Box–Muller,
//! [`SplitMix64::normal`]: the project needs nothing more than independent Gaussian draws, and
//! a sixty-line generator that is the same on every platform keeps runs reproducible without
//! a new dependency):
//!
//! - once per run, per thruster `i`: a relative thrust bias `b_i = σ_b z`, a gimbal angle bias
//!   `g_i = σ_g z` and a misalignment, a fixed rotation of the thruster's force by
//!   `σ_m (z₁ e₁ + z₂ e₂)` about the two axes `e₁, e₂` normal to its nominal thrust direction;
//!   and once per run the SRP coefficient error `ε = σ_srp z`: the truth's SRP force (and with
//!   it its SRP torque) is `(1 + ε)` times the model's, the controller's forecast keeps the
//!   model;
//! - per control period, per thruster (whether or not it fires): a relative thrust noise
//!   `n_{i,k} = σ_n z` and a gimbal angle noise `σ_gn z`; every pulse of thruster `i` in period
//!   `k` delivers `f (1 + b_i + n_{i,k})` (never below 0) at `γ + g_i + γ_{n,i,k}`;
//! - the measurements of the navigation sensors (`[navigation]`, docs/navigation.md), from
//!   [`sensor_streams`].
//!
//! The draws come from streams derived from the seed, one per kind, so that switching one
//! kind of error on or off leaves the draws of the others unchanged. The inner attitude loop knows the
//! commanded firings only: its thrust-torque feed-forward uses the nominal thrust, angle and
//! geometry ([`TruthModel::propagate_with_known`]).

use geokeep_model::error::{require_non_negative, ConfigError};
use geokeep_model::firing::FiringSchedule;
use geokeep_model::rng::SplitMix64;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::TruthModel;
use nalgebra::{Matrix3, Rotation3, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The `[uncertainty]` table (`Default`: none). Every σ is a one-sigma value of a zero-mean
/// normal draw; relative values are fractions (0.02 = 2 %).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintyConfig {
    /// Seed of every draw: the same seed gives the same run.
    pub seed: u64,
    /// Relative thrust magnitude bias of each thruster, drawn once (σ, fraction).
    pub thrust_bias_sigma: f64,
    /// Relative thrust magnitude noise of each thruster, drawn per control period (σ,
    /// fraction).
    pub thrust_noise_sigma: f64,
    /// Thrust direction misalignment of each thruster about each of the two axes normal to
    /// its nominal thrust direction, drawn once (σ, deg).
    pub misalignment_sigma_deg: f64,
    /// Gimbal angle bias of each thruster, drawn once (σ, deg).
    pub gimbal_bias_sigma_deg: f64,
    /// Gimbal angle noise of each thruster, drawn per control period (σ, deg).
    pub gimbal_noise_sigma_deg: f64,
    /// Replaced by `navigation.position_sigma_m` (rejected with a message naming it).
    #[serde(skip_serializing)]
    pub position_noise_sigma_m: Option<serde::de::IgnoredAny>,
    /// Replaced by `navigation.attitude_sigma_deg` (rejected with a message naming it).
    #[serde(skip_serializing)]
    pub attitude_noise_sigma_deg: Option<serde::de::IgnoredAny>,
    /// Relative error of the SRP coefficient in the truth against the model, drawn once (σ,
    /// fraction).
    pub srp_coefficient_sigma: f64,
    /// A known calibration offset of each thruster's thrust magnitude (fraction, added to its
    /// drawn bias): what a fleet's satellite differs by (`fleet.satellite.thrust_offset`).
    /// Not written when zero.
    #[serde(skip_serializing_if = "is_zero4")]
    pub thrust_offset: [f64; N_THRUSTERS],
    /// A known calibration offset of each thruster's gimbal angle (deg, added to its drawn
    /// bias). Not written when zero.
    #[serde(skip_serializing_if = "is_zero4")]
    pub gimbal_offset_deg: [f64; N_THRUSTERS],
}

fn is_zero4(v: &[f64; N_THRUSTERS]) -> bool {
    v.iter().all(|x| *x == 0.0)
}

impl UncertaintyConfig {
    /// `realistic`'s values. None of them is a measured figure of a particular spacecraft;
    /// each is a representative magnitude with where it comes from:
    ///
    /// - thrust bias 2 %, per-period noise 1 %: electric thrusters are calibrated on ground
    ///   to a few percent and drift with power, propellant flow and wear over life
    ///   (**assumption** in that range; flight thrust of Hall and gridded ion thrusters is
    ///   usually quoted within ±3–5 % of nominal);
    /// - misalignment 0.25° per axis: thrust-vector offsets of Hall thrusters are a few
    ///   tenths of a degree after alignment (**assumption** in the 0.1–0.5° range of the
    ///   literature on thrust-vector misalignment);
    /// - gimbal bias 0.05°, noise 0.02°: a stepper-driven thruster pointing mechanism's
    ///   pointing accuracy (**assumption**, about one motor step of such mechanisms);
    /// - SRP coefficient 5 %: the uncertainty of an a-priori reflectivity model against the
    ///   coefficient an orbit-determination fit estimates (**assumption**).
    ///
    /// Caverly, Di Cairano and Weiss (IEEE TCST 2021) assess their MPC in the same spirit
    /// against model uncertainty and measurement noise; the numbers here are not theirs.
    pub fn realistic() -> Self {
        Self {
            seed: 1,
            thrust_bias_sigma: 0.02,
            thrust_noise_sigma: 0.01,
            misalignment_sigma_deg: 0.25,
            gimbal_bias_sigma_deg: 0.05,
            gimbal_noise_sigma_deg: 0.02,
            position_noise_sigma_m: None,
            attitude_noise_sigma_deg: None,
            srp_coefficient_sigma: 0.05,
            thrust_offset: [0.0; N_THRUSTERS],
            gimbal_offset_deg: [0.0; N_THRUSTERS],
        }
    }

    /// Checks every field (finite, ≥ 0; relative σ ≤ 1, angles ≤ 10°); `prefix` is the
    /// table's TOML path (`"uncertainty"`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        if self.seed > i64::MAX as u64 {
            return Err(ConfigError::invalid(
                format!("{prefix}.seed"),
                self.seed,
                "must fit a TOML integer (≤ 2⁶³ − 1)",
            ));
        }
        let relative = [
            ("thrust_bias_sigma", self.thrust_bias_sigma),
            ("thrust_noise_sigma", self.thrust_noise_sigma),
            ("srp_coefficient_sigma", self.srp_coefficient_sigma),
        ];
        for (name, v) in relative {
            let field = format!("{prefix}.{name}");
            require_non_negative(&field, v)?;
            if v > 1.0 {
                return Err(ConfigError::invalid(field, v, "must be ≤ 1 (a fraction)"));
            }
        }
        let angles = vec![
            (
                "misalignment_sigma_deg".to_string(),
                self.misalignment_sigma_deg,
            ),
            (
                "gimbal_bias_sigma_deg".to_string(),
                self.gimbal_bias_sigma_deg,
            ),
            (
                "gimbal_noise_sigma_deg".to_string(),
                self.gimbal_noise_sigma_deg,
            ),
        ];
        for (i, (t, g)) in self
            .thrust_offset
            .iter()
            .zip(&self.gimbal_offset_deg)
            .enumerate()
        {
            if !t.is_finite() || t.abs() > 0.5 {
                return Err(ConfigError::invalid(
                    format!("{prefix}.thrust_offset[{i}]"),
                    t,
                    "must be within ±0.5 (a fraction)",
                ));
            }
            if !g.is_finite() || g.abs() > 10.0 {
                return Err(ConfigError::invalid(
                    format!("{prefix}.gimbal_offset_deg[{i}]"),
                    g,
                    "must be within ±10°",
                ));
            }
        }
        for (name, v) in angles {
            let field = format!("{prefix}.{name}");
            require_non_negative(&field, v)?;
            if v > 10.0 {
                return Err(ConfigError::invalid(field, v, "must be ≤ 10°"));
            }
        }
        let replaced = [
            (
                self.position_noise_sigma_m.is_some(),
                "position_noise_sigma_m",
                "navigation.position_sigma_m",
            ),
            (
                self.attitude_noise_sigma_deg.is_some(),
                "attitude_noise_sigma_deg",
                "navigation.attitude_sigma_deg",
            ),
        ];
        if let Some((_, name, replacement)) = replaced.iter().find(|r| r.0) {
            return Err(ConfigError::invalid(
                format!("{prefix}.{name}"),
                "(set)",
                format!(
                    "replaced by {replacement} in the [navigation] table (with \
                     navigation.estimator = \"raw\" for a controller handed each measurement \
                     as it is, or \"kalman\" for the filter; docs/navigation.md)"
                ),
            ));
        }
        Ok(())
    }

    /// Whether the thrusters deliver anything but the commanded firings (magnitude or angle).
    pub fn perturbs_firings(&self) -> bool {
        self.thrust_bias_sigma > 0.0
            || self.thrust_noise_sigma > 0.0
            || !is_zero4(&self.thrust_offset)
            || !is_zero4(&self.gimbal_offset_deg)
            || self.gimbal_bias_sigma_deg > 0.0
            || self.gimbal_noise_sigma_deg > 0.0
    }

    /// Whether the truth differs from the controller's model (SRP or misalignment).
    pub fn perturbs_plant(&self) -> bool {
        self.srp_coefficient_sigma > 0.0 || self.misalignment_sigma_deg > 0.0
    }

    /// Whether any uncertainty is on.
    pub fn is_on(&self) -> bool {
        self.perturbs_firings() || self.perturbs_plant()
    }
}

/// Stream tags: one independent SplitMix64 stream per kind of draw.
const STREAM_CONSTANTS: u64 = 0x6A09_E667_F3BC_C908;
const STREAM_THRUST: u64 = 0xBB67_AE85_84CA_A73B;
const STREAM_GIMBAL: u64 = 0x3C6E_F372_FE94_F82B;
const STREAM_MEASUREMENT: u64 = 0xA54F_F53A_5F1D_36F1;
const STREAM_ATTITUDE_SENSORS: u64 = 0x510E_527F_ADE6_82D1;
const STREAM_TRACKING: u64 = 0x9B05_688C_2B3E_6C1F;

/// The seed of the ground's tracking measurements (range noise and biases, antenna angles) for
/// `seed` (`[uncertainty] seed`), independent of every other draw.
pub fn tracking_seed(seed: u64) -> u64 {
    stream(seed, STREAM_TRACKING).next_u64()
}

/// The draws of the navigation sensors for `seed` (`[uncertainty] seed`): the position
/// fixes' stream and the attitude sensors' (star tracker and gyro) stream, independent of
/// each other and of the thruster and SRP draws.
pub fn sensor_streams(seed: u64) -> (SplitMix64, SplitMix64) {
    (
        stream(seed, STREAM_MEASUREMENT),
        stream(seed, STREAM_ATTITUDE_SENSORS),
    )
}

/// The stream of kind `tag` for `seed`: the seed and the tag hashed through one SplitMix64
/// output, so that neighbouring seeds start far apart.
fn stream(seed: u64, tag: u64) -> SplitMix64 {
    SplitMix64::new(SplitMix64::new(seed ^ tag).next_u64())
}

/// The draws made once per run from the seed.
#[derive(Debug, Clone, PartialEq)]
pub struct RunDraws {
    /// Relative thrust bias of each thruster.
    pub thrust_bias: [f64; N_THRUSTERS],
    /// Gimbal angle bias of each thruster (rad).
    pub gimbal_bias: [f64; N_THRUSTERS],
    /// Misalignment rotation vector of each thruster (rad, body frame).
    pub misalignment: [Vector3<f64>; N_THRUSTERS],
    /// SRP coefficient error ε (the truth's SRP is `1 + ε` times the model's).
    pub srp_error: f64,
}

impl RunDraws {
    /// The draws of `cfg.seed` for the thrusters of `geometry`. Every normal is drawn whatever
    /// its σ, so that a σ set to zero leaves the other draws as they were.
    pub fn new(cfg: &UncertaintyConfig, geometry: &Geometry) -> Self {
        let mut rng = stream(cfg.seed, STREAM_CONSTANTS);
        let mis = cfg.misalignment_sigma_deg.to_radians();
        let gim = cfg.gimbal_bias_sigma_deg.to_radians();
        let mut d = Self {
            thrust_bias: [0.0; N_THRUSTERS],
            gimbal_bias: [0.0; N_THRUSTERS],
            misalignment: [Vector3::zeros(); N_THRUSTERS],
            srp_error: 0.0,
        };
        for i in 0..N_THRUSTERS {
            d.thrust_bias[i] = cfg.thrust_bias_sigma * rng.normal() + cfg.thrust_offset[i];
            d.gimbal_bias[i] = gim * rng.normal() + cfg.gimbal_offset_deg[i].to_radians();
            let dir = geometry
                .force(i, 1.0, geometry.gamma_nominal[i])
                .normalize();
            let (e1, e2) = normal_axes(&dir);
            let (z1, z2) = (rng.normal(), rng.normal());
            d.misalignment[i] = (e1 * z1 + e2 * z2) * mis;
        }
        d.srp_error = cfg.srp_coefficient_sigma * rng.normal();
        d
    }

    /// The misalignment rotations (`R_i = exp(φ_i^×)`, rotating thruster `i`'s force).
    pub fn misalignment_rotations(&self) -> [Matrix3<f64>; N_THRUSTERS] {
        self.misalignment
            .map(|phi| Rotation3::from_scaled_axis(phi).into_inner())
    }
}

/// Two unit vectors normal to the unit vector `d` and to each other.
fn normal_axes(d: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if d.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let e1 = d.cross(&helper).normalize();
    (e1, d.cross(&e1))
}

/// The truth a run integrates: `model` itself when the uncertainty leaves it alone, otherwise
/// a copy with the SRP force scaled by `1 + ε` and the thrusters misaligned.
pub fn plant(model: &Arc<TruthModel>, cfg: &UncertaintyConfig) -> Arc<TruthModel> {
    if !cfg.perturbs_plant() {
        return Arc::clone(model);
    }
    let draws = RunDraws::new(cfg, &model.geometry);
    let mut truth = TruthModel::clone(model);
    if cfg.srp_coefficient_sigma > 0.0 {
        truth.perturbations.srp.force_at_1au *= (1.0 + draws.srp_error).max(0.0);
    }
    if cfg.misalignment_sigma_deg > 0.0 {
        truth.thruster_misalignment = Some(draws.misalignment_rotations());
    }
    Arc::new(truth)
}

/// The per-period draws of a run: what the thrusters deliver and what the controller sees.
#[derive(Debug, Clone)]
pub struct Uncertainty {
    cfg: UncertaintyConfig,
    draws: RunDraws,
    thrust: SplitMix64,
    gimbal: SplitMix64,
}

impl Uncertainty {
    /// The draws of `cfg` for a spacecraft of `geometry` (the model's, nominal).
    pub fn new(cfg: &UncertaintyConfig, geometry: &Geometry) -> Self {
        Self {
            cfg: cfg.clone(),
            draws: RunDraws::new(cfg, geometry),
            thrust: stream(cfg.seed, STREAM_THRUST),
            gimbal: stream(cfg.seed, STREAM_GIMBAL),
        }
    }

    /// The once-per-run draws.
    pub fn draws(&self) -> &RunDraws {
        &self.draws
    }

    /// The firings the thrusters deliver for the commanded `schedule` of one control period
    /// (call once per period, in order): `None` when they deliver it exactly.
    pub fn deliver(&mut self, schedule: &FiringSchedule) -> Option<FiringSchedule> {
        if !self.cfg.perturbs_firings() {
            return None;
        }
        let noise: [f64; N_THRUSTERS] =
            std::array::from_fn(|_| self.cfg.thrust_noise_sigma * self.thrust.normal());
        let sg = self.cfg.gimbal_noise_sigma_deg.to_radians();
        let angle: [f64; N_THRUSTERS] = std::array::from_fn(|_| sg * self.gimbal.normal());
        let mut out = schedule.clone();
        for f in &mut out.firings {
            let i = f.thruster;
            f.thrust *= (1.0 + self.draws.thrust_bias[i] + noise[i]).max(0.0);
            f.gamma += self.draws.gimbal_bias[i] + angle[i];
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geokeep_model::spacecraft::SpacecraftConfig;

    #[test]
    fn validation_names_the_field_and_the_value() {
        UncertaintyConfig::default()
            .validate("uncertainty")
            .unwrap();
        UncertaintyConfig::realistic()
            .validate("uncertainty")
            .unwrap();
        type Case = (fn(&mut UncertaintyConfig), &'static str, &'static str);
        let cases: [Case; 6] = [
            (|c| c.thrust_bias_sigma = -0.1, "thrust_bias_sigma", "-0.1"),
            (|c| c.thrust_noise_sigma = 1.5, "thrust_noise_sigma", "1.5"),
            (
                |c| c.misalignment_sigma_deg = f64::NAN,
                "misalignment_sigma_deg",
                "NaN",
            ),
            (
                |c| c.gimbal_noise_sigma_deg = 20.0,
                "gimbal_noise_sigma_deg",
                "20",
            ),
            (
                |c| c.position_noise_sigma_m = Some(serde::de::IgnoredAny),
                "position_noise_sigma_m",
                "navigation.position_sigma_m",
            ),
            (
                |c| c.attitude_noise_sigma_deg = Some(serde::de::IgnoredAny),
                "attitude_noise_sigma_deg",
                "navigation.attitude_sigma_deg",
            ),
        ];
        for (set, field, value) in cases {
            let mut c = UncertaintyConfig::default();
            set(&mut c);
            let e = c.validate("uncertainty").unwrap_err().to_string();
            assert!(
                e.contains(&format!("uncertainty.{field}")) && e.contains(value),
                "{e}"
            );
        }
    }

    #[test]
    fn the_draws_follow_the_seed_and_only_it() {
        let g = Geometry::new(&SpacecraftConfig::default());
        let c = UncertaintyConfig::realistic();
        assert_eq!(RunDraws::new(&c, &g), RunDraws::new(&c, &g));
        let other = UncertaintyConfig {
            seed: 2,
            ..c.clone()
        };
        assert_ne!(RunDraws::new(&c, &g), RunDraws::new(&other, &g));
        // Switching the thrust bias off leaves the other draws unchanged.
        let no_bias = UncertaintyConfig {
            thrust_bias_sigma: 0.0,
            ..c.clone()
        };
        let (a, b) = (RunDraws::new(&c, &g), RunDraws::new(&no_bias, &g));
        assert_eq!(b.thrust_bias, [0.0; N_THRUSTERS]);
        assert_eq!(a.gimbal_bias, b.gimbal_bias);
        assert_eq!(a.misalignment, b.misalignment);
        assert_eq!(a.srp_error, b.srp_error);
        // The misalignment is normal to each thruster's nominal direction.
        for i in 0..N_THRUSTERS {
            let dir = g.force(i, 1.0, g.gamma_nominal[i]).normalize();
            assert!(a.misalignment[i].norm() > 0.0);
            assert!(a.misalignment[i].dot(&dir).abs() < 1e-15);
        }
    }

    #[test]
    fn the_draws_have_the_configured_spread() {
        // 4000 thruster biases over 1000 seeds: the sample σ within 5 % of the configured one.
        let g = Geometry::new(&SpacecraftConfig::default());
        let mut sum2 = 0.0;
        let mut n = 0.0;
        for seed in 0..1000 {
            let c = UncertaintyConfig {
                seed,
                thrust_bias_sigma: 0.02,
                ..Default::default()
            };
            for b in RunDraws::new(&c, &g).thrust_bias {
                sum2 += b * b;
                n += 1.0;
            }
        }
        let sigma = (sum2 / n).sqrt();
        assert!((sigma / 0.02 - 1.0).abs() < 0.05, "{sigma}");
    }
}

//! The configuration of a geokeep scenario: TOML, `deny_unknown_fields`, `Default` = the paper,
//! one [`Config::validate`] step that turns raw input into checked parameters.
//!
//! A user file is read on top of a built-in scenario: `[scenario] name = "realistic"` selects
//! the base (default `paper`), and every other key overrides the base value.

use crate::fleet::{FleetConfig, TargetConfig};
use geokeep_controllers::mpc::StateBounds;
pub use geokeep_controllers::registry::{BoundsMode, ControllerConfig, ControllerKind};
use geokeep_estimators::NavigationConfig;
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::error::{require_finite, Checked, ConfigError, FileError, Validate};
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::operations::{EclipseRule, OperationsConfig};
use geokeep_model::spacecraft::SpacecraftConfig;
use geokeep_model::time::parse_utc;
use geokeep_model::truth::{InitialStateConfig, IntegratorConfig};
use geokeep_quantizers::QuantizerConfig;
use geokeep_sim::faults::FaultConfig;
pub use geokeep_sim::ground::{GroundConfig, Planning};
use geokeep_sim::uncertainty::UncertaintyConfig;
pub use geokeep_sim::windows::WindowConfig;
use hifitime::Epoch;
use serde::{Deserialize, Serialize};
use std::path::Path;
use thiserror::Error;

/// Names of the built-in scenarios.
pub const SCENARIOS: [&str; 6] = [
    "paper",
    "realistic",
    "efficient",
    "operations",
    "ground-weekly",
    "colocation",
];

/// The linear fuel term `r₁` of the `efficient` scenario (per N of input,
/// `controller.weights.fuel_linear`): the largest value of `grids/fuel-pointing.toml` whose
/// cells keep both windows on the truth with the thrust-torque feed-forward.
pub const EFFICIENT_FUEL_LINEAR: f64 = 3000.0;

/// The QP MPC horizon N of the `efficient` scenario (steps of Δt = 1 h): the shortest of
/// `grids/efficient-horizon.toml` with which PWM's out-of-plane Δv is within 1.10 × the ideal
/// (1.090 against 1.133 at the paper's N = 15), both windows kept on the truth.
pub const EFFICIENT_HORIZON: usize = 20;

/// The price of an ignition in the `operations` scenario (`operations.ignition_cost`, in the
/// units of the MILP MPC's cost): of 0, 5, 50 and 500, the one with the fewest ignitions at
/// 2017 (1.2–1.3 a day per thruster), both windows kept on the truth.
pub const OPERATIONS_IGNITION_COST: f64 = 500.0;

/// Scenario identity, epoch and station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// Name of the built-in base scenario (`paper`, `realistic` or `efficient`).
    pub name: String,
    /// Epoch in UTC, ISO 8601 (e.g. `2017-01-01T00:00:00Z`). **Assumption** for `paper`: the
    /// paper gives none.
    pub epoch_utc: String,
    /// East longitude of the station (deg).
    pub station_longitude_deg: f64,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        Self {
            name: "paper".into(),
            epoch_utc: "2017-01-01T00:00:00Z".into(),
            station_longitude_deg: 0.0,
        }
    }
}

/// The whole configuration. `Default` is the paper's scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Scenario identity, epoch, station.
    pub scenario: ScenarioConfig,
    /// The spacecraft and its thrusters.
    pub spacecraft: SpacecraftConfig,
    /// Perturbations included in the truth.
    pub perturbations: PerturbationConfig,
    /// Inner-loop attitude controller and observer.
    pub attitude_loop: AttitudeLoopConfig,
    /// Truth integration.
    pub integrator: IntegratorConfig,
    /// Initial deviation from the nominal state.
    pub initial: InitialStateConfig,
    /// Station-keeping and attitude windows.
    pub windows: WindowConfig,
    /// The outer-loop controller.
    pub controller: ControllerConfig,
    /// The thrust quantizer.
    pub quantizer: QuantizerConfig,
    /// Injected faults, a testing aid (off by default; [`geokeep_sim::faults`]).
    pub faults: FaultConfig,
    /// Thruster, measurement and SRP uncertainty for Monte Carlo runs (off by default;
    /// [`geokeep_sim::uncertainty`]).
    pub uncertainty: UncertaintyConfig,
    /// The thrusters' operating rules: eclipses, dwell times, ignitions, outages (none by
    /// default: the idealised thruster; [`geokeep_model::operations`]).
    pub operations: OperationsConfig,
    /// The measurements of the truth and the estimator between them and the controller
    /// (`perfect` by default: the exact state; [`geokeep_estimators`]).
    pub navigation: NavigationConfig,
    /// Ground in the loop: who plans, the uploads, the tracking and the orbit determination
    /// (absent by default: the satellite plans on board; [`geokeep_sim::ground`]). Absent, it
    /// is not written to the resolved configuration either, so a run without it is as before.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground: Option<GroundConfig>,
    /// The relative orbit the satellite keeps in its slot (absent by default: the slot's
    /// centre; [`crate::fleet::TargetConfig`]). Absent, it is not written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target: Option<TargetConfig>,
    /// Co-location: the satellites that share the slot (absent by default: one satellite;
    /// [`crate::fleet`]). Absent, it is not written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fleet: Option<FleetConfig>,
}

/// Why a configuration could not be loaded.
#[derive(Debug, Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read {0}")]
    File(#[from] FileError),
    /// Malformed TOML, a wrong type or an unknown key.
    #[error("{path}: {message}")]
    Parse {
        /// The path (or `<string>`).
        path: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// Unknown built-in scenario.
    #[error(
        "scenario.name = \"{}\": unknown scenario (built-in: {})",
        .0,
        SCENARIOS.join(", ")
    )]
    UnknownScenario(String),
    /// A value failed validation.
    #[error(transparent)]
    Invalid(#[from] ConfigError),
}

impl Config {
    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Result<Self, LoadError> {
        match name {
            "paper" => Ok(Self::default()),
            "realistic" => {
                let mut c = Self::default();
                c.scenario.name = "realistic".into();
                c.scenario.epoch_utc = "2027-01-01T00:00:00Z".into();
                // Astra's 19.2° E slot: between the J2,2 equilibria, so triaxiality drift is felt.
                c.scenario.station_longitude_deg = 19.2;
                c.perturbations.j22 = true;
                // J2, J2,2, the station and the windows in the true equator of date and the
                // true-of-date Earth-fixed frame (IAU 1976/1980, GAST), as station boxes are kept.
                c.perturbations.earth_of_date = true;
                // A GEO-class wheel's torque (Honeywell HR16 data sheet, high-torque option).
                c.spacecraft.wheel_max_torque_nm = Some(0.2);
                // The wheels take the known torque of each firing as it arrives, as attitude
                // control systems do with known disturbance torques.
                c.attitude_loop.thrust_torque_feedforward = true;
                // The forecast carries the SRP torque, and the inter-sample margin the thrust.
                c.controller.forecast_torque = true;
                c.controller.bounds = BoundsMode::IntersampleThrust;
                // Imperfect thrusters and SRP model, representative values (their sources in
                // `UncertaintyConfig::realistic`); `uncertainty.seed` picks one draw.
                c.uncertainty = UncertaintyConfig::realistic();
                // Navigation in the loop: hourly position fixes, a star tracker and a gyro,
                // and the Kalman filter between them and the MPC (docs/navigation.md).
                c.navigation = NavigationConfig::realistic();
                Ok(c)
            }
            "efficient" => {
                // The paper's spacecraft, perturbations and epoch with the controller options
                // that bring the out-of-plane Δv near its physical minimum with both windows
                // kept on the truth (docs/results/efficient.md; grids/fuel-pointing.toml).
                let mut c = Self::default();
                c.scenario.name = "efficient".into();
                c.controller.weights.fuel_linear = EFFICIENT_FUEL_LINEAR;
                c.controller.qp_mpc.horizon = EFFICIENT_HORIZON;
                // The paper's wheels (no torque limit): with `realistic`'s 0.2 N m the
                // feed-forward saturates during PWM pulses and the attitude leaves its window
                // 0.1 % of the time (docs/results/efficient.md).
                c.attitude_loop.thrust_torque_feedforward = true;
                Ok(c)
            }
            "operations" => {
                // `efficient` (its spacecraft, weights and horizon) flown as an all-electric
                // GEO satellite is: no thrust in eclipse, and thrusters rated for an
                // ignition budget (docs/results/operations.md).
                let mut c = Self::builtin("efficient")?;
                c.scenario.name = "operations".into();
                // Beyond 20 % penumbra the arrays cannot power the thrusters (nyx's
                // electric-propulsion guidance stops there in the same way).
                c.operations.eclipse = EclipseRule::Forbidden;
                // The XIPS-25 life test: 14 134 cycles in 16 250 h; a 15-year GEO mission.
                c.operations.rated_ignitions = 14_000.0;
                c.operations.mission_years = 15.0;
                // The MILP MPC plans one thruster at a time with a price on each ignition
                // (start-up binaries), and PWM with one pulse per period continues a burn across
                // the boundary when the next period fires the same thruster: 1.2–1.3 ignitions a
                // day at 2017 with both windows kept, against 4.7–5.0 for the QP MPC with
                // sigma-delta and 1.9–3.0 at no price (docs/results/operations.md).
                c.controller.kind = ControllerKind::MilpMpc;
                c.quantizer.kind = geokeep_quantizers::QuantizerKind::Pwm;
                c.quantizer.pwm.pulses_per_period = 1;
                c.quantizer.pwm.arrangement = geokeep_quantizers::pwm::Arrangement::Continuing;
                c.operations.ignition_cost = OPERATIONS_IGNITION_COST;
                Ok(c)
            }
            "ground-weekly" => {
                // `operations` flown from the ground as SS/L's SPT-100 satellites are: the
                // orbit determined from two-station ranging over 3 days, a 14-day plan made on
                // the ground and uploaded every week, executed open loop (docs/ground.md).
                let mut c = Self::builtin("operations")?;
                c.scenario.name = "ground-weekly".into();
                c.ground = Some(GroundConfig {
                    planning: Planning::Ground,
                    ..GroundConfig::default()
                });
                Ok(c)
            }
            "colocation" => {
                // Four `operations` satellites sharing Astra's ±0.1° box at 19.2° E, each with
                // its navigation in the loop, kept apart by relative eccentricity and
                // inclination vectors (docs/fleet.md).
                let mut c = Self::builtin("operations")?;
                c.scenario.name = "colocation".into();
                c.scenario.station_longitude_deg = 19.2;
                // Between the J2,2 equilibria, so triaxiality drift is felt.
                c.perturbations.j22 = true;
                c.navigation = NavigationConfig::realistic();
                c.fleet = Some(FleetConfig {
                    count: Some(4),
                    ..FleetConfig::default()
                });
                Ok(c)
            }
            other => Err(LoadError::UnknownScenario(other.into())),
        }
    }

    /// Parses TOML text on top of the scenario it names, then validates.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Self, LoadError> {
        let parse_err = |e: toml::de::Error| LoadError::Parse {
            path: origin.into(),
            message: e.to_string().trim_end().to_string(),
        };
        // First pass: syntax, types and unknown keys, with line/column in the message.
        let _: Config = toml::from_str(text).map_err(parse_err)?;
        let user: toml::Table = toml::from_str(text).map_err(parse_err)?;
        let merged = Self::on_builtin(user)?;
        check_finite(&toml::Value::Table(merged.clone()), "")?;
        let cfg: Config = toml::Value::Table(merged).try_into().map_err(parse_err)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// A user table written over the built-in scenario it names (`scenario.name`, default
    /// `paper`), as a table still to be deserialised and checked.
    pub fn on_builtin(user: toml::Table) -> Result<toml::Table, LoadError> {
        let name = user
            .get("scenario")
            .and_then(|s| s.get("name"))
            .and_then(|n| n.as_str())
            .unwrap_or("paper")
            .to_string();
        let base = Self::builtin(&name)?;
        let mut merged = toml::Table::try_from(&base).expect("config serialises");
        merge(&mut merged, user);
        Ok(merged)
    }

    /// Reads a TOML file (see [`Config::from_toml_str`]).
    pub fn from_file(path: &Path) -> Result<Self, LoadError> {
        let text = std::fs::read_to_string(path).map_err(|source| FileError::new(path, source))?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The resolved configuration as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("config serialises")
    }

    /// Checks every field; the error names the field and the bad value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        Validate::validate(self, "")
    }

    /// Validates the configuration once, into the checked form that runs are built from.
    pub fn check(self) -> Result<CheckedConfig, ConfigError> {
        let epoch = parse_utc(&self.scenario.epoch_utc).map_err(|e| {
            ConfigError::invalid(
                "scenario.epoch_utc",
                format!("\"{}\"", self.scenario.epoch_utc),
                format!("not a UTC epoch ({e})"),
            )
        })?;
        Ok(CheckedConfig {
            config: Checked::new(self, "")?,
            epoch,
        })
    }
}

/// A configuration that passed [`Config::validate`], with its parsed epoch: what scenarios and
/// runs are built from, so that validation runs once (in the spirit of linfa's `ParamGuard`).
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedConfig {
    config: Checked<Config>,
    epoch: Epoch,
}

impl std::ops::Deref for CheckedConfig {
    type Target = Config;
    fn deref(&self) -> &Config {
        &self.config
    }
}

impl CheckedConfig {
    /// The epoch (t = 0).
    pub fn epoch(&self) -> Epoch {
        self.epoch
    }

    /// The checked navigation table.
    pub fn navigation(&self) -> Checked<&NavigationConfig> {
        self.config.as_ref().map(|c| &c.navigation)
    }

    /// The checked controller table.
    pub fn controller(&self) -> Checked<&ControllerConfig> {
        self.config.as_ref().map(|c| &c.controller)
    }

    /// The checked quantizer table.
    pub fn quantizer(&self) -> Checked<&geokeep_quantizers::QuantizerConfig> {
        self.config.as_ref().map(|c| &c.quantizer)
    }

    /// The configuration, unchecked from now on (to derive another one).
    pub fn into_inner(self) -> Config {
        self.config.into_inner()
    }
}

impl Validate for Config {
    /// Checks every field; `_prefix` is ignored (the configuration is the root).
    fn validate(&self, _prefix: &str) -> Result<(), ConfigError> {
        if !SCENARIOS.contains(&self.scenario.name.as_str()) {
            return Err(ConfigError::invalid(
                "scenario.name",
                format!("\"{}\"", self.scenario.name),
                format!("unknown scenario (built-in: {})", SCENARIOS.join(", ")),
            ));
        }
        parse_utc(&self.scenario.epoch_utc).map_err(|e| {
            ConfigError::invalid(
                "scenario.epoch_utc",
                format!("\"{}\"", self.scenario.epoch_utc),
                format!("not a UTC epoch ({e})"),
            )
        })?;
        require_finite(
            "scenario.station_longitude_deg",
            &[self.scenario.station_longitude_deg],
        )?;
        self.spacecraft.validate("spacecraft")?;
        self.perturbations.validate("perturbations")?;
        self.attitude_loop.validate("attitude_loop")?;
        self.integrator.validate("integrator")?;
        self.initial.validate("initial")?;
        self.windows.validate("windows")?;
        self.controller.validate("controller")?;
        self.quantizer.validate("quantizer")?;
        self.faults.validate("faults")?;
        self.uncertainty.validate("uncertainty")?;
        self.operations.validate("operations")?;
        self.navigation.validate("navigation")?;
        self.navigation
            .fix_cadence("navigation", self.controller.dt_s)?;
        if let Some(target) = &self.target {
            target.validate(
                "target",
                [self.windows.longitude_deg, self.windows.latitude_deg],
            )?;
        }
        if let Some(fleet) = &self.fleet {
            fleet.validate("fleet")?;
        }
        if let Some(ground) = &self.ground {
            ground.validate(
                "ground",
                self.controller.dt_s,
                self.scenario.station_longitude_deg,
            )?;
        }
        Ok(())
    }
}

impl Config {
    /// The `[ground]` table when the ground plans (`planning = "ground"`).
    pub fn ground_planning(&self) -> Option<&GroundConfig> {
        self.ground.as_ref().filter(|g| g.is_ground())
    }

    /// The soft state bounds of the MPC from the windows (SI). With
    /// [`BoundsMode::Intersample`], `peak_accel_hill` is the largest |perturbation
    /// acceleration| along each Hill axis over the run (m/s²; see
    /// [`crate::scenario::Scenario::peak_perturbation_hill`]); with
    /// [`BoundsMode::IntersampleThrust`] the caller adds the peak thrust acceleration
    /// ([`crate::scenario::peak_thrust_hill`]).
    pub fn state_bounds(&self, peak_accel_hill: [f64; 3]) -> StateBounds {
        let mut b = StateBounds::from_windows(
            geokeep_model::constants::geo_radius(),
            self.windows.longitude_deg,
            self.windows.latitude_deg,
            self.windows.attitude_deg,
        );
        if self.controller.bounds != BoundsMode::Window {
            let (along, cross) = intersample_bounds(
                b.along_track_m,
                b.cross_track_m,
                self.controller.dt_s,
                peak_accel_hill,
            );
            b.along_track_m = along;
            b.cross_track_m = cross;
        }
        if let Some(t) = &self.target {
            // The controller keeps the tracking error within what the target's own motion
            // leaves of the window (crate::fleet::TargetConfig::validate keeps it positive).
            let (t, a) = (t.target(), geokeep_model::constants::geo_radius());
            b.along_track_m -= t.along_track_amplitude_m(a);
            b.cross_track_m -= t.cross_track_amplitude_m(a);
        }
        if !self.controller.attitude_bounds {
            // An infinite half-width leaves the output out of the QP.
            b.attitude_rad = [f64::INFINITY; 3];
        }
        b
    }
}

/// Sampled position bounds that keep the motion inside the windows `(along, cross)` between
/// samples Δt apart. Between two samples a coordinate obeys z'' + n²z = a(t), |a| ≤ ā: its
/// free part, the sinusoid through the two sample values, exceeds them by at most
/// `1/cos(nΔt/2)`, and the part forced by a (zero at both samples) is at most
/// `ā (1/cos(nΔt/2) − 1)/n²` ≈ ā Δt²/8. So bound the samples by
/// `w cos(nΔt/2) − ā (1 − cos(nΔt/2))/n²`. The along-track axis is not an oscillator in
/// Clohessy–Wiltshire, but its libration is at n too and its forced part over half an hour is
/// the same ā t²/2 to first order. The worst case is an acceleration pointing inwards, which
/// bends the path outwards between two samples at the bound. With `bounds = "intersample"`
/// thrust is not in ā: the MPC corrects inclination near the nodes, away from the latitude
/// bounds, but an inward thrust at a bound would bend the path by up to its own a Δt²/8;
/// `bounds = "intersample-thrust"` adds it ([`crate::scenario::peak_thrust_hill`]).
pub fn intersample_bounds(
    along_m: f64,
    cross_m: f64,
    dt_s: f64,
    peak_accel_hill: [f64; 3],
) -> (f64, f64) {
    let n = geokeep_model::constants::OMEGA_EARTH;
    let k = (0.5 * n * dt_s).cos();
    let forced = |a: f64| a * (1.0 - k) / (n * n);
    (
        along_m * k - forced(peak_accel_hill[1]),
        cross_m * k - forced(peak_accel_hill[2]),
    )
}

/// Deep-merges `over` into `base` (tables recursively, everything else replaced).
pub(crate) fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Rejects NaN and ±inf anywhere, naming the dotted path.
fn check_finite(v: &toml::Value, path: &str) -> Result<(), ConfigError> {
    match v {
        toml::Value::Float(f) if !f.is_finite() => Err(ConfigError::NonFinite {
            field: path.to_string(),
            value: f.to_string(),
        }),
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if path.is_empty() {
                    k.clone()
                } else {
                    format!("{path}.{k}")
                };
                check_finite(x, &p)?;
            }
            Ok(())
        }
        toml::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                check_finite(x, &format!("{path}[{i}]"))?;
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_srp_torque_can_have_an_area_of_its_own() {
        let torque = |area: Option<f64>| {
            let mut c = Config::default();
            c.spacecraft.srp.torque_area_m2 = area;
            let c = c.check().unwrap();
            let sc = crate::scenario::Scenario::new(&c, 86_400.0);
            let x = sc.initial_state();
            sc.truth.srp_torque(21_600.0, &x)
        };
        let (base, paper) = (torque(None), torque(Some(200.0)));
        assert!(base.norm() > 0.0);
        // 200 m² against the 37.5 m² facing area: the same torque direction, 5.33 times larger.
        assert!(
            (paper - base * (200.0 / 37.5)).norm() < 1e-12 * paper.norm(),
            "{paper} {base}"
        );
        assert_eq!(torque(Some(37.5)), base);
        let mut bad = Config::default();
        bad.spacecraft.srp.torque_area_m2 = Some(-1.0);
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("spacecraft.srp.torque_area_m2"), "{e}");
    }

    #[test]
    fn builtins_round_trip_through_toml() {
        for name in SCENARIOS {
            let c = Config::builtin(name).unwrap();
            c.validate().unwrap();
            let back = Config::from_toml_str(&c.to_toml(), "<test>").unwrap();
            assert_eq!(back, c);
        }
    }

    #[test]
    fn efficient_is_the_paper_with_the_fuel_term_and_the_feedforward() {
        let c = Config::from_toml_str(
            "[scenario]\nname = \"efficient\"\nepoch_utc = \"2021-01-01T00:00:00Z\"\n\
             [quantizer]\nkind = \"pwm\"\n",
            "<test>",
        )
        .unwrap();
        let paper = Config::default();
        assert_eq!(c.perturbations, paper.perturbations);
        assert_eq!(c.initial, paper.initial);
        assert_eq!(c.windows, paper.windows);
        assert_eq!(c.controller.weights.fuel_linear, EFFICIENT_FUEL_LINEAR);
        assert_eq!(c.controller.qp_mpc.horizon, EFFICIENT_HORIZON);
        assert!(c.controller.weights.fuel_linear > 0.0);
        assert!(c.attitude_loop.thrust_torque_feedforward);
        assert_eq!(c.spacecraft, paper.spacecraft);
        assert_eq!(c.scenario.station_longitude_deg, 0.0);
        assert_eq!(c.scenario.epoch_utc, "2021-01-01T00:00:00Z");
    }

    #[test]
    fn user_file_overrides_its_base_scenario() {
        let c = Config::from_toml_str(
            "[scenario]\nname = \"realistic\"\n[spacecraft]\nmass_kg = 3000.0\n",
            "<test>",
        )
        .unwrap();
        assert!(c.perturbations.j22);
        assert_eq!(c.spacecraft.mass_kg, 3000.0);
        assert_eq!(c.scenario.epoch_utc, "2027-01-01T00:00:00Z");
    }
}

//! Co-location (`[fleet]`, docs/fleet.md): several satellites in one slot, each one closed
//! loop, stepped in lock-step ([`geokeep_sim::fleet::Fleet`]) and kept apart by their targets.
//!
//! A fleet configuration is the configuration of its satellites with a `[fleet]` table. Each
//! satellite's own configuration ([`satellite_configs`]) is the fleet's without `[fleet]`, with:
//!
//! - its station window the shared box (`windows.longitude_deg = windows.latitude_deg =
//!   fleet.box_deg`);
//! - its target in the slot (`[target]`, for `ei-separation`), given or laid out by
//!   [`default_target`];
//! - its spacecraft overrides (mass, SRP area and reflectance, thruster calibration offsets);
//! - its own draws: `uncertainty.seed` plus its index (the first satellite keeps the seed, so
//!   that a fleet of one is the satellite alone).
//!
//! A run writes one folder per satellite with the files of a single run, `separation.csv` and
//! the fleet's `summary.json`, whose `fleet` object holds the fleet's figures; its other
//! fields are the lead (first) satellite's, so that grids and reports read a fleet cell as any
//! other.

use crate::atomic::write;
use crate::config::{CheckedConfig, Config};
use crate::run::{build_loop, config_hash, summarize, write_outputs, Parts, RunError, Summary};
use crate::scenario::Scenario;
use geokeep_model::constants::geo_radius;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::error::{require_positive, ConfigError};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::NominalOrbit;
use geokeep_sim::fleet::{FiringSlot, Fleet, FleetOutput, RelativeTarget};
use geokeep_sim::Protocol;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// The smallest room a target must leave the controller on each side of its motion in the box
/// (deg): the paper's own station window, ±0.01°.
pub const MIN_CONTROL_MARGIN_DEG: f64 = 0.01;

/// The `[target]` table: the relative orbit a satellite keeps in its slot
/// ([`geokeep_sim::fleet::RelativeTarget`]; absent: the slot's centre). A satellite with a
/// target starts on it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TargetConfig {
    /// Relative eccentricity vector `(δe_x, δe_y)`, towards the perigee in the equator's frame.
    pub delta_e: [f64; 2],
    /// Relative inclination vector `(δi_x, δi_y)` (deg), towards the ascending node.
    pub delta_i_deg: [f64; 2],
    /// Mean longitude offset (deg, east positive).
    pub delta_lon_deg: f64,
}

impl TargetConfig {
    /// The target in SI.
    pub fn target(&self) -> RelativeTarget {
        RelativeTarget {
            delta_e: self.delta_e,
            delta_i: self.delta_i_deg.map(f64::to_radians),
            delta_lon: self.delta_lon_deg.to_radians(),
        }
    }

    /// Checks that the target fits in the windows `(longitude, latitude)` (deg) with
    /// [`MIN_CONTROL_MARGIN_DEG`] to spare on each side; `field` names the table.
    pub fn validate(&self, field: &str, windows_deg: [f64; 2]) -> Result<(), ConfigError> {
        let t = self.target();
        let a = geo_radius();
        let along = t.along_track_amplitude_m(a);
        let cross = t.cross_track_amplitude_m(a);
        let checks = [
            ("delta_e", along, windows_deg[0], "longitude"),
            ("delta_i_deg", cross, windows_deg[1], "latitude"),
        ];
        for (name, amplitude, window, axis) in checks {
            let room = a * (window - MIN_CONTROL_MARGIN_DEG).to_radians().tan();
            if amplitude > room {
                let value = if name == "delta_e" {
                    format!(
                        "[{}, {}] with delta_lon_deg = {}",
                        self.delta_e[0], self.delta_e[1], self.delta_lon_deg
                    )
                } else {
                    format!("[{}, {}]", self.delta_i_deg[0], self.delta_i_deg[1])
                };
                return Err(ConfigError::invalid(
                    format!("{field}.{name}"),
                    value,
                    format!(
                        "the target moves {:.3}° in {axis}, which does not fit in the ±{window}° \
                         window with {MIN_CONTROL_MARGIN_DEG}° to spare for control",
                        (amplitude / a).atan().to_degrees()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// How a fleet keeps its satellites apart (`fleet.strategy`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Strategy {
    /// Every satellite keeps the slot's centre on its own: the baseline that collides.
    #[serde(rename = "centre")]
    Centre,
    /// Each satellite tracks its own relative eccentricity and inclination vectors and
    /// longitude offset (operators' practice, decentralised).
    #[default]
    #[serde(rename = "ei-separation")]
    EiSeparation,
    /// As `ei-separation`, with each MPC also keeping linearised keep-out half-spaces against
    /// the others' predicted trajectories, exchanged every period
    /// ([`geokeep_sim::fleet::Fleet::coordinated`]).
    #[serde(rename = "coordinated")]
    Coordinated,
}

impl Strategy {
    /// The name used in configuration files.
    pub fn as_str(self) -> &'static str {
        match self {
            Strategy::Centre => "centre",
            Strategy::EiSeparation => "ei-separation",
            Strategy::Coordinated => "coordinated",
        }
    }
}

/// One `[[fleet.satellite]]`: a name, its differences from the fleet's spacecraft and its
/// target (for `ei-separation`; laid out by [`default_target`] when left out).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FleetSatellite {
    /// The satellite's name (letters, digits, `-`, `_`, `.`): its folder and its columns.
    pub name: String,
    /// Mass (kg), overriding `spacecraft.mass_kg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass_kg: Option<f64>,
    /// Sun-facing area (m²), overriding `spacecraft.srp.facing_area_m2`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub srp_area_m2: Option<f64>,
    /// SRP reflectance, overriding `spacecraft.srp.reflectance`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub srp_reflectance: Option<f64>,
    /// Thrust calibration offset of each thruster (fraction), `uncertainty.thrust_offset`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thrust_offset: Option<[f64; N_THRUSTERS]>,
    /// Gimbal calibration offset of each thruster (deg), `uncertainty.gimbal_offset_deg`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gimbal_offset_deg: Option<[f64; N_THRUSTERS]>,
    /// Relative eccentricity vector (`target.delta_e`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta_e: Option<[f64; 2]>,
    /// Relative inclination vector (deg, `target.delta_i_deg`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta_i_deg: Option<[f64; 2]>,
    /// Mean longitude offset (deg, `target.delta_lon_deg`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delta_lon_deg: Option<f64>,
}

/// The `[fleet]` table (module docs). Absent: one satellite.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FleetConfig {
    /// Half-width of the shared box in longitude and latitude (deg): every satellite's station
    /// window.
    pub box_deg: f64,
    /// The separation below which a pair counts as too close (km).
    pub min_separation_km: f64,
    /// How the satellites are kept apart.
    pub strategy: Strategy,
    /// No two satellites fire at once: each period is cut into one firing slot per satellite
    /// ([`geokeep_sim::fleet::FiringSlot`]; Hot Bird practice).
    pub one_at_a_time: bool,
    /// Satellites in the fleet: the listed ones, then satellites named `sat-K` with the
    /// fleet's spacecraft and the default layout (absent: as many as are listed).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
    /// Interval of the distance samples on the truth (s): `separation.csv`'s rows.
    pub sample_s: f64,
    /// The listed satellites.
    pub satellite: Vec<FleetSatellite>,
}

impl Default for FleetConfig {
    fn default() -> Self {
        Self {
            box_deg: 0.1,
            min_separation_km: 5.0,
            strategy: Strategy::EiSeparation,
            one_at_a_time: false,
            count: None,
            sample_s: 600.0,
            satellite: Vec::new(),
        }
    }
}

/// How many times the minimum separation the default layout gives each pair of neighbours on
/// its targets alone: room for the tracking and navigation errors of both satellites.
pub const LAYOUT_SEPARATION_FACTOR: f64 = 2.0;

/// The default layout of satellite `j` of `n` in a box of ±`box_deg` with neighbours
/// `min_separation_km` apart (docs/fleet.md §2): parallel relative e and i vectors, evenly
/// phased at `2π j / n`, no longitude offset. Neighbours on the circle differ by
/// `2 |δ| sin(π/n)` in each vector, and a pair's distance never falls below `a` times the
/// smaller of its two differences (parallel vectors put the radial and the cross-track
/// separation out of phase), so both are sized to give [`LAYOUT_SEPARATION_FACTOR`] times the
/// minimum separation:
///
/// - `|δi|` exactly that, and no more: every degree of relative inclination is taken from the
///   latitude room the controller has to absorb the luni-solar drift, which sets the
///   north–south Δv;
/// - `|δe|` at least that and at least `tan(box)/4` (the daily along-track libration `2a|δe|`
///   spans half the box): radial separation is cheap, the east–west budget being small.
///
/// Each is capped to what fits in the box with [`MIN_CONTROL_MARGIN_DEG`] to spare. A fleet
/// of one keeps the centre.
pub fn default_target(j: usize, n: usize, box_deg: f64, min_separation_km: f64) -> TargetConfig {
    if n <= 1 {
        return TargetConfig::default();
    }
    let a = geo_radius();
    let needed = LAYOUT_SEPARATION_FACTOR * min_separation_km * 1e3
        / (a * 2.0 * (std::f64::consts::PI / n as f64).sin());
    let room = (box_deg - MIN_CONTROL_MARGIN_DEG)
        .max(0.0)
        .to_radians()
        .tan();
    let e = needed.max(box_deg.to_radians().tan() / 4.0).min(room / 2.0);
    let i_deg = needed.min(room).to_degrees();
    let phase = std::f64::consts::TAU * j as f64 / n as f64;
    // Exact zeros at the quarter phases, for readable configurations.
    let snap = |v: f64| if v.abs() < 1e-12 { 0.0 } else { v };
    let (s, c) = phase.sin_cos();
    let (s, c) = (snap(s), snap(c));
    TargetConfig {
        delta_e: [e * c, e * s],
        delta_i_deg: [i_deg * c, i_deg * s],
        delta_lon_deg: 0.0,
    }
}

/// Whether a name can be a folder and a column: letters, digits, `-`, `_` and `.`, not `.`
/// or `..`.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name != "."
        && name != ".."
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

impl FleetConfig {
    /// The number of satellites.
    pub fn size(&self) -> usize {
        self.count.unwrap_or(self.satellite.len())
    }

    /// The satellites, listed then added, with their names.
    fn members(&self) -> Vec<FleetSatellite> {
        let mut out = self.satellite.clone();
        for k in out.len()..self.size() {
            out.push(FleetSatellite {
                name: format!("sat-{}", k + 1),
                ..FleetSatellite::default()
            });
        }
        out
    }

    /// Satellite `j`'s target (`None` for `centre` or a target at the centre).
    fn target_of(&self, j: usize, sat: &FleetSatellite) -> Option<TargetConfig> {
        if self.strategy == Strategy::Centre {
            return None;
        }
        let layout = default_target(j, self.size(), self.box_deg, self.min_separation_km);
        let t = TargetConfig {
            delta_e: sat.delta_e.unwrap_or(layout.delta_e),
            delta_i_deg: sat.delta_i_deg.unwrap_or(layout.delta_i_deg),
            delta_lon_deg: sat.delta_lon_deg.unwrap_or(layout.delta_lon_deg),
        };
        (!t.target().is_centre()).then_some(t)
    }

    /// Checks the table (`prefix` is `"fleet"`); errors name the satellite and the field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let field = |name: &str| format!("{prefix}.{name}");
        if !(self.box_deg > 0.0 && self.box_deg <= 1.0) {
            return Err(ConfigError::invalid(
                field("box_deg"),
                self.box_deg,
                "must be in (0, 1] deg",
            ));
        }
        require_positive(&field("min_separation_km"), self.min_separation_km)?;
        require_positive(&field("sample_s"), self.sample_s)?;
        let n = self.size();
        if n == 0 {
            return Err(ConfigError::invalid(
                field("count"),
                0,
                "a fleet needs at least one satellite ([[fleet.satellite]] or fleet.count)",
            ));
        }
        if n < self.satellite.len() {
            return Err(ConfigError::invalid(
                field("count"),
                n,
                format!(
                    "is below the {} satellites listed in [[fleet.satellite]]",
                    self.satellite.len()
                ),
            ));
        }
        let members = self.members();
        let mut targets: Vec<(String, TargetConfig)> = Vec::new();
        for (j, sat) in members.iter().enumerate() {
            let at = format!("{prefix}.satellite[{}]", sat.name);
            if !valid_name(&sat.name) {
                return Err(ConfigError::invalid(
                    format!("{prefix}.satellite[{j}].name"),
                    format!("\"{}\"", sat.name),
                    "must be letters, digits, '-', '_' or '.' (it names a folder)",
                ));
            }
            if let Some(first) = members[..j].iter().find(|o| o.name == sat.name) {
                return Err(ConfigError::invalid(
                    format!("{at}.name"),
                    format!("\"{}\"", first.name),
                    "is the name of another satellite of the fleet",
                ));
            }
            let positive = [("mass_kg", sat.mass_kg), ("srp_area_m2", sat.srp_area_m2)];
            for (name, v) in positive {
                if let Some(v) = v {
                    require_positive(&format!("{at}.{name}"), v)?;
                }
            }
            if let Some(r) = sat.srp_reflectance.filter(|r| !(0.0..=1.0).contains(r)) {
                return Err(ConfigError::invalid(
                    format!("{at}.srp_reflectance"),
                    r,
                    "must be in [0, 1]",
                ));
            }
            if let Some(t) = self.target_of(j, sat) {
                t.validate(&at, [self.box_deg; 2])?;
                if let Some((other, _)) = targets.iter().find(|(_, o)| o.target() == t.target()) {
                    return Err(ConfigError::invalid(
                        format!("{at}.delta_e"),
                        format!(
                            "delta_e = [{}, {}], delta_i_deg = [{}, {}], delta_lon_deg = {}",
                            t.delta_e[0],
                            t.delta_e[1],
                            t.delta_i_deg[0],
                            t.delta_i_deg[1],
                            t.delta_lon_deg
                        ),
                        format!("satellite {other} has the same targets: the two would collide"),
                    ));
                }
                targets.push((sat.name.clone(), t));
            }
        }
        Ok(())
    }

    /// Each pair's closest approach on its targets alone (km, over one day), the smallest
    /// first: the separation the layout designs (`None` for a fleet of one).
    pub fn design_closest_km(&self) -> Option<(f64, [String; 2])> {
        let members = self.members();
        let nominal = NominalOrbit::geostationary(0.0);
        let targets: Vec<RelativeTarget> = members
            .iter()
            .enumerate()
            .map(|(j, s)| {
                self.target_of(j, s)
                    .map_or(RelativeTarget::default(), |t| t.target())
            })
            .collect();
        let mut best: Option<(f64, [String; 2])> = None;
        for i in 0..members.len() {
            for j in i + 1..members.len() {
                let d = (0..1440)
                    .map(|k| {
                        let t = k as f64 * 60.0;
                        let dx = targets[i].state(&nominal, t) - targets[j].state(&nominal, t);
                        dx.fixed_rows::<3>(geokeep_model::linear::idx::DR).norm()
                    })
                    .fold(f64::INFINITY, f64::min)
                    / 1e3;
                if best.as_ref().is_none_or(|(b, _)| d < *b) {
                    best = Some((d, [members[i].name.clone(), members[j].name.clone()]));
                }
            }
        }
        best
    }
}

/// Each satellite's name and configuration (module docs) from a fleet configuration.
pub fn satellite_configs(cfg: &Config) -> Result<Vec<(String, Config)>, ConfigError> {
    let fleet = cfg
        .fleet
        .as_ref()
        .ok_or_else(|| ConfigError::invalid("fleet", "(absent)", "not a fleet configuration"))?;
    fleet.validate("fleet")?;
    let mut base = cfg.clone();
    base.fleet = None;
    base.windows.longitude_deg = fleet.box_deg;
    base.windows.latitude_deg = fleet.box_deg;
    fleet
        .members()
        .iter()
        .enumerate()
        .map(|(j, sat)| {
            let mut c = base.clone();
            if let Some(m) = sat.mass_kg {
                c.spacecraft.mass_kg = m;
            }
            if let Some(a) = sat.srp_area_m2 {
                c.spacecraft.srp.facing_area_m2 = a;
            }
            if let Some(r) = sat.srp_reflectance {
                c.spacecraft.srp.reflectance = r;
            }
            if let Some(o) = sat.thrust_offset {
                c.uncertainty.thrust_offset = o;
            }
            if let Some(o) = sat.gimbal_offset_deg {
                c.uncertainty.gimbal_offset_deg = o;
            }
            c.uncertainty.seed = base.uncertainty.seed.wrapping_add(j as u64);
            c.target = fleet.target_of(j, sat);
            c.validate().map_err(|e| {
                ConfigError::invalid(
                    format!("fleet.satellite[{}]", sat.name),
                    "(its configuration)",
                    e.to_string(),
                )
            })?;
            Ok((sat.name.clone(), c))
        })
        .collect()
}

/// One satellite's line of the fleet's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SatelliteFigures {
    /// The satellite's name.
    pub name: String,
    /// Δv per Julian year over the scored span (m/s).
    pub delta_v_m_s_per_yr: f64,
    /// Scored time outside the station window (fraction, on the truth).
    pub station_outside_time_fraction: f64,
    /// Scored time outside the attitude window (fraction, on the truth).
    pub attitude_outside_time_fraction: f64,
    /// Ignitions over the scored span, all thrusters.
    pub ignitions: u64,
    /// Its target (`null`: the centre).
    pub target: Option<TargetConfig>,
    /// Scored control periods planned with a keep-out row bounded by a neighbour's prediction
    /// (`coordinated`; 0 otherwise, and in summaries written before the field).
    #[serde(default)]
    pub keep_out_periods: u64,
}

/// `summary.json`'s `fleet` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FleetSummary {
    /// `fleet.strategy`.
    pub strategy: String,
    /// `fleet.one_at_a_time`.
    pub one_at_a_time: bool,
    /// `fleet.box_deg`.
    pub box_deg: f64,
    /// `fleet.min_separation_km`.
    pub min_separation_km: f64,
    /// The distance samples' interval (s).
    pub sample_s: f64,
    /// The smallest distance between two satellites over the scored span, on the truth (km;
    /// NaN, written `null`, for a fleet of one).
    #[serde(deserialize_with = "nan_if_null")]
    pub closest_approach_km: f64,
    /// The pair of the closest approach.
    pub closest_approach_pair: [String; 2],
    /// Its time (s from t = 0).
    pub closest_approach_t_s: f64,
    /// Scored time with some pair below `min_separation_km` (s).
    pub time_below_min_separation_s: f64,
    /// The closest approach the targets alone design (km; NaN, written `null`, for a fleet of
    /// one).
    #[serde(deserialize_with = "nan_if_null")]
    pub design_closest_approach_km: f64,
    /// The lead satellite, whose figures are the summary's other fields.
    pub lead: String,
    /// Each satellite's figures.
    pub satellites: Vec<SatelliteFigures>,
}

/// A number that JSON writes as `null` when it is NaN (JSON has no NaN), read back as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// A finished fleet run: the satellites' configurations and summaries, and the output.
pub struct FleetRun {
    /// Each satellite's name and configuration.
    pub configs: Vec<(String, CheckedConfig)>,
    /// Each satellite's summary.
    pub summaries: Vec<Summary>,
    /// The loops' outputs and the distances.
    pub output: FleetOutput,
}

/// Runs the fleet of `cfg` for `protocol` (`progress(fraction)` after each period) and returns
/// the fleet's summary and the run.
pub fn run_fleet(
    cfg: &CheckedConfig,
    protocol: Protocol,
    progress: impl FnMut(f64),
) -> Result<(Summary, FleetRun), RunError> {
    run_fleet_with(cfg, protocol, None, progress)
}

/// [`run_fleet`] on a given Sun/Moon table (a grid's, shared by its cells of one epoch), or
/// on one built for the fleet when `ephemeris` is `None`. Every satellite reads the same
/// table: the Sun and Moon are computed once for the whole fleet.
pub fn run_fleet_with(
    cfg: &CheckedConfig,
    protocol: Protocol,
    ephemeris: Option<Arc<SunMoonTable>>,
    progress: impl FnMut(f64),
) -> Result<(Summary, FleetRun), RunError> {
    let start = Instant::now();
    let fleet = cfg.fleet.as_ref().expect("a fleet configuration");
    if cfg.ground_planning().is_some() {
        return Err(RunError::Unsupported(
            "a fleet is planned on board: [fleet] with ground.planning = \"ground\" is not \
             supported"
                .into(),
        ));
    }
    let configs: Vec<(String, CheckedConfig)> = satellite_configs(cfg)?
        .into_iter()
        .map(|(n, c)| c.check().map(|c| (n, c)))
        .collect::<Result<_, _>>()?;
    let n = configs.len();
    let span = crate::run::span_s(&configs[0].1, protocol);
    let table = match ephemeris {
        Some(t) if t.covers(span) => t,
        _ => Arc::new(Scenario::ephemeris(&configs[0].1, span)),
    };
    let mut loops = Vec::with_capacity(n);
    let mut scenarios = Vec::with_capacity(n);
    let mut names = Vec::with_capacity(n);
    for (j, (name, c)) in configs.iter().enumerate() {
        let parts = Parts {
            ephemeris: Some(Arc::clone(&table)),
            slot: fleet.one_at_a_time.then_some(FiringSlot {
                index: j,
                of: n,
                dt: c.controller.dt_s,
            }),
            keep_out_m: (fleet.strategy == Strategy::Coordinated)
                .then_some(fleet.min_separation_km * 1e3),
            ..Parts::default()
        };
        let built = build_loop(c, protocol, parts)?;
        names.push(built.names());
        scenarios.push(built.scenario);
        loops.push((name.clone(), built.closed_loop));
    }
    let mut run = Fleet::new(loops, fleet.sample_s)?;
    if fleet.strategy == Strategy::Coordinated {
        run = run.coordinated(fleet.min_separation_km * 1e3);
    }
    let output = run.run(progress)?;
    let wall = start.elapsed();
    let summaries: Vec<Summary> = configs
        .iter()
        .zip(&scenarios)
        .zip(names)
        .zip(&output.members)
        .map(|(((c, sc), names), out)| summarize(&c.1, protocol, sc, names, out, wall))
        .collect();
    let summary = fleet_summary(cfg, fleet, &configs, &summaries, &output, wall);
    Ok((
        summary,
        FleetRun {
            configs,
            summaries,
            output,
        },
    ))
}

/// The fleet's `summary.json`: the lead satellite's summary with the fleet's hash, wall time,
/// warnings (each satellite's, named) and `fleet` object.
fn fleet_summary(
    cfg: &CheckedConfig,
    fleet: &FleetConfig,
    configs: &[(String, CheckedConfig)],
    summaries: &[Summary],
    output: &FleetOutput,
    wall: std::time::Duration,
) -> Summary {
    let sep = &output.separation;
    let closest = sep.closest_approach();
    let min_m = fleet.min_separation_km * 1e3;
    let below = sep.time_below_s(min_m);
    let design = fleet.design_closest_km();
    let satellites = configs
        .iter()
        .zip(summaries)
        .zip(&output.keep_out_periods)
        .map(|(((name, c), s), &keep_out_periods)| SatelliteFigures {
            name: name.clone(),
            delta_v_m_s_per_yr: s.metrics.delta_v_m_s.total_per_year,
            station_outside_time_fraction: s.metrics.station_keeping.time_outside_fraction,
            attitude_outside_time_fraction: s.metrics.attitude.time_outside_fraction,
            ignitions: s.operations.ignitions_per_thruster.iter().sum(),
            target: c.target.clone(),
            keep_out_periods,
        })
        .collect();
    let mut warnings = Vec::new();
    for ((name, _), s) in configs.iter().zip(summaries) {
        warnings.extend(s.warnings.iter().map(|w| format!("{name}: {w}")));
    }
    if below > 0.0 {
        warnings.push(format!(
            "the fleet spends {:.0} s of the scored span with a pair closer than {} km",
            below, fleet.min_separation_km
        ));
    }
    if let Some((d, [a, b])) = &design {
        if *d < fleet.min_separation_km && fleet.strategy != Strategy::Centre {
            warnings.push(format!(
                "the targets of {a} and {b} come within {d:.2} km of each other, below \
                 fleet.min_separation_km = {}",
                fleet.min_separation_km
            ));
        }
    }
    let (closest_km, pair, t) = closest
        .map_or((f64::NAN, [String::new(), String::new()], 0.0), |c| {
            (c.km, c.pair, c.t_s)
        });
    let mut summary = summaries[0].clone();
    summary.config_hash = config_hash(cfg);
    summary.wall_time_s = wall.as_secs_f64();
    summary.warnings = warnings;
    summary.fleet = Some(FleetSummary {
        strategy: fleet.strategy.as_str().into(),
        one_at_a_time: fleet.one_at_a_time,
        box_deg: fleet.box_deg,
        min_separation_km: fleet.min_separation_km,
        sample_s: fleet.sample_s,
        closest_approach_km: closest_km,
        closest_approach_pair: pair,
        closest_approach_t_s: t,
        time_below_min_separation_s: below,
        design_closest_approach_km: design.map_or(f64::NAN, |d| d.0),
        lead: configs[0].0.clone(),
        satellites,
    });
    summary
}

/// Writes a fleet run into `dir`: one folder per satellite with a single run's files, the
/// fleet's `config.toml`, `separation.csv`, and the fleet's `summary.json` last.
pub fn write_fleet_outputs(
    dir: &Path,
    cfg: &Config,
    summary: &Summary,
    run: &FleetRun,
) -> Result<(), RunError> {
    for (((name, c), s), out) in run
        .configs
        .iter()
        .zip(&run.summaries)
        .zip(&run.output.members)
    {
        write_outputs(&dir.join(name), c, s, out)?;
    }
    write(&dir.join("config.toml"), |w| {
        writeln!(w, "# config_hash = \"{}\"", summary.config_hash)?;
        w.write_all(cfg.to_toml().as_bytes())
    })?;
    write(&dir.join("separation.csv"), |w| {
        run.output
            .separation
            .write(&mut *w)
            .map_err(std::io::Error::other)
    })?;
    write(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, summary)?;
        writeln!(w)
    })?;
    Ok(())
}

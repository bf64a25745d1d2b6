//! The summary of a finished run (`summary.json`): one Rust type, written and read back through
//! serde, with a schema version, and the health warnings derived from it.
//!
//! A run is finished exactly when its `summary.json` exists (it is written last, atomically).
//! Readers (the report, the grid) go through [`Summary::read`], so a renamed or missing key is a
//! compile error here and a clear error message there, never a silent default.

use geokeep_model::error::FileError;
use geokeep_sim::metrics::MetricsSummary;
use geokeep_sim::operations::OperationsSummary;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Version of the `summary.json` layout. Version 1 (no `schema_version` key) was written before
/// warnings were added; version 2 adds `schema_version` and `warnings`; version 3 the
/// `delta_v_split`; version 4 its ideal out-of-plane Δv and efficiency ratio; version 5 the
/// solver's `numerical_failures` (a numerical failure used to count as a time limit); version 6
/// the `operations` object (ignitions, burns, shadow on-time, dropped impulse); version 7 the
/// `navigation` object (estimation errors, NEES, rejected fixes).
pub const SCHEMA_VERSION: u32 = 7;

/// The free inclination drift over a scored span and the out-of-plane Δv that undoes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeDrift {
    /// `|Δ(i_x, i_y)|` over the scored span, thrusters off (rad).
    pub inclination_change_rad: f64,
    /// The scored span (days).
    pub scored_days: f64,
}

impl FreeDrift {
    /// The ideal out-of-plane Δv over the scored span, `|Δi| n r̄` (m/s).
    pub fn ideal_m_s(&self) -> f64 {
        self.inclination_change_rad * geokeep_model::constants::geo_speed()
    }

    /// [`FreeDrift::ideal_m_s`] scaled to a Julian year (m/s per year).
    pub fn ideal_m_s_per_yr(&self) -> f64 {
        per_year(self.ideal_m_s(), self.scored_days)
    }
}

/// The paper's split of the annual Δv (§IV): north-south station keeping is the net
/// out-of-plane Δv times the nominal-geometry factor `1 / (cos δ cos γ̄)` (what the thrusters
/// spend to deliver it at their nominal angles); the rest is east-west keeping and momentum
/// management. The paper: 84.3 = 75.8 (55 × 1.3789) + 8.5 m/s/yr. The factor holds at the
/// nominal gimbal angles; a controller that sets the two thrusters of a boom at different
/// angles (their torques cancelling) delivers north-south Δv more efficiently, and the rest can
/// then be negative.
///
/// Beside the split, the out-of-plane Δv is set against its physical minimum: the free
/// inclination drift over the scored span, measured on the truth with the thrusters off, times
/// the orbital speed (`crate::ideal` propagates it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DeltaVSplit {
    /// `1 / (cos δ cos γ̄)` of the thrusters (1.3789 for the paper's geometry).
    pub nssk_factor: f64,
    /// Net out-of-plane Δv × `nssk_factor` (m/s per year).
    pub north_south_m_s_per_yr: f64,
    /// Total Δv minus `north_south_m_s_per_yr` (m/s per year).
    pub rest_m_s_per_yr: f64,
    /// The free inclination drift over the scored span, `|Δ(i_x, i_y)|` with the thrusters
    /// off (deg).
    pub free_inclination_drift_deg: f64,
    /// The ideal out-of-plane Δv: the free drift (rad) × the orbital speed, per year (m/s per
    /// year).
    pub out_of_plane_ideal_m_s_per_yr: f64,
    /// Net out-of-plane Δv / the ideal one (≥ 1 for a run that undoes the whole drift; absent
    /// when the ideal is zero).
    pub out_of_plane_efficiency_ratio: Option<f64>,
}

impl DeltaVSplit {
    /// The split of a run's total and net out-of-plane Δv (both m/s per year), against the
    /// free drift of its scored span.
    pub fn new(
        total_per_year: f64,
        out_of_plane_per_year: f64,
        nssk_factor: f64,
        drift: FreeDrift,
    ) -> Self {
        let north_south = out_of_plane_per_year * nssk_factor;
        let ideal = drift.ideal_m_s_per_yr();
        let ratio = out_of_plane_per_year / ideal;
        Self {
            nssk_factor,
            north_south_m_s_per_yr: north_south,
            rest_m_s_per_yr: total_per_year - north_south,
            free_inclination_drift_deg: drift.inclination_change_rad.to_degrees(),
            out_of_plane_ideal_m_s_per_yr: ideal,
            out_of_plane_efficiency_ratio: ratio.is_finite().then_some(ratio),
        }
    }
}

/// The summary written to `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// [`SCHEMA_VERSION`] of the writer.
    pub schema_version: u32,
    /// Controller name (`controller.kind`).
    pub controller: String,
    /// Quantizer name (`quantizer.kind`).
    pub quantizer: String,
    /// Scenario name.
    pub scenario: String,
    /// Epoch (UTC).
    pub epoch_utc: String,
    /// SHA-256 of the resolved configuration TOML.
    pub config_hash: String,
    /// Simulated days.
    pub days_simulated: f64,
    /// Scored days (at the end).
    pub days_scored: f64,
    /// The scored metrics.
    #[serde(flatten)]
    pub metrics: MetricsSummary,
    /// The paper's split of the Δv ([`DeltaVSplit`]).
    pub delta_v_split: DeltaVSplit,
    /// What operators count, per thruster ([`geokeep_sim::operations`]).
    pub operations: OperationsSummary,
    /// How well the spacecraft knew its state ([`geokeep_sim::navigation`]).
    pub navigation: geokeep_sim::navigation::NavigationSummary,
    /// Ground planning's figures (absent when the satellite plans on board).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground: Option<geokeep_sim::ground::GroundSummary>,
    /// The fleet's figures, for a fleet run (docs/fleet.md; the other fields are then the
    /// lead satellite's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fleet: Option<crate::fleet::FleetSummary>,
    /// Plain sentences, empty when the run is healthy ([`warnings`]).
    pub warnings: Vec<String>,
    /// Wall time of the run (s).
    pub wall_time_s: f64,
}

/// Why a summary could not be read.
#[derive(Debug, Error)]
pub enum SummaryError {
    /// The file could not be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// Not valid JSON, a missing key or a value of the wrong type.
    #[error("{}: {message}", .path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The key path and the parser's message, e.g. `solver: missing field "p99_solve_us"`.
        message: String,
    },
    /// Written by an incompatible version of geokeep.
    #[error("{}: schema_version = {found}, this geokeep reads version {SCHEMA_VERSION}", .path.display())]
    Version {
        /// The file.
        path: PathBuf,
        /// The version found (0 when the key is absent).
        found: u32,
    },
}

impl Summary {
    /// Reads and checks `summary.json` at `path`. Keys the type does not know are ignored (a
    /// newer minor addition); a missing or mistyped key is an error that names the key path.
    pub fn read(path: &Path) -> Result<Self, SummaryError> {
        let text = std::fs::read_to_string(path).map_err(|source| FileError::new(path, source))?;
        Self::from_json(&text, path)
    }

    /// Parses the text of a `summary.json` (`path` is for messages only).
    pub fn from_json(text: &str, path: &Path) -> Result<Self, SummaryError> {
        let parse = |message: String| SummaryError::Parse {
            path: path.to_path_buf(),
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| parse(e.to_string()))?;
        let found = value
            .get("schema_version")
            .and_then(serde_json::Value::as_u64)
            .unwrap_or(0) as u32;
        if found != SCHEMA_VERSION {
            return Err(SummaryError::Version {
                path: path.to_path_buf(),
                found,
            });
        }
        let located = |e: serde_path_to_error::Error<serde_json::Error>| {
            let at = e.path().to_string();
            let inner = e.into_inner().to_string();
            parse(if at == "." || at.is_empty() {
                inner
            } else {
                format!("{at}: {inner}")
            })
        };
        // The metrics are flattened into the top level, which hides the key path of an error
        // inside them: read them on their own first, so that a missing `solver.p99_solve_us`
        // is reported as such.
        serde_path_to_error::deserialize::<_, MetricsSummary>(value.clone()).map_err(located)?;
        serde_path_to_error::deserialize(value).map_err(located)
    }

    /// Net out-of-plane Δv over the scored window, scaled to a Julian year (m/s per year).
    pub fn out_of_plane_per_year_m_s(&self) -> f64 {
        per_year(self.metrics.delta_v_m_s.hill_net[2], self.days_scored)
    }
}

/// `value` accumulated over `days` scaled to one Julian year (NaN for an empty span).
pub fn per_year(value: f64, days: f64) -> f64 {
    if days > 0.0 {
        value * 365.25 / days
    } else {
        f64::NAN
    }
}

/// The thresholds behind [`warnings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WarningThresholds {
    /// Fraction of scored periods in which the quantizer overflowed or clipped.
    pub quantizer_periods: f64,
    /// Fraction of scored time outside the station window.
    pub station_time: f64,
    /// Fraction of scored time outside the attitude window.
    pub attitude_time: f64,
    /// Fraction of steps with solver failures or fallbacks.
    pub solver_steps: f64,
    /// Share of the planned impulse that the physics of the operating rules dropped.
    pub dropped_impulse: f64,
    /// Share of the position fixes the outlier gate rejected.
    pub rejected_fixes: f64,
    /// Ratio of a filter's mean NEES to the upper end of its consistent interval.
    pub nees_ratio: f64,
}

impl Default for WarningThresholds {
    fn default() -> Self {
        Self {
            quantizer_periods: 0.05,
            station_time: 0.01,
            attitude_time: 0.01,
            solver_steps: 0.01,
            dropped_impulse: 0.01,
            rejected_fixes: 0.01,
            nees_ratio: 2.0,
        }
    }
}

/// The health warnings of a run: plain sentences naming the figure and its threshold, empty
/// when healthy. `wheel_limit_rad_s` is the wheels' speed limit
/// (`spacecraft.wheel_max_speed_rad_s`). Among them, from the operations figures (`ops`): a
/// thruster whose yearly ignitions exceed its rated life's share (`life_use_per_year > 1`),
/// and impulse dropped by the operating rules above `th.dropped_impulse` of the plan; from the
/// navigation figures (`nav`): a filter whose mean NEES exceeds `th.nees_ratio` times the top
/// of its consistent interval (it trusts an estimate that errs more than its covariance
/// says), and a gate that rejects more than `th.rejected_fixes` of the fixes.
pub fn warnings(
    m: &MetricsSummary,
    ops: &OperationsSummary,
    nav: &geokeep_sim::navigation::NavigationSummary,
    wheel_limit_rad_s: f64,
    th: WarningThresholds,
) -> Vec<String> {
    let mut out = Vec::new();
    if let (Some(mean), Some([_, hi])) = (nav.nees_mean, nav.nees_interval) {
        if mean > th.nees_ratio * hi {
            out.push(format!(
                "the {} filter is inconsistent: its mean NEES is {mean:.2}, above {:.0}× the \
                 {hi:.2} a consistent filter stays below; its estimate errs by more than its \
                 covariance says",
                nav.estimator, th.nees_ratio
            ));
        }
    }
    if nav.fixes > 0 {
        let share = nav.outliers_rejected as f64 / nav.fixes as f64;
        if share > th.rejected_fixes {
            out.push(format!(
                "the outlier gate rejected {} of {} position fixes ({:.2} %), above the {:.2} % \
                 threshold: the filter has lost track or navigation.outlier_gate is too tight",
                nav.outliers_rejected,
                nav.fixes,
                100.0 * share,
                100.0 * th.rejected_fixes
            ));
        }
    }
    for (i, life) in ops.life_use_per_year.iter().enumerate() {
        if let Some(l) = life.filter(|&l| l > 1.0) {
            out.push(format!(
                "thruster {} starts {:.0} burns a year, {l:.2}× its rated ignitions per \
                 year (operations.rated_ignitions / operations.mission_years)",
                i + 1,
                ops.ignitions_per_day_mean[i] * 365.25,
            ));
        }
    }
    if ops.dropped_share > th.dropped_impulse {
        out.push(format!(
            "the operating rules dropped {:.3} % of the planned impulse ({:.1} N s, in \
             outages and forbidden shadow), above the {:.3} % threshold",
            100.0 * ops.dropped_share,
            ops.dropped_impulse_n_s.iter().sum::<f64>(),
            100.0 * th.dropped_impulse
        ));
    }
    let pct = |f: f64| format!("{:.3} %", 100.0 * f);
    let q = &m.quantizer_stats;
    if q.periods > 0 {
        let overflow = q.overflowed_periods as f64 / q.periods as f64;
        let clipped = q.clipped_periods as f64 / q.periods as f64;
        if overflow > th.quantizer_periods {
            out.push(format!(
                "the quantizer overflowed (on-times did not fit and were scaled) in {} of the \
                 scored periods ({} of {}), above the {} threshold",
                pct(overflow),
                q.overflowed_periods,
                q.periods,
                pct(th.quantizer_periods)
            ));
        }
        if clipped > th.quantizer_periods {
            out.push(format!(
                "the quantizer clipped a command to f_max in {} of the scored periods ({} of \
                 {}), above the {} threshold",
                pct(clipped),
                q.clipped_periods,
                q.periods,
                pct(th.quantizer_periods)
            ));
        }
        let qf = q.fallbacks as f64 / q.periods as f64;
        if qf > th.solver_steps {
            out.push(format!(
                "the quantizer fell back to a simpler rule in {} of the scored periods, above \
                 the {} threshold",
                pct(qf),
                pct(th.solver_steps)
            ));
        }
    }
    let sk = m.station_keeping.time_outside_fraction;
    if sk > th.station_time {
        out.push(format!(
            "{} of the scored time was outside the station window on the truth (max |lat| \
             {:.5}°, max |lon| {:.5}°), above the {} threshold",
            pct(sk),
            m.station_keeping.max_abs_lat_deg,
            m.station_keeping.max_abs_lon_deg,
            pct(th.station_time)
        ));
    }
    let att = m.attitude.time_outside_fraction;
    if att > th.attitude_time {
        let peak = m
            .attitude
            .max_abs_err_deg
            .iter()
            .fold(0.0_f64, |a, &b| a.max(b));
        out.push(format!(
            "{} of the scored time was outside the attitude window on the truth (peak error \
             {peak:.4}°), above the {} threshold",
            pct(att),
            pct(th.attitude_time)
        ));
    }
    let w = &m.wheels;
    if w.max_abs_speed_rad_s > wheel_limit_rad_s {
        out.push(format!(
            "the wheel speed reached {:.1} rad/s, beyond the wheels' limit of {:.1} rad/s",
            w.max_abs_speed_rad_s, wheel_limit_rad_s
        ));
    } else {
        let in_a_year = w.final_abs_speed_rad_s + w.trend_rad_s_per_day.max(0.0) * 365.25;
        if in_a_year > wheel_limit_rad_s {
            out.push(format!(
                "the wheel-speed trend of {:+.4} rad/s per day would take the wheels from {:.1} \
                 to {:.1} rad/s in a year, beyond their limit of {:.1} rad/s",
                w.trend_rad_s_per_day, w.final_abs_speed_rad_s, in_a_year, wheel_limit_rad_s
            ));
        }
    }
    let s = &m.solver;
    if s.numerical_failures > 0 {
        out.push(format!(
            "the controller's solver failed numerically in {} of the {} scored steps with no \
             plan to fall back on (zero input was applied)",
            s.numerical_failures, s.solves
        ));
    }
    if s.solves > 0 {
        let bad = (s.failures + s.fallbacks) as f64 / s.solves as f64;
        if bad > th.solver_steps {
            out.push(format!(
                "the controller's solver failed, stopped on its limit or fell back in {} of the \
                 scored steps ({} failures, {} of them stopped on the time or node limit with \
                 the best plan found, {} fallbacks of {}), above the {} threshold",
                pct(bad),
                s.failures,
                s.time_limit_hits,
                s.fallbacks,
                s.solves,
                pct(th.solver_steps)
            ));
        }
    }
    out
}

//! Thruster operations (docs/architecture.md §7): the operating rules of real electric
//! thrusters, the `[operations]` table, and what a planner is told of them each period.
//!
//! An electric thruster is not an ideal on-off valve. It is qualified for a number of
//! ignitions over its life, a burn and the pause after it have minimum lengths, it usually has
//! no power in eclipse, and it can fail. This module holds:
//!
//! - [`OperationsConfig`], the `[operations]` table: the eclipse rule, the dwell times, the
//!   daily ignition limit, the price of an ignition, the rated life and the outages. Its
//!   `Default` is the idealised thruster of the paper (no rule at all): every existing result
//!   is unchanged by it.
//! - [`Outage`], one `[[operations.outage]]` entry, and [`OperationsConfig::in_outage`] /
//!   [`OperationsConfig::known_out`], what the physics and the controller know of them.
//! - [`BurnState`], a thruster's firing history at a period's start (a burn in progress, the
//!   last switch-off, today's ignitions), and [`PlanningContext`], what the controllers are
//!   given: the usable fraction of each thruster over each step of the horizon, the dwell
//!   rules and the burn states.
//!
//! **A burn** is a maximal run of one thruster's firings whose gaps are all ≤ [`BURN_GAP_S`]
//! (1 ms): two firings of one thruster that touch, or nearly, are one burn, one ignition. This
//! is how a burn that continues across a period boundary (the last firing of one period ends
//! where the next period's first starts) stays one ignition, and how anyone can recount the
//! burns from `firings.csv`.

use crate::constants::DAY_S;
use crate::error::{require_non_negative, ConfigError, Validate};
use crate::spacecraft::N_THRUSTERS;
use serde::{Deserialize, Serialize};

/// Two firings of one thruster separated by at most this gap (s) are one burn.
pub const BURN_GAP_S: f64 = 1e-3;

/// Whether thrust is allowed while the Sun is obscured (`operations.eclipse`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EclipseRule {
    /// Thrust in any light (the paper).
    #[default]
    Allowed,
    /// No thrust while more of the Sun than `eclipse_max_obscured` is hidden.
    Forbidden,
}

/// One `[[operations.outage]]` entry: thruster `thruster` (1-based, as in `firings.csv`)
/// delivers nothing from `from_day` to `to_day` (days from the run's start; absent: to the
/// end).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outage {
    /// The thruster, 1 to 4.
    pub thruster: usize,
    /// Start of the outage (days from the run's start).
    pub from_day: f64,
    /// End of the outage (days from the run's start); absent: never.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to_day: Option<f64>,
    /// `true`: the controller knows of the outage in advance (a reserved or a known failed
    /// thruster) and plans around it over its horizon. `false`: it learns of it
    /// `detection_delay_h` after it begins, and until then plans with the thruster.
    #[serde(default = "default_true")]
    pub known_to_controller: bool,
    /// Hours after `from_day` at which an unknown outage is detected (0: at once, but not in
    /// advance). Ignored when `known_to_controller = true`.
    #[serde(default)]
    pub detection_delay_h: f64,
}

fn default_true() -> bool {
    true
}

impl Outage {
    /// 0-based thruster index.
    pub fn index(&self) -> usize {
        self.thruster - 1
    }

    /// Whether the outage holds at `t` (s from the run's start).
    pub fn holds_at(&self, t: f64) -> bool {
        t >= self.from_day * DAY_S && self.to_day.is_none_or(|d| t < d * DAY_S)
    }

    /// The time from which the controller knows of the outage (s from the run's start):
    /// `−∞` when known in advance.
    pub fn known_from(&self) -> f64 {
        if self.known_to_controller {
            f64::NEG_INFINITY
        } else {
            self.from_day * DAY_S + self.detection_delay_h * 3600.0
        }
    }
}

/// The `[operations]` table. `Default`: the idealised thruster, no rule (the paper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OperationsConfig {
    /// `"allowed"` (default) or `"forbidden"`: thrust while the Sun is obscured.
    pub eclipse: EclipseRule,
    /// The obscured fraction of the Sun above which thrust is forbidden (`eclipse =
    /// "forbidden"`) and above which `operations.shadow_on_time_s` counts, in [0, 1]. 0.2 as
    /// nyx's electric-propulsion guidance, which stops past 20 % penumbra.
    pub eclipse_max_obscured: f64,
    /// Minimum length of a burn (s; 0: none).
    pub min_on_time_s: f64,
    /// Minimum pause between two burns of one thruster (s; 0: none).
    pub min_off_time_s: f64,
    /// Most burns a thruster may start per day of the run (days from its start; 0: no limit).
    pub max_ignitions_per_day: u32,
    /// The price of one ignition in the objective of a controller that plans ignitions (the
    /// MILP MPC; same units as its cost). 0: ignitions are free.
    pub ignition_cost: f64,
    /// Ignitions each thruster is rated for over the mission (0: unrated, no life-use figure).
    pub rated_ignitions: f64,
    /// The mission's length (years), over which `rated_ignitions` are spread.
    pub mission_years: f64,
    /// Thruster outages.
    pub outage: Vec<Outage>,
}

impl Default for OperationsConfig {
    fn default() -> Self {
        Self {
            eclipse: EclipseRule::Allowed,
            eclipse_max_obscured: 0.2,
            min_on_time_s: 0.0,
            min_off_time_s: 0.0,
            max_ignitions_per_day: 0,
            ignition_cost: 0.0,
            rated_ignitions: 0.0,
            mission_years: 15.0,
            outage: Vec::new(),
        }
    }
}

impl Validate for OperationsConfig {
    /// Checks every field; errors name the field (`operations.outage[0].thruster`) and value.
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let o = self.eclipse_max_obscured;
        require_non_negative(&format!("{prefix}.eclipse_max_obscured"), o)?;
        if o > 1.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.eclipse_max_obscured"),
                o,
                "must be a fraction of the Sun in [0, 1]",
            ));
        }
        for (name, v) in [
            ("min_on_time_s", self.min_on_time_s),
            ("min_off_time_s", self.min_off_time_s),
            ("ignition_cost", self.ignition_cost),
            ("rated_ignitions", self.rated_ignitions),
        ] {
            require_non_negative(&format!("{prefix}.{name}"), v)?;
        }
        crate::error::require_positive(&format!("{prefix}.mission_years"), self.mission_years)?;
        for (k, out) in self.outage.iter().enumerate() {
            let p = format!("{prefix}.outage[{k}]");
            if !(1..=N_THRUSTERS).contains(&out.thruster) {
                return Err(ConfigError::invalid(
                    format!("{p}.thruster"),
                    out.thruster,
                    format!("must be a thruster 1 to {N_THRUSTERS} (1-based, as in firings.csv)"),
                ));
            }
            require_non_negative(&format!("{p}.from_day"), out.from_day)?;
            require_non_negative(&format!("{p}.detection_delay_h"), out.detection_delay_h)?;
            if let Some(to) = out.to_day {
                require_non_negative(&format!("{p}.to_day"), to)?;
                if to < out.from_day {
                    return Err(ConfigError::invalid(
                        format!("{p}.to_day"),
                        to,
                        format!("must be ≥ from_day = {}", out.from_day),
                    ));
                }
            }
        }
        Ok(())
    }
}

impl OperationsConfig {
    /// Whether any rule restricts when the thrusters may fire (an eclipse rule, a dwell time,
    /// a daily limit or an outage). `false` for the default: the run is the idealised one.
    pub fn restricts(&self) -> bool {
        self.eclipse == EclipseRule::Forbidden || self.has_dwell_rules() || !self.outage.is_empty()
    }

    /// Whether the planners must be told anything: a restriction ([`Self::restricts`]) or a
    /// price on ignitions. `false` for the default: the controllers get no planning context.
    pub fn informs_planners(&self) -> bool {
        self.restricts() || self.ignition_cost > 0.0
    }

    /// Whether a minimum on/off time or a daily ignition limit is set.
    pub fn has_dwell_rules(&self) -> bool {
        self.min_on_time_s > 0.0 || self.min_off_time_s > 0.0 || self.max_ignitions_per_day > 0
    }

    /// Whether thruster `i` (0-based) is out at `t` (s from the run's start): what the
    /// physics knows.
    pub fn in_outage(&self, i: usize, t: f64) -> bool {
        self.outage.iter().any(|o| o.index() == i && o.holds_at(t))
    }

    /// Whether the controller, at time `now`, believes thruster `i` to be out at `t ≥ now`:
    /// an outage known in advance, or one already detected by `now`.
    pub fn known_out(&self, i: usize, now: f64, t: f64) -> bool {
        self.outage
            .iter()
            .any(|o| o.index() == i && o.holds_at(t) && now >= o.known_from())
    }

    /// The dwell rules alone.
    pub fn dwell(&self) -> DwellRules {
        DwellRules {
            min_on_time_s: self.min_on_time_s,
            min_off_time_s: self.min_off_time_s,
            max_ignitions_per_day: self.max_ignitions_per_day,
            ignition_cost: self.ignition_cost,
        }
    }
}

/// The per-thruster dwell rules of [`OperationsConfig`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct DwellRules {
    /// Minimum burn length (s; 0: none).
    pub min_on_time_s: f64,
    /// Minimum pause between two burns (s; 0: none).
    pub min_off_time_s: f64,
    /// Most burns started per day of the run (0: no limit).
    pub max_ignitions_per_day: u32,
    /// The price of an ignition in a planner's objective.
    pub ignition_cost: f64,
}

/// One thruster's delivered firing history at a period's start `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BurnState {
    /// The thruster is firing at `t` (its last delivered firing ends within [`BURN_GAP_S`]
    /// of `t`): a firing that starts at `t` continues that burn.
    pub on: bool,
    /// Start of the burn in progress, or of the last burn (s; `−∞` if it never fired).
    pub burn_start_s: f64,
    /// End of the last burn (s; `−∞` if it never fired; meaningless while `on`).
    pub last_off_s: f64,
    /// Burns started so far in the current day of the run.
    pub ignitions_today: u32,
}

impl Default for BurnState {
    fn default() -> Self {
        Self {
            on: false,
            burn_start_s: f64::NEG_INFINITY,
            last_off_s: f64::NEG_INFINITY,
            ignitions_today: 0,
        }
    }
}

impl BurnState {
    /// Length of the burn in progress at `t` (0 when off).
    pub fn on_for(&self, t: f64) -> f64 {
        if self.on {
            t - self.burn_start_s
        } else {
            0.0
        }
    }

    /// Time since the last burn ended at `t` (∞ when on or never fired).
    pub fn off_for(&self, t: f64) -> f64 {
        if self.on {
            f64::INFINITY
        } else {
            t - self.last_off_s
        }
    }
}

/// What a controller is told of the operating rules at a period's start (in
/// `StepContext::operations` of the controllers; absent: the idealised thruster).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanningContext {
    /// Per step k of the horizon (at least the controller's horizon long) and thruster i, the
    /// fraction of the period `[t + kΔt, t + (k+1)Δt)` in which i may fire: 0 in a known
    /// outage, the sunlit share under a forbidden eclipse (forecast from the same ephemeris
    /// on the nominal orbit), 1 otherwise.
    pub usable: Vec<[f64; N_THRUSTERS]>,
    /// The dwell rules and the price of an ignition.
    pub dwell: DwellRules,
    /// Each thruster's firing history at the period's start.
    pub burns: [BurnState; N_THRUSTERS],
    /// Start of the current day of the run (s), against which `ignitions_today` counts.
    pub day_start_s: f64,
}

impl PlanningContext {
    /// No restriction over `steps` steps: what an idealised thruster is told.
    pub fn unrestricted(steps: usize) -> Self {
        Self {
            usable: vec![[1.0; N_THRUSTERS]; steps],
            dwell: DwellRules::default(),
            burns: [BurnState::default(); N_THRUSTERS],
            day_start_s: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outage(thruster: usize, from_day: f64, to_day: Option<f64>) -> Outage {
        Outage {
            thruster,
            from_day,
            to_day,
            known_to_controller: true,
            detection_delay_h: 0.0,
        }
    }

    #[test]
    fn the_default_restricts_nothing() {
        let c = OperationsConfig::default();
        assert!(!c.restricts());
        assert!(c.validate("operations").is_ok());
        assert!(!c.in_outage(0, 1e9));
    }

    #[test]
    fn bad_values_name_the_field_and_the_value() {
        let cases: Vec<(OperationsConfig, &str)> = vec![
            (
                OperationsConfig {
                    outage: vec![outage(0, 1.0, None)],
                    ..Default::default()
                },
                "operations.outage[0].thruster = 0",
            ),
            (
                OperationsConfig {
                    outage: vec![outage(1, 1.0, None), outage(5, 1.0, None)],
                    ..Default::default()
                },
                "operations.outage[1].thruster = 5",
            ),
            (
                OperationsConfig {
                    outage: vec![outage(2, 10.0, Some(5.0))],
                    ..Default::default()
                },
                "operations.outage[0].to_day = 5",
            ),
            (
                OperationsConfig {
                    min_on_time_s: -1.0,
                    ..Default::default()
                },
                "operations.min_on_time_s = -1",
            ),
            (
                OperationsConfig {
                    eclipse_max_obscured: 1.5,
                    ..Default::default()
                },
                "operations.eclipse_max_obscured = 1.5",
            ),
            (
                OperationsConfig {
                    outage: vec![Outage {
                        detection_delay_h: -2.0,
                        ..outage(1, 0.0, None)
                    }],
                    ..Default::default()
                },
                "operations.outage[0].detection_delay_h = -2",
            ),
        ];
        for (c, want) in cases {
            let e = c.validate("operations").unwrap_err().to_string();
            assert!(e.starts_with(want), "{e} does not start with {want}");
        }
    }

    #[test]
    fn outages_hold_in_their_days_and_are_known_when_detected() {
        let mut o = outage(1, 30.0, Some(40.0));
        let c = OperationsConfig {
            outage: vec![o.clone()],
            ..Default::default()
        };
        assert!(!c.in_outage(0, 29.9 * DAY_S));
        assert!(c.in_outage(0, 30.0 * DAY_S));
        assert!(!c.in_outage(0, 40.0 * DAY_S));
        assert!(!c.in_outage(1, 35.0 * DAY_S));
        // Known in advance: the controller plans around it from the start.
        assert!(c.known_out(0, 0.0, 31.0 * DAY_S));
        o.known_to_controller = false;
        o.detection_delay_h = 24.0;
        let c = OperationsConfig {
            outage: vec![o],
            ..Default::default()
        };
        assert!(!c.known_out(0, 30.5 * DAY_S, 30.5 * DAY_S));
        assert!(c.known_out(0, 31.0 * DAY_S, 31.0 * DAY_S));
    }
}

//! The operating rules of real thrusters in the MILP MPC's plan (docs/architecture.md §6,
//! [`geokeep_model::operations`]): usable fractions as input bounds, start-up binaries, the
//! price of an ignition, the daily ignition limit and the minimum dwell times.
//!
//! **Variables.** On the binary steps k = 0 … N_b − 1 (one control period Δt each, step k
//! starting at `t + kΔt`), `b_{i,k}` is thruster i's commitment (the one-at-a-time binaries of
//! the module docs of [`super`]) and `s_{i,k} ≥ 0` its start-up. The state at the period's
//! start is known: `b_{i,−1} = 1` when thruster i's burn is in progress (`BurnState::on`), so
//! continuing it is not an ignition. A thruster committed in consecutive periods continues one
//! burn across the boundary (the quantizer downstream arranges that).
//!
//! ```text
//! u_{i,k} ≤ ū_{i,k} f_max b_{i,k}     ū = usable[k][i] (0: b_{i,k} = 0)          (k < N_b)
//! 0 ≤ u_{i,k} ≤ ū_{i,k} f_max                                                    (k ≥ N_b)
//! s_{i,k} ≥ b_{i,k} − b_{i,k−1},  s_{i,k} ≥ 0                                     (start-ups)
//! J = J_QP + c_ign Σ_{i,k} s_{i,k}                                                (objective)
//! Σ_{k ∈ day d} s_{i,k} ≤ L − n_i  (d = 0),  ≤ L  (d ≥ 1)                          (L > 0)
//! b_{i,τ} ≥ s_{i,k}                  τ = k … min(k + U, N_b) − 1                  (min on)
//! b_{i,τ} ≤ 1 − b_{i,k−1} + b_{i,k}  τ = k … min(k + D, N_b) − 1                  (min off)
//! b_{i,k} = 1   for t + kΔt < t_start,i + T_on     (a burn in progress, on at t)
//! b_{i,k} = 0   for t + kΔt < t_off,i + T_off      (off at t)
//! b_{i,k} = 0   for k in day 0 when n_i ≥ L         (off at t)
//! ```
//!
//! with c_ign = `ignition_cost`, L = `max_ignitions_per_day`, n_i = `ignitions_today`, day d
//! the steps with `⌊(t + kΔt − day_start)/86 400 s⌋ = d`, U = ⌈T_on/Δt⌉ and D = ⌈T_off/Δt⌉
//! periods (T_on = `min_on_time_s`, T_off = `min_off_time_s`; with T ≤ Δt the period-level
//! constraint is empty and the quantizer handles the dwell inside the period), `t_start` the
//! start of the burn in progress and `t_off` the end of the last burn. The forced-on steps of
//! a burn in progress stop at the first step in which the thruster is not usable (the burn
//! then ends by force), and at most one thruster is forced on per step (the lowest index). The
//! forced-off facts (min off since the last burn, the daily limit already reached) hold over
//! the whole horizon, so they also bound the hull tail's inputs; the dwell rules and the price
//! of the ignitions apply to the binary steps only.
//!
//! **On `bnb`** the rules are an [`AssignmentRules`] over the sequence of each binary step's
//! [`Choice`] (`Only(i)`: b_{i,k} = 1, `Off`: all zero). [`PlanRules::bound`] counts the
//! ignitions forced by the fixed choices: per thruster, every fixed `Only(i)` whose preceding
//! fixed step (or the start) has i off needs a start-up somewhere in between; it is counted
//! against a day only when that whole interval lies in one day. It rejects fixed choices that
//! already break a rule (a forbidden or a forced step, a daily count over L, an ignition at a
//! known step followed within U steps by a fixed off, a switch-off at a known step followed
//! within D steps by a fixed on). On a complete assignment the count is exact and every rule
//! is checked, so the bound is the cost there. On **`highs`** the rows above are added as
//! they stand, with `s` continuous (it takes `max(0, b_k − b_{k−1})` at an optimum with
//! c_ign > 0, and any value between that and 1 otherwise, which leaves every row valid).

use geokeep_model::constants::DAY_S;
use geokeep_model::operations::PlanningContext;
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::bnb::{AssignmentRules, Choice};

/// Periods of a dwell time `t_s` over periods of `dt` (⌈t_s/Δt⌉, at least 1).
fn periods(t_s: f64, dt: f64) -> usize {
    if t_s <= dt {
        1
    } else {
        // A relative tolerance keeps an exact multiple (7200 s over 3600 s) at 2.
        ((t_s / dt) * (1.0 - 1e-12)).ceil() as usize
    }
}

/// The operating rules of one step's plan (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRules {
    /// Binary steps N_b.
    pub nb: usize,
    /// Price of one ignition (cost units).
    pub ignition_cost: f64,
    /// Most ignitions per thruster and day (0: no limit).
    pub max_per_day: u32,
    /// Ignitions of each thruster so far today.
    pub ignitions_today: [u32; N_THRUSTERS],
    /// Which thrusters are firing at the period's start (b_{i,−1}).
    pub initially_on: [bool; N_THRUSTERS],
    /// Minimum burn length U in periods (1: no period-level rule).
    pub min_up: usize,
    /// Minimum pause D in periods (1: no period-level rule).
    pub min_down: usize,
    /// The day of each binary step (0: the current day of the run).
    pub day: Vec<usize>,
    /// Per step of the whole horizon, thrusters that may not fire (usable 0, min off since the
    /// last burn, the daily limit already reached).
    pub forbidden: Vec<[bool; N_THRUSTERS]>,
    /// Per binary step, the thruster a burn in progress keeps on (min on not yet reached).
    pub forced: Vec<Option<usize>>,
}

impl PlanRules {
    /// The rules of the period starting at `t` (s) with control period `dt` (s), over a
    /// horizon of `n` steps of which `nb` are binary.
    pub fn new(p: &PlanningContext, t: f64, dt: f64, n: usize, nb: usize) -> Self {
        let d = &p.dwell;
        let start = |k: usize| t + k as f64 * dt;
        let day_of = |k: usize| {
            let v = ((start(k) - p.day_start_s) / DAY_S).floor();
            if v > 0.0 {
                v as usize
            } else {
                0
            }
        };
        let limit = d.max_ignitions_per_day;
        let forbidden: Vec<[bool; N_THRUSTERS]> = (0..n)
            .map(|k| {
                std::array::from_fn(|i| {
                    let b = &p.burns[i];
                    let usable = p.usable.get(k).map_or(1.0, |u| u[i]);
                    usable <= 0.0
                        || (!b.on
                            && (start(k) < b.last_off_s + d.min_off_time_s
                                || (limit > 0 && b.ignitions_today >= limit && day_of(k) == 0)))
                })
            })
            .collect();
        let mut forced = vec![None; nb];
        for (i, b) in p.burns.iter().enumerate() {
            if !b.on {
                continue;
            }
            for (k, f) in forced.iter_mut().enumerate() {
                if start(k) >= b.burn_start_s + d.min_on_time_s || forbidden[k][i] {
                    break;
                }
                if f.is_none() {
                    *f = Some(i);
                }
            }
        }
        Self {
            nb,
            ignition_cost: d.ignition_cost,
            max_per_day: limit,
            ignitions_today: std::array::from_fn(|i| p.burns[i].ignitions_today),
            initially_on: std::array::from_fn(|i| p.burns[i].on),
            min_up: periods(d.min_on_time_s, dt),
            min_down: periods(d.min_off_time_s, dt),
            day: (0..nb).map(day_of).collect(),
            forbidden,
            forced,
        }
    }

    /// Whether the rules can change a plan: a price of an ignition, a daily limit or a dwell
    /// time. Without them only the usable fractions (input bounds) apply.
    pub fn has_dwell(p: &PlanningContext) -> bool {
        let d = &p.dwell;
        d.ignition_cost > 0.0
            || d.max_ignitions_per_day > 0
            || d.min_on_time_s > 0.0
            || d.min_off_time_s > 0.0
    }

    /// The usable fractions of the horizon with the forbidden steps at 0 (the input bounds of
    /// the QP).
    pub fn input_limits(&self, p: &PlanningContext) -> Vec<[f64; N_THRUSTERS]> {
        self.forbidden
            .iter()
            .enumerate()
            .map(|(k, f)| {
                std::array::from_fn(|i| {
                    if f[i] {
                        0.0
                    } else {
                        p.usable.get(k).map_or(1.0, |u| u[i]).clamp(0.0, 1.0)
                    }
                })
            })
            .collect()
    }

    /// The choices fixed from the start: the forced steps of a burn in progress.
    pub fn root_choices(&self) -> Vec<Choice> {
        self.forced
            .iter()
            .map(|f| f.map_or(Choice::Free, Choice::Only))
            .collect()
    }

    /// The ignitions of each thruster that a complete assignment plans (an `Only(i)` after a
    /// step, or a start, with i off).
    pub fn ignitions(&self, choices: &[Choice]) -> [u32; N_THRUSTERS] {
        std::array::from_fn(|i| {
            let mut prev = self.initially_on[i];
            let mut n = 0;
            for &c in choices {
                let on = c == Choice::Only(i);
                n += u32::from(on && !prev);
                prev = on;
            }
            n
        })
    }

    /// The forced ignitions of the fixed choices (all of them on a complete assignment), or
    /// `None` when the fixed choices break a rule (module docs).
    fn forced_ignitions(&self, choices: &[Choice]) -> Option<u32> {
        let nb = self.nb.min(choices.len());
        for (k, &c) in choices.iter().enumerate().take(nb) {
            if let Choice::Only(i) = c {
                if self.forbidden[k][i] {
                    return None;
                }
            }
            if let Some(f) = self.forced[k] {
                if c != Choice::Free && c != Choice::Only(f) {
                    return None;
                }
            }
        }
        let mut total = 0;
        for i in 0..N_THRUSTERS {
            // Known states: Some(on) for fixed steps; index 0 is the start (k = −1).
            let state = |k: usize| -> Option<bool> {
                match choices[k] {
                    Choice::Free => None,
                    c => Some(c == Choice::Only(i)),
                }
            };
            let mut per_day = [0u32; 2];
            let mut later_days = std::collections::BTreeMap::<usize, u32>::new();
            // The last known state before k, with its step (None: the start).
            let mut last: (Option<usize>, bool) = (None, self.initially_on[i]);
            for k in 0..nb {
                let Some(on) = state(k) else {
                    continue;
                };
                let adjacent = last.0.map_or(k == 0, |j| j + 1 == k);
                if on && !last.1 {
                    total += 1;
                    // The start-up lies in (last, k]: one day only if both ends share it.
                    let first = last.0.map_or(0, |j| j + 1);
                    if self.day[first] == self.day[k] {
                        match self.day[k] {
                            0 => per_day[0] += 1,
                            d => *later_days.entry(d).or_default() += 1,
                        }
                    }
                    if adjacent && self.min_up > 1 {
                        // An ignition at k: on through k + U − 1.
                        let end = (k + self.min_up).min(nb);
                        if (k + 1..end).any(|j| state(j) == Some(false)) {
                            return None;
                        }
                    }
                }
                if !on && last.1 && adjacent && self.min_down > 1 {
                    // A switch-off at k: off through k + D − 1.
                    let end = (k + self.min_down).min(nb);
                    if (k + 1..end).any(|j| state(j) == Some(true)) {
                        return None;
                    }
                }
                last = (Some(k), on);
            }
            per_day[1] = later_days.values().copied().max().unwrap_or(0);
            if self.max_per_day > 0
                && (per_day[0] + self.ignitions_today[i] > self.max_per_day
                    || per_day[1] > self.max_per_day)
            {
                return None;
            }
        }
        Some(total)
    }
}

impl AssignmentRules for PlanRules {
    fn bound(&self, choices: &[Choice]) -> Option<f64> {
        self.forced_ignitions(choices)
            .map(|n| self.ignition_cost * f64::from(n))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geokeep_model::operations::{BurnState, DwellRules};

    fn ctx(dwell: DwellRules, burns: [BurnState; N_THRUSTERS]) -> PlanningContext {
        PlanningContext {
            usable: vec![[1.0; N_THRUSTERS]; 15],
            dwell,
            burns,
            day_start_s: 0.0,
        }
    }

    #[test]
    fn dwell_times_become_whole_periods() {
        assert_eq!(periods(0.0, 3600.0), 1);
        assert_eq!(periods(3600.0, 3600.0), 1);
        assert_eq!(periods(3601.0, 3600.0), 2);
        assert_eq!(periods(7200.0, 3600.0), 2);
    }

    #[test]
    fn the_bound_counts_forced_ignitions_and_is_the_cost_on_complete_assignments() {
        let r = PlanRules::new(
            &ctx(
                DwellRules {
                    ignition_cost: 2.0,
                    ..DwellRules::default()
                },
                [BurnState::default(); N_THRUSTERS],
            ),
            0.0,
            3600.0,
            15,
            4,
        );
        use Choice::*;
        // Thruster 0 on at step 1 and 3 with a free step between: one start-up forced.
        assert_eq!(r.bound(&[Free, Only(0), Free, Only(0)]), Some(2.0));
        // Off between them: two.
        assert_eq!(r.bound(&[Free, Only(0), Off, Only(0)]), Some(4.0));
        assert_eq!(r.bound(&[Off, Only(0), Off, Only(0)]), Some(4.0));
        assert_eq!(r.ignitions(&[Off, Only(0), Off, Only(0)]), [2, 0, 0, 0]);
        assert_eq!(r.bound(&[Only(1), Only(0), Only(0), Only(2)]), Some(6.0));
    }

    #[test]
    fn fixed_choices_that_break_a_rule_have_no_bound() {
        let burns = [
            BurnState {
                on: true,
                burn_start_s: -1800.0,
                last_off_s: f64::NEG_INFINITY,
                ignitions_today: 1,
            },
            BurnState {
                on: false,
                burn_start_s: -9000.0,
                last_off_s: -3600.0,
                ignitions_today: 2,
            },
            BurnState::default(),
            BurnState::default(),
        ];
        let r = PlanRules::new(
            &ctx(
                DwellRules {
                    min_on_time_s: 7200.0,
                    min_off_time_s: 10_800.0,
                    max_ignitions_per_day: 2,
                    ignition_cost: 0.0,
                },
                burns,
            ),
            0.0,
            3600.0,
            15,
            6,
        );
        use Choice::*;
        // Thruster 0: on 1800 s of 7200 s, so forced on in steps 0 and 1 (start < 5400 s).
        assert_eq!(r.forced, vec![Some(0), Some(0), None, None, None, None]);
        assert_eq!(r.bound(&[Off, Free, Free, Free, Free, Free]), None);
        // Thruster 1 off since −3600 s: 10 800 s of pause, so not before 7200 s (step 2), and
        // it has used its two ignitions today: no start today at all.
        assert!(r.forbidden[0][1] && r.forbidden[5][1]);
        assert!(!r.forbidden[0][2]);
        // A planned burn of thruster 2 lasts 2 periods, then 3 off.
        let base = [Only(0), Only(0)];
        let with = |tail: &[Choice]| [&base[..], tail].concat();
        assert_eq!(r.bound(&with(&[Only(2), Off, Free, Free])), None);
        assert_eq!(r.bound(&with(&[Only(2), Only(2), Off, Only(2)])), None);
        assert_eq!(r.bound(&with(&[Only(2), Only(2), Off, Off])), Some(0.0));
        // Daily limit 2: a third start-up of thruster 2 today is rejected.
        let r3 = PlanRules {
            min_up: 1,
            min_down: 1,
            ..r.clone()
        };
        assert_eq!(r3.bound(&with(&[Only(2), Off, Only(2), Off])), Some(0.0));
        let r1 = PlanRules {
            ignitions_today: [0, 0, 1, 0],
            ..r3
        };
        assert_eq!(r1.bound(&with(&[Only(2), Off, Only(2), Off])), None);
    }
}

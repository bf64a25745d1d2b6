//! Quantizing under the operating rules (docs/architecture.md §7,
//! [`geokeep_model::operations`]): any quantizer, fitted to the period's usable time and held
//! to the dwell rules.
//!
//! [`schedule_within`] wraps a [`Quantizer`]:
//!
//! 1. **Outages.** A thruster the spacecraft knows to be out gets no command.
//! 2. **The usable windows** (the sunlit part of a period under a forbidden eclipse). The
//!    quantizer is asked for the same impulse over the usable time `L < Δt`, i.e. for
//!    `u Δt / L` over a period of length `L`, and its schedule is mapped in order onto the
//!    windows: the time axis of `[t0, t0 + L]` is laid over the windows one after another, so a
//!    firing that crosses a window's end continues at the next window's start. With the whole
//!    period usable the quantizer is called exactly as without rules.
//! 3. **The dwell rules**, per thruster and across period boundaries, on [`BurnState`] (a burn is
//!    a run of firings with gaps ≤ [`BURN_GAP_S`]):
//!    - a burn in progress that is shorter than `min_on_time_s` continues from the period's
//!      start until it reaches it (at the gimbal angle of its last firing);
//!    - a burn that ends in the period shorter than `min_on_time_s` is lengthened to it, within
//!      its window; if it cannot be (the window or the period ends first) and it started in
//!      this period, it is dropped (counted in `below_min_on_time`);
//!    - a new burn that would start less than `min_off_time_s` after the last one ended starts
//!      when the pause is over, or is dropped if nothing is left of it;
//!    - a new burn beyond `max_ignitions_per_day` in the current day of the run is dropped.
//!
//!    A burn that reaches the period's end is left open: the next period continues it when
//!    its first firing of that thruster starts at the period's start.

use crate::{Quantized, Quantizer, QuantizerError};
use geokeep_model::firing::FiringSchedule;
use geokeep_model::linear::InputVector;
use geokeep_model::operations::{BurnState, DwellRules, BURN_GAP_S};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::Firing;

/// What the operating rules allow in one period `[t0, t0 + dt]`.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodRules {
    /// The windows `(start, end)` of the period in which any thruster may fire, sorted and
    /// disjoint (the whole period without a forbidden shadow).
    pub windows: Vec<(f64, f64)>,
    /// Thrusters known to be out: they get no command.
    pub out: [bool; N_THRUSTERS],
    /// The dwell rules.
    pub dwell: DwellRules,
    /// Each thruster's burn at the period's start.
    pub burns: [BurnState; N_THRUSTERS],
    /// Start of the current day of the run (s).
    pub day_start_s: f64,
}

impl PeriodRules {
    /// No rule over `[t0, t0 + dt]`.
    pub fn unrestricted(t0: f64, dt: f64) -> Self {
        Self {
            windows: vec![(t0, t0 + dt)],
            out: [false; N_THRUSTERS],
            dwell: DwellRules::default(),
            burns: [BurnState::default(); N_THRUSTERS],
            day_start_s: 0.0,
        }
    }
}

/// The guard's memory between periods: the gimbal angle and thrust of each thruster's last
/// firing (for a burn continued to its minimum on-time).
#[derive(Debug, Clone, Default)]
pub struct DwellGuard {
    last: [Option<(f64, f64)>; N_THRUSTERS],
}

/// The schedule of `quantizer` for `u` over `[t0, t0 + dt]` under `rules` (module docs).
pub fn schedule_within(
    quantizer: &mut dyn Quantizer,
    guard: &mut DwellGuard,
    u: &InputVector,
    t0: f64,
    dt: f64,
    rules: &PeriodRules,
) -> Result<Quantized, QuantizerError> {
    let mut u = *u;
    for (i, &out) in rules.out.iter().enumerate() {
        if out {
            u[2 * i] = 0.0;
            u[2 * i + 1] = 0.0;
        }
    }
    let usable: f64 = rules.windows.iter().map(|(a, b)| (b - a).max(0.0)).sum();
    let whole = rules.windows.len() == 1 && rules.windows[0] == (t0, t0 + dt);
    let mut q = if whole {
        quantizer.schedule(&u, t0, dt)?
    } else if usable < 1e-3 {
        Quantized {
            schedule: FiringSchedule::off(t0, dt),
            stats: Default::default(),
        }
    } else {
        let mut q = quantizer.schedule(&(u * (dt / usable)), t0, usable)?;
        q.schedule = warp(&q.schedule, t0, dt, &rules.windows);
        q
    };
    let d = &rules.dwell;
    if d.min_on_time_s > 0.0 || d.min_off_time_s > 0.0 || d.max_ignitions_per_day > 0 {
        let dropped = apply_dwell(&mut q.schedule, guard, rules);
        q.stats.below_min_on_time += dropped;
    }
    for f in &q.schedule.firings {
        guard.last[f.thruster] = Some((f.gamma, f.thrust));
    }
    Ok(q)
}

/// Lays the schedule of `[t0, t0 + L]` over the windows in order (module docs).
fn warp(s: &FiringSchedule, t0: f64, dt: f64, windows: &[(f64, f64)]) -> FiringSchedule {
    // Cumulative usable time at each window's start.
    let mut starts = Vec::with_capacity(windows.len());
    let mut acc = 0.0;
    for &(a, b) in windows {
        starts.push(acc);
        acc += b - a;
    }
    let mut firings = Vec::new();
    for f in &s.firings {
        let (v0, v1) = (f.t_on - t0, f.t_off - t0);
        for (k, &(a, b)) in windows.iter().enumerate() {
            let (w0, w1) = (starts[k], starts[k] + (b - a));
            let (s0, s1) = (v0.max(w0), v1.min(w1));
            if s1 > s0 {
                firings.push(Firing {
                    t_on: a + (s0 - w0),
                    t_off: a + (s1 - w0),
                    ..*f
                });
            }
        }
    }
    firings.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
    FiringSchedule { t0, dt, firings }
}

/// The window containing `t`, or the period itself.
fn window_of(windows: &[(f64, f64)], t: f64, t0: f64, dt: f64) -> (f64, f64) {
    windows
        .iter()
        .copied()
        .find(|&(a, b)| t >= a - BURN_GAP_S && t <= b + BURN_GAP_S)
        .unwrap_or((t0, t0 + dt))
}

/// Holds the schedule to the dwell rules (module docs); returns the number of burns dropped
/// for their minimum on-time.
fn apply_dwell(s: &mut FiringSchedule, guard: &DwellGuard, rules: &PeriodRules) -> u32 {
    let (t0, dt) = (s.t0, s.dt);
    let t_end = t0 + dt;
    let d = &rules.dwell;
    let mut dropped_short = 0;
    let mut out: Vec<Firing> = Vec::with_capacity(s.firings.len() + N_THRUSTERS);
    for i in 0..N_THRUSTERS {
        let mut mine: Vec<Firing> = s
            .firings
            .iter()
            .filter(|f| f.thruster == i && f.t_off > f.t_on)
            .copied()
            .collect();
        mine.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
        let st = rules.burns[i];
        // A burn in progress below its minimum on-time continues from the period's start.
        if st.on && d.min_on_time_s > 0.0 && !rules.out[i] {
            let need = (st.burn_start_s + d.min_on_time_s).min(t_end);
            let (a, b) = window_of(&rules.windows, t0, t0, dt);
            let starts_usable = a <= t0 + BURN_GAP_S;
            if need > t0 && starts_usable {
                let need = need.min(b);
                match mine.first_mut() {
                    Some(f) if f.t_on <= t0 + BURN_GAP_S => f.t_off = f.t_off.max(need),
                    _ => {
                        if let Some((gamma, thrust)) = guard.last[i] {
                            mine.insert(
                                0,
                                Firing {
                                    thruster: i,
                                    t_on: t0,
                                    t_off: need,
                                    gamma,
                                    thrust,
                                },
                            );
                        }
                    }
                }
            }
        }
        // Group into burns.
        let mut burns: Vec<Vec<Firing>> = Vec::new();
        for f in mine {
            match burns.last_mut() {
                Some(b)
                    if f.t_on - b.last().map_or(f64::NEG_INFINITY, |l| l.t_off) <= BURN_GAP_S =>
                {
                    b.push(f)
                }
                _ => burns.push(vec![f]),
            }
        }
        let mut on = st.on;
        let mut burn_start = st.burn_start_s;
        let mut last_off = st.last_off_s;
        let mut prev_end = if st.on { t0 } else { f64::NEG_INFINITY };
        let mut today = st.ignitions_today;
        let mut day_start = rules.day_start_s;
        for mut b in burns {
            // Overlaps left by a lengthened burn: cut this one to start after it.
            b.retain_mut(|f| {
                f.t_on = f.t_on.max(prev_end.min(f.t_off));
                f.t_off > f.t_on
            });
            let Some(first) = b.first() else { continue };
            let continues = on && first.t_on - prev_end <= BURN_GAP_S;
            let mut counted = false;
            if !continues {
                while first.t_on >= day_start + 86_400.0 {
                    day_start += 86_400.0;
                    today = 0;
                }
                if d.max_ignitions_per_day > 0 && today >= d.max_ignitions_per_day {
                    continue;
                }
                if d.min_off_time_s > 0.0 {
                    let earliest = last_off + d.min_off_time_s;
                    b.retain_mut(|f| {
                        f.t_on = f.t_on.max(earliest.min(f.t_off));
                        f.t_off > f.t_on
                    });
                }
                let Some(first) = b.first() else { continue };
                burn_start = first.t_on;
                today += 1;
                counted = true;
            }
            let end = b.last().map_or(t0, |l| l.t_off);
            let mut closes = end < t_end - BURN_GAP_S;
            if closes && d.min_on_time_s > 0.0 && end - burn_start < d.min_on_time_s {
                let need = burn_start + d.min_on_time_s;
                let (_, w_end) = window_of(&rules.windows, end, t0, dt);
                let reach = need.min(w_end).min(t_end);
                if reach + BURN_GAP_S >= need || (reach >= t_end - BURN_GAP_S) || !counted {
                    if let Some(l) = b.last_mut() {
                        l.t_off = reach;
                    }
                    closes = reach < t_end - BURN_GAP_S;
                } else {
                    // Too short and cannot be lengthened: not ignited at all.
                    today -= 1;
                    dropped_short += 1;
                    continue;
                }
            }
            let end = b.last().map_or(t0, |l| l.t_off);
            prev_end = end;
            on = !closes;
            if closes {
                last_off = end;
            }
            out.extend(b);
        }
    }
    out.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
    s.firings = out;
    dropped_short
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::QuantizerStats;

    /// Replays a fixed schedule (relative to the period's start), scaled to the period.
    struct Fixed(Vec<(usize, f64, f64)>);

    impl Quantizer for Fixed {
        fn name(&self) -> &str {
            "fixed"
        }
        fn schedule(
            &mut self,
            _u: &InputVector,
            t0: f64,
            dt: f64,
        ) -> Result<Quantized, QuantizerError> {
            let firings = self
                .0
                .iter()
                .map(|&(thruster, a, b)| Firing {
                    thruster,
                    t_on: t0 + a * dt,
                    t_off: t0 + b * dt,
                    gamma: 0.5,
                    thrust: 0.1,
                })
                .collect();
            Ok(Quantized {
                schedule: FiringSchedule { t0, dt, firings },
                stats: QuantizerStats::default(),
            })
        }
    }

    /// The schedule of `q` for a zero command over the period `[0, 3600]` under `r`.
    fn within(q: &mut Fixed, guard: &mut DwellGuard, r: &PeriodRules) -> FiringSchedule {
        schedule_within(q, guard, &InputVector::zeros(), 0.0, 3600.0, r)
            .unwrap()
            .schedule
    }

    fn rules(dwell: DwellRules) -> PeriodRules {
        PeriodRules {
            dwell,
            ..PeriodRules::unrestricted(0.0, 3600.0)
        }
    }

    #[test]
    fn a_schedule_is_laid_over_the_sunlit_windows() {
        let mut q = Fixed(vec![(0, 0.0, 0.75)]);
        let r = PeriodRules {
            windows: vec![(0.0, 1000.0), (2000.0, 3600.0)],
            ..PeriodRules::unrestricted(0.0, 3600.0)
        };
        let s = within(&mut q, &mut DwellGuard::default(), &r);
        // 0.75 of the 2600 s usable: 1950 s, 1000 before the shadow and 950 after it.
        assert_eq!(s.firings.len(), 2);
        assert_eq!((s.firings[0].t_on, s.firings[0].t_off), (0.0, 1000.0));
        assert!((s.firings[1].t_on - 2000.0).abs() < 1e-9);
        assert!((s.firings[1].t_off - 2950.0).abs() < 1e-9);
    }

    #[test]
    fn short_burns_are_lengthened_and_pauses_kept() {
        let dwell = DwellRules {
            min_on_time_s: 300.0,
            min_off_time_s: 600.0,
            ..DwellRules::default()
        };
        // Thruster 1: 36 s at the start (lengthened to 300 s), 36 s at 900 s (after a pause of
        // 600 s, kept, lengthened), then 360 s from 1620 s, which would start 420 s after the
        // second: it starts at 1800 s and is lengthened to 300 s.
        let mut q = Fixed(vec![(0, 0.0, 0.01), (0, 0.25, 0.26), (0, 0.45, 0.55)]);
        let s = within(&mut q, &mut DwellGuard::default(), &rules(dwell));
        let f: Vec<(f64, f64)> = s.firings.iter().map(|f| (f.t_on, f.t_off)).collect();
        let want = [(0.0, 300.0), (900.0, 1200.0), (1800.0, 2100.0)];
        assert_eq!(f.len(), 3, "{f:?}");
        for (g, w) in f.iter().zip(want) {
            assert!(
                (g.0 - w.0).abs() < 1e-9 && (g.1 - w.1).abs() < 1e-9,
                "{f:?}"
            );
        }
    }

    #[test]
    fn a_burn_in_progress_continues_to_its_minimum_on_time() {
        let dwell = DwellRules {
            min_on_time_s: 900.0,
            ..DwellRules::default()
        };
        let mut r = rules(dwell);
        r.burns[2] = BurnState {
            on: true,
            burn_start_s: -300.0,
            last_off_s: -5000.0,
            ignitions_today: 1,
        };
        let mut guard = DwellGuard::default();
        guard.last[2] = Some((0.25, 0.1));
        let mut q = Fixed(vec![]);
        let s = schedule_within(&mut q, &mut guard, &InputVector::zeros(), 0.0, 3600.0, &r)
            .unwrap()
            .schedule;
        assert_eq!(s.firings.len(), 1);
        let f = s.firings[0];
        assert_eq!(
            (f.thruster, f.t_on, f.t_off, f.gamma),
            (2, 0.0, 600.0, 0.25)
        );
    }

    #[test]
    fn the_daily_limit_drops_new_burns_not_continuations() {
        let dwell = DwellRules {
            max_ignitions_per_day: 2,
            ..DwellRules::default()
        };
        let mut r = rules(dwell);
        r.burns[0] = BurnState {
            on: true,
            burn_start_s: -100.0,
            last_off_s: -1000.0,
            ignitions_today: 1,
        };
        let mut q = Fixed(vec![(0, 0.0, 0.1), (0, 0.3, 0.4), (0, 0.6, 0.7)]);
        let s = within(&mut q, &mut DwellGuard::default(), &r);
        // The continuation and one new burn (the second of the day); the third is dropped.
        assert_eq!(s.firings.len(), 2);
        assert!((s.firings[1].t_on - 1080.0).abs() < 1e-9);
    }

    #[test]
    fn without_rules_the_quantizer_is_called_as_it_is() {
        let mut q = Fixed(vec![(1, 0.1, 0.2)]);
        let plain = q.schedule(&InputVector::zeros(), 0.0, 3600.0).unwrap();
        let r = PeriodRules::unrestricted(0.0, 3600.0);
        let within = schedule_within(
            &mut q,
            &mut DwellGuard::default(),
            &InputVector::zeros(),
            0.0,
            3600.0,
            &r,
        )
        .unwrap();
        assert_eq!(plain, within);
    }
}

//! Thruster operations in the closed loop (docs/architecture.md §8): the shadow forecast, what
//! the physics lets through, what a controller is told, and what operators count.
//!
//! - **The shadow.** The obscured fraction of the Sun is `1 − ν`, with ν the truth's conical
//!   shadow function ([`sunlit_fraction`]). Under `operations.eclipse = "forbidden"` no thrust
//!   is delivered while it exceeds `operations.eclipse_max_obscured`.
//!   - *The planners' forecast* ([`ShadowForecast`]) evaluates it on the nominal station
//!     position with the same ephemeris, samples it every [`SAMPLE_S`] and finds each crossing
//!     to 1 ms by bisection. Each forbidden interval is widened by [`PLAN_MARGIN_S`] on both
//!     sides, which covers the truth's offset from the nominal station inside its box (±0.01°
//!     along the orbit is 7.4 km, 2.4 s).
//!   - *The physics* ([`Enforcer`]) evaluates it on the truth's own orbit, propagated over
//!     the period from its state at the period's start with the thrusters off (the thrust
//!     moves it by less than 0.4 km in an hour, 0.1 s of shadow timing), and widens it by
//!     [`PHYSICS_MARGIN_S`].
//! - **The physics** cuts every delivered firing to the times its thruster may fire: never in
//!   an outage (known to the controller or not), never in a forbidden shadow. What it cuts is
//!   dropped impulse, counted per thruster ([`OperationsCounter`]).
//! - **The planners** are told the usable fraction of every thruster over every step of their
//!   horizon and each thruster's burn in progress ([`PlanningContext`]).
//! - **The count** ([`OperationsSummary`], `summary.json`'s `operations`): burns (a maximal run
//!   of one thruster's delivered firings whose gaps are ≤ [`BURN_GAP_S`], 1 ms, so that a burn
//!   continued across a period boundary is one ignition) and their figures over the scored
//!   window. A burn is counted in the window when it starts in it; `firings.csv` holds every
//!   delivered firing, so the count can be redone from it.

use crate::observer::{Observer, PeriodStart};
use geokeep_model::constants::{DAY_S, JULIAN_YEAR_S};
use geokeep_model::forces::sunlit_fraction;
use geokeep_model::operations::{
    BurnState, EclipseRule, OperationsConfig, PlanningContext, BURN_GAP_S,
};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::{Firing, TruthModel, TruthState};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// A time interval `[start, end]` (s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Start (s).
    pub start: f64,
    /// End (s).
    pub end: f64,
}

impl Interval {
    /// `[start, end]`.
    pub fn new(start: f64, end: f64) -> Self {
        Self { start, end }
    }
}

/// Sampling step of the shadow search (s): far below the shortest shadow crossing at GEO (the
/// penumbra alone lasts about 2 min).
pub const SAMPLE_S: f64 = 20.0;
/// Margin added on both sides of a forecast forbidden interval (s) for the planners.
pub const PLAN_MARGIN_S: f64 = 15.0;
/// Margin added on both sides of a forbidden interval found on the truth's orbit (s).
pub const PHYSICS_MARGIN_S: f64 = 2.0;

/// The obscured fraction of the Sun seen from `r` (inertial, m) at `t`: 0 sunlit, 1 umbra.
pub fn obscured(truth: &TruthModel, t: f64, r: &Vector3<f64>) -> f64 {
    let (sun, _) = truth.ephemeris.sun_moon(t);
    1.0 - sunlit_fraction(r, &sun)
}

/// The intervals of `[t0, t1]` where `f(t) > threshold`, each widened by `margin` and clipped
/// to `[t0, t1]`, merged, in time order. `f` is sampled every [`SAMPLE_S`] and each crossing is
/// found to 1 ms by bisection.
pub fn intervals_above(
    t0: f64,
    t1: f64,
    threshold: f64,
    margin: f64,
    mut f: impl FnMut(f64) -> f64,
) -> Vec<Interval> {
    let n = ((t1 - t0) / SAMPLE_S).ceil().max(1.0) as usize;
    let h = (t1 - t0) / n as f64;
    let mut out: Vec<Interval> = Vec::new();
    let mut prev_t = t0;
    let mut prev_above = f(t0) > threshold;
    let mut start = prev_above.then_some(t0);
    let bisect = |a: f64, b: f64, a_above: bool, f: &mut dyn FnMut(f64) -> f64| {
        let (mut lo, mut hi) = (a, b);
        while hi - lo > 1e-3 {
            let mid = 0.5 * (lo + hi);
            if (f(mid) > threshold) == a_above {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    for k in 1..=n {
        let t = if k == n { t1 } else { t0 + k as f64 * h };
        let above = f(t) > threshold;
        if above != prev_above {
            let tc = bisect(prev_t, t, prev_above, &mut f);
            if above {
                start = Some(tc);
            } else if let Some(s) = start.take() {
                out.push(Interval::new(s, tc));
            }
        }
        prev_t = t;
        prev_above = above;
    }
    if let Some(s) = start {
        out.push(Interval::new(s, t1));
    }
    let mut merged: Vec<Interval> = Vec::new();
    for iv in out {
        let iv = Interval::new((iv.start - margin).max(t0), (iv.end + margin).min(t1));
        match merged.last_mut() {
            Some(last) if iv.start <= last.end => last.end = last.end.max(iv.end),
            _ => merged.push(iv),
        }
    }
    merged
}

/// The complement of the sorted, disjoint `forbidden` in `[t0, t1]`.
pub fn complement(t0: f64, t1: f64, forbidden: &[Interval]) -> Vec<Interval> {
    let mut out = Vec::new();
    let mut t = t0;
    for iv in forbidden {
        if iv.end <= t0 || iv.start >= t1 {
            continue;
        }
        if iv.start > t {
            out.push(Interval::new(t, iv.start));
        }
        t = t.max(iv.end);
    }
    if t < t1 {
        out.push(Interval::new(t, t1));
    }
    out
}

/// The planners' shadow forecast on the nominal station position, one period at a time.
#[derive(Debug, Clone)]
pub struct ShadowForecast {
    threshold: f64,
}

impl ShadowForecast {
    /// The forecast for the threshold `eclipse_max_obscured`.
    pub fn new(threshold: f64) -> Self {
        Self { threshold }
    }

    /// The forbidden intervals of `[t0, t1]` on the nominal orbit of `truth`, widened by
    /// [`PLAN_MARGIN_S`].
    pub fn forbidden(&self, truth: &TruthModel, t0: f64, t1: f64) -> Vec<Interval> {
        // Cheap exit: a period whose nominal position stays on the day side has no shadow
        // (the shadow cone is on the night side, within R_E + 0.6 % of r of its axis).
        let night = [t0, 0.5 * (t0 + t1), t1].iter().any(|&t| {
            let (r, _) = truth.nominal.position_velocity(t);
            let (sun, _) = truth.ephemeris.sun_moon(t);
            r.dot(&sun) < 0.0
        });
        if !night {
            return Vec::new();
        }
        intervals_above(t0, t1, self.threshold, PLAN_MARGIN_S, |t| {
            let (r, _) = truth.nominal.position_velocity(t);
            obscured(truth, t, &r)
        })
    }
}

/// The physics of the operating rules: what the thrusters deliver.
#[derive(Debug, Clone)]
pub struct Enforcer {
    config: OperationsConfig,
}

impl Enforcer {
    /// The physics of `config`.
    pub fn new(config: &OperationsConfig) -> Self {
        Self {
            config: config.clone(),
        }
    }

    /// The forbidden shadow intervals of `[t0, t1]` on the truth's own orbit from `x` (the
    /// state at `t0`), widened by [`PHYSICS_MARGIN_S`]; empty when eclipses are allowed or the
    /// planners' forecast (`near`) shows no shadow within the period.
    pub fn shadow_on_truth(
        &self,
        plant: &TruthModel,
        x: &TruthState,
        t0: f64,
        t1: f64,
        near: bool,
    ) -> Vec<Interval> {
        if self.config.eclipse != EclipseRule::Forbidden || !near {
            return Vec::new();
        }
        // r(t) on a grid of SAMPLE_S / 4, linearly interpolated between (4 m at most on a
        // 5 s arc of a 42 000 km circle): the bisection reads it between grid points.
        let h = SAMPLE_S / 4.0;
        let n = ((t1 - t0) / h).ceil().max(1.0) as usize;
        let h = (t1 - t0) / n as f64;
        let mut y = *x;
        let mut path = Vec::with_capacity(n + 1);
        path.push(y.r());
        for k in 0..n {
            let (a, b) = (t0 + k as f64 * h, t0 + (k + 1) as f64 * h);
            plant.propagate_orbit_free(&mut y, a, b);
            path.push(y.r());
        }
        let r_at = |t: f64| {
            let s = ((t - t0) / h).clamp(0.0, n as f64);
            let i = (s.floor() as usize).min(n - 1);
            let w = s - i as f64;
            path[i] * (1.0 - w) + path[i + 1] * w
        };
        intervals_above(
            t0,
            t1,
            self.config.eclipse_max_obscured,
            PHYSICS_MARGIN_S,
            |t| obscured(plant, t, &r_at(t)),
        )
    }

    /// Cuts `firings` to what the thrusters deliver: nothing of a thruster in outage, nothing
    /// inside `shadow`. Returns the delivered firings and the impulse dropped per thruster (N s).
    pub fn deliver(
        &self,
        firings: &[Firing],
        shadow: &[Interval],
    ) -> (Vec<Firing>, [f64; N_THRUSTERS]) {
        let mut out = Vec::with_capacity(firings.len());
        let mut dropped = [0.0; N_THRUSTERS];
        for f in firings {
            let mut kept = 0.0;
            for iv in complement(f.t_on, f.t_off, shadow) {
                // An outage that begins or ends inside the firing is cut at its edges.
                for piece in self.outside_outages(f.thruster, iv) {
                    kept += piece.end - piece.start;
                    out.push(Firing {
                        t_on: piece.start,
                        t_off: piece.end,
                        ..*f
                    });
                }
            }
            dropped[f.thruster] += f.thrust * ((f.t_off - f.t_on) - kept).max(0.0);
        }
        out.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
        (out, dropped)
    }

    /// The parts of `iv` outside every outage of thruster `i`.
    fn outside_outages(&self, i: usize, iv: Interval) -> Vec<Interval> {
        let mut out: Vec<Interval> = self
            .config
            .outage
            .iter()
            .filter(|o| o.index() == i)
            .map(|o| {
                Interval::new(
                    o.from_day * DAY_S,
                    o.to_day.map_or(f64::INFINITY, |d| d * DAY_S),
                )
            })
            .collect();
        out.sort_by(|a, b| a.start.total_cmp(&b.start));
        complement(iv.start, iv.end, &out)
            .into_iter()
            .filter(|p| p.end > p.start)
            .collect()
    }
}

/// Each thruster's burn state, kept from the delivered firings as the run goes.
#[derive(Debug, Clone)]
pub struct BurnTracker {
    burns: [BurnState; N_THRUSTERS],
    last_end: [f64; N_THRUSTERS],
    day: i64,
}

impl Default for BurnTracker {
    fn default() -> Self {
        Self {
            burns: [BurnState::default(); N_THRUSTERS],
            last_end: [f64::NEG_INFINITY; N_THRUSTERS],
            day: 0,
        }
    }
}

impl BurnTracker {
    /// Takes in one period's delivered firings (time order), ending at `t_end`.
    pub fn advance(&mut self, firings: &[Firing], t_end: f64) {
        let mut by_start: Vec<&Firing> = firings.iter().filter(|f| f.t_off > f.t_on).collect();
        by_start.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
        for f in by_start {
            let i = f.thruster;
            let day = (f.t_on / DAY_S).floor() as i64;
            if day != self.day {
                self.day = day;
                self.burns.iter_mut().for_each(|b| b.ignitions_today = 0);
            }
            let b = &mut self.burns[i];
            if f.t_on - self.last_end[i] > BURN_GAP_S {
                // A new burn: the previous one ended at last_end.
                if self.last_end[i].is_finite() {
                    b.last_off_s = self.last_end[i];
                }
                b.burn_start_s = f.t_on;
                b.ignitions_today += 1;
            }
            self.last_end[i] = self.last_end[i].max(f.t_off);
        }
        let day = (t_end / DAY_S).floor() as i64;
        if day != self.day {
            self.day = day;
            self.burns.iter_mut().for_each(|b| b.ignitions_today = 0);
        }
        for i in 0..N_THRUSTERS {
            let on = t_end - self.last_end[i] <= BURN_GAP_S;
            self.burns[i].on = on;
            if !on && self.last_end[i].is_finite() {
                self.burns[i].last_off_s = self.last_end[i];
            }
        }
    }

    /// The burn states now.
    pub fn states(&self) -> [BurnState; N_THRUSTERS] {
        self.burns
    }

    /// Start of the current day of the run (s).
    pub fn day_start_s(&self) -> f64 {
        self.day as f64 * DAY_S
    }
}

/// The [`PlanningContext`] at `t` over `steps` periods of `dt`: usable fractions from the
/// known outages and the forecast shadow, the dwell rules and the burn states.
pub fn planning_context(
    config: &OperationsConfig,
    shadow_by_step: &[Vec<Interval>],
    t: f64,
    dt: f64,
    burns: &BurnTracker,
) -> PlanningContext {
    let usable = shadow_by_step
        .iter()
        .enumerate()
        .map(|(k, forbidden)| {
            let (a, b) = (t + k as f64 * dt, t + (k + 1) as f64 * dt);
            let dark: f64 = forbidden.iter().map(|iv| iv.end - iv.start).sum();
            let sunlit = ((b - a - dark) / (b - a)).clamp(0.0, 1.0);
            let mut row = [sunlit; N_THRUSTERS];
            for (i, r) in row.iter_mut().enumerate() {
                // A known outage over part of the step takes that part too.
                let out_share = outage_share(config, i, t, a, b);
                *r = (*r - out_share).max(0.0);
            }
            row
        })
        .collect();
    PlanningContext {
        usable,
        dwell: config.dwell(),
        burns: burns.states(),
        day_start_s: burns.day_start_s(),
    }
}

/// The share of `[a, b]` in which the controller, at `now`, believes thruster `i` out.
fn outage_share(config: &OperationsConfig, i: usize, now: f64, a: f64, b: f64) -> f64 {
    let mut out = 0.0;
    for o in config.outage.iter().filter(|o| o.index() == i) {
        if now < o.known_from() {
            continue;
        }
        let s = (o.from_day * DAY_S).max(a);
        let e = o.to_day.map_or(b, |d| (d * DAY_S).min(b));
        out += (e - s).max(0.0);
    }
    (out / (b - a)).min(1.0)
}

/// `summary.json`'s `operations` object: what operators count, per thruster, over the scored
/// window, on the delivered firing timeline (module docs for the burn definition).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OperationsSummary {
    /// Burns started in the scored window.
    pub ignitions_per_thruster: [u64; N_THRUSTERS],
    /// Ignitions per scored day, the mean.
    pub ignitions_per_day_mean: [f64; N_THRUSTERS],
    /// Ignitions per scored day, the largest day (days from the window's start).
    pub ignitions_per_day_max: [u64; N_THRUSTERS],
    /// The shortest burn started in the window (s; null without burns).
    pub shortest_burn_s: [Option<f64>; N_THRUSTERS],
    /// The shortest pause before a burn started in the window (s; null without two burns).
    pub shortest_gap_s: [Option<f64>; N_THRUSTERS],
    /// On-time in the window (s).
    pub on_time_s: [f64; N_THRUSTERS],
    /// On-time in the window while the truth's shadow hides more than
    /// `operations.eclipse_max_obscured` of the Sun (s).
    pub shadow_on_time_s: [f64; N_THRUSTERS],
    /// Yearly ignitions against `rated_ignitions / mission_years` (null when unrated).
    pub life_use_per_year: [Option<f64>; N_THRUSTERS],
    /// Impulse the physics did not deliver (outages, forbidden shadow) over the window (N s).
    pub dropped_impulse_n_s: [f64; N_THRUSTERS],
    /// Dropped impulse over the planned impulse of the window (0 to 1; 0 with no plan).
    pub dropped_share: f64,
}

/// Counts the operations figures as a run goes: the dropped and planned impulse and the
/// shadow on-time (measured on the truth's integration steps), and the burns at the end.
#[derive(Debug, Clone)]
pub struct OperationsCounter {
    /// The truth model integrated (its Sun and shadow), for the shadow meter.
    plant: Option<Arc<TruthModel>>,
    t_score: f64,
    t_end: f64,
    threshold: f64,
    rated: f64,
    years: f64,
    dropped: [f64; N_THRUSTERS],
    planned: f64,
    shadow_on: [f64; N_THRUSTERS],
    /// The last truth step inside a metered period: (t, obscured).
    last: Option<(f64, f64)>,
    /// The delivered firings of the period being metered (empty: not metered).
    metering: Vec<Firing>,
}

impl OperationsCounter {
    /// A counter over the scored window `[t_score, t_end]`; it meters no shadow until it is
    /// given the truth model ([`OperationsCounter::metering_shadow_of`]).
    pub fn new(config: &OperationsConfig, t_score: f64, t_end: f64) -> Self {
        Self {
            plant: None,
            t_score,
            t_end,
            threshold: config.eclipse_max_obscured,
            rated: config.rated_ignitions,
            years: config.mission_years,
            dropped: [0.0; N_THRUSTERS],
            planned: 0.0,
            shadow_on: [0.0; N_THRUSTERS],
            last: None,
            metering: Vec::new(),
        }
    }

    /// The counter metering the on-time in shadow of the truth `plant`.
    pub fn metering_shadow_of(mut self, plant: Arc<TruthModel>) -> Self {
        self.plant = Some(plant);
        self
    }

    /// Starts a period: its planned and dropped impulse (counted when scored) and, when the
    /// forecast finds shadow near it and something fires, the shadow meter over its truth
    /// steps, from the period's first state.
    fn begin(&mut self, p: &PeriodStart<'_>) {
        if p.scored {
            self.planned += p
                .planned
                .iter()
                .map(|f| f.thrust * (f.t_off - f.t_on))
                .sum::<f64>();
            for (total, d) in self.dropped.iter_mut().zip(p.dropped) {
                *total += d;
            }
        }
        self.metering.clear();
        self.last = None;
        let Some(plant) = &self.plant else {
            return;
        };
        if p.scored && p.near_shadow && !p.delivered.is_empty() {
            self.metering.extend_from_slice(p.delivered);
            self.last = Some((p.t, obscured(plant, p.t, &p.state.r())));
        }
    }

    /// One truth integration step (after it, at `t`): the on-time of each thruster while the
    /// obscured fraction, linear between steps, exceeds the threshold.
    #[inline]
    fn observe(&mut self, t: f64, x: &TruthState) {
        let (Some((t0, o0)), Some(plant)) = (self.last, &self.plant) else {
            return;
        };
        let o1 = obscured(plant, t, &x.r());
        self.last = Some((t, o1));
        if t <= t0 || (o0 <= self.threshold && o1 <= self.threshold) {
            return;
        }
        // The part of [t0, t] above the threshold, on the linear interpolant.
        let cross = |a: f64| t0 + (t - t0) * ((self.threshold - o0) / (a - o0));
        let span = match (o0 > self.threshold, o1 > self.threshold) {
            (true, true) => Interval::new(t0, t),
            (false, true) => Interval::new(cross(o1), t),
            (true, false) => Interval::new(t0, cross(o1)),
            (false, false) => return,
        };
        for f in &self.metering {
            let s = f.t_on.max(span.start);
            let e = f.t_off.min(span.end);
            if e > s {
                self.shadow_on[f.thruster] += e - s;
            }
        }
    }

    /// The summary over the scored window from every delivered firing of the run.
    pub fn summary(&self, firings: &[Firing]) -> OperationsSummary {
        let days = ((self.t_end - self.t_score) / DAY_S).max(0.0);
        let n_days = days.ceil().max(1.0) as usize;
        let years = (self.t_end - self.t_score) / JULIAN_YEAR_S;
        let mut s = OperationsSummary {
            ignitions_per_thruster: [0; N_THRUSTERS],
            ignitions_per_day_mean: [0.0; N_THRUSTERS],
            ignitions_per_day_max: [0; N_THRUSTERS],
            shortest_burn_s: [None; N_THRUSTERS],
            shortest_gap_s: [None; N_THRUSTERS],
            on_time_s: [0.0; N_THRUSTERS],
            shadow_on_time_s: self.shadow_on,
            life_use_per_year: [None; N_THRUSTERS],
            dropped_impulse_n_s: self.dropped,
            dropped_share: if self.planned > 0.0 {
                self.dropped.iter().sum::<f64>() / self.planned
            } else {
                0.0
            },
        };
        for (i, burns) in burns_per_thruster(firings).iter().enumerate() {
            let mut per_day = vec![0u64; n_days];
            let mut prev_end: Option<f64> = None;
            for b in burns {
                let s0 = b.start;
                if s0 >= self.t_score && s0 < self.t_end {
                    s.ignitions_per_thruster[i] += 1;
                    let d = (((s0 - self.t_score) / DAY_S) as usize).min(n_days - 1);
                    per_day[d] += 1;
                    let len = b.end - b.start;
                    s.shortest_burn_s[i] = Some(s.shortest_burn_s[i].map_or(len, |m| m.min(len)));
                    if let Some(pe) = prev_end {
                        let gap = s0 - pe;
                        s.shortest_gap_s[i] = Some(s.shortest_gap_s[i].map_or(gap, |m| m.min(gap)));
                    }
                }
                prev_end = Some(b.end);
            }
            s.ignitions_per_day_max[i] = per_day.iter().copied().max().unwrap_or(0);
            s.ignitions_per_day_mean[i] = if days > 0.0 {
                s.ignitions_per_thruster[i] as f64 / days
            } else {
                0.0
            };
            if self.rated > 0.0 && years > 0.0 {
                let per_year = s.ignitions_per_thruster[i] as f64 / years;
                s.life_use_per_year[i] = Some(per_year / (self.rated / self.years));
            }
        }
        for f in firings {
            let (a, e) = (f.t_on.max(self.t_score), f.t_off.min(self.t_end));
            if e > a {
                s.on_time_s[f.thruster] += e - a;
            }
        }
        s
    }
}

impl Observer for OperationsCounter {
    fn begin_period(&mut self, start: &PeriodStart<'_>) {
        self.begin(start);
    }

    #[inline]
    fn step(&mut self, t: f64, state: &TruthState) {
        self.observe(t, state);
    }
}

/// Every thruster's burns from a firing log (any order): maximal runs of its firings whose
/// gaps are ≤ [`BURN_GAP_S`], in time order.
pub fn burns_per_thruster(firings: &[Firing]) -> [Vec<Interval>; N_THRUSTERS] {
    let mut out: [Vec<Interval>; N_THRUSTERS] = Default::default();
    let mut sorted: Vec<&Firing> = firings.iter().filter(|f| f.t_off > f.t_on).collect();
    sorted.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
    for f in sorted {
        let burns = &mut out[f.thruster];
        match burns.last_mut() {
            Some(b) if f.t_on - b.end <= BURN_GAP_S => b.end = b.end.max(f.t_off),
            _ => burns.push(Interval::new(f.t_on, f.t_off)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn firing(thruster: usize, t_on: f64, t_off: f64) -> Firing {
        Firing {
            thruster,
            t_on,
            t_off,
            gamma: 0.3,
            thrust: 0.1,
        }
    }

    #[test]
    fn a_hand_made_firing_log_counts_exactly() {
        // Two scored days (t_score = 0, t_end = 2 days). Thruster 1 (index 0): a burn split
        // across a period boundary at 3600 s (one ignition), a firing 0.5 ms after another
        // (the same burn), then one 2 ms later (a new burn), and one on day 2.
        let log = vec![
            firing(0, 3000.0, 3600.0),
            firing(0, 3600.0, 4000.0),
            firing(0, 5000.0, 5100.0),
            firing(0, 5100.0005, 5200.0),
            firing(0, 5200.002, 5210.0),
            firing(0, DAY_S + 10.0, DAY_S + 20.0),
            // Thruster 3 (index 2): one firing that starts before the window (not counted as
            // an ignition in it, its on-time counted from the window's start).
            firing(2, -100.0, 50.0),
        ];
        let config = OperationsConfig {
            rated_ignitions: 14000.0,
            mission_years: 15.0,
            ..Default::default()
        };
        let c = OperationsCounter::new(&config, 0.0, 2.0 * DAY_S);
        let s = c.summary(&log);
        assert_eq!(s.ignitions_per_thruster, [4, 0, 0, 0]);
        assert_eq!(s.ignitions_per_day_max, [3, 0, 0, 0]);
        assert_eq!(s.ignitions_per_day_mean, [2.0, 0.0, 0.0, 0.0]);
        let shortest = s.shortest_burn_s[0].unwrap();
        assert!((shortest - 9.998).abs() < 1e-9, "{shortest}");
        let gap = s.shortest_gap_s[0].unwrap();
        assert!((gap - 0.002).abs() < 1e-9, "{gap}");
        assert_eq!(s.shortest_burn_s[1], None);
        assert!((s.on_time_s[0] - (1000.0 + 100.0 + 99.9995 + 9.998 + 10.0)).abs() < 1e-9);
        assert!((s.on_time_s[2] - 50.0).abs() < 1e-12);
        // 4 ignitions in 2 days: 730.5 a year against 14000 / 15.
        let life = s.life_use_per_year[0].unwrap();
        assert!((life - 4.0 / (2.0 / 365.25) / (14000.0 / 15.0)).abs() < 1e-12);
        assert_eq!(s.life_use_per_year[1], Some(0.0));
    }

    #[test]
    fn intervals_above_find_crossings_to_a_millisecond() {
        let f = |t: f64| {
            if (1234.5..2000.25).contains(&t) {
                1.0
            } else {
                0.0
            }
        };
        let iv = intervals_above(0.0, 3600.0, 0.2, 0.0, f);
        assert_eq!(iv.len(), 1);
        assert!((iv[0].start - 1234.5).abs() < 1e-3 && (iv[0].end - 2000.25).abs() < 1e-3);
        let padded = intervals_above(0.0, 3600.0, 0.2, 10.0, f);
        assert!((padded[0].start - 1224.5).abs() < 1e-3);
        assert!(intervals_above(0.0, 3600.0, 0.2, 10.0, |_| 0.1).is_empty());
    }

    #[test]
    fn the_physics_drops_outages_and_forbidden_shadow() {
        let config = OperationsConfig {
            outage: vec![geokeep_model::operations::Outage {
                thruster: 2,
                from_day: 0.0,
                to_day: None,
                known_to_controller: false,
                detection_delay_h: 24.0,
            }],
            ..Default::default()
        };
        let e = Enforcer::new(&config);
        let shadow = [Interval::new(100.0, 200.0)];
        let (out, dropped) = e.deliver(
            &[
                firing(0, 50.0, 150.0),
                firing(1, 0.0, 10.0),
                firing(2, 300.0, 400.0),
            ],
            &shadow,
        );
        assert_eq!(out.len(), 2);
        assert_eq!((out[0].t_on, out[0].t_off), (50.0, 100.0));
        assert!((dropped[0] - 5.0).abs() < 1e-12 && (dropped[1] - 1.0).abs() < 1e-12);
        assert_eq!(dropped[2], 0.0);
    }

    #[test]
    fn the_burn_tracker_knows_a_burn_in_progress() {
        let mut b = BurnTracker::default();
        b.advance(
            &[firing(0, 3000.0, 3600.0), firing(1, 100.0, 200.0)],
            3600.0,
        );
        let s = b.states();
        assert!(s[0].on && s[0].burn_start_s == 3000.0 && s[0].ignitions_today == 1);
        assert!(!s[1].on && s[1].last_off_s == 200.0);
        b.advance(&[firing(0, 3600.0, 3700.0)], 7200.0);
        let s = b.states();
        assert!(!s[0].on && s[0].burn_start_s == 3000.0 && s[0].ignitions_today == 1);
        assert_eq!(s[0].last_off_s, 3700.0);
    }
}

//! Metrics of a closed-loop run (docs/architecture.md §8), measured on the truth at every
//! integration step of the scored window, and the per-period record behind the hourly time
//! series.
//!
//! [`Metrics`] is built of parts that live for the same span: the windows and the scored span,
//! fixed for the run (`window::Scoring`); the accumulators of every integration step
//! (`window::StepStats`); and those of every scored period (`tally`): the controller's and
//! the quantizer's outcomes, the firings, the wheels and the prediction error.

pub mod record;
pub mod summary;
mod tally;
mod window;

pub use record::{delta_v_split, PeriodEnvelope, PeriodRecord};
pub use summary::{
    Attitude, DeltaV, Firings, MetricsSummary, PredictionError, QuantizerSummary, Solver,
    StationKeeping, Wheels,
};

use crate::observer::{Observer, PeriodEnd, PeriodStart};
use crate::setup::LoopSetup;
use geokeep_model::linear::StateVector;
use geokeep_model::truth::TruthState;
use geokeep_quantizers::Quantized;
use std::time::Duration;
use tally::{FiringTotals, PredictionStats, QuantizerTally, SolverTally, WheelTrend};
use window::{Scoring, StepStats};

/// Scored metrics (see `summary.json`'s `metrics` for their serialised form,
/// [`MetricsSummary`]).
#[derive(Debug, Clone)]
pub struct Metrics {
    scoring: Scoring,
    steps: StepStats,
    solver: SolverTally,
    quantizer: QuantizerTally,
    firings: FiringTotals,
    wheels: WheelTrend,
    prediction: PredictionStats,
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((p / 100.0) * (v.len() - 1) as f64).round() as usize;
    v[i.min(v.len() - 1)]
}

impl Metrics {
    /// Metrics of a loop of `setup` scored over `[t_score, t_end]`.
    pub fn new(setup: &LoopSetup, t_score: f64, t_end: f64) -> Self {
        let w = &setup.windows;
        Self {
            scoring: Scoring {
                t_score,
                t_end,
                lon_w: w.longitude_deg.to_radians(),
                lat_w: w.latitude_deg.to_radians(),
                att_w: w.attitude_deg.map(f64::to_radians),
                nominal: setup.truth.nominal.clone(),
            },
            steps: StepStats::new(),
            solver: SolverTally::default(),
            quantizer: QuantizerTally::default(),
            firings: FiringTotals::default(),
            wheels: WheelTrend::default(),
            prediction: PredictionStats::default(),
        }
    }

    /// Starts the envelope of a new control period with its first sample.
    pub fn begin_period(&mut self, start: PeriodEnvelope) {
        self.steps.envelope = start;
    }

    /// The extremes over every integration step since [`Metrics::begin_period`].
    pub fn period_envelope(&self) -> PeriodEnvelope {
        self.steps.envelope
    }

    /// Called after every integration step with the truth at time `t`. Each step's state is
    /// weighted by the step length for the RMS and time-outside figures.
    #[inline]
    pub fn observe_step(&mut self, t: f64, x: &TruthState) {
        self.steps.observe(&self.scoring, t, x);
    }

    /// Called once per scored period with the controller's and quantizer's outcome.
    pub fn record_period(
        &mut self,
        rec: &PeriodRecord,
        status: geokeep_controllers::controller::SolveStatus,
        solve_time: Duration,
        iterations: usize,
        nodes: usize,
        q: &Quantized,
    ) {
        let w = &self.scoring;
        let s = &mut self.solver;
        s.periods += 1;
        if rec.lat_deg.abs() > w.lat_w.to_degrees() || rec.lon_deg.abs() > w.lon_w.to_degrees() {
            s.samples_outside_sk += 1;
        }
        if (0..3).any(|i| rec.att_err_deg[i].abs() > w.att_w[i].to_degrees()) {
            s.samples_outside_att += 1;
        }
        s.record(status, solve_time, iterations, nodes);
        self.quantizer.record(q);
        self.wheels.record(rec);
        self.firings.record(rec, q);
    }

    /// Records the impulse the operating rules did not deliver in a scored period (N s), of
    /// a schedule the controller planned itself or of the quantizer's.
    pub fn record_dropped(&mut self, impulse_n_s: f64, planned_by_controller: bool) {
        if planned_by_controller {
            self.solver.dropped += impulse_n_s;
        } else {
            self.quantizer.dropped += impulse_n_s;
        }
    }

    /// Records the one-step prediction error of the linear model over a scored period: the
    /// measured linear state at the end of the period minus `A x + B u + forcing` from its
    /// start, with u the controller's command (so quantization error is included).
    pub fn record_prediction(&mut self, err: &StateVector) {
        self.prediction.record(err);
    }

    /// Closes the run with the final state.
    pub fn finish(&mut self, x: &TruthState, t_end: f64) {
        self.wheels.final_speed = x.wheels().amax();
        self.scoring.t_end = t_end;
    }

    /// The serialisable summary.
    pub fn summary(&self) -> MetricsSummary {
        let (w, st) = (&self.scoring, &self.steps);
        let rms = |s: f64| (s / st.scored_time.max(1e-9)).sqrt().to_degrees();
        let years = (w.t_end - w.t_score) / geokeep_model::constants::JULIAN_YEAR_S;
        let per_year = |v: f64| if years > 0.0 { v / years } else { 0.0 };
        let (s, q, f) = (&self.solver, &self.quantizer, &self.firings);
        let mut solve = s.solve_us.clone();
        let mut qt = q.time_us.clone();
        let mut it: Vec<f64> = s.iterations.iter().map(|&i| i as f64).collect();
        let mut nodes = s.nodes.clone();
        let total: f64 = f.dv_thruster.iter().sum();
        MetricsSummary {
            delta_v_m_s: DeltaV {
                total,
                per_thruster: f.dv_thruster,
                hill_net: f.dv_hill,
                total_per_year: per_year(total),
            },
            station_keeping: StationKeeping {
                max_abs_lat_deg: st.max_lat.to_degrees(),
                max_abs_lon_deg: st.max_lon.to_degrees(),
                rms_lat_deg: rms(st.sumsq_lat),
                rms_lon_deg: rms(st.sumsq_lon),
                time_outside_fraction: st.outside_sk / st.scored_time.max(1e-9),
                samples_outside_fraction: s.samples_outside_sk as f64 / s.periods.max(1) as f64,
            },
            attitude: Attitude {
                max_abs_err_deg: st.max_att.map(f64::to_degrees),
                rms_err_deg: st.sumsq_att.map(rms),
                time_outside_fraction: st.outside_att / st.scored_time.max(1e-9),
                samples_outside_fraction: s.samples_outside_att as f64 / s.periods.max(1) as f64,
            },
            wheels: Wheels {
                max_abs_speed_rad_s: st.max_wheel,
                final_abs_speed_rad_s: self.wheels.final_speed,
                trend_rad_s_per_day: trend_per_day(&self.wheels.hourly),
            },
            firings: Firings {
                pulses_per_thruster: f.pulses,
                on_time_s_per_thruster: f.on_time,
            },
            solver: Solver {
                solves: s.solve_us.len() as u64,
                median_solve_us: percentile(&mut solve, 50.0),
                p99_solve_us: percentile(&mut solve, 99.0),
                max_solve_us: solve.last().copied().unwrap_or(0.0),
                median_iterations: percentile(&mut it, 50.0),
                failures: s.failures,
                fallbacks: s.fallbacks,
                inaccurate: s.inaccurate,
                time_limit_hits: s.time_limit_hits,
                numerical_failures: s.numerical_failures,
                nodes_median: percentile(&mut nodes, 50.0),
                nodes_p99: percentile(&mut nodes, 99.0),
                dropped_impulse_n_s: s.dropped,
            },
            quantizer_stats: QuantizerSummary {
                periods: s.periods,
                overflowed_periods: q.overflow,
                clipped_periods: q.clipped,
                magnitude_limited: q.magnitude_limited,
                below_min_on_time: q.below_min,
                fallbacks: q.fallbacks,
                median_time_us: percentile(&mut qt, 50.0),
                dropped_impulse_n_s: q.dropped,
            },
            prediction_error: self.prediction_summary(),
        }
    }

    fn prediction_summary(&self) -> PredictionError {
        let p = &self.prediction;
        let n = p.n.max(1) as f64;
        let rms = |j: usize| (p.sumsq[j] / n).sqrt();
        PredictionError {
            rms_dr_h_m: [rms(0), rms(1), rms(2)],
            max_dr_h_m: [p.max[0], p.max[1], p.max[2]],
            rms_att_deg: [rms(3), rms(4), rms(5)].map(f64::to_degrees),
            max_att_deg: [p.max[3], p.max[4], p.max[5]].map(f64::to_degrees),
        }
    }
}

impl Observer for Metrics {
    fn begin_period(&mut self, start: &PeriodStart<'_>) {
        Metrics::begin_period(self, start.record.envelope);
    }

    #[inline]
    fn step(&mut self, t: f64, state: &TruthState) {
        self.observe_step(t, state);
    }

    fn end_period(&mut self, end: &PeriodEnd<'_>) {
        if !end.scored {
            return;
        }
        let cmd = end.command;
        self.record_period(
            end.record,
            cmd.status,
            end.solve_time,
            cmd.stats.iterations,
            cmd.stats.nodes,
            end.delivered,
        );
        self.record_dropped(end.dropped.iter().sum(), cmd.schedule.is_some());
        if let Some(err) = end.prediction_error {
            self.record_prediction(err);
        }
    }
}

/// Least-squares slope of `(t, v)` in units of v per day (0 with fewer than two points).
fn trend_per_day(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return 0.0;
    }
    let (st, sv) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mt, mv) = (st / n, sv / n);
    let (mut num, mut den) = (0.0, 0.0);
    for (t, v) in pts {
        num += (t - mt) * (v - mv);
        den += (t - mt) * (t - mt);
    }
    if den > 0.0 {
        num / den * geokeep_model::constants::DAY_S
    } else {
        0.0
    }
}

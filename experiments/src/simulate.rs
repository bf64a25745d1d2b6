//! The closed-loop simulator (docs/architecture.md §1): once per control period Δt, measure the
//! truth into the linear state, forecast the disturbance over the horizon, ask the controller for
//! u, ask the quantizer for a firing schedule, and integrate the nonlinear truth over the period
//! honouring every switch time and each firing's gimbal angle. The inner attitude loop and its
//! observer run inside the truth.
//!
//! Metrics are measured on the truth at every integration step of the scored window
//! ([`Metrics`]); an hourly time series and the firing log are kept for the outputs.

use crate::metrics::{Metrics, PeriodRecord};
use crate::navigation::{EstimateRecord, Navigation, NavigationSummary};
use crate::operations::{
    complement, planning_context, BurnTracker, Enforcer, Interval, OperationsCounter,
    OperationsSummary, ShadowForecast,
};
use crate::scenario::Scenario;
use crate::uncertainty::Uncertainty;
use geokeep_controllers::controller::{Controller, ControllerError, SolveStatus, StepContext};
use geokeep_model::constants::DAY_S;
use geokeep_model::firing::FiringSchedule;
use geokeep_model::linear::{LinearModel, StateVector};
use geokeep_model::operations::EclipseRule;
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::{Firing, TruthState};
use geokeep_quantizers::operations::{schedule_within, DwellGuard, PeriodRules};
use geokeep_quantizers::{Quantized, Quantizer, QuantizerError, QuantizerStats};
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::Instant;
use thiserror::Error;

/// Why a simulation stopped early (bugs and bad input; solver outcomes are data).
#[derive(Debug, Error)]
pub enum SimulationError {
    /// The controller failed.
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    /// The quantizer failed.
    #[error("quantizer: {0}")]
    Quantizer(#[from] QuantizerError),
    /// A controller's own firing schedule is malformed.
    #[error("the controller's firing schedule for the period at t = {t} s: {why}")]
    BadSchedule {
        /// Start of the period (s).
        t: f64,
        /// What is wrong.
        why: String,
    },
    /// The truth left the domain where the run means anything.
    #[error("the truth state became non-finite at t = {0} s")]
    NonFinite(f64),
    /// The estimator could not be built.
    #[error("navigation: {0}")]
    Navigation(#[from] geokeep_estimators::EstimatorError),
    /// An error injected by `faults.error_at_hour` (a testing aid, [`crate::faults`]).
    #[error("injected fault at simulated hour {0} (faults.error_at_hour)")]
    InjectedFault(f64),
}

/// Length of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Protocol {
    /// Simulated days.
    pub days: f64,
    /// Days at the end over which metrics are scored.
    pub scored_days: f64,
}

impl Protocol {
    /// The paper's protocol: 425 days, the last 365 scored.
    pub fn paper() -> Self {
        Self {
            days: 425.0,
            scored_days: 365.0,
        }
    }

    /// `days` simulated with the scored span the paper would use: its 365 days when the run
    /// has at least its 425, otherwise the same fraction of the run (365/425 ≈ 85.9 %).
    pub fn scored_by_default(days: f64) -> Self {
        let paper = Self::paper();
        let scored_days = if days >= paper.days {
            paper.scored_days
        } else {
            days * paper.scored_days / paper.days
        };
        Self { days, scored_days }
    }
}

/// Everything a run produces.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Scored metrics.
    pub metrics: Metrics,
    /// One record per control period (the hourly time series).
    pub periods: Vec<PeriodRecord>,
    /// Every firing of the run.
    pub firings: Vec<Firing>,
    /// What operators count: ignitions, burns, shadow on-time, dropped impulse.
    pub operations: OperationsSummary,
    /// How well the spacecraft knew its state.
    pub navigation: NavigationSummary,
    /// Final truth state.
    pub final_state: TruthState,
}

/// Runs `controller` and `quantizer` in closed loop with the truth of `scenario`, with the
/// navigation of its `[navigation]` table. `progress(fraction)` is called once per period.
pub fn simulate(
    scenario: &Scenario,
    linear: &Arc<LinearModel>,
    controller: &mut dyn Controller,
    quantizer: &mut dyn Quantizer,
    protocol: Protocol,
    progress: impl FnMut(f64),
) -> Result<RunOutput, SimulationError> {
    let navigation = Navigation::new(&scenario.config, scenario, linear)?;
    simulate_with(
        scenario, linear, controller, quantizer, protocol, navigation, progress,
    )
}

/// [`simulate`] with the run's navigation built by the caller (`None`: exact knowledge).
pub fn simulate_with(
    scenario: &Scenario,
    linear: &Arc<LinearModel>,
    controller: &mut dyn Controller,
    quantizer: &mut dyn Quantizer,
    protocol: Protocol,
    mut navigation: Option<Navigation>,
    mut progress: impl FnMut(f64),
) -> Result<RunOutput, SimulationError> {
    // The controller's model (forecast, linear state) and the truth integrated: the same
    // unless `[uncertainty]` mis-models the SRP or misaligns the thrusters.
    let truth = &scenario.truth;
    let plant = &scenario.plant;
    let mut uncertainty = Uncertainty::new(&scenario.config.uncertainty, &truth.geometry);
    let dt = linear.dt;
    let periods = (protocol.days * DAY_S / dt).round() as usize;
    let t_end = periods as f64 * dt;
    let t_score = (t_end - protocol.scored_days * DAY_S).max(0.0);
    let horizon = controller.horizon().max(1);
    let mut metrics = Metrics::new(scenario, t_score, t_end);
    let mut x = scenario.initial_state();
    // The forecast slides: each period drops its first interval and adds one at the end.
    let mut forecast: VecDeque<StateVector> = (0..horizon)
        .map(|k| linear.forcing(truth, k as f64 * dt))
        .collect();
    let mut records = Vec::with_capacity(periods);
    let mut all_firings = Vec::new();
    let mut dv_cum = 0.0;
    // The linear state measured at the end of a period starts the next one.
    let mut x_lin = linear.linear_state(truth, 0.0, &x);
    if let Some(nav) = &mut navigation {
        nav.begin(&x, &x_lin);
    }
    // The operating rules: without any (the default) the controller and the quantizer are
    // asked exactly as for the idealised thruster and the physics passes every firing.
    let ops = &scenario.config.operations;
    // A price on ignitions alone restricts nothing, but the planners must know it.
    let rules_apply = ops.informs_planners();
    let forbidden = ops.eclipse == EclipseRule::Forbidden;
    let forecast_shadow = ShadowForecast::new(ops.eclipse_max_obscured);
    let enforcer = Enforcer::new(ops);
    let mut counter = OperationsCounter::new(ops, t_score, t_end);
    let mut burns = BurnTracker::default();
    let mut guard = DwellGuard::default();
    // The nominal shadow of each period of the horizon, sliding as the forecast does.
    let shadow_of = |k: usize| forecast_shadow.forbidden(truth, k as f64 * dt, (k + 1) as f64 * dt);
    let mut shadow: VecDeque<Vec<Interval>> = (0..horizon).map(shadow_of).collect();
    let no_shadow = vec![Vec::new(); horizon];
    for k in 0..periods {
        let t = k as f64 * dt;
        scenario.config.faults.at_period(t, dt)?;
        let scored = t >= t_score;
        // What the controller sees: the exact linear state, or the estimator's.
        let (seen, estimate_record) = match &mut navigation {
            Some(nav) => {
                let (est, rec) = nav.control_step(&x_lin, scored);
                (Some(est.x), rec)
            }
            None => (None, EstimateRecord::default()),
        };
        let planning = rules_apply.then(|| {
            let by_step: &[Vec<Interval>] = if forbidden {
                shadow.make_contiguous()
            } else {
                &no_shadow
            };
            planning_context(ops, by_step, t, dt, &burns)
        });
        let ctx = StepContext {
            t,
            x: seen.as_ref().unwrap_or(&x_lin),
            forcing: forecast.make_contiguous(),
            operations: planning.as_ref(),
        };
        if k == 0 {
            controller.init(&ctx)?;
        }
        let start = Instant::now();
        let cmd = controller.step(&ctx)?;
        let solve_time = start.elapsed();
        // A controller that plans its own firings bypasses the quantizer.
        let commanded = match (&cmd.schedule, &planning) {
            (Some(schedule), _) => planned(schedule, t, dt)?,
            (None, None) => quantizer.schedule(&cmd.u, t, dt)?,
            (None, Some(p)) => {
                let windows = if forbidden {
                    complement(t, t + dt, &shadow[0])
                        .iter()
                        .map(|iv| (iv.start, iv.end))
                        .collect()
                } else {
                    vec![(t, t + dt)]
                };
                let rules = PeriodRules {
                    windows,
                    out: std::array::from_fn(|i| ops.known_out(i, t, t + 0.5 * dt)),
                    dwell: p.dwell,
                    burns: p.burns,
                    day_start_s: p.day_start_s,
                };
                schedule_within(quantizer, &mut guard, &cmd.u, t, dt, &rules)?
            }
        };
        // What the thrusters deliver: the commanded firings, or those with the thrust and
        // angle errors of `[uncertainty]`. The records, the Δv and the firing log are of the
        // delivered firings; the inner loop's feed-forward knows the commanded ones.
        let delivered = uncertainty
            .deliver(&commanded.schedule)
            .map(|schedule| Quantized {
                schedule,
                stats: commanded.stats,
            });
        let q = delivered.as_ref().unwrap_or(&commanded);
        // The physics of the rules: nothing from a thruster in outage, nothing in a forbidden
        // shadow (found on the truth's own orbit).
        let near = !shadow[0].is_empty();
        let enforced = rules_apply.then(|| {
            let dark = enforcer.shadow_on_truth(plant, &x, t, t + dt, near);
            let (firings, dropped) = enforcer.deliver(&q.schedule.firings, &dark);
            let schedule = FiringSchedule {
                firings,
                ..q.schedule.clone()
            };
            (
                Quantized {
                    schedule,
                    stats: q.stats,
                },
                dropped,
            )
        });
        let dropped = enforced.as_ref().map_or([0.0; N_THRUSTERS], |e| e.1);
        let planned_firings = &q.schedule.firings;
        let q = enforced.as_ref().map_or(q, |e| &e.0);
        counter.begin_period(
            plant,
            t,
            &x,
            scored,
            planned_firings,
            &dropped,
            &q.schedule.firings,
            near,
        );
        let mut rec = PeriodRecord::new(scenario, t, &x, &x_lin, &cmd, q);
        rec.dv_cum_m_s = dv_cum;
        rec.estimate = estimate_record;
        metrics.begin_period(rec.envelope);
        dv_cum += q
            .schedule
            .firings
            .iter()
            .map(|f| f.thrust * (f.t_off - f.t_on))
            .sum::<f64>()
            / truth.mass;
        let mut observe = |ts: f64, s: &TruthState| {
            metrics.observe_step(ts, s);
            counter.observe_step(plant, ts, s);
        };
        match &mut navigation {
            None => plant.propagate_with_known(
                &mut x,
                t,
                t + dt,
                &q.schedule.firings,
                &commanded.schedule.firings,
                observe,
            ),
            Some(nav) => nav.propagate(
                plant,
                truth,
                &mut x,
                t,
                dt,
                &forecast[0],
                &q.schedule.firings,
                &commanded.schedule.firings,
                &mut observe,
            ),
        }
        if !x.0.iter().all(|v| v.is_finite()) {
            return Err(SimulationError::NonFinite(t + dt));
        }
        rec.envelope = metrics.period_envelope();
        let measured = linear.linear_state(truth, t + dt, &x);
        if scored {
            metrics.record_period(
                &rec,
                cmd.status,
                solve_time,
                cmd.stats.iterations,
                cmd.stats.nodes,
                q,
            );
            metrics.record_dropped(dropped.iter().sum(), cmd.schedule.is_some());
            let predicted = linear.step(&x_lin, &cmd.u, &forecast[0]);
            metrics.record_prediction(&(measured - predicted));
        }
        x_lin = measured;
        records.push(rec);
        all_firings.extend(q.schedule.firings.iter().copied());
        burns.advance(&q.schedule.firings, t + dt);
        shadow.pop_front();
        shadow.push_back(shadow_of(k + horizon));
        forecast.pop_front();
        forecast.push_back(linear.forcing(truth, (k + horizon) as f64 * dt));
        progress((k + 1) as f64 / periods as f64);
    }
    metrics.finish(&x, t_end);
    let operations = counter.summary(&all_firings);
    let navigation = navigation
        .as_ref()
        .map_or_else(NavigationSummary::perfect, Navigation::summary);
    Ok(RunOutput {
        metrics,
        operations,
        navigation,
        periods: records,
        firings: all_firings,
        final_state: x,
    })
}

/// A controller's own schedule for the period `[t, t + dt]`, checked: every firing within the
/// period, a valid thruster, a finite angle and a non-negative thrust.
fn planned(schedule: &FiringSchedule, t: f64, dt: f64) -> Result<Quantized, SimulationError> {
    let bad = |why: String| Err(SimulationError::BadSchedule { t, why });
    if schedule.t0 != t || schedule.dt != dt {
        return bad(format!(
            "it covers [{}, {}] s, not the period [{t}, {}] s",
            schedule.t0,
            schedule.t0 + schedule.dt,
            t + dt
        ));
    }
    for f in &schedule.firings {
        let inside = f.t_on >= t && f.t_off <= t + dt && f.t_on <= f.t_off;
        let thrust_ok = f.thrust.is_finite() && f.thrust >= 0.0;
        if !inside || f.thruster >= N_THRUSTERS || !f.gamma.is_finite() || !thrust_ok {
            return bad(format!("invalid firing {f:?}"));
        }
    }
    Ok(Quantized {
        schedule: schedule.clone(),
        stats: QuantizerStats::default(),
    })
}

/// Whether a status counts as a solver failure in the statistics.
pub fn is_failure(s: SolveStatus) -> bool {
    matches!(
        s,
        SolveStatus::Infeasible | SolveStatus::TimeLimit | SolveStatus::Failed
    )
}

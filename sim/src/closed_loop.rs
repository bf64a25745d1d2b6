//! The closed loop owned by a type (docs/architecture.md §1). Once per control period Δt,
//! [`ClosedLoop::step_period`] runs these steps in order:
//!
//! 1. **faults**: the injected faults of `[faults]` due in the period (a testing aid);
//! 2. **estimate**: what the controller plans from, the exact linear state or the
//!    estimator's ([`Navigation`]);
//! 3. **rules**: what the planners are told of the operating rules (usable fractions, dwell
//!    times, burn states; [`PlanningContext`]), the fleet's firing slots among them
//!    ([`crate::fleet::FiringSlot`]);
//! 4. **plan**: the controller's command u over the forecast horizon, planned from the
//!    tracking error against the satellite's target in the slot when it has one
//!    ([`crate::fleet::RelativeTarget`]);
//! 5. **quantize**: the quantizer's firing schedule for the period, fitted to the rules' windows,
//!    or the controller's own schedule;
//! 6. **deliver**: what the thrusters deliver, with the errors of `[uncertainty]` and the
//!    physics of the rules (nothing from a thruster in outage or in a forbidden shadow);
//! 7. **integrate**: the nonlinear truth over the period, honouring every switch time and each
//!    firing's gimbal angle, observed at every integration step;
//! 8. **measure**: the linear state at the end of the period, which starts the next one, and
//!    the one-step prediction error of the linear model;
//! 9. **advance**: the forecast, the shadow and the burn states slide one period.
//!
//! The metrics, the time series, the firing log and the operations counter are observers
//! ([`Observer`]); a caller attaches more ([`ClosedLoop::observe`]), for example a progress bar.
//! A caller can step several loops in lock-step, read each one's truth, estimate, plan and
//! clock between periods, and replace a loop's controller or quantizer between two periods.
//! Loops built on one [`LoopSetup::truth`] (or on truth models sharing one Sun/Moon table)
//! share the Sun, Moon and Earth orientation of every step: the table is read-only.

use crate::error::SimulationError;
use crate::fleet::slot::union;
use crate::fleet::FiringSlot;
use crate::metrics::record::PeriodRecord;
use crate::metrics::Metrics;
use crate::navigation::{EstimateRecord, Navigation, NavigationSummary, PeriodFlight};
use crate::observer::{Observer, PeriodEnd, PeriodStart};
use crate::operations::{
    complement, planning_context, BurnTracker, Enforcer, Interval, OperationsCounter,
    ShadowForecast,
};
use crate::output::{FiringLog, RunOutput, TimeSeriesLog};
use crate::setup::{Clock, LoopSetup};
use crate::uncertainty::Uncertainty;
use geokeep_controllers::controller::{Command, Controller, StepContext};
use geokeep_controllers::keep_out::KeepOut;
use geokeep_model::firing::FiringSchedule;
use geokeep_model::linear::{idx, StateVector};
use geokeep_model::operations::{EclipseRule, OperationsConfig, PlanningContext};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::TruthState;
use geokeep_quantizers::operations::{schedule_within, DwellGuard, PeriodRules};
use geokeep_quantizers::{Quantized, Quantizer, QuantizerStats};
use nalgebra::Vector3;
use std::collections::VecDeque;
use std::ops::{Deref, DerefMut};
use std::time::{Duration, Instant};

/// A role of the loop, owned by it or borrowed from the caller for the loop's lifetime.
pub enum Role<'a, T: ?Sized> {
    /// Owned by the loop.
    Owned(Box<T>),
    /// Borrowed from the caller.
    Borrowed(&'a mut T),
}

impl<T: ?Sized> Deref for Role<'_, T> {
    type Target = T;
    fn deref(&self) -> &T {
        match self {
            Role::Owned(b) => b,
            Role::Borrowed(r) => r,
        }
    }
}

impl<T: ?Sized> DerefMut for Role<'_, T> {
    fn deref_mut(&mut self) -> &mut T {
        match self {
            Role::Owned(b) => b,
            Role::Borrowed(r) => r,
        }
    }
}

/// The controller role of a loop.
pub type ControllerRole<'a> = Role<'a, dyn Controller + Send + 'a>;
/// The quantizer role of a loop.
pub type QuantizerRole<'a> = Role<'a, dyn Quantizer + 'a>;

/// The forecast over the controller's horizon: the disturbance forcing of each interval and
/// the nominal forbidden shadow of each period, sliding one period at a time.
struct Forecast {
    forcing: VecDeque<StateVector>,
    shadow: VecDeque<Vec<Interval>>,
    shadow_model: ShadowForecast,
    no_shadow: Vec<Vec<Interval>>,
    horizon: usize,
}

impl Forecast {
    /// The forecast of the `horizon` periods from period `k0`.
    fn new(setup: &LoopSetup, horizon: usize, k0: usize) -> Self {
        let shadow_model = ShadowForecast::new(setup.operations.eclipse_max_obscured);
        let mut f = Self {
            forcing: VecDeque::with_capacity(horizon + 1),
            shadow: VecDeque::with_capacity(horizon + 1),
            shadow_model,
            no_shadow: vec![Vec::new(); horizon],
            horizon,
        };
        for k in k0..k0 + horizon {
            f.forcing.push_back(f.forcing_of(setup, k));
            f.shadow.push_back(f.shadow_of(setup, k));
        }
        f
    }

    fn forcing_of(&self, setup: &LoopSetup, k: usize) -> StateVector {
        setup
            .linear
            .forcing(&setup.truth, k as f64 * setup.linear.dt)
    }

    fn shadow_of(&self, setup: &LoopSetup, k: usize) -> Vec<Interval> {
        let dt = setup.linear.dt;
        self.shadow_model
            .forbidden(&setup.truth, k as f64 * dt, (k + 1) as f64 * dt)
    }

    /// Drops the period that ended (`k`) and adds period `k + horizon` at the end.
    fn slide(&mut self, setup: &LoopSetup, k: usize) {
        self.shadow.pop_front();
        self.shadow
            .push_back(self.shadow_of(setup, k + self.horizon));
        self.forcing.pop_front();
        self.forcing
            .push_back(self.forcing_of(setup, k + self.horizon));
    }
}

/// The operating rules in the loop: what the planners are told, and their physics.
struct Rules {
    /// Whether the planners are told the rules (a price on ignitions alone restricts nothing,
    /// but the planners must know it). Without rules the controller and the quantizer are
    /// asked exactly as for the idealised thruster and the physics passes every firing.
    apply: bool,
    forbidden_shadow: bool,
    enforcer: Enforcer,
    burns: BurnTracker,
    guard: DwellGuard,
}

impl Rules {
    fn new(ops: &OperationsConfig, slot: Option<&FiringSlot>) -> Self {
        Self {
            apply: ops.informs_planners() || slot.is_some(),
            forbidden_shadow: ops.eclipse == EclipseRule::Forbidden,
            enforcer: Enforcer::new(ops),
            burns: BurnTracker::default(),
            guard: DwellGuard::default(),
        }
    }
}

/// What the thrusters did in a period: the schedule asked for and the one delivered.
struct Delivery {
    /// The quantizer's (or the controller's) schedule: what the inner loop's feed-forward knows.
    commanded: Quantized,
    /// After `[uncertainty]`'s thrust and angle errors (`None`: the commanded one).
    perturbed: Option<Quantized>,
    /// After the physics of the rules (`None`: no rules apply).
    enforced: Option<Quantized>,
    /// The impulse the rules' physics did not deliver, per thruster (N s).
    dropped: [f64; N_THRUSTERS],
}

impl Delivery {
    /// What the thrusters were asked to fire, with the errors of `[uncertainty]`.
    fn planned(&self) -> &Quantized {
        self.perturbed.as_ref().unwrap_or(&self.commanded)
    }

    /// What the truth is integrated with.
    fn delivered(&self) -> &Quantized {
        self.enforced.as_ref().unwrap_or_else(|| self.planned())
    }
}

/// The recorders every loop carries: observers whose results make the [`RunOutput`].
struct Recorders {
    metrics: Metrics,
    operations: OperationsCounter,
    series: TimeSeriesLog,
    firings: FiringLog,
}

impl Recorders {
    fn each(&mut self) -> [&mut dyn Observer; 4] {
        [
            &mut self.metrics,
            &mut self.operations,
            &mut self.series,
            &mut self.firings,
        ]
    }
}

/// What one period did ([`ClosedLoop::step_period`]).
#[derive(Debug, Clone)]
pub struct PeriodReport {
    /// The period's record (the time series' row).
    pub record: PeriodRecord,
    /// The controller's command.
    pub command: Command,
    /// The firings the thrusters delivered.
    pub delivered: FiringSchedule,
    /// How long the controller took.
    pub solve_time: Duration,
}

/// One satellite's closed loop: the truth, the navigation, the controller and the quantizer of
/// a [`LoopSetup`], stepped one control period at a time (module docs for the steps).
pub struct ClosedLoop<'a> {
    setup: LoopSetup,
    controller: ControllerRole<'a>,
    quantizer: QuantizerRole<'a>,
    /// The controller's `init` is due at the next period (the first, or after a new one).
    init_due: bool,
    navigation: Option<Navigation>,
    uncertainty: Uncertainty,
    clock: Clock,
    /// The truth state at the clock's time.
    x: TruthState,
    /// The truth's linear state at the clock's time.
    x_lin: StateVector,
    /// What the controller planned from at the last period.
    seen: Option<StateVector>,
    /// The linear model's prediction of `seen` one period on, with `navigation.
    /// plan_deadband_sigma` > 0.
    predicted: Option<StateVector>,
    /// The last command.
    plan: Option<Command>,
    forecast: Forecast,
    rules: Rules,
    /// Δv delivered since t = 0 (m/s).
    dv_cum: f64,
    recorders: Recorders,
    observers: Vec<Box<dyn Observer + Send + 'a>>,
    /// The keep-out bounds the next period plans with (a coordinated fleet's).
    keep_out: Option<KeepOut>,
    /// What the last plan solved with keep-out bounds predicts.
    planned: Option<PlannedPositions>,
}

/// The positions a period's plan predicts in the slot's Hill frame (the target's position
/// added to the planned tracking error): `positions[k]` at `t + (k + 1) Δt`.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedPositions {
    /// The period's start (s).
    pub t: f64,
    /// δr_h of x_1 … x_N (m).
    pub positions: Vec<Vector3<f64>>,
}

impl<'a> ClosedLoop<'a> {
    /// A loop of `setup` with its controller and quantizer, navigation as `setup.navigation`
    /// says ([`Navigation::new`]).
    pub fn new(
        setup: LoopSetup,
        controller: ControllerRole<'a>,
        quantizer: QuantizerRole<'a>,
    ) -> Result<Self, SimulationError> {
        let navigation = Navigation::new(&setup)?;
        Ok(Self::with_navigation(
            setup, controller, quantizer, navigation,
        ))
    }

    /// [`ClosedLoop::new`] with the navigation built by the caller (`None`: exact knowledge).
    pub fn with_navigation(
        setup: LoopSetup,
        controller: ControllerRole<'a>,
        quantizer: QuantizerRole<'a>,
        navigation: Option<Navigation>,
    ) -> Self {
        let clock = Clock::new(setup.linear.dt, setup.protocol);
        Self::assemble(setup, controller, quantizer, navigation, clock)
    }

    /// A loop with exact knowledge on a clock of the caller's: it starts at the clock's period
    /// `k` from `setup.initial` (the truth state at that period's start), and scores and ends
    /// as the clock says (`setup.protocol` is not read). A ground station flying its
    /// prediction forward from a contact starts there ([`crate::ground`]).
    pub fn with_clock(
        setup: LoopSetup,
        controller: ControllerRole<'a>,
        quantizer: QuantizerRole<'a>,
        clock: Clock,
    ) -> Self {
        Self::assemble(setup, controller, quantizer, None, clock)
    }

    fn assemble(
        setup: LoopSetup,
        controller: ControllerRole<'a>,
        quantizer: QuantizerRole<'a>,
        mut navigation: Option<Navigation>,
        clock: Clock,
    ) -> Self {
        let horizon = controller.horizon().max(1);
        let x = setup.initial;
        let x_lin = setup.linear.linear_state(&setup.truth, clock.t(), &x);
        if let Some(nav) = &mut navigation {
            nav.begin(&x, &x_lin);
        }
        let recorders = Recorders {
            metrics: Metrics::new(&setup, clock.t_score, clock.t_end),
            operations: OperationsCounter::new(&setup.operations, clock.t_score, clock.t_end)
                .metering_shadow_of(std::sync::Arc::clone(&setup.plant)),
            series: TimeSeriesLog::with_capacity(clock.periods),
            firings: FiringLog::default(),
        };
        Self {
            uncertainty: Uncertainty::new(&setup.uncertainty, &setup.truth.geometry),
            forecast: Forecast::new(&setup, horizon, clock.k),
            rules: Rules::new(&setup.operations, setup.slot.as_ref()),
            setup,
            controller,
            quantizer,
            init_due: true,
            navigation,
            clock,
            x,
            x_lin,
            seen: None,
            predicted: None,
            plan: None,
            dv_cum: 0.0,
            recorders,
            observers: Vec::new(),
            keep_out: None,
            planned: None,
        }
    }

    /// Attaches an observer: it sees every period and integration step from now on.
    pub fn observe(&mut self, observer: impl Observer + Send + 'a) -> &mut Self {
        self.observers.push(Box::new(observer));
        self
    }

    /// The setup the loop runs.
    pub fn setup(&self) -> &LoopSetup {
        &self.setup
    }

    /// The clock: the next period, the scored span, the end.
    pub fn clock(&self) -> &Clock {
        &self.clock
    }

    /// The truth state now.
    pub fn truth(&self) -> &TruthState {
        &self.x
    }

    /// The truth's linear state now (eq. 7's x).
    pub fn linear_state(&self) -> &StateVector {
        &self.x_lin
    }

    /// The state the controller planned from at the last period: the estimator's (`None` with
    /// exact knowledge, or before the first period).
    pub fn estimate(&self) -> Option<&StateVector> {
        self.seen.as_ref()
    }

    /// The last period's command (`None` before the first period).
    pub fn plan(&self) -> Option<&Command> {
        self.plan.as_ref()
    }

    /// The controller.
    pub fn controller(&self) -> &(dyn Controller + Send + 'a) {
        &*self.controller
    }

    /// The quantizer.
    pub fn quantizer(&self) -> &(dyn Quantizer + 'a) {
        &*self.quantizer
    }

    /// Whether every period has run.
    pub fn is_done(&self) -> bool {
        self.clock.is_done()
    }

    /// Sets the keep-out bounds of the next period (a coordinated fleet's,
    /// [`geokeep_controllers::keep_out`]); while they are set, each period also keeps what its
    /// plan predicts ([`Self::planned_positions`]).
    pub fn set_keep_out(&mut self, keep_out: Option<KeepOut>) {
        self.keep_out = keep_out;
    }

    /// What the last plan the controller solved with keep-out bounds predicts (`None` before
    /// the first).
    pub fn planned_positions(&self) -> Option<&PlannedPositions> {
        self.planned.as_ref()
    }

    /// The position δr_h (m) of the satellite's target at `t` in the slot's Hill frame (the
    /// centre, zero, without a target).
    pub fn target_position(&self, t: f64) -> Vector3<f64> {
        self.setup.target.map_or(Vector3::zeros(), |target| {
            target
                .state(&self.setup.truth.nominal, t)
                .fixed_rows::<3>(idx::DR)
                .into_owned()
        })
    }

    /// Replaces the controller between two periods; its `init` runs at the next period. Its
    /// horizon must fit the loop's forecast (the first controller's horizon).
    pub fn set_controller(
        &mut self,
        controller: ControllerRole<'a>,
    ) -> Result<(), SimulationError> {
        if controller.horizon().max(1) > self.forecast.horizon {
            return Err(SimulationError::Horizon {
                controller: controller.name().to_string(),
                needed: controller.horizon(),
                available: self.forecast.horizon,
            });
        }
        self.controller = controller;
        self.init_due = true;
        Ok(())
    }

    /// Takes the loop apart into its controller and quantizer.
    pub fn into_roles(self) -> (ControllerRole<'a>, QuantizerRole<'a>) {
        (self.controller, self.quantizer)
    }

    /// Replaces the quantizer between two periods.
    pub fn set_quantizer(&mut self, quantizer: QuantizerRole<'a>) {
        self.quantizer = quantizer;
    }

    /// Advances one control period (module docs for its steps) and reports what it did.
    pub fn step_period(&mut self) -> Result<PeriodReport, SimulationError> {
        if self.is_done() {
            return Err(SimulationError::Finished(self.clock.t_end));
        }
        let (k, t, dt) = (self.clock.k, self.clock.t(), self.clock.dt);
        self.setup.faults.at_period(t, dt)?;
        let scored = self.clock.is_scored(t);
        let estimate = self.estimate_step(scored);
        let planning = self.rules_step(t, dt);
        let (cmd, solve_time) = self.plan_step(t, planning.as_ref())?;
        let commanded = self.quantize_step(&cmd, planning.as_ref(), t, dt)?;
        let delivery = self.deliver_step(commanded, t, dt);
        let mut rec = self.begin_period(&cmd, &delivery, estimate, scored, t, dt);
        self.integrate_step(&delivery, t, dt)?;
        let prediction = self.measure_step(&cmd, &mut rec, t + dt, scored);
        let report = PeriodReport {
            record: rec,
            delivered: delivery.delivered().schedule.clone(),
            command: cmd,
            solve_time,
        };
        self.end_period(&report, &delivery, scored, prediction.as_ref());
        self.advance_step(k, &report);
        self.plan = Some(report.command.clone());
        Ok(report)
    }

    /// Step 2: what the controller plans from, with its error on the truth.
    fn estimate_step(&mut self, scored: bool) -> EstimateRecord {
        match &mut self.navigation {
            Some(nav) => {
                let (est, rec) = nav.control_step(&self.x_lin, scored);
                let k = self.setup.navigation.plan_deadband_sigma;
                self.seen = Some(deadband(&est, self.predicted.as_ref(), k));
                rec
            }
            None => EstimateRecord::default(),
        }
    }

    /// Step 3: the rules the planners are told (`None` when no rule applies).
    fn rules_step(&mut self, t: f64, dt: f64) -> Option<PlanningContext> {
        let rules = &self.rules;
        rules.apply.then(|| {
            let by_step: &[Vec<Interval>] = if rules.forbidden_shadow {
                self.forecast.shadow.make_contiguous()
            } else {
                &self.forecast.no_shadow
            };
            match &self.setup.slot {
                None => planning_context(&self.setup.operations, by_step, t, dt, &rules.burns),
                Some(slot) => {
                    let with_slots: Vec<Vec<Interval>> = by_step
                        .iter()
                        .enumerate()
                        .map(|(k, f)| union(f, &slot.forbidden(t + k as f64 * dt)))
                        .collect();
                    planning_context(&self.setup.operations, &with_slots, t, dt, &rules.burns)
                }
            }
        })
    }

    /// The forbidden time of the current period `[t, t + dt]` the planners know: the forecast
    /// shadow when it is forbidden, and the other satellites' firing slots.
    fn forbidden_now(&self, t: f64) -> Vec<Interval> {
        let shadow: &[Interval] = if self.rules.forbidden_shadow {
            &self.forecast.shadow[0]
        } else {
            &[]
        };
        match &self.setup.slot {
            None => shadow.to_vec(),
            Some(slot) => union(shadow, &slot.forbidden(t)),
        }
    }

    /// Step 4: the controller's command, and how long it took.
    fn plan_step(
        &mut self,
        t: f64,
        planning: Option<&PlanningContext>,
    ) -> Result<(Command, Duration), SimulationError> {
        let seen = self.seen.as_ref().unwrap_or(&self.x_lin);
        let forcing = self.forecast.forcing.make_contiguous();
        // A target in the slot is tracked by planning from the tracking error, whose forcing
        // carries what the linear model does not explain of the target's own motion
        // (crate::fleet::target).
        let tracking = self.setup.target.map(|target| {
            let (nominal, linear) = (&self.setup.truth.nominal, &self.setup.linear);
            let dt = linear.dt;
            let error = seen - target.state(nominal, t);
            let forcing: Vec<StateVector> = forcing
                .iter()
                .enumerate()
                .map(|(k, f)| f - target.residual(nominal, &linear.a_d, t + k as f64 * dt, dt))
                .collect();
            (error, forcing)
        });
        let ctx = StepContext {
            t,
            x: tracking.as_ref().map_or(seen, |(e, _)| e),
            forcing: tracking.as_ref().map_or(forcing, |(_, f)| f),
            operations: planning,
            keep_out: self.keep_out.as_ref(),
        };
        if self.init_due {
            self.controller.init(&ctx)?;
            self.init_due = false;
        }
        let start = Instant::now();
        let cmd = self.controller.step(&ctx)?;
        let elapsed = start.elapsed();
        // A step without a plan of its own (a fallback) keeps the last plan, which still
        // predicts the periods it covers.
        if let Some(p) = self
            .keep_out
            .as_ref()
            .and_then(|_| self.controller.predicted_positions())
        {
            let dt = self.setup.linear.dt;
            self.planned = Some(PlannedPositions {
                t,
                positions: p
                    .iter()
                    .enumerate()
                    .map(|(k, r)| r + self.target_position(t + (k + 1) as f64 * dt))
                    .collect(),
            });
        }
        Ok((cmd, elapsed))
    }

    /// Step 5: the firing schedule of the period, the controller's own or the quantizer's
    /// (fitted to the rules' windows and dwell times when rules apply).
    fn quantize_step(
        &mut self,
        cmd: &Command,
        planning: Option<&PlanningContext>,
        t: f64,
        dt: f64,
    ) -> Result<Quantized, SimulationError> {
        let ops = &self.setup.operations;
        Ok(match (&cmd.schedule, planning) {
            (Some(schedule), _) => planned(schedule, t, dt)?,
            (None, None) => self.quantizer.schedule(&cmd.u, t, dt)?,
            (None, Some(p)) => {
                let windows = complement(t, t + dt, &self.forbidden_now(t))
                    .iter()
                    .map(|iv| (iv.start, iv.end))
                    .collect();
                let rules = PeriodRules {
                    windows,
                    out: std::array::from_fn(|i| ops.known_out(i, t, t + 0.5 * dt)),
                    dwell: p.dwell,
                    burns: p.burns,
                    day_start_s: p.day_start_s,
                };
                let q = &mut *self.quantizer;
                schedule_within(q, &mut self.rules.guard, &cmd.u, t, dt, &rules)?
            }
        })
    }

    /// Step 6: what the thrusters deliver. The records, the Δv and the firing log are of the
    /// delivered firings; the inner loop's feed-forward knows the commanded ones.
    fn deliver_step(&mut self, commanded: Quantized, t: f64, dt: f64) -> Delivery {
        let perturbed = self
            .uncertainty
            .deliver(&commanded.schedule)
            .map(|schedule| Quantized {
                schedule,
                stats: commanded.stats,
            });
        let mut delivery = Delivery {
            commanded,
            perturbed,
            enforced: None,
            dropped: [0.0; N_THRUSTERS],
        };
        if self.rules.apply {
            // Nothing from a thruster in outage, nothing in a forbidden shadow (found on the
            // truth's own orbit).
            let near = self.near_shadow();
            let enforcer = &self.rules.enforcer;
            let mut dark = enforcer.shadow_on_truth(&self.setup.plant, &self.x, t, t + dt, near);
            if let Some(slot) = &self.setup.slot {
                dark = union(&dark, &slot.forbidden(t));
            }
            let q = delivery.planned();
            let (firings, dropped) = enforcer.deliver(&q.schedule.firings, &dark);
            let schedule = FiringSchedule {
                firings,
                ..q.schedule.clone()
            };
            delivery.enforced = Some(Quantized {
                schedule,
                stats: q.stats,
            });
            delivery.dropped = dropped;
        }
        delivery
    }

    /// Whether the forecast finds forbidden shadow in the current period.
    fn near_shadow(&self) -> bool {
        !self.forecast.shadow[0].is_empty()
    }

    /// The period's record at its start, told to every observer with the delivery.
    fn begin_period(
        &mut self,
        cmd: &Command,
        delivery: &Delivery,
        estimate: EstimateRecord,
        scored: bool,
        t: f64,
        dt: f64,
    ) -> PeriodRecord {
        let q = delivery.delivered();
        let mut rec = PeriodRecord::new(&self.setup, t, &self.x, &self.x_lin, cmd, q);
        rec.dv_cum_m_s = self.dv_cum;
        rec.estimate = estimate;
        self.dv_cum += q
            .schedule
            .firings
            .iter()
            .map(|f| f.thrust * (f.t_off - f.t_on))
            .sum::<f64>()
            / self.setup.truth.mass;
        let start = PeriodStart {
            t,
            dt,
            scored,
            plant: &self.setup.plant,
            state: &self.x,
            record: &rec,
            planned: &delivery.planned().schedule.firings,
            dropped: &delivery.dropped,
            delivered: &q.schedule.firings,
            near_shadow: self.near_shadow(),
        };
        for o in self.recorders.each() {
            o.begin_period(&start);
        }
        for o in &mut self.observers {
            o.begin_period(&start);
        }
        rec
    }

    /// Step 7: the truth over the period, every observer told of every integration step.
    fn integrate_step(
        &mut self,
        delivery: &Delivery,
        t: f64,
        dt: f64,
    ) -> Result<(), SimulationError> {
        let recorders = &mut self.recorders;
        let observers = &mut self.observers;
        let mut observe = |ts: f64, s: &TruthState| {
            recorders.metrics.step(ts, s);
            recorders.operations.step(ts, s);
            for o in observers.iter_mut() {
                o.step(ts, s);
            }
        };
        let delivered = &delivery.delivered().schedule.firings;
        let commanded = &delivery.commanded.schedule.firings;
        let setup = &self.setup;
        match &mut self.navigation {
            None => setup.plant.propagate_with_known(
                &mut self.x,
                t,
                t + dt,
                delivered,
                commanded,
                observe,
            ),
            Some(nav) => {
                let period = PeriodFlight {
                    plant: &setup.plant,
                    truth: &setup.truth,
                    t,
                    dt,
                    forcing: &self.forecast.forcing[0],
                    delivered,
                    commanded,
                };
                nav.propagate(&period, &mut self.x, &mut observe)
            }
        }
        if !self.x.0.iter().all(|v| v.is_finite()) {
            return Err(SimulationError::NonFinite(t + dt));
        }
        Ok(())
    }

    /// Step 8: the linear state at the period's end `t_end` (it starts the next period) and,
    /// for a scored period, the one-step prediction error of the linear model from its start.
    fn measure_step(
        &mut self,
        cmd: &Command,
        rec: &mut PeriodRecord,
        t_end: f64,
        scored: bool,
    ) -> Option<StateVector> {
        rec.envelope = self.recorders.metrics.period_envelope();
        let linear = &self.setup.linear;
        let measured = linear.linear_state(&self.setup.truth, t_end, &self.x);
        let error =
            scored.then(|| measured - linear.step(&self.x_lin, &cmd.u, &self.forecast.forcing[0]));
        if self.setup.navigation.plan_deadband_sigma > 0.0 {
            self.predicted = self
                .seen
                .map(|s| linear.step(&s, &cmd.u, &self.forecast.forcing[0]));
        }
        self.x_lin = measured;
        error
    }

    /// The period's end, told to every observer.
    fn end_period(
        &mut self,
        report: &PeriodReport,
        delivery: &Delivery,
        scored: bool,
        prediction: Option<&StateVector>,
    ) {
        let end = PeriodEnd {
            index: self.clock.k,
            periods: self.clock.periods,
            scored,
            record: &report.record,
            command: &report.command,
            solve_time: report.solve_time,
            delivered: delivery.delivered(),
            dropped: &delivery.dropped,
            prediction_error: prediction,
            state: &self.x,
        };
        for o in self.recorders.each() {
            o.end_period(&end);
        }
        for o in &mut self.observers {
            o.end_period(&end);
        }
    }

    /// Step 9: the burn states, the forecast and the clock move on.
    fn advance_step(&mut self, k: usize, report: &PeriodReport) {
        let t_end = self.clock.t() + self.clock.dt;
        self.rules.burns.advance(&report.delivered.firings, t_end);
        self.forecast.slide(&self.setup, k);
        self.clock.k += 1;
    }

    /// Runs every period left (`progress(fraction)` after each) and closes the loop.
    pub fn run(mut self, mut progress: impl FnMut(f64)) -> Result<RunOutput, SimulationError> {
        while !self.is_done() {
            crate::interrupt::check(self.clock.t())?;
            self.step_period()?;
            progress(self.clock.k as f64 / self.clock.periods as f64);
        }
        Ok(self.finish())
    }

    /// Closes the run: the metrics with the final state, the operations figures on the whole
    /// firing log, the navigation's summary.
    pub fn finish(self) -> RunOutput {
        let Recorders {
            mut metrics,
            operations,
            series,
            firings,
        } = self.recorders;
        metrics.finish(&self.x, self.clock.t_end);
        let operations = operations.summary(&firings.firings);
        let navigation = self
            .navigation
            .as_ref()
            .map_or_else(NavigationSummary::perfect, Navigation::summary);
        RunOutput {
            metrics,
            operations,
            navigation,
            periods: series.periods,
            firings: firings.firings,
            final_state: self.x,
            ground: None,
        }
    }
}

/// What the controller plans from under `navigation.plan_deadband_sigma = k`: the model's
/// prediction `predicted` on the orbit axes (δr_h, δṙ_h) while the estimate lies within k of
/// its standard deviations of it on each of them, otherwise (and with k = 0, without a
/// prediction or a covariance) the estimate.
fn deadband(
    est: &geokeep_estimators::Estimate,
    predicted: Option<&StateVector>,
    k: f64,
) -> StateVector {
    use geokeep_model::linear::idx;
    let (Some(pred), Some(p)) = (predicted, est.covariance.as_ref()) else {
        return est.x;
    };
    if k <= 0.0 {
        return est.x;
    }
    let orbit = || (idx::DR..idx::DR + 3).chain(idx::DV..idx::DV + 3);
    let inside = orbit().all(|i| (est.x[i] - pred[i]).abs() <= k * p[(i, i)].max(0.0).sqrt());
    if !inside {
        return est.x;
    }
    let mut x = est.x;
    for i in orbit() {
        x[i] = pred[i];
    }
    x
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

#[cfg(test)]
mod tests {
    use super::deadband;
    use geokeep_estimators::Estimate;
    use geokeep_model::linear::{idx, MatA, StateVector};

    #[test]
    fn the_deadband_plans_from_the_prediction_only_within_k_sigma_on_every_orbit_axis() {
        let mut x = StateVector::zeros();
        x[idx::DTHETA] = 1e-4;
        // σ = 2 m and 2 mm/s on the orbit axes.
        let p = MatA::identity() * 4.0;
        let est = Estimate {
            x,
            covariance: Some(p),
        };
        let mut pred = StateVector::zeros();
        pred[idx::DR + 1] = 3.0;
        // 1.5 σ: held at k = 2, not at k = 1; the attitude stays the estimate's.
        let held = deadband(&est, Some(&pred), 2.0);
        assert_eq!(held[idx::DR + 1], 3.0);
        assert_eq!(held[idx::DTHETA], 1e-4);
        assert_eq!(deadband(&est, Some(&pred), 1.0), x);
        assert_eq!(deadband(&est, Some(&pred), 0.0), x);
        assert_eq!(deadband(&est, None, 2.0), x);
        let no_cov = Estimate {
            x,
            covariance: None,
        };
        assert_eq!(deadband(&no_cov, Some(&pred), 2.0), x);
    }
}

//! What watches a closed loop ([`crate::ClosedLoop`]): the metrics, the time series, the
//! firing log, the operations counter and any observer a caller attaches, each told of every
//! period's start and end and of every integration step of the truth in between.

use crate::metrics::record::PeriodRecord;
use geokeep_controllers::controller::Command;
use geokeep_model::linear::StateVector;
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_model::truth::{Firing, TruthModel, TruthState};
use geokeep_quantizers::Quantized;
use std::time::Duration;

/// A period about to be integrated: the plan and what the thrusters will deliver.
#[derive(Debug, Clone, Copy)]
pub struct PeriodStart<'a> {
    /// Start of the period (s).
    pub t: f64,
    /// Its length (s).
    pub dt: f64,
    /// Whether it lies in the scored span.
    pub scored: bool,
    /// The truth model integrated.
    pub plant: &'a TruthModel,
    /// The truth state at `t`.
    pub state: &'a TruthState,
    /// The period's record at its start.
    pub record: &'a PeriodRecord,
    /// The firings the thrusters were asked for (with `[uncertainty]`'s errors).
    pub planned: &'a [Firing],
    /// The impulse the operating rules' physics will not deliver, per thruster (N s).
    pub dropped: &'a [f64; N_THRUSTERS],
    /// The firings the truth is integrated with.
    pub delivered: &'a [Firing],
    /// Whether the forecast finds forbidden shadow in the period.
    pub near_shadow: bool,
}

/// A period just integrated.
#[derive(Debug, Clone, Copy)]
pub struct PeriodEnd<'a> {
    /// 0-based index of the period.
    pub index: usize,
    /// Periods in the run.
    pub periods: usize,
    /// Whether it lies in the scored span.
    pub scored: bool,
    /// The period's record, its envelope complete.
    pub record: &'a PeriodRecord,
    /// The controller's command.
    pub command: &'a Command,
    /// How long the controller took.
    pub solve_time: Duration,
    /// What the truth was integrated with, and the quantizer's statistics.
    pub delivered: &'a Quantized,
    /// The impulse the operating rules' physics did not deliver, per thruster (N s).
    pub dropped: &'a [f64; N_THRUSTERS],
    /// The linear state measured at the period's end minus the linear model's prediction from
    /// its start with the command u (eq. 7); computed for scored periods only.
    pub prediction_error: Option<&'a StateVector>,
    /// The truth state at the period's end.
    pub state: &'a TruthState,
}

/// Watches a closed loop. Every method does nothing by default.
pub trait Observer {
    /// Before the truth is integrated over a period.
    fn begin_period(&mut self, _start: &PeriodStart<'_>) {}
    /// After each integration step of the truth, with the state at `t`.
    fn step(&mut self, _t: f64, _state: &TruthState) {}
    /// After a period.
    fn end_period(&mut self, _end: &PeriodEnd<'_>) {}
}

/// An observer that calls `f(fraction done)` at the end of every period.
pub struct Progress<F>(pub F);

impl<F: FnMut(f64)> Observer for Progress<F> {
    fn end_period(&mut self, end: &PeriodEnd<'_>) {
        (self.0)((end.index + 1) as f64 / end.periods as f64);
    }
}

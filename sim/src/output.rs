//! What a closed loop leaves: the hourly time series, the firing log and the run's output.

use crate::metrics::record::PeriodRecord;
use crate::metrics::Metrics;
use crate::navigation::NavigationSummary;
use crate::observer::{Observer, PeriodEnd};
use crate::operations::OperationsSummary;
use geokeep_model::truth::{Firing, TruthState};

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
    /// What the ground did, when it planned ([`crate::ground`]).
    pub ground: Option<crate::ground::GroundOutput>,
}

/// The time series: one record per period.
#[derive(Debug, Clone, Default)]
pub struct TimeSeriesLog {
    /// The records so far.
    pub periods: Vec<PeriodRecord>,
}

impl TimeSeriesLog {
    /// An empty log with room for `periods` records.
    pub fn with_capacity(periods: usize) -> Self {
        Self {
            periods: Vec::with_capacity(periods),
        }
    }
}

impl Observer for TimeSeriesLog {
    fn end_period(&mut self, end: &PeriodEnd<'_>) {
        self.periods.push(end.record.clone());
    }
}

/// The firing log: every delivered firing of the run.
#[derive(Debug, Clone, Default)]
pub struct FiringLog {
    /// The firings so far, period by period.
    pub firings: Vec<Firing>,
}

impl Observer for FiringLog {
    fn end_period(&mut self, end: &PeriodEnd<'_>) {
        self.firings
            .extend(end.delivered.schedule.firings.iter().copied());
    }
}

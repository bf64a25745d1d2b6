//! What a closed loop is built from ([`LoopSetup`]) and its clock ([`Clock`]).

use crate::faults::FaultConfig;
use crate::fleet::{FiringSlot, RelativeTarget};
use crate::uncertainty::UncertaintyConfig;
use crate::windows::WindowConfig;
use geokeep_estimators::NavigationConfig;
use geokeep_model::constants::DAY_S;
use geokeep_model::error::Checked;
use geokeep_model::linear::LinearModel;
use geokeep_model::operations::OperationsConfig;
use geokeep_model::truth::{TruthModel, TruthState};
use std::sync::Arc;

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

/// Everything one satellite's closed loop needs besides its roles: the models, the start, the
/// length of the run and the tables that act inside the loop. Cheap to clone (the models are
/// shared).
#[derive(Debug, Clone)]
pub struct LoopSetup {
    /// The truth model as the controller knows it: the linear model, the forecast, the bounds
    /// and the metrics' geometry come from it.
    pub truth: Arc<TruthModel>,
    /// The truth the loop integrates: [`LoopSetup::truth`] itself unless `[uncertainty]`
    /// mis-models the SRP or misaligns the thrusters ([`crate::uncertainty::plant`]).
    pub plant: Arc<TruthModel>,
    /// The controller's linear model (eq. 7) at the control period.
    pub linear: Arc<LinearModel>,
    /// The truth state at t = 0.
    pub initial: TruthState,
    /// How long the loop runs and what it scores.
    pub protocol: Protocol,
    /// The station-keeping and attitude windows the metrics judge.
    pub windows: WindowConfig,
    /// The thrusters' operating rules.
    pub operations: OperationsConfig,
    /// Thruster, measurement and SRP uncertainty.
    pub uncertainty: UncertaintyConfig,
    /// Injected faults (a testing aid).
    pub faults: FaultConfig,
    /// The measurements and the estimator between the truth and the controller.
    pub navigation: Checked<NavigationConfig>,
    /// The relative orbit the controller keeps in the slot (`None`: the slot's centre;
    /// [`crate::fleet::RelativeTarget`]).
    pub target: Option<RelativeTarget>,
    /// The satellite's firing slot in its fleet (`None`: it may fire at any time;
    /// [`crate::fleet::FiringSlot`]).
    pub slot: Option<FiringSlot>,
}

/// A loop's clock: control periods of `dt`, counted from t = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// The next period's index (0-based); `periods` when the run is done.
    pub k: usize,
    /// Periods in the run: the protocol's days in whole periods.
    pub periods: usize,
    /// The control period (s).
    pub dt: f64,
    /// Start of the scored span (s).
    pub t_score: f64,
    /// End of the run (s).
    pub t_end: f64,
}

impl Clock {
    /// The clock of a run of `protocol` with periods of `dt`: the scored span is its last
    /// `scored_days`, of whole periods.
    pub fn new(dt: f64, protocol: Protocol) -> Self {
        let periods = (protocol.days * DAY_S / dt).round() as usize;
        let t_end = periods as f64 * dt;
        let t_score = (t_end - protocol.scored_days * DAY_S).max(0.0);
        Self {
            k: 0,
            periods,
            dt,
            t_score,
            t_end,
        }
    }

    /// The clock of `periods` periods of `dt` from period `k0`, all scored: a plan's span.
    pub fn span(dt: f64, k0: usize, periods: usize) -> Self {
        Self {
            k: k0,
            periods: k0 + periods,
            dt,
            t_score: k0 as f64 * dt,
            t_end: (k0 + periods) as f64 * dt,
        }
    }

    /// Start of the next period (s).
    pub fn t(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// Whether a period starting at `t` is scored.
    pub fn is_scored(&self, t: f64) -> bool {
        t >= self.t_score
    }

    /// Whether every period has run.
    pub fn is_done(&self) -> bool {
        self.k >= self.periods
    }
}

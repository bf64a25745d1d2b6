//! Settings of the active-set solver and their validation.

use std::time::Duration;

use serde::{Deserialize, Serialize};

use crate::checks::check_positive;
use crate::QpError;

/// Settings of [`ActiveSetSolver`](super::ActiveSetSolver).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActiveSetSettings {
    /// A constraint counts as violated when it exceeds its bound by more than
    /// `primal_tol · (1 + |bound|)` in its own units. Default 1e-9.
    pub primal_tol: f64,
    /// A multiplier (of a normalised row) counts as having the wrong sign below `−dual_tol`.
    /// Default 1e-12.
    pub dual_tol: f64,
    /// A row whose pivot in the LDLᵀ factorisation of the normalised Gram matrix (unit
    /// diagonal, so the pivot is the squared sine of its angle to the span of the working
    /// set in the H⁻¹ metric) falls below this is treated as linearly dependent. Default 1e-10.
    pub sing_tol: f64,
    /// Iteration cap per solve (one iteration adds or removes one constraint). Default 5000.
    pub max_iter: usize,
    /// Start from the previous optimal working set. Default true.
    pub warm_start: bool,
    /// Wall-time limit per solve, counted from the start of [`QpSolver::solve`](crate::QpSolver::solve) and checked
    /// at every iteration; the solve then ends with [`QpStatus::MaxTime`](crate::QpStatus::MaxTime) and the last iterate.
    /// None by default.
    pub time_limit: Option<Duration>,
    /// End a solve with [`QpStatus::Cutoff`](crate::QpStatus::Cutoff) as soon as the dual objective (a lower bound on
    /// the optimal value, see [`ActiveSetSolver::dual_objective`](super::ActiveSetSolver::dual_objective)) exceeds this value: a
    /// branch and bound passes its incumbent's objective to stop nodes that cannot beat it.
    /// Checked whenever the multipliers of a working set are dual feasible. None by default.
    pub objective_cutoff: Option<f64>,
}

impl ActiveSetSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), QpError> {
        check_positive("primal_tol", self.primal_tol)?;
        check_positive("dual_tol", self.dual_tol)?;
        check_positive("sing_tol", self.sing_tol)?;
        if self.sing_tol >= 1.0 {
            return Err(QpError::InvalidSetting {
                field: "sing_tol",
                value: self.sing_tol,
                reason: "must be below 1 (pivots of a unit-diagonal matrix)",
            });
        }
        if self.max_iter == 0 {
            return Err(QpError::InvalidSetting {
                field: "max_iter",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        check_time_limit(self.time_limit)?;
        check_cutoff(self.objective_cutoff)?;
        Ok(())
    }
}

pub(super) fn check_time_limit(limit: Option<Duration>) -> Result<(), QpError> {
    match limit {
        Some(t) => check_positive("time_limit", t.as_secs_f64()),
        None => Ok(()),
    }
}

pub(super) fn check_cutoff(cutoff: Option<f64>) -> Result<(), QpError> {
    match cutoff {
        Some(c) if c.is_nan() => Err(QpError::InvalidSetting {
            field: "objective_cutoff",
            value: c,
            reason: "must be a number",
        }),
        _ => Ok(()),
    }
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        ActiveSetSettings {
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            sing_tol: 1e-10,
            max_iter: 5000,
            warm_start: true,
            time_limit: None,
            objective_cutoff: None,
        }
    }
}

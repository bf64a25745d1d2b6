//! The result of a solve.

use std::time::Duration;

use nalgebra::DVector;

use crate::QpStatus;

/// Result of [`QpSolver::solve`](crate::QpSolver::solve).
#[derive(Debug, Clone, PartialEq)]
pub struct QpSolution {
    /// Primal solution (or last iterate when not [`QpStatus::Optimal`]/[`QpStatus::Inaccurate`]).
    pub x: DVector<f64>,
    /// Multipliers of the simple bounds: positive at an active upper bound, negative at an
    /// active lower bound, so that `H x + f + y_bounds + Aᵀ y_rows (+ cone terms) = 0`.
    pub y_bounds: DVector<f64>,
    /// Multipliers of the general rows, same sign convention as `y_bounds`.
    pub y_rows: DVector<f64>,
    /// ½ xᵀHx + fᵀx at `x`.
    pub objective: f64,
    /// Outcome.
    pub status: QpStatus,
    /// Iterations of the back-end (active-set changes, or interior-point iterations).
    pub iterations: usize,
    /// Wall time of the solve, including the per-solve data preparation.
    pub solve_time: Duration,
}

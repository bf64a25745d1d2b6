//! The outcome of a solve.

use serde::{Deserialize, Serialize};

/// Outcome of a solve. Each back-end status has its own variant, so that a caller (the MPC's
/// fallback, a branch and bound's pruning) can tell them apart.
///
/// [`ClarabelSolver`] maps Clarabel's `SolverStatus` one to one (named in each variant).
/// [`ActiveSetSolver`] ends with
///
/// - [`Optimal`](Self::Optimal) or [`Inaccurate`](Self::Inaccurate) (the refined solution of
///   the optimal working set misses the tolerances);
/// - [`Infeasible`](Self::Infeasible): the dual is unbounded along a null direction of the
///   working set, or an all-zero row is violated (a proof, not a guess);
/// - [`MaxIterations`](Self::MaxIterations) / [`MaxTime`](Self::MaxTime): the iteration cap
///   or the time limit of its settings was reached;
/// - [`Cutoff`](Self::Cutoff): the dual objective passed the objective cutoff of its settings;
/// - [`NumericalError`](Self::NumericalError): the refinement of the final working set met a
///   non-finite residual.
///
/// It never reports the other variants. After any status but `Optimal` and `Inaccurate`, `x`
/// is the last iterate, which a dual method keeps dual feasible but not primal feasible.
///
/// [`ClarabelSolver`]: crate::ClarabelSolver
/// [`ActiveSetSolver`]: crate::ActiveSetSolver
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum QpStatus {
    /// Converged to the requested tolerances (Clarabel `Solved`).
    Optimal,
    /// Converged to reduced accuracy; `x` is usable but not certified (Clarabel
    /// `AlmostSolved`).
    Inaccurate,
    /// The constraints admit no point (Clarabel `PrimalInfeasible`).
    Infeasible,
    /// A certificate of infeasibility to reduced accuracy (Clarabel `AlmostPrimalInfeasible`).
    AlmostInfeasible,
    /// A certificate that the objective is unbounded below (Clarabel `DualInfeasible`). With H
    /// positive definite this cannot be true: it marks a numerical breakdown.
    DualInfeasible,
    /// The same to reduced accuracy (Clarabel `AlmostDualInfeasible`).
    AlmostDualInfeasible,
    /// The iteration cap was reached (Clarabel `MaxIterations`).
    MaxIterations,
    /// The time limit was reached (Clarabel `MaxTime`).
    MaxTime,
    /// The back-end failed numerically (Clarabel `NumericalError`).
    NumericalError,
    /// The back-end stopped for lack of progress (Clarabel `InsufficientProgress`).
    InsufficientProgress,
    /// A user callback ended the solve (Clarabel `CallbackTerminated`; the project installs
    /// none).
    Interrupted,
    /// The back-end did not run (Clarabel `Unsolved`).
    Unsolved,
    /// The dual objective, a lower bound on the optimal value, exceeded the objective cutoff
    /// ([`ActiveSetSettings::objective_cutoff`]): the QP has no point below the cutoff (or none
    /// at all). Active set only.
    ///
    /// [`ActiveSetSettings::objective_cutoff`]: crate::ActiveSetSettings::objective_cutoff
    Cutoff,
}

impl QpStatus {
    /// `true` for [`Optimal`](Self::Optimal) and [`Inaccurate`](Self::Inaccurate): `x` is a
    /// solution.
    pub fn is_solved(self) -> bool {
        matches!(self, QpStatus::Optimal | QpStatus::Inaccurate)
    }

    /// `true` for [`Infeasible`](Self::Infeasible) and
    /// [`AlmostInfeasible`](Self::AlmostInfeasible).
    pub fn is_infeasible(self) -> bool {
        matches!(self, QpStatus::Infeasible | QpStatus::AlmostInfeasible)
    }
}

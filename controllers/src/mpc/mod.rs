//! What the two MPCs share: the soft state bounds ([`StateBounds`]), the condensed QP of
//! eq. 10 ([`condense`]: prediction, Hessian, rows and cones), the fallback to the last plan,
//! and the mapping of a QP outcome to a command status.
//!
//! The QP MPC ([`crate::qp_mpc`]) solves the condensed QP as it is; the MILP MPC
//! ([`crate::milp_mpc`]) adds the convex-hull rows of its one-at-a-time sets and searches the
//! binaries over it.

mod bounds;
pub(crate) mod condense;
mod last_plan;

pub use bounds::StateBounds;
pub(crate) use bounds::NY;
pub use condense::INCLINATION_STATES;
pub(crate) use condense::{CondenseOptions, CondensedQp, ExtraRows};
pub(crate) use last_plan::LastPlan;

use crate::controller::SolveStatus;
use geokeep_qp::QpStatus;

/// The command status of a step that uses its own solve: the solution when the QP solved,
/// zero input when it did not and there is no plan to fall back on.
pub(crate) fn command_status(status: QpStatus) -> SolveStatus {
    match status {
        QpStatus::Optimal => SolveStatus::Optimal,
        QpStatus::Inaccurate => SolveStatus::Inaccurate,
        QpStatus::Infeasible | QpStatus::AlmostInfeasible => SolveStatus::Infeasible,
        QpStatus::MaxIterations | QpStatus::MaxTime => SolveStatus::TimeLimit,
        // A numerical breakdown, or an outcome the MPC never asks for (no callback, no cutoff):
        // a failure, not a limit.
        QpStatus::DualInfeasible
        | QpStatus::AlmostDualInfeasible
        | QpStatus::NumericalError
        | QpStatus::InsufficientProgress
        | QpStatus::Interrupted
        | QpStatus::Unsolved
        | QpStatus::Cutoff => SolveStatus::Failed,
    }
}

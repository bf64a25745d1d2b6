//! What the two MPCs share: the soft state bounds ([`StateBounds`]), the condensed QP of
//! eq. 10 (`condense`: prediction, Hessian, rows and cones), their registration
//! (`register_mpc!`), the set-up of a step (`start_step`), the fallback to the last plan, and
//! the mapping of a QP outcome to a command status.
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

use crate::controller::{ControllerError, SolveStatus, StepContext};
use geokeep_model::linear::LinearModel;
use geokeep_qp::QpStatus;
use std::time::Instant;

/// The registration of an MPC ([`Registered`](crate::registered::Registered)), the same for
/// both: its name, its help line and its settings table, whose `horizon` is the forecast it
/// asks for, and its build through `keeping_out(model, weights, bounds, settings, keep_out_m)`
/// from the build context's shared linear model, weights, soft state bounds and keep-out
/// separation.
macro_rules! register_mpc {
    ($ty:ty, $settings:ty, $name:literal, $help:literal $(,)?) => {
        impl $crate::registered::Registered for $ty {
            const NAME: &'static str = $name;
            const HELP: &'static str = $help;
            type Settings = $settings;

            fn horizon(settings: &$settings) -> usize {
                settings.horizon
            }

            fn build(
                ctx: &$crate::registered::BuildContext<'_>,
                settings: geokeep_model::error::Checked<&$settings>,
            ) -> Result<Self, $crate::controller::ControllerError> {
                Self::keeping_out(
                    ctx.model.clone(),
                    ctx.weights,
                    ctx.bounds,
                    settings,
                    ctx.keep_out_m,
                )
            }
        }
    };
}
pub(crate) use register_mpc;

/// The set-up of an MPC step, the same for both: the context checked against the horizon,
/// then the condensed QP brought to the measured state, the forecast forcing and the keep-out
/// bounds. Returns the time the step started (for its solve time).
pub(crate) fn start_step(
    qp: &mut CondensedQp,
    model: &LinearModel,
    ctx: &StepContext<'_>,
) -> Result<Instant, ControllerError> {
    ctx.check(qp.n)?;
    let start = Instant::now();
    qp.update(&model.a_d, ctx.x, ctx.forcing);
    qp.set_keep_out(ctx.keep_out)?;
    Ok(start)
}

/// A condensed QP with the keep-out rows of a coordinated fleet and its back-end, beside an
/// MPC's QP without them (both MPCs): a period that a neighbour bounds is solved on it, swapped
/// in for the step ([`keep_out_due`], [`exchange`]); the others on the QP without rows, at its
/// cost (open rows change no optimum).
pub(crate) type KeepOutQp<E> = Option<Box<(CondensedQp, E)>>;

/// Whether the step of `ctx` is solved on the keep-out QP: when its bounds bound a row. Bounds
/// given to an MPC built without keep-out rows (`has_keep_out` false) are an error.
pub(crate) fn keep_out_due(
    has_keep_out: bool,
    ctx: &StepContext<'_>,
) -> Result<bool, ControllerError> {
    match (has_keep_out, ctx.keep_out.is_some_and(|k| !k.is_open())) {
        (false, true) => Err(ControllerError::NoKeepOut),
        (_, bounded) => Ok(bounded),
    }
}

/// Exchanges `qp` and `engine` with the keep-out pair (in for a bounded step, back after it).
pub(crate) fn exchange<E>(qp: &mut CondensedQp, engine: &mut E, keep: &mut KeepOutQp<E>) {
    let keep = keep.as_mut().expect("an MPC built with keep-out rows");
    std::mem::swap(qp, &mut keep.0);
    std::mem::swap(engine, &mut keep.1);
}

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

//! The interface every back-end implements.

use crate::{QpData, QpError, QpSolution};

/// A QP back-end: set up once for fixed H and A, then solve many times with new [`QpData`].
///
/// Object-safe, so the MPC can hold a `Box<dyn QpSolver>`; each back-end is constructed by its
/// own typed `new(problem, settings)`.
pub trait QpSolver: Send {
    /// Solves with new data (same H and A as at setup). Warm-starts from the previous solve
    /// when the back-end can and warm starts are on.
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError>;

    /// Forgets any warm-start information: the next solve is cold.
    fn reset_warm_start(&mut self);

    /// Short name for logs and reports.
    fn name(&self) -> &'static str;
}

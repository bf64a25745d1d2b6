//! geokeep-qp: convex QP back-ends (dense ones, and one on the MPC QP's stage-wise form) and a
//! branch and bound over them, for the MPCs of geokeep (`docs/architecture.md` §6). The crate
//! depends on no other geokeep crate.
//!
//! Every back-end solves
//!
//! ```text
//! min ½ xᵀ H x + fᵀ x   s.t.   lb ≤ x ≤ ub,   bl ≤ A x ≤ bu   [, ‖(G x + h)[1..]‖₂ ≤ (G x + h)[0]]
//! ```
//!
//! with H symmetric positive definite. A bound whose magnitude is at least [`INFINITY`]
//! (1e30) or that is ±∞ means "no bound"; `bl[i] = bu[i]` is an equality row.
//!
//! A [`QpProblem`] is the fixed part (H, A, cones) and one [`QpData`], the part that changes
//! between solves (f and the bounds). The MPC sets a back-end up once for fixed H and A (each
//! back-end's typed `new(problem, settings)`) and then calls [`QpSolver::solve`] once per
//! control period with new [`QpData`]. [`QpSolver`] is object-safe: the MPC holds a
//! `Box<dyn QpSolver>`. Back-ends:
//!
//! - [`ActiveSetSolver`]: a project-written warm-started dual active-set solver, the default
//!   and the fast one (no cones). Beyond [`QpSolver`] it offers what a branch and bound over it
//!   needs: the final working set, solves warm-started from a given working set, a time limit,
//!   an objective cutoff and the dual objective as a lower bound;
//! - [`ClarabelSolver`]: the interior-point solver Clarabel on the sparse form, the reference
//!   and the only one that accepts second-order cones;
//! - [`HighsQpSolver`]: HiGHS's QP solver, a peer for the benchmarks (cold, rebuilt per solve);
//! - [`SoftBoundSolver`]: the active set on a QP with soft bounds (slack pairs), solving the
//!   slack-free QP first and the soft one only when the hard answer is not the soft optimum;
//!   the MPC's default;
//! - [`StagewiseSolver`]: a project-written interior point (Mehrotra's predictor–corrector) on
//!   the MPC QP's stage-wise form ([`StageQp`]: the states as variables, the dynamics as
//!   equalities), whose Newton system is solved by a Riccati recursion, so that an iteration
//!   costs O(N) in the horizon instead of the dense back-ends' O(N²…N³). Set up from a
//!   [`StageQp`] rather than a [`QpProblem`], it solves the condensed twin's [`QpData`] behind
//!   [`QpSolver`] and the natural form ([`StageData`]: x_0, forcing) directly; no warm start,
//!   no cones. See [`stagewise`].
//!
//! [`bnb::BranchAndBound`] searches a QP with exclusive sets (at most one group of variables
//! of each set nonzero) over the active set, for the MILP MPC.
//!
//! Infeasibility, iteration and time limits and numerical failures are outcomes ([`QpStatus`]),
//! not errors; [`QpError`] is for malformed input.
//!
//! # Example
//!
//! A QP in two variables, `min ½ (x₀² + x₁²) − x₀ − x₁` with `x₀ ≤ 0.25` and the row
//! `x₀ + x₁ ≤ 1`, on the active set: the bound and the row are active at the optimum
//! (0.25, 0.75), with multipliers 0.5 and 0.25.
//!
//! ```
//! use geokeep_qp::{ActiveSetSettings, ActiveSetSolver, QpProblem, QpSolver, QpStatus};
//! use nalgebra::{DMatrix, DVector};
//!
//! let mut problem = QpProblem::unconstrained(
//!     DMatrix::identity(2, 2),
//!     DVector::from_vec(vec![-1.0, -1.0]),
//! );
//! problem.data.ub[0] = 0.25;
//! problem.a = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
//! problem.data.bl = DVector::from_element(1, f64::NEG_INFINITY);
//! problem.data.bu = DVector::from_element(1, 1.0);
//!
//! let mut solver = ActiveSetSolver::new(&problem, ActiveSetSettings::default())?;
//! let solution = solver.solve(&problem.data)?;
//! assert_eq!(solution.status, QpStatus::Optimal);
//! assert!((solution.x[0] - 0.25).abs() < 1e-12 && (solution.x[1] - 0.75).abs() < 1e-12);
//! // H x + f + y_bounds + Aᵀ y_rows = 0: the bound's multiplier 0.5, the row's 0.25.
//! assert!((solution.y_bounds[0] - 0.5).abs() < 1e-12);
//! assert!((solution.y_rows[0] - 0.25).abs() < 1e-12);
//! assert!((solution.objective - problem.objective(&solution.x)).abs() < 1e-12);
//! # Ok::<(), geokeep_qp::QpError>(())
//! ```
//!
//! # Layout
//!
//! The QP's types are in files named after them: [`QpProblem`] (`problem.rs`), [`QpData`]
//! (`data.rs`), [`SocConstraint`] (`cone.rs`), [`QpSolution`] (`solution.rs`), [`QpStatus`]
//! (`status.rs`), [`QpError`] and [`Entry`] (`error.rs`), the [`QpSolver`] trait
//! (`solver.rs`) and [`INFINITY`] (`bounds.rs`); the checks the back-ends share are in
//! `checks.rs`, the Cholesky factor of H in `cholesky.rs`, the JSON form of matrices in
//! `json.rs`. Each back-end is a module of its own.

pub mod active_set;
pub mod bnb;
mod bounds;
mod checks;
mod cholesky;
pub mod clarabel;
mod cone;
mod data;
mod error;
pub mod highs_qp;
mod json;
mod kernels;
mod problem;
pub mod soft;
mod solution;
mod solver;
pub mod stagewise;
mod status;
#[doc(hidden)]
pub mod testing;

pub use active_set::{ActiveSetSettings, ActiveSetSolver, WorkingSet};
pub use bounds::INFINITY;
pub use clarabel::{ClarabelSettings, ClarabelSolver};
pub use cone::SocConstraint;
pub use data::QpData;
pub use error::{Entry, QpError};
pub use highs_qp::HighsQpSolver;
pub use problem::QpProblem;
pub use soft::{soft_pairs, SoftBoundSolver, SoftPair};
pub use solution::QpSolution;
pub use solver::QpSolver;
pub use stagewise::{StageData, StageQp, StagewiseSettings, StagewiseSolver};
pub use status::QpStatus;

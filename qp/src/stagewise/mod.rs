//! The MPC QP in its sparse, stage-wise form, and a structure-exploiting interior point on it
//! whose factorisation is a Riccati recursion (HPIPM and acados organise their QP solvers the
//! same way), so that an iteration costs O(N (n_x³ + n_x² n_u)) instead of the dense
//! back-ends' O(N²…N³).
//!
//! # The stage-wise QP
//!
//! ```text
//! min  Σ_{k=1}^{N} ½ x_kᵀ Q_k x_k + q_kᵀ x_k  +  Σ_{k=0}^{N−1} ½ u_kᵀ R u_k  +  fᵀ z  +  Σ ½ q_s s²
//! s.t. x_{k+1} = A x_k + B u_k + c_k,   x_0 given
//!      lb ≤ u ≤ ub,   0 ≤ s,
//!      y_{k,j} − s_{k,j} ≤ bu,   y_{k,j} + s_{k,j} ≥ bl,   y_{k,j} = x_k[i_j] / w_j     (soft outputs)
//!      bl ≤ D u_k ≤ bu                                                              (input rows)
//! ```
//!
//! with `z = (u_0, …, u_{N−1}, s_1, …, s_N)`: the states are variables and the dynamics are
//! equalities. The QP MPC of eq. 10 is this QP with `Q_k = 2 W_k` (Q, …, Q, P), `R = 2 R`,
//! `q_s` twice the quadratic slack weight, `f` the fuel price r₁ on the inputs and the penalty ρ
//! on the slacks, the bounded outputs the station and attitude windows and `D` the gimbal
//! rows.
//!
//! # Its condensed twin
//!
//! Eliminating the states (`x = c̄ + Γ U`, with the free response c̄ of x_0 and the c_k) gives
//! the dense QP of [`StageQp::condensed`] in the variables `z`, with the general rows in the
//! order *soft rows* (row `2(n_y(k−1) + j)` the upper one of output j at step k, the next the
//! lower one) then *input rows* (row `2 n_y N + n_d k + r`). That is exactly the layout of the
//! condensed MPC QP, so [`StagewiseSolver`] takes its place behind [`crate::QpSolver`]: given
//! the dense [`crate::QpData`] it solves the stage-wise QP with `x_0 = 0`, `c_k = 0`,
//! `q_k = 0`, whose condensed form has the same H, A, f and bounds (the free response is then
//! in the row bounds and in f, where the condensed QP keeps it).
//! [`StagewiseSolver::solve_stagewise`] solves the natural form (x_0, c_k, q_k) directly; its
//! objective is the condensed one plus the cost of the free response.

//!
//! # Layout
//!
//! The solver's state is grouped by how long it lives, as the active set's is:
//! `problem::Problem` (fixed at setup: the stage-wise QP and its matrices in the kernels'
//! layout), `factor::Riccati` (the factorisation of one Newton system), `iterate::Iterate`
//! (the primal–dual point of a solve: inputs, slacks, states, and the inequalities of
//! `side.rs` with their slacks t and multipliers λ), `residuals::Residuals` (the dual
//! residual of the last evaluation) and, in `newton.rs`, the slack elimination and the
//! workspace of the Newton system. The iterations are in `ipm.rs`, the QP itself in
//! `stage.rs`, the settings in `settings.rs`.

mod factor;
mod ipm;
mod iterate;
mod newton;
mod problem;
mod residuals;
mod settings;
mod side;
mod stage;
#[cfg(test)]
mod tests;

pub use settings::StagewiseSettings;
pub use stage::{StageData, StageQp};

use crate::checks::{check_dim, check_vector_finite};
use crate::{QpData, QpError, QpSolution, QpSolver};
use factor::Riccati;
use iterate::Iterate;
use newton::{SlackElimination, Workspace};
use problem::Problem;
use residuals::Residuals;

/// The structure-exploiting back-end: Mehrotra's interior point on the stage-wise QP with a
/// Riccati factorisation (`ipm.rs`). Behind [`QpSolver`] it solves the condensed twin's data
/// (module docs).
///
/// # Example
///
/// A double integrator (position and velocity, unit step) over N = 10 stages with its
/// position softly kept in [−1, 1], inputs in [0, 1] pushed up by their linear term: the
/// stage-wise solver finds the optimum of the active set on the condensed twin.
///
/// ```
/// use geokeep_qp::{
///     ActiveSetSettings, ActiveSetSolver, QpSolver, QpStatus, StageQp, StagewiseSettings,
///     StagewiseSolver,
/// };
/// use nalgebra::DMatrix;
///
/// let n = 10;
/// let stage = StageQp {
///     a: DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 1.0]),
///     b: DMatrix::from_row_slice(2, 1, &[0.5, 1.0]),
///     q: vec![DMatrix::identity(2, 2); n],
///     r: DMatrix::identity(1, 1) * 0.1,
///     outputs: vec![(0, 1.0)],
///     slack_hessian: 1.0,
///     input_rows: DMatrix::zeros(0, 1),
/// };
/// // Variables u_0 … u_9 then one slack per step; rows: y_k − s_k ≤ 1, y_k + s_k ≥ −1.
/// let twin = stage.condensed(None);
/// let mut data = twin.data.clone();
/// for k in 0..n {
///     (data.f[k], data.lb[k], data.ub[k]) = (-1.0, 0.0, 1.0);
///     data.f[n + k] = 10.0;
///     data.bu[2 * k] = 1.0;
///     data.bl[2 * k + 1] = -1.0;
/// }
/// let mut stagewise = StagewiseSolver::new(&stage, StagewiseSettings::default())?;
/// let solution = stagewise.solve(&data)?;
/// let mut dense = ActiveSetSolver::new(&twin, ActiveSetSettings::default())?;
/// let reference = dense.solve(&data)?;
/// assert_eq!(solution.status, QpStatus::Optimal);
/// let scale = reference.objective.abs().max(1.0);
/// assert!((solution.objective - reference.objective).abs() <= 1e-8 * scale);
/// assert!((&solution.x - &reference.x).amax() <= 1e-5);
/// # Ok::<(), geokeep_qp::QpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct StagewiseSolver {
    settings: StagewiseSettings,
    /// Fixed at setup.
    problem: Problem,
    /// The factorisation of the current Newton system.
    riccati: Riccati,
    /// The primal–dual point of the current solve.
    iterate: Iterate,
    /// The dual residual of the last evaluation.
    residuals: Residuals,
    /// The slack elimination of the current Newton system.
    elimination: SlackElimination,
    /// Scratch of the Newton system and its direction.
    work: Workspace,
}

impl StagewiseSolver {
    /// Sets the solver up for the stage-wise QP `stage`.
    pub fn new(stage: &StageQp, settings: StagewiseSettings) -> Result<Self, QpError> {
        stage.validate()?;
        settings.validate()?;
        let problem = Problem::new(stage);
        let (nx, nu, n) = (problem.nx, problem.nu, problem.n);
        Ok(StagewiseSolver {
            riccati: Riccati::new(problem.a.clone(), problem.b.clone(), nx, nu, n),
            iterate: Iterate::new(&problem),
            residuals: Residuals::new(&problem),
            elimination: SlackElimination::new(&problem),
            work: Workspace::new(&problem),
            problem,
            settings,
        })
    }

    /// The stage-wise QP it was set up for.
    pub fn stage(&self) -> &StageQp {
        &self.problem.stage
    }

    /// Solves the natural stage-wise form (x_0, forcing, state linear terms). The objective
    /// returned is the stage-wise one (the condensed objective plus the free response's cost).
    pub fn solve_stagewise(&mut self, data: &StageData) -> Result<QpSolution, QpError> {
        let (nx, n) = (self.problem.nx, self.problem.n);
        check_dim("x0", "entries", nx, data.x0.len())?;
        check_dim("forcing", "entries", nx * n, data.forcing.len())?;
        check_dim("q_lin", "entries", nx * n, data.q_lin.len())?;
        check_vector_finite("x0", &data.x0)?;
        check_vector_finite("forcing", &data.forcing)?;
        check_vector_finite("q_lin", &data.q_lin)?;
        self.run(
            &data.qp,
            data.x0.as_slice(),
            data.forcing.as_slice(),
            data.q_lin.as_slice(),
        )
    }
}

impl QpSolver for StagewiseSolver {
    /// Solves the condensed twin's data: the stage-wise QP with x_0 = 0, c_k = 0, q_k = 0
    /// (module docs).
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let zeros_x = vec![0.0; self.problem.nx];
        let zeros = vec![0.0; self.problem.nx * self.problem.n];
        self.run(data, &zeros_x, &zeros, &zeros)
    }

    /// Nothing to forget: every solve starts from the same point.
    fn reset_warm_start(&mut self) {}

    /// `"riccati"`, the back-end's name in the MPC's configuration
    /// (`controller.qp_mpc.backend`).
    fn name(&self) -> &'static str {
        "riccati"
    }
}

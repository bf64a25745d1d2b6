//! A peer back-end: HiGHS's QP solver (a primal active-set method) through the `highs` crate,
//! for the benchmarks and as a third cross-check of the project's dual active set.
//!
//! The QP `min ½ xᵀHx + fᵀx s.t. lb ≤ x ≤ ub, bl ≤ A x ≤ bu` maps one to one onto HiGHS's
//! model (columns with costs and bounds, rows with bounds, the lower triangle of H as its
//! Hessian). The `highs` crate's `Model::solve` consumes the model and it offers no change of
//! row bounds, so every solve builds the model anew from the fixed H, A and the step's data:
//! the reported time includes that set-up, and every solve is cold. Cones are not supported.

use std::time::Instant;

use highs::{HessianFormat, HighsModelStatus, HighsSolutionStatus, RowProblem, Sense};
use nalgebra::{DMatrix, DVector};

use crate::{QpData, QpError, QpProblem, QpSolution, QpSolver, QpStatus, INFINITY};

/// HiGHS's QP solver on the problem's fixed H and A ([module docs](self)).
#[derive(Debug, Clone)]
pub struct HighsQpSolver {
    /// Non-zeros of each row of A: `(column, value)`.
    rows: Vec<Vec<(usize, f64)>>,
    /// Non-zeros of each column of H's lower triangle: `(row, value)`.
    hessian: Vec<Vec<(usize, f64)>>,
    /// H itself, for the objective of the returned point.
    h: DMatrix<f64>,
    n: usize,
}

/// A bound as HiGHS reads it: the project's ±[`INFINITY`] sentinel as ±∞.
fn bound(v: f64) -> f64 {
    if v >= INFINITY {
        f64::INFINITY
    } else if v <= -INFINITY {
        f64::NEG_INFINITY
    } else {
        v
    }
}

/// HiGHS's model status as the project's QP status.
fn status_of(s: HighsModelStatus) -> QpStatus {
    match s {
        HighsModelStatus::Optimal => QpStatus::Optimal,
        HighsModelStatus::Infeasible => QpStatus::Infeasible,
        HighsModelStatus::Unbounded | HighsModelStatus::UnboundedOrInfeasible => {
            QpStatus::DualInfeasible
        }
        HighsModelStatus::ReachedTimeLimit => QpStatus::MaxTime,
        HighsModelStatus::ReachedIterationLimit => QpStatus::MaxIterations,
        HighsModelStatus::ReachedInterrupt => QpStatus::Interrupted,
        HighsModelStatus::NotSet => QpStatus::Unsolved,
        HighsModelStatus::LoadError
        | HighsModelStatus::ModelError
        | HighsModelStatus::PresolveError
        | HighsModelStatus::SolveError
        | HighsModelStatus::PostsolveError
        | HighsModelStatus::ModelEmpty
        | HighsModelStatus::ObjectiveBound
        | HighsModelStatus::ObjectiveTarget
        | HighsModelStatus::Unknown
        | HighsModelStatus::ReachedSolutionLimit
        | HighsModelStatus::ReachedMemoryLimit => QpStatus::NumericalError,
        // The enum is non-exhaustive: a status of a newer HiGHS is no solution.
        _ => QpStatus::NumericalError,
    }
}

impl HighsQpSolver {
    /// Sets up the solver for `problem`'s H and A (its data is given to each solve).
    pub fn new(problem: &QpProblem) -> Result<Self, QpError> {
        problem.validate()?;
        if !problem.socs.is_empty() {
            return Err(QpError::Backend {
                backend: "highs",
                message: "HiGHS solves no second-order cones".into(),
            });
        }
        let n = problem.n();
        let rows = (0..problem.m())
            .map(|r| {
                (0..n)
                    .filter(|&j| problem.a[(r, j)] != 0.0)
                    .map(|j| (j, problem.a[(r, j)]))
                    .collect()
            })
            .collect();
        let hessian = (0..n)
            .map(|j| {
                (j..n)
                    .filter(|&i| problem.h[(i, j)] != 0.0)
                    .map(|i| (i, problem.h[(i, j)]))
                    .collect()
            })
            .collect();
        Ok(Self {
            rows,
            hessian,
            h: problem.h.clone(),
            n,
        })
    }
}

impl QpSolver for HighsQpSolver {
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let start = Instant::now();
        let mut pb = RowProblem::new();
        let cols: Vec<_> = (0..self.n)
            .map(|j| pb.add_column(data.f[j], bound(data.lb[j])..=bound(data.ub[j])))
            .collect();
        for (r, row) in self.rows.iter().enumerate() {
            pb.add_row(
                bound(data.bl[r])..=bound(data.bu[r]),
                row.iter().map(|&(j, v)| (cols[j], v)),
            );
        }
        let mut model = pb.optimise(Sense::Minimise);
        model.make_quiet();
        model.set_option("threads", 1);
        model
            .try_pass_hessian(
                HessianFormat::Triangular,
                self.hessian.iter().map(|c| c.iter().copied()),
            )
            .map_err(|e| QpError::Backend {
                backend: "highs",
                message: e.to_string(),
            })?;
        // A run that HiGHS ends with an error status (seen on a few closed-loop MPC QPs that
        // its active set does not finish) is an outcome, not malformed input.
        let Ok(solved) = model.try_solve() else {
            return Ok(QpSolution {
                x: DVector::zeros(self.n),
                y_bounds: DVector::zeros(self.n),
                y_rows: DVector::zeros(self.rows.len()),
                objective: f64::NAN,
                status: QpStatus::NumericalError,
                iterations: 0,
                solve_time: start.elapsed(),
            });
        };
        let mut status = status_of(solved.status());
        if status == QpStatus::Optimal
            && !matches!(
                solved.primal_solution_status(),
                HighsSolutionStatus::Feasible
            )
        {
            status = QpStatus::NumericalError;
        }
        let iterations = solved.qp_iteration_count().max(0) as usize;
        let sol = solved.get_solution();
        let x = DVector::from_column_slice(&sol.columns()[..self.n]);
        // HiGHS's duals satisfy H x + f − z − Aᵀ y = 0; the project's H x + f + y_b + Aᵀ y_r = 0.
        let y_bounds = -DVector::from_column_slice(&sol.dual_columns()[..self.n]);
        let y_rows = -DVector::from_column_slice(sol.dual_rows());
        let objective = 0.5 * x.dot(&(&self.h * &x)) + data.f.dot(&x);
        Ok(QpSolution {
            x,
            y_bounds,
            y_rows,
            objective,
            status,
            iterations,
            solve_time: start.elapsed(),
        })
    }

    fn reset_warm_start(&mut self) {}

    fn name(&self) -> &'static str {
        "highs"
    }
}

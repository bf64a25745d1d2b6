//! Reference back-end: the interior-point solver Clarabel on the sparse conic form.
//!
//! The QP is passed to Clarabel as `min ½ xᵀPx + qᵀx s.t. A x + s = b, s ∈ K` with P the upper
//! triangle of H, and one row per *finite* bound:
//!
//! - equality rows (`bl = bu`, `lb = ub`) in a zero cone, first;
//! - `x_i ≤ ub_i`, `−x_i ≤ −lb_i`, `A_j x ≤ bu_j`, `−A_j x ≤ −bl_j` in one nonnegative cone;
//! - each [`SocConstraint`] as `−G x + s = h`, `s` in a second-order cone.
//!
//! The CSC matrices are built once. A solve updates only q and b through Clarabel's data-update
//! API (presolve is off so that it is allowed); the problem is rebuilt only when the set of
//! finite bounds changes (a bound appears, disappears, or a row becomes an equality).
//! Interior-point methods cannot warm-start usefully, so every solve is cold.
//!
//! # Polishing
//!
//! An interior-point point keeps every constraint strictly inside by a margin of about
//! gap / multiplier: at a relative gap of 1e-12 on a QP whose objective is 1e6, a constraint
//! active with a multiplier of 0.1 is missed by ~1e-6 of its units, which on the MPC QPs moves
//! the inputs by 1e-5 f_max. Tightening the tolerance further makes Clarabel stall
//! (`AlmostSolved`). So, as OSQP does, the solution is *polished*: the constraints whose dual
//! exceeds their slack are taken as the active set, the equality-constrained QP on that set is
//! solved directly (active bounds fix their variables; the remaining KKT system is solved by
//! LU with two steps of iterative refinement), and the result replaces the interior-point
//! point only if it is primal feasible (every constraint within 1e-9 (1 + |bound|)) and dual
//! feasible (no multiplier of the wrong sign beyond 1e-9 (1 + max |y|)) — which, the QP being
//! strictly convex, makes it the optimum. Otherwise the interior-point point is returned as is.
//! Problems with cones are not polished.

use std::time::{Duration, Instant};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::bounds::{no_lower, no_upper};
use crate::checks::check_positive;
use crate::cholesky::cholesky_upper;
use crate::{QpData, QpError, QpProblem, QpSolution, QpSolver, QpStatus, SocConstraint};

/// Settings of [`ClarabelSolver`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ClarabelSettings {
    /// Absolute and relative tolerance on the duality gap, feasibility and infeasibility
    /// certificates. Default 1e-12: an interior-point x is only accurate to about the square
    /// root of the gap on weakly active constraints, and the reference must match the
    /// active-set solution to 1e-6; at 1e-9 some QPs differ by 5e-6.
    pub tol: f64,
    /// Interior-point iteration cap. Default 200.
    pub max_iter: u32,
    /// Time limit per solve (none by default).
    pub time_limit: Option<Duration>,
    /// Print Clarabel's iteration log. Default false.
    pub verbose: bool,
    /// Polish the interior-point solution on its active set (module docs). Default true.
    pub polish: bool,
}

impl ClarabelSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), QpError> {
        check_positive("tol", self.tol)?;
        if self.max_iter == 0 {
            return Err(QpError::InvalidSetting {
                field: "max_iter",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if let Some(t) = self.time_limit {
            check_positive("time_limit", t.as_secs_f64())?;
        }
        Ok(())
    }
}

impl Default for ClarabelSettings {
    fn default() -> Self {
        ClarabelSettings {
            tol: 1e-12,
            max_iter: 200,
            time_limit: None,
            verbose: false,
            polish: true,
        }
    }
}

/// How the bounds of one variable or general row enter the conic form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Free,
    Lower,
    Upper,
    Both,
    Equality,
}

fn kind_of(lo: f64, hi: f64) -> Kind {
    match (no_lower(lo), no_upper(hi)) {
        (true, true) => Kind::Free,
        (false, true) => Kind::Lower,
        (true, false) => Kind::Upper,
        (false, false) if lo == hi => Kind::Equality,
        (false, false) => Kind::Both,
    }
}

/// Where a Clarabel row comes from: constraint index (bounds 0..n, rows n..) and side.
#[derive(Debug, Clone, Copy)]
struct RowSource {
    constraint: usize,
    /// +1 for `C x ≤ b` and equalities, −1 for `−C x ≤ −b`.
    sign: f64,
    /// Take the lower (true) or upper bound as b.
    lower: bool,
}

/// The Clarabel back-end; see the [module documentation](self).
pub struct ClarabelSolver {
    settings: ClarabelSettings,
    n: usize,
    h: DMatrix<f64>,
    a: DMatrix<f64>,
    socs: Vec<SocConstraint>,
    p_csc: CscMatrix<f64>,
    kinds: Vec<Kind>,
    rows: Vec<RowSource>,
    q: Vec<f64>,
    b: Vec<f64>,
    solver: Option<DefaultSolver<f64>>,
}

impl std::fmt::Debug for ClarabelSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelSolver")
            .field("settings", &self.settings)
            .field("n", &self.n)
            .field("m", &self.a.nrows())
            .field("socs", &self.socs.len())
            .field("conic_rows", &self.b.len())
            .finish()
    }
}

impl ClarabelSolver {
    fn clarabel_settings(&self) -> DefaultSettings<f64> {
        let s = &self.settings;
        DefaultSettings {
            verbose: s.verbose,
            max_iter: s.max_iter,
            time_limit: s.time_limit.map_or(f64::INFINITY, |t| t.as_secs_f64()),
            tol_gap_abs: s.tol,
            tol_gap_rel: s.tol,
            tol_feas: s.tol,
            tol_infeas_abs: s.tol,
            tol_infeas_rel: s.tol,
            presolve_enable: false,
            input_sparse_dropzeros: false,
            ..DefaultSettings::default()
        }
    }

    /// The lower (`lower`) or upper bound of constraint `c`.
    fn bound(data: &QpData, c: usize, lower: bool) -> f64 {
        let (lo, hi) = data.limits(c);
        if lower {
            lo
        } else {
            hi
        }
    }

    /// Builds the conic rows for the current kinds and (re)creates the Clarabel solver.
    fn rebuild(&mut self, data: &QpData) -> Result<(), QpError> {
        let n = self.n;
        let nc = self.kinds.len();
        let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
        self.rows.clear();
        self.b.clear();
        let mut push_row = |rows: &mut Vec<RowSource>, c: usize, sign: f64, lower: bool| {
            let r = rows.len();
            if c < n {
                ii.push(r);
                jj.push(c);
                vv.push(sign);
            } else {
                for k in 0..n {
                    let v = self.a[(c - n, k)];
                    if v != 0.0 {
                        ii.push(r);
                        jj.push(k);
                        vv.push(sign * v);
                    }
                }
            }
            rows.push(RowSource {
                constraint: c,
                sign,
                lower,
            });
        };
        let mut rows = Vec::new();
        for c in 0..nc {
            if self.kinds[c] == Kind::Equality {
                push_row(&mut rows, c, 1.0, false);
            }
        }
        let n_eq = rows.len();
        for c in 0..nc {
            match self.kinds[c] {
                Kind::Upper => push_row(&mut rows, c, 1.0, false),
                Kind::Lower => push_row(&mut rows, c, -1.0, true),
                Kind::Both => {
                    push_row(&mut rows, c, 1.0, false);
                    push_row(&mut rows, c, -1.0, true);
                }
                Kind::Free | Kind::Equality => {}
            }
        }
        let n_ineq = rows.len() - n_eq;
        let mut cones = Vec::new();
        if n_eq > 0 {
            cones.push(SupportedConeT::ZeroConeT(n_eq));
        }
        if n_ineq > 0 {
            cones.push(SupportedConeT::NonnegativeConeT(n_ineq));
        }
        let mut r = rows.len();
        for soc in &self.socs {
            for i in 0..soc.g.nrows() {
                for k in 0..n {
                    let v = soc.g[(i, k)];
                    if v != 0.0 {
                        ii.push(r);
                        jj.push(k);
                        vv.push(-v);
                    }
                }
                r += 1;
            }
            cones.push(SupportedConeT::SecondOrderConeT(soc.g.nrows()));
        }
        for src in &rows {
            let v = Self::bound(data, src.constraint, src.lower);
            self.b.push(src.sign * v);
        }
        for soc in &self.socs {
            self.b.extend(soc.h.iter());
        }
        self.rows = rows;
        let a_csc = CscMatrix::new_from_triplets(r, n, ii, jj, vv);
        let solver = DefaultSolver::new(
            &self.p_csc,
            &self.q,
            &a_csc,
            &self.b,
            &cones,
            self.clarabel_settings(),
        )
        .map_err(|e| QpError::Backend {
            backend: "Clarabel",
            message: e.to_string(),
        })?;
        self.solver = Some(solver);
        Ok(())
    }
}

/// Relative primal and dual tolerance of the polished solution.
const POLISH_TOL: f64 = 1e-9;
/// Corrections of the guessed active set before polishing gives up.
const POLISH_ROUNDS: usize = 20;

/// Active side per constraint (bounds 0..n, rows n..): `None`, `Some(false)` lower,
/// `Some(true)` upper.
type Sides = Vec<Option<bool>>;

impl ClarabelSolver {
    /// The solution of the QP with the constraints of `side` as equalities (module docs):
    /// active bounds fix their variables and the KKT system of the rest is solved by LU with
    /// iterative refinement. `None` if it is singular.
    fn solve_on(
        &self,
        side: &Sides,
        data: &QpData,
    ) -> Option<(DVector<f64>, DVector<f64>, DVector<f64>)> {
        let n = self.n;
        let m = self.a.nrows();
        let f = &data.f;
        let bound = |c: usize, upper: bool| Self::bound(data, c, !upper);
        let mut x = DVector::<f64>::zeros(n);
        let mut free = Vec::with_capacity(n);
        for i in 0..n {
            match side[i] {
                Some(up) => x[i] = bound(i, up),
                None => free.push(i),
            }
        }
        let act: Vec<usize> = (0..m).filter(|&r| side[n + r].is_some()).collect();
        let (nf, nr) = (free.len(), act.len());
        let dim = nf + nr;
        // The fixed variables' contribution to the gradient and to the rows.
        let hx_fixed = &self.h * &x;
        let ax_fixed = &self.a * &x;
        let mut kkt = DMatrix::<f64>::zeros(dim, dim);
        let mut rhs = DVector::<f64>::zeros(dim);
        for (p, &i) in free.iter().enumerate() {
            for (q, &j) in free.iter().enumerate() {
                kkt[(p, q)] = self.h[(i, j)];
            }
            rhs[p] = -f[i] - hx_fixed[i];
        }
        for (q, &r) in act.iter().enumerate() {
            for (p, &i) in free.iter().enumerate() {
                let v = self.a[(r, i)];
                kkt[(nf + q, p)] = v;
                kkt[(p, nf + q)] = v;
            }
            rhs[nf + q] = bound(n + r, side[n + r] == Some(true)) - ax_fixed[r];
        }
        let lu = kkt.clone().lu();
        let mut sol = lu.solve(&rhs)?;
        for _ in 0..2 {
            let res = &rhs - &kkt * &sol;
            sol += lu.solve(&res)?;
        }
        if sol.iter().any(|v| !v.is_finite()) {
            return None;
        }
        for (p, &i) in free.iter().enumerate() {
            x[i] = sol[p];
        }
        let mut y_rows = DVector::<f64>::zeros(m);
        for (q, &r) in act.iter().enumerate() {
            y_rows[r] = sol[nf + q];
        }
        // Multipliers of the fixed variables from stationarity.
        let grad = &self.h * &x + f + self.a.transpose() * &y_rows;
        let mut y_bounds = DVector::<f64>::zeros(n);
        for i in 0..n {
            if side[i].is_some() {
                y_bounds[i] = -grad[i];
            }
        }
        Some((x, y_bounds, y_rows))
    }

    /// The polished solution (module docs), or `None` if no primal and dual feasible
    /// solution of an equality-constrained subproblem was found.
    ///
    /// The first guess of the active set are the constraints whose dual exceeds their slack.
    /// That comparison depends on the units of each row, so a constraint that is only weakly
    /// inactive (or weakly active) may be misclassified; each round therefore drops the
    /// constraints whose multiplier has the wrong sign and adds the violated ones, until the
    /// solution is primal and dual feasible.
    fn polish(
        &self,
        data: &QpData,
        z: &[f64],
        slack: &[f64],
    ) -> Option<(DVector<f64>, DVector<f64>, DVector<f64>)> {
        let n = self.n;
        let m = self.a.nrows();
        let nc = n + m;
        let eq = |c: usize| self.kinds[c] == Kind::Equality;
        // The larger dual wins if both sides of a row look active.
        let mut side: Sides = vec![None; nc];
        let mut best = vec![0.0f64; nc];
        for (r, src) in self.rows.iter().enumerate() {
            let c = src.constraint;
            if eq(c) || (z[r] > slack[r] && z[r] > best[c]) {
                side[c] = Some(!src.lower);
                best[c] = if eq(c) { f64::INFINITY } else { z[r] };
            }
        }
        for _ in 0..POLISH_ROUNDS {
            let (x, mut y_bounds, mut y_rows) = self.solve_on(&side, data)?;
            let ax = &self.a * &x;
            let ymax = y_bounds.amax().max(y_rows.amax());
            let dual_tol = POLISH_TOL * (1.0 + ymax);
            let mut changed = false;
            for c in 0..nc {
                let (lo, hi) = data.limits(c);
                let v = if c < n { x[c] } else { ax[c - n] };
                match side[c] {
                    None => {
                        if !no_lower(lo) && v < lo - POLISH_TOL * (1.0 + lo.abs()) {
                            side[c] = Some(false);
                            changed = true;
                        } else if !no_upper(hi) && v > hi + POLISH_TOL * (1.0 + hi.abs()) {
                            side[c] = Some(true);
                            changed = true;
                        }
                    }
                    Some(up) if !eq(c) => {
                        let y = if c < n { y_bounds[c] } else { y_rows[c - n] };
                        if (if up { -y } else { y }) > dual_tol {
                            side[c] = None;
                            changed = true;
                        }
                    }
                    Some(_) => {}
                }
            }
            if changed {
                continue;
            }
            // Tiny wrong-signed multipliers are zero.
            for c in 0..nc {
                if let Some(up) = side[c] {
                    let y = if c < n {
                        &mut y_bounds[c]
                    } else {
                        &mut y_rows[c - n]
                    };
                    if !eq(c) && (if up { *y < 0.0 } else { *y > 0.0 }) {
                        *y = 0.0;
                    }
                }
            }
            return Some((x, y_bounds, y_rows));
        }
        None
    }
}

impl ClarabelSolver {
    /// Sets Clarabel up for the H, A and cones of `problem` (its data are loaded as the
    /// first data but not solved).
    pub fn new(problem: &QpProblem, settings: ClarabelSettings) -> Result<Self, QpError> {
        settings.validate()?;
        problem.validate()?;
        // Same problem class as the active-set back-end: reject a non-PD H by name.
        cholesky_upper(&problem.h)?;
        let n = problem.n();
        let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
        for j in 0..n {
            for i in 0..=j {
                let v = 0.5 * (problem.h[(i, j)] + problem.h[(j, i)]);
                if v != 0.0 || i == j {
                    ii.push(i);
                    jj.push(j);
                    vv.push(v);
                }
            }
        }
        let p_csc = CscMatrix::new_from_triplets(n, n, ii, jj, vv);
        let mut s = ClarabelSolver {
            settings,
            n,
            h: problem.h.clone(),
            a: problem.a.clone(),
            socs: problem.socs.clone(),
            p_csc,
            kinds: Vec::new(),
            rows: Vec::new(),
            q: problem.data.f.as_slice().to_vec(),
            b: Vec::new(),
            solver: None,
        };
        s.kinds = kinds(&problem.data);
        s.rebuild(&problem.data)?;
        Ok(s)
    }

    /// The settings in use.
    pub fn settings(&self) -> &ClarabelSettings {
        &self.settings
    }
}

/// Clarabel's status as a [`QpStatus`], one to one.
fn status_of(status: SolverStatus) -> QpStatus {
    match status {
        SolverStatus::Solved => QpStatus::Optimal,
        SolverStatus::AlmostSolved => QpStatus::Inaccurate,
        SolverStatus::PrimalInfeasible => QpStatus::Infeasible,
        SolverStatus::AlmostPrimalInfeasible => QpStatus::AlmostInfeasible,
        // Dual infeasibility cannot hold with H positive definite; Clarabel reports it only
        // when it breaks down numerically.
        SolverStatus::DualInfeasible => QpStatus::DualInfeasible,
        SolverStatus::AlmostDualInfeasible => QpStatus::AlmostDualInfeasible,
        SolverStatus::MaxIterations => QpStatus::MaxIterations,
        SolverStatus::MaxTime => QpStatus::MaxTime,
        SolverStatus::NumericalError => QpStatus::NumericalError,
        SolverStatus::InsufficientProgress => QpStatus::InsufficientProgress,
        SolverStatus::CallbackTerminated => QpStatus::Interrupted,
        SolverStatus::Unsolved => QpStatus::Unsolved,
    }
}

impl QpSolver for ClarabelSolver {
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let start = Instant::now();
        let n = self.n;
        let m = self.a.nrows();
        data.validate(n, m)?;
        self.q.copy_from_slice(data.f.as_slice());
        let new_kinds = kinds(data);
        let updated = new_kinds == self.kinds
            && self
                .solver
                .as_ref()
                .is_some_and(|s| s.is_data_update_allowed());
        if updated {
            for (bi, src) in self.b.iter_mut().zip(&self.rows) {
                *bi = src.sign * Self::bound(data, src.constraint, src.lower);
            }
            // The cone rows (h of each SOC) at the end of b never change.
            let solver = self.solver.as_mut().expect("solver exists");
            let ok = solver.update_q(&self.q).is_ok() && solver.update_b(&self.b).is_ok();
            if !ok {
                self.rebuild(data)?;
            }
        } else {
            self.kinds = new_kinds;
            self.rebuild(data)?;
        }
        let solver = self.solver.as_mut().expect("solver exists");
        solver.solve();
        let sol = &solver.solution;
        let status = status_of(sol.status);
        let x = DVector::from_column_slice(&sol.x);
        let mut y_bounds = DVector::zeros(n);
        let mut y_rows = DVector::zeros(m);
        for (src, &z) in self.rows.iter().zip(&sol.z) {
            let c = src.constraint;
            if c < n {
                y_bounds[c] += src.sign * z;
            } else {
                y_rows[c - n] += src.sign * z;
            }
        }
        let (z, slack, iterations) = (sol.z.clone(), sol.s.clone(), sol.iterations as usize);
        let (mut x, mut status) = (x, status);
        if self.settings.polish && self.socs.is_empty() && status.is_solved() {
            if let Some((px, pyb, pyr)) = self.polish(data, &z, &slack) {
                x = px;
                y_bounds = pyb;
                y_rows = pyr;
                status = QpStatus::Optimal;
            }
        }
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
        "clarabel"
    }
}

fn kinds(data: &QpData) -> Vec<Kind> {
    (0..data.n() + data.m())
        .map(|c| {
            let (lo, hi) = data.limits(c);
            kind_of(lo, hi)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn every_clarabel_status_has_its_own_qp_status() {
        let all = [
            SolverStatus::Unsolved,
            SolverStatus::Solved,
            SolverStatus::PrimalInfeasible,
            SolverStatus::DualInfeasible,
            SolverStatus::AlmostSolved,
            SolverStatus::AlmostPrimalInfeasible,
            SolverStatus::AlmostDualInfeasible,
            SolverStatus::MaxIterations,
            SolverStatus::MaxTime,
            SolverStatus::NumericalError,
            SolverStatus::InsufficientProgress,
            SolverStatus::CallbackTerminated,
        ];
        let mapped: HashSet<QpStatus> = all.iter().map(|&s| status_of(s)).collect();
        assert_eq!(mapped.len(), all.len(), "{mapped:?}");
        assert!(!mapped.contains(&QpStatus::Cutoff));
        assert_eq!(status_of(SolverStatus::Solved), QpStatus::Optimal);
        assert_eq!(status_of(SolverStatus::MaxTime), QpStatus::MaxTime);
        assert_eq!(
            status_of(SolverStatus::NumericalError),
            QpStatus::NumericalError
        );
    }
}

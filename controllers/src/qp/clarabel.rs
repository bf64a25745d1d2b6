//! Reference back-end: the interior-point solver Clarabel on the sparse conic form.
//!
//! The QP is passed to Clarabel as `min ½ xᵀPx + qᵀx s.t. A x + s = b, s ∈ K` with P the upper
//! triangle of H, and one row per *finite* bound:
//!
//! - equality rows (`bl = bu`, `lb = ub`) in a zero cone, first;
//! - `x_i ≤ ub_i`, `−x_i ≤ −lb_i`, `A_j x ≤ bu_j`, `−A_j x ≤ −bl_j` in one nonnegative cone;
//! - each [`SocConstraint`](super::SocConstraint) as `−G x + s = h`, `s` in a second-order cone.
//!
//! The CSC matrices are built once. A solve updates only q and b through Clarabel's data-update
//! API (presolve is off so that it is allowed); the problem is rebuilt only when the set of
//! finite bounds changes (a bound appears, disappears, or a row becomes an equality).
//! Interior-point methods cannot warm-start usefully, so every solve is cold.

use std::time::{Duration, Instant};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::{
    check_positive, cholesky_upper, no_lower, no_upper, validate_data, QpError, QpProblem,
    QpSolution, QpSolver, QpStatus, SocConstraint,
};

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

    fn bound(c: usize, lower: bool, n: usize, bounds: [&DVector<f64>; 4]) -> f64 {
        let [lb, ub, bl, bu] = bounds;
        match (c < n, lower) {
            (true, true) => lb[c],
            (true, false) => ub[c],
            (false, true) => bl[c - n],
            (false, false) => bu[c - n],
        }
    }

    /// Builds the conic rows for the current kinds and (re)creates the Clarabel solver.
    fn rebuild(&mut self, bounds: [&DVector<f64>; 4]) -> Result<(), QpError> {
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
            let v = Self::bound(src.constraint, src.lower, n, bounds);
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

impl QpSolver for ClarabelSolver {
    type Settings = ClarabelSettings;

    fn setup(problem: &QpProblem, settings: ClarabelSettings) -> Result<Self, QpError> {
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
            q: problem.f.as_slice().to_vec(),
            b: Vec::new(),
            solver: None,
        };
        s.kinds = kinds(n, &problem.lb, &problem.ub, &problem.bl, &problem.bu);
        s.rebuild([&problem.lb, &problem.ub, &problem.bl, &problem.bu])?;
        Ok(s)
    }

    fn solve(
        &mut self,
        f: &DVector<f64>,
        lb: &DVector<f64>,
        ub: &DVector<f64>,
        bl: &DVector<f64>,
        bu: &DVector<f64>,
    ) -> Result<QpSolution, QpError> {
        let start = Instant::now();
        let n = self.n;
        let m = self.a.nrows();
        validate_data(n, m, f, lb, ub, bl, bu)?;
        self.q.copy_from_slice(f.as_slice());
        let new_kinds = kinds(n, lb, ub, bl, bu);
        let bounds = [lb, ub, bl, bu];
        let updated = new_kinds == self.kinds
            && self
                .solver
                .as_ref()
                .is_some_and(|s| s.is_data_update_allowed());
        if updated {
            for (bi, src) in self.b.iter_mut().zip(&self.rows) {
                *bi = src.sign * Self::bound(src.constraint, src.lower, n, bounds);
            }
            // The cone rows (h of each SOC) at the end of b never change.
            let solver = self.solver.as_mut().expect("solver exists");
            let ok = solver.update_q(&self.q).is_ok() && solver.update_b(&self.b).is_ok();
            if !ok {
                self.rebuild(bounds)?;
            }
        } else {
            self.kinds = new_kinds;
            self.rebuild(bounds)?;
        }
        let solver = self.solver.as_mut().expect("solver exists");
        solver.solve();
        let sol = &solver.solution;
        let status = match sol.status {
            SolverStatus::Solved => QpStatus::Optimal,
            SolverStatus::AlmostSolved => QpStatus::Inaccurate,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
            // Stopped without a usable point (dual infeasibility cannot happen with H positive
            // definite; Clarabel reports it only when it breaks down numerically).
            SolverStatus::DualInfeasible
            | SolverStatus::AlmostDualInfeasible
            | SolverStatus::NumericalError
            | SolverStatus::InsufficientProgress
            | SolverStatus::Unsolved
            | SolverStatus::CallbackTerminated => QpStatus::MaxIterations,
        };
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
        let objective = 0.5 * x.dot(&(&self.h * &x)) + f.dot(&x);
        Ok(QpSolution {
            x,
            y_bounds,
            y_rows,
            objective,
            status,
            iterations: sol.iterations as usize,
            solve_time: start.elapsed(),
        })
    }

    fn reset_warm_start(&mut self) {}

    fn name(&self) -> &'static str {
        "clarabel"
    }
}

fn kinds(
    n: usize,
    lb: &DVector<f64>,
    ub: &DVector<f64>,
    bl: &DVector<f64>,
    bu: &DVector<f64>,
) -> Vec<Kind> {
    (0..n)
        .map(|i| kind_of(lb[i], ub[i]))
        .chain((0..bl.len()).map(|j| kind_of(bl[j], bu[j])))
        .collect()
}

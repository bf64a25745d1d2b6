//! Warm-started dense dual active-set QP solver (Goldfarb–Idnani / DAQP style).
//!
//! # Why hand-written
//!
//! The MPC solves one dense QP of ~120–200 variables per control period with the *same* H and
//! A and new `f` and bounds; the optimal working set barely changes between periods. A dual
//! active-set method that keeps its factorisations and restarts from the previous working set
//! needs only a few cheap iterations for such a sequence. No maintained Rust crate offers a
//! warm-started dense dual active-set QP (the interior-point and ADMM crates cannot exploit
//! the previous working set), so this module implements one.
//!
//! # Method
//!
//! The method is the dual active-set algorithm of Goldfarb & Idnani (1983), in the
//! organisation of DAQP (Arnström, Bemporad & Axehill 2022), specialised to a QP whose H and A
//! are fixed at setup:
//!
//! - D. Goldfarb, A. Idnani, "A numerically stable dual method for solving strictly convex
//!   quadratic programs", *Mathematical Programming* 27, 1–33 (1983).
//! - D. Arnström, A. Bemporad, D. Axehill, "A dual active-set solver for embedded quadratic
//!   programming using recursive LDLᵀ updates", *IEEE Transactions on Automatic Control*
//!   67(8), 4362–4369 (2022).
//!
//! With H = RᵀR (Cholesky, once) the QP is the least-distance problem
//! `min ½‖u‖² s.t. lo ≤ M u ≤ hi` in u = R x + R⁻ᵀ f, where the rows of M are the general
//! rows `A R⁻¹` and, for the simple bounds, the rows of `R⁻¹`. Every row j (bounds first, then
//! general rows) is normalised by σ_j = ‖M_j‖, so the Gram matrix Ĝ = M̂ M̂ᵀ (equivalently
//! `D⁻¹ [I; A] H⁻¹ [I; A]ᵀ D⁻¹`) has a unit diagonal. Ĝ is precomputed at setup; a solve
//! then costs one product `ĉ₀ = −D⁻¹[I; A]H⁻¹ f = −Ĝ[·, ..n] (σ ⊙ f)` (the normalised
//! constraint values of the unconstrained minimiser) plus the iterations. With multipliers λ
//! on the working set W the constraint values are `ĉ = ĉ₀ − Ĝ_{·W} λ` and x is read off the
//! bound rows (`x_i = σ_i ĉ_i`), so u itself is never formed.
//!
//! Each iteration solves the equality-constrained subproblem on W, `Ĝ_WW λ* = ĉ₀_W − b_W`
//! (b the active side of each row), with an LDLᵀ factorisation of Ĝ_WW that is updated by one
//! row when a constraint is added and by the rank-one downdate of Gill, Golub, Murray &
//! Saunders (1974) when one is removed — it is never refactorised during a solve. If λ* has a
//! multiplier of the wrong sign, λ moves towards λ* until the first one reaches zero and that
//! constraint leaves W; otherwise λ = λ* and the most violated constraint (in normalised
//! units, i.e. distance in u-space) enters W. A constraint that is linearly dependent on W
//! makes the factorisation singular; λ then moves along the null direction of Ĝ_WW until a
//! multiplier reaches zero, and if none does the dual is unbounded, which proves the primal
//! infeasible ([`QpStatus::Infeasible`]).
//!
//! Both sides of a two-sided row (and of a simple bound) share one row of M; the active side
//! is a flag and the sign of its multiplier (λ ≥ 0 at the upper side, λ ≤ 0 at the lower).
//! Rows with `lo = hi` are equalities whose multiplier is free; they are put in W first on a
//! cold start and never leave it.
//!
//! # Final refinement
//!
//! Ĝ is formed from the explicit inverse R⁻¹ and the LDLᵀ factors of Ĝ_WW are updated, never
//! refactorised, so the working-set solution carries errors of order cond(H)·ε in the
//! directions that H weights least, and ĉ cancels terms of the size of f (an exact penalty
//! ρ ~ 1e6 on the slacks of a soft constraint makes ĉ₀ and λ of that size while their
//! difference is O(1)). On badly scaled QPs (H eigenvalues spread over 1e8) that leaves
//! residuals of 1e-8 relative in the active rows, above the primal tolerance. So once the
//! optimal working set is found, its equality-constrained KKT system
//!
//! ```text
//! H x + C_Wᵀ y = −f,   C_W x = b_W
//! ```
//!
//! is refined: the residuals are computed from the original H, f and A (kept at setup), and
//! the correction `Ĝ_WW δλ = (P r_dual)_W − r_primal`, `δx = σ ⊙ (P r_dual − Ĝ_{·W} δλ)` is
//! solved with the factors at hand (an approximate inverse is enough: each step gains the
//! digits that Ĝ lost). Refinement stops when the residuals are 1e-3 of the tolerances (at
//! most three steps; usually one) and the solve is [`QpStatus::Inaccurate`] if they stay
//! above them. Active bounds are set exactly; multipliers that refinement pushed across zero
//! are set to zero. The refined x, y and objective (½ xᵀHx + fᵀx evaluated directly) are
//! returned; the working set and λ kept for the warm start are those of the iteration.
//!
//! # Warm start
//!
//! Ĝ_WW depends only on W, not on `f` or the bounds, so the working set, its LDLᵀ factors and
//! the optimal multipliers of the previous solve stay valid: the previous λ is dual feasible
//! for any new `f` and bounds. A warm solve keeps them, moves each row to the side its
//! multiplier's sign asks for, and drops rows whose active side became unbounded. Rows whose
//! equality status changed are handled the same way. After a solve that did not end optimal
//! the next solve is cold.
//!
//! # Branch and bound
//!
//! A branch and bound over this solver (DESIGN §6, MILP MPC) solves one QP per node with the
//! H and A of the root and the bounds of the node (binaries fixed by `lb = ub`). The hooks it
//! needs follow the organisation of DAQP's branch and bound (`bnb.c` of
//! [darnstrom/daqp](https://github.com/darnstrom/daqp)):
//!
//! - [`ActiveSetSolver::working_set`] reads the working set a solve ended with (DAQP keeps it
//!   per node, `daqp_save_warmstart`);
//! - [`ActiveSetSolver::solve_from`] solves new data starting from a stored [`WorkingSet`] with
//!   its multipliers, so a child starts from its parent (`daqp_warmstart_node`). Entries whose
//!   side became unbounded, all-zero rows and rows that are linearly dependent on the entries
//!   before them are left out; the rest keep their multipliers, which stay dual feasible.
//!   The leading part of the current working set that agrees with the stored one keeps its
//!   factors (DAQP's `n_clean` prefix), so a depth-first search refactorises only what
//!   differs. Newly fixed variables enter as equalities on the first iterations; a plain
//!   [`QpSolver::solve`] right after the parent's solve continues from the parent's factors;
//! - [`ActiveSetSettings::time_limit`] ends a solve with [`QpStatus::MaxTime`] (DAQP's
//!   `time_limit`, checked here at every iteration rather than every 32nd);
//! - [`ActiveSetSettings::objective_cutoff`] ends a solve with [`QpStatus::Cutoff`] as soon as
//!   the dual objective exceeds it (DAQP's `fval_bound`, which DAQP reports as infeasible);
//! - [`ActiveSetSolver::dual_objective`] is the dual objective at the multipliers the solve
//!   ended with. Every iterate of the method is dual feasible, so it is a lower bound on the
//!   optimal value after any outcome (+∞ after a proof of infeasibility), and it increases
//!   monotonically over the iterations: a node stopped by its time limit still has a bound.
//!
//! With λ on W the dual objective of the least-distance problem is
//! `−½ λᵀĜ_WWλ + λᵀ(ĉ₀ − b)_W = ½ λᵀ(ĉ₀ + ĉ)_W − λᵀ b_W` (since `Ĝ_WW λ = ĉ₀_W − ĉ_W`), and the
//! QP's objective is the least-distance one minus `½ fᵀH⁻¹f = −½ (σ ⊙ f)ᵀ ĉ₀[..n]`, so the
//! bound costs O(n + |W|).

//! # Cost
//!
//! Setup is O((n+m)² n) time and (n+m)² + (n+1)² doubles of memory (Ĝ and the LDLᵀ factor;
//! 1.3 MB for n = 195, m = 150; H and A are kept as well). A solve is O((n+m) n) for ĉ₀ plus
//! O((n+m)|W| + |W|²) per iteration, and O(n² + (n+|W|) n + |W|²) per refinement step;
//! `solve` allocates nothing except the returned [`QpSolution`].

use std::time::{Duration, Instant};

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use super::kernels::{
    axpy, axpy4, backward_unit_lower_t, dot, dot4, forward_unit_lower, Arith, Plain,
};
use super::{
    check_positive, cholesky_upper, no_lower, no_upper, QpData, QpError, QpProblem, QpSolution,
    QpSolver, QpStatus,
};

/// Settings of [`ActiveSetSolver`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ActiveSetSettings {
    /// A constraint counts as violated when it exceeds its bound by more than
    /// `primal_tol · (1 + |bound|)` in its own units. Default 1e-9.
    pub primal_tol: f64,
    /// A multiplier (of a normalised row) counts as having the wrong sign below `−dual_tol`.
    /// Default 1e-12.
    pub dual_tol: f64,
    /// A row whose pivot in the LDLᵀ factorisation of the normalised Gram matrix (unit
    /// diagonal, so the pivot is the squared sine of its angle to the span of the working
    /// set in the H⁻¹ metric) falls below this is treated as linearly dependent. Default 1e-10.
    pub sing_tol: f64,
    /// Iteration cap per solve (one iteration adds or removes one constraint). Default 5000.
    pub max_iter: usize,
    /// Start from the previous optimal working set. Default true.
    pub warm_start: bool,
    /// Wall-time limit per solve, counted from the start of [`QpSolver::solve`] and checked
    /// at every iteration; the solve then ends with [`QpStatus::MaxTime`] and the last iterate.
    /// None by default.
    pub time_limit: Option<Duration>,
    /// End a solve with [`QpStatus::Cutoff`] as soon as the dual objective (a lower bound on
    /// the optimal value, see [`ActiveSetSolver::dual_objective`]) exceeds this value: a
    /// branch and bound passes its incumbent's objective to stop nodes that cannot beat it.
    /// Checked whenever the multipliers of a working set are dual feasible. None by default.
    pub objective_cutoff: Option<f64>,
}

impl ActiveSetSettings {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<(), QpError> {
        check_positive("primal_tol", self.primal_tol)?;
        check_positive("dual_tol", self.dual_tol)?;
        check_positive("sing_tol", self.sing_tol)?;
        if self.sing_tol >= 1.0 {
            return Err(QpError::InvalidSetting {
                field: "sing_tol",
                value: self.sing_tol,
                reason: "must be below 1 (pivots of a unit-diagonal matrix)",
            });
        }
        if self.max_iter == 0 {
            return Err(QpError::InvalidSetting {
                field: "max_iter",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        check_time_limit(self.time_limit)?;
        check_cutoff(self.objective_cutoff)?;
        Ok(())
    }
}

fn check_time_limit(limit: Option<Duration>) -> Result<(), QpError> {
    match limit {
        Some(t) => check_positive("time_limit", t.as_secs_f64()),
        None => Ok(()),
    }
}

fn check_cutoff(cutoff: Option<f64>) -> Result<(), QpError> {
    match cutoff {
        Some(c) if c.is_nan() => Err(QpError::InvalidSetting {
            field: "objective_cutoff",
            value: c,
            reason: "must be a number",
        }),
        _ => Ok(()),
    }
}

impl Default for ActiveSetSettings {
    fn default() -> Self {
        ActiveSetSettings {
            primal_tol: 1e-9,
            dual_tol: 1e-12,
            sing_tol: 1e-10,
            max_iter: 5000,
            warm_start: true,
            time_limit: None,
            objective_cutoff: None,
        }
    }
}

/// A working set of [`ActiveSetSolver`]: the constraints held at one of their bounds, in
/// factorisation order, each with its side and its multiplier. Constraints are numbered as
/// the rows of the solver: variable bound `i` as `i` (0..n), general row `r` as `n + r`.
///
/// Read one with [`ActiveSetSolver::working_set`] and start a solve from it with
/// [`ActiveSetSolver::solve_from`]; the multipliers are kept so that the start is the dual
/// point the set ended with. A set built by [`WorkingSet::from_constraints`] starts with zero
/// multipliers (also dual feasible).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WorkingSet {
    entries: Vec<WorkingEntry>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct WorkingEntry {
    index: usize,
    upper: bool,
    /// Multiplier of the normalised row (the solver's λ).
    lam: f64,
}

impl WorkingSet {
    /// The empty working set (a cold start).
    pub fn new() -> Self {
        Self::default()
    }

    /// Constraints `(index, at the upper side)` with zero multipliers.
    pub fn from_constraints(constraints: impl IntoIterator<Item = (usize, bool)>) -> Self {
        WorkingSet {
            entries: constraints
                .into_iter()
                .map(|(index, upper)| WorkingEntry {
                    index,
                    upper,
                    lam: 0.0,
                })
                .collect(),
        }
    }

    /// Number of constraints in the set.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// `true` if the set holds no constraint.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// `(index, at the upper side)` of each constraint, in factorisation order. The side of an
    /// equality row is immaterial.
    pub fn iter(&self) -> impl Iterator<Item = (usize, bool)> + '_ {
        self.entries.iter().map(|e| (e.index, e.upper))
    }

    /// The set with every constraint index `j` replaced by `map(j)`, sides and multipliers
    /// kept; entries mapped to `None` are left out. An MPC's working set shifted by one step
    /// is the start of the next period's QP (the multipliers keep their signs, so it stays
    /// dual feasible).
    pub fn mapped(&self, mut map: impl FnMut(usize) -> Option<usize>) -> WorkingSet {
        WorkingSet {
            entries: self
                .entries
                .iter()
                .filter_map(|e| map(e.index).map(|index| WorkingEntry { index, ..*e }))
                .collect(),
        }
    }

    /// The side of constraint `index` (`Some(true)` upper) if it is in the set.
    pub fn side(&self, index: usize) -> Option<bool> {
        self.entries
            .iter()
            .find(|e| e.index == index)
            .map(|e| e.upper)
    }
}

/// How a solve picks its first working set.
#[derive(Debug, Clone, Copy)]
enum Start<'a> {
    /// The previous one if warm starts are on and it is valid, else cold.
    Previous,
    /// The given one.
    From(&'a WorkingSet),
}

/// The dual active-set back-end; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct ActiveSetSolver {
    settings: ActiveSetSettings,
    n: usize,
    m: usize,
    /// n + m constraints: bounds 0..n, general rows n..n+m.
    nc: usize,

    // ---- fixed at setup (row-major flat storage) ----
    /// nc×nc normalised Gram matrix.
    gram: Vec<f64>,
    /// σ_j and 1/σ_j (1/σ_j = 0 for an all-zero general row).
    sigma: Vec<f64>,
    inv_sigma: Vec<f64>,
    /// General rows that are identically zero (never enter W).
    zero_row: Vec<bool>,
    zero_rows: Vec<usize>,
    /// Rows of Ĝ with many exact zeros (block-diagonal H, e.g. slack variables) are used
    /// through their nonzero segments: `segs[seg_ptr[j]..seg_ptr[j + 1]]` as (start, end).
    sparse_row: Vec<bool>,
    seg_ptr: Vec<usize>,
    segs: Vec<(usize, usize)>,
    /// The original H (n×n) and A (m×n), for the residuals of the final refinement.
    h_rows: SparseRows,
    a_rows: SparseRows,

    // ---- per solve ----
    /// Normalised constraint values of the unconstrained minimiser.
    c0: Vec<f64>,
    /// σ ⊙ f (bound rows), scratch of `load_linear_term`.
    sf: Vec<f64>,
    /// Normalised constraint values at the current multipliers.
    c: Vec<f64>,
    /// Normalised bounds (±∞ for none).
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Normalised primal tolerance per row.
    tol: Vec<f64>,
    is_eq: Vec<bool>,
    /// The bounds as given (original units), for the final refinement.
    lo_raw: Vec<f64>,
    hi_raw: Vec<f64>,
    /// Refined solution of the last optimal solve: x, and y per position of W (original units).
    x_ref: Vec<f64>,
    y_ref: Vec<f64>,
    /// Objective at `x_ref`.
    obj_ref: f64,
    /// Scratch of the refinement: H x, stationarity residual, σ ⊙ residual, corrections.
    hx: Vec<f64>,
    r_dual: Vec<f64>,
    s_dual: Vec<f64>,
    dx: Vec<f64>,
    r_primal: Vec<f64>,
    dlam: Vec<f64>,

    // ---- working set ----
    active: Vec<bool>,
    /// +∞ for rows in W and all-zero rows, 0 otherwise (masks the violation search).
    skip: Vec<f64>,
    upper: Vec<bool>,
    /// Constraint indices in W, in factorisation order.
    ws: Vec<usize>,
    lam: Vec<f64>,
    lam_star: Vec<f64>,
    /// Unit lower-triangular factor, stride `ld`, row i holds L[i, 0..i].
    l: Vec<f64>,
    ld: usize,
    d: Vec<f64>,
    /// Forward-substitution cache of the subproblem right-hand side, valid for rows < fwd_valid.
    y: Vec<f64>,
    fwd_valid: usize,
    /// Position of a linearly dependent row in W (always the last one).
    sing: Option<usize>,
    /// Scratch for the LDLᵀ downdate.
    w: Vec<f64>,
    /// The working set is the optimum of the previous solve.
    warm_valid: bool,
    /// Outcome of the last solve (None before the first and after a rejected one).
    last_status: Option<QpStatus>,
    /// Marks of constraint indices while a given working set is checked (all false between).
    seen: Vec<bool>,
    /// The CPU has AVX2 and FMA (checked once at setup).
    use_fma: bool,
}

impl ActiveSetSolver {
    /// Sets the solver up for the H and A of `problem`: Cholesky factor, normalised Gram
    /// matrix (its data are not solved). Cones are rejected.
    pub fn new(problem: &QpProblem, settings: ActiveSetSettings) -> Result<Self, QpError> {
        Self::build(problem, settings)
    }

    /// The working set the last solve ended with, with its multipliers: after
    /// [`QpStatus::Optimal`] or [`QpStatus::Inaccurate`] the optimal one, after any other
    /// outcome that of the last iterate (still dual feasible, so still a valid start; a
    /// linearly dependent last row is left out). Pass it to [`Self::solve_from`] to start a
    /// later solve (a child node) from it.
    pub fn working_set(&self) -> WorkingSet {
        let k = self.sing.unwrap_or(self.ws.len());
        WorkingSet {
            entries: self.ws[..k]
                .iter()
                .zip(&self.lam)
                .map(|(&j, &lam)| WorkingEntry {
                    index: j,
                    upper: self.upper[j],
                    lam,
                })
                .collect(),
        }
    }

    /// The settings in use.
    pub fn settings(&self) -> &ActiveSetSettings {
        &self.settings
    }

    /// Changes the time limit of later solves ([`ActiveSetSettings::time_limit`]), e.g. to the
    /// time a branch and bound has left.
    pub fn set_time_limit(&mut self, limit: Option<Duration>) -> Result<(), QpError> {
        check_time_limit(limit)?;
        self.settings.time_limit = limit;
        Ok(())
    }

    /// Changes the objective cutoff of later solves ([`ActiveSetSettings::objective_cutoff`]),
    /// e.g. to the objective of a new incumbent.
    pub fn set_objective_cutoff(&mut self, cutoff: Option<f64>) -> Result<(), QpError> {
        check_cutoff(cutoff)?;
        self.settings.objective_cutoff = cutoff;
        Ok(())
    }

    /// Solves `data` starting from the working set `start` (with its multipliers) instead of
    /// the previous one, whatever [`ActiveSetSettings::warm_start`] says: a child node of a
    /// branch and bound starts from its parent's [`Self::working_set`]. Entries that are no
    /// longer valid for `data` are left out (see the [module documentation](self)).
    ///
    /// An entry naming a constraint outside `0..n + m`, or one named twice, is an
    /// [`QpError::InvalidWorkingSet`].
    pub fn solve_from(&mut self, data: &QpData, start: &WorkingSet) -> Result<QpSolution, QpError> {
        let t0 = Instant::now();
        self.last_status = None;
        data.validate(self.n, self.m)?;
        self.check_working_set(start)?;
        Ok(self.solve_inner(data, Start::From(start), t0))
    }

    /// The dual objective at the multipliers the last solve ended with, in the units of the
    /// QP's objective `½ xᵀHx + fᵀx`. Every iterate of the method is dual feasible, so this is
    /// a lower bound on the optimal value of the last QP whatever the outcome: equal to the
    /// optimal value (to rounding) after [`QpStatus::Optimal`], below it after
    /// [`QpStatus::MaxIterations`], [`QpStatus::MaxTime`] and above the cutoff after
    /// [`QpStatus::Cutoff`]; +∞ after [`QpStatus::Infeasible`] (no point, an infinite optimal
    /// value); −∞ before the first solve, after a rejected one and after
    /// [`QpStatus::NumericalError`]. O(n + |W|).
    pub fn dual_objective(&self) -> f64 {
        match self.last_status {
            None | Some(QpStatus::NumericalError) => f64::NEG_INFINITY,
            Some(QpStatus::Infeasible) => f64::INFINITY,
            Some(_) => {
                let n = self.n;
                let mut q = 0.0;
                for (&j, &l) in self.ws.iter().zip(&self.lam) {
                    if l != 0.0 {
                        q += l * (0.5 * (self.c0[j] + self.c[j]) - self.bound_of(j));
                    }
                }
                let v = q + 0.5 * dot::<Plain>(&self.sf[..n], &self.c0[..n]);
                if v.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    v
                }
            }
        }
    }

    /// Indices in range and not repeated.
    fn check_working_set(&mut self, start: &WorkingSet) -> Result<(), QpError> {
        let mut bad = None;
        for (position, e) in start.entries.iter().enumerate() {
            if e.index >= self.nc {
                bad = Some((position, e.index, "no such constraint"));
                break;
            }
            if self.seen[e.index] {
                bad = Some((position, e.index, "named twice"));
                break;
            }
            self.seen[e.index] = true;
        }
        for e in &start.entries {
            if e.index < self.nc {
                self.seen[e.index] = false;
            }
        }
        match bad {
            None => Ok(()),
            Some((position, index, reason)) => Err(QpError::InvalidWorkingSet {
                position,
                index,
                reason,
            }),
        }
    }

    fn build(problem: &QpProblem, settings: ActiveSetSettings) -> Result<Self, QpError> {
        settings.validate()?;
        problem.validate()?;
        if !problem.socs.is_empty() {
            return Err(QpError::ConesNotSupported {
                backend: "active-set",
                count: problem.socs.len(),
            });
        }
        let n = problem.n();
        let m = problem.m();
        let nc = n + m;
        let r = cholesky_upper(&problem.h)?;

        // R⁻¹ (upper triangular) by back substitution, column by column of the identity.
        let r_mat = DMatrix::from_row_slice(n, n, &r);
        let rinv = r_mat
            .solve_upper_triangular(&DMatrix::identity(n, n))
            .ok_or(QpError::NotPositiveDefinite {
                pivot: 0,
                value: 0.0,
            })?;
        // Rows of M: bounds → rows of R⁻¹, general → A R⁻¹.
        let ma = &problem.a * &rinv; // m×n
        let hinv = &rinv * rinv.transpose(); // n×n
        let hinv_at = &rinv * ma.transpose(); // n×m  = H⁻¹ Aᵀ
        let gaa = &ma * ma.transpose(); // m×m  = A H⁻¹ Aᵀ

        let mut sigma = vec![0.0; nc];
        let mut inv_sigma = vec![0.0; nc];
        let mut zero_row = vec![false; nc];
        for j in 0..nc {
            let g = if j < n {
                hinv[(j, j)]
            } else {
                gaa[(j - n, j - n)]
            };
            let s = g.max(0.0).sqrt();
            // A general row is "zero" when it is negligible against the bound rows.
            let zero = j >= n && (problem.a.row(j - n).amax() == 0.0 || s.is_nan() || s <= 0.0);
            sigma[j] = if zero { 0.0 } else { s };
            inv_sigma[j] = if zero { 0.0 } else { 1.0 / s };
            zero_row[j] = zero;
        }

        let mut gram = vec![0.0; nc * nc];
        for i in 0..nc {
            for j in 0..nc {
                let g = match (i < n, j < n) {
                    (true, true) => hinv[(i, j)],
                    (true, false) => hinv_at[(i, j - n)],
                    (false, true) => hinv_at[(j, i - n)],
                    (false, false) => gaa[(i - n, j - n)],
                };
                gram[i * nc + j] = g * inv_sigma[i] * inv_sigma[j];
            }
        }
        for j in 0..nc {
            if !zero_row[j] {
                gram[j * nc + j] = 1.0;
            }
        }

        let (sparse_row, seg_ptr, segs) = row_segments(&gram, nc, nc);
        let h_rows = SparseRows::new(problem.h.transpose().as_slice().to_vec(), n, n);
        let a_rows = SparseRows::new(problem.a.transpose().as_slice().to_vec(), m, n);

        let ld = n + 1;
        Ok(ActiveSetSolver {
            settings,
            n,
            m,
            nc,
            gram,
            sigma,
            inv_sigma,
            zero_rows: (0..nc).filter(|&j| zero_row[j]).collect(),
            skip: zero_row
                .iter()
                .map(|&z| if z { f64::INFINITY } else { 0.0 })
                .collect(),
            zero_row,
            sparse_row,
            seg_ptr,
            segs,
            h_rows,
            a_rows,
            c0: vec![0.0; nc],
            sf: vec![0.0; n],
            c: vec![0.0; nc],
            lo: vec![0.0; nc],
            hi: vec![0.0; nc],
            tol: vec![0.0; nc],
            is_eq: vec![false; nc],
            lo_raw: vec![0.0; nc],
            hi_raw: vec![0.0; nc],
            x_ref: vec![0.0; n],
            y_ref: vec![0.0; ld],
            obj_ref: 0.0,
            hx: vec![0.0; n],
            r_dual: vec![0.0; n],
            s_dual: vec![0.0; n],
            dx: vec![0.0; n],
            r_primal: vec![0.0; ld],
            dlam: vec![0.0; ld],
            active: vec![false; nc],
            upper: vec![false; nc],
            ws: Vec::with_capacity(ld),
            lam: vec![0.0; ld],
            lam_star: vec![0.0; ld],
            l: vec![0.0; ld * ld],
            ld,
            d: vec![0.0; ld],
            y: vec![0.0; ld],
            fwd_valid: 0,
            sing: None,
            w: vec![0.0; ld],
            warm_valid: false,
            last_status: None,
            seen: vec![false; nc],
            use_fma: cpu_has_fma(),
        })
    }

    // ---------------------------------------------------------------------------------------
    // Per-solve data.

    /// Normalised bounds and tolerances; returns false if an all-zero row is violated.
    fn load_bounds(&mut self, data: &QpData) -> bool {
        let (lb, ub, bl, bu) = (&data.lb, &data.ub, &data.bl, &data.bu);
        let n = self.n;
        let tol = self.settings.primal_tol;
        let parts = [
            (0..n, lb.as_slice(), ub.as_slice()),
            (n..self.nc, bl.as_slice(), bu.as_slice()),
        ];
        for (range, l_in, u_in) in parts {
            let lo = &mut self.lo[range.clone()];
            let hi = &mut self.hi[range.clone()];
            let tl = &mut self.tol[range.clone()];
            let eq = &mut self.is_eq[range.clone()];
            self.lo_raw[range.clone()].copy_from_slice(l_in);
            self.hi_raw[range.clone()].copy_from_slice(u_in);
            let is = &self.inv_sigma[range];
            for i in 0..l_in.len() {
                let (l, u, s) = (l_in[i], u_in[i], is[i]);
                let l_fin = !no_lower(l);
                let u_fin = !no_upper(u);
                lo[i] = if l_fin { l * s } else { f64::NEG_INFINITY };
                hi[i] = if u_fin { u * s } else { f64::INFINITY };
                eq[i] = l == u;
                let mag =
                    (if l_fin { l.abs() } else { 0.0 }).max(if u_fin { u.abs() } else { 0.0 });
                tl[i] = tol * (1.0 + mag) * s;
            }
        }
        // All-zero general rows: 0 must lie in [bl, bu]; they never enter W.
        let mut consistent = true;
        for &j in &self.zero_rows {
            let (l, u) = (bl[j - n], bu[j - n]);
            if (!no_lower(l) && l > tol * (1.0 + l.abs()))
                || (!no_upper(u) && u < -tol * (1.0 + u.abs()))
            {
                consistent = false;
            }
            self.lo[j] = f64::NEG_INFINITY;
            self.hi[j] = f64::INFINITY;
            self.is_eq[j] = false;
            self.tol[j] = 0.0;
        }
        consistent
    }

    /// ĉ₀ = −P f with P = D⁻¹[I; A]H⁻¹. P is not stored: P[j, k] = Ĝ[j, k] σ_k for k < n, so
    /// ĉ₀ = −Ĝ[·, ..n] (σ ⊙ f), which also keeps the data of a solve in one matrix.
    #[inline(always)]
    fn load_linear_term<K: Arith>(&mut self, f: &[f64]) {
        let n = self.n;
        let nc = self.nc;
        for ((g, &fi), &si) in self.sf.iter_mut().zip(f).zip(&self.sigma[..n]) {
            *g = fi * si;
        }
        let sf = &self.sf[..];
        let gram = &self.gram[..];
        let row = |j: usize| &gram[j * nc..j * nc + n];
        let mut group = [0usize; 4];
        let mut g = 0;
        for j in 0..nc {
            if self.sparse_row[j] {
                let mut t = 0.0;
                for &(a, b) in &self.segs[self.seg_ptr[j]..self.seg_ptr[j + 1]] {
                    if a < n {
                        let b = b.min(n);
                        t += dot::<K>(&gram[j * nc + a..j * nc + b], &sf[a..b]);
                    }
                }
                self.c0[j] = -t;
                continue;
            }
            group[g] = j;
            g += 1;
            if g == 4 {
                let d = dot4::<K>(
                    [row(group[0]), row(group[1]), row(group[2]), row(group[3])],
                    sf,
                );
                for r in 0..4 {
                    self.c0[group[r]] = -d[r];
                }
                g = 0;
            }
        }
        for &j in &group[..g] {
            self.c0[j] = -dot::<K>(row(j), sf);
        }
    }

    // ---------------------------------------------------------------------------------------
    // Working-set factorisation.

    #[inline]
    fn bound_of(&self, j: usize) -> f64 {
        if self.upper[j] {
            self.hi[j]
        } else {
            self.lo[j]
        }
    }

    /// Appends constraint `j` to W with multiplier `lam0` and extends the LDLᵀ factors.
    #[inline(always)]
    fn add<K: Arith>(&mut self, j: usize, upper: bool, lam0: f64) {
        let k = self.ws.len();
        let (ld, nc) = (self.ld, self.nc);
        let grow = &self.gram[j * nc..(j + 1) * nc];
        let (head, tail) = self.l.split_at_mut(k * ld);
        let lk = &mut tail[..k];
        for (i, &wi) in self.ws.iter().enumerate() {
            lk[i] = grow[wi];
        }
        // Forward substitution L y = g (unit lower triangular).
        forward_unit_lower::<K>(head, ld, 0, k, lk);
        let mut dk = grow[j];
        for (li, &di) in lk.iter_mut().zip(&self.d[..k]) {
            let yi = *li;
            *li = yi / di;
            dk -= yi * *li;
        }
        self.ws.push(j);
        self.lam[k] = lam0;
        self.active[j] = true;
        self.skip[j] = f64::INFINITY;
        self.upper[j] = upper;
        if dk.is_nan() || dk < self.settings.sing_tol || k >= self.n {
            self.d[k] = 0.0;
            self.sing = Some(k);
        } else {
            self.d[k] = dk;
            self.sing = None;
        }
    }

    /// Drops the last row of W without touching the other factors.
    fn pop_last(&mut self) {
        if let Some(j) = self.ws.pop() {
            self.active[j] = false;
            self.skip[j] = 0.0;
            let k = self.ws.len();
            self.fwd_valid = self.fwd_valid.min(k);
            self.sing = None;
        }
    }

    /// Removes position `r` of W (downdating the factors).
    #[inline(always)]
    fn remove<K: Arith>(&mut self, r: usize) {
        if let Some(s) = self.sing {
            // Take the dependent last row out, downdate, and put it back: its row of L is
            // recomputed against the smaller working set.
            debug_assert!(r < s);
            let js = self.ws[s];
            let (lam_s, up_s) = (self.lam[s], self.upper[js]);
            self.pop_last();
            self.remove_regular(r);
            self.add::<K>(js, up_s, lam_s);
        } else {
            self.remove_regular(r);
        }
    }

    #[inline(always)]
    fn remove_regular(&mut self, r: usize) {
        let k = self.ws.len();
        let ld = self.ld;
        let q = k - r - 1;
        // Take column r out of L and shift rows r+1.. up by one.
        for i in (r + 1)..k {
            self.w[i - r - 1] = self.l[i * ld + r];
            let src = i * ld;
            let dst = (i - 1) * ld;
            self.l.copy_within(src..src + r, dst);
            self.l.copy_within(src + r + 1..src + i, dst + r);
        }
        // Rank-one update of the trailing block: L₂D₂L₂ᵀ + α w wᵀ (Gill et al. 1974, C1).
        let mut alpha = self.d[r];
        for t in 0..q {
            let i = r + t;
            let d_old = self.d[i + 1];
            let pt = self.w[t];
            let dbar = d_old + alpha * pt * pt;
            let beta = pt * alpha / dbar;
            alpha = d_old * alpha / dbar;
            self.d[i] = dbar;
            for s in (t + 1)..q {
                let idx = (r + s) * ld + i;
                self.w[s] -= pt * self.l[idx];
                self.l[idx] += beta * self.w[s];
            }
        }
        let j = self.ws.remove(r);
        self.active[j] = false;
        self.skip[j] = 0.0;
        self.lam.copy_within(r + 1..k, r);
        self.fwd_valid = self.fwd_valid.min(r);
    }

    // ---------------------------------------------------------------------------------------
    // Iteration pieces.

    /// λ* of the equality-constrained subproblem on W (nonsingular W).
    #[inline(always)]
    fn compute_csp<K: Arith>(&mut self) {
        let k = self.ws.len();
        let ld = self.ld;
        for i in self.fwd_valid..k {
            let j = self.ws[i];
            self.y[i] = self.c0[j] - self.bound_of(j);
        }
        forward_unit_lower::<K>(&self.l, ld, self.fwd_valid, k, &mut self.y);
        self.fwd_valid = k;
        for i in 0..k {
            self.lam_star[i] = self.y[i] / self.d[i];
        }
        self.back_substitute::<K>(k);
    }

    /// lam_star[..k] ← L⁻ᵀ lam_star[..k].
    #[inline(always)]
    fn back_substitute<K: Arith>(&mut self, k: usize) {
        backward_unit_lower_t::<K>(&self.l, self.ld, k, &mut self.lam_star);
    }

    /// If λ* is not dual feasible, steps λ towards it, removes the blocking constraint and
    /// returns true.
    #[inline(always)]
    fn remove_blocking<K: Arith>(&mut self) -> bool {
        let k = self.ws.len();
        let tol = self.settings.dual_tol;
        let mut alpha = f64::INFINITY;
        let mut rm = usize::MAX;
        for i in 0..k {
            let j = self.ws[i];
            if self.is_eq[j] {
                continue;
            }
            let ls = self.lam_star[i];
            let wrong = if self.upper[j] { ls < -tol } else { ls > tol };
            if !wrong {
                continue;
            }
            let li = self.lam[i];
            let a = li / (li - ls);
            if a < alpha {
                alpha = a;
                rm = i;
            }
        }
        if rm == usize::MAX {
            return false;
        }
        let alpha = alpha.max(0.0);
        for i in 0..k {
            self.lam[i] += alpha * (self.lam_star[i] - self.lam[i]);
        }
        self.lam[rm] = 0.0;
        self.remove::<K>(rm);
        true
    }

    /// Null direction of a singular W (in lam_star); steps along it and removes the blocking
    /// constraint. Returns false if nothing blocks (dual unbounded ⇒ primal infeasible).
    #[inline(always)]
    fn step_singular<K: Arith>(&mut self, s: usize) -> bool {
        for v in &mut self.lam_star[..s] {
            *v = 0.0;
        }
        self.lam_star[s] = 1.0;
        self.back_substitute::<K>(s + 1);
        if !self.upper[self.ws[s]] {
            for v in &mut self.lam_star[..=s] {
                *v = -*v;
            }
        }
        let tol = self.settings.dual_tol;
        let mut alpha = f64::INFINITY;
        let mut rm = usize::MAX;
        for i in 0..s {
            let j = self.ws[i];
            if self.is_eq[j] {
                continue;
            }
            let pi = self.lam_star[i];
            let blocks = if self.upper[j] { pi < -tol } else { pi > tol };
            if !blocks {
                continue;
            }
            let a = -self.lam[i] / pi;
            if a < alpha {
                alpha = a;
                rm = i;
            }
        }
        if rm == usize::MAX {
            return false;
        }
        let alpha = alpha.max(0.0);
        for i in 0..=s {
            self.lam[i] += alpha * self.lam_star[i];
        }
        self.lam[rm] = 0.0;
        self.remove::<K>(rm);
        true
    }

    /// ĉ = ĉ₀ − Ĝ_{·W} λ.
    #[inline(always)]
    fn update_values<K: Arith>(&mut self) {
        let nc = self.nc;
        self.c.copy_from_slice(&self.c0);
        let gram = &self.gram[..];
        let row = |j: usize| &gram[j * nc..(j + 1) * nc];
        // Dense rows four at a time, sparse rows segment by segment.
        let mut group = [0usize; 4];
        let mut coef = [0.0f64; 4];
        let mut g = 0;
        for (&j, &l) in self.ws.iter().zip(&self.lam) {
            if l == 0.0 {
                continue;
            }
            if self.sparse_row[j] {
                for &(a, b) in &self.segs[self.seg_ptr[j]..self.seg_ptr[j + 1]] {
                    axpy::<K>(-l, &gram[j * nc + a..j * nc + b], &mut self.c[a..b]);
                }
                continue;
            }
            group[g] = j;
            coef[g] = -l;
            g += 1;
            if g == 4 {
                let x = [row(group[0]), row(group[1]), row(group[2]), row(group[3])];
                axpy4::<K>(coef, x, &mut self.c);
                g = 0;
            }
        }
        for r in 0..g {
            axpy::<K>(coef[r], row(group[r]), &mut self.c);
        }
    }

    /// Most violated constraint outside W (normalised units), with its side.
    #[inline(always)]
    fn most_violated(&self) -> Option<(usize, bool)> {
        // Branch-free scan: rows in W (and all-zero rows) are masked by skip = +∞.
        let mut best = 0.0;
        let mut arg = usize::MAX;
        let nc = self.nc;
        let (c, lo, hi) = (&self.c[..nc], &self.lo[..nc], &self.hi[..nc]);
        let (skip, tol) = (&self.skip[..nc], &self.tol[..nc]);
        for j in 0..nc {
            let v = (c[j] - hi[j]).max(lo[j] - c[j]) - skip[j];
            let v = if v > tol[j] { v } else { 0.0 };
            if v > best {
                best = v;
                arg = j;
            }
        }
        (arg != usize::MAX).then(|| (arg, c[arg] - hi[arg] > lo[arg] - c[arg]))
    }

    /// Adapts the previous optimal working set to new bounds (see module docs).
    #[inline(always)]
    fn warm_fixup<K: Arith>(&mut self) {
        let mut i = self.ws.len();
        while i > 0 {
            i -= 1;
            let j = self.ws[i];
            if self.zero_row[j] {
                self.remove::<K>(i);
                continue;
            }
            if self.is_eq[j] {
                continue;
            }
            let li = self.lam[i];
            let up = if li > 0.0 {
                true
            } else if li < 0.0 {
                false
            } else {
                self.upper[j]
            };
            let finite = if up {
                self.hi[j].is_finite()
            } else {
                self.lo[j].is_finite()
            };
            if finite {
                self.upper[j] = up;
            } else {
                self.remove::<K>(i);
            }
        }
        self.fwd_valid = 0;
    }

    #[inline(always)]
    fn cold_start<K: Arith>(&mut self) {
        for &j in &self.ws {
            self.active[j] = false;
            self.skip[j] = 0.0;
        }
        self.ws.clear();
        self.sing = None;
        self.fwd_valid = 0;
        // Equalities first (a dependent one is skipped; it re-enters only if violated, and
        // then proves infeasibility).
        for j in 0..self.nc {
            if self.is_eq[j] && !self.zero_row[j] && self.hi[j].is_finite() {
                self.add::<K>(j, true, 0.0);
                if self.sing.is_some() {
                    self.pop_last();
                }
            }
        }
    }

    /// The entry of a given working set as it enters W for the current bounds: (constraint,
    /// side, multiplier), or None if it is not valid any more (see [`Self::solve_from`]).
    #[inline]
    fn start_entry(&self, e: &WorkingEntry) -> Option<(usize, bool, f64)> {
        let j = e.index;
        if self.zero_row[j] {
            return None;
        }
        if self.is_eq[j] {
            return self.hi[j].is_finite().then_some((j, e.upper, e.lam));
        }
        let up = if e.lam > 0.0 {
            true
        } else if e.lam < 0.0 {
            false
        } else {
            e.upper
        };
        let finite = if up {
            self.hi[j].is_finite()
        } else {
            self.lo[j].is_finite()
        };
        finite.then_some((j, up, e.lam))
    }

    /// Makes `start` the working set for the current bounds (see [`Self::solve_from`]): the
    /// longest leading part of W that agrees with the valid entries of `start` keeps its
    /// factors; the rest of `start` is added, leaving out rows dependent on those before them.
    #[inline(always)]
    fn restore<K: Arith>(&mut self, start: &WorkingSet) {
        // Never keep a dependent last row.
        let limit = self.sing.unwrap_or(self.ws.len());
        let mut keep = 0;
        for e in &start.entries {
            let Some((j, _, _)) = self.start_entry(e) else {
                continue;
            };
            if keep < limit && self.ws[keep] == j {
                keep += 1;
            } else {
                break;
            }
        }
        while self.ws.len() > keep {
            self.pop_last();
        }
        let mut pos = 0;
        for e in &start.entries {
            let Some((j, up, lam)) = self.start_entry(e) else {
                continue;
            };
            if pos < keep {
                self.upper[j] = up;
                self.lam[pos] = lam;
                pos += 1;
                continue;
            }
            self.add::<K>(j, up, lam);
            if self.sing.is_some() {
                self.pop_last();
            }
        }
        self.fwd_valid = 0;
    }

    /// ½ (σ ⊙ f)ᵀ ĉ₀[..n] = −½ fᵀH⁻¹f: the QP's objective minus the least-distance one.
    #[inline(always)]
    fn objective_offset<K: Arith>(&self) -> f64 {
        let n = self.n;
        0.5 * dot::<K>(&self.sf[..n], &self.c0[..n])
    }

    #[inline(always)]
    fn iterate<K: Arith>(&mut self, deadline: Option<Instant>) -> (QpStatus, usize) {
        let cutoff = self.settings.objective_cutoff;
        // The cutoff is compared with the QP's dual objective at λ*.
        let offset = if cutoff.is_some() {
            self.objective_offset::<K>()
        } else {
            0.0
        };
        let mut iter = 0;
        loop {
            if iter >= self.settings.max_iter {
                return (QpStatus::MaxIterations, iter);
            }
            if let Some(d) = deadline {
                if Instant::now() >= d {
                    return (QpStatus::MaxTime, iter);
                }
            }
            iter += 1;
            if let Some(s) = self.sing {
                if !self.step_singular::<K>(s) {
                    return (QpStatus::Infeasible, iter);
                }
                continue;
            }
            self.compute_csp::<K>();
            if self.remove_blocking::<K>() {
                continue;
            }
            let k = self.ws.len();
            self.lam[..k].copy_from_slice(&self.lam_star[..k]);
            if let Some(cut) = cutoff {
                // At λ* the values of W are on their bounds: the dual objective is
                // ½ λ*ᵀ(ĉ₀ − b)_W plus the offset.
                let mut q = 0.0;
                for i in 0..k {
                    let j = self.ws[i];
                    q += self.lam[i] * (self.c0[j] - self.bound_of(j));
                }
                if 0.5 * q + offset > cut {
                    return (QpStatus::Cutoff, iter);
                }
            }
            self.update_values::<K>();
            match self.most_violated() {
                None => return (QpStatus::Optimal, iter),
                Some((j, up)) => self.add::<K>(j, up, 0.0),
            }
        }
    }

    /// Ĝ[j, ..n] · v.
    #[inline(always)]
    fn gram_dot_n<K: Arith>(&self, j: usize, v: &[f64]) -> f64 {
        let (n, nc) = (self.n, self.nc);
        let row = &self.gram[j * nc..j * nc + n];
        if !self.sparse_row[j] {
            return dot::<K>(row, v);
        }
        let mut t = 0.0;
        for &(a, b) in &self.segs[self.seg_ptr[j]..self.seg_ptr[j + 1]] {
            if a < n {
                let b = b.min(n);
                t += dot::<K>(&row[a..b], &v[a..b]);
            }
        }
        t
    }

    /// y[..n] += α Ĝ[j, ..n].
    #[inline(always)]
    fn gram_axpy_n<K: Arith>(&self, j: usize, alpha: f64, y: &mut [f64]) {
        let (n, nc) = (self.n, self.nc);
        let row = &self.gram[j * nc..j * nc + n];
        if !self.sparse_row[j] {
            return axpy::<K>(alpha, row, &mut y[..n]);
        }
        for &(a, b) in &self.segs[self.seg_ptr[j]..self.seg_ptr[j + 1]] {
            if a < n {
                let b = b.min(n);
                axpy::<K>(alpha, &row[a..b], &mut y[a..b]);
            }
        }
    }

    /// The bound of row `j` on its active side, in original units.
    #[inline]
    fn raw_bound_of(&self, j: usize) -> f64 {
        if self.upper[j] {
            self.hi_raw[j]
        } else {
            self.lo_raw[j]
        }
    }

    /// Residuals of the KKT system of W at (x_ref, y_ref) in original units: `hx = H x`,
    /// `r_dual = −(H x + f + C_Wᵀ y)`, `r_primal = (b_W − C_W x) / σ_W` (normalised). Returns
    /// the larger of max |r_primal| / tol and ‖r_dual‖∞ / (primal_tol · max(1, ‖f‖∞, ‖H x‖∞)).
    #[inline(always)]
    fn kkt_residual<K: Arith>(&mut self, f: &[f64]) -> f64 {
        let n = self.n;
        let k = self.ws.len();
        let mut scale: f64 = 1.0;
        for (i, &fi) in f.iter().enumerate().take(n) {
            let v = self.h_rows.dot::<K>(i, &self.x_ref);
            self.hx[i] = v;
            self.r_dual[i] = -(v + fi);
            scale = scale.max(v.abs()).max(fi.abs());
        }
        let mut worst: f64 = 0.0;
        for i in 0..k {
            let j = self.ws[i];
            let y = self.y_ref[i];
            let cx = if j < n {
                self.r_dual[j] -= y;
                self.x_ref[j]
            } else {
                self.a_rows.axpy::<K>(j - n, -y, &mut self.r_dual);
                self.a_rows.dot::<K>(j - n, &self.x_ref)
            };
            let rp = (self.raw_bound_of(j) - cx) * self.inv_sigma[j];
            self.r_primal[i] = rp;
            worst = worst.max(rp.abs() / self.tol[j].max(f64::MIN_POSITIVE));
        }
        let rd = self.r_dual.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        worst.max(rd / (self.settings.primal_tol * scale))
    }

    /// Iterative refinement of the optimal working-set solution (see module docs): x, y of
    /// the equality-constrained KKT system of W are corrected with residuals computed from the
    /// original H, f and A, the corrections solved with the factors at hand. Fills x_ref,
    /// y_ref and obj_ref and returns the final residual measure of [`Self::kkt_residual`].
    #[inline(always)]
    fn refine<K: Arith>(&mut self, f: &[f64]) -> f64 {
        // Refinement stops once the residuals are this far below the tolerances.
        const TARGET: f64 = 1e-3;
        const MAX_STEPS: usize = 3;
        let n = self.n;
        let k = self.ws.len();
        for i in 0..n {
            self.x_ref[i] = self.sigma[i] * self.c[i];
        }
        for i in 0..k {
            let j = self.ws[i];
            self.y_ref[i] = self.lam[i] * self.inv_sigma[j];
            if j < n {
                self.x_ref[j] = self.raw_bound_of(j);
            }
        }
        let mut measure = self.kkt_residual::<K>(f);
        for _ in 0..MAX_STEPS {
            if measure <= TARGET {
                break;
            }
            // Correction: Ĝ_WW δλ = (P r_dual)_W − r_primal, δx = σ ⊙ (P r_dual − Ĝ_{·W} δλ).
            for i in 0..n {
                self.s_dual[i] = self.sigma[i] * self.r_dual[i];
            }
            for i in 0..k {
                self.dlam[i] = self.gram_dot_n::<K>(self.ws[i], &self.s_dual) - self.r_primal[i];
            }
            forward_unit_lower::<K>(&self.l, self.ld, 0, k, &mut self.dlam);
            for i in 0..k {
                self.dlam[i] /= self.d[i];
            }
            backward_unit_lower_t::<K>(&self.l, self.ld, k, &mut self.dlam);
            for i in 0..n {
                self.dx[i] = self.gram_dot_n::<K>(i, &self.s_dual);
            }
            let mut dx = std::mem::take(&mut self.dx);
            for i in 0..k {
                self.gram_axpy_n::<K>(self.ws[i], -self.dlam[i], &mut dx);
            }
            self.dx = dx;
            for i in 0..n {
                self.x_ref[i] += self.sigma[i] * self.dx[i];
            }
            for i in 0..k {
                let j = self.ws[i];
                self.y_ref[i] += self.dlam[i] * self.inv_sigma[j];
                if j < n {
                    self.x_ref[j] = self.raw_bound_of(j);
                }
            }
            measure = self.kkt_residual::<K>(f);
        }
        // A multiplier that refinement pushed across zero is zero.
        for i in 0..k {
            let j = self.ws[i];
            let y = self.y_ref[i];
            if !self.is_eq[j] && (if self.upper[j] { y < 0.0 } else { y > 0.0 }) {
                self.y_ref[i] = 0.0;
            }
        }
        self.obj_ref = 0.5 * dot::<K>(&self.x_ref, &self.hx) + dot::<K>(f, &self.x_ref);
        measure
    }

    /// ½ xᵀHx + fᵀx at x = x(λ). Since H x + f + Ĉ_Wᵀ λ = 0 holds by construction,
    /// ½ xᵀHx = −½ fᵀx − ½ λᵀ ĉ_W, so the objective costs O(n + |W|) instead of O(n²).
    fn objective(&self, x: &[f64], f: &[f64]) -> f64 {
        let lc: f64 = self
            .ws
            .iter()
            .zip(&self.lam)
            .map(|(&j, &l)| l * self.c[j])
            .sum();
        0.5 * dot::<Plain>(f, x) - 0.5 * lc
    }

    /// Everything after the bounds are loaded: linear term, start, iterations.
    #[inline(always)]
    fn run<K: Arith>(
        &mut self,
        f: &[f64],
        consistent: bool,
        start: Start<'_>,
        deadline: Option<Instant>,
    ) -> (QpStatus, usize) {
        self.load_linear_term::<K>(f);
        let (status, iterations) = if !consistent {
            self.cold_start::<K>();
            (QpStatus::Infeasible, 0)
        } else {
            match start {
                Start::From(ws) => self.restore::<K>(ws),
                Start::Previous if self.settings.warm_start && self.warm_valid => {
                    self.warm_fixup::<K>()
                }
                Start::Previous => self.cold_start::<K>(),
            }
            self.iterate::<K>(deadline)
        };
        if status != QpStatus::Optimal {
            self.update_values::<K>();
            return (status, iterations);
        }
        // The residuals are measured against tolerances that are met with a margin of 10 or more
        // when refinement converges; a working set whose refined solution misses them by more
        // is reported as inaccurate.
        let measure = self.refine::<K>(f);
        if !measure.is_finite() {
            (QpStatus::NumericalError, iterations)
        } else if measure > 1.0 {
            (QpStatus::Inaccurate, iterations)
        } else {
            (QpStatus::Optimal, iterations)
        }
    }

    /// [`Self::run`] compiled for AVX2 + FMA.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn run_fma(
        &mut self,
        f: &[f64],
        consistent: bool,
        start: Start<'_>,
        deadline: Option<Instant>,
    ) -> (QpStatus, usize) {
        self.run::<super::kernels::Fused>(f, consistent, start, deadline)
    }

    fn run_dispatch(
        &mut self,
        f: &[f64],
        consistent: bool,
        start: Start<'_>,
        deadline: Option<Instant>,
    ) -> (QpStatus, usize) {
        #[cfg(target_arch = "x86_64")]
        if self.use_fma {
            // SAFETY: use_fma is set only after run-time detection of AVX2 and FMA.
            return unsafe { self.run_fma(f, consistent, start, deadline) };
        }
        self.run::<Plain>(f, consistent, start, deadline)
    }

    /// A solve of validated data from `start`; `t0` is when the solve began.
    fn solve_inner(&mut self, data: &QpData, start: Start<'_>, t0: Instant) -> QpSolution {
        let f = &data.f;
        let consistent = self.load_bounds(data);
        let deadline = self.settings.time_limit.map(|t| t0 + t);
        let (status, iterations) = self.run_dispatch(f.as_slice(), consistent, start, deadline);
        let refined = status.is_solved();
        self.warm_valid = refined;
        self.last_status = Some(status);

        let n = self.n;
        let mut y_bounds = DVector::zeros(n);
        let mut y_rows = DVector::zeros(self.m);
        let (x, objective) = if refined {
            (DVector::from_column_slice(&self.x_ref), self.obj_ref)
        } else {
            let x = DVector::from_fn(n, |i, _| self.sigma[i] * self.c[i]);
            let obj = self.objective(x.as_slice(), f.as_slice());
            (x, obj)
        };
        for (i, &j) in self.ws.iter().enumerate() {
            let y = if refined {
                self.y_ref[i]
            } else {
                self.lam[i] * self.inv_sigma[j]
            };
            if j < n {
                y_bounds[j] = y;
            } else {
                y_rows[j - n] = y;
            }
        }
        QpSolution {
            x,
            y_bounds,
            y_rows,
            objective,
            status,
            iterations,
            solve_time: t0.elapsed(),
        }
    }
}

/// Nonzero segments of the rows of the row-major `rows`×`cols` matrix `mat`. Runs of nonzeros
/// separated by fewer than `GAP` zeros are merged (short segments do not vectorise). Only rows
/// whose segments cover less than half of them are used sparsely: dense rows are processed
/// four at a time, which more than pays for some zeros.
fn row_segments(
    mat: &[f64],
    rows: usize,
    cols: usize,
) -> (Vec<bool>, Vec<usize>, Vec<(usize, usize)>) {
    const GAP: usize = 8;
    let mut sparse = vec![false; rows];
    let mut ptr = Vec::with_capacity(rows + 1);
    let mut segs = Vec::new();
    let mut row_segs: Vec<(usize, usize)> = Vec::new();
    ptr.push(0);
    for j in 0..rows {
        row_segs.clear();
        let row = &mat[j * cols..(j + 1) * cols];
        for (k, &v) in row.iter().enumerate() {
            if v == 0.0 {
                continue;
            }
            match row_segs.last_mut() {
                Some(last) if k - last.1 < GAP => last.1 = k + 1,
                _ => row_segs.push((k, k + 1)),
            }
        }
        let covered: usize = row_segs.iter().map(|(a, b)| b - a).sum();
        if 2 * covered < cols {
            sparse[j] = true;
            segs.extend_from_slice(&row_segs);
        }
        ptr.push(segs.len());
    }
    (sparse, ptr, segs)
}

/// A row-major matrix whose rows are used through their nonzero segments when sparse.
#[derive(Debug, Clone)]
struct SparseRows {
    data: Vec<f64>,
    cols: usize,
    sparse: Vec<bool>,
    ptr: Vec<usize>,
    segs: Vec<(usize, usize)>,
}

impl SparseRows {
    fn new(data: Vec<f64>, rows: usize, cols: usize) -> Self {
        let (sparse, ptr, segs) = row_segments(&data, rows, cols);
        SparseRows {
            data,
            cols,
            sparse,
            ptr,
            segs,
        }
    }

    /// Row `i` · v.
    #[inline(always)]
    fn dot<K: Arith>(&self, i: usize, v: &[f64]) -> f64 {
        let row = &self.data[i * self.cols..(i + 1) * self.cols];
        if !self.sparse[i] {
            return dot::<K>(row, v);
        }
        let mut t = 0.0;
        for &(a, b) in &self.segs[self.ptr[i]..self.ptr[i + 1]] {
            t += dot::<K>(&row[a..b], &v[a..b]);
        }
        t
    }

    /// y += α row `i`.
    #[inline(always)]
    fn axpy<K: Arith>(&self, i: usize, alpha: f64, y: &mut [f64]) {
        let row = &self.data[i * self.cols..(i + 1) * self.cols];
        if !self.sparse[i] {
            return axpy::<K>(alpha, row, y);
        }
        for &(a, b) in &self.segs[self.ptr[i]..self.ptr[i + 1]] {
            axpy::<K>(alpha, &row[a..b], &mut y[a..b]);
        }
    }
}

fn cpu_has_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl QpSolver for ActiveSetSolver {
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let t0 = Instant::now();
        self.last_status = None;
        data.validate(self.n, self.m)?;
        Ok(self.solve_inner(data, Start::Previous, t0))
    }

    fn reset_warm_start(&mut self) {
        self.warm_valid = false;
    }

    fn name(&self) -> &'static str {
        "active-set"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::{mpc_like_sequence, MpcLikeConfig, SplitMix64};

    /// Inputs per QP of the MPC-like sequence (8 inputs × 15 steps), then 75 slacks.
    const NU_ALL: usize = 120;

    fn mpc_qps(steps: usize) -> Vec<QpProblem> {
        mpc_like_sequence(&MpcLikeConfig {
            steps,
            ..MpcLikeConfig::default()
        })
    }

    fn solver(p: &QpProblem) -> ActiveSetSolver {
        ActiveSetSolver::new(p, ActiveSetSettings::default()).unwrap()
    }

    fn cold(p: &QpProblem, data: &QpData) -> QpSolution {
        solver(p).solve(data).unwrap()
    }

    fn dist(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
        (a - b).amax() / b.amax().max(1.0)
    }

    /// `data` with the variables `fix` pinned to zero (`lb = ub = 0`), as a branch and bound
    /// node with those binaries at 0 has them.
    fn pinned(data: &QpData, fix: &[usize]) -> QpData {
        let mut d = data.clone();
        for &i in fix {
            d.lb[i] = 0.0;
            d.ub[i] = 0.0;
        }
        d
    }

    /// A small strictly convex QP with a box and general rows (feasible: contains 0).
    fn random_qp(rng: &mut SplitMix64, n: usize, m: usize) -> QpProblem {
        let g = rng.normal_matrix(n, n);
        let h = (g.transpose() * &g) / n as f64 + DMatrix::identity(n, n) * 0.1;
        let h = (&h + h.transpose()) * 0.5;
        let f = DVector::from_fn(n, |_, _| 5.0 * rng.normal());
        let mut p = QpProblem::unconstrained(h, f);
        p.data.lb = DVector::from_fn(n, |_, _| -rng.range(0.2, 1.0));
        p.data.ub = DVector::from_fn(n, |_, _| rng.range(0.2, 1.0));
        p.a = rng.normal_matrix(m, n);
        p.data.bl = DVector::from_fn(m, |_, _| -rng.range(0.1, 1.0));
        p.data.bu = DVector::from_fn(m, |_, _| rng.range(0.1, 1.0));
        p
    }

    #[test]
    fn a_solve_ends_with_its_working_set_and_restarts_from_it() {
        let qps = mpc_qps(30);
        let p = &qps[5];
        let mut s = solver(p);
        let first = s.solve(&p.data).unwrap();
        assert_eq!(first.status, QpStatus::Optimal);
        let ws = s.working_set();
        assert!(ws.len() >= 10, "{}", ws.len());
        // Every entry is a constraint held at the side it names.
        let ax = &p.a * &first.x;
        for (j, up) in ws.iter() {
            let (lo, hi) = p.data.limits(j);
            let v = if j < p.n() { first.x[j] } else { ax[j - p.n()] };
            let b = if up { hi } else { lo };
            assert!(
                (v - b).abs() <= 1e-8 * (1.0 + b.abs()),
                "{j} {up}: {v} vs {b}"
            );
            assert_eq!(ws.side(j), Some(up));
        }
        // Elsewhere and back from the stored set: one iteration to confirm it, the same
        // solution and the same set.
        s.solve(&qps[25].data).unwrap();
        let again = s.solve_from(&p.data, &ws).unwrap();
        assert_eq!(again.status, QpStatus::Optimal);
        assert_eq!(again.iterations, 1);
        assert!(
            dist(&again.x, &first.x) <= 1e-10,
            "{:e}",
            dist(&again.x, &first.x)
        );
        let back: Vec<_> = s.working_set().iter().collect();
        assert_eq!(back, ws.iter().collect::<Vec<_>>());
    }

    #[test]
    fn children_started_from_their_parent_match_cold_solves() {
        let qps = mpc_qps(10);
        let root = &qps[3];
        let mut s = solver(root);
        let parent = s.solve(&root.data).unwrap();
        assert_eq!(parent.status, QpStatus::Optimal);
        let parent_ws = s.working_set();
        // Inputs the parent uses, and inputs it holds at their lower bound.
        let used: Vec<usize> = (0..NU_ALL).filter(|&i| parent.x[i] > 1e-6).collect();
        let at_zero: Vec<usize> = (0..NU_ALL)
            .filter(|&i| parent_ws.side(i) == Some(false))
            .collect();
        assert!(
            used.len() >= 6 && at_zero.len() >= 2,
            "{used:?} {at_zero:?}"
        );
        // Branching children (inputs pinned to 0) in depth-first order, siblings restarting
        // from the same parent set; then a node whose lower bounds at 0 are released, so that
        // the parent's entries for them are no longer valid and must be dropped.
        let mut released = root.data.clone();
        for &i in &at_zero[..2] {
            released.lb[i] = f64::NEG_INFINITY;
        }
        let nodes = [
            (pinned(&root.data, &used[..1]), true),
            (pinned(&root.data, &used[1..2]), true),
            (pinned(&root.data, &used[..3]), true),
            (pinned(&root.data, &used[3..6]), true),
            (released, false),
        ];
        let (mut warm_iters, mut cold_iters) = (0, 0);
        for (k, (data, restriction)) in nodes.iter().enumerate() {
            let w = s.solve_from(data, &parent_ws).unwrap();
            let c = cold(root, data);
            assert_eq!(w.status, QpStatus::Optimal, "node {k}");
            assert_eq!(c.status, QpStatus::Optimal, "node {k}");
            assert!(dist(&w.x, &c.x) <= 1e-8, "node {k}: {:e}", dist(&w.x, &c.x));
            assert!((w.objective - c.objective).abs() <= 1e-9 * c.objective.abs().max(1.0));
            let scale = parent.objective.abs().max(1.0);
            if *restriction {
                assert!(w.objective >= parent.objective - 1e-9 * scale, "node {k}");
            } else {
                assert!(w.objective <= parent.objective + 1e-9 * scale, "node {k}");
            }
            warm_iters += w.iterations;
            cold_iters += c.iterations;
        }
        eprintln!(
            "{} nodes: {warm_iters} iterations from the parent, {cold_iters} cold",
            nodes.len()
        );
        assert!(
            warm_iters < cold_iters,
            "from the parent {warm_iters} iterations, cold {cold_iters}"
        );
    }

    #[test]
    fn a_working_set_naming_a_missing_or_repeated_constraint_is_an_error() {
        let mut rng = SplitMix64::new(3);
        let p = random_qp(&mut rng, 6, 3);
        let nc = 9;
        let mut s = solver(&p);
        let bad = WorkingSet::from_constraints([(0, true), (nc, false)]);
        assert_eq!(
            s.solve_from(&p.data, &bad).unwrap_err(),
            QpError::InvalidWorkingSet {
                position: 1,
                index: nc,
                reason: "no such constraint"
            }
        );
        let twice = WorkingSet::from_constraints([(2, true), (7, true), (2, false)]);
        let e = s.solve_from(&p.data, &twice).unwrap_err();
        assert_eq!(
            e.to_string(),
            "working set entry 2 (constraint 2): named twice"
        );
        // A hand-made set (zero multipliers) is a valid start, also twice in a row.
        let reference = cold(&p, &p.data);
        let guess = WorkingSet::from_constraints([(0, true), (1, false), (6, true)]);
        for _ in 0..2 {
            let r = s.solve_from(&p.data, &guess).unwrap();
            assert_eq!(r.status, QpStatus::Optimal);
            assert!(dist(&r.x, &reference.x) <= 1e-9);
        }
        assert!(WorkingSet::new().is_empty());
        let r = s.solve_from(&p.data, &WorkingSet::new()).unwrap();
        assert!(dist(&r.x, &reference.x) <= 1e-9);
    }

    #[test]
    fn the_time_limit_ends_a_solve_with_max_time() {
        let qps = mpc_qps(2);
        let p = &qps[1];
        let reference = cold(p, &p.data);
        assert_eq!(reference.status, QpStatus::Optimal);
        let settings = ActiveSetSettings {
            time_limit: Some(Duration::from_nanos(1)),
            ..ActiveSetSettings::default()
        };
        let mut s = ActiveSetSolver::new(p, settings).unwrap();
        let r = s.solve(&p.data).unwrap();
        assert_eq!(r.status, QpStatus::MaxTime);
        assert_eq!(r.iterations, 0);
        assert!(r.x.iter().all(|v| v.is_finite()));
        assert!(s.dual_objective() <= reference.objective);
        // Lifted or generous, the limit changes nothing.
        for limit in [None, Some(Duration::from_secs(60))] {
            s.set_time_limit(limit).unwrap();
            s.reset_warm_start();
            let r = s.solve(&p.data).unwrap();
            assert_eq!(r.status, QpStatus::Optimal);
            assert_eq!(r.x, reference.x);
        }
        let e = s.set_time_limit(Some(Duration::ZERO)).unwrap_err();
        assert!(
            matches!(
                e,
                QpError::InvalidSetting {
                    field: "time_limit",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn the_dual_objective_is_a_lower_bound_that_rises_to_the_optimum() {
        let mut rng = SplitMix64::new(0xB0B);
        let mut problems: Vec<QpProblem> = (0..4).map(|_| random_qp(&mut rng, 30, 20)).collect();
        problems.push(mpc_qps(8).swap_remove(7));
        for (t, p) in problems.iter().enumerate() {
            let mut s = solver(p);
            assert_eq!(s.dual_objective(), f64::NEG_INFINITY, "before any solve");
            let opt = s.solve(&p.data).unwrap();
            assert_eq!(opt.status, QpStatus::Optimal);
            assert!(opt.iterations >= 5, "QP {t}: {} iterations", opt.iterations);
            let tol = 1e-9 * opt.objective.abs().max(1.0);
            let at_opt = s.dual_objective();
            assert!(
                (at_opt - opt.objective).abs() <= tol,
                "QP {t}: {at_opt} vs {}",
                opt.objective
            );
            let mut prev = f64::NEG_INFINITY;
            for cap in 1..opt.iterations {
                let settings = ActiveSetSettings {
                    max_iter: cap,
                    ..ActiveSetSettings::default()
                };
                let mut capped = ActiveSetSolver::new(p, settings).unwrap();
                let r = capped.solve(&p.data).unwrap();
                assert_eq!(r.status, QpStatus::MaxIterations);
                let d = capped.dual_objective();
                assert!(
                    d <= opt.objective + tol,
                    "QP {t} cap {cap}: {d} > {}",
                    opt.objective
                );
                assert!(d >= prev - tol, "QP {t} cap {cap}: {d} < {prev}");
                prev = d;
            }
        }
        // A proof of infeasibility is an infinite bound.
        let mut p = random_qp(&mut rng, 10, 2);
        let reach: f64 = p.a.row(0).iter().map(|v| v.abs()).sum::<f64>();
        p.data.bl[0] = 2.0 * reach;
        p.data.bu[0] = 3.0 * reach;
        let mut s = solver(&p);
        assert_eq!(s.solve(&p.data).unwrap().status, QpStatus::Infeasible);
        assert_eq!(s.dual_objective(), f64::INFINITY);
    }

    #[test]
    fn an_objective_cutoff_stops_a_solve_that_cannot_beat_it() {
        let qps = mpc_qps(4);
        let p = &qps[3];
        let opt = cold(p, &p.data);
        assert_eq!(opt.status, QpStatus::Optimal);
        let margin = 1e-3 * opt.objective.abs().max(1.0);
        let settings = ActiveSetSettings {
            objective_cutoff: Some(opt.objective - margin),
            ..ActiveSetSettings::default()
        };
        let mut s = ActiveSetSolver::new(p, settings).unwrap();
        let r = s.solve(&p.data).unwrap();
        assert_eq!(r.status, QpStatus::Cutoff);
        assert!(r.iterations <= opt.iterations);
        let d = s.dual_objective();
        assert!(
            d > opt.objective - margin && d <= opt.objective + 1e-9 * margin,
            "{d}"
        );
        // Above the optimum the cutoff changes nothing.
        s.set_objective_cutoff(Some(opt.objective + margin))
            .unwrap();
        let r = s.solve(&p.data).unwrap();
        assert_eq!(r.status, QpStatus::Optimal);
        assert_eq!(r.x, opt.x);
        let e = s.set_objective_cutoff(Some(f64::NAN)).unwrap_err();
        assert!(
            matches!(
                e,
                QpError::InvalidSetting {
                    field: "objective_cutoff",
                    ..
                }
            ),
            "{e}"
        );
    }
}

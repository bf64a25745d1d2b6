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
//! bound rows (`x_i = σ_i ĉ_i`), so u itself is never formed. The rows of W sit on their bounds
//! at λ = λ*, so an iteration computes the values of the other rows only, from a compact copy
//! of Ĝ_{W·} on the columns outside W that is kept up to date as constraints enter and leave
//! (O(|W|) per change).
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
//! A branch and bound over this solver ([`crate::bnb`]; the MILP MPC) solves one QP per node with the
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
//! Setup is O((n+m)² n) time and (n+m)² + (n+1)(n+m) + (n+1)² doubles of memory (Ĝ, its
//! compact rows of W and the LDLᵀ factor; 2.1 MB for n = 195, m = 150; H and A are kept as
//! well). A solve is O((n+m) n) for ĉ₀ plus
//! O((n+m−|W|)|W| + |W|²) per iteration, and O(n² + (n+|W|) n + |W|²) per refinement step;
//! `solve` allocates nothing except the returned [`QpSolution`].
//!
//! # Layout
//!
//! The solver's state is grouped by how long it lives: [`setup::Setup`] (fixed at setup: the
//! Gram matrix, the row scaling, H and A), [`data::SolveData`] (loaded by each solve: the
//! normalised bounds and the constraint values), [`factor::Factors`] (the working set, its
//! multipliers and LDLᵀ factors, which outlive a solve for the warm start) and
//! [`refine::Refinement`] (the refined solution and its scratch). The iterations are in
//! `iterate.rs`, the refinement in `refine.rs`.

mod data;
mod factor;
mod iterate;
mod refine;
mod settings;
mod setup;
#[cfg(test)]
mod tests;
mod working_set;

use std::time::{Duration, Instant};

use nalgebra::DVector;

use crate::kernels::{dot, Arith, Plain};
use crate::{QpData, QpError, QpProblem, QpSolution, QpSolver, QpStatus};
use data::SolveData;
use factor::Factors;
use refine::Refinement;
pub use settings::ActiveSetSettings;
use settings::{check_cutoff, check_time_limit};
use setup::Setup;
use working_set::Start;
pub use working_set::WorkingSet;

/// The dual active-set back-end; see the [module documentation](self).
///
/// # Example
///
/// Set up once for H = 2I and a box [0, 1]³, then solved for two linear terms, as the MPC
/// does once per period: the minimiser of ‖x‖² + fᵀx on the box is −f/2 clipped to it. The
/// second solve starts from the first one's working set.
///
/// ```
/// use geokeep_qp::{ActiveSetSettings, ActiveSetSolver, QpProblem, QpSolver, QpStatus};
/// use nalgebra::{DMatrix, DVector};
///
/// let mut problem = QpProblem::unconstrained(DMatrix::identity(3, 3) * 2.0, DVector::zeros(3));
/// problem.data.lb.fill(0.0);
/// problem.data.ub.fill(1.0);
/// let mut solver = ActiveSetSolver::new(&problem, ActiveSetSettings::default())?;
/// for (f, x) in [([-1.0, 4.0, -3.0], [0.5, 0.0, 1.0]), ([1.0, -1.0, 0.0], [0.0, 0.5, 0.0])] {
///     let mut data = problem.data.clone();
///     data.f = DVector::from_row_slice(&f);
///     let solution = solver.solve(&data)?;
///     assert_eq!(solution.status, QpStatus::Optimal);
///     assert!((solution.x - DVector::from_row_slice(&x)).amax() < 1e-12);
/// }
/// # Ok::<(), geokeep_qp::QpError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ActiveSetSolver {
    settings: ActiveSetSettings,
    /// Fixed at setup.
    setup: Setup,
    /// Loaded by each solve.
    data: SolveData,
    /// The working set and its factors (kept between solves).
    work: Factors,
    /// The refined solution of the last optimal solve.
    refine: Refinement,
    /// The working set is the optimum of the previous solve.
    warm_valid: bool,
    /// Outcome of the last solve (None before the first and after a rejected one).
    last_status: Option<QpStatus>,
}

impl ActiveSetSolver {
    /// Sets the solver up for the H and A of `problem`: Cholesky factor, normalised Gram
    /// matrix (its data are not solved). Cones are rejected.
    pub fn new(problem: &QpProblem, settings: ActiveSetSettings) -> Result<Self, QpError> {
        settings.validate()?;
        problem.validate()?;
        if !problem.socs.is_empty() {
            return Err(QpError::ConesNotSupported {
                backend: "active-set",
                count: problem.socs.len(),
            });
        }
        let setup = Setup::new(problem)?;
        let work = Factors::new(&setup);
        Ok(ActiveSetSolver {
            settings,
            data: SolveData::new(setup.n, setup.nc),
            refine: Refinement::new(setup.n, work.ld),
            work,
            setup,
            warm_valid: false,
            last_status: None,
        })
    }

    /// The working set the last solve ended with, with its multipliers: after
    /// [`QpStatus::Optimal`] or [`QpStatus::Inaccurate`] the optimal one, after any other
    /// outcome that of the last iterate (still dual feasible, so still a valid start; a
    /// linearly dependent last row is left out). Pass it to [`Self::solve_from`] to start a
    /// later solve (a child node) from it.
    pub fn working_set(&self) -> WorkingSet {
        let w = &self.work;
        let k = w.sing.unwrap_or(w.ws.len());
        WorkingSet {
            entries: w.ws[..k]
                .iter()
                .zip(&w.lam)
                .map(|(&j, &lam)| working_set::WorkingEntry {
                    index: j,
                    upper: w.upper[j],
                    lam,
                })
                .collect(),
        }
    }

    /// [`Self::working_set`] written into `out`, reusing its storage.
    pub(crate) fn working_set_into(&self, out: &mut WorkingSet) {
        let w = &self.work;
        let k = w.sing.unwrap_or(w.ws.len());
        out.entries.clear();
        out.entries
            .extend(
                w.ws[..k]
                    .iter()
                    .zip(&w.lam)
                    .map(|(&j, &lam)| working_set::WorkingEntry {
                        index: j,
                        upper: w.upper[j],
                        lam,
                    }),
            );
    }

    /// A solve of data already known to be valid for this solver (a caller that derives them
    /// from validated data), from the previous working set or from `start`, whose entries must
    /// be valid constraint indices named once.
    pub(crate) fn solve_valid(&mut self, data: &QpData, start: Option<&WorkingSet>) -> QpSolution {
        let t0 = Instant::now();
        self.last_status = None;
        debug_assert!(data.validate(self.setup.n, self.setup.m).is_ok());
        let start = match start {
            Some(ws) => {
                debug_assert!(self.check_working_set(ws).is_ok());
                Start::From(ws)
            }
            None => Start::Previous,
        };
        self.solve_inner(data, start, t0)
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
        data.validate(self.setup.n, self.setup.m)?;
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
                let n = self.setup.n;
                let d = &self.data;
                let mut q = 0.0;
                for (&j, &l) in self.work.ws.iter().zip(&self.work.lam) {
                    if l != 0.0 {
                        q += l * (0.5 * (d.c0[j] + d.c[j]) - self.bound_of(j));
                    }
                }
                let v = q + 0.5 * dot::<Plain>(&d.sf[..n], &d.c0[..n]);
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
        let nc = self.setup.nc;
        let seen = &mut self.work.seen;
        let mut bad = None;
        for (position, e) in start.entries.iter().enumerate() {
            if e.index >= nc {
                bad = Some((position, e.index, "no such constraint"));
                break;
            }
            if seen[e.index] {
                bad = Some((position, e.index, "named twice"));
                break;
            }
            seen[e.index] = true;
        }
        for e in &start.entries {
            if e.index < nc {
                seen[e.index] = false;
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

    /// ½ xᵀHx + fᵀx at x = x(λ). Since H x + f + Ĉ_Wᵀ λ = 0 holds by construction,
    /// ½ xᵀHx = −½ fᵀx − ½ λᵀ ĉ_W, so the objective costs O(n + |W|) instead of O(n²).
    fn objective(&self, x: &[f64], f: &[f64]) -> f64 {
        let lc: f64 = self
            .work
            .ws
            .iter()
            .zip(&self.work.lam)
            .map(|(&j, &l)| l * self.data.c[j])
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
        self.data.load_linear_term::<K>(&self.setup, f);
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
        self.run::<crate::kernels::Fused>(f, consistent, start, deadline)
    }

    fn run_dispatch(
        &mut self,
        f: &[f64],
        consistent: bool,
        start: Start<'_>,
        deadline: Option<Instant>,
    ) -> (QpStatus, usize) {
        #[cfg(target_arch = "x86_64")]
        if self.setup.use_fma {
            // SAFETY: use_fma is set only after run-time detection of AVX2 and FMA.
            return unsafe { self.run_fma(f, consistent, start, deadline) };
        }
        self.run::<Plain>(f, consistent, start, deadline)
    }

    /// A solve of validated data from `start`; `t0` is when the solve began.
    fn solve_inner(&mut self, data: &QpData, start: Start<'_>, t0: Instant) -> QpSolution {
        let f = &data.f;
        let consistent = self
            .data
            .load_bounds(&self.setup, data, self.settings.primal_tol);
        let deadline = self.settings.time_limit.map(|t| t0 + t);
        let (status, iterations) = self.run_dispatch(f.as_slice(), consistent, start, deadline);
        let refined = status.is_solved();
        self.warm_valid = refined;
        self.last_status = Some(status);

        let n = self.setup.n;
        let mut y_bounds = DVector::zeros(n);
        let mut y_rows = DVector::zeros(self.setup.m);
        let (x, objective) = if refined {
            (DVector::from_column_slice(&self.refine.x), self.refine.obj)
        } else {
            let x = DVector::from_fn(n, |i, _| self.setup.sigma[i] * self.data.c[i]);
            let obj = self.objective(x.as_slice(), f.as_slice());
            (x, obj)
        };
        for (i, &j) in self.work.ws.iter().enumerate() {
            let y = if refined {
                self.refine.y[i]
            } else {
                self.work.lam[i] * self.setup.inv_sigma[j]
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

impl QpSolver for ActiveSetSolver {
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let t0 = Instant::now();
        self.last_status = None;
        data.validate(self.setup.n, self.setup.m)?;
        Ok(self.solve_inner(data, Start::Previous, t0))
    }

    fn reset_warm_start(&mut self) {
        self.warm_valid = false;
    }

    fn name(&self) -> &'static str {
        "active-set"
    }
}

//! The interior point on the stage-wise QP: Mehrotra's predictor–corrector (S. Mehrotra, "On
//! the implementation of a primal–dual interior point method", *SIAM J. Optim.* 2(4), 1992) with
//! the Newton system solved by the Riccati recursion of [`super::factor`], as in HPIPM
//! (G. Frison, M. Diehl, "HPIPM: a high-performance quadratic programming framework for model
//! predictive control", IFAC 2020).
//!
//! # Why hand-written
//!
//! No maintained Rust crate solves a stage-wise (optimal-control) QP with a Riccati recursion;
//! Clarabel and the other sparse interior points factorise the generic KKT matrix, which costs
//! more and does not exploit the time-invariant stages. The method is textbook; only the
//! structure is specific.
//!
//! # Method
//!
//! Every inequality is written `g_i = σ_i (v_i − h_i) ≥ 0` with `σ_i = ±1` and `v_i` one input,
//! one slack, one output ± its slack or one input row, and gets a slack `t_i > 0` and a
//! multiplier `λ_i > 0` (rows and bounds at ±∞ are left out). The iterates keep the dynamics
//! exactly (the states are simulated from the inputs, and every Newton step keeps them), so
//! the Newton system on `(Δu, Δs)` is, with `Σ = Λ T⁻¹`, `r_p = g − t` and `w = Σ r_p + T⁻¹ r_c`,
//!
//! ```text
//! (H + Gᵀ Σ G) Δz = −(∇f + Gᵀ (w − λ)),   Δt = G Δz + r_p,   Δλ = −(Σ G Δz + w)
//! ```
//!
//! The barrier terms of the inputs and input rows go into R̃_k; each slack is eliminated with
//! its two soft rows (a 2 × 2 block in (y, s) per output), which leaves a diagonal term on the
//! output's state in Q̃_k. One Riccati factorisation per iteration serves the predictor
//! (`r_c = t ⊙ λ`) and the corrector (`r_c = t ⊙ λ + Δt_a ⊙ Δλ_a − σ μ`, `σ = (μ_a / μ)³`).
//!
//! The solve stops when the primal residual of every inequality is below `tol_feas (1 + |h_i|)`,
//! the dual residual (∇f − Gᵀλ in the inputs and slacks, by the adjoint recursion) below
//! `tol_feas` relative to the gradients and the gap `tᵀλ` below `tol |objective|`
//! ([`StagewiseSettings`](super::StagewiseSettings)).
//!
//! At the end every input whose bound is active (λ > t) and within 1e-8 of its box of it is
//! put on it exactly (an interior point stops a distance μ/λ inside: a thruster held at
//! 1e-11 N instead of 0).
//!
//! Fixed inputs (`lb = ub`) are held at their value and input rows on fixed inputs only are
//! checked once (a violated one makes the QP [`QpStatus::Infeasible`]) and left out.
//! Interior points cannot use a warm start: every solve starts from the same point.

use std::time::Instant;

use nalgebra::DVector;

use super::StagewiseSolver;
use crate::{QpData, QpError, QpSolution, QpStatus};

impl StagewiseSolver {
    /// The interior point on `data` with the natural terms `x0`, `forcing` and `q_lin`.
    pub(super) fn run(
        &mut self,
        data: &QpData,
        x0: &[f64],
        forcing: &[f64],
        q_lin: &[f64],
    ) -> Result<QpSolution, QpError> {
        let start = Instant::now();
        self.problem.stage.check_layout(data)?;
        let f = data.f.as_slice();
        let tol = self.settings.tol;
        let nu_all = self.problem.nu * self.problem.n;
        let f_u_scale = data.f.rows(0, nu_all).amax();
        let f_s_scale = data.f.rows(nu_all, data.f.len() - nu_all).amax();
        if let Some(status) = self.iterate.start(&self.problem, data) {
            return Ok(self.solution(data, q_lin, status, 0, start));
        }
        self.iterate.simulate(&self.problem, x0, forcing);
        let (p, res) = (&self.problem, &mut self.residuals);
        self.iterate.start_slacks(p);
        res.dual(p, &self.iterate, f, q_lin);
        self.iterate.start_multipliers(p, &res.rd_u, &res.rd_s);
        let mut status = QpStatus::MaxIterations;
        let mut iterations = 0;
        for it in 0..=self.settings.max_iter {
            self.iterate.values(&self.problem);
            let scales = (f_u_scale, f_s_scale);
            let m = self
                .residuals
                .measure(&self.problem, &self.iterate, f, q_lin, scales);
            let obj = self.iterate.objective(&self.problem, f, q_lin);
            if !(m.gap.is_finite() && m.primal.is_finite() && m.dual.is_finite()) {
                status = QpStatus::NumericalError;
                break;
            }
            let feas = self.settings.tol_feas;
            if m.primal <= feas && m.dual <= feas && m.gap <= tol * obj.abs().max(1e-14) {
                status = QpStatus::Optimal;
                break;
            }
            if it == self.settings.max_iter {
                // Usable to reduced accuracy?
                let loose = feas.sqrt();
                if m.primal <= loose && m.dual <= loose && m.gap <= loose * obj.abs().max(1e-14) {
                    status = QpStatus::Inaccurate;
                }
                break;
            }
            iterations = it + 1;
            let mu = if m.count > 0 {
                m.gap / m.count as f64
            } else {
                0.0
            };
            if let Err(e) = self.factor() {
                return match e {
                    QpError::NotPositiveDefinite { .. } => {
                        Ok(self.solution(data, q_lin, QpStatus::NumericalError, iterations, start))
                    }
                    other => Err(other),
                };
            }
            self.predictor_corrector(f, q_lin, m.gap, mu);
        }
        if status.is_solved() {
            self.iterate.snap_to_bounds(&self.problem, x0, forcing);
        }
        Ok(self.solution(data, q_lin, status, iterations, start))
    }

    /// The predictor, the corrector with the centring σ = (μ_a / μ)³ and the step along it
    /// (0.995 of the largest one that keeps t and λ positive), on the factorised system.
    fn predictor_corrector(&mut self, f: &[f64], q_lin: &[f64], gap: f64, mu: f64) {
        // Predictor.
        for side in self.iterate.sides.all_mut() {
            side.set_rhs(false, 0.0);
        }
        self.direction(f, q_lin, true);
        let sides = self.iterate.sides.all();
        let alpha_aff = sides.iter().map(|s| s.max_step(true)).fold(1.0, f64::min);
        let gap_aff: f64 = sides
            .iter()
            .map(|s| s.complementarity_after(alpha_aff))
            .sum();
        let sigma = if gap > 0.0 {
            (gap_aff / gap).clamp(0.0, 1.0).powi(3)
        } else {
            0.0
        };
        // Corrector.
        for side in self.iterate.sides.all_mut() {
            side.set_rhs(true, sigma * mu);
        }
        self.direction(f, q_lin, false);
        let alpha_max = self
            .iterate
            .sides
            .all()
            .iter()
            .map(|s| s.max_step(false))
            .fold(1.0, f64::min);
        let alpha = (0.995 * alpha_max).min(1.0);
        let w = &self.work;
        self.iterate.step(alpha, &w.du, &w.ds, &w.dx);
    }

    /// The solution in the condensed twin's layout: z = (u, s), the multipliers of the bounds
    /// and rows in the crate's sign convention, the objective of the natural form.
    pub(super) fn solution(
        &self,
        data: &QpData,
        q_lin: &[f64],
        status: QpStatus,
        iterations: usize,
        start: Instant,
    ) -> QpSolution {
        let p = &self.problem;
        let (nu, ny, nd, n) = (p.nu, p.ny, p.nd, p.n);
        let (it, sd) = (&self.iterate, &self.iterate.sides);
        let nu_all = nu * n;
        let nv = nu_all + ny * n;
        let mut x = DVector::zeros(nv);
        let mut y_bounds = DVector::zeros(nv);
        for i in 0..nu_all {
            x[i] = it.u[i];
            y_bounds[i] = if it.fixed[i] {
                self.residuals.fixed_mult[i]
            } else {
                sd.uhi.lambda(i) - sd.ulo.lambda(i)
            };
        }
        for j in 0..(ny * n) {
            x[nu_all + j] = it.s[j];
            y_bounds[nu_all + j] = -sd.slo.lambda(j);
        }
        let m = data.bl.len();
        let mut y_rows = DVector::zeros(m);
        for j in 0..(ny * n) {
            y_rows[2 * j] = sd.yup.lambda(j);
            y_rows[2 * j + 1] = -sd.ylo.lambda(j);
        }
        for idx in 0..(nd * n) {
            y_rows[2 * ny * n + idx] = sd.dhi.lambda(idx) - sd.dlo.lambda(idx);
        }
        QpSolution {
            objective: it.objective(p, data.f.as_slice(), q_lin),
            x,
            y_bounds,
            y_rows,
            status,
            iterations,
            solve_time: start.elapsed(),
        }
    }
}

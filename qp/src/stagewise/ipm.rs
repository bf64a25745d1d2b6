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
//! ([`StagewiseSettings`]).
//!
//! At the end every input whose bound is active (λ > t) and within 1e-8 of its box of it is
//! put on it exactly (an interior point stops a distance μ/λ inside: a thruster held at
//! 1e-11 N instead of 0).
//!
//! Fixed inputs (`lb = ub`) are held at their value and input rows on fixed inputs only are
//! checked once (a violated one makes the QP [`QpStatus::Infeasible`]) and left out.
//! Interior points cannot use a warm start: every solve starts from the same point.

// The loops index several per-stage arrays in lockstep (inputs, multipliers, barrier terms);
// iterator chains over four or five of them would hide the arithmetic.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use super::factor::{gemv, gemv_t, Riccati};
use super::StageQp;
use crate::bounds::{no_lower, no_upper};
use crate::checks::{check_dim, check_positive, check_vector_finite};
use crate::{QpData, QpError, QpSolution, QpSolver, QpStatus};

/// Settings of [`StagewiseSolver`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StagewiseSettings {
    /// Relative tolerance of the gap `tᵀλ ≤ tol |objective|` (floored at 1e-14 absolute).
    /// Default 1e-10: the objective then agrees with the active set's to about 1e-10
    /// relative, also when it is small (the condensed objective leaves the free response's
    /// cost out, and is often of order 1e-3).
    pub tol: f64,
    /// Relative tolerance of the primal residuals (`tol_feas (1 + |h_i|)`) and of the dual
    /// residual (of the inputs `tol_feas (1 + max(‖f_u‖∞, ‖λ_u‖∞))`, of the slacks
    /// `tol_feas (1 + ‖f_s‖∞)`). Default 1e-9: the Newton steps are solved
    /// to about that accuracy once the barrier terms span 1e12 and more.
    pub tol_feas: f64,
    /// Iteration cap. Default 60.
    pub max_iter: usize,
}

impl Default for StagewiseSettings {
    fn default() -> Self {
        StagewiseSettings {
            tol: 1e-10,
            tol_feas: 1e-9,
            max_iter: 60,
        }
    }
}

impl StagewiseSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), QpError> {
        check_positive("tol", self.tol)?;
        check_positive("tol_feas", self.tol_feas)?;
        if self.max_iter == 0 {
            return Err(QpError::InvalidSetting {
                field: "max_iter",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

/// The natural stage-wise data (module docs of [`super`]): the initial state, the forcing
/// `c_0 … c_{N−1}` and the state linear terms `q_1 … q_N` (flat, n_x N each), and the linear
/// term and bounds of `z` and of the rows in the layout of the condensed twin.
#[derive(Debug, Clone, PartialEq)]
pub struct StageData {
    /// x_0 (n_x).
    pub x0: DVector<f64>,
    /// c_0 … c_{N−1} (n_x N).
    pub forcing: DVector<f64>,
    /// q_1 … q_N (n_x N).
    pub q_lin: DVector<f64>,
    /// f, lb, ub of `z` and bl, bu of the soft and input rows.
    pub qp: QpData,
}

/// One family of inequalities `σ (v − h) ≥ 0` with its slacks and multipliers.
#[derive(Debug, Clone)]
struct Side {
    sign: f64,
    on: Vec<bool>,
    h: Vec<f64>,
    v: Vec<f64>,
    t: Vec<f64>,
    l: Vec<f64>,
    dt: Vec<f64>,
    dl: Vec<f64>,
    dt_aff: Vec<f64>,
    dl_aff: Vec<f64>,
    /// `w − λ` of the current right-hand side.
    wl: Vec<f64>,
}

impl Side {
    fn new(sign: f64, len: usize) -> Self {
        let z = vec![0.0; len];
        Side {
            sign,
            on: vec![false; len],
            h: z.clone(),
            v: z.clone(),
            t: z.clone(),
            l: z.clone(),
            dt: z.clone(),
            dl: z.clone(),
            dt_aff: z.clone(),
            dl_aff: z.clone(),
            wl: z,
        }
    }

    #[inline]
    fn g(&self, i: usize) -> f64 {
        self.sign * (self.v[i] - self.h[i])
    }

    #[inline]
    fn sigma(&self, i: usize) -> f64 {
        if self.on[i] {
            self.l[i] / self.t[i]
        } else {
            0.0
        }
    }

    /// Σ t λ and the number of active entries.
    fn complementarity(&self) -> (f64, usize) {
        let mut s = 0.0;
        let mut m = 0;
        for i in 0..self.on.len() {
            if self.on[i] {
                s += self.t[i] * self.l[i];
                m += 1;
            }
        }
        (s, m)
    }

    /// Largest primal residual relative to 1 + |h|.
    fn primal_residual(&self) -> f64 {
        let mut r: f64 = 0.0;
        for i in 0..self.on.len() {
            if self.on[i] {
                r = r.max((self.g(i) - self.t[i]).abs() / (1.0 + self.h[i].abs()));
            }
        }
        r
    }

    /// Sets `w − λ` for the right-hand side with `r_c = t λ + corr − σμ` (`corr` the Mehrotra
    /// term when `corrector`).
    fn set_rhs(&mut self, corrector: bool, sigma_mu: f64) {
        for i in 0..self.on.len() {
            if !self.on[i] {
                self.wl[i] = 0.0;
                continue;
            }
            let (t, l) = (self.t[i], self.l[i]);
            let rp = self.g(i) - t;
            let mut rc = t * l;
            if corrector {
                rc += self.dt_aff[i] * self.dl_aff[i] - sigma_mu;
            }
            let w = l / t * rp + rc / t;
            self.wl[i] = w - l;
        }
    }

    /// Δt and Δλ from Δv (the step of v): `Δt = σ Δv + r_p`, `Δλ = −(Σ σ Δv + w)`.
    fn recover(&mut self, dv: &[f64], affine: bool) {
        for i in 0..self.on.len() {
            if !self.on[i] {
                continue;
            }
            let (t, l) = (self.t[i], self.l[i]);
            let rp = self.g(i) - t;
            let sdv = self.sign * dv[i];
            let dt = sdv + rp;
            let dl = -(l / t * sdv + self.wl[i] + l);
            if affine {
                self.dt_aff[i] = dt;
                self.dl_aff[i] = dl;
            } else {
                self.dt[i] = dt;
                self.dl[i] = dl;
            }
        }
    }

    /// The largest step in (0, 1] keeping t and λ nonnegative along the given direction.
    fn max_step(&self, affine: bool) -> f64 {
        let (dt, dl) = if affine {
            (&self.dt_aff, &self.dl_aff)
        } else {
            (&self.dt, &self.dl)
        };
        let mut a: f64 = 1.0;
        for i in 0..self.on.len() {
            if self.on[i] {
                if dt[i] < 0.0 {
                    a = a.min(-self.t[i] / dt[i]);
                }
                if dl[i] < 0.0 {
                    a = a.min(-self.l[i] / dl[i]);
                }
            }
        }
        a
    }

    /// Σ (t + α Δt_a)(λ + α Δλ_a).
    fn complementarity_after(&self, alpha: f64) -> f64 {
        let mut s = 0.0;
        for i in 0..self.on.len() {
            if self.on[i] {
                s += (self.t[i] + alpha * self.dt_aff[i]) * (self.l[i] + alpha * self.dl_aff[i]);
            }
        }
        s
    }

    fn step(&mut self, alpha: f64) {
        for i in 0..self.on.len() {
            if self.on[i] {
                self.t[i] += alpha * self.dt[i];
                self.l[i] += alpha * self.dl[i];
            }
        }
    }
}

/// The structure-exploiting back-end: Mehrotra's interior point on the stage-wise QP with a
/// Riccati factorisation (module docs). Behind [`QpSolver`] it solves the condensed twin's
/// data ([`super`]).
#[derive(Debug, Clone)]
pub struct StagewiseSolver {
    stage: StageQp,
    settings: StagewiseSettings,
    nx: usize,
    nu: usize,
    ny: usize,
    nd: usize,
    n: usize,
    /// A, B, Q_1 … Q_N and R, column-major.
    a: Vec<f64>,
    b: Vec<f64>,
    q: Vec<Vec<f64>>,
    r: Vec<f64>,
    riccati: Riccati,
    /// R̃_k per stage (n_u² each) and the diagonal additions to Q_k (n_x N).
    rt: Vec<f64>,
    q_diag: Vec<f64>,
    /// Iterate: inputs, slacks, states x_1 … x_N.
    u: Vec<f64>,
    s: Vec<f64>,
    x: Vec<f64>,
    fixed: Vec<bool>,
    /// The multiplier of each fixed input (−∇f + Gᵀλ there), from the last dual residual.
    fixed_mult: Vec<f64>,
    /// ∇f − Gᵀλ of the last dual residual, in the inputs and in the slacks.
    rd_u: Vec<f64>,
    rd_s: Vec<f64>,
    /// Inequalities: input lower/upper, slack lower, soft upper (y − s ≤ bu), soft lower
    /// (y + s ≥ bl), input-row lower/upper.
    ulo: Side,
    uhi: Side,
    slo: Side,
    yup: Side,
    ylo: Side,
    dlo: Side,
    dhi: Side,
    /// Work vectors.
    r_lin: Vec<f64>,
    q_lin: Vec<f64>,
    du: Vec<f64>,
    dx: Vec<f64>,
    ds: Vec<f64>,
    /// Per output (n_y N): h_ss, h_ys / h_ss and g_s / h_ss of the slack elimination (the
    /// first two set with the factorisation, the third with each right-hand side).
    h_ss: Vec<f64>,
    ys_ratio: Vec<f64>,
    gs_ratio: Vec<f64>,
    dv_d: Vec<f64>,
    dv_yup: Vec<f64>,
    dv_ylo: Vec<f64>,
}

fn column_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    m.as_slice().to_vec()
}

impl StagewiseSolver {
    /// Sets the solver up for the stage-wise QP `stage`.
    pub fn new(stage: &StageQp, settings: StagewiseSettings) -> Result<Self, QpError> {
        stage.validate()?;
        settings.validate()?;
        let (nx, nu, ny, nd, n) = (
            stage.nx(),
            stage.nu(),
            stage.ny(),
            stage.nd(),
            stage.horizon(),
        );
        let a = column_major(&stage.a);
        let b = column_major(&stage.b);
        Ok(StagewiseSolver {
            riccati: Riccati::new(a.clone(), b.clone(), nx, nu, n),
            a,
            b,
            q: stage.q.iter().map(column_major).collect(),
            r: column_major(&stage.r),
            rt: vec![0.0; nu * nu * n],
            q_diag: vec![0.0; nx * n],
            u: vec![0.0; nu * n],
            s: vec![0.0; ny * n],
            x: vec![0.0; nx * n],
            fixed: vec![false; nu * n],
            fixed_mult: vec![0.0; nu * n],
            rd_u: vec![0.0; nu * n],
            rd_s: vec![0.0; ny * n],
            ulo: Side::new(1.0, nu * n),
            uhi: Side::new(-1.0, nu * n),
            slo: Side::new(1.0, ny * n),
            yup: Side::new(-1.0, ny * n),
            ylo: Side::new(1.0, ny * n),
            dlo: Side::new(1.0, nd * n),
            dhi: Side::new(-1.0, nd * n),
            r_lin: vec![0.0; nu * n],
            q_lin: vec![0.0; nx * n],
            du: vec![0.0; nu * n],
            dx: vec![0.0; nx * n],
            ds: vec![0.0; ny * n],
            h_ss: vec![0.0; ny * n],
            ys_ratio: vec![0.0; ny * n],
            gs_ratio: vec![0.0; ny * n],
            dv_d: vec![0.0; nd * n],
            dv_yup: vec![0.0; ny * n],
            dv_ylo: vec![0.0; ny * n],
            stage: stage.clone(),
            settings,
            nx,
            nu,
            ny,
            nd,
            n,
        })
    }

    /// The stage-wise QP it was set up for.
    pub fn stage(&self) -> &StageQp {
        &self.stage
    }

    /// Solves the natural stage-wise form (x_0, forcing, state linear terms). The objective
    /// returned is the stage-wise one (the condensed objective plus the free response's cost).
    pub fn solve_stagewise(&mut self, data: &StageData) -> Result<QpSolution, QpError> {
        let (nx, n) = (self.nx, self.n);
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

    /// x_1 … x_N from the inputs (x_{k+1} = A x_k + B u_k + c_k).
    fn simulate(&mut self, x0: &[f64], forcing: &[f64]) {
        let (nx, nu) = (self.nx, self.nu);
        let mut prev = x0.to_vec();
        for k in 0..self.n {
            let next = &mut self.x[nx * k..nx * (k + 1)];
            gemv(&self.a, nx, &prev, next, false);
            gemv(&self.b, nx, &self.u[nu * k..nu * (k + 1)], next, true);
            for (v, c) in next.iter_mut().zip(&forcing[nx * k..nx * (k + 1)]) {
                *v += c;
            }
            prev.copy_from_slice(next);
        }
    }

    /// The values v of every inequality at the current iterate.
    fn values(&mut self) {
        let (nx, nu, ny, nd) = (self.nx, self.nu, self.ny, self.nd);
        self.ulo.v.copy_from_slice(&self.u);
        self.uhi.v.copy_from_slice(&self.u);
        self.slo.v.copy_from_slice(&self.s);
        for k in 0..self.n {
            for (j, &(si, w)) in self.stage.outputs.iter().enumerate() {
                let y = self.x[nx * k + si] / w;
                let s = self.s[ny * k + j];
                self.yup.v[ny * k + j] = y - s;
                self.ylo.v[ny * k + j] = y + s;
            }
            for r in 0..nd {
                let mut v = 0.0;
                for i in 0..nu {
                    v += self.stage.input_rows[(r, i)] * self.u[nu * k + i];
                }
                self.dlo.v[nd * k + r] = v;
                self.dhi.v[nd * k + r] = v;
            }
        }
    }

    fn sides(&self) -> [&Side; 7] {
        [
            &self.ulo, &self.uhi, &self.slo, &self.yup, &self.ylo, &self.dlo, &self.dhi,
        ]
    }

    fn sides_mut(&mut self) -> [&mut Side; 7] {
        [
            &mut self.ulo,
            &mut self.uhi,
            &mut self.slo,
            &mut self.yup,
            &mut self.ylo,
            &mut self.dlo,
            &mut self.dhi,
        ]
    }

    /// Sets the bounds, the fixed inputs and the starting point; `Err(Some(status))` when
    /// the data are infeasible on their face.
    fn start(&mut self, data: &QpData) -> Option<QpStatus> {
        let (nu, ny, nd, n) = (self.nu, self.ny, self.nd, self.n);
        let nu_all = nu * n;
        for i in 0..nu_all {
            let (lb, ub) = (data.lb[i], data.ub[i]);
            let fixed = lb == ub;
            self.fixed[i] = fixed;
            self.ulo.on[i] = !fixed && !no_lower(lb);
            self.uhi.on[i] = !fixed && !no_upper(ub);
            self.ulo.h[i] = lb;
            self.uhi.h[i] = ub;
            self.u[i] = match (no_lower(lb), no_upper(ub)) {
                _ if fixed => lb,
                // Near the lower bound: most thrusters are off at the optimum.
                (false, false) => lb + 0.03 * (ub - lb),
                (false, true) => lb + 1.0,
                (true, false) => ub - 1.0,
                (true, true) => 0.0,
            };
        }
        for j in 0..(ny * n) {
            let lb = data.lb[nu_all + j];
            self.slo.on[j] = !no_lower(lb);
            self.slo.h[j] = lb;
            self.yup.on[j] = !no_upper(data.bu[2 * j]);
            self.yup.h[j] = data.bu[2 * j];
            self.ylo.on[j] = !no_lower(data.bl[2 * j + 1]);
            self.ylo.h[j] = data.bl[2 * j + 1];
        }
        let base = 2 * ny * n;
        for k in 0..n {
            for r in 0..nd {
                let idx = nd * k + r;
                let (bl, bu) = (data.bl[base + idx], data.bu[base + idx]);
                let free = (0..nu)
                    .any(|i| self.stage.input_rows[(r, i)] != 0.0 && !self.fixed[nu * k + i]);
                self.dlo.h[idx] = bl;
                self.dhi.h[idx] = bu;
                self.dlo.on[idx] = free && !no_lower(bl);
                self.dhi.on[idx] = free && !no_upper(bu);
                if !free {
                    let v: f64 = (0..nu)
                        .map(|i| self.stage.input_rows[(r, i)] * self.u[nu * k + i])
                        .sum();
                    let tol = 1e-9;
                    if v < bl - tol * (1.0 + bl.abs()) || v > bu + tol * (1.0 + bu.abs()) {
                        return Some(QpStatus::Infeasible);
                    }
                }
            }
        }
        None
    }

    /// Slacks, t and λ of the starting point (after [`Self::simulate`]): each slack just
    /// above what its rows need, the multipliers balancing the gradient at that point (so the
    /// dual residual starts near zero whatever the scale of the penalties), the slacks t the
    /// constraint values with a floor.
    fn start_slacks(&mut self, f: &[f64], q_lin: &[f64]) {
        let (nx, nu, ny) = (self.nx, self.nu, self.ny);
        // Measured on the paper's MPC QPs (N = 15, 100 closed-loop QPs): 17.6 iterations with
        // these; t from the constraint values with no floor 20.4, a floor of 1 19.7; inputs at
        // half their box 20.8, slack margins of 0.01 and 1 20.9 and 21.7.
        let margin = 0.1;
        let share = 0.01;
        let floor = 0.1;
        let eps_rel = 1e-2;
        for k in 0..self.n {
            for (j, &(si, w)) in self.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let y = self.x[nx * k + si] / w;
                let mut need: f64 = 0.0;
                if self.yup.on[idx] {
                    need = need.max(y - self.yup.h[idx]);
                }
                if self.ylo.on[idx] {
                    need = need.max(self.ylo.h[idx] - y);
                }
                let lb = if self.slo.on[idx] {
                    self.slo.h[idx]
                } else {
                    0.0
                };
                self.s[idx] = lb.max(need) + margin;
            }
        }
        self.values();
        for side in self.sides_mut() {
            for i in 0..side.on.len() {
                side.l[i] = 0.0;
            }
        }
        self.dual_residual(f, q_lin);
        let scale = 1.0 + self.rd_u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..(nu * self.n) {
            let r = self.rd_u[i];
            let eps = eps_rel * (r.abs() + 1e-3 * scale);
            self.ulo.l[i] = r.max(0.0) + eps;
            self.uhi.l[i] = (-r).max(0.0) + eps;
        }
        for idx in 0..(ny * self.n) {
            let r = self.rd_s[idx].max(1e-3 * scale);
            let (up, lo) = (self.yup.on[idx], self.ylo.on[idx]);
            let rows = share * r;
            self.yup.l[idx] = rows;
            self.ylo.l[idx] = rows;
            let used = rows * (up as u8 + lo as u8) as f64;
            self.slo.l[idx] = (r - used).max(eps_rel * r);
        }
        for side in [&mut self.dlo, &mut self.dhi] {
            for i in 0..side.on.len() {
                side.l[i] = eps_rel * scale;
            }
        }
        for side in self.sides_mut() {
            for i in 0..side.on.len() {
                if side.on[i] {
                    side.t[i] = side.g(i).max(floor);
                } else {
                    side.l[i] = 0.0;
                    side.t[i] = 1.0;
                }
            }
        }
    }

    /// ∇f − Gᵀλ in the inputs and slacks (the adjoint recursion), its largest entry.
    fn dual_residual(&mut self, f: &[f64], q_lin: &[f64]) -> (f64, f64) {
        let (nx, nu, ny, nd, n) = (self.nx, self.nu, self.ny, self.nd, self.n);
        let nu_all = nu * n;
        let (mut res, mut res_s): (f64, f64) = (0.0, 0.0);
        let mut pi = vec![0.0; nx];
        let mut grad = vec![0.0; nx];
        let mut ru = vec![0.0; nu];
        for k in (0..n).rev() {
            // π_{k+1} = ∇_{x_{k+1}} + Aᵀ π_{k+2} (x index k).
            gemv(
                &self.q[k],
                nx,
                &self.x[nx * k..nx * (k + 1)],
                &mut grad,
                false,
            );
            for i in 0..nx {
                grad[i] += q_lin[nx * k + i];
            }
            for (j, &(si, w)) in self.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let (lu, ll) = (on_l(&self.yup, idx), on_l(&self.ylo, idx));
                grad[si] += (lu - ll) / w;
                let rs = f[nu_all + idx] + self.stage.slack_hessian * self.s[idx]
                    - on_l(&self.slo, idx)
                    - lu
                    - ll;
                self.rd_s[idx] = rs;
                res_s = res_s.max(rs.abs());
            }
            if k + 1 < n {
                gemv_t(&self.a, nx, &pi, &mut grad, true);
            }
            pi.copy_from_slice(&grad);
            // r_{u_k} = R u_k + f_k − λ_lo + λ_hi − Dᵀ(λ_dlo − λ_dhi) + Bᵀ π_{k+1}.
            gemv(&self.r, nu, &self.u[nu * k..nu * (k + 1)], &mut ru, false);
            gemv_t(&self.b, nx, &pi, &mut ru, true);
            for i in 0..nu {
                let vi = nu * k + i;
                ru[i] += f[vi] - on_l(&self.ulo, vi) + on_l(&self.uhi, vi);
            }
            for r in 0..nd {
                let idx = nd * k + r;
                let dl = on_l(&self.dlo, idx) - on_l(&self.dhi, idx);
                for i in 0..nu {
                    ru[i] -= self.stage.input_rows[(r, i)] * dl;
                }
            }
            for i in 0..nu {
                self.rd_u[nu * k + i] = ru[i];
                if self.fixed[nu * k + i] {
                    self.fixed_mult[nu * k + i] = -ru[i];
                } else {
                    res = res.max(ru[i].abs());
                }
            }
        }
        (res, res_s)
    }

    /// The Newton matrices (barrier terms) for the current iterate, factorised.
    fn factor(&mut self) -> Result<(), QpError> {
        let (nx, nu, ny, nd, n) = (self.nx, self.nu, self.ny, self.nd, self.n);
        let qs = self.stage.slack_hessian;
        self.q_diag.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..n {
            let rt = &mut self.rt[nu * nu * k..nu * nu * (k + 1)];
            rt.copy_from_slice(&self.r);
            for i in 0..nu {
                let vi = nu * k + i;
                rt[i * nu + i] += self.ulo.sigma(vi) + self.uhi.sigma(vi);
            }
            for r in 0..nd {
                let idx = nd * k + r;
                let sg = self.dlo.sigma(idx) + self.dhi.sigma(idx);
                if sg != 0.0 {
                    for i in 0..nu {
                        let di = self.stage.input_rows[(r, i)];
                        if di == 0.0 {
                            continue;
                        }
                        for j in 0..nu {
                            rt[j * nu + i] += sg * di * self.stage.input_rows[(r, j)];
                        }
                    }
                }
            }
            for (j, &(si, w)) in self.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let (su, sl, ss) = (
                    self.yup.sigma(idx),
                    self.ylo.sigma(idx),
                    self.slo.sigma(idx),
                );
                let h_ss = su + sl + ss + qs;
                let h_ys = sl - su;
                self.h_ss[idx] = h_ss;
                self.ys_ratio[idx] = h_ys / h_ss;
                let h_yy = su + sl - h_ys * h_ys / h_ss;
                self.q_diag[nx * k + si] += h_yy / (w * w);
            }
        }
        self.riccati
            .factor(&self.q, &self.q_diag, &self.rt, &self.fixed)
    }

    /// One Newton direction for the right-hand side set in the sides (`wl`), written into the
    /// sides' Δt, Δλ (or their affine copies).
    fn direction(&mut self, f: &[f64], q_lin: &[f64], affine: bool) {
        let (nx, nu, ny, nd, n) = (self.nx, self.nu, self.ny, self.nd, self.n);
        let nu_all = nu * n;
        let qs = self.stage.slack_hessian;
        // Linear terms: r̃ = ∇_u f + Σ σ (w − λ) ∂v/∂u, q̃ = ∇_x f + outputs after the slack
        // elimination.
        for k in 0..n {
            let uk = &self.u[nu * k..nu * (k + 1)];
            let rl = &mut self.r_lin[nu * k..nu * (k + 1)];
            gemv(&self.r, nu, uk, rl, false);
            for i in 0..nu {
                let vi = nu * k + i;
                rl[i] += f[vi] + self.ulo.wl[vi] - self.uhi.wl[vi];
            }
            for r in 0..nd {
                let idx = nd * k + r;
                let c = self.dlo.wl[idx] - self.dhi.wl[idx];
                if c != 0.0 {
                    for i in 0..nu {
                        rl[i] += self.stage.input_rows[(r, i)] * c;
                    }
                }
            }
            let ql = &mut self.q_lin[nx * k..nx * (k + 1)];
            gemv(&self.q[k], nx, &self.x[nx * k..nx * (k + 1)], ql, false);
            for i in 0..nx {
                ql[i] += q_lin[nx * k + i];
            }
            for (j, &(si, w)) in self.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let h_ss = self.h_ss[idx];
                let g_y = -self.yup.wl[idx] + self.ylo.wl[idx];
                let g_s = f[nu_all + idx]
                    + qs * self.s[idx]
                    + self.yup.wl[idx]
                    + self.ylo.wl[idx]
                    + self.slo.wl[idx];
                self.gs_ratio[idx] = g_s / h_ss;
                ql[si] += (g_y - self.ys_ratio[idx] * g_s) / w;
            }
        }
        self.riccati.solve(
            &self.r_lin,
            &self.q_lin,
            &self.fixed,
            &mut self.du,
            &mut self.dx,
        );
        for k in 0..n {
            for (j, &(si, w)) in self.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let dy = self.dx[nx * k + si] / w;
                let ds = -self.gs_ratio[idx] - self.ys_ratio[idx] * dy;
                self.ds[idx] = ds;
                self.dv_yup[idx] = dy - ds;
                self.dv_ylo[idx] = dy + ds;
            }
            for r in 0..nd {
                let mut v = 0.0;
                for i in 0..nu {
                    v += self.stage.input_rows[(r, i)] * self.du[nu * k + i];
                }
                self.dv_d[nd * k + r] = v;
            }
        }
        self.ulo.recover(&self.du, affine);
        self.uhi.recover(&self.du, affine);
        self.slo.recover(&self.ds, affine);
        self.yup.recover(&self.dv_yup, affine);
        self.ylo.recover(&self.dv_ylo, affine);
        self.dlo.recover(&self.dv_d, affine);
        self.dhi.recover(&self.dv_d, affine);
    }

    /// ½ Σ x Q x + q x + ½ Σ u R u + fᵀz + ½ q_s Σ s².
    fn objective(&self, f: &[f64], q_lin: &[f64]) -> f64 {
        let (nx, nu, n) = (self.nx, self.nu, self.n);
        let mut obj = 0.0;
        let mut tmp = vec![0.0; nx];
        let mut tu = vec![0.0; nu];
        for k in 0..n {
            let xk = &self.x[nx * k..nx * (k + 1)];
            gemv(&self.q[k], nx, xk, &mut tmp, false);
            for i in 0..nx {
                obj += xk[i] * (0.5 * tmp[i] + q_lin[nx * k + i]);
            }
            let uk = &self.u[nu * k..nu * (k + 1)];
            gemv(&self.r, nu, uk, &mut tu, false);
            for i in 0..nu {
                obj += uk[i] * (0.5 * tu[i] + f[nu * k + i]);
            }
        }
        let nu_all = nu * n;
        for (j, s) in self.s.iter().enumerate() {
            obj += s * (0.5 * self.stage.slack_hessian * s + f[nu_all + j]);
        }
        obj
    }

    fn run(
        &mut self,
        data: &QpData,
        x0: &[f64],
        forcing: &[f64],
        q_lin: &[f64],
    ) -> Result<QpSolution, QpError> {
        let start = Instant::now();
        self.stage.check_layout(data)?;
        let f = data.f.as_slice();
        let tol = self.settings.tol;
        let nu_all = self.nu * self.n;
        let f_u_scale = data.f.rows(0, nu_all).amax();
        let f_s_scale = data.f.rows(nu_all, data.f.len() - nu_all).amax();
        if let Some(status) = self.start(data) {
            return Ok(self.solution(data, q_lin, status, 0, start));
        }
        self.simulate(x0, forcing);
        self.start_slacks(f, q_lin);
        let mut status = QpStatus::MaxIterations;
        let mut iterations = 0;
        for it in 0..=self.settings.max_iter {
            self.values();
            let (mut gap, mut m) = (0.0, 0);
            let mut res_p: f64 = 0.0;
            for side in self.sides() {
                let (g, c) = side.complementarity();
                gap += g;
                m += c;
                res_p = res_p.max(side.primal_residual());
            }
            // The dual residual of the inputs against their gradients and multipliers, and of
            // the slacks against their penalty (ρ ~ 1e6 in the MPC: a separate scale).
            let (res_u, res_s) = self.dual_residual(f, q_lin);
            let l_max = [&self.ulo, &self.uhi, &self.dlo, &self.dhi]
                .iter()
                .flat_map(|s| {
                    s.on.iter()
                        .zip(&s.l)
                        .filter(|(on, _)| **on)
                        .map(|(_, l)| *l)
                })
                .fold(0.0, f64::max);
            let res_d = (res_u / (1.0 + f_u_scale.max(l_max))).max(res_s / (1.0 + f_s_scale));
            let obj = self.objective(f, q_lin);
            if !(gap.is_finite() && res_p.is_finite() && res_d.is_finite()) {
                status = QpStatus::NumericalError;
                break;
            }
            let feas = self.settings.tol_feas;
            if res_p <= feas && res_d <= feas && gap <= tol * obj.abs().max(1e-14) {
                status = QpStatus::Optimal;
                break;
            }
            if it == self.settings.max_iter {
                // Usable to reduced accuracy?
                let loose = feas.sqrt();
                if res_p <= loose && res_d <= loose && gap <= loose * obj.abs().max(1e-14) {
                    status = QpStatus::Inaccurate;
                }
                break;
            }
            iterations = it + 1;
            let mu = if m > 0 { gap / m as f64 } else { 0.0 };
            if let Err(e) = self.factor() {
                return match e {
                    QpError::NotPositiveDefinite { .. } => {
                        Ok(self.solution(data, q_lin, QpStatus::NumericalError, iterations, start))
                    }
                    other => Err(other),
                };
            }
            // Predictor.
            for side in self.sides_mut() {
                side.set_rhs(false, 0.0);
            }
            self.direction(f, q_lin, true);
            let alpha_aff = self
                .sides()
                .iter()
                .map(|s| s.max_step(true))
                .fold(1.0, f64::min);
            let gap_aff: f64 = self
                .sides()
                .iter()
                .map(|s| s.complementarity_after(alpha_aff))
                .sum();
            let sigma = if gap > 0.0 {
                (gap_aff / gap).clamp(0.0, 1.0).powi(3)
            } else {
                0.0
            };
            // Corrector.
            for side in self.sides_mut() {
                side.set_rhs(true, sigma * mu);
            }
            self.direction(f, q_lin, false);
            let alpha_max = self
                .sides()
                .iter()
                .map(|s| s.max_step(false))
                .fold(1.0, f64::min);
            let alpha = (0.995 * alpha_max).min(1.0);
            for i in 0..self.u.len() {
                self.u[i] += alpha * self.du[i];
            }
            for i in 0..self.s.len() {
                self.s[i] += alpha * self.ds[i];
            }
            for i in 0..self.x.len() {
                self.x[i] += alpha * self.dx[i];
            }
            for side in self.sides_mut() {
                side.step(alpha);
            }
        }
        if status.is_solved() {
            self.snap_to_bounds(x0, forcing);
        }
        Ok(self.solution(data, q_lin, status, iterations, start))
    }

    /// Puts every input whose bound is active at the interior point (its multiplier above its
    /// slack t) and within 1e-8 of its box's width of it exactly on that bound, and
    /// re-simulates the states. An interior point ends a distance of about μ/λ inside its
    /// active bounds: 1e-11 N of a thruster that the active set holds at exactly 0, which a
    /// quantizer would fire for picoseconds. Slacks are left as they are: moving one would
    /// break its soft row by as much.
    fn snap_to_bounds(&mut self, x0: &[f64], forcing: &[f64]) {
        for i in 0..self.u.len() {
            if self.fixed[i] {
                continue;
            }
            let width = if self.ulo.on[i] && self.uhi.on[i] {
                self.uhi.h[i] - self.ulo.h[i]
            } else {
                1.0
            };
            let near = 1e-8 * width;
            if self.ulo.on[i] && self.ulo.l[i] > self.ulo.t[i] && self.u[i] - self.ulo.h[i] <= near
            {
                self.u[i] = self.ulo.h[i];
            } else if self.uhi.on[i]
                && self.uhi.l[i] > self.uhi.t[i]
                && self.uhi.h[i] - self.u[i] <= near
            {
                self.u[i] = self.uhi.h[i];
            }
        }
        self.simulate(x0, forcing);
    }

    fn solution(
        &self,
        data: &QpData,
        q_lin: &[f64],
        status: QpStatus,
        iterations: usize,
        start: Instant,
    ) -> QpSolution {
        let (nu, ny, nd, n) = (self.nu, self.ny, self.nd, self.n);
        let nu_all = nu * n;
        let nv = nu_all + ny * n;
        let mut x = DVector::zeros(nv);
        let mut y_bounds = DVector::zeros(nv);
        for i in 0..nu_all {
            x[i] = self.u[i];
            y_bounds[i] = if self.fixed[i] {
                self.fixed_mult[i]
            } else {
                on_l(&self.uhi, i) - on_l(&self.ulo, i)
            };
        }
        for j in 0..(ny * n) {
            x[nu_all + j] = self.s[j];
            y_bounds[nu_all + j] = -on_l(&self.slo, j);
        }
        let m = data.bl.len();
        let mut y_rows = DVector::zeros(m);
        for j in 0..(ny * n) {
            y_rows[2 * j] = on_l(&self.yup, j);
            y_rows[2 * j + 1] = -on_l(&self.ylo, j);
        }
        for idx in 0..(nd * n) {
            y_rows[2 * ny * n + idx] = on_l(&self.dhi, idx) - on_l(&self.dlo, idx);
        }
        QpSolution {
            objective: self.objective(data.f.as_slice(), q_lin),
            x,
            y_bounds,
            y_rows,
            status,
            iterations,
            solve_time: start.elapsed(),
        }
    }
}

#[inline]
fn on_l(side: &Side, i: usize) -> f64 {
    if side.on[i] {
        side.l[i]
    } else {
        0.0
    }
}

impl QpSolver for StagewiseSolver {
    /// Solves the condensed twin's data: the stage-wise QP with x_0 = 0, c_k = 0, q_k = 0
    /// (module docs of [`super`]).
    fn solve(&mut self, data: &QpData) -> Result<QpSolution, QpError> {
        let zeros_x = vec![0.0; self.nx];
        let zeros = vec![0.0; self.nx * self.n];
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

//! The Newton system of an iteration: its barrier terms in R̃_k and Q̃_k, the elimination of
//! each slack with its two soft rows, and the direction from the Riccati recursion
//! ([`super::factor`]).

// The loops index several per-stage arrays in lockstep (inputs, multipliers, barrier terms);
// iterator chains over four or five of them would hide the arithmetic.
#![allow(clippy::needless_range_loop)]

use super::factor::gemv;
use super::problem::Problem;
use super::StagewiseSolver;
use crate::QpError;

/// Per output (n_y N), the 2 × 2 block in (y, s) of the slack elimination: h_ss, h_ys / h_ss
/// (set with the factorisation) and g_s / h_ss (set with each right-hand side).
#[derive(Debug, Clone)]
pub(super) struct SlackElimination {
    pub(super) h_ss: Vec<f64>,
    pub(super) ys_ratio: Vec<f64>,
    pub(super) gs_ratio: Vec<f64>,
}

impl SlackElimination {
    /// Storage for the outputs of `p`.
    pub(super) fn new(p: &Problem) -> Self {
        let len = p.ny * p.n;
        SlackElimination {
            h_ss: vec![0.0; len],
            ys_ratio: vec![0.0; len],
            gs_ratio: vec![0.0; len],
        }
    }
}

/// The scratch of the Newton system: its matrices and right-hand sides and the direction.
#[derive(Debug, Clone)]
pub(super) struct Workspace {
    /// R̃_k per stage (n_u² each) and the diagonal additions to Q_k (n_x N).
    pub(super) rt: Vec<f64>,
    pub(super) q_diag: Vec<f64>,
    /// The linear terms r̃ (n_u N) and q̃ (n_x N) of the recursion.
    pub(super) r_lin: Vec<f64>,
    pub(super) q_lin: Vec<f64>,
    /// The direction: Δu, Δx, Δs.
    pub(super) du: Vec<f64>,
    pub(super) dx: Vec<f64>,
    pub(super) ds: Vec<f64>,
    /// The steps of the input rows' values D Δu_k and of the soft rows' values Δy ∓ Δs.
    pub(super) dv_d: Vec<f64>,
    pub(super) dv_yup: Vec<f64>,
    pub(super) dv_ylo: Vec<f64>,
}

impl Workspace {
    /// Storage for the Newton systems of `p`.
    pub(super) fn new(p: &Problem) -> Self {
        let (nx, nu, ny, nd, n) = (p.nx, p.nu, p.ny, p.nd, p.n);
        Workspace {
            rt: vec![0.0; nu * nu * n],
            q_diag: vec![0.0; nx * n],
            r_lin: vec![0.0; nu * n],
            q_lin: vec![0.0; nx * n],
            du: vec![0.0; nu * n],
            dx: vec![0.0; nx * n],
            ds: vec![0.0; ny * n],
            dv_d: vec![0.0; nd * n],
            dv_yup: vec![0.0; ny * n],
            dv_ylo: vec![0.0; ny * n],
        }
    }
}

impl StagewiseSolver {
    /// The Newton matrices (barrier terms) for the current iterate, factorised.
    pub(super) fn factor(&mut self) -> Result<(), QpError> {
        let p = &self.problem;
        let (nx, nu, ny, nd, n) = (p.nx, p.nu, p.ny, p.nd, p.n);
        let sd = &self.iterate.sides;
        let (work, elim) = (&mut self.work, &mut self.elimination);
        let qs = p.stage.slack_hessian;
        work.q_diag.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..n {
            let rt = &mut work.rt[nu * nu * k..nu * nu * (k + 1)];
            rt.copy_from_slice(&p.r);
            for i in 0..nu {
                let vi = nu * k + i;
                rt[i * nu + i] += sd.ulo.sigma(vi) + sd.uhi.sigma(vi);
            }
            for r in 0..nd {
                let idx = nd * k + r;
                let sg = sd.dlo.sigma(idx) + sd.dhi.sigma(idx);
                if sg != 0.0 {
                    for i in 0..nu {
                        let di = p.stage.input_rows[(r, i)];
                        if di == 0.0 {
                            continue;
                        }
                        for j in 0..nu {
                            rt[j * nu + i] += sg * di * p.stage.input_rows[(r, j)];
                        }
                    }
                }
            }
            for (j, &(si, w)) in p.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let (su, sl, ss) = (sd.yup.sigma(idx), sd.ylo.sigma(idx), sd.slo.sigma(idx));
                let h_ss = su + sl + ss + qs;
                let h_ys = sl - su;
                elim.h_ss[idx] = h_ss;
                elim.ys_ratio[idx] = h_ys / h_ss;
                let h_yy = su + sl - h_ys * h_ys / h_ss;
                work.q_diag[nx * k + si] += h_yy / (w * w);
            }
        }
        self.riccati
            .factor(&p.q, &work.q_diag, &work.rt, &self.iterate.fixed)
    }

    /// One Newton direction for the right-hand side set in the sides (`wl`), written into the
    /// sides' Δt, Δλ (or their affine copies).
    pub(super) fn direction(&mut self, f: &[f64], q_lin: &[f64], affine: bool) {
        self.linear_terms(f, q_lin);
        let work = &mut self.work;
        self.riccati.solve(
            &work.r_lin,
            &work.q_lin,
            &self.iterate.fixed,
            &mut work.du,
            &mut work.dx,
        );
        let p = &self.problem;
        let (nx, nu, ny, nd, n) = (p.nx, p.nu, p.ny, p.nd, p.n);
        let elim = &self.elimination;
        for k in 0..n {
            for (j, &(si, w)) in p.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let dy = work.dx[nx * k + si] / w;
                let ds = -elim.gs_ratio[idx] - elim.ys_ratio[idx] * dy;
                work.ds[idx] = ds;
                work.dv_yup[idx] = dy - ds;
                work.dv_ylo[idx] = dy + ds;
            }
            for r in 0..nd {
                let mut v = 0.0;
                for i in 0..nu {
                    v += p.stage.input_rows[(r, i)] * work.du[nu * k + i];
                }
                work.dv_d[nd * k + r] = v;
            }
        }
        let sd = &mut self.iterate.sides;
        sd.ulo.recover(&work.du, affine);
        sd.uhi.recover(&work.du, affine);
        sd.slo.recover(&work.ds, affine);
        sd.yup.recover(&work.dv_yup, affine);
        sd.ylo.recover(&work.dv_ylo, affine);
        sd.dlo.recover(&work.dv_d, affine);
        sd.dhi.recover(&work.dv_d, affine);
    }

    /// The linear terms of the recursion: r̃ = ∇_u f + Σ σ (w − λ) ∂v/∂u, q̃ = ∇_x f + the
    /// outputs' terms after the slack elimination.
    fn linear_terms(&mut self, f: &[f64], q_lin: &[f64]) {
        let p = &self.problem;
        let (nx, nu, ny, nd, n) = (p.nx, p.nu, p.ny, p.nd, p.n);
        let nu_all = nu * n;
        let qs = p.stage.slack_hessian;
        let it = &self.iterate;
        let sd = &it.sides;
        let (work, elim) = (&mut self.work, &mut self.elimination);
        for k in 0..n {
            let uk = &it.u[nu * k..nu * (k + 1)];
            let rl = &mut work.r_lin[nu * k..nu * (k + 1)];
            gemv(&p.r, nu, uk, rl, false);
            for i in 0..nu {
                let vi = nu * k + i;
                rl[i] += f[vi] + sd.ulo.wl[vi] - sd.uhi.wl[vi];
            }
            for r in 0..nd {
                let idx = nd * k + r;
                let c = sd.dlo.wl[idx] - sd.dhi.wl[idx];
                if c != 0.0 {
                    for i in 0..nu {
                        rl[i] += p.stage.input_rows[(r, i)] * c;
                    }
                }
            }
            let ql = &mut work.q_lin[nx * k..nx * (k + 1)];
            gemv(&p.q[k], nx, &it.x[nx * k..nx * (k + 1)], ql, false);
            for i in 0..nx {
                ql[i] += q_lin[nx * k + i];
            }
            for (j, &(si, w)) in p.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let h_ss = elim.h_ss[idx];
                let g_y = -sd.yup.wl[idx] + sd.ylo.wl[idx];
                let g_s = f[nu_all + idx]
                    + qs * it.s[idx]
                    + sd.yup.wl[idx]
                    + sd.ylo.wl[idx]
                    + sd.slo.wl[idx];
                elim.gs_ratio[idx] = g_s / h_ss;
                ql[si] += (g_y - elim.ys_ratio[idx] * g_s) / w;
            }
        }
    }
}

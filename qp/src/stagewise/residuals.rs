//! The residuals of the interior point: the dual residual by the adjoint recursion, the
//! multipliers of the fixed inputs read off it, and the measures of the stopping test.

// The loops index several per-stage arrays in lockstep (inputs, multipliers, gradients).
#![allow(clippy::needless_range_loop)]

use super::factor::{gemv, gemv_t};
use super::iterate::Iterate;
use super::problem::Problem;

/// The dual residual of the last evaluation.
#[derive(Debug, Clone)]
pub(super) struct Residuals {
    /// ∇f − Gᵀλ in the inputs (n_u N) and in the slacks (n_y N).
    pub(super) rd_u: Vec<f64>,
    pub(super) rd_s: Vec<f64>,
    /// The multiplier of each fixed input (−∇f + Gᵀλ there).
    pub(super) fixed_mult: Vec<f64>,
}

/// What the stopping test of an iteration reads.
#[derive(Debug, Clone, Copy)]
pub(super) struct Measures {
    /// The gap tᵀλ and the number of inequalities.
    pub(super) gap: f64,
    pub(super) count: usize,
    /// The largest primal residual (relative to 1 + |h|) and the scaled dual residual.
    pub(super) primal: f64,
    pub(super) dual: f64,
}

impl Residuals {
    /// Storage for the residuals of `p`.
    pub(super) fn new(p: &Problem) -> Self {
        Residuals {
            rd_u: vec![0.0; p.nu * p.n],
            rd_s: vec![0.0; p.ny * p.n],
            fixed_mult: vec![0.0; p.nu * p.n],
        }
    }

    /// ∇f − Gᵀλ in the inputs and slacks (the adjoint recursion), its largest entry.
    pub(super) fn dual(
        &mut self,
        p: &Problem,
        it: &Iterate,
        f: &[f64],
        q_lin: &[f64],
    ) -> (f64, f64) {
        let (nx, nu, ny, nd, n) = (p.nx, p.nu, p.ny, p.nd, p.n);
        let sd = &it.sides;
        let nu_all = nu * n;
        let (mut res, mut res_s): (f64, f64) = (0.0, 0.0);
        let mut pi = vec![0.0; nx];
        let mut grad = vec![0.0; nx];
        let mut ru = vec![0.0; nu];
        for k in (0..n).rev() {
            // π_{k+1} = ∇_{x_{k+1}} + Aᵀ π_{k+2} (x index k).
            gemv(&p.q[k], nx, &it.x[nx * k..nx * (k + 1)], &mut grad, false);
            for i in 0..nx {
                grad[i] += q_lin[nx * k + i];
            }
            for (j, &(si, w)) in p.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let (lu, ll) = (sd.yup.lambda(idx), sd.ylo.lambda(idx));
                grad[si] += (lu - ll) / w;
                let rs = f[nu_all + idx] + p.stage.slack_hessian * it.s[idx]
                    - sd.slo.lambda(idx)
                    - lu
                    - ll;
                self.rd_s[idx] = rs;
                res_s = res_s.max(rs.abs());
            }
            if k + 1 < n {
                gemv_t(&p.a, nx, &pi, &mut grad, true);
            }
            pi.copy_from_slice(&grad);
            // r_{u_k} = R u_k + f_k − λ_lo + λ_hi − Dᵀ(λ_dlo − λ_dhi) + Bᵀ π_{k+1}.
            gemv(&p.r, nu, &it.u[nu * k..nu * (k + 1)], &mut ru, false);
            gemv_t(&p.b, nx, &pi, &mut ru, true);
            for i in 0..nu {
                let vi = nu * k + i;
                ru[i] += f[vi] - sd.ulo.lambda(vi) + sd.uhi.lambda(vi);
            }
            for r in 0..nd {
                let idx = nd * k + r;
                let dl = sd.dlo.lambda(idx) - sd.dhi.lambda(idx);
                for i in 0..nu {
                    ru[i] -= p.stage.input_rows[(r, i)] * dl;
                }
            }
            for i in 0..nu {
                self.rd_u[nu * k + i] = ru[i];
                if it.fixed[nu * k + i] {
                    self.fixed_mult[nu * k + i] = -ru[i];
                } else {
                    res = res.max(ru[i].abs());
                }
            }
        }
        (res, res_s)
    }

    /// The gap, the primal residual and the dual residual at the iterate (its values
    /// current): the dual residual of the inputs against their gradients and multipliers
    /// (`f_u_scale` = ‖f_u‖∞), of the slacks against their penalty (`f_s_scale` = ‖f_s‖∞;
    /// ρ ~ 1e6 in the MPC: a separate scale).
    pub(super) fn measure(
        &mut self,
        p: &Problem,
        it: &Iterate,
        f: &[f64],
        q_lin: &[f64],
        (f_u_scale, f_s_scale): (f64, f64),
    ) -> Measures {
        let (mut gap, mut count) = (0.0, 0);
        let mut primal: f64 = 0.0;
        for side in it.sides.all() {
            let (g, c) = side.complementarity();
            gap += g;
            count += c;
            primal = primal.max(side.primal_residual());
        }
        let (res_u, res_s) = self.dual(p, it, f, q_lin);
        let sd = &it.sides;
        let l_max = [&sd.ulo, &sd.uhi, &sd.dlo, &sd.dhi]
            .iter()
            .flat_map(|s| {
                s.on.iter()
                    .zip(&s.l)
                    .filter(|(on, _)| **on)
                    .map(|(_, l)| *l)
            })
            .fold(0.0, f64::max);
        let dual = (res_u / (1.0 + f_u_scale.max(l_max))).max(res_s / (1.0 + f_s_scale));
        Measures {
            gap,
            count,
            primal,
            dual,
        }
    }
}

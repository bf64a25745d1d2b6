//! The iterate of the interior point: inputs, slacks and states (primal), the inequalities'
//! slacks t and multipliers λ (in the [`Sides`]), and what a solve loads with them: the
//! bounds, the fixed inputs and the starting point.

// The loops index several per-stage arrays in lockstep (inputs, multipliers, barrier terms);
// iterator chains over four or five of them would hide the arithmetic.
#![allow(clippy::needless_range_loop)]

use super::factor::gemv;
use super::problem::Problem;
use super::side::Sides;
use crate::bounds::{no_lower, no_upper};
use crate::{QpData, QpStatus};

// The starting point's margins. Measured on the paper's MPC QPs (N = 15, 100 closed-loop QPs):
// 17.6 iterations with these; t from the constraint values with no floor 20.4, a floor of 1
// 19.7; inputs at half their box 20.8, slack margins of 0.01 and 1 20.9 and 21.7.
/// Each slack's margin above what its rows need.
const START_MARGIN: f64 = 0.1;
/// The share of a slack's dual residual given to each of its rows' multipliers.
const START_SHARE: f64 = 0.01;
/// The floor of the slacks t.
const START_FLOOR: f64 = 0.1;
/// The multipliers' margin, relative.
const START_EPS_REL: f64 = 1e-2;

/// The primal–dual point of the current solve.
#[derive(Debug, Clone)]
pub(super) struct Iterate {
    /// Inputs u_0 … u_{N−1} (n_u N), slacks (n_y N) and states x_1 … x_N (n_x N).
    pub(super) u: Vec<f64>,
    pub(super) s: Vec<f64>,
    pub(super) x: Vec<f64>,
    /// The inputs this solve holds at their value (`lb = ub`).
    pub(super) fixed: Vec<bool>,
    /// Bounds, slacks t and multipliers λ of the inequalities.
    pub(super) sides: Sides,
}

impl Iterate {
    /// Storage for the iterates of `p`.
    pub(super) fn new(p: &Problem) -> Self {
        let (nx, nu, ny, nd, n) = (p.nx, p.nu, p.ny, p.nd, p.n);
        Iterate {
            u: vec![0.0; nu * n],
            s: vec![0.0; ny * n],
            x: vec![0.0; nx * n],
            fixed: vec![false; nu * n],
            sides: Sides::new(nu * n, ny * n, nd * n),
        }
    }

    /// x_1 … x_N from the inputs (x_{k+1} = A x_k + B u_k + c_k).
    pub(super) fn simulate(&mut self, p: &Problem, x0: &[f64], forcing: &[f64]) {
        let (nx, nu) = (p.nx, p.nu);
        let mut prev = x0.to_vec();
        for k in 0..p.n {
            let next = &mut self.x[nx * k..nx * (k + 1)];
            gemv(&p.a, nx, &prev, next, false);
            gemv(&p.b, nx, &self.u[nu * k..nu * (k + 1)], next, true);
            for (v, c) in next.iter_mut().zip(&forcing[nx * k..nx * (k + 1)]) {
                *v += c;
            }
            prev.copy_from_slice(next);
        }
    }

    /// The values v of every inequality at the current iterate.
    pub(super) fn values(&mut self, p: &Problem) {
        let (nx, nu, ny, nd) = (p.nx, p.nu, p.ny, p.nd);
        let sd = &mut self.sides;
        sd.ulo.v.copy_from_slice(&self.u);
        sd.uhi.v.copy_from_slice(&self.u);
        sd.slo.v.copy_from_slice(&self.s);
        for k in 0..p.n {
            for (j, &(si, w)) in p.stage.outputs.iter().enumerate() {
                let y = self.x[nx * k + si] / w;
                let s = self.s[ny * k + j];
                sd.yup.v[ny * k + j] = y - s;
                sd.ylo.v[ny * k + j] = y + s;
            }
            for r in 0..nd {
                let mut v = 0.0;
                for i in 0..nu {
                    v += p.stage.input_rows[(r, i)] * self.u[nu * k + i];
                }
                sd.dlo.v[nd * k + r] = v;
                sd.dhi.v[nd * k + r] = v;
            }
        }
    }

    /// Sets the bounds, the fixed inputs and the starting inputs; `Some(status)` when the
    /// data are infeasible on their face.
    pub(super) fn start(&mut self, p: &Problem, data: &QpData) -> Option<QpStatus> {
        let (nu, ny, nd, n) = (p.nu, p.ny, p.nd, p.n);
        let nu_all = nu * n;
        let sd = &mut self.sides;
        for i in 0..nu_all {
            let (lb, ub) = (data.lb[i], data.ub[i]);
            let fixed = lb == ub;
            self.fixed[i] = fixed;
            sd.ulo.on[i] = !fixed && !no_lower(lb);
            sd.uhi.on[i] = !fixed && !no_upper(ub);
            sd.ulo.h[i] = lb;
            sd.uhi.h[i] = ub;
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
            sd.slo.on[j] = !no_lower(lb);
            sd.slo.h[j] = lb;
            sd.yup.on[j] = !no_upper(data.bu[2 * j]);
            sd.yup.h[j] = data.bu[2 * j];
            sd.ylo.on[j] = !no_lower(data.bl[2 * j + 1]);
            sd.ylo.h[j] = data.bl[2 * j + 1];
        }
        let base = 2 * ny * n;
        for k in 0..n {
            for r in 0..nd {
                let idx = nd * k + r;
                let (bl, bu) = (data.bl[base + idx], data.bu[base + idx]);
                let free =
                    (0..nu).any(|i| p.stage.input_rows[(r, i)] != 0.0 && !self.fixed[nu * k + i]);
                sd.dlo.h[idx] = bl;
                sd.dhi.h[idx] = bu;
                sd.dlo.on[idx] = free && !no_lower(bl);
                sd.dhi.on[idx] = free && !no_upper(bu);
                if !free {
                    let v: f64 = (0..nu)
                        .map(|i| p.stage.input_rows[(r, i)] * self.u[nu * k + i])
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

    /// The slacks of the starting point (after [`Self::simulate`]): each slack just above what
    /// its rows need, the constraint values at that point, the multipliers zero. The caller
    /// then takes the dual residual there and [`Self::start_multipliers`] from it.
    pub(super) fn start_slacks(&mut self, p: &Problem) {
        let (nx, ny) = (p.nx, p.ny);
        let margin = START_MARGIN;
        for k in 0..p.n {
            for (j, &(si, w)) in p.stage.outputs.iter().enumerate() {
                let idx = ny * k + j;
                let y = self.x[nx * k + si] / w;
                let sd = &self.sides;
                let mut need: f64 = 0.0;
                if sd.yup.on[idx] {
                    need = need.max(y - sd.yup.h[idx]);
                }
                if sd.ylo.on[idx] {
                    need = need.max(sd.ylo.h[idx] - y);
                }
                let lb = if sd.slo.on[idx] { sd.slo.h[idx] } else { 0.0 };
                self.s[idx] = lb.max(need) + margin;
            }
        }
        self.values(p);
        for side in self.sides.all_mut() {
            for i in 0..side.on.len() {
                side.l[i] = 0.0;
            }
        }
    }

    /// The multipliers of the starting point, balancing the gradient at the point
    /// [`Self::start_slacks`] left (so the dual residual starts near zero whatever the scale
    /// of the penalties), from its dual residual (`rd_u`, `rd_s`); the slacks t the constraint
    /// values with a floor.
    pub(super) fn start_multipliers(&mut self, p: &Problem, rd_u: &[f64], rd_s: &[f64]) {
        let (nu, ny) = (p.nu, p.ny);
        let (eps_rel, share, floor) = (START_EPS_REL, START_SHARE, START_FLOOR);
        let sd = &mut self.sides;
        let scale = 1.0 + rd_u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..(nu * p.n) {
            let r = rd_u[i];
            let eps = eps_rel * (r.abs() + 1e-3 * scale);
            sd.ulo.l[i] = r.max(0.0) + eps;
            sd.uhi.l[i] = (-r).max(0.0) + eps;
        }
        for idx in 0..(ny * p.n) {
            let r = rd_s[idx].max(1e-3 * scale);
            let (up, lo) = (sd.yup.on[idx], sd.ylo.on[idx]);
            let rows = share * r;
            sd.yup.l[idx] = rows;
            sd.ylo.l[idx] = rows;
            let used = rows * (up as u8 + lo as u8) as f64;
            sd.slo.l[idx] = (r - used).max(eps_rel * r);
        }
        for side in [&mut sd.dlo, &mut sd.dhi] {
            for i in 0..side.on.len() {
                side.l[i] = eps_rel * scale;
            }
        }
        for side in sd.all_mut() {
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

    /// ½ Σ x Q x + q x + ½ Σ u R u + fᵀz + ½ q_s Σ s².
    pub(super) fn objective(&self, p: &Problem, f: &[f64], q_lin: &[f64]) -> f64 {
        let (nx, nu, n) = (p.nx, p.nu, p.n);
        let mut obj = 0.0;
        let mut tmp = vec![0.0; nx];
        let mut tu = vec![0.0; nu];
        for k in 0..n {
            let xk = &self.x[nx * k..nx * (k + 1)];
            gemv(&p.q[k], nx, xk, &mut tmp, false);
            for i in 0..nx {
                obj += xk[i] * (0.5 * tmp[i] + q_lin[nx * k + i]);
            }
            let uk = &self.u[nu * k..nu * (k + 1)];
            gemv(&p.r, nu, uk, &mut tu, false);
            for i in 0..nu {
                obj += uk[i] * (0.5 * tu[i] + f[nu * k + i]);
            }
        }
        let nu_all = nu * n;
        for (j, s) in self.s.iter().enumerate() {
            obj += s * (0.5 * p.stage.slack_hessian * s + f[nu_all + j]);
        }
        obj
    }

    /// A step of length α along the direction (Δu, Δs, Δx) and the sides' Δt, Δλ.
    pub(super) fn step(&mut self, alpha: f64, du: &[f64], ds: &[f64], dx: &[f64]) {
        for i in 0..self.u.len() {
            self.u[i] += alpha * du[i];
        }
        for i in 0..self.s.len() {
            self.s[i] += alpha * ds[i];
        }
        for i in 0..self.x.len() {
            self.x[i] += alpha * dx[i];
        }
        for side in self.sides.all_mut() {
            side.step(alpha);
        }
    }

    /// Puts every input whose bound is active at the interior point (its multiplier above its
    /// slack t) and within 1e-8 of its box's width of it exactly on that bound, and
    /// re-simulates the states. An interior point ends a distance of about μ/λ inside its
    /// active bounds: 1e-11 N of a thruster that the active set holds at exactly 0, which a
    /// quantizer would fire for picoseconds. Slacks are left as they are: moving one would
    /// break its soft row by as much.
    pub(super) fn snap_to_bounds(&mut self, p: &Problem, x0: &[f64], forcing: &[f64]) {
        let (lo, hi) = (&self.sides.ulo, &self.sides.uhi);
        for i in 0..self.u.len() {
            if self.fixed[i] {
                continue;
            }
            let width = if lo.on[i] && hi.on[i] {
                hi.h[i] - lo.h[i]
            } else {
                1.0
            };
            let near = 1e-8 * width;
            if lo.on[i] && lo.l[i] > lo.t[i] && self.u[i] - lo.h[i] <= near {
                self.u[i] = lo.h[i];
            } else if hi.on[i] && hi.l[i] > hi.t[i] && hi.h[i] - self.u[i] <= near {
                self.u[i] = hi.h[i];
            }
        }
        self.simulate(p, x0, forcing);
    }
}

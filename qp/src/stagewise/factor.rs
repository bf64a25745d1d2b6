//! The Riccati factorisation of the stage-wise Newton system and its solves.
//!
//! The Newton step of the interior point ([`super::ipm`]) is the equality-constrained QP
//!
//! ```text
//! min Σ_{k=1}^{N} ½ Δx_kᵀ Q̃_k Δx_k + q̃_kᵀ Δx_k + Σ_{k=0}^{N−1} ½ Δu_kᵀ R̃_k Δu_k + r̃_kᵀ Δu_k
//! s.t. Δx_{k+1} = A Δx_k + B Δu_k,   Δx_0 = 0
//! ```
//!
//! (the barrier terms are in Q̃_k and R̃_k, the slacks already eliminated). Its value function
//! `½ Δxᵀ P_k Δx + p_kᵀ Δx` follows the backward recursion
//!
//! ```text
//! R_uu = R̃_k + Bᵀ P_{k+1} B = L Lᵀ,   S = Bᵀ P_{k+1} A,   K_k = −R_uu⁻¹ S
//! P_k  = Q̃_k + Aᵀ P_{k+1} A − Sᵀ R_uu⁻¹ S,   P_N = Q̃_N
//! ```
//!
//! ([`Riccati::factor`], once per iteration: O(N (n_x³ + n_x² n_u))), and each right-hand side
//! costs one backward pass `κ_k = −R_uu⁻¹ (r̃_k + Bᵀ p_{k+1})`, `p_k = q̃_k + Aᵀ p_{k+1} + Sᵀ κ_k`
//! and one forward pass `Δu_k = K_k Δx_k + κ_k` ([`Riccati::solve`]: O(N n_x²)).
//!
//! # Kernels
//!
//! Per stage the recursion forms P B, Bᵀ (P B), P A, Aᵀ (P A), T = Sᵀ = Aᵀ (P B) and Z Zᵀ
//! (below): 93 % of the flops at n_x = 21, n_u = 8, all on faer's matrix multiplication, which
//! is 3× faster than nalgebra's at these sizes (`cargo bench --bench qp -- riccati_kernels`).
//! A product over the nonzeros of A (the paper's A_d has 91 of 441) was measured too and lost
//! to faer's dense one (9.4 against 8.9 ms for a solve at N = 60), so A is taken dense. The
//! triangular solves run on the transposed gains, `Z = T L⁻ᵀ` and `Kᵀ = −Z L⁻¹`, as
//! column operations of length n_x, and `Sᵀ R_uu⁻¹ S = Z Zᵀ`; the n_u × n_u Cholesky
//! factorisation and the matrix-vector passes are written out on column-major slices (8 × 8 and
//! length-21 loops: a library call costs more than their arithmetic).
//!
//! A fixed input (`lb = ub`) has its row and column of R_uu replaced by the identity and its
//! row of S and of the right-hand side zeroed, so its step is exactly 0: the recursion then
//! equals the one of the stage with that input removed.

// The loops index several per-stage arrays in lockstep (inputs, multipliers, barrier terms);
// iterator chains over four or five of them would hide the arithmetic.
#![allow(clippy::needless_range_loop)]

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use crate::QpError;

/// y (+)= M x for a column-major M with `rows` rows.
#[inline]
pub(crate) fn gemv(m: &[f64], rows: usize, x: &[f64], y: &mut [f64], accumulate: bool) {
    if !accumulate {
        y.iter_mut().for_each(|v| *v = 0.0);
    }
    for (j, &xj) in x.iter().enumerate() {
        if xj != 0.0 {
            for (yi, mi) in y.iter_mut().zip(&m[j * rows..(j + 1) * rows]) {
                *yi += mi * xj;
            }
        }
    }
}

/// y (+)= Mᵀ x for a column-major M with `rows` rows.
#[inline]
pub(crate) fn gemv_t(m: &[f64], rows: usize, x: &[f64], y: &mut [f64], accumulate: bool) {
    for (j, yj) in y.iter_mut().enumerate() {
        let d = dot(&m[j * rows..(j + 1) * rows], x);
        if accumulate {
            *yj += d;
        } else {
            *yj = d;
        }
    }
}

/// xᵀy with four partial sums, so that the loop vectorises (a single running sum is bound by
/// the latency of one addition per entry).
#[inline]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    let mut tail = 0.0;
    for (a, b) in xr.iter().zip(yr) {
        tail += a * b;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// The factorisation of one Newton system and the workspace of its recursion.
#[derive(Debug, Clone)]
pub(super) struct Riccati {
    nx: usize,
    nu: usize,
    n: usize,
    /// A (n_x × n_x) and B (n_x × n_u), column-major.
    a: Vec<f64>,
    b: Vec<f64>,
    /// Per stage k = 0 … N−1, column-major: the Cholesky factor L of R_uu (lower triangle;
    /// n_u² each), T = Sᵀ and Kᵀ (n_x × n_u each).
    chol: Vec<f64>,
    t: Vec<f64>,
    kt: Vec<f64>,
    /// Workspace.
    p: Vec<f64>,
    p_next: Vec<f64>,
    pa: Vec<f64>,
    pb: Vec<f64>,
    z: Vec<f64>,
    kappa: Vec<f64>,
    pv: Vec<f64>,
    pv_next: Vec<f64>,
    g: Vec<f64>,
    xk: Vec<f64>,
}

fn mat(m: &[f64], r: usize, c: usize) -> MatRef<'_, f64> {
    MatRef::from_column_major_slice(m, r, c)
}

fn mat_mut(m: &mut [f64], r: usize, c: usize) -> MatMut<'_, f64> {
    MatMut::from_column_major_slice_mut(m, r, c)
}

impl Riccati {
    pub(super) fn new(a: Vec<f64>, b: Vec<f64>, nx: usize, nu: usize, n: usize) -> Self {
        Riccati {
            nx,
            nu,
            n,
            a,
            b,
            chol: vec![0.0; nu * nu * n],
            t: vec![0.0; nu * nx * n],
            kt: vec![0.0; nu * nx * n],
            p: vec![0.0; nx * nx],
            p_next: vec![0.0; nx * nx],
            pa: vec![0.0; nx * nx],
            pb: vec![0.0; nx * nu],
            z: vec![0.0; nx * nu],
            kappa: vec![0.0; nu * n],
            pv: vec![0.0; nx],
            pv_next: vec![0.0; nx],
            g: vec![0.0; nu],
            xk: vec![0.0; nx],
        }
    }

    /// Factorises the Newton system with `Q̃_k = q[k−1] + diag(q_diag[n_x (k−1) ..])` for
    /// x_1 … x_N (column-major n_x² each) and `R̃_k = r[n_u² k ..]` for u_0 … u_{N−1}, inputs
    /// with `fixed[n_u k + i]` held.
    pub(super) fn factor(
        &mut self,
        q: &[Vec<f64>],
        q_diag: &[f64],
        r: &[f64],
        fixed: &[bool],
    ) -> Result<(), QpError> {
        let (nx, nu, n) = (self.nx, self.nu, self.n);
        let (nuu, nux) = (nu * nu, nu * nx);
        // P_N = Q̃_N.
        self.p.copy_from_slice(&q[n - 1]);
        for i in 0..nx {
            self.p[i * nx + i] += q_diag[nx * (n - 1) + i];
        }
        for k in (0..n).rev() {
            // P B and R_uu = R̃ + Bᵀ (P B).
            matmul(
                mat_mut(&mut self.pb, nx, nu),
                Accum::Replace,
                mat(&self.p, nx, nx),
                mat(&self.b, nx, nu),
                1.0,
                Par::Seq,
            );
            let chol = &mut self.chol[nuu * k..nuu * (k + 1)];
            chol.copy_from_slice(&r[nuu * k..nuu * (k + 1)]);
            matmul(
                mat_mut(chol, nu, nu),
                Accum::Add,
                mat(&self.b, nx, nu).transpose(),
                mat(&self.pb, nx, nu),
                1.0,
                Par::Seq,
            );
            for i in 0..nu {
                if fixed[nu * k + i] {
                    for j in 0..nu {
                        chol[j * nu + i] = 0.0;
                        chol[i * nu + j] = 0.0;
                    }
                    chol[i * nu + i] = 1.0;
                }
            }
            cholesky_lower(chol, nu, k)?;
            if k == 0 {
                // Δx_0 = 0: stage 0 needs neither S, K nor P_0.
                break;
            }
            // T = Sᵀ = Aᵀ (P B), the columns of fixed inputs zeroed.
            let t = &mut self.t[nux * k..nux * (k + 1)];
            matmul(
                mat_mut(t, nx, nu),
                Accum::Replace,
                mat(&self.a, nx, nx).transpose(),
                mat(&self.pb, nx, nu),
                1.0,
                Par::Seq,
            );
            for i in 0..nu {
                if fixed[nu * k + i] {
                    t[i * nx..(i + 1) * nx].iter_mut().for_each(|v| *v = 0.0);
                }
            }
            // Z = T L⁻ᵀ and Kᵀ = −Z L⁻¹.
            let kt = &mut self.kt[nux * k..nux * (k + 1)];
            gains(chol, t, nx, nu, &mut self.z, kt);
            // P_k = Q̃_k + Aᵀ (P A) − Z Zᵀ.
            matmul(
                mat_mut(&mut self.pa, nx, nx),
                Accum::Replace,
                mat(&self.p, nx, nx),
                mat(&self.a, nx, nx),
                1.0,
                Par::Seq,
            );
            self.p_next.copy_from_slice(&q[k - 1]);
            for i in 0..nx {
                self.p_next[i * nx + i] += q_diag[nx * (k - 1) + i];
            }
            matmul(
                mat_mut(&mut self.p_next, nx, nx),
                Accum::Add,
                mat(&self.a, nx, nx).transpose(),
                mat(&self.pa, nx, nx),
                1.0,
                Par::Seq,
            );
            matmul(
                mat_mut(&mut self.p_next, nx, nx),
                Accum::Add,
                mat(&self.z, nx, nu),
                mat(&self.z, nx, nu).transpose(),
                -1.0,
                Par::Seq,
            );
            std::mem::swap(&mut self.p, &mut self.p_next);
        }
        Ok(())
    }

    /// Solves the factorised system for the linear terms `r_lin` (n_u N, of u_0 … u_{N−1}) and
    /// `q_lin` (n_x N, of x_1 … x_N): writes Δu (n_u N) and Δx_1 … Δx_N (n_x N).
    pub(super) fn solve(
        &mut self,
        r_lin: &[f64],
        q_lin: &[f64],
        fixed: &[bool],
        du: &mut [f64],
        dx: &mut [f64],
    ) {
        let (nx, nu, n) = (self.nx, self.nu, self.n);
        let (nuu, nux) = (nu * nu, nu * nx);
        self.pv.copy_from_slice(&q_lin[nx * (n - 1)..nx * n]);
        for k in (0..n).rev() {
            // g = r̃_k + Bᵀ p_{k+1}; κ_k = −L⁻ᵀ L⁻¹ g.
            gemv_t(&self.b, nx, &self.pv, &mut self.g, false);
            for i in 0..nu {
                self.g[i] = if fixed[nu * k + i] {
                    0.0
                } else {
                    self.g[i] + r_lin[nu * k + i]
                };
            }
            let chol = &self.chol[nuu * k..nuu * (k + 1)];
            cholesky_solve(chol, nu, &mut self.g);
            let kappa = &mut self.kappa[nu * k..nu * (k + 1)];
            for (kv, gv) in kappa.iter_mut().zip(&self.g) {
                *kv = -gv;
            }
            if k > 0 {
                // p_k = q̃_k + Aᵀ p_{k+1} + T κ_k.
                gemv_t(&self.a, nx, &self.pv, &mut self.pv_next, false);
                gemv(
                    &self.t[nux * k..nux * (k + 1)],
                    nx,
                    kappa,
                    &mut self.pv_next,
                    true,
                );
                for (pv, ql) in self.pv_next.iter_mut().zip(&q_lin[nx * (k - 1)..nx * k]) {
                    *pv += ql;
                }
                std::mem::swap(&mut self.pv, &mut self.pv_next);
            }
        }
        // Forward: Δx_0 = 0.
        self.xk.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..n {
            let duk = &mut du[nu * k..nu * (k + 1)];
            duk.copy_from_slice(&self.kappa[nu * k..nu * (k + 1)]);
            if k > 0 {
                gemv_t(&self.kt[nux * k..nux * (k + 1)], nx, &self.xk, duk, true);
            }
            let next = &mut dx[nx * k..nx * (k + 1)];
            gemv(&self.a, nx, &self.xk, next, false);
            gemv(&self.b, nx, duk, next, true);
            self.xk.copy_from_slice(next);
        }
    }
}

/// Z = T L⁻ᵀ (Z Lᵀ = T, column by column) and Kᵀ = −Z L⁻¹ (Kᵀ L = −Z) for the lower Cholesky
/// factor L in `chol` (n_u × n_u) and T (n_x × n_u), all column-major.
fn gains(chol: &[f64], t: &[f64], nx: usize, nu: usize, z: &mut [f64], kt: &mut [f64]) {
    z.copy_from_slice(t);
    for j in 0..nu {
        for p in 0..j {
            let l = chol[p * nu + j];
            if l != 0.0 {
                let (done, rest) = z.split_at_mut(j * nx);
                axpy(-l, &done[p * nx..(p + 1) * nx], &mut rest[..nx]);
            }
        }
        let d = 1.0 / chol[j * nu + j];
        z[j * nx..(j + 1) * nx].iter_mut().for_each(|v| *v *= d);
    }
    kt.iter_mut().zip(z.iter()).for_each(|(o, v)| *o = -v);
    for j in (0..nu).rev() {
        for p in (j + 1)..nu {
            let l = chol[j * nu + p];
            if l != 0.0 {
                let (head, tail) = kt.split_at_mut(p * nx);
                axpy(-l, &tail[..nx], &mut head[j * nx..(j + 1) * nx]);
            }
        }
        let d = 1.0 / chol[j * nu + j];
        kt[j * nx..(j + 1) * nx].iter_mut().for_each(|v| *v *= d);
    }
}

/// y += a x.
#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// In-place Cholesky factorisation `M = L Lᵀ` of a small symmetric positive definite
/// column-major n × n matrix (lower triangle; the upper one is left as is). `stage` names the
/// stage in the error.
fn cholesky_lower(m: &mut [f64], n: usize, stage: usize) -> Result<(), QpError> {
    for j in 0..n {
        let mut d = m[j * n + j];
        for p in 0..j {
            d -= m[p * n + j] * m[p * n + j];
        }
        if d.is_nan() || d <= 0.0 {
            return Err(QpError::NotPositiveDefinite {
                pivot: n * stage + j,
                value: d,
            });
        }
        let l = d.sqrt();
        m[j * n + j] = l;
        for i in (j + 1)..n {
            let mut v = m[j * n + i];
            for p in 0..j {
                v -= m[p * n + i] * m[p * n + j];
            }
            m[j * n + i] = v / l;
        }
    }
    Ok(())
}

/// g ← (L Lᵀ)⁻¹ g for column-major L (n × n, lower).
fn cholesky_solve(l: &[f64], n: usize, g: &mut [f64]) {
    for i in 0..n {
        let mut v = g[i];
        for p in 0..i {
            v -= l[p * n + i] * g[p];
        }
        g[i] = v / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = g[i];
        for p in (i + 1)..n {
            v -= l[i * n + p] * g[p];
        }
        g[i] = v / l[i * n + i];
    }
}

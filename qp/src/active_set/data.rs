//! What each solve loads: the normalised bounds and tolerances, and the constraint values of
//! the unconstrained minimiser (the only product with f).

use super::setup::Setup;
use crate::bounds::{no_lower, no_upper};
use crate::kernels::{dot, dot4, Arith};
use crate::QpData;

/// The data of the current solve, in the normalised units of the rows.
#[derive(Debug, Clone)]
pub(super) struct SolveData {
    /// Normalised constraint values of the unconstrained minimiser.
    pub(super) c0: Vec<f64>,
    /// σ ⊙ f (bound rows), scratch of [`Self::load_linear_term`].
    pub(super) sf: Vec<f64>,
    /// Normalised constraint values at the current multipliers.
    pub(super) c: Vec<f64>,
    /// Those of the rows outside W, in the order of the outside set (the iterations' values).
    pub(super) c_out: Vec<f64>,
    /// Normalised bounds (±∞ for none).
    pub(super) lo: Vec<f64>,
    pub(super) hi: Vec<f64>,
    /// Normalised primal tolerance per row.
    pub(super) tol: Vec<f64>,
    pub(super) is_eq: Vec<bool>,
    /// The bounds as given (original units), for the final refinement.
    pub(super) lo_raw: Vec<f64>,
    pub(super) hi_raw: Vec<f64>,
}

impl SolveData {
    /// Storage for `n` variables and `nc` constraints.
    pub(super) fn new(n: usize, nc: usize) -> Self {
        SolveData {
            c0: vec![0.0; nc],
            sf: vec![0.0; n],
            c: vec![0.0; nc],
            c_out: vec![0.0; nc],
            lo: vec![0.0; nc],
            hi: vec![0.0; nc],
            tol: vec![0.0; nc],
            is_eq: vec![false; nc],
            lo_raw: vec![0.0; nc],
            hi_raw: vec![0.0; nc],
        }
    }

    /// The normalised bound of row `j` on the side `upper`.
    #[inline(always)]
    pub(super) fn bound(&self, j: usize, upper: bool) -> f64 {
        if upper {
            self.hi[j]
        } else {
            self.lo[j]
        }
    }

    /// The bound of row `j` on the side `upper`, in original units.
    #[inline(always)]
    pub(super) fn raw_bound(&self, j: usize, upper: bool) -> f64 {
        if upper {
            self.hi_raw[j]
        } else {
            self.lo_raw[j]
        }
    }

    /// Normalised bounds and tolerances; returns false if an all-zero row is violated.
    pub(super) fn load_bounds(&mut self, setup: &Setup, data: &QpData, primal_tol: f64) -> bool {
        let (lb, ub, bl, bu) = (&data.lb, &data.ub, &data.bl, &data.bu);
        let n = setup.n;
        let tol = primal_tol;
        let parts = [
            (0..n, lb.as_slice(), ub.as_slice()),
            (n..setup.nc, bl.as_slice(), bu.as_slice()),
        ];
        for (range, l_in, u_in) in parts {
            let lo = &mut self.lo[range.clone()];
            let hi = &mut self.hi[range.clone()];
            let tl = &mut self.tol[range.clone()];
            let eq = &mut self.is_eq[range.clone()];
            self.lo_raw[range.clone()].copy_from_slice(l_in);
            self.hi_raw[range.clone()].copy_from_slice(u_in);
            let is = &setup.inv_sigma[range];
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
        for &j in &setup.zero_rows {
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
    pub(super) fn load_linear_term<K: Arith>(&mut self, setup: &Setup, f: &[f64]) {
        let n = setup.n;
        let nc = setup.nc;
        for ((g, &fi), &si) in self.sf.iter_mut().zip(f).zip(&setup.sigma[..n]) {
            *g = fi * si;
        }
        let sf = &self.sf[..];
        let gram = &setup.gram[..];
        let row = |j: usize| &gram[j * nc..j * nc + n];
        let mut group = [0usize; 4];
        let mut g = 0;
        for j in 0..nc {
            if setup.gram_segs.sparse[j] {
                let mut t = 0.0;
                for &(a, b) in setup.gram_segs.of_row(j) {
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

    /// ½ (σ ⊙ f)ᵀ ĉ₀[..n] = −½ fᵀH⁻¹f: the QP's objective minus the least-distance one.
    #[inline(always)]
    pub(super) fn objective_offset<K: Arith>(&self, n: usize) -> f64 {
        0.5 * dot::<K>(&self.sf[..n], &self.c0[..n])
    }
}

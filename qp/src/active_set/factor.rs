//! The working set W and the LDLᵀ factors of its Gram block Ĝ_WW, updated by one row when a
//! constraint enters and by the rank-one downdate of Gill, Golub, Murray & Saunders (1974)
//! when one leaves; never refactorised during a solve.

use super::setup::Setup;
use crate::kernels::{backward_unit_lower_t, forward_unit_lower, Arith};

/// The working set, its multipliers and the LDLᵀ factors of Ĝ_WW. Lives across solves (the
/// warm start).
#[derive(Debug, Clone)]
pub(super) struct Factors {
    /// Constraint `j` is in W.
    pub(super) active: Vec<bool>,
    /// +∞ for rows in W and all-zero rows, 0 otherwise (masks the violation search).
    pub(super) skip: Vec<f64>,
    /// The active side of each constraint (meaningful for rows in W).
    pub(super) upper: Vec<bool>,
    /// Constraint indices in W, in factorisation order.
    pub(super) ws: Vec<usize>,
    /// Multipliers of W, and those of the equality-constrained subproblem on W.
    pub(super) lam: Vec<f64>,
    pub(super) lam_star: Vec<f64>,
    /// Unit lower-triangular factor, stride `ld`, row i holds L[i, 0..i].
    pub(super) l: Vec<f64>,
    pub(super) ld: usize,
    pub(super) d: Vec<f64>,
    /// Forward-substitution cache of the subproblem right-hand side, valid for rows < fwd_valid.
    pub(super) y: Vec<f64>,
    pub(super) fwd_valid: usize,
    /// Position of a linearly dependent row in W (always the last one).
    pub(super) sing: Option<usize>,
    /// Scratch for the LDLᵀ downdate.
    w: Vec<f64>,
    /// Marks of constraint indices while a given working set is checked (all false between).
    pub(super) seen: Vec<bool>,
}

impl Factors {
    /// An empty working set for the constraints of `setup` (at most n + 1 rows in W).
    pub(super) fn new(setup: &Setup) -> Self {
        let (n, nc) = (setup.n, setup.nc);
        let ld = n + 1;
        Factors {
            active: vec![false; nc],
            skip: setup
                .zero_row
                .iter()
                .map(|&z| if z { f64::INFINITY } else { 0.0 })
                .collect(),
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
            seen: vec![false; nc],
        }
    }

    /// Appends constraint `j` to W with multiplier `lam0` and extends the LDLᵀ factors. A row
    /// whose pivot falls below `sing_tol` (or beyond n rows) is marked dependent.
    #[inline(always)]
    pub(super) fn add<K: Arith>(
        &mut self,
        setup: &Setup,
        sing_tol: f64,
        j: usize,
        upper: bool,
        lam0: f64,
    ) {
        let k = self.ws.len();
        let ld = self.ld;
        let grow = setup.gram_row(j);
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
        if dk.is_nan() || dk < sing_tol || k >= setup.n {
            self.d[k] = 0.0;
            self.sing = Some(k);
        } else {
            self.d[k] = dk;
            self.sing = None;
        }
    }

    /// Drops the last row of W without touching the other factors.
    pub(super) fn pop_last(&mut self) {
        if let Some(j) = self.ws.pop() {
            self.active[j] = false;
            self.skip[j] = 0.0;
            let k = self.ws.len();
            self.fwd_valid = self.fwd_valid.min(k);
            self.sing = None;
        }
    }

    /// Empties W.
    pub(super) fn clear(&mut self) {
        for &j in &self.ws {
            self.active[j] = false;
            self.skip[j] = 0.0;
        }
        self.ws.clear();
        self.sing = None;
        self.fwd_valid = 0;
    }

    /// Removes position `r` of W (downdating the factors).
    #[inline(always)]
    pub(super) fn remove<K: Arith>(&mut self, setup: &Setup, sing_tol: f64, r: usize) {
        if let Some(s) = self.sing {
            // Take the dependent last row out, downdate, and put it back: its row of L is
            // recomputed against the smaller working set.
            debug_assert!(r < s);
            let js = self.ws[s];
            let (lam_s, up_s) = (self.lam[s], self.upper[js]);
            self.pop_last();
            self.remove_regular(r);
            self.add::<K>(setup, sing_tol, js, up_s, lam_s);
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

    /// lam_star[..k] ← L⁻ᵀ lam_star[..k].
    #[inline(always)]
    pub(super) fn back_substitute<K: Arith>(&mut self, k: usize) {
        backward_unit_lower_t::<K>(&self.l, self.ld, k, &mut self.lam_star);
    }

    /// Solves L D Lᵀ v = v in place for the first `k` entries (the factors at hand).
    #[inline(always)]
    pub(super) fn solve_in_place<K: Arith>(&self, k: usize, v: &mut [f64]) {
        forward_unit_lower::<K>(&self.l, self.ld, 0, k, v);
        for (vi, di) in v[..k].iter_mut().zip(&self.d[..k]) {
            *vi /= di;
        }
        backward_unit_lower_t::<K>(&self.l, self.ld, k, v);
    }
}

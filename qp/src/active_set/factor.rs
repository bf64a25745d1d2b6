//! The working set W and the LDLᵀ factors of its Gram block Ĝ_WW, updated by one row when a
//! constraint enters and by the rank-one downdate of Gill, Golub, Murray & Saunders (1974)
//! when one leaves; never refactorised during a solve. Beside them, the rows of Ĝ_{W·} restricted
//! to the columns outside W, the only values an iteration needs (see [`Factors::gw`]).

use super::setup::Setup;
use crate::kernels::{backward_unit_lower_t, forward_unit_lower, Arith};

/// The working set, its multipliers and the LDLᵀ factors of Ĝ_WW. Lives across solves (the
/// warm start).
#[derive(Debug, Clone)]
pub(super) struct Factors {
    /// Constraint `j` is in W.
    pub(super) active: Vec<bool>,
    /// The constraints outside W that may enter it (all but W and the all-zero rows), in no
    /// particular order, and the position of each in it.
    pub(super) out: Vec<usize>,
    out_pos: Vec<usize>,
    /// Ĝ[w, out[q]] for each row w of W at `gw[slot·nc + q]`: the rows of Ĝ_{W·} on the columns
    /// outside W, kept compact so that the constraint values of an iteration read |W|·|out|
    /// entries instead of |W|·(n + m). A constraint entering W takes its column out (the
    /// last column moves into its place) and brings its row; one leaving W appends its column.
    pub(super) gw: Vec<f64>,
    /// The slot in `gw` of each position of W, and the free slots.
    pub(super) slot: Vec<usize>,
    free: Vec<usize>,
    nc: usize,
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
            out: (0..nc).filter(|&j| !setup.zero_row[j]).collect(),
            out_pos: outside_positions(setup),
            gw: vec![0.0; ld * nc],
            slot: Vec::with_capacity(ld),
            free: (0..ld).rev().collect(),
            nc,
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
        self.enter(setup, j);
        self.ws.push(j);
        self.lam[k] = lam0;
        self.active[j] = true;
        self.upper[j] = upper;
        if dk.is_nan() || dk < sing_tol || k >= setup.n {
            self.d[k] = 0.0;
            self.sing = Some(k);
        } else {
            self.d[k] = dk;
            self.sing = None;
        }
    }

    /// Constraint `j` (outside W) enters it at the next position: its column leaves the
    /// outside set and its row of Ĝ on the outside columns takes a free slot.
    #[inline(always)]
    fn enter(&mut self, setup: &Setup, j: usize) {
        let nc = self.nc;
        let p = self.out_pos[j];
        let last = self.out.len() - 1;
        if p != last {
            for &s in &self.slot {
                self.gw[s * nc + p] = self.gw[s * nc + last];
            }
            let moved = self.out[last];
            self.out[p] = moved;
            self.out_pos[moved] = p;
        }
        self.out.pop();
        let s = self.free.pop().expect("a free slot for every row of W");
        self.slot.push(s);
        let row = setup.gram_row(j);
        for (g, &o) in self.gw[s * nc..s * nc + last].iter_mut().zip(&self.out) {
            *g = row[o];
        }
    }

    /// Constraint `j`, just taken out of W (with its slot), joins the outside set: its column
    /// of Ĝ on the rows of W is appended.
    #[inline(always)]
    fn leave(&mut self, setup: &Setup, j: usize, slot: usize) {
        let nc = self.nc;
        self.free.push(slot);
        let q = self.out.len();
        self.out.push(j);
        self.out_pos[j] = q;
        for (&w, &s) in self.ws.iter().zip(&self.slot) {
            self.gw[s * nc + q] = setup.gram[w * nc + j];
        }
    }

    /// Drops the last row of W without touching the other factors.
    pub(super) fn pop_last(&mut self, setup: &Setup) {
        if let Some(j) = self.ws.pop() {
            self.active[j] = false;
            let s = self.slot.pop().expect("a slot per row of W");
            self.leave(setup, j, s);
            let k = self.ws.len();
            self.fwd_valid = self.fwd_valid.min(k);
            self.sing = None;
        }
    }

    /// Empties W.
    pub(super) fn clear(&mut self) {
        for &j in &self.ws {
            self.active[j] = false;
        }
        for &j in &self.ws {
            self.out_pos[j] = self.out.len();
            self.out.push(j);
        }
        self.free.append(&mut self.slot);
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
            self.pop_last(setup);
            self.remove_regular(setup, r);
            self.add::<K>(setup, sing_tol, js, up_s, lam_s);
        } else {
            self.remove_regular(setup, r);
        }
    }

    #[inline(always)]
    fn remove_regular(&mut self, setup: &Setup, r: usize) {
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
        let s = self.slot.remove(r);
        self.leave(setup, j, s);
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

/// The position of each constraint in the first outside set (every row but the all-zero ones).
fn outside_positions(setup: &Setup) -> Vec<usize> {
    let mut pos = vec![0; setup.nc];
    let mut q = 0;
    for (j, p) in pos.iter_mut().enumerate() {
        if !setup.zero_row[j] {
            *p = q;
            q += 1;
        }
    }
    pos
}

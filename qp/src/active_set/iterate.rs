//! The iterations of the dual method: the first working set (cold, warm or given), the
//! subproblem on W, the step to the first blocking multiplier (one ratio test for the regular
//! and the singular step), the constraint values, and the most violated constraint.

use std::time::Instant;

use super::working_set::{WorkingEntry, WorkingSet};
use super::ActiveSetSolver;
use crate::kernels::{axpy, axpy4, axpy8, forward_unit_lower, Arith};
use crate::QpStatus;

impl ActiveSetSolver {
    /// The normalised bound of row `j` on its active side.
    #[inline(always)]
    pub(super) fn bound_of(&self, j: usize) -> f64 {
        self.data.bound(j, self.work.upper[j])
    }

    /// Appends constraint `j` to W (see [`super::factor::Factors::add`]).
    #[inline(always)]
    fn add<K: Arith>(&mut self, j: usize, upper: bool, lam0: f64) {
        self.work
            .add::<K>(&self.setup, self.settings.sing_tol, j, upper, lam0);
    }

    /// Removes position `r` of W.
    #[inline(always)]
    fn remove<K: Arith>(&mut self, r: usize) {
        self.work
            .remove::<K>(&self.setup, self.settings.sing_tol, r);
    }

    /// λ* of the equality-constrained subproblem on W (nonsingular W).
    #[inline(always)]
    fn compute_csp<K: Arith>(&mut self) {
        let w = &mut self.work;
        let k = w.ws.len();
        let ld = w.ld;
        for i in w.fwd_valid..k {
            let j = w.ws[i];
            w.y[i] = self.data.c0[j] - self.data.bound(j, w.upper[j]);
        }
        forward_unit_lower::<K>(&w.l, ld, w.fwd_valid, k, &mut w.y);
        w.fwd_valid = k;
        for i in 0..k {
            w.lam_star[i] = w.y[i] / w.d[i];
        }
        w.back_substitute::<K>(k);
    }

    /// The ratio test and step shared by both kinds of iteration. The multipliers of W move
    /// from λ along a direction held in `lam_star`: towards λ* (`singular = false`, direction
    /// λ* − λ), or along the null direction p of a singular W (`singular = true`). Among the
    /// entries `0..scan` that are not equalities, an entry blocks when `lam_star` has the wrong
    /// sign for its side (beyond `dual_tol`); the first one to reach zero sets the step α. λ
    /// moves by α on the entries `0..step`, the blocking entry is set to zero and leaves W.
    /// Returns false if nothing blocks.
    #[inline(always)]
    fn step_to_blocking<K: Arith>(&mut self, scan: usize, step: usize, singular: bool) -> bool {
        let tol = self.settings.dual_tol;
        let w = &self.work;
        let mut alpha = f64::INFINITY;
        let mut rm = usize::MAX;
        for i in 0..scan {
            let j = w.ws[i];
            if self.data.is_eq[j] {
                continue;
            }
            let (li, ls) = (w.lam[i], w.lam_star[i]);
            let blocks = if w.upper[j] { ls < -tol } else { ls > tol };
            if !blocks {
                continue;
            }
            // Where λ_i + α p_i = 0.
            let a = if singular { -li / ls } else { li / (li - ls) };
            if a < alpha {
                alpha = a;
                rm = i;
            }
        }
        if rm == usize::MAX {
            return false;
        }
        let alpha = alpha.max(0.0);
        let w = &mut self.work;
        for i in 0..step {
            let p = if singular {
                w.lam_star[i]
            } else {
                w.lam_star[i] - w.lam[i]
            };
            w.lam[i] += alpha * p;
        }
        w.lam[rm] = 0.0;
        self.remove::<K>(rm);
        true
    }

    /// If λ* is not dual feasible, steps λ towards it, removes the blocking constraint and
    /// returns true.
    #[inline(always)]
    fn remove_blocking<K: Arith>(&mut self) -> bool {
        let k = self.work.ws.len();
        self.step_to_blocking::<K>(k, k, false)
    }

    /// Null direction of a singular W (in lam_star); steps along it and removes the blocking
    /// constraint. Returns false if nothing blocks (dual unbounded ⇒ primal infeasible).
    #[inline(always)]
    fn step_singular<K: Arith>(&mut self, s: usize) -> bool {
        let w = &mut self.work;
        for v in &mut w.lam_star[..s] {
            *v = 0.0;
        }
        w.lam_star[s] = 1.0;
        w.back_substitute::<K>(s + 1);
        if !w.upper[w.ws[s]] {
            for v in &mut w.lam_star[..=s] {
                *v = -*v;
            }
        }
        self.step_to_blocking::<K>(s, s + 1, true)
    }

    /// ĉ = ĉ₀ − Ĝ_{·W} λ.
    #[inline(always)]
    pub(super) fn update_values<K: Arith>(&mut self) {
        let setup = &self.setup;
        let nc = setup.nc;
        let c = &mut self.data.c;
        c.copy_from_slice(&self.data.c0);
        let gram = &setup.gram[..];
        let row = |j: usize| &gram[j * nc..(j + 1) * nc];
        // Dense rows four at a time, sparse rows segment by segment.
        let mut group = [0usize; 4];
        let mut coef = [0.0f64; 4];
        let mut g = 0;
        for (&j, &l) in self.work.ws.iter().zip(&self.work.lam) {
            if l == 0.0 {
                continue;
            }
            if setup.gram_segs.sparse[j] {
                for &(a, b) in setup.gram_segs.of_row(j) {
                    axpy::<K>(-l, &gram[j * nc + a..j * nc + b], &mut c[a..b]);
                }
                continue;
            }
            group[g] = j;
            coef[g] = -l;
            g += 1;
            if g == 4 {
                let x = [row(group[0]), row(group[1]), row(group[2]), row(group[3])];
                axpy4::<K>(coef, x, c);
                g = 0;
            }
        }
        for r in 0..g {
            axpy::<K>(coef[r], row(group[r]), c);
        }
    }

    /// The constraint values outside W, `ĉ_out = ĉ₀_out − Ĝ_{out,W} λ`, in the order of the
    /// outside set (into `c_out`): the only values the search for the most violated constraint
    /// reads. The rows of W are taken eight at a time in their order over the compact rows of
    /// [`super::factor::Factors::gw`] (each value gets the same sequence of fused steps as in
    /// [`Self::update_values`], which takes four at a time).
    #[inline(always)]
    fn update_outside<K: Arith>(&mut self) {
        let w = &self.work;
        let (nc, nout) = (self.setup.nc, w.out.len());
        let c = &mut self.data.c_out[..nout];
        for (ci, &j) in c.iter_mut().zip(&w.out) {
            *ci = self.data.c0[j];
        }
        let row = |s: usize| &w.gw[s * nc..s * nc + nout];
        let mut group = [0usize; 8];
        let mut coef = [0.0f64; 8];
        let mut g = 0;
        for (&s, &l) in w.slot.iter().zip(&w.lam) {
            if l == 0.0 {
                continue;
            }
            group[g] = s;
            coef[g] = -l;
            g += 1;
            if g == 8 {
                axpy8::<K>(coef, std::array::from_fn(|r| row(group[r])), c);
                g = 0;
            }
        }
        let mut r = 0;
        if g >= 4 {
            let x = [row(group[0]), row(group[1]), row(group[2]), row(group[3])];
            axpy4::<K>([coef[0], coef[1], coef[2], coef[3]], x, c);
            r = 4;
        }
        for r in r..g {
            axpy::<K>(coef[r], row(group[r]), c);
        }
    }

    /// The constraint values of all rows once λ = λ* is optimal: those outside W from
    /// [`Self::update_outside`], those of W on their active bounds (where λ* puts them).
    #[inline(always)]
    fn finish_values(&mut self) {
        let d = &mut self.data;
        d.c.copy_from_slice(&d.c0);
        for (&j, &v) in self.work.out.iter().zip(&d.c_out) {
            d.c[j] = v;
        }
        for &j in &self.work.ws {
            d.c[j] = d.bound(j, self.work.upper[j]);
        }
    }

    /// Most violated constraint outside W (normalised units), with its side; of equally
    /// violated ones the first in index order.
    #[inline(always)]
    fn most_violated(&self) -> Option<(usize, bool)> {
        let mut best = 0.0;
        let mut arg = usize::MAX;
        let mut up = false;
        let d = &self.data;
        let w = &self.work;
        for (&j, &c) in w.out.iter().zip(&d.c_out) {
            let (over, under) = (c - d.hi[j], d.lo[j] - c);
            let v = over.max(under);
            let v = if v > d.tol[j] { v } else { 0.0 };
            if v > best || (v == best && v > 0.0 && j < arg) {
                best = v;
                arg = j;
                up = over > under;
            }
        }
        (arg != usize::MAX).then_some((arg, up))
    }

    /// Adapts the previous optimal working set to new bounds (see module docs).
    #[inline(always)]
    pub(super) fn warm_fixup<K: Arith>(&mut self) {
        let mut i = self.work.ws.len();
        while i > 0 {
            i -= 1;
            let j = self.work.ws[i];
            if self.setup.zero_row[j] {
                self.remove::<K>(i);
                continue;
            }
            if self.data.is_eq[j] {
                continue;
            }
            let li = self.work.lam[i];
            let up = if li > 0.0 {
                true
            } else if li < 0.0 {
                false
            } else {
                self.work.upper[j]
            };
            let finite = if up {
                self.data.hi[j].is_finite()
            } else {
                self.data.lo[j].is_finite()
            };
            if finite {
                self.work.upper[j] = up;
            } else {
                self.remove::<K>(i);
            }
        }
        self.work.fwd_valid = 0;
    }

    #[inline(always)]
    pub(super) fn cold_start<K: Arith>(&mut self) {
        self.work.clear();
        // Equalities first (a dependent one is skipped; it re-enters only if violated, and
        // then proves infeasibility).
        for j in 0..self.setup.nc {
            if self.data.is_eq[j] && !self.setup.zero_row[j] && self.data.hi[j].is_finite() {
                self.add::<K>(j, true, 0.0);
                if self.work.sing.is_some() {
                    self.work.pop_last(&self.setup);
                }
            }
        }
    }

    /// The entry of a given working set as it enters W for the current bounds: (constraint,
    /// side, multiplier), or None if it is not valid any more (see [`Self::solve_from`]).
    #[inline]
    fn start_entry(&self, e: &WorkingEntry) -> Option<(usize, bool, f64)> {
        let j = e.index;
        if self.setup.zero_row[j] {
            return None;
        }
        if self.data.is_eq[j] {
            return self.data.hi[j].is_finite().then_some((j, e.upper, e.lam));
        }
        let up = if e.lam > 0.0 {
            true
        } else if e.lam < 0.0 {
            false
        } else {
            e.upper
        };
        let finite = if up {
            self.data.hi[j].is_finite()
        } else {
            self.data.lo[j].is_finite()
        };
        finite.then_some((j, up, e.lam))
    }

    /// Makes `start` the working set for the current bounds (see [`Self::solve_from`]): the
    /// longest leading part of W that agrees with the valid entries of `start` keeps its
    /// factors; the rest of `start` is added, leaving out rows dependent on those before them.
    #[inline(always)]
    pub(super) fn restore<K: Arith>(&mut self, start: &WorkingSet) {
        // Never keep a dependent last row.
        let limit = self.work.sing.unwrap_or(self.work.ws.len());
        let mut keep = 0;
        for e in &start.entries {
            let Some((j, _, _)) = self.start_entry(e) else {
                continue;
            };
            if keep < limit && self.work.ws[keep] == j {
                keep += 1;
            } else {
                break;
            }
        }
        while self.work.ws.len() > keep {
            self.work.pop_last(&self.setup);
        }
        let mut pos = 0;
        for e in &start.entries {
            let Some((j, up, lam)) = self.start_entry(e) else {
                continue;
            };
            if pos < keep {
                self.work.upper[j] = up;
                self.work.lam[pos] = lam;
                pos += 1;
                continue;
            }
            self.add::<K>(j, up, lam);
            if self.work.sing.is_some() {
                self.work.pop_last(&self.setup);
            }
        }
        self.work.fwd_valid = 0;
    }

    /// Iterates from the current working set until optimal, infeasible or a limit.
    #[inline(always)]
    pub(super) fn iterate<K: Arith>(&mut self, deadline: Option<Instant>) -> (QpStatus, usize) {
        let cutoff = self.settings.objective_cutoff;
        // The cutoff is compared with the QP's dual objective at λ*.
        let offset = if cutoff.is_some() {
            self.data.objective_offset::<K>(self.setup.n)
        } else {
            0.0
        };
        let mut iter = 0;
        loop {
            if iter >= self.settings.max_iter {
                return (QpStatus::MaxIterations, iter);
            }
            if let Some(d) = deadline {
                if Instant::now() >= d {
                    return (QpStatus::MaxTime, iter);
                }
            }
            iter += 1;
            if let Some(s) = self.work.sing {
                if !self.step_singular::<K>(s) {
                    return (QpStatus::Infeasible, iter);
                }
                continue;
            }
            self.compute_csp::<K>();
            if self.remove_blocking::<K>() {
                continue;
            }
            let k = self.work.ws.len();
            let w = &mut self.work;
            w.lam[..k].copy_from_slice(&w.lam_star[..k]);
            if let Some(cut) = cutoff {
                // At λ* the values of W are on their bounds: the dual objective is
                // ½ λ*ᵀ(ĉ₀ − b)_W plus the offset.
                let mut q = 0.0;
                for i in 0..k {
                    let j = self.work.ws[i];
                    q += self.work.lam[i] * (self.data.c0[j] - self.bound_of(j));
                }
                if 0.5 * q + offset > cut {
                    return (QpStatus::Cutoff, iter);
                }
            }
            self.update_outside::<K>();
            match self.most_violated() {
                None => {
                    self.finish_values();
                    return (QpStatus::Optimal, iter);
                }
                Some((j, up)) => self.add::<K>(j, up, 0.0),
            }
        }
    }
}

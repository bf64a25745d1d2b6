//! The inequalities of the interior point, one family per kind of bound: each entry
//! `σ (v − h) ≥ 0` with its slack t, its multiplier λ and their steps.

// The loops index several per-entry arrays in lockstep (slacks, multipliers, steps).
#![allow(clippy::needless_range_loop)]

/// One family of inequalities `σ (v − h) ≥ 0` with its slacks and multipliers.
#[derive(Debug, Clone)]
pub(super) struct Side {
    /// σ: +1 for a lower bound, −1 for an upper one.
    pub(super) sign: f64,
    /// Whether entry i is an inequality of this solve (its bound is finite, its input free).
    pub(super) on: Vec<bool>,
    /// The bound h and the value v of each entry.
    pub(super) h: Vec<f64>,
    pub(super) v: Vec<f64>,
    /// Slack t > 0 and multiplier λ > 0 of each entry (part of the iterate).
    pub(super) t: Vec<f64>,
    pub(super) l: Vec<f64>,
    /// Their steps along the corrector and along the predictor (affine) direction.
    pub(super) dt: Vec<f64>,
    pub(super) dl: Vec<f64>,
    pub(super) dt_aff: Vec<f64>,
    pub(super) dl_aff: Vec<f64>,
    /// `w − λ` of the current right-hand side.
    pub(super) wl: Vec<f64>,
}

impl Side {
    /// `len` entries of sign `sign`, all off.
    pub(super) fn new(sign: f64, len: usize) -> Self {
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

    /// g_i = σ (v_i − h_i).
    #[inline]
    pub(super) fn g(&self, i: usize) -> f64 {
        self.sign * (self.v[i] - self.h[i])
    }

    /// λ of entry `i`, 0 where the family has no inequality.
    #[inline]
    pub(super) fn lambda(&self, i: usize) -> f64 {
        if self.on[i] {
            self.l[i]
        } else {
            0.0
        }
    }

    /// Σ_i = λ_i / t_i, 0 where the family has no inequality.
    #[inline]
    pub(super) fn sigma(&self, i: usize) -> f64 {
        if self.on[i] {
            self.l[i] / self.t[i]
        } else {
            0.0
        }
    }

    /// Σ t λ and the number of active entries.
    pub(super) fn complementarity(&self) -> (f64, usize) {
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
    pub(super) fn primal_residual(&self) -> f64 {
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
    pub(super) fn set_rhs(&mut self, corrector: bool, sigma_mu: f64) {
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
    pub(super) fn recover(&mut self, dv: &[f64], affine: bool) {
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
    pub(super) fn max_step(&self, affine: bool) -> f64 {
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
    pub(super) fn complementarity_after(&self, alpha: f64) -> f64 {
        let mut s = 0.0;
        for i in 0..self.on.len() {
            if self.on[i] {
                s += (self.t[i] + alpha * self.dt_aff[i]) * (self.l[i] + alpha * self.dl_aff[i]);
            }
        }
        s
    }

    /// t += α Δt, λ += α Δλ.
    pub(super) fn step(&mut self, alpha: f64) {
        for i in 0..self.on.len() {
            if self.on[i] {
                self.t[i] += alpha * self.dt[i];
                self.l[i] += alpha * self.dl[i];
            }
        }
    }
}
/// The seven families of the stage-wise QP's inequalities. Their order (that of [`Self::all`])
/// is the order in which the interior point sums over them.
#[derive(Debug, Clone)]
pub(super) struct Sides {
    /// Input lower and upper bounds (n_u N).
    pub(super) ulo: Side,
    pub(super) uhi: Side,
    /// Slack lower bounds (n_y N).
    pub(super) slo: Side,
    /// Soft upper rows `y − s ≤ bu` and soft lower rows `y + s ≥ bl` (n_y N).
    pub(super) yup: Side,
    pub(super) ylo: Side,
    /// Input-row lower and upper bounds (n_d N).
    pub(super) dlo: Side,
    pub(super) dhi: Side,
}

impl Sides {
    /// The families of `nu_all` inputs, `ny_all` outputs and `nd_all` input rows, all off.
    pub(super) fn new(nu_all: usize, ny_all: usize, nd_all: usize) -> Self {
        Sides {
            ulo: Side::new(1.0, nu_all),
            uhi: Side::new(-1.0, nu_all),
            slo: Side::new(1.0, ny_all),
            yup: Side::new(-1.0, ny_all),
            ylo: Side::new(1.0, ny_all),
            dlo: Side::new(1.0, nd_all),
            dhi: Side::new(-1.0, nd_all),
        }
    }

    /// Every family, in order.
    pub(super) fn all(&self) -> [&Side; 7] {
        [
            &self.ulo, &self.uhi, &self.slo, &self.yup, &self.ylo, &self.dlo, &self.dhi,
        ]
    }

    /// Every family, in order, mutably.
    pub(super) fn all_mut(&mut self) -> [&mut Side; 7] {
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
}

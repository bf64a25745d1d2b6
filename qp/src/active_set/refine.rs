//! The final iterative refinement of the optimal working set's KKT system, with residuals
//! from the original H, f and A (see the [module documentation](super)).

use super::ActiveSetSolver;
use crate::kernels::{dot, Arith};

/// The refined solution of the last optimal solve and the scratch of the refinement.
#[derive(Debug, Clone)]
pub(super) struct Refinement {
    /// Refined x (original units).
    pub(super) x: Vec<f64>,
    /// Refined multipliers, per position of W (original units).
    pub(super) y: Vec<f64>,
    /// Objective at `x`.
    pub(super) obj: f64,
    /// H x, the stationarity residual and σ ⊙ that residual.
    hx: Vec<f64>,
    r_dual: Vec<f64>,
    s_dual: Vec<f64>,
    /// Correction of x, the normalised primal residual of W and the correction of y.
    dx: Vec<f64>,
    r_primal: Vec<f64>,
    dlam: Vec<f64>,
}

impl Refinement {
    /// Storage for `n` variables and at most `ld` rows in W.
    pub(super) fn new(n: usize, ld: usize) -> Self {
        Refinement {
            x: vec![0.0; n],
            y: vec![0.0; ld],
            obj: 0.0,
            hx: vec![0.0; n],
            r_dual: vec![0.0; n],
            s_dual: vec![0.0; n],
            dx: vec![0.0; n],
            r_primal: vec![0.0; ld],
            dlam: vec![0.0; ld],
        }
    }
}

impl ActiveSetSolver {
    /// The bound of row `j` on its active side, in original units.
    #[inline(always)]
    fn raw_bound_of(&self, j: usize) -> f64 {
        self.data.raw_bound(j, self.work.upper[j])
    }

    /// Residuals of the KKT system of W at (x, y) of the refinement in original units:
    /// `hx = H x`, `r_dual = −(H x + f + C_Wᵀ y)`, `r_primal = (b_W − C_W x) / σ_W`
    /// (normalised). Returns the larger of max |r_primal| / tol and
    /// ‖r_dual‖∞ / (primal_tol · max(1, ‖f‖∞, ‖H x‖∞)).
    #[inline(always)]
    fn kkt_residual<K: Arith>(&mut self, f: &[f64]) -> f64 {
        let n = self.setup.n;
        let k = self.work.ws.len();
        let setup = &self.setup;
        let rf = &mut self.refine;
        let mut scale: f64 = 1.0;
        for (i, &fi) in f.iter().enumerate().take(n) {
            let v = setup.h_rows.dot::<K>(i, &rf.x);
            rf.hx[i] = v;
            rf.r_dual[i] = -(v + fi);
            scale = scale.max(v.abs()).max(fi.abs());
        }
        let mut worst: f64 = 0.0;
        for i in 0..k {
            let j = self.work.ws[i];
            let y = rf.y[i];
            let cx = if j < n {
                rf.r_dual[j] -= y;
                rf.x[j]
            } else {
                setup.a_rows.axpy::<K>(j - n, -y, &mut rf.r_dual);
                setup.a_rows.dot::<K>(j - n, &rf.x)
            };
            let rp = (self.data.raw_bound(j, self.work.upper[j]) - cx) * setup.inv_sigma[j];
            rf.r_primal[i] = rp;
            worst = worst.max(rp.abs() / self.data.tol[j].max(f64::MIN_POSITIVE));
        }
        let rd = rf.r_dual.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        worst.max(rd / (self.settings.primal_tol * scale))
    }

    /// Iterative refinement of the optimal working-set solution (see module docs): x, y of
    /// the equality-constrained KKT system of W are corrected with residuals computed from the
    /// original H, f and A, the corrections solved with the factors at hand. Fills the
    /// refinement's x, y and objective and returns the final residual measure of
    /// [`Self::kkt_residual`].
    #[inline(always)]
    pub(super) fn refine<K: Arith>(&mut self, f: &[f64]) -> f64 {
        // Refinement stops once the residuals are this far below the tolerances.
        const TARGET: f64 = 1e-3;
        const MAX_STEPS: usize = 3;
        let n = self.setup.n;
        let k = self.work.ws.len();
        for i in 0..n {
            self.refine.x[i] = self.setup.sigma[i] * self.data.c[i];
        }
        for i in 0..k {
            let j = self.work.ws[i];
            self.refine.y[i] = self.work.lam[i] * self.setup.inv_sigma[j];
            if j < n {
                self.refine.x[j] = self.raw_bound_of(j);
            }
        }
        let mut measure = self.kkt_residual::<K>(f);
        for _ in 0..MAX_STEPS {
            if measure <= TARGET {
                break;
            }
            self.correct::<K>();
            measure = self.kkt_residual::<K>(f);
        }
        // A multiplier that refinement pushed across zero is zero.
        for i in 0..k {
            let j = self.work.ws[i];
            let y = self.refine.y[i];
            let upper = self.work.upper[j];
            if !self.data.is_eq[j] && (if upper { y < 0.0 } else { y > 0.0 }) {
                self.refine.y[i] = 0.0;
            }
        }
        let rf = &mut self.refine;
        rf.obj = 0.5 * dot::<K>(&rf.x, &rf.hx) + dot::<K>(f, &rf.x);
        measure
    }

    /// One correction step: Ĝ_WW δλ = (P r_dual)_W − r_primal, δx = σ ⊙ (P r_dual − Ĝ_{·W} δλ).
    #[inline(always)]
    fn correct<K: Arith>(&mut self) {
        let n = self.setup.n;
        let k = self.work.ws.len();
        let setup = &self.setup;
        let ws = &self.work.ws;
        let rf = &mut self.refine;
        for i in 0..n {
            rf.s_dual[i] = setup.sigma[i] * rf.r_dual[i];
        }
        for ((dl, &j), &rp) in rf.dlam[..k].iter_mut().zip(&ws[..k]).zip(&rf.r_primal[..k]) {
            *dl = setup.gram_dot_n::<K>(j, &rf.s_dual) - rp;
        }
        self.work.solve_in_place::<K>(k, &mut rf.dlam);
        for i in 0..n {
            rf.dx[i] = setup.gram_dot_n::<K>(i, &rf.s_dual);
        }
        for (&j, &dl) in ws[..k].iter().zip(&rf.dlam[..k]) {
            setup.gram_axpy_n::<K>(j, -dl, &mut rf.dx);
        }
        for i in 0..n {
            rf.x[i] += setup.sigma[i] * rf.dx[i];
        }
        for (i, &j) in ws[..k].iter().enumerate() {
            rf.y[i] += rf.dlam[i] * setup.inv_sigma[j];
            if j < n {
                rf.x[j] = self.data.raw_bound(j, self.work.upper[j]);
            }
        }
    }
}

//! Deterministic QP generators shared by the tests and the benches (not a stable API).

use nalgebra::{DMatrix, DVector};

use super::{QpData, QpProblem};

/// SplitMix64 (Steele, Lea & Flood 2014): a tiny, good-enough deterministic generator.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.uniform()
    }

    /// Uniform integer in [a, b] (inclusive).
    pub fn int(&mut self, a: usize, b: usize) -> usize {
        a + (self.next_u64() % (b - a + 1) as u64) as usize
    }

    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// true with probability p.
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() < p
    }

    pub fn normal_matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.normal())
    }
}

/// Parameters of [`mpc_like_sequence`].
#[derive(Debug, Clone)]
pub struct MpcLikeConfig {
    pub seed: u64,
    /// States (21 in the paper's linear model).
    pub nx: usize,
    /// Inputs (8 thruster force components).
    pub nu: usize,
    /// Horizon N.
    pub horizon: usize,
    /// Constrained outputs per step (5: δr_y, δr_z, δθ).
    pub outputs: usize,
    /// Input box [0, u_max].
    pub u_max: f64,
    /// Output bound |y| ≤ y_max, softened by slacks.
    pub y_max: f64,
    /// Number of QPs in the sequence.
    pub steps: usize,
}

impl Default for MpcLikeConfig {
    fn default() -> Self {
        MpcLikeConfig {
            seed: 2017,
            nx: 21,
            nu: 8,
            horizon: 15,
            outputs: 5,
            u_max: 0.1,
            y_max: 0.6,
            steps: 200,
        }
    }
}

/// A condensed MPC QP sequence of a stable random LTI system with a slowly drifting initial
/// state.
///
/// Variables are the stacked inputs U (nu·N, box [0, u_max]) followed by one slack per
/// constrained output and step (outputs·N, s ≥ 0). Cost Σ‖x_k‖² + r‖u_k‖² + ρ Σ s + ε‖s‖²
/// (ρ an exact penalty, ε keeping H positive definite). Each soft output bound
/// `−y_max − s ≤ y_k ≤ y_max + s` gives two one-sided rows, so with the defaults
/// n = 120 + 75 = 195 and m = 150. H and A are the same for every QP of the sequence; f and
/// bl/bu move with the initial state.
pub fn mpc_like_sequence(cfg: &MpcLikeConfig) -> Vec<QpProblem> {
    let mut rng = SplitMix64::new(cfg.seed);
    let (nx, nu, nn, ny) = (cfg.nx, cfg.nu, cfg.horizon, cfg.outputs);

    // A = 0.98 · orthogonal: lightly damped oscillatory modes (like relative orbital motion).
    let q = rng.normal_matrix(nx, nx).qr().q();
    let a = q * 0.98;
    let b = rng.normal_matrix(nx, nu) * 0.7;
    let c = rng.normal_matrix(ny, nx) * (1.0 / (nx as f64).sqrt());

    // Prediction x_k = Φ_k x0 + Γ_k U, k = 1..N.
    let mut phi = Vec::with_capacity(nn);
    let mut ak = DMatrix::identity(nx, nx);
    for _ in 0..nn {
        ak = &a * &ak;
        phi.push(ak.clone());
    }
    let nuu = nu * nn;
    let mut gamma = Vec::with_capacity(nn);
    for k in 0..nn {
        let mut g = DMatrix::zeros(nx, nuu);
        for i in 0..=k {
            // x_{k+1} depends on u_i through A^{k-i} B.
            let blk = if i == k {
                b.clone()
            } else {
                &phi[k - i - 1] * &b
            };
            g.view_mut((0, i * nu), (nx, nu)).copy_from(&blk);
        }
        gamma.push(g);
    }

    let r_weight = 1.0;
    let rho = 1e2;
    let eps = 1e-2;
    let ns = ny * nn;
    let n = nuu + ns;
    let mut h = DMatrix::zeros(n, n);
    let mut hu = DMatrix::identity(nuu, nuu) * r_weight;
    for g in &gamma {
        hu += g.transpose() * g;
    }
    h.view_mut((0, 0), (nuu, nuu)).copy_from(&hu);
    for i in 0..ns {
        h[(nuu + i, nuu + i)] = eps;
    }
    // Symmetrise exactly.
    let h = (&h + h.transpose()) * 0.5;

    let m = 2 * ns;
    let mut amat = DMatrix::zeros(m, n);
    for (k, g) in gamma.iter().enumerate() {
        let cgk = &c * g; // ny×nuu
        for o in 0..ny {
            let s = k * ny + o;
            for j in 0..nuu {
                amat[(2 * s, j)] = cgk[(o, j)];
                amat[(2 * s + 1, j)] = cgk[(o, j)];
            }
            amat[(2 * s, nuu + s)] = -1.0; // y − s ≤ y_max
            amat[(2 * s + 1, nuu + s)] = 1.0; // y + s ≥ −y_max
        }
    }

    // Inputs in [0, u_max], slacks in [0, ∞).
    let lb = DVector::zeros(n);
    let mut ub = DVector::from_element(n, f64::INFINITY);
    ub.rows_mut(0, nuu).fill(cfg.u_max);

    // Drifting initial state: a slow rotation in a random plane plus a slow random walk.
    let v1 = rng.normal_matrix(nx, 1).column(0).normalize();
    let v2 = rng.normal_matrix(nx, 1).column(0).normalize();
    let mut walk = DVector::zeros(nx);
    let amp = 1.0;
    let period = 150.0;

    let mut out = Vec::with_capacity(cfg.steps);
    for t in 0..cfg.steps {
        let th = std::f64::consts::TAU * t as f64 / period;
        for w in walk.iter_mut() {
            *w += 0.01 * rng.normal();
        }
        let x0: DVector<f64> = &v1 * (amp * th.cos()) + &v2 * (amp * th.sin()) + &walk;
        let mut f = DVector::zeros(n);
        let mut fu = DVector::zeros(nuu);
        for (k, g) in gamma.iter().enumerate() {
            fu += g.transpose() * (&phi[k] * &x0);
        }
        f.rows_mut(0, nuu).copy_from(&fu);
        for i in 0..ns {
            f[nuu + i] = rho;
        }
        let mut bl = DVector::from_element(m, f64::NEG_INFINITY);
        let mut bu = DVector::from_element(m, f64::INFINITY);
        for (k, phik) in phi.iter().enumerate() {
            let free = &c * (phik * &x0);
            for o in 0..ny {
                let s = k * ny + o;
                bu[2 * s] = cfg.y_max - free[o];
                bl[2 * s + 1] = -cfg.y_max - free[o];
            }
        }
        out.push(QpProblem {
            h: h.clone(),
            a: amat.clone(),
            socs: Vec::new(),
            data: QpData {
                f,
                lb: lb.clone(),
                ub: ub.clone(),
                bl,
                bu,
            },
        });
    }
    out
}

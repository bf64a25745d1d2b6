//! Deterministic QP generators shared by the tests and the benches (not a stable API).

use nalgebra::{DMatrix, DVector};

use super::{QpData, QpProblem};

/// An r × c matrix of standard normal draws from `normal`, column by column.
pub fn normal_matrix(r: usize, c: usize, normal: &mut impl FnMut() -> f64) -> DMatrix<f64> {
    DMatrix::from_fn(r, c, |_, _| normal())
}

/// The seed of the generator of [`mpc_like_sequence`]'s draws in the tests and benches.
pub const MPC_LIKE_SEED: u64 = 2017;

/// Parameters of [`mpc_like_sequence`].
#[derive(Debug, Clone)]
pub struct MpcLikeConfig {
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
///
/// Every random number is a standard normal drawn from `normal` (the tests and benches pass
/// the project's generator, `geokeep_model::rng::SplitMix64::normal` seeded with
/// [`MPC_LIKE_SEED`]).
pub fn mpc_like_sequence(cfg: &MpcLikeConfig, mut normal: impl FnMut() -> f64) -> Vec<QpProblem> {
    let (nx, nu, nn, ny) = (cfg.nx, cfg.nu, cfg.horizon, cfg.outputs);

    // A = 0.98 · orthogonal: lightly damped oscillatory modes (like relative orbital motion).
    let q = normal_matrix(nx, nx, &mut normal).qr().q();
    let a = q * 0.98;
    let b = normal_matrix(nx, nu, &mut normal) * 0.7;
    let c = normal_matrix(ny, nx, &mut normal) * (1.0 / (nx as f64).sqrt());

    // Prediction x_k = Φ_k x0 + Γ_k U, k = 1..N.
    let (phi, gamma) = prediction(&a, &b, nn);
    let nuu = nu * nn;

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
    let v1 = normal_matrix(nx, 1, &mut normal).column(0).normalize();
    let v2 = normal_matrix(nx, 1, &mut normal).column(0).normalize();
    let mut walk = DVector::zeros(nx);
    let amp = 1.0;
    let period = 150.0;

    let mut out = Vec::with_capacity(cfg.steps);
    for t in 0..cfg.steps {
        let th = std::f64::consts::TAU * t as f64 / period;
        for w in walk.iter_mut() {
            *w += 0.01 * normal();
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

/// Φ_k = A^k and Γ_k (x_k = Φ_k x0 + Γ_k U) for k = 1 … `nn`.
fn prediction(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    nn: usize,
) -> (Vec<DMatrix<f64>>, Vec<DMatrix<f64>>) {
    let (nx, nu) = (a.nrows(), b.ncols());
    let mut phi = Vec::with_capacity(nn);
    let mut ak = DMatrix::identity(nx, nx);
    for _ in 0..nn {
        ak = a * &ak;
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
                &phi[k - i - 1] * b
            };
            g.view_mut((0, i * nu), (nx, nu)).copy_from(&blk);
        }
        gamma.push(g);
    }
    (phi, gamma)
}

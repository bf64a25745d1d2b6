//! The Hessian of the condensed QP: `H = 2(Γᵀ Q̄ Γ + R̄)` on the inputs and `2 q_s I` on the
//! slacks, with `Q̄ = blkdiag(W_1, …, W_N)` and `R̄ = blkdiag(R, …, R)`.

use geokeep_model::linear::{NU, NX};
use nalgebra::{DMatrix, SMatrix};

/// H (nv × nv, nv = NU·N + `slacks`), symmetrised exactly.
pub(crate) fn condensed_hessian(
    gamma: &DMatrix<f64>,
    stage_weights: &[SMatrix<f64, NX, NX>],
    r: &SMatrix<f64, NU, NU>,
    slacks: usize,
    slack_quadratic: f64,
) -> DMatrix<f64> {
    let n = stage_weights.len();
    let mut qbar = DMatrix::<f64>::zeros(NX * n, NX * n);
    for (k, w) in stage_weights.iter().enumerate() {
        let blk = DMatrix::from_column_slice(NX, NX, w.as_slice());
        qbar.view_mut((NX * k, NX * k), (NX, NX)).copy_from(&blk);
    }
    let gtq = gamma.transpose() * &qbar;
    let nu_all = NU * n;
    let nv = nu_all + slacks;
    let mut h = DMatrix::<f64>::zeros(nv, nv);
    let mut huu = &gtq * gamma;
    for k in 0..n {
        let mut blk = huu.view_mut((NU * k, NU * k), (NU, NU));
        blk += DMatrix::from_column_slice(NU, NU, r.as_slice());
    }
    huu *= 2.0;
    // Symmetrise exactly (round-off in the products).
    let huu = (&huu + huu.transpose()) * 0.5;
    h.view_mut((0, 0), (nu_all, nu_all)).copy_from(&huu);
    for i in 0..slacks {
        h[(nu_all + i, nu_all + i)] = 2.0 * slack_quadratic;
    }
    h
}

//! The predictions of eq. 7 over the horizon and their weights: `X = c + Γ U` with the free
//! response c and the prediction matrix Γ, and the weights W_1 … W_N of x_1 … x_N.

use geokeep_model::linear::{idx, NU, NX};
use nalgebra::{DMatrix, SMatrix};

/// The inclination states of the split horizon: the out-of-plane position and velocity.
pub const INCLINATION_STATES: [usize; 2] = [idx::DR + 2, idx::DV + 2];

/// Γ (NX·N × NU·N): block (k, j) = A^{k−j} B for j ≤ k (row block k is x_{k+1}).
pub(crate) fn prediction_matrix(
    a: &SMatrix<f64, NX, NX>,
    b: &SMatrix<f64, NX, NU>,
    n: usize,
) -> DMatrix<f64> {
    let mut gamma = DMatrix::<f64>::zeros(NX * n, NU * n);
    let mut apow_b = vec![*b];
    for _ in 1..n {
        let last = *apow_b.last().expect("non-empty");
        apow_b.push(a * last);
    }
    for k in 0..n {
        for j in 0..=k {
            gamma
                .view_mut((NX * k, NU * j), (NX, NU))
                .copy_from(&apow_b[k - j]);
        }
    }
    gamma
}

/// The weights W_1 … W_N of the predicted states x_1 … x_N: `Q, …, Q, P` with one horizon;
/// with the split horizon `N_i < N` the inclination rows and columns of W_k are Q's for
/// k < N_i, P's inclination block at k = N_i (its terminal cost) and zero for k > N_i, while
/// the other states keep `Q, …, Q, P` (the DARE's cross terms between the two groups are kept
/// only at x_N, where the inclination rows and columns are zero).
pub(crate) fn stage_weights(
    q: &SMatrix<f64, NX, NX>,
    p: &SMatrix<f64, NX, NX>,
    n: usize,
    inclination_horizon: Option<usize>,
) -> Vec<SMatrix<f64, NX, NX>> {
    (1..=n)
        .map(|k| {
            let mut w = if k == n { *p } else { *q };
            match inclination_horizon {
                Some(ni) if ni < n => {
                    for &i in &INCLINATION_STATES {
                        w.row_mut(i).fill(0.0);
                        w.column_mut(i).fill(0.0);
                    }
                    let source = if k < ni {
                        Some(q)
                    } else if k == ni {
                        Some(p)
                    } else {
                        None
                    };
                    if let Some(s) = source {
                        for &i in &INCLINATION_STATES {
                            for &j in &INCLINATION_STATES {
                                w[(i, j)] = s[(i, j)];
                            }
                        }
                    }
                    w
                }
                _ => w,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_horizon_weights_drop_the_inclination_states_after_their_terminal_step() {
        let q = SMatrix::<f64, NX, NX>::from_fn(|i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
        // A dense symmetric P, so that cross terms show.
        let p = SMatrix::<f64, NX, NX>::from_fn(|i, j| 1.0 / (1.0 + (i + j) as f64));
        let n = 15;
        let paper = stage_weights(&q, &p, n, None);
        assert_eq!(paper, stage_weights(&q, &p, n, Some(n)));
        for (k, w) in paper.iter().enumerate() {
            assert_eq!(*w, if k + 1 == n { p } else { q });
        }
        let ni = 4;
        let split = stage_weights(&q, &p, n, Some(ni));
        let incl = |i: usize| INCLINATION_STATES.contains(&i);
        for (k, w) in split.iter().enumerate() {
            let step = k + 1;
            let base = if step == n { p } else { q };
            for i in 0..NX {
                for j in 0..NX {
                    let want = match (incl(i), incl(j)) {
                        (false, false) => base[(i, j)],
                        (true, true) if step < ni => q[(i, j)],
                        (true, true) if step == ni => p[(i, j)],
                        _ => 0.0,
                    };
                    assert_eq!(w[(i, j)], want, "step {step}, entry ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn the_prediction_matrix_is_block_lower_triangular_with_powers_of_a_times_b() {
        let a = SMatrix::<f64, NX, NX>::from_fn(|i, j| if i == j { 0.9 } else { 0.01 });
        let b = SMatrix::<f64, NX, NU>::from_fn(|i, j| (i + 2 * j) as f64 * 0.1);
        let n = 4;
        let g = prediction_matrix(&a, &b, n);
        for k in 0..n {
            for j in 0..n {
                let blk = g.view((NX * k, NU * j), (NX, NU));
                if j > k {
                    assert!(blk.iter().all(|&v| v == 0.0), "block ({k}, {j})");
                } else {
                    let mut want = b;
                    for _ in 0..(k - j) {
                        want = a * want;
                    }
                    assert!((blk - want).amax() <= 1e-12, "block ({k}, {j})");
                }
            }
        }
    }
}

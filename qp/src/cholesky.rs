//! The Cholesky factor of H that the active set and the Clarabel adapter start from.

use nalgebra::DMatrix;

use crate::QpError;

/// Upper-triangular Cholesky factor R (row-major, n×n, zeros below the diagonal) with
/// H = RᵀR, or the first non-positive pivot.
pub(crate) fn cholesky_upper(h: &DMatrix<f64>) -> Result<Vec<f64>, QpError> {
    let n = h.nrows();
    let mut r = vec![0.0; n * n];
    // Row-major upper triangle of H (use the upper triangle, H is symmetric).
    for i in 0..n {
        for j in i..n {
            r[i * n + j] = h[(i, j)];
        }
    }
    for k in 0..n {
        let mut piv = r[k * n + k];
        for i in 0..k {
            piv -= r[i * n + k] * r[i * n + k];
        }
        // Relative test: a pivot lost to rounding is as bad as a negative one.
        let scale = h[(k, k)].abs().max(f64::MIN_POSITIVE);
        if piv.is_nan() || piv <= 1e-14 * scale {
            return Err(QpError::NotPositiveDefinite {
                pivot: k,
                value: piv,
            });
        }
        let rkk = piv.sqrt();
        r[k * n + k] = rkk;
        for j in (k + 1)..n {
            let mut s = r[k * n + j];
            for i in 0..k {
                s -= r[i * n + k] * r[i * n + j];
            }
            r[k * n + j] = s / rkk;
        }
    }
    Ok(r)
}

//! Serde helpers: matrices as arrays of rows, "no bound" as ±1e30.

use nalgebra::{DMatrix, DVector};

use crate::{QpError, INFINITY};

pub(crate) fn matrix_to_rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| m.row(i).iter().map(|&v| json_number(v)).collect())
        .collect()
}

pub(crate) fn vector_to_vec(v: &DVector<f64>) -> Vec<f64> {
    v.iter().map(|&x| json_number(x)).collect()
}

/// JSON has no infinity: write "no bound" as ±1e30.
fn json_number(v: f64) -> f64 {
    if v.is_infinite() {
        v.signum() * INFINITY
    } else {
        v
    }
}

pub(crate) fn rows_to_matrix(
    field: &'static str,
    rows: &[Vec<f64>],
    ncols: usize,
) -> Result<DMatrix<f64>, QpError> {
    for (i, r) in rows.iter().enumerate() {
        if r.len() != ncols {
            return Err(QpError::RaggedRows {
                field,
                row: i,
                expected: ncols,
                found: r.len(),
            });
        }
    }
    Ok(DMatrix::from_fn(rows.len(), ncols, |i, j| rows[i][j]))
}

//! Validation helpers shared by the back-ends.

use nalgebra::{DMatrix, DVector};

use crate::bounds::{no_lower, no_upper};
use crate::{Entry, QpError};

pub(crate) fn check_dim(
    field: &'static str,
    what: &'static str,
    expected: usize,
    found: usize,
) -> Result<(), QpError> {
    if expected == found {
        Ok(())
    } else {
        Err(QpError::DimensionMismatch {
            field,
            what,
            expected,
            found,
        })
    }
}

pub(crate) fn check_matrix_finite(field: &'static str, m: &DMatrix<f64>) -> Result<(), QpError> {
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            let v = m[(i, j)];
            if !v.is_finite() {
                return Err(QpError::NotFinite {
                    field,
                    entry: Entry::Matrix(i, j),
                    value: v,
                });
            }
        }
    }
    Ok(())
}

pub(crate) fn check_vector_finite(field: &'static str, v: &DVector<f64>) -> Result<(), QpError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(QpError::NotFinite {
            field,
            entry: Entry::Vector(i),
            value: v[i],
        }),
        None => Ok(()),
    }
}

pub(crate) fn check_symmetric(h: &DMatrix<f64>) -> Result<(), QpError> {
    let scale = h.amax().max(f64::MIN_POSITIVE);
    let n = h.nrows();
    for j in 0..n {
        for i in (j + 1)..n {
            let (hij, hji) = (h[(i, j)], h[(j, i)]);
            if (hij - hji).abs() > 1e-10 * scale {
                return Err(QpError::NotSymmetric { i, j, hij, hji });
            }
        }
    }
    Ok(())
}

pub(crate) fn check_bound_pair(
    lower: &'static str,
    upper: &'static str,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
) -> Result<(), QpError> {
    for i in 0..lo.len() {
        let (l, u) = (lo[i], hi[i]);
        if l.is_nan() {
            return Err(QpError::NotFinite {
                field: lower,
                entry: Entry::Vector(i),
                value: l,
            });
        }
        if u.is_nan() {
            return Err(QpError::NotFinite {
                field: upper,
                entry: Entry::Vector(i),
                value: u,
            });
        }
        if no_upper(l) {
            return Err(QpError::ImpossibleBound {
                field: lower,
                index: i,
                value: l,
            });
        }
        if no_lower(u) {
            return Err(QpError::ImpossibleBound {
                field: upper,
                index: i,
                value: u,
            });
        }
        if l > u {
            return Err(QpError::InconsistentBounds {
                lower,
                upper,
                index: i,
                lo: l,
                hi: u,
            });
        }
    }
    Ok(())
}

/// Checks that a tolerance-like setting is finite and positive.
pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), QpError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(QpError::InvalidSetting {
            field,
            value,
            reason: "must be finite and positive",
        })
    }
}

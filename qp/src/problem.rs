//! A dense QP: its fixed part (H, A, cones) and its per-solve data, and its JSON form.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::checks::{check_dim, check_matrix_finite, check_symmetric, check_vector_finite};
use crate::json::{matrix_to_rows, rows_to_matrix, vector_to_vec};
use crate::{QpData, QpError, SocConstraint};

/// A dense QP `min ½ xᵀHx + fᵀx s.t. lb ≤ x ≤ ub, bl ≤ Ax ≤ bu` and optional cones: the fixed
/// part (H, A, cones) and the per-solve [`QpData`].
///
/// Serialises as `{"H": [[..],..], "f": [..], "lb", "ub", "A": [[..],..], "bl", "bu"}`
/// (matrices as arrays of rows; `"socs"` only when there are cones). JSON has no infinity, so
/// "no bound" is written as ±1e30 and read back as ±1e30, which means the same.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawQp", into = "RawQp")]
pub struct QpProblem {
    /// n×n symmetric positive definite Hessian.
    pub h: DMatrix<f64>,
    /// m×n general constraint rows (m may be 0).
    pub a: DMatrix<f64>,
    /// Second-order cones (only [`ClarabelSolver`](crate::ClarabelSolver) accepts them).
    pub socs: Vec<SocConstraint>,
    /// Linear term and bounds.
    pub data: QpData,
}

impl QpProblem {
    /// A problem without general rows, unbounded variables and no cones.
    pub fn unconstrained(h: DMatrix<f64>, f: DVector<f64>) -> Self {
        let n = f.len();
        QpProblem {
            h,
            a: DMatrix::zeros(0, n),
            socs: Vec::new(),
            data: QpData::unbounded(f, 0),
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.data.n()
    }

    /// Number of general rows.
    pub fn m(&self) -> usize {
        self.a.nrows()
    }

    /// ½ xᵀHx + fᵀx.
    pub fn objective(&self, x: &DVector<f64>) -> f64 {
        0.5 * x.dot(&(&self.h * x)) + self.data.f.dot(x)
    }

    /// Checks dimensions, finiteness, symmetry of H and the order of the bounds.
    ///
    /// Positive definiteness is checked by the back-ends when they factorise H.
    pub fn validate(&self) -> Result<(), QpError> {
        let n = self.n();
        check_dim("H", "rows", n, self.h.nrows())?;
        check_dim("H", "columns", n, self.h.ncols())?;
        check_dim("A", "columns", n, self.a.ncols())?;
        check_matrix_finite("H", &self.h)?;
        check_matrix_finite("A", &self.a)?;
        check_symmetric(&self.h)?;
        self.data.validate(n, self.a.nrows())?;
        for (k, soc) in self.socs.iter().enumerate() {
            if soc.g.nrows() == 0 {
                return Err(QpError::InvalidCone {
                    index: k,
                    reason: "G has no rows".into(),
                });
            }
            if soc.g.ncols() != n || soc.h.len() != soc.g.nrows() {
                return Err(QpError::InvalidCone {
                    index: k,
                    reason: format!(
                        "G is {}×{} and h has {} entries, expected k×{n} and k",
                        soc.g.nrows(),
                        soc.g.ncols(),
                        soc.h.len()
                    ),
                });
            }
            check_matrix_finite("socs.G", &soc.g)?;
            check_vector_finite("socs.h", &soc.h)?;
        }
        Ok(())
    }
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawQp {
    #[serde(rename = "H")]
    h: Vec<Vec<f64>>,
    f: Vec<f64>,
    lb: Vec<f64>,
    ub: Vec<f64>,
    #[serde(rename = "A", default)]
    a: Vec<Vec<f64>>,
    #[serde(default)]
    bl: Vec<f64>,
    #[serde(default)]
    bu: Vec<f64>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    socs: Vec<SocConstraint>,
}

impl TryFrom<RawQp> for QpProblem {
    type Error = QpError;
    fn try_from(raw: RawQp) -> Result<Self, QpError> {
        let n = raw.f.len();
        Ok(QpProblem {
            h: rows_to_matrix("H", &raw.h, n)?,
            a: rows_to_matrix("A", &raw.a, n)?,
            socs: raw.socs,
            data: QpData {
                f: DVector::from_vec(raw.f),
                lb: DVector::from_vec(raw.lb),
                ub: DVector::from_vec(raw.ub),
                bl: DVector::from_vec(raw.bl),
                bu: DVector::from_vec(raw.bu),
            },
        })
    }
}

impl From<QpProblem> for RawQp {
    fn from(p: QpProblem) -> Self {
        RawQp {
            h: matrix_to_rows(&p.h),
            f: vector_to_vec(&p.data.f),
            lb: vector_to_vec(&p.data.lb),
            ub: vector_to_vec(&p.data.ub),
            a: matrix_to_rows(&p.a),
            bl: vector_to_vec(&p.data.bl),
            bu: vector_to_vec(&p.data.bu),
            socs: p.socs,
        }
    }
}

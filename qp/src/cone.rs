//! Second-order cone constraints and their JSON form.

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::json::{matrix_to_rows, rows_to_matrix, vector_to_vec};
use crate::QpError;

/// A second-order cone constraint `‖(G x + h)[1..]‖₂ ≤ (G x + h)[0]` with `G` of size k×n.
///
/// The MPC uses it for the exact magnitude limit ‖u_i‖₂ ≤ f_max (first row of G zero, h₀ = f_max,
/// the other rows selecting the components of u_i).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawSoc", into = "RawSoc")]
pub struct SocConstraint {
    /// k×n, k ≥ 1.
    pub g: DMatrix<f64>,
    /// k entries.
    pub h: DVector<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSoc {
    #[serde(rename = "G")]
    g: Vec<Vec<f64>>,
    h: Vec<f64>,
}

impl TryFrom<RawSoc> for SocConstraint {
    type Error = QpError;
    fn try_from(raw: RawSoc) -> Result<Self, QpError> {
        let ncols = raw.g.first().map_or(0, Vec::len);
        Ok(SocConstraint {
            g: rows_to_matrix("socs.G", &raw.g, ncols)?,
            h: DVector::from_vec(raw.h),
        })
    }
}

impl From<SocConstraint> for RawSoc {
    fn from(s: SocConstraint) -> Self {
        RawSoc {
            g: matrix_to_rows(&s.g),
            h: vector_to_vec(&s.h),
        }
    }
}

//! Settings of the stage-wise interior point and their validation.

use serde::{Deserialize, Serialize};

use crate::checks::check_positive;
use crate::QpError;

/// Settings of [`StagewiseSolver`](super::StagewiseSolver).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StagewiseSettings {
    /// Relative tolerance of the gap `tᵀλ ≤ tol |objective|` (floored at 1e-14 absolute).
    /// Default 1e-10: the objective then agrees with the active set's to about 1e-10
    /// relative, also when it is small (the condensed objective leaves the free response's
    /// cost out, and is often of order 1e-3).
    pub tol: f64,
    /// Relative tolerance of the primal residuals (`tol_feas (1 + |h_i|)`) and of the dual
    /// residual (of the inputs `tol_feas (1 + max(‖f_u‖∞, ‖λ_u‖∞))`, of the slacks
    /// `tol_feas (1 + ‖f_s‖∞)`). Default 1e-9: the Newton steps are solved
    /// to about that accuracy once the barrier terms span 1e12 and more.
    pub tol_feas: f64,
    /// Iteration cap. Default 60.
    pub max_iter: usize,
}

impl Default for StagewiseSettings {
    fn default() -> Self {
        StagewiseSettings {
            tol: 1e-10,
            tol_feas: 1e-9,
            max_iter: 60,
        }
    }
}

impl StagewiseSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), QpError> {
        check_positive("tol", self.tol)?;
        check_positive("tol_feas", self.tol_feas)?;
        if self.max_iter == 0 {
            return Err(QpError::InvalidSetting {
                field: "max_iter",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        Ok(())
    }
}

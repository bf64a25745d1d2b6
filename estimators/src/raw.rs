//! `raw`: the controller is handed each measurement as it is: δr_h from the latest position
//! fix and δθ from the star tracker's reading at the control step, every other state exact.
//! What a controller without an estimator sees, and the reference a filter is judged against.

use crate::estimator::{Estimate, Estimator, FixOutcome, Onboard};
use crate::registered::{BuildContext, EstimatorError, Registered};
use geokeep_model::linear::{idx, InputVector, MatA, StateVector};
use nalgebra::Vector3;

/// The latest measurements.
#[derive(Debug, Clone)]
pub struct Raw {
    last_fix: Option<Vector3<f64>>,
    /// The measurement covariance: σ² of the fixes on δr_h (and of the star tracker on δθ).
    covariance: MatA,
}

impl Estimator for Raw {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn init(&mut self, _x0: &StateVector) {
        self.last_fix = None;
    }

    fn predict(&mut self, _forcing: &StateVector, _inputs: &[InputVector]) {}

    fn fix(&mut self, y: &Vector3<f64>) -> FixOutcome {
        self.last_fix = Some(*y);
        FixOutcome::Accepted(0.0)
    }

    fn control_step(&mut self, onboard: &Onboard, exact: &StateVector) -> Estimate {
        let mut x = *exact;
        if let Some(y) = self.last_fix {
            x.fixed_rows_mut::<3>(idx::DR).copy_from(&y);
        }
        x.fixed_rows_mut::<3>(idx::DTHETA)
            .copy_from(&onboard.star_tracker);
        Estimate {
            x,
            covariance: Some(self.covariance),
        }
    }

    fn steady_covariance(&self) -> Option<MatA> {
        Some(self.covariance)
    }
}

impl Registered for Raw {
    const NAME: &'static str = "raw";
    const HELP: &'static str =
        "each measurement as it is: the latest position fix and star-tracker reading";

    fn build(ctx: &BuildContext<'_>) -> Result<Self, EstimatorError> {
        let mut covariance = MatA::zeros();
        for j in 0..3 {
            covariance[(idx::DR + j, idx::DR + j)] = ctx.nav.position_sigma_m[j].powi(2);
            covariance[(idx::DTHETA + j, idx::DTHETA + j)] =
                ctx.nav.attitude_sigma_deg[j].to_radians().powi(2);
        }
        Ok(Self {
            last_fix: None,
            covariance,
        })
    }
}

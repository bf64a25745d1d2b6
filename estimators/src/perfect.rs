//! `perfect`: the controller is handed the truth's exact linear state, as in the paper. It
//! reads no measurement.

use crate::estimator::{Estimate, Estimator, FixOutcome, Onboard};
use crate::registered::{BuildContext, EstimatorError, Registered};
use geokeep_model::linear::{InputVector, StateVector};
use nalgebra::Vector3;

/// The exact state.
#[derive(Debug, Clone, Default)]
pub struct Perfect;

impl Estimator for Perfect {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn init(&mut self, _x0: &StateVector) {}

    fn predict(&mut self, _forcing: &StateVector, _inputs: &[InputVector]) {}

    fn fix(&mut self, _y: &Vector3<f64>) -> FixOutcome {
        FixOutcome::Accepted(0.0)
    }

    fn control_step(&mut self, _onboard: &Onboard, exact: &StateVector) -> Estimate {
        Estimate {
            x: *exact,
            covariance: None,
        }
    }
}

impl Registered for Perfect {
    const NAME: &'static str = "perfect";
    const HELP: &'static str = "the truth's exact state (the paper's assumption)";

    fn build(_ctx: &BuildContext<'_>) -> Result<Self, EstimatorError> {
        Ok(Self)
    }
}

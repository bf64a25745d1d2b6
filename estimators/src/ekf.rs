//! `ekf`: the Kalman filter of [`crate::kalman`] with the nonlinear relative orbit's
//! central field to second order in its prediction. The linear model (eq. 7) keeps the
//! gravity gradient's first-order term only; at the offsets a station box allows (kilometres)
//! the second-order term
//!
//! `a₂ = (3 n² / r̄) [−x² + (y² + z²)/2, x y, x z]`  (x radial, y along-track, z cross-track)
//!
//! reaches 10⁻⁸ m/s², more than the SRP coefficient error. `kalman` carries it as process
//! noise; `ekf` evaluates it on the estimate (the trapezoid over each step) and linearises it
//! there in the transition, so that its process noise keeps the SRP and thruster terms only
//! ([`crate::process`]).

use crate::estimator::{Estimate, Estimator, FixOutcome, Onboard};
use crate::kalman::Kalman;
use crate::registered::{BuildContext, EstimatorError, Registered};
use geokeep_model::linear::{InputVector, MatA, StateVector};
use nalgebra::Vector3;

/// The extended filter.
#[derive(Debug, Clone)]
pub struct Ekf(Kalman);

impl Ekf {
    /// The filter inside.
    pub fn filter(&self) -> &Kalman {
        &self.0
    }
}

impl Estimator for Ekf {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn init(&mut self, x0: &StateVector) {
        self.0.init(x0);
    }

    fn predict(&mut self, forcing: &StateVector, inputs: &[InputVector]) {
        self.0.predict(forcing, inputs);
    }

    fn fix(&mut self, y: &Vector3<f64>) -> FixOutcome {
        self.0.fix(y)
    }

    fn control_step(&mut self, onboard: &Onboard, exact: &StateVector) -> Estimate {
        self.0.control_step(onboard, exact)
    }

    fn steady_covariance(&self) -> Option<MatA> {
        self.0.steady_covariance()
    }
}

impl Registered for Ekf {
    const NAME: &'static str = "ekf";
    const HELP: &'static str =
        "the Kalman filter with the central field's second-order term (an extended filter)";

    fn build(ctx: &BuildContext<'_>) -> Result<Self, EstimatorError> {
        Kalman::build_second_order(ctx).map(Self)
    }
}

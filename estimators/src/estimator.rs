//! The estimator role: between the measurements of the truth and the controller, one
//! [`Estimator`] per run turns position fixes, the attitude filter's knowledge and the
//! commanded input into the linear state (eq. 7) the controller plans from, with its
//! covariance.
//!
//! The simulator drives it on a fixed step `h` (the control period, or the fix interval
//! when fixes come faster): [`Estimator::predict`] over each step, [`Estimator::fix`] at
//! each fix, and [`Estimator::control_step`] at the start of each control period, in that
//! order at a common instant.

use geokeep_model::linear::{InputVector, MatA, StateVector};
use nalgebra::{Matrix3, Vector3};

/// What the controller is handed.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The linear state (eq. 7).
    pub x: StateVector,
    /// Its error covariance, when the estimator keeps one (`perfect` has none).
    pub covariance: Option<MatA>,
}

/// What the spacecraft knows on board at a control step besides the position: the attitude
/// and rate as its attitude filter believes them, exact wheel speeds (tachometers) and its
/// own observer's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Onboard {
    /// The linear state with δθ and δω as the attitude filter believes them and γ̇, x̂_d
    /// exact; its position and velocity entries are not used.
    pub x: StateVector,
    /// Covariance of the believed δθ (rad²).
    pub attitude_covariance: Matrix3<f64>,
    /// Covariance of the believed δω ((rad/s)²).
    pub rate_covariance: Matrix3<f64>,
    /// The star tracker's own reading of δθ at this instant (what `raw` hands on).
    pub star_tracker: Vector3<f64>,
}

/// What became of a position fix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FixOutcome {
    /// Used, with its normalised innovation squared (χ², 3 degrees of freedom; 0 when the
    /// estimator computes none).
    Accepted(f64),
    /// Rejected by the outlier gate, with its normalised innovation squared.
    Rejected(f64),
}

/// A state estimator (registered in [`crate::registry`]).
pub trait Estimator: Send {
    /// The name in configuration files and outputs (`"kalman"`).
    fn name(&self) -> &'static str;

    /// Starts at `t = 0` from the exact initial state `x0` (a filter starts with the
    /// uncertainty of one fix: the injection orbit is known to the accuracy of orbit
    /// determination).
    fn init(&mut self, x0: &StateVector);

    /// Propagates over one step of length `h`: the step's forecast forcing (the exact
    /// forcing of eq. 7 over the step) and the mean commanded input over each of the step's
    /// equal sub-steps, in order.
    fn predict(&mut self, forcing: &StateVector, inputs: &[InputVector]);

    /// Processes a position fix: δr_h as measured (m, Hill axes) at the current instant.
    fn fix(&mut self, y: &Vector3<f64>) -> FixOutcome;

    /// At a control step: what the controller plans from. `exact` is the truth's linear
    /// state, which only the reference estimators (`perfect`, and `raw` for everything but
    /// the position and the attitude) may read.
    fn control_step(&mut self, onboard: &Onboard, exact: &StateVector) -> Estimate;

    /// The steady-state covariance of the estimate at control steps, when the estimator
    /// knows one (for the MPC's tightened bounds).
    fn steady_covariance(&self) -> Option<MatA> {
        None
    }
}

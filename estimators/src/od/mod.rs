//! Orbit determination on the ground: tracking stations measure the satellite
//! ([`tracking`]), and an orbit determination method fits the orbit, the SRP scale and the
//! stations' range biases to an arc of their measurements ([`OrbitDetermination`]).
//!
//! - [`tracking`]: the stations, the measurement model and the [`Tracker`] that simulates
//!   the measurements of the truth;
//! - [`registry`]: one line per method ([`OdKind`], `ground.od`), [`build`];
//! - [`batch`]: weighted least squares over the arc.

pub mod batch;
pub mod registry;
pub mod tracking;

pub use registry::{build, OdKind};
pub use tracking::{Measurement, Station, Tracker, TrackingConfig};

use geokeep_model::truth::{Firing, TruthModel};
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3, Vector6};

/// An orbit determination method.
pub trait OrbitDetermination: Send {
    /// The configuration name (`ground.od`).
    fn name(&self) -> &'static str;

    /// The orbit at `problem.t_epoch` from the problem's measurements.
    fn determine(&mut self, problem: &OdProblem<'_>) -> Result<OdSolution, OdError>;
}

/// One orbit determination: the force model, the solve-for epoch, a first guess of the
/// orbit there, the measurements of the arc and the executed firings.
#[derive(Debug, Clone, Copy)]
pub struct OdProblem<'a> {
    /// The ground's force model (its orbit integration step, perturbations and Earth).
    pub truth: &'a TruthModel,
    /// The solve-for epoch (s since the scenario epoch): the contact, the arc's end.
    pub t_epoch: f64,
    /// First guess of the position at `t_epoch` (m, inertial).
    pub guess_r: Vector3<f64>,
    /// First guess of the velocity at `t_epoch` (m/s, inertial).
    pub guess_v: Vector3<f64>,
    /// The measurements of the arc.
    pub measurements: &'a [Measurement],
    /// The executed firings from telemetry (absolute times).
    pub firings: &'a [Firing],
    /// The stations and measurement errors.
    pub tracking: &'a TrackingConfig,
}

/// What an orbit determination yields.
#[derive(Debug, Clone, PartialEq)]
pub struct OdSolution {
    /// The epoch of the solution (s).
    pub t: f64,
    /// Position at `t` (m, inertial).
    pub r: Vector3<f64>,
    /// Velocity at `t` (m/s, inertial).
    pub v: Vector3<f64>,
    /// Estimated factor on the SRP force (1 = nominal).
    pub srp_scale: f64,
    /// Estimated range bias of each station (m).
    pub range_bias_m: Vec<f64>,
    /// Covariance of the estimate, ordered r (3), v (3), SRP scale, biases.
    pub covariance: DMatrix<f64>,
    /// Gauss–Newton iterations taken.
    pub iterations: usize,
    /// RMS of the weighted post-fit residuals (≈ 1 when the model and the σ's are consistent).
    pub residual_rms: f64,
    /// Number of measurements used.
    pub measurements: usize,
}

impl OdSolution {
    /// The 6 × 6 covariance of position and velocity.
    pub fn orbit_covariance(&self) -> Matrix6<f64> {
        Matrix6::from_fn(|i, j| self.covariance[(i, j)])
    }
}

/// Why an orbit determination failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OdError {
    /// Fewer scalar measurements than unknowns.
    #[error("{measurements} scalar measurements for {unknowns} unknowns")]
    TooFewMeasurements {
        /// Scalar measurements (three per [`Measurement`]).
        measurements: usize,
        /// Unknowns.
        unknowns: usize,
    },
    /// The iteration did not converge.
    #[error(
        "no convergence after {iterations} iterations (last position correction {correction_m} m)"
    )]
    Diverged {
        /// Iterations taken.
        iterations: usize,
        /// The last position correction (m).
        correction_m: f64,
    },
    /// The normal matrix is not positive definite.
    #[error("the normal matrix is singular")]
    Singular,
}

/// The radial, along-track, cross-track frame of `(r, v)`: rows R, T, N.
pub fn rtn_frame(r: &Vector3<f64>, v: &Vector3<f64>) -> Matrix3<f64> {
    let rr = r.normalize();
    let n = r.cross(v).normalize();
    let t = n.cross(&rr);
    Matrix3::from_rows(&[rr.transpose(), t.transpose(), n.transpose()])
}

/// The solution's position error from the truth `(r_true, v_true)` at its epoch, in the
/// truth's radial, along-track, cross-track frame (m).
pub fn position_error_rtn(
    sol: &OdSolution,
    r_true: &Vector3<f64>,
    v_true: &Vector3<f64>,
) -> [f64; 3] {
    (rtn_frame(r_true, v_true) * (sol.r - r_true)).into()
}

/// The 1σ of the solution's position covariance along radial, along-track and cross-track of
/// `(r_true, v_true)` (m).
pub fn position_sigma_rtn(
    sol: &OdSolution,
    r_true: &Vector3<f64>,
    v_true: &Vector3<f64>,
) -> [f64; 3] {
    let c = rtn_frame(r_true, v_true);
    let p = sol.orbit_covariance().fixed_view::<3, 3>(0, 0).into_owned();
    let q = c * p * c.transpose();
    [q[(0, 0)].sqrt(), q[(1, 1)].sqrt(), q[(2, 2)].sqrt()]
}

/// The 6-dof NEES of position and velocity, `eᵀ P⁻¹ e` (NaN when the orbit covariance is
/// singular).
pub fn orbit_nees(sol: &OdSolution, r_true: &Vector3<f64>, v_true: &Vector3<f64>) -> f64 {
    let dr = sol.r - r_true;
    let dv = sol.v - v_true;
    let e = Vector6::new(dr.x, dr.y, dr.z, dv.x, dv.y, dv.z);
    match sol.orbit_covariance().cholesky() {
        Some(ch) => e.dot(&ch.solve(&e)),
        None => f64::NAN,
    }
}

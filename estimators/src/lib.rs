//! Navigation in the loop (docs/navigation.md): what the spacecraft knows of its own state,
//! between the measurements of the truth and the controller.
//!
//! - [`config`]: the `[navigation]` table (sensors, estimator, gate, tightened bounds);
//! - [`estimator`]: the [`Estimator`] role; [`registered`], what an estimator that
//!   configuration can choose implements and is built from; [`registry`], one line per
//!   estimator: [`perfect`], [`raw`], [`kalman`], [`ekf`];
//! - [`process`]: the filter's process noise, derived from the error budget;
//! - [`attitude`]: the attitude filter of the inner loop (star tracker and gyro);
//! - [`nees`]: the consistency test of a run;
//! - [`od`]: ground tracking and orbit determination from an arc of its measurements.
//!
//! # Example
//!
//! The `raw` estimator, built through the registry as `navigation.estimator = "raw"` selects
//! it, hands the controller the latest position fix and the star tracker's reading as they
//! are, every other state exact, with the sensors' variances as its covariance:
//!
//! ```
//! use geokeep_estimators::{build, BuildContext, Estimator, EstimatorKind, NavigationConfig, Onboard};
//! use geokeep_estimators::process::ProcessNoise;
//! use geokeep_model::attitude::AttitudeLoopConfig;
//! use geokeep_model::error::Checked;
//! use geokeep_model::forces::PerturbationConfig;
//! use geokeep_model::linear::{idx, LinearModel, StateVector};
//! use geokeep_model::truth::{IntegratorConfig, TruthModel};
//! use nalgebra::{Matrix3, Vector3};
//!
//! let truth = TruthModel::at_epoch(
//!     "2017-01-01T00:00:00Z",
//!     86_400.0,
//!     &PerturbationConfig::default(),
//!     &AttitudeLoopConfig::default(),
//!     &IntegratorConfig::default(),
//! )?;
//! let linear = LinearModel::new(&truth, 3600.0)?;
//! let nav = NavigationConfig {
//!     estimator: EstimatorKind::parse("raw")?,
//!     position_sigma_m: [10.0, 30.0, 10.0],
//!     ..NavigationConfig::default()
//! };
//! let ctx = BuildContext {
//!     step: &linear,
//!     substeps: 1,
//!     steps_per_period: 1,
//!     steps_per_fix: 1,
//!     nav: Checked::new_ref(&nav, "navigation")?,
//!     process: ProcessNoise::default(),
//! };
//! let mut raw = build(&ctx)?;
//! assert_eq!(raw.name(), "raw");
//!
//! let mut exact = StateVector::zeros();
//! exact[idx::DR] = 120.0;
//! exact[idx::DV + 1] = -0.01;
//! raw.init(&exact);
//! let fix = Vector3::new(131.0, -24.0, 3.5);
//! raw.fix(&fix);
//! let onboard = Onboard {
//!     x: exact,
//!     attitude_covariance: Matrix3::zeros(),
//!     rate_covariance: Matrix3::zeros(),
//!     star_tracker: Vector3::new(1e-5, -2e-5, 0.0),
//! };
//! let est = raw.control_step(&onboard, &exact);
//!
//! // The fix and the star tracker as they are, the velocity exact.
//! assert_eq!(est.x.fixed_rows::<3>(idx::DR), fix);
//! assert_eq!(est.x.fixed_rows::<3>(idx::DTHETA), onboard.star_tracker);
//! assert_eq!(est.x[idx::DV + 1], -0.01);
//! // σ² of the fixes on δr_h.
//! let p = est.covariance.expect("raw reports the sensors' covariance");
//! assert_eq!((p[(idx::DR, idx::DR)], p[(idx::DR + 1, idx::DR + 1)]), (100.0, 900.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod attitude;
pub mod config;
pub mod ekf;
pub mod estimator;
pub mod kalman;
pub mod nees;
pub mod od;
pub mod perfect;
pub mod process;
pub mod raw;
pub mod registered;
pub mod registry;

pub use config::{EstimatorKind, NavigationConfig};
pub use estimator::{Estimate, Estimator, FixOutcome, Onboard};
pub use registered::{BuildContext, EstimatorError};
pub use registry::build;

//! Navigation in the loop (docs/navigation.md): what the spacecraft knows of its own state,
//! between the measurements of the truth and the controller.
//!
//! - [`config`]: the `[navigation]` table (sensors, estimator, gate, tightened bounds);
//! - [`estimator`]: the [`Estimator`] role, and [`registry`], one line per estimator:
//!   [`perfect`], [`raw`], [`kalman`], [`ekf`];
//! - [`process`]: the filter's process noise, derived from the error budget;
//! - [`attitude`]: the attitude filter of the inner loop (star tracker and gyro);
//! - [`nees`]: the consistency test of a run.

pub mod attitude;
pub mod config;
pub mod ekf;
pub mod estimator;
pub mod kalman;
pub mod nees;
pub mod perfect;
pub mod process;
pub mod raw;
pub mod registry;

pub use config::NavigationConfig;
pub use estimator::{Estimate, Estimator, FixOutcome, Onboard};
pub use registry::{build, BuildContext, EstimatorError, EstimatorKind};

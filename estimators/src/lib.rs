//! Navigation in the loop (docs/navigation.md): what the spacecraft knows of its own state,
//! between the measurements of the truth and the controller.
//!
//! - [`config`]: the `[navigation]` table (sensors, estimator, gate, tightened bounds);
//! - [`estimator`]: the [`Estimator`] role; [`registered`], what an estimator that
//!   configuration can choose implements and is built from; [`registry`], one line per
//!   estimator: [`perfect`], [`raw`], [`kalman`], [`ekf`];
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
pub mod registered;
pub mod registry;

pub use config::{EstimatorKind, NavigationConfig};
pub use estimator::{Estimate, Estimator, FixOutcome, Onboard};
pub use registered::{BuildContext, EstimatorError};
pub use registry::build;

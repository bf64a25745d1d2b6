//! What an estimator that configuration can choose implements ([`Registered`]), what it is
//! built from ([`BuildContext`]) and why that can fail ([`EstimatorError`]). The estimators
//! import these; the registry ([`crate::registry`]) lists the estimators and imports them in
//! turn.

use crate::config::NavigationConfig;
use crate::estimator::Estimator;
use crate::process::ProcessNoise;
use geokeep_model::error::Checked;
use geokeep_model::linear::LinearModel;
use thiserror::Error;

/// Why an estimator could not be built.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum EstimatorError {
    /// The filter's steady state could not be found.
    #[error("the {estimator} estimator: {why}")]
    Build {
        /// The estimator's name.
        estimator: &'static str,
        /// What went wrong.
        why: String,
    },
}

/// What every estimator is built from.
#[derive(Debug, Clone)]
pub struct BuildContext<'a> {
    /// The linear model of the filter's step `h` (eq. 7 discretised over `h`).
    pub step: &'a LinearModel,
    /// Number of equal sub-steps of a step over which the commanded input is averaged.
    pub substeps: usize,
    /// Filter steps per control period.
    pub steps_per_period: usize,
    /// Filter steps between position fixes.
    pub steps_per_fix: usize,
    /// The `[navigation]` table.
    pub nav: Checked<&'a NavigationConfig>,
    /// The process noise the filter is told (derived from the error budget).
    pub process: ProcessNoise,
}

/// An estimator that configuration can choose.
pub trait Registered: Estimator + Sized + 'static {
    /// The name in configuration files and outputs (`"kalman"`).
    const NAME: &'static str;
    /// One line for help texts.
    const HELP: &'static str;

    /// Builds the estimator.
    fn build(ctx: &BuildContext<'_>) -> Result<Self, EstimatorError>;
}

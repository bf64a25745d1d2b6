//! Why a closed loop stopped early: bugs and bad input (solver outcomes are data).

use geokeep_controllers::controller::ControllerError;
use geokeep_quantizers::QuantizerError;
use thiserror::Error;

/// Why a simulation stopped early (bugs and bad input; solver outcomes are data).
#[derive(Debug, Error)]
pub enum SimulationError {
    /// The controller failed.
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
    /// The quantizer failed.
    #[error("quantizer: {0}")]
    Quantizer(#[from] QuantizerError),
    /// A controller's own firing schedule is malformed.
    #[error("the controller's firing schedule for the period at t = {t} s: {why}")]
    BadSchedule {
        /// Start of the period (s).
        t: f64,
        /// What is wrong.
        why: String,
    },
    /// The truth left the domain where the run means anything.
    #[error("the truth state became non-finite at t = {0} s")]
    NonFinite(f64),
    /// A fleet that cannot be flown.
    #[error("fleet: {0}")]
    Fleet(String),
    /// The orbit determination failed at a contact.
    #[error("orbit determination: {0}")]
    OrbitDetermination(#[from] geokeep_estimators::od::OdError),
    /// The estimator could not be built.
    #[error("navigation: {0}")]
    Navigation(#[from] geokeep_estimators::EstimatorError),
    /// A controller put in between two periods needs a longer forecast than the loop keeps.
    #[error(
        "the {controller} controller needs a forecast of {needed} steps, the loop keeps \
         {available}"
    )]
    Horizon {
        /// The controller's name.
        controller: String,
        /// Steps it needs.
        needed: usize,
        /// Steps the loop's forecast holds (its first controller's horizon).
        available: usize,
    },
    /// A period was asked of a loop that has run them all.
    #[error("the run ended at t = {0} s: no period is left to step")]
    Finished(f64),
    /// An error injected by `faults.error_at_hour` (a testing aid, [`crate::faults`]).
    #[error("injected fault at simulated hour {0} (faults.error_at_hour)")]
    InjectedFault(f64),
    /// A stop was requested ([`crate::interrupt`]; Ctrl-C in the Python package).
    #[error("interrupted at t = {0} s")]
    Interrupted(f64),
}

//! A request to stop every run in the process, as SIGINT is a request to the process: the
//! Python package sets it when the user presses Ctrl-C while Rust works with the interpreter
//! released, and every run loop ([`crate::ClosedLoop::run`], the ground's and the fleet's)
//! checks it between control periods and stops with [`crate::SimulationError::Interrupted`].
//!
//! The flag is process-wide because the signal is: two runs in two threads of one process are
//! both stopped. [`clear`] it before starting work that may be interrupted.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every run in the process to stop at its next control period.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Withdraws the request.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}

/// `Err(Interrupted { t })` when a stop was requested.
pub(crate) fn check(t: f64) -> Result<(), crate::SimulationError> {
    if requested() {
        return Err(crate::SimulationError::Interrupted(t));
    }
    Ok(())
}

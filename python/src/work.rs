//! Rust work with the interpreter released: it runs on a worker thread while the calling
//! thread wakes every 50 ms to move the progress bar and to check for Ctrl-C. A
//! `KeyboardInterrupt` (or an exception from the progress callback) asks every run loop to
//! stop at its next control period ([`geokeep_sim::interrupt`]); the work then returns and the
//! exception is raised.

use pyo3::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

/// Progress shared with the worker: a fraction in [0, 1], as f64 bits.
#[derive(Default)]
pub struct Fraction(AtomicU64);

impl Fraction {
    /// Sets the fraction done.
    pub fn set(&self, f: f64) {
        self.0.store(f.clamp(0.0, 1.0).to_bits(), Ordering::Relaxed);
    }

    /// The fraction done.
    pub fn get(&self) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// Runs `work` on a worker thread with the interpreter released; `progress(fraction)` (a
/// Python callable) is called from this thread as the work goes on and once at the end.
/// Returns the work's result, or the `KeyboardInterrupt` (or the progress callback's
/// exception) that stopped it.
pub fn run_released<T: Send>(
    py: Python<'_>,
    progress: Option<Py<PyAny>>,
    fraction: &Fraction,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    geokeep_sim::interrupt::clear();
    let mut stopped: Option<PyErr> = None;
    let poll = |stopped: &mut Option<PyErr>| {
        Python::attach(|py| {
            if stopped.is_some() {
                return;
            }
            let result = py.check_signals().and_then(|()| match &progress {
                Some(cb) => cb.bind(py).call1((fraction.get(),)).map(drop),
                None => Ok(()),
            });
            if let Err(e) = result {
                geokeep_sim::interrupt::request();
                *stopped = Some(e);
            }
        })
    };
    let joined = py.detach(|| {
        std::thread::scope(|s| {
            let caller = std::thread::current();
            let handle = s.spawn(move || {
                // The worker's thread state lives for the whole work (attached once, then
                // released): a Python role's calls then only take the interpreter's lock,
                // instead of making and dropping a thread state each control period.
                let out = Python::attach(|py| py.detach(work));
                caller.unpark();
                out
            });
            while !handle.is_finished() {
                std::thread::park_timeout(Duration::from_millis(50));
                if !handle.is_finished() {
                    poll(&mut stopped);
                }
            }
            let joined = handle.join();
            if stopped.is_none() && joined.is_ok() {
                fraction.set(1.0);
                poll(&mut stopped);
            }
            joined
        })
    });
    geokeep_sim::interrupt::clear();
    if let Some(e) = stopped {
        return Err(e);
    }
    joined.map_err(|payload| crate::errors::panicked(payload.as_ref()))
}

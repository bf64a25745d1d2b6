//! The package's exceptions (defined in Python, `geokeep/_errors.py`, so that `ConfigError` is
//! also a `ValueError`), raised from Rust.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

fn raise<'py, A>(py: Python<'py>, class: &str, args: A) -> PyErr
where
    A: pyo3::call::PyCallArgs<'py>,
{
    let made = py
        .import("geokeep._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1(args));
    match made {
        Ok(exc) => PyErr::from_value(exc),
        Err(e) => e,
    }
}

/// `geokeep.ConfigError(message, field, value)`.
pub fn config_error(
    py: Python<'_>,
    message: &str,
    field: Option<&str>,
    value: Option<&str>,
) -> PyErr {
    raise(py, "ConfigError", (message, field, value))
}

/// `geokeep.GeokeepError(message)`: a run, grid or export that failed.
pub fn geokeep_error(py: Python<'_>, message: &str) -> PyErr {
    raise(py, "GeokeepError", (message,))
}

/// The error and its causes, each stated once (as the command line prints them).
pub fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = String::new();
    let mut cause: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cause {
        let text = c.to_string();
        if !out.contains(&text) {
            if !out.is_empty() {
                out.push_str(": ");
            }
            out.push_str(&text);
        }
        cause = c.source();
    }
    out
}

/// A worker thread that panicked.
pub fn panicked(payload: &(dyn std::any::Any + Send)) -> PyErr {
    let what = payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".into());
    PyRuntimeError::new_err(format!("geokeep panicked: {what}"))
}

//! `geokeep._geokeep`: the native module of the `geokeep` Python package (docs/python.md).
//!
//! One function per command of the command line, on the same library code, so that a run
//! from Python writes the same files as `geokeep run`. The package's Python layer
//! (`python/geokeep/__init__.py`) turns their JSON and CSV into dicts, NumPy arrays and pandas
//! DataFrames. Every function releases the interpreter while Rust works ([`work`]), and a
//! controller or a quantizer may be a Python object ([`roles`]).

mod config;
mod errors;
mod roles;
mod work;

use config::PyConfig;
use geokeep_experiments::config::CheckedConfig;
use geokeep_experiments::run::{run_with, Parts, RunError};
use geokeep_experiments::summary::Summary;
use geokeep_sim::{Protocol, RunOutput};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use roles::{Failures, PyController, PyQuantizer};
use std::path::PathBuf;
use std::sync::Arc;
use work::{run_released, Fraction};

/// The span of a run: `days` simulated, the last `scored_days` scored (default: the paper's
/// 365 of 425, or that fraction of a shorter run), checked as the command line checks them.
fn protocol(days: f64, scored_days: Option<f64>) -> PyResult<Protocol> {
    if !(days.is_finite() && days > 0.0) {
        return Err(PyValueError::new_err(format!("days = {days}: must be > 0")));
    }
    let Some(scored) = scored_days else {
        return Ok(Protocol::scored_by_default(days));
    };
    if !(scored.is_finite() && scored > 0.0) {
        return Err(PyValueError::new_err(format!(
            "scored_days = {scored}: must be > 0"
        )));
    }
    if scored > days {
        return Err(PyValueError::new_err(format!(
            "scored_days = {scored}: must not exceed days = {days}"
        )));
    }
    Ok(Protocol {
        days,
        scored_days: scored,
    })
}

/// A finished run in memory: its configuration, summary and output.
#[pyclass(frozen, name = "RunResult", module = "geokeep._geokeep")]
pub struct PyRun {
    cfg: CheckedConfig,
    summary: Summary,
    out: RunOutput,
}

#[pymethods]
impl PyRun {
    /// `summary.json`'s text.
    fn summary_json(&self) -> String {
        serde_json::to_string_pretty(&self.summary).expect("a summary serialises")
    }

    /// `timeseries.csv`'s bytes.
    fn timeseries_csv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let mut buf = Vec::new();
        geokeep_sim::timeseries::write(&mut buf, &self.out.periods)?;
        Ok(PyBytes::new(py, &buf))
    }

    /// `firings.csv`'s bytes.
    fn firings_csv<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let mut buf = Vec::new();
        geokeep_sim::firings::write(&mut buf, &self.out.firings)?;
        Ok(PyBytes::new(py, &buf))
    }

    /// Writes the run's files and report into `out`, as `geokeep run --out` does.
    fn write(&self, py: Python<'_>, out: PathBuf) -> PyResult<()> {
        let written = py.detach(|| -> Result<(), String> {
            geokeep_experiments::run::write_outputs(&out, &self.cfg, &self.summary, &self.out)
                .map_err(|e| errors::chain(&e))?;
            let run = geokeep_report::run::CaseRun::from_written(
                self.summary.clone(),
                &self.out,
                self.cfg.clone().into_inner(),
                &out,
            )
            .map_err(|e| errors::chain(&e))?;
            geokeep_report::run::write_run_report(&out, run).map_err(|e| errors::chain(&e))?;
            Ok(())
        });
        written.map_err(|e| errors::geokeep_error(py, &e))
    }

    /// The run's configuration.
    fn config(&self) -> PyConfig {
        PyConfig {
            inner: self.cfg.clone(),
        }
    }
}

/// One closed-loop run of `config` (`geokeep run`). `controller` and `quantizer` are Python
/// objects that replace the configured ones (kinds are set in the configuration).
#[pyfunction]
#[pyo3(signature = (config, days, scored_days=None, controller=None, quantizer=None, progress=None))]
fn run(
    py: Python<'_>,
    config: &PyConfig,
    days: f64,
    scored_days: Option<f64>,
    controller: Option<&Bound<'_, PyAny>>,
    quantizer: Option<&Bound<'_, PyAny>>,
    progress: Option<Py<PyAny>>,
) -> PyResult<PyRun> {
    let protocol = protocol(days, scored_days)?;
    let cfg = config.inner.clone();
    if cfg.fleet.is_some() {
        return Err(errors::geokeep_error(
            py,
            "fleet: geokeep.run flies one satellite; a [fleet] configuration runs with the \
             command line (geokeep run --config ...)",
        ));
    }
    let failures: Failures = Arc::default();
    let controller = controller
        .map(|c| PyController::new(c, cfg.controller.dt_s, failures.clone()))
        .transpose()?;
    let quantizer = quantizer
        .map(|q| PyQuantizer::new(q, failures.clone()))
        .transpose()?;
    let fraction = Fraction::default();
    let result = run_released(py, progress, &fraction, || {
        let mut parts = Parts::default();
        if let Some(c) = controller {
            parts.controller = Some(Box::new(move |_| Ok(Box::new(c))));
        }
        if let Some(q) = quantizer {
            parts.quantizer = Some(Box::new(move |g| Ok(Box::new(q.for_geometry(g)))));
        }
        run_with(&cfg, protocol, parts, |f| fraction.set(f))
    })?;
    match result {
        Ok((summary, out)) => Ok(PyRun { cfg, summary, out }),
        Err(e) => {
            let failure = failures.lock().unwrap_or_else(|p| p.into_inner()).take();
            if let Some(f) = failure {
                return Err(roles::reraise(py, f));
            }
            Err(match &e {
                RunError::Config(c) => {
                    let (field, value) = config::config_field(c);
                    errors::config_error(py, &e.to_string(), Some(&field), Some(&value))
                }
                _ => errors::geokeep_error(py, &errors::chain(&e)),
            })
        }
    }
}

/// Runs the grid of the spec `text` into `out` (`geokeep grid run` then `grid merge`):
/// resumable, finished cells are skipped. `spec_dir` is where a relative `base_config` is
/// found. Returns the path of `grid.csv`.
#[pyfunction]
#[pyo3(signature = (text, origin, spec_dir, out, jobs=None, progress=None))]
fn grid(
    py: Python<'_>,
    text: &str,
    origin: PathBuf,
    spec_dir: PathBuf,
    out: PathBuf,
    jobs: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<String> {
    use geokeep_experiments::grid::{run::default_jobs, run_grid, Grid, GridEvent, GridSpec};
    use std::sync::atomic::{AtomicU64, Ordering};
    let grid = GridSpec::from_toml_str(text, &origin)
        .and_then(|spec| Grid::resolve(spec, &spec_dir))
        .map_err(|e| errors::config_error(py, &errors::chain(&e), None, None))?;
    if jobs == Some(0) {
        return Err(PyValueError::new_err("jobs = 0: must be ≥ 1"));
    }
    let jobs = jobs.unwrap_or_else(|| default_jobs(|n| std::env::var(n).ok()));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| errors::geokeep_error(py, &format!("starting the worker threads: {e}")))?;
    let total = 1000 * grid.cells.len().max(1) as u64;
    let done = AtomicU64::new(0);
    let fraction = Fraction::default();
    let events = |e: GridEvent<'_>| {
        if let GridEvent::Progress { per_mille } = e {
            let now = done.fetch_add(per_mille, Ordering::Relaxed) + per_mille;
            fraction.set(now as f64 / total as f64);
        }
    };
    let ran = run_released(py, progress, &fraction, || {
        pool.install(|| run_grid(&grid, &out, geokeep_experiments::grid::Shard::All, &events))
    })?
    .map_err(|e| errors::geokeep_error(py, &errors::chain(&e)))?;
    let merged = py
        .detach(|| {
            let merged = geokeep_experiments::grid::merge(&out).map_err(|e| errors::chain(&e))?;
            geokeep_report::grid::write_grid_report(&out, &merged.status, &merged.rows)
                .map_err(|e| errors::chain(&e))?;
            Ok::<_, String>(merged)
        })
        .map_err(|e| errors::geokeep_error(py, &e))?;
    let failed = ran.failed();
    if failed > 0 {
        return Err(errors::geokeep_error(
            py,
            &format!(
                "{failed} of {} cells failed (see their error.txt under {}; grid.csv has \
                 their error column)",
                ran.outcomes.len(),
                out.join("cells").display()
            ),
        ));
    }
    Ok(merged.csv.display().to_string())
}

/// Reproduces the paper into `out` (`geokeep reproduce`): its cases in parallel and
/// `report.md`. Returns the report's path and each case's summary (JSON) or error.
#[pyfunction]
#[pyo3(signature = (config, out, days, scored_days=None, cases=None, jobs=None, progress=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn reproduce(
    py: Python<'_>,
    config: &PyConfig,
    out: PathBuf,
    days: f64,
    scored_days: Option<f64>,
    cases: Option<Vec<String>>,
    jobs: Option<usize>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(
    String,
    f64,
    Vec<(String, Option<String>, Option<String>, f64)>,
)> {
    use geokeep_experiments::reproduce::{paper_cases, reproduce, select_cases};
    let protocol = protocol(days, scored_days)?;
    let base = config.inner.clone().into_inner();
    let cases = select_cases(paper_cases(&base), &cases.unwrap_or_default())
        .map_err(|e| errors::config_error(py, &e.to_string(), Some("cases"), None))?;
    if jobs == Some(0) {
        return Err(PyValueError::new_err("jobs = 0: must be ≥ 1"));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| errors::geokeep_error(py, &format!("starting the worker threads: {e}")))?;
    let shares: Vec<Fraction> = cases.iter().map(|_| Fraction::default()).collect();
    let fraction = Fraction::default();
    let each = |i: usize, f: f64| {
        shares[i].set(f);
        let sum: f64 = shares.iter().map(Fraction::get).sum();
        fraction.set(sum / shares.len() as f64);
    };
    let rep = run_released(py, progress, &fraction, || {
        pool.install(|| reproduce(&out, &cases, protocol, &each))
    })?
    .map_err(|e| errors::geokeep_error(py, &errors::chain(&e)))?;
    let report = py
        .detach(|| geokeep_report::reproduction::write_reproduction_report(&out, &rep))
        .map_err(|e| errors::geokeep_error(py, &errors::chain(&e)))?;
    let outcomes = rep
        .cases
        .iter()
        .map(|o| {
            let summary = o
                .summary
                .as_ref()
                .map(|s| serde_json::to_string(s).expect("a summary serialises"));
            (o.name.clone(), summary, o.error.clone(), o.wall_time_s)
        })
        .collect();
    Ok((report.display().to_string(), rep.wall_time_s, outcomes))
}

/// `geokeep model export`'s JSON: the linear model (eq. 7), the MPC weights (eq. 10), the DARE
/// solution and the LQR gain.
#[pyfunction]
fn model_export(py: Python<'_>, config: &PyConfig) -> PyResult<String> {
    use geokeep_experiments::scenario::Scenario;
    let cfg = &config.inner;
    let v = py
        .detach(|| {
            let sc = Scenario::new(cfg, 2.0 * geokeep_model::constants::DAY_S);
            geokeep_experiments::export::try_model_export(
                &sc,
                &cfg.controller.weights,
                cfg.controller.dt_s,
            )
        })
        .map_err(|e| errors::geokeep_error(py, &errors::chain(&e)))?;
    Ok(v.to_string())
}

/// `geokeep qp-sample`'s QPs (or, with `milp`, MIQPs) as JSON texts, one per control period.
#[pyfunction]
#[pyo3(signature = (config, count, milp=false))]
fn qp_samples(
    py: Python<'_>,
    config: &PyConfig,
    count: usize,
    milp: bool,
) -> PyResult<Vec<String>> {
    let cfg = &config.inner;
    if count == 0 {
        return Err(PyValueError::new_err("count = 0: must be ≥ 1"));
    }
    if !milp && cfg.controller.qp_mpc.magnitude_cone {
        return Err(errors::config_error(
            py,
            "controller.qp_mpc.magnitude_cone = true: qp_samples writes QPs without cones",
            Some("controller.qp_mpc.magnitude_cone"),
            Some("true"),
        ));
    }
    let sampled = py.detach(|| {
        let mut texts = Vec::with_capacity(count);
        let result = if milp {
            geokeep_experiments::qp_sample::sample_miqps(cfg, count, |_, qp| {
                texts.push(serde_json::to_string(&qp).map_err(std::io::Error::other)?);
                Ok(())
            })
        } else {
            geokeep_experiments::qp_sample::sample_qps(cfg, count, |_, qp| {
                texts.push(serde_json::to_string(&qp).map_err(std::io::Error::other)?);
                Ok(())
            })
        };
        result.map(|()| texts)
    });
    sampled.map_err(|e| errors::geokeep_error(py, &errors::chain(&e)))
}

/// `geokeep ephemeris`'s JSON at `epoch` (ISO 8601 UTC).
#[pyfunction]
fn ephemeris(epoch: &str) -> PyResult<String> {
    let e = geokeep_model::time::parse_utc(epoch)
        .map_err(|e| PyValueError::new_err(format!("epoch = {epoch:?}: {e}")))?;
    Ok(geokeep_experiments::export::ephemeris_export(&e).to_string())
}

/// The time (ns) of each of `periods` calls of a Python controller's `step` (or a quantizer's
/// `quantize`) as the closed loop makes them: the interpreter attached, the context built, the
/// method called and its answer read, on the paper's horizon (15 steps of forecast). For the
/// overhead bench (python/benches/overhead.py).
#[pyfunction]
#[pyo3(signature = (controller=None, quantizer=None, periods=10_000))]
fn bench_roles(
    py: Python<'_>,
    controller: Option<&Bound<'_, PyAny>>,
    quantizer: Option<&Bound<'_, PyAny>>,
    periods: usize,
) -> PyResult<Vec<f64>> {
    use geokeep_controllers::controller::{Controller, StepContext};
    use geokeep_model::linear::{InputVector, StateVector};
    use geokeep_quantizers::Quantizer;
    let failures: Failures = Arc::default();
    let dt = 3600.0;
    let x = StateVector::from_fn(|i, _| 1e-3 * (i as f64 + 1.0));
    let forcing = vec![StateVector::from_fn(|i, _| 1e-6 * i as f64); 15];
    let u = InputVector::from_fn(|i, _| 0.01 * (i % 4) as f64);
    let geometry = geokeep_model::spacecraft::Geometry::new(&Default::default());
    let mut c = controller
        .map(|c| PyController::new(c, dt, failures.clone()))
        .transpose()?;
    let mut q = quantizer
        .map(|q| PyQuantizer::new(q, failures.clone()).map(|q| q.for_geometry(&geometry)))
        .transpose()?;
    let times = py.detach(|| {
        let mut times = Vec::with_capacity(periods);
        for k in 0..periods {
            let t = k as f64 * dt;
            let start = std::time::Instant::now();
            if let Some(c) = c.as_mut() {
                let ctx = StepContext {
                    t,
                    x: &x,
                    forcing: &forcing,
                    operations: None,
                    keep_out: None,
                };
                if k == 0 {
                    c.init(&ctx).map_err(|e| e.to_string())?;
                }
                c.step(&ctx).map_err(|e| e.to_string())?;
            }
            if let Some(q) = q.as_mut() {
                q.schedule(&u, t, dt).map_err(|e| e.to_string())?;
            }
            times.push(start.elapsed().as_nanos() as f64);
        }
        Ok::<_, String>(times)
    });
    match times {
        Ok(t) => Ok(t),
        Err(e) => {
            let failure = failures.lock().unwrap_or_else(|p| p.into_inner()).take();
            Err(failure.map_or_else(|| errors::geokeep_error(py, &e), |f| roles::reraise(py, f)))
        }
    }
}

/// A dict as TOML text (a grid spec given as a dict).
#[pyfunction]
fn to_toml_text(value: &Bound<'_, PyAny>) -> PyResult<String> {
    let v = config::to_toml(value, "")?;
    toml::to_string(&v).map_err(|e| PyValueError::new_err(format!("not TOML: {e}")))
}

/// The built-in scenarios, the registered controllers and quantizers.
#[pyfunction]
fn names() -> (Vec<String>, Vec<String>, Vec<String>) {
    use geokeep_experiments::config::{ControllerKind, SCENARIOS};
    use geokeep_quantizers::QuantizerKind;
    (
        SCENARIOS.iter().map(|s| s.to_string()).collect(),
        ControllerKind::ALL
            .iter()
            .map(|k| k.as_str().to_string())
            .collect(),
        QuantizerKind::ALL
            .iter()
            .map(|k| k.as_str().to_string())
            .collect(),
    )
}

#[pymodule]
fn _geokeep(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(config::resolve_config, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(grid, m)?)?;
    m.add_function(wrap_pyfunction!(reproduce, m)?)?;
    m.add_function(wrap_pyfunction!(model_export, m)?)?;
    m.add_function(wrap_pyfunction!(qp_samples, m)?)?;
    m.add_function(wrap_pyfunction!(ephemeris, m)?)?;
    m.add_function(wrap_pyfunction!(names, m)?)?;
    m.add_function(wrap_pyfunction!(to_toml_text, m)?)?;
    m.add_function(wrap_pyfunction!(bench_roles, m)?)?;
    m.add_class::<PyConfig>()?;
    m.add_class::<PyRun>()?;
    m.add_class::<roles::PyStepContext>()?;
    m.add_class::<roles::PyQuantizerContext>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

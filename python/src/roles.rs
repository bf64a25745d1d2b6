//! Controllers and quantizers written in Python, in the Rust closed loop.
//!
//! - A controller is an object with `step(ctx) -> u`: `ctx` is a [`PyStepContext`] (the Rust
//!   `StepContext` as floats and NumPy arrays), `u` the 8 inputs `[sin γ_i f_i, cos γ_i f_i]`
//!   of eq. 7 (N). Optional: `init(ctx)` before the first step, `name` (default: its class's
//!   name) and `horizon`, the forecast steps `ctx.forcing` must hold (default 0).
//! - A quantizer is an object with `quantize(plan, ctx) -> firings`: `plan` is the commanded
//!   `u` (8), `ctx` a [`PyQuantizerContext`], and `firings` rows `(thruster, t_on, t_off,
//!   gamma[, thrust])` (or dicts with those keys) within the period; or `(firings, stats)`
//!   with `stats` a dict of the quantizer statistics (`magnitude_limited`, `overflowed`,
//!   `below_min_on_time`, `fallback`). Optional: `init(ctx)` before the first period, `name`.
//!
//! The interpreter is attached for each call only. An exception raised in the Python code
//! stops the run; it is kept, with the period it was raised in, and raised again as itself
//! by the function that started the run ([`Failures`]).

use geokeep_controllers::controller::{
    Command, Controller, ControllerError, SolveStats, SolveStatus, StepContext,
};
use geokeep_controllers::keep_out::KEEP_OUT_DIRECTIONS;
use geokeep_model::linear::{InputVector, NU, NX};
use geokeep_model::operations::PlanningContext;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::Firing;
use geokeep_quantizers::{FiringSchedule, Quantized, Quantizer, QuantizerError, QuantizerStats};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// An exception raised by a Python role, and where.
pub struct Failure {
    /// The exception.
    pub error: PyErr,
    /// `PyLqr.step in control period 17 (t = 61200 s)`.
    pub place: String,
    /// The control period (from 0).
    pub period: usize,
}

/// The first exception raised by a run's Python roles.
pub type Failures = Arc<Mutex<Option<Failure>>>;

/// The role's name: its `name` attribute, or its class's name.
fn role_name(obj: &Bound<'_, PyAny>) -> PyResult<String> {
    match obj.getattr_opt("name")? {
        Some(n) if !n.is_callable() => n.extract(),
        _ => Ok(obj.get_type().name()?.to_string()),
    }
}

/// Checks that `obj` has the method `method`.
fn require(obj: &Bound<'_, PyAny>, method: &str, role: &str) -> PyResult<()> {
    match obj.getattr_opt(method)? {
        Some(m) if m.is_callable() => Ok(()),
        _ => Err(PyTypeError::new_err(format!(
            "{role}= takes a registered kind (str) or an object with a {method}() method; \
             {} has none",
            obj.repr()?
        ))),
    }
}

fn has_method(obj: &Bound<'_, PyAny>, method: &str) -> PyResult<bool> {
    Ok(obj.getattr_opt(method)?.is_some_and(|m| m.is_callable()))
}

/// The period index of a period starting at `t`.
fn period_of(t: f64, dt: f64) -> usize {
    (t / dt).round().max(0.0) as usize
}

/// Keeps the first failure and says where it happened.
fn keep(failures: &Failures, error: PyErr, name: &str, method: &str, t: f64, dt: f64) -> String {
    let period = period_of(t, dt);
    let place = format!("{name}.{method} in control period {period} (t = {t} s)");
    let message = Python::attach(|py| error.value(py).to_string());
    let text = format!("{place} raised: {message}");
    let mut slot = failures.lock().unwrap_or_else(|p| p.into_inner());
    if slot.is_none() {
        *slot = Some(Failure {
            error,
            place,
            period,
        });
    }
    text
}

/// The 8 inputs a role returned (a NumPy array or any sequence of numbers).
fn extract_u(v: &Bound<'_, PyAny>, what: &str) -> PyResult<InputVector> {
    let values: Vec<f64> = match v.extract::<PyReadonlyArray1<'_, f64>>() {
        // Any strides (a slice such as u[::2] of a longer array reads as it is).
        Ok(a) => a.as_array().iter().copied().collect(),
        Err(_) => v.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{what} must be 8 numbers (a NumPy array or a sequence), got {}",
                v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            ))
        })?,
    };
    if values.len() != NU {
        return Err(PyValueError::new_err(format!(
            "{what} has {} values; u has {NU}: [sin γ_i f_i, cos γ_i f_i] for thrusters 0–3",
            values.len()
        )));
    }
    Ok(InputVector::from_column_slice(&values))
}

/// What a Python controller is given each control period: the fields of the Rust
/// `StepContext` (SI units, the linear state of eq. 21).
#[pyclass(frozen, name = "StepContext", module = "geokeep")]
pub struct PyStepContext {
    /// Time of the period's start (s after the epoch).
    #[pyo3(get)]
    t: f64,
    /// The control period Δt (s).
    #[pyo3(get)]
    dt: f64,
    /// The period's index (from 0).
    #[pyo3(get)]
    period: usize,
    x: [f64; NX],
    forcing: Vec<f64>,
    operations: Option<PlanningContext>,
    keep_out: Option<Vec<[f64; KEEP_OUT_DIRECTIONS]>>,
}

impl PyStepContext {
    fn new(ctx: &StepContext<'_>, dt: f64) -> Self {
        let mut x = [0.0; NX];
        x.copy_from_slice(ctx.x.as_slice());
        Self {
            t: ctx.t,
            dt,
            period: period_of(ctx.t, dt),
            x,
            forcing: ctx.forcing.iter().flat_map(|f| f.iter().copied()).collect(),
            operations: ctx.operations.cloned(),
            keep_out: ctx.keep_out.map(|k| k.lower_m.clone()),
        }
    }
}

/// A (rows × cols) array of row-major `values`.
fn matrix<'py>(py: Python<'py>, values: Vec<f64>, cols: usize) -> PyResult<Bound<'py, PyAny>> {
    let rows = values.len() / cols.max(1);
    Ok(PyArray1::from_vec(py, values)
        .reshape([rows, cols])?
        .into_any())
}

#[pymethods]
impl PyStepContext {
    /// The measured linear state x(t) (eq. 21), shape (n,).
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.x)
    }

    /// The forecast forcing of the next periods, one row per step (at least the configured
    /// controller's horizon), shape (steps, n).
    #[getter]
    fn forcing<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        matrix(py, self.forcing.clone(), NX)
    }

    /// The thrusters' operating rules over the horizon, or None for the idealised thruster: a
    /// dict of `usable` (steps, 4), the dwell rules, and each thruster's burn state.
    #[getter]
    fn operations<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(o) = &self.operations else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        let usable: Vec<f64> = o.usable.iter().flat_map(|r| r.iter().copied()).collect();
        d.set_item("usable", matrix(py, usable, N_THRUSTERS)?)?;
        d.set_item("min_on_time_s", o.dwell.min_on_time_s)?;
        d.set_item("min_off_time_s", o.dwell.min_off_time_s)?;
        d.set_item("max_ignitions_per_day", o.dwell.max_ignitions_per_day)?;
        d.set_item("ignition_cost", o.dwell.ignition_cost)?;
        d.set_item("on", o.burns.map(|b| b.on).to_vec())?;
        d.set_item(
            "burn_start_s",
            PyArray1::from_vec(py, o.burns.map(|b| b.burn_start_s).to_vec()),
        )?;
        d.set_item(
            "last_off_s",
            PyArray1::from_vec(py, o.burns.map(|b| b.last_off_s).to_vec()),
        )?;
        d.set_item(
            "ignitions_today",
            o.burns.map(|b| b.ignitions_today).to_vec(),
        )?;
        d.set_item("day_start_s", o.day_start_s)?;
        Ok(Some(d))
    }

    /// A coordinated fleet's keep-out bounds (m), shape (steps, 10), or None.
    #[getter]
    fn keep_out<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.keep_out
            .as_ref()
            .map(|k| {
                let v = k.iter().flat_map(|r| r.iter().copied()).collect();
                matrix(py, v, KEEP_OUT_DIRECTIONS)
            })
            .transpose()
    }

    fn __repr__(&self) -> String {
        format!(
            "StepContext(t={}, period={}, dt={}, forcing steps={})",
            self.t,
            self.period,
            self.dt,
            self.forcing.len() / NX
        )
    }
}

/// A controller written in Python.
pub struct PyController {
    obj: Py<PyAny>,
    name: String,
    horizon: usize,
    has_init: bool,
    dt: f64,
    failures: Failures,
}

impl PyController {
    /// Wraps `obj`, which must have `step`.
    pub fn new(obj: &Bound<'_, PyAny>, dt: f64, failures: Failures) -> PyResult<Self> {
        require(obj, "step", "controller")?;
        let horizon = match obj.getattr_opt("horizon")? {
            Some(h) if !h.is_none() => h.extract().map_err(|_| {
                PyTypeError::new_err("a Python controller's horizon is a number of steps (int)")
            })?,
            _ => 0,
        };
        Ok(Self {
            name: role_name(obj)?,
            horizon,
            has_init: has_method(obj, "init")?,
            obj: obj.clone().unbind(),
            dt,
            failures,
        })
    }

    fn fail(&self, e: PyErr, method: &str, t: f64) -> ControllerError {
        ControllerError::External(keep(&self.failures, e, &self.name, method, t, self.dt))
    }
}

impl Controller for PyController {
    fn name(&self) -> &str {
        &self.name
    }

    fn horizon(&self) -> usize {
        self.horizon
    }

    fn init(&mut self, ctx: &StepContext<'_>) -> Result<(), ControllerError> {
        ctx.check(self.horizon)?;
        if !self.has_init {
            return Ok(());
        }
        Python::attach(|py| {
            let c = Bound::new(py, PyStepContext::new(ctx, self.dt))?;
            self.obj.bind(py).call_method1("init", (c,)).map(drop)
        })
        .map_err(|e| self.fail(e, "init", ctx.t))
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        let t0 = Instant::now();
        let u = Python::attach(|py| {
            let c = Bound::new(py, PyStepContext::new(ctx, self.dt))?;
            let u = self.obj.bind(py).call_method1("step", (c,))?;
            extract_u(&u, "step's u")
        })
        .map_err(|e| self.fail(e, "step", ctx.t))?;
        let stats = SolveStats {
            solve_time: t0.elapsed(),
            ..SolveStats::default()
        };
        Ok(Command::new(u, SolveStatus::Optimal, stats))
    }
}

/// What a Python quantizer is given each control period, with the thruster geometry.
#[pyclass(frozen, name = "QuantizerContext", module = "geokeep")]
pub struct PyQuantizerContext {
    /// Start of the period (s after the epoch).
    #[pyo3(get)]
    t0: f64,
    /// The control period Δt (s).
    #[pyo3(get)]
    dt: f64,
    /// The period's index (from 0).
    #[pyo3(get)]
    period: usize,
    /// Each thruster's thrust when on (N).
    #[pyo3(get)]
    f_max: f64,
    gamma_nominal: [f64; N_THRUSTERS],
}

#[pymethods]
impl PyQuantizerContext {
    /// Each thruster's torque-free gimbal angle (rad), shape (4,): the angle of an idle
    /// thruster.
    #[getter]
    fn gamma_nominal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.gamma_nominal)
    }

    fn __repr__(&self) -> String {
        format!(
            "QuantizerContext(t0={}, period={}, dt={}, f_max={})",
            self.t0, self.period, self.dt, self.f_max
        )
    }
}

/// A quantizer written in Python.
pub struct PyQuantizer {
    obj: Py<PyAny>,
    name: String,
    init_pending: bool,
    f_max: f64,
    gamma_nominal: [f64; N_THRUSTERS],
    failures: Failures,
}

impl PyQuantizer {
    /// Wraps `obj`, which must have `quantize`; [`PyQuantizer::for_geometry`] gives it the
    /// run's thrusters.
    pub fn new(obj: &Bound<'_, PyAny>, failures: Failures) -> PyResult<Self> {
        require(obj, "quantize", "quantizer")?;
        Ok(Self {
            name: role_name(obj)?,
            init_pending: has_method(obj, "init")?,
            obj: obj.clone().unbind(),
            f_max: f64::NAN,
            gamma_nominal: [f64::NAN; N_THRUSTERS],
            failures,
        })
    }

    /// The quantizer for the thrusters of `geometry`.
    pub fn for_geometry(mut self, geometry: &Geometry) -> Self {
        self.f_max = geometry.f_max;
        self.gamma_nominal = geometry.gamma_nominal;
        self
    }
}

/// A float of a firing row.
fn number(v: &Bound<'_, PyAny>, row: usize, field: &str) -> PyResult<f64> {
    v.extract()
        .map_err(|_| PyTypeError::new_err(format!("firing {row}: {field} must be a number")))
}

/// One firing row: `(thruster, t_on, t_off, gamma[, thrust])` or a dict with those keys.
fn firing(row: &Bound<'_, PyAny>, k: usize, f_max: f64) -> PyResult<Firing> {
    let fields: [&str; 5] = ["thruster", "t_on", "t_off", "gamma", "thrust"];
    let mut values: [Option<Bound<'_, PyAny>>; 5] = Default::default();
    if let Ok(d) = row.cast::<PyDict>() {
        for (slot, key) in values.iter_mut().zip(fields) {
            *slot = d.get_item(key)?;
        }
    } else {
        let items: Vec<Bound<'_, PyAny>> = match row.hasattr("tolist")? {
            true => row
                .call_method0("tolist")?
                .try_iter()?
                .collect::<PyResult<_>>()?,
            false => row
                .try_iter()
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "firing {k}: a row (thruster, t_on, t_off, gamma[, thrust]) or a dict"
                    ))
                })?
                .collect::<PyResult<_>>()?,
        };
        if !(4..=5).contains(&items.len()) {
            return Err(PyValueError::new_err(format!(
                "firing {k} has {} values: (thruster, t_on, t_off, gamma[, thrust])",
                items.len()
            )));
        }
        for (slot, item) in values.iter_mut().zip(items) {
            *slot = Some(item);
        }
    }
    let get = |i: usize| {
        values[i]
            .as_ref()
            .ok_or_else(|| PyValueError::new_err(format!("firing {k} has no {}", fields[i])))
    };
    let thruster: usize = get(0)?
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("firing {k}: thruster must be an int 0–3")))?;
    let thrust = match &values[4] {
        Some(v) if !v.is_none() => number(v, k, "thrust")?,
        _ => f_max,
    };
    Ok(Firing {
        thruster,
        t_on: number(get(1)?, k, "t_on")?,
        t_off: number(get(2)?, k, "t_off")?,
        gamma: number(get(3)?, k, "gamma")?,
        thrust,
    })
}

/// The quantizer statistics a role returned.
fn stats(d: &Bound<'_, PyAny>) -> PyResult<QuantizerStats> {
    let d = d.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err("a quantizer's stats are a dict (magnitude_limited, overflowed, …)")
    })?;
    let mut s = QuantizerStats::default();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        match key.as_str() {
            "magnitude_limited" => s.magnitude_limited = v.extract()?,
            "overflowed" => s.overflowed = v.extract()?,
            "below_min_on_time" => s.below_min_on_time = v.extract()?,
            "fallback" => s.fallback = v.extract()?,
            other => {
                return Err(PyValueError::new_err(format!(
                    "stats[{other:?}]: not a quantizer statistic (magnitude_limited, \
                     overflowed, below_min_on_time, fallback)"
                )))
            }
        }
    }
    Ok(s)
}

/// Checks a firing as the loop checks a controller's own schedule.
fn check_firing(f: &Firing, k: usize, t0: f64, dt: f64) -> PyResult<()> {
    let inside = f.t_on >= t0 && f.t_off <= t0 + dt && f.t_on <= f.t_off;
    if !inside {
        return Err(PyValueError::new_err(format!(
            "firing {k} is [{}, {}] s, outside the period [{t0}, {}] s or reversed",
            f.t_on,
            f.t_off,
            t0 + dt
        )));
    }
    if f.thruster >= N_THRUSTERS {
        return Err(PyValueError::new_err(format!(
            "firing {k}: thruster {} (there are {N_THRUSTERS}, from 0)",
            f.thruster
        )));
    }
    if !(f.gamma.is_finite() && f.thrust.is_finite() && f.thrust >= 0.0) {
        return Err(PyValueError::new_err(format!(
            "firing {k}: gamma {} and thrust {} must be finite, thrust ≥ 0",
            f.gamma, f.thrust
        )));
    }
    Ok(())
}

impl PyQuantizer {
    /// Calls `init` (the first time) and `quantize`; an error says which raised.
    fn call(
        &mut self,
        py: Python<'_>,
        u: &InputVector,
        t0: f64,
        dt: f64,
    ) -> Result<Quantized, (PyErr, &'static str)> {
        let ctx = Bound::new(
            py,
            PyQuantizerContext {
                t0,
                dt,
                period: period_of(t0, dt),
                f_max: self.f_max,
                gamma_nominal: self.gamma_nominal,
            },
        )
        .map_err(|e| (e, "quantize"))?;
        let obj = self.obj.bind(py);
        if self.init_pending {
            self.init_pending = false;
            obj.call_method1("init", (&ctx,)).map_err(|e| (e, "init"))?;
        }
        let plan = PyArray1::from_slice(py, u.as_slice());
        let answer = obj
            .call_method1("quantize", (plan, &ctx))
            .map_err(|e| (e, "quantize"))?;
        self.read(&answer, t0, dt).map_err(|e| (e, "quantize"))
    }

    /// The firings (and statistics) `quantize` returned.
    fn read(&self, answer: &Bound<'_, PyAny>, t0: f64, dt: f64) -> PyResult<Quantized> {
        let (rows, stats) = match answer.cast::<PyTuple>() {
            Ok(t) if t.len() == 2 && t.get_item(1)?.cast::<PyDict>().is_ok() => {
                (t.get_item(0)?, stats(&t.get_item(1)?)?)
            }
            _ => (answer.clone(), QuantizerStats::default()),
        };
        let rows: Vec<Bound<'_, PyAny>> = if rows.is_none() {
            Vec::new()
        } else if rows.hasattr("to_dict")? && !rows.is_instance_of::<PyList>() {
            // A pandas DataFrame: its records.
            rows.call_method1("to_dict", ("records",))?
                .try_iter()?
                .collect::<PyResult<_>>()?
        } else {
            rows.try_iter()
                .map_err(|_| {
                    PyTypeError::new_err(
                        "quantize must return firings (rows, dicts or a DataFrame)",
                    )
                })?
                .collect::<PyResult<_>>()?
        };
        let mut schedule = FiringSchedule::off(t0, dt);
        for (k, row) in rows.iter().enumerate() {
            let f = firing(row, k, self.f_max)?;
            check_firing(&f, k, t0, dt)?;
            schedule.firings.push(f);
        }
        schedule.firings.sort_by(|a, b| a.t_on.total_cmp(&b.t_on));
        Ok(Quantized { schedule, stats })
    }
}

impl Quantizer for PyQuantizer {
    fn name(&self) -> &str {
        &self.name
    }

    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError> {
        geokeep_quantizers::check_input(u, dt)?;
        Python::attach(|py| self.call(py, u, t0, dt)).map_err(|(e, method)| {
            QuantizerError::External(keep(&self.failures, e, &self.name, method, t0, dt))
        })
    }
}

/// Raises a run's first Python failure as itself, with a note of where it was raised
/// (`add_note`, Python ≥ 3.11) and the period in its `geokeep_period` attribute.
pub fn reraise(py: Python<'_>, failure: Failure) -> PyErr {
    let value = failure.error.value(py);
    let note = format!("raised in geokeep's closed loop by {}", failure.place);
    if value.hasattr("add_note").unwrap_or(false) {
        let _ = value.call_method1("add_note", (note,));
    }
    let _ = value.setattr("geokeep_period", failure.period);
    failure.error
}

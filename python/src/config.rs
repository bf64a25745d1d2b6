//! Configurations from Python: a dict, TOML text or a file, with overrides, read as
//! `geokeep run --config` reads a file (on top of the built-in scenario it names) and validated
//! by the same code; an error is a `geokeep.ConfigError` carrying the dotted field and the
//! value.

use crate::errors;
use geokeep_experiments::config::CheckedConfig;
use geokeep_experiments::config::LoadError;
use geokeep_experiments::grid::cell::{CellError, ConfigBuilder};
use geokeep_model::error::ConfigError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// A checked configuration, handed between the package's functions.
#[pyclass(frozen, name = "Config", module = "geokeep._geokeep")]
pub struct PyConfig {
    pub inner: CheckedConfig,
}

#[pymethods]
impl PyConfig {
    /// The resolved configuration as JSON (every field, as `config.toml` has them).
    fn to_json(&self) -> String {
        serde_json::to_string(&*self.inner).expect("a configuration serialises")
    }

    /// The resolved configuration as TOML (the body of a run's `config.toml`).
    fn to_toml(&self) -> String {
        self.inner.to_toml()
    }

    /// SHA-256 of the resolved TOML (`summary.json`'s `config_hash`).
    fn hash(&self) -> String {
        geokeep_experiments::run::config_hash(&self.inner)
    }
}

/// Builds and checks a configuration.
///
/// `source` is a dict or TOML text (the package reads a path's text first); `origin` names it
/// in errors. `scenario` names the built-in scenario beneath it, `overrides` maps dotted paths
/// (or nested dicts) to values written over it.
#[pyfunction]
#[pyo3(signature = (source=None, origin="<string>", scenario=None, overrides=None))]
pub fn resolve_config(
    py: Python<'_>,
    source: Option<&Bound<'_, PyAny>>,
    origin: &str,
    scenario: Option<&str>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyConfig> {
    let mut user = match source {
        None => toml::Table::new(),
        Some(s) if s.is_instance_of::<PyString>() => {
            let text: String = s.extract()?;
            text.parse::<toml::Table>().map_err(|e| {
                errors::config_error(
                    py,
                    &format!("{origin}: {}", e.to_string().trim_end()),
                    None,
                    None,
                )
            })?
        }
        Some(s) => match to_toml(s, "")? {
            toml::Value::Table(t) => t,
            other => {
                return Err(errors::config_error(
                    py,
                    &format!(
                        "a configuration is a dict, TOML text or a path, not a {}",
                        other.type_str()
                    ),
                    None,
                    None,
                ))
            }
        },
    };
    if let Some(name) = scenario {
        let table = user
            .entry("scenario")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(t) = table.as_table_mut() {
            let named = t.get("name").and_then(|n| n.as_str()).map(str::to_string);
            if let Some(other) = named.filter(|n| n != name) {
                return Err(errors::config_error(
                    py,
                    &format!(
                        "scenario.name = \"{other}\": the configuration names another scenario \
                         than scenario = \"{name}\""
                    ),
                    Some("scenario.name"),
                    Some(&format!("\"{other}\"")),
                ));
            }
            t.insert("name".into(), toml::Value::String(name.into()));
        }
    }
    let mut pairs = Vec::new();
    if let Some(o) = overrides {
        for (k, v) in o.iter() {
            let key: String = k.extract().map_err(|_| {
                errors::config_error(py, "override keys are dotted paths (str)", None, None)
            })?;
            flatten(&key, &to_toml(&v, &key)?, &mut pairs);
        }
    }
    let lookup_table = {
        let mut t = user.clone();
        for (path, value) in &pairs {
            set(&mut t, path, value.clone());
        }
        t
    };
    let built = ConfigBuilder::new(user).and_then(|b| b.build(&pairs));
    built
        .map(|inner| PyConfig { inner })
        .map_err(|e| cell_error(py, &e, &lookup_table))
}

/// Nested tables of an override become one override per leaf, so that a partial table leaves
/// the other fields of its table as they were.
fn flatten(path: &str, value: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Table(t) if !t.is_empty() => {
            for (k, v) in t {
                flatten(&format!("{path}.{k}"), v, out);
            }
        }
        v => out.push((path.to_string(), v.clone())),
    }
}

/// Writes `value` at the dotted `path` (only to find the value an error names).
fn set(table: &mut toml::Table, path: &str, value: toml::Value) {
    let mut t = table;
    let mut segments: Vec<&str> = path.split('.').collect();
    let last = segments.pop().unwrap_or_default();
    for seg in segments {
        let entry = t
            .entry(seg.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            return;
        }
        t = entry.as_table_mut().expect("a table");
    }
    t.insert(last.to_string(), value);
}

/// The value at the dotted `path` of `table`, as TOML writes it.
fn lookup(table: &toml::Table, path: &str) -> Option<String> {
    let mut v: Option<&toml::Value> = None;
    let mut t = table;
    for seg in path.split('.') {
        let next = t.get(seg)?;
        v = Some(next);
        if let toml::Value::Table(inner) = next {
            t = inner;
        }
    }
    v.map(|v| v.to_string())
}

/// The `geokeep.ConfigError` of a configuration that could not be built.
fn cell_error(py: Python<'_>, e: &CellError, user: &toml::Table) -> PyErr {
    let message = e.to_string();
    let (field, value) = match e {
        CellError::Load(LoadError::UnknownScenario(name)) => (
            Some("scenario.name".to_string()),
            Some(format!("\"{name}\"")),
        ),
        CellError::Load(LoadError::Invalid(c)) | CellError::Invalid(c) => {
            let (f, v) = config_field(c);
            (Some(f), Some(v))
        }
        CellError::Field { path, .. } if !path.is_empty() => {
            (Some(path.clone()), lookup(user, path))
        }
        CellError::NotATable { path, .. } => (Some(path.clone()), lookup(user, path)),
        CellError::NotFinite { path, value } => (Some(path.clone()), Some(value.to_string())),
        _ => (None, None),
    };
    errors::config_error(py, &message, field.as_deref(), value.as_deref())
}

/// The field and value of a validation error.
pub fn config_field(c: &ConfigError) -> (String, String) {
    match c {
        ConfigError::NonFinite { field, value } | ConfigError::Invalid { field, value, .. } => {
            (field.clone(), value.clone())
        }
    }
}

/// A Python value as TOML: bool, int, float, str, dict (str keys; a None value is an absent
/// field), list or tuple, and anything that converts to a float (NumPy scalars). `path` names
/// it in errors.
pub fn to_toml(v: &Bound<'_, PyAny>, path: &str) -> PyResult<toml::Value> {
    let py = v.py();
    let bad = |what: String| errors::config_error(py, &what, Some(path), Some(&repr(v)));
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return v
            .extract::<i64>()
            .map(toml::Value::Integer)
            .map_err(|_| bad(format!("{path}: an integer beyond 64 bits")));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, item) in d.iter() {
            // An absent optional field (JSON's null, as `config()` gives it): TOML leaves it out.
            if item.is_none() {
                continue;
            }
            let key: String = k
                .extract()
                .map_err(|_| bad(format!("{path}: table keys are strings")))?;
            let at = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            t.insert(key, to_toml(&item, &at)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() || v.hasattr("tolist")? {
        let items: Vec<Bound<'_, PyAny>> = if v.hasattr("tolist")? && !v.is_instance_of::<PyList>()
        {
            let list = v.call_method0("tolist")?;
            if !list.is_instance_of::<PyList>() {
                return to_toml(&list, path);
            }
            list.try_iter()?.collect::<PyResult<_>>()?
        } else {
            v.try_iter()?.collect::<PyResult<_>>()?
        };
        return items
            .iter()
            .map(|item| to_toml(item, path))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array);
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    Err(bad(format!(
        "{path}: a {} is not a configuration value (bool, int, float, str, list or dict)",
        v.get_type()
            .name()
            .map_or_else(|_| "?".into(), |n| n.to_string())
    )))
}

fn repr(v: &Bound<'_, PyAny>) -> String {
    v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
}

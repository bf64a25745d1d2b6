//! The cells of a grid: each is the base configuration with one value of every axis written
//! into it, under a stable id, in its own directory `DIR/cells/<id>/`.
//!
//! **Id.** `<position>-<values>-<hash>`: the cell's position in the canonical order
//! (zero-padded), its values in the order of the axes (`pwm_10000_2026-06-01`, at most 64
//! characters) and the first 8 hex digits of the SHA-256 of its overrides (`path = value`
//! lines). A spec changed after a
//! partial run makes cells with other overrides or positions new cells, with new ids.
//!
//! **State on disk.** A cell is *finished* when `summary.json` exists with the configuration
//! hash and the protocol of the cell (a rerun skips it), *failed* when `error.txt` exists with
//! its configuration hash, and *missing* otherwise (a rerun runs it). A failed or missing cell
//! is run from a clean directory: its old summary, error and any temporary file of an
//! interrupted write are removed first.

use super::GridError;
use crate::atomic::write;
use crate::config::{CheckedConfig, Config, LoadError};
use crate::run::{config_hash, run_with, write_outputs, Parts, RunError};
use crate::summary::Summary;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::error::ConfigError;
use geokeep_sim::Protocol;
use sha2::{Digest, Sha256};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use thiserror::Error;

/// The name of the error file of a failed cell.
pub const ERROR_FILE: &str = "error.txt";

/// Why a cell's configuration could not be built, or why the cell failed. The message names
/// the dotted configuration path and the value at fault: it is what `error.txt`, the `error`
/// column of `grid.csv` and the command line show.
#[derive(Debug, Error)]
pub enum CellError {
    /// The table could not be put on its built-in scenario (an unknown `scenario.name`).
    #[error(transparent)]
    Load(#[from] LoadError),
    /// A value has the wrong type for its field, or a key is not a field.
    #[error("{}{source}", if .path.is_empty() { String::new() } else { format!("{}: ", .path) })]
    Field {
        /// The dotted path of the field (empty: the top level).
        path: String,
        /// What the TOML reader says.
        #[source]
        source: toml::de::Error,
    },
    /// A value is out of its range (a negative mass, a horizon shorter than a sub-horizon).
    #[error(transparent)]
    Invalid(#[from] ConfigError),
    /// An axis goes through a value that is not a table (`spacecraft.mass_kg.x`).
    #[error("{table} is a {kind}, not a table: \"{path}\" is not a configuration field")]
    NotATable {
        /// The prefix of the path that is a value.
        table: String,
        /// Its TOML type (`float`, `string`, …).
        kind: &'static str,
        /// The whole path.
        path: String,
    },
    /// A value is NaN or infinite.
    #[error("{path} = {value}: must be a finite number")]
    NotFinite {
        /// The dotted path of the value (inside an array or table: of its field).
        path: String,
        /// The value.
        value: f64,
    },
    /// The cell's directory could not be cleared for a new run.
    #[error("{}: {source}", .dir.display())]
    Clean {
        /// The directory.
        dir: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// The run failed.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The run panicked (the panic's message).
    #[error("panicked: {0}")]
    Panicked(String),
    /// The cell failed, and writing its `error.txt` failed too.
    #[error("{error} (and recording it failed: {source})")]
    Unrecorded {
        /// Why the cell failed.
        error: Box<CellError>,
        /// Why it could not be recorded.
        #[source]
        source: RunError,
    },
}

/// Builds cell configurations from a base given as a user file's table: the cell's values are
/// written into that table, which is then read as `geokeep run --config` reads a file (on top of
/// the built-in scenario it names), deserialised and validated.
#[derive(Debug, Clone)]
pub struct ConfigBuilder {
    user: toml::Table,
    full: toml::Table,
    base: CheckedConfig,
}

impl ConfigBuilder {
    /// A builder on the user table `user`; the error says why the base itself is invalid.
    pub fn new(user: toml::Table) -> Result<Self, CellError> {
        let base = resolve(user.clone())?;
        let full = toml::Table::try_from(&*base).expect("config serialises");
        Ok(Self { user, full, base })
    }

    /// The base configuration.
    pub fn base(&self) -> &CheckedConfig {
        &self.base
    }

    /// The configuration with `overrides` (dotted path, value) written into the base; the error
    /// names the field and says what is wrong with it.
    pub fn build(&self, overrides: &[(String, toml::Value)]) -> Result<CheckedConfig, CellError> {
        let mut user = self.user.clone();
        for (path, value) in overrides {
            self.check_path(path)?;
            check_finite(value, path)?;
            set_path(&mut user, path, value.clone());
        }
        resolve(user)
    }

    /// Every prefix of `path` that the configuration has must be a table. (A last key the
    /// resolved table lacks may still be an optional field: deserialisation decides.)
    fn check_path(&self, path: &str) -> Result<(), CellError> {
        let segments: Vec<&str> = path.split('.').collect();
        let mut table = &self.full;
        for (i, seg) in segments[..segments.len() - 1].iter().enumerate() {
            match table.get(*seg) {
                Some(toml::Value::Table(t)) => table = t,
                Some(other) => {
                    return Err(CellError::NotATable {
                        table: segments[..=i].join("."),
                        kind: other.type_str(),
                        path: path.into(),
                    })
                }
                None => return Ok(()),
            }
        }
        Ok(())
    }
}

/// A user table read as `geokeep run --config` reads a file.
fn resolve(user: toml::Table) -> Result<CheckedConfig, CellError> {
    let merged = Config::on_builtin(user)?;
    let cfg: Config =
        serde_path_to_error::deserialize(toml::Value::Table(merged)).map_err(|e| {
            let at = e.path().to_string();
            CellError::Field {
                path: if at == "." { String::new() } else { at },
                source: e.into_inner(),
            }
        })?;
    Ok(cfg.check()?)
}

/// Writes `value` at the dotted `path` of `table`, creating tables on the way.
fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) {
    let mut segments: Vec<&str> = path.split('.').collect();
    let last = segments.pop().expect("a path has a segment");
    let mut t = table;
    for seg in segments {
        let entry = t
            .entry(seg.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if !entry.is_table() {
            *entry = toml::Value::Table(toml::Table::new());
        }
        t = entry.as_table_mut().expect("just made a table");
    }
    t.insert(last.to_string(), value);
}

/// Rejects NaN and ±inf in a value, naming the field.
fn check_finite(value: &toml::Value, path: &str) -> Result<(), CellError> {
    match value {
        toml::Value::Float(f) if !f.is_finite() => Err(CellError::NotFinite {
            path: path.into(),
            value: *f,
        }),
        toml::Value::Array(a) => a.iter().try_for_each(|v| check_finite(v, path)),
        toml::Value::Table(t) => t
            .iter()
            .try_for_each(|(k, v)| check_finite(v, &format!("{path}.{k}"))),
        _ => Ok(()),
    }
}

/// One cell of a grid.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Position in the canonical order (from 0).
    pub index: usize,
    /// Stable id, also its directory name under `DIR/cells/`.
    pub id: String,
    /// The value of every axis, in the canonical order of the axes.
    pub overrides: Vec<(String, toml::Value)>,
    /// The resolved configuration.
    pub config: CheckedConfig,
    /// Its hash ([`config_hash`]).
    pub config_hash: String,
}

impl Cell {
    /// Cell `index` of `count`, with its configuration built and checked.
    pub(crate) fn new(
        index: usize,
        count: usize,
        overrides: Vec<(String, toml::Value)>,
        builder: &ConfigBuilder,
    ) -> Result<Self, GridError> {
        let text = overrides_text(&overrides);
        let config = builder.build(&overrides).map_err(|e| GridError::Cell {
            index,
            overrides: text.clone(),
            message: e.to_string(),
        })?;
        Ok(Self {
            index,
            id: cell_id(index, count, &overrides),
            config_hash: config_hash(&config),
            config,
            overrides,
        })
    }

    /// `path = value, …` of the overrides.
    pub fn overrides_text(&self) -> String {
        overrides_text(&self.overrides)
    }

    /// The values alone, `pwm, 10000`, for figure labels.
    pub fn label(&self) -> String {
        self.overrides
            .iter()
            .map(|(_, v)| display_value(v))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The cell's directory in the grid directory `grid_dir`.
    pub fn dir(&self, grid_dir: &Path) -> PathBuf {
        cells_dir(grid_dir).join(&self.id)
    }

    /// The cell's state in `grid_dir` for a run of `protocol`.
    pub fn state(&self, grid_dir: &Path, protocol: Protocol) -> CellState {
        cell_state(grid_dir, &self.id, &self.config_hash, protocol)
    }

    /// Runs the cell into its directory (see the module docs) and returns its summary or why
    /// it failed; a panic is caught and recorded like an error. `progress(fraction)` is called
    /// once per control period.
    pub fn run(
        &self,
        grid_dir: &Path,
        protocol: Protocol,
        ephemeris: Option<Arc<SunMoonTable>>,
        progress: &mut dyn FnMut(f64),
    ) -> Result<Summary, CellError> {
        let dir = self.dir(grid_dir);
        clean(&dir).map_err(|source| CellError::Clean {
            dir: dir.clone(),
            source,
        })?;
        let attempt = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            if self.config.fleet.is_some() {
                let (summary, run) = crate::fleet::run_fleet_with(
                    &self.config,
                    protocol,
                    ephemeris.clone(),
                    &mut *progress,
                )?;
                crate::fleet::write_fleet_outputs(&dir, &self.config, &summary, &run)?;
                return Ok::<_, RunError>(summary);
            }
            let (summary, out) = run_with(
                &self.config,
                protocol,
                Parts {
                    ephemeris,
                    ..Parts::default()
                },
                &mut *progress,
            )?;
            write_outputs(&dir, &self.config, &summary, &out)?;
            Ok::<_, RunError>(summary)
        }));
        let error = match attempt {
            Ok(Ok(summary)) => return Ok(summary),
            // A stop the user asked for leaves the cell missing, for the next run to run.
            Ok(Err(e @ RunError::Simulation(geokeep_sim::SimulationError::Interrupted(_)))) => {
                return Err(CellError::Run(e))
            }
            Ok(Err(e)) => CellError::Run(e),
            Err(payload) => CellError::Panicked(panic_message(payload.as_ref())),
        };
        if let Err(source) = self.record_failure(&dir, &error.to_string()) {
            return Err(CellError::Unrecorded {
                error: Box::new(error),
                source,
            });
        }
        Err(error)
    }

    /// Writes `config.toml` and `error.txt` (first line: the configuration hash) of a failed
    /// cell.
    fn record_failure(&self, dir: &Path, message: &str) -> Result<(), RunError> {
        write(&dir.join("config.toml"), |w| {
            writeln!(w, "# config_hash = \"{}\"", self.config_hash)?;
            w.write_all(self.config.to_toml().as_bytes())
        })?;
        write(&dir.join(ERROR_FILE), |w| {
            writeln!(w, "{}", error_header(&self.config_hash))?;
            writeln!(w, "{message}")
        })?;
        Ok(())
    }
}

/// What a grid directory says of a cell.
#[derive(Debug, Clone, PartialEq)]
pub enum CellState {
    /// Its summary, with the cell's configuration hash and protocol.
    Finished(Box<Summary>),
    /// Its recorded error.
    Failed(String),
    /// Neither (never run, interrupted, or left from another configuration).
    Missing,
}

/// The state of the cell `id` with configuration hash `config_hash` in `grid_dir`, for a run
/// of `protocol` (see the module docs).
pub fn cell_state(grid_dir: &Path, id: &str, config_hash: &str, protocol: Protocol) -> CellState {
    let dir = cells_dir(grid_dir).join(id);
    if let Ok(s) = Summary::read(&dir.join("summary.json")) {
        if s.config_hash == config_hash
            && s.days_simulated == protocol.days
            && s.days_scored == protocol.scored_days.min(protocol.days)
        {
            return CellState::Finished(Box::new(s));
        }
    }
    if let Ok(text) = std::fs::read_to_string(dir.join(ERROR_FILE)) {
        let mut lines = text.splitn(2, '\n');
        if lines.next() == Some(&error_header(config_hash)) {
            return CellState::Failed(lines.next().unwrap_or("").trim_end().to_string());
        }
    }
    CellState::Missing
}

/// `DIR/cells`.
pub fn cells_dir(grid_dir: &Path) -> PathBuf {
    grid_dir.join("cells")
}

/// First line of `error.txt`.
fn error_header(hash: &str) -> String {
    format!("# config_hash = \"{hash}\"")
}

/// Creates `dir` and removes what an earlier attempt left in it: the summary, the error and
/// the temporary files of interrupted writes.
fn clean(dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    for entry in std::fs::read_dir(dir)? {
        let entry = entry?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let leftover =
            name == "summary.json" || name == ERROR_FILE || crate::atomic::is_temporary_name(&name);
        if leftover && entry.file_type()?.is_file() {
            std::fs::remove_file(entry.path())?;
        }
    }
    Ok(())
}

/// The text of a panic's payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".into()
    }
}

/// `path = value, …`.
fn overrides_text(overrides: &[(String, toml::Value)]) -> String {
    overrides
        .iter()
        .map(|(p, v)| format!("{p} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// A value as a table cell or label shows it: strings without quotes, floats in the shortest
/// form that reads back (`10000.0`, `0.5`), arrays and tables as TOML.
pub fn display_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f:?}"),
        other => other.to_string(),
    }
}

/// `<position>-<values>-<hash>` (see the module docs).
fn cell_id(index: usize, count: usize, overrides: &[(String, toml::Value)]) -> String {
    let width = count.saturating_sub(1).to_string().len().max(3);
    let digest = Sha256::digest(
        overrides
            .iter()
            .map(|(p, v)| format!("{p} = {v}\n"))
            .collect::<String>()
            .as_bytes(),
    );
    let hash: String = digest[..4].iter().map(|b| format!("{b:02x}")).collect();
    let safe = |s: &str, max: usize| -> String {
        s.chars()
            .filter_map(|c| match c {
                'a'..='z' | 'A'..='Z' | '0'..='9' | '-' | '_' | '.' | '+' => Some(c),
                ' ' | ',' | '/' => Some('_'),
                _ => None,
            })
            .take(max)
            .collect()
    };
    let mut values: Vec<String> = overrides
        .iter()
        .map(|(_, v)| {
            let value = match v {
                toml::Value::Float(f) => format!("{f}"),
                other => display_value(other),
            };
            // Epochs at midnight read as their date.
            let value = value
                .strip_suffix("T00:00:00Z")
                .unwrap_or(&value)
                .to_string();
            safe(&value, 24)
        })
        .collect();
    let mut slug = values.join("_");
    while slug.len() > 64 && values.len() > 1 {
        values.pop();
        slug = values.join("_");
    }
    slug.truncate(64);
    if slug.is_empty() {
        format!("{index:0width$}-{hash}")
    } else {
        format!("{index:0width$}-{slug}-{hash}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &str) -> toml::Value {
        toml::Value::String(s.into())
    }

    #[test]
    fn ids_are_positional_readable_and_hash_the_overrides() {
        let o = vec![
            ("quantizer.kind".to_string(), v("pwm")),
            (
                "controller.weights.r_torque".to_string(),
                toml::Value::Float(1e4),
            ),
            ("scenario.epoch_utc".to_string(), v("2026-06-01T00:00:00Z")),
        ];
        let id = cell_id(7, 16, &o);
        assert!(id.starts_with("007-pwm_10000_2026-06-01-"), "{id}");
        assert_eq!(id.len(), "007-pwm_10000_2026-06-01-".len() + 8, "{id}");
        assert_eq!(id, cell_id(7, 16, &o), "stable");
        assert_ne!(id, cell_id(8, 16, &o), "positional");
        let mut other = o.clone();
        other[1].1 = toml::Value::Float(0.0);
        assert_ne!(id[id.len() - 8..], cell_id(7, 16, &other)[id.len() - 8..]);
        assert!(cell_id(3, 2000, &[]).starts_with("0003-"));
    }

    #[test]
    fn values_are_written_at_their_path_and_checked() {
        let mut t = toml::Table::new();
        t.insert("scenario".into(), toml::Value::Table(toml::Table::new()));
        let b = ConfigBuilder::new(t).unwrap();
        let c = b
            .build(&[("spacecraft.mass_kg".into(), toml::Value::Float(3000.0))])
            .unwrap();
        assert_eq!(c.spacecraft.mass_kg, 3000.0);
        let e = b
            .build(&[("spacecraft.mass_kg".into(), v("heavy"))])
            .unwrap_err();
        assert!(matches!(&e, CellError::Field { path, .. } if path == "spacecraft.mass_kg"));
        let e = e.to_string();
        assert!(e.starts_with("spacecraft.mass_kg: invalid type"), "{e}");
        let e = b
            .build(&[("spacecraft.mass_kg".into(), toml::Value::Float(-1.0))])
            .unwrap_err();
        assert!(matches!(e, CellError::Invalid(_)), "{e:?}");
        assert!(e.to_string().contains("spacecraft.mass_kg = -1"), "{e}");
        let e = b
            .build(&[("spacecraft.mass_kgs".into(), toml::Value::Float(1.0))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("spacecraft") && e.contains("mass_kgs"), "{e}");
        // An optional field the resolved table omits is still a field.
        let c = b
            .build(&[("faults.panic_at_hour".into(), toml::Value::Float(3.0))])
            .unwrap();
        assert_eq!(c.faults.panic_at_hour, Some(3.0));
    }

    #[test]
    fn cell_errors_carry_the_path_and_the_value_at_fault() {
        let b = ConfigBuilder::new(toml::Table::new()).unwrap();
        let e = b
            .build(&[("spacecraft.mass_kg.x".into(), toml::Value::Float(1.0))])
            .unwrap_err();
        match &e {
            CellError::NotATable { table, kind, path } => {
                assert_eq!((table.as_str(), *kind), ("spacecraft.mass_kg", "float"));
                assert_eq!(path, "spacecraft.mass_kg.x");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            e.to_string(),
            "spacecraft.mass_kg is a float, not a table: \"spacecraft.mass_kg.x\" is not a \
             configuration field"
        );
        let nan = toml::Value::Array(vec![toml::Value::Float(1.0), toml::Value::Float(f64::NAN)]);
        let e = b
            .build(&[("uncertainty.position_noise_sigma_m".into(), nan)])
            .unwrap_err();
        assert!(
            matches!(&e, CellError::NotFinite { path, value }
                if path == "uncertainty.position_noise_sigma_m" && value.is_nan()),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "uncertainty.position_noise_sigma_m = NaN: must be a finite number"
        );
        let mut t = toml::Table::new();
        let mut scenario = toml::Table::new();
        scenario.insert("name".into(), v("nowhere"));
        t.insert("scenario".into(), toml::Value::Table(scenario));
        let e = ConfigBuilder::new(t).unwrap_err();
        assert!(matches!(e, CellError::Load(_)), "{e:?}");
        assert!(
            e.to_string().contains("\"nowhere\": unknown scenario"),
            "{e}"
        );
        let e = CellError::Panicked("boom".into());
        assert_eq!(e.to_string(), "panicked: boom");
    }
}

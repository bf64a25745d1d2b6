//! The grid spec: its file format ([`GridSpec`]) and its resolution into factors and cells
//! ([`Grid`]).
//!
//! **Canonical order.** The factors of the cartesian product are the `[axes]` entries in the
//! order they are written, then the `[[zip]]` groups in the order they are written (each group
//! is one factor whose levels are its columns read together). The last factor varies fastest.
//! A cell's position in this order is part of its id.
//!
//! **Values.** An axis is a configuration field by its dotted path as `geokeep config show`
//! prints it (`controller.weights.r_torque`, `quantizer.kind`, `scenario.epoch_utc`); its
//! values are any TOML values of that field's type (strings, numbers, booleans, arrays such as
//! `windows.attitude_deg`). A cell's configuration is what `geokeep run --config` would make of
//! the base (`base`, or the file `base_config`) with the cell's values written into it, so
//! even `scenario.name` can be an axis. An unquoted TOML date-time is taken as the epoch string
//! it spells.
//!
//! Everything is checked before any cell runs and before anything is written: an unknown
//! path, a value of the wrong type, a value that fails validation, an empty or malformed axis,
//! a combination of values that fails validation, two cells with the same configuration.

use super::cell::{Cell, ConfigBuilder};
use super::GridError;
use crate::config::Config;
use geokeep_sim::Protocol;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The largest number of cells a grid may have.
pub const MAX_CELLS: usize = 100_000;

/// A grid spec file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// Name of the grid (the report's title).
    pub name: String,
    /// The built-in scenario the cells start from (default `paper`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// Or a configuration file the cells start from, relative to the spec's directory.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_config: Option<String>,
    /// Simulated days of every cell (default 425, as `geokeep run`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub days: Option<f64>,
    /// Scored days at the end (default as `geokeep run`: 365 when `days` ≥ 425, otherwise the
    /// paper's fraction 365/425 of `days`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scored_days: Option<f64>,
    /// Axes of the cartesian product, in order: dotted path = array of values.
    #[serde(default)]
    pub axes: toml::Table,
    /// Groups of axes that vary together: in each, every array has the same length.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zip: Vec<toml::Table>,
}

impl GridSpec {
    /// Parses the text of a spec (`origin` names it in messages).
    pub fn from_toml_str(text: &str, origin: &Path) -> Result<Self, GridError> {
        toml::from_str(text).map_err(|e| GridError::Parse {
            path: origin.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })
    }
}

/// One factor of the product: a single axis, or a `[[zip]]` group of axes that vary together.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// The dotted paths of its axes.
    pub paths: Vec<String>,
    /// Its levels, in order: one value per path each.
    pub levels: Vec<Vec<toml::Value>>,
    /// Whether it is a `[[zip]]` group.
    pub zipped: bool,
}

/// A resolved grid: its base, protocol, factors and cells in the canonical order.
#[derive(Debug, Clone)]
pub struct Grid {
    /// The spec as written.
    pub spec: GridSpec,
    /// The resolved base configuration.
    pub base: Config,
    /// Length of every cell's run.
    pub protocol: Protocol,
    /// The factors of the product, in the canonical order.
    pub factors: Vec<Factor>,
    /// The cells, in the canonical order.
    pub cells: Vec<Cell>,
}

impl Grid {
    /// Reads and resolves a spec file.
    pub fn load(path: &Path) -> Result<Self, GridError> {
        let text = std::fs::read_to_string(path).map_err(|e| GridError::io(path, e))?;
        let spec = GridSpec::from_toml_str(&text, path)?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        Self::resolve(spec, &dir)
    }

    /// Resolves a spec whose relative `base_config` is relative to `spec_dir`.
    pub fn resolve(spec: GridSpec, spec_dir: &Path) -> Result<Self, GridError> {
        if spec.name.trim().is_empty() {
            return Err(GridError::Spec {
                field: "name".into(),
                message: "must not be empty".into(),
            });
        }
        let builder = base_builder(&spec, spec_dir)?;
        let protocol = protocol(&spec)?;
        let factors = factors(&spec)?;
        // Each value alone on the base first, so that a bad value is named by its axis; the
        // values of a `[[zip]]` level together, since they are only ever used together (a
        // horizon and a sub-horizon that must not exceed it).
        for f in &factors {
            for level in &f.levels {
                let pairs: Vec<(String, toml::Value)> =
                    f.paths.iter().cloned().zip(level.iter().cloned()).collect();
                let groups: Vec<&[(String, toml::Value)]> = if f.zipped {
                    vec![&pairs[..]]
                } else {
                    pairs.chunks(1).collect()
                };
                for group in groups {
                    builder.build(group).map_err(|e| GridError::Axis {
                        axis: group
                            .iter()
                            .map(|(p, _)| p.as_str())
                            .collect::<Vec<_>>()
                            .join(" + "),
                        value: Some(
                            group
                                .iter()
                                .map(|(_, v)| v.to_string())
                                .collect::<Vec<_>>()
                                .join(", "),
                        ),
                        message: e.to_string(),
                    })?;
                }
            }
        }
        let count = factors
            .iter()
            .try_fold(1usize, |n, f| n.checked_mul(f.levels.len()))
            .filter(|&n| n <= MAX_CELLS)
            .ok_or_else(|| GridError::Spec {
                field: "axes".into(),
                message: format!("the product has more than {MAX_CELLS} cells"),
            })?;
        let mut cells = Vec::with_capacity(count);
        for index in 0..count {
            let overrides = overrides_of(&factors, index);
            cells.push(Cell::new(index, count, overrides, &builder)?);
        }
        for (i, c) in cells.iter().enumerate() {
            if let Some(d) = cells[..i].iter().find(|d| d.config_hash == c.config_hash) {
                return Err(GridError::Cell {
                    index: c.index,
                    overrides: c.overrides_text(),
                    message: format!(
                        "has the same configuration as cell {} ({}): a value is listed twice",
                        d.index,
                        d.overrides_text()
                    ),
                });
            }
        }
        Ok(Self {
            base: (**builder.base()).clone(),
            spec,
            protocol,
            factors,
            cells,
        })
    }

    /// Every axis path, in the canonical order (the axis columns of `grid.csv`).
    pub fn axis_paths(&self) -> Vec<String> {
        self.factors.iter().flat_map(|f| f.paths.clone()).collect()
    }

    /// The base as `grid.toml` states it: the built-in scenario's name or the file as written.
    pub fn base_label(&self) -> String {
        match &self.spec.base_config {
            Some(f) => format!("base_config = {f:?}"),
            None => format!("base = {:?}", self.base.scenario.name),
        }
    }
}

/// The overrides of cell `index`: the last factor varies fastest.
fn overrides_of(factors: &[Factor], index: usize) -> Vec<(String, toml::Value)> {
    let mut level = vec![0; factors.len()];
    let mut rest = index;
    for (k, f) in factors.iter().enumerate().rev() {
        level[k] = rest % f.levels.len();
        rest /= f.levels.len();
    }
    factors
        .iter()
        .zip(level)
        .flat_map(|(f, l)| f.paths.iter().cloned().zip(f.levels[l].iter().cloned()))
        .collect()
}

/// The configuration builder of the spec's base.
fn base_builder(spec: &GridSpec, spec_dir: &Path) -> Result<ConfigBuilder, GridError> {
    match (&spec.base, &spec.base_config) {
        (Some(_), Some(_)) => Err(GridError::Spec {
            field: "base_config".into(),
            message: "give either `base` (a built-in scenario) or `base_config` (a file), \
                      not both"
                .into(),
        }),
        (None, Some(file)) => {
            let path = spec_dir.join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| GridError::Spec {
                field: "base_config".into(),
                message: format!("{file:?}: cannot read {}: {e}", path.display()),
            })?;
            let spec_err = |message: String| GridError::Spec {
                field: "base_config".into(),
                message,
            };
            Config::from_toml_str(&text, &path.display().to_string())
                .map_err(|e| spec_err(e.to_string()))?;
            let table: toml::Table = toml::from_str(&text).map_err(|e| spec_err(e.to_string()))?;
            ConfigBuilder::new(table).map_err(|e| spec_err(e.to_string()))
        }
        (base, None) => {
            let name = base.as_deref().unwrap_or("paper");
            let mut scenario = toml::Table::new();
            scenario.insert("name".into(), toml::Value::String(name.into()));
            let mut table = toml::Table::new();
            table.insert("scenario".into(), toml::Value::Table(scenario));
            ConfigBuilder::new(table).map_err(|message| GridError::Spec {
                field: "base".into(),
                message: format!("{name:?}: {message}"),
            })
        }
    }
}

/// The run length of the spec, defaulted as `geokeep run` does.
fn protocol(spec: &GridSpec) -> Result<Protocol, GridError> {
    let bad = |field: &str, v: f64, message: &str| GridError::Spec {
        field: field.into(),
        message: format!("{v}: {message}"),
    };
    let days = spec.days.unwrap_or(Protocol::paper().days);
    if !(days.is_finite() && days > 0.0) {
        return Err(bad("days", days, "must be a finite number > 0"));
    }
    let Some(scored) = spec.scored_days else {
        return Ok(Protocol::scored_by_default(days));
    };
    if !(scored.is_finite() && scored > 0.0) {
        return Err(bad("scored_days", scored, "must be a finite number > 0"));
    }
    if scored > days {
        return Err(bad(
            "scored_days",
            scored,
            &format!("must not exceed days = {days}"),
        ));
    }
    Ok(Protocol {
        days,
        scored_days: scored,
    })
}

/// The factors of the spec, checked for shape: every axis a non-empty array, every zip group
/// of equal lengths, no axis twice, well-formed paths.
fn factors(spec: &GridSpec) -> Result<Vec<Factor>, GridError> {
    let mut out: Vec<Factor> = Vec::new();
    let mut seen: Vec<String> = Vec::new();
    let mut check_path = |path: &str| -> Result<(), GridError> {
        let axis_err = |message: &str| GridError::Axis {
            axis: path.into(),
            value: None,
            message: message.into(),
        };
        if path
            .split('.')
            .any(|s| s.trim().is_empty() || s.trim() != s)
        {
            return Err(axis_err(
                "is not a dotted configuration path (e.g. \"quantizer.kind\")",
            ));
        }
        if seen.iter().any(|p| p == path) {
            return Err(axis_err("appears twice in the spec"));
        }
        seen.push(path.into());
        Ok(())
    };
    let values = |path: &str, v: &toml::Value| -> Result<Vec<toml::Value>, GridError> {
        let axis_err = |message: &str| GridError::Axis {
            axis: path.into(),
            value: None,
            message: message.into(),
        };
        match v {
            toml::Value::Array(a) if a.is_empty() => {
                Err(axis_err("is empty: give it at least one value"))
            }
            toml::Value::Array(a) => Ok(a.iter().cloned().map(epoch_as_string).collect()),
            other => Err(axis_err(&format!(
                "must be an array of values, not {}",
                other.type_str()
            ))),
        }
    };
    for (path, v) in &spec.axes {
        check_path(path)?;
        out.push(Factor {
            paths: vec![path.clone()],
            levels: values(path, v)?.into_iter().map(|x| vec![x]).collect(),
            zipped: false,
        });
    }
    for (g, group) in spec.zip.iter().enumerate() {
        if group.is_empty() {
            return Err(GridError::Spec {
                field: format!("zip[{g}]"),
                message: "is empty: give it at least one axis".into(),
            });
        }
        let mut columns = Vec::new();
        for (path, v) in group {
            check_path(path)?;
            columns.push((path.clone(), values(path, v)?));
        }
        let n = columns[0].1.len();
        if let Some((p, c)) = columns.iter().find(|(_, c)| c.len() != n) {
            return Err(GridError::Axis {
                axis: p.clone(),
                value: None,
                message: format!(
                    "has {} values but \"{}\" in the same [[zip]] group has {n}: the axes of \
                     a group vary together and need equal lengths",
                    c.len(),
                    columns[0].0
                ),
            });
        }
        out.push(Factor {
            paths: columns.iter().map(|(p, _)| p.clone()).collect(),
            levels: (0..n)
                .map(|l| columns.iter().map(|(_, c)| c[l].clone()).collect())
                .collect(),
            zipped: true,
        });
    }
    Ok(out)
}

/// An unquoted TOML date-time as the string it spells (the epochs are strings).
fn epoch_as_string(v: toml::Value) -> toml::Value {
    match v {
        toml::Value::Datetime(d) => toml::Value::String(d.to_string()),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(text: &str) -> Result<Grid, GridError> {
        Grid::resolve(
            GridSpec::from_toml_str(text, Path::new("<test>"))?,
            Path::new("."),
        )
    }

    #[test]
    fn axes_keep_their_written_order_and_the_last_varies_fastest() {
        let g = grid(
            "name = \"t\"\ndays = 1\n[axes]\n\"quantizer.kind\" = [\"pwm\", \"continuous\"]\n\
             \"controller.weights.r_torque\" = [0.0, 1e4, 2e4]\n\
             \"controller.qp_mpc.horizon\" = [10]\n",
        )
        .unwrap();
        assert_eq!(
            g.axis_paths(),
            [
                "quantizer.kind",
                "controller.weights.r_torque",
                "controller.qp_mpc.horizon"
            ]
        );
        assert_eq!(g.cells.len(), 6);
        let kinds: Vec<_> = g
            .cells
            .iter()
            .map(|c| c.config.quantizer.kind.as_str())
            .collect();
        assert_eq!(
            kinds,
            [
                "pwm",
                "pwm",
                "pwm",
                "continuous",
                "continuous",
                "continuous"
            ]
        );
        let r: Vec<_> = g
            .cells
            .iter()
            .map(|c| c.config.controller.weights.r_torque)
            .collect();
        assert_eq!(r, [0.0, 1e4, 2e4, 0.0, 1e4, 2e4]);
        assert!(g
            .cells
            .iter()
            .all(|c| c.config.controller.qp_mpc.horizon == 10));
        assert_eq!(g.protocol.days, 1.0);
    }

    #[test]
    fn zip_groups_vary_together() {
        let g = grid(
            "name = \"t\"\n[axes]\n\"quantizer.kind\" = [\"pwm\", \"continuous\"]\n[[zip]]\n\
             \"scenario.epoch_utc\" = [\"2017-01-01T00:00:00Z\", 2026-06-01T00:00:00Z]\n\
             \"scenario.station_longitude_deg\" = [0.0, 75.0]\n",
        )
        .unwrap();
        assert_eq!(g.cells.len(), 4);
        let c = &g.cells[1].config;
        assert_eq!(c.scenario.epoch_utc, "2026-06-01T00:00:00Z");
        assert_eq!(c.scenario.station_longitude_deg, 75.0);
        assert_eq!(g.cells[2].config.scenario.station_longitude_deg, 0.0);
        assert_eq!(g.protocol, Protocol::paper());
    }

    #[test]
    fn zip_levels_are_checked_together() {
        // A sub-horizon longer than the base's horizon is valid only beside its own horizon.
        let g = grid(
            "name = \"t\"\n[[zip]]\n\"controller.qp_mpc.horizon\" = [15, 30]\n\
             \"controller.qp_mpc.inclination_horizon\" = [4, 30]\n",
        )
        .unwrap();
        assert_eq!(
            g.cells[1].config.controller.qp_mpc.inclination_horizon,
            Some(30)
        );
        let e = grid(
            "name = \"t\"\n[[zip]]\n\"controller.qp_mpc.horizon\" = [15, 20]\n\
             \"controller.qp_mpc.inclination_horizon\" = [4, 30]\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("controller.qp_mpc.horizon + controller.qp_mpc.inclination_horizon")
                && e.contains("20, 30"),
            "{e}"
        );
    }

    #[test]
    fn a_scenario_name_axis_starts_from_that_scenario() {
        let g =
            grid("name = \"t\"\n[axes]\n\"scenario.name\" = [\"paper\", \"realistic\"]\n").unwrap();
        assert_eq!(*g.cells[1].config, Config::builtin("realistic").unwrap());
        assert_eq!(*g.cells[0].config, Config::builtin("paper").unwrap());
    }

    #[test]
    fn bad_specs_name_the_axis_and_the_value() {
        let cases: &[(&str, &[&str])] = &[
            (
                "[axes]\n\"quantizer.knd\" = [\"pwm\"]\n",
                &["quantizer.knd", "knd"],
            ),
            (
                "[axes]\n\"nosuch.field\" = [1]\n",
                &["nosuch.field", "nosuch"],
            ),
            (
                "[axes]\n\"quantizer.kind\" = [\"pwm\", 3]\n",
                &["quantizer.kind", "3"],
            ),
            (
                "[axes]\n\"controller.dt_s\" = [\"hour\"]\n",
                &["controller.dt_s", "\"hour\""],
            ),
            (
                "[axes]\n\"spacecraft.mass_kg\" = [4000.0, -1.0]\n",
                &["spacecraft.mass_kg", "-1"],
            ),
            (
                "[axes]\n\"spacecraft.mass_kg\" = [nan]\n",
                &["spacecraft.mass_kg", "nan"],
            ),
            (
                "[axes]\n\"quantizer.kind\" = []\n",
                &["quantizer.kind", "empty"],
            ),
            (
                "[axes]\n\"quantizer.kind\" = \"pwm\"\n",
                &["quantizer.kind", "array"],
            ),
            (
                "[axes]\n\"controller.dt_s.x\" = [1]\n",
                &["controller.dt_s.x", "dt_s"],
            ),
            (
                "[axes]\n\"quantizer.kind\" = [\"pwm\", \"pwm\"]\n",
                &["listed twice"],
            ),
            (
                "[axes]\n\"quantizer.kind\" = [\"pwm\"]\n[[zip]]\n\"quantizer.kind\" = [\"pwm\"]\n",
                &["quantizer.kind", "twice"],
            ),
            (
                "[[zip]]\n\"spacecraft.mass_kg\" = [1.0, 2.0]\n\"controller.dt_s\" = [60.0]\n",
                &["controller.dt_s", "equal lengths"],
            ),
            ("days = -3\n", &["days", "-3"]),
            ("days = 2\nscored_days = 3\n", &["scored_days", "3"]),
            ("base = \"moon\"\n", &["base", "moon"]),
            ("bogus = 1\n", &["bogus"]),
        ];
        for (body, needles) in cases {
            let text = format!("name = \"t\"\n{body}");
            let e = grid(&text)
                .err()
                .unwrap_or_else(|| panic!("accepted:\n{text}"));
            let msg = e.to_string();
            for n in *needles {
                assert!(msg.contains(n), "{text}\n→ {msg}\n(missing {n:?})");
            }
        }
    }

    #[test]
    fn combinations_are_validated_too() {
        // Each value is valid alone on the base; a period of 10 h with the inter-sample
        // bounds is not.
        let dir = std::env::temp_dir().join(format!("geokeep-grid-spec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("base.toml"), "[controller]\nbounds = \"window\"\n").unwrap();
        let spec = GridSpec::from_toml_str(
            "name = \"t\"\nbase_config = \"base.toml\"\n[axes]\n\
             \"controller.dt_s\" = [3600.0, 36000.0]\n\
             \"controller.bounds\" = [\"window\", \"intersample\"]\n",
            Path::new("<test>"),
        )
        .unwrap();
        let e = Grid::resolve(spec, &dir).unwrap_err().to_string();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(e.contains("cell 3") && e.contains("controller.dt_s"), "{e}");
    }
}

//! `grid.toml` (the spec as resolved), the status of a grid directory, and the merge into
//! `grid.csv` and `report.md`.
//!
//! `grid.csv` has one row per cell of the spec, in the canonical order: `cell` (the id),
//! `status` (`ok` or `failed`), one column per axis named by its dotted path, then the measured
//! columns of [`MEASURED`] (read from each cell's [`Summary`]) and `error`, the error text of a
//! failed cell. Values are plain CSV (RFC 4180 quoting), readable by pandas and polars; an
//! empty field is a missing value. Every column but the clocked ones ([`CLOCKED_COLUMNS`]) is a
//! deterministic function of the spec: the same spec gives the same table whether its cells
//! ran on one thread, on several, or in shards.

use super::cell::{cell_state, cells_dir, display_value, CellState};
use super::spec::{Factor, Grid};
use super::GridError;
use crate::summary::{per_year, Summary, SCHEMA_VERSION};
use geokeep_sim::Protocol;
use serde::{Deserialize, Serialize};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// `DIR/grid.toml`: the spec as resolved, with its cell list. Every shard of a grid writes
/// the same text.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`SCHEMA_VERSION`] of the writer.
    pub schema_version: u32,
    /// The grid's name.
    pub name: String,
    /// The built-in base scenario, when the base is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<String>,
    /// The base configuration file as the spec names it, when the base is one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_config: Option<String>,
    /// Simulated days of every cell.
    pub days: f64,
    /// Scored days of every cell.
    pub scored_days: f64,
    /// The single axes, in order.
    pub axes: toml::Table,
    /// The `[[zip]]` groups, in order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub zip: Vec<toml::Table>,
    /// The cells, in the canonical order.
    pub cells: Vec<ManifestCell>,
}

/// One cell of [`Manifest`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestCell {
    /// Position in the canonical order.
    pub index: usize,
    /// Id (its directory under `cells/`).
    pub id: String,
    /// Hash of its resolved configuration.
    pub config_hash: String,
    /// Its value of every axis, in order.
    pub overrides: toml::Table,
}

impl ManifestCell {
    /// The values alone, `pwm, 10000.0`, for labels.
    pub fn label(&self) -> String {
        self.overrides
            .values()
            .map(display_value)
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// The cell's state in `dir`.
    fn state(&self, dir: &Path, protocol: Protocol) -> CellState {
        cell_state(dir, &self.id, &self.config_hash, protocol)
    }
}

impl Manifest {
    /// The manifest of a resolved grid.
    pub fn of(grid: &Grid) -> Self {
        let to_table = |f: &Factor| -> toml::Table {
            f.paths
                .iter()
                .enumerate()
                .map(|(j, p)| {
                    let column = f.levels.iter().map(|l| l[j].clone()).collect();
                    (p.clone(), toml::Value::Array(column))
                })
                .collect()
        };
        let mut axes = toml::Table::new();
        let mut zip = Vec::new();
        for f in &grid.factors {
            if f.zipped {
                zip.push(to_table(f));
            } else {
                axes.extend(to_table(f));
            }
        }
        Self {
            schema_version: SCHEMA_VERSION,
            name: grid.spec.name.clone(),
            base: match grid.spec.base_config {
                Some(_) => None,
                None => Some(grid.base.scenario.name.clone()),
            },
            base_config: grid.spec.base_config.clone(),
            days: grid.protocol.days,
            scored_days: grid.protocol.scored_days,
            axes,
            zip,
            cells: grid
                .cells
                .iter()
                .map(|c| ManifestCell {
                    index: c.index,
                    id: c.id.clone(),
                    config_hash: c.config_hash.clone(),
                    overrides: c.overrides.iter().cloned().collect(),
                })
                .collect(),
        }
    }

    /// The path of `grid.toml` in `dir`.
    pub fn path(dir: &Path) -> PathBuf {
        dir.join("grid.toml")
    }

    /// Writes `dir/grid.toml` atomically (creating `dir`).
    pub fn write(&self, dir: &Path) -> Result<(), GridError> {
        let path = Self::path(dir);
        let text = toml::to_string(self).expect("the manifest serialises");
        crate::atomic::write(&path, |w| {
            writeln!(
                w,
                "# The grid as resolved: its base, protocol, axes and cells (written by geokeep)."
            )?;
            w.write_all(text.as_bytes())
        })
        .map_err(GridError::from)
    }

    /// Reads `dir/grid.toml`.
    pub fn read(dir: &Path) -> Result<Self, GridError> {
        let path = Self::path(dir);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(GridError::NotAGrid(dir.to_path_buf()))
            }
            Err(e) => return Err(GridError::io(&path, e)),
        };
        toml::from_str(&text).map_err(|e| GridError::Parse {
            path,
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// The run length of every cell.
    pub fn protocol(&self) -> Protocol {
        Protocol {
            days: self.days,
            scored_days: self.scored_days,
        }
    }

    /// The factors (single axes, then zip groups), with their levels.
    pub fn factors(&self) -> Vec<Factor> {
        let of = |t: &toml::Table, zipped: bool| -> Vec<Factor> {
            let columns: Vec<(String, Vec<toml::Value>)> = t
                .iter()
                .map(|(p, v)| (p.clone(), v.as_array().cloned().unwrap_or_default()))
                .collect();
            if zipped {
                let n = columns.first().map_or(0, |c| c.1.len());
                vec![Factor {
                    paths: columns.iter().map(|c| c.0.clone()).collect(),
                    levels: (0..n)
                        .map(|l| columns.iter().map(|c| c.1[l].clone()).collect())
                        .collect(),
                    zipped,
                }]
            } else {
                columns
                    .into_iter()
                    .map(|(p, vals)| Factor {
                        paths: vec![p],
                        levels: vals.into_iter().map(|v| vec![v]).collect(),
                        zipped,
                    })
                    .collect()
            }
        };
        let mut out = of(&self.axes, false);
        for z in &self.zip {
            out.extend(of(z, true));
        }
        out
    }

    /// Every axis path in the canonical order.
    pub fn axis_paths(&self) -> Vec<String> {
        self.factors().into_iter().flat_map(|f| f.paths).collect()
    }
}

/// The state of every cell of a grid directory.
#[derive(Debug, Clone)]
pub struct GridStatus {
    /// `grid.toml`.
    pub manifest: Manifest,
    /// The state of each cell of the manifest, in order.
    pub states: Vec<CellState>,
    /// Directories under `cells/` that are no cell of the manifest: left over from an earlier
    /// spec, never read into the table.
    pub leftovers: Vec<String>,
}

impl GridStatus {
    /// Finished cells.
    pub fn finished(&self) -> usize {
        self.count(|s| matches!(s, CellState::Finished(_)))
    }
    /// Failed cells.
    pub fn failed(&self) -> usize {
        self.count(|s| matches!(s, CellState::Failed(_)))
    }
    /// Missing cells (never run, interrupted, or from another configuration).
    pub fn missing(&self) -> usize {
        self.count(|s| matches!(s, CellState::Missing))
    }
    fn count(&self, f: impl Fn(&CellState) -> bool) -> usize {
        self.states.iter().filter(|s| f(s)).count()
    }

    /// The ids of the cells in a state.
    pub fn ids(&self, f: impl Fn(&CellState) -> bool) -> Vec<&str> {
        self.manifest
            .cells
            .iter()
            .zip(&self.states)
            .filter(|(_, s)| f(s))
            .map(|(c, _)| c.id.as_str())
            .collect()
    }
}

/// Reads the state of every cell of the grid in `dir`.
pub fn status(dir: &Path) -> Result<GridStatus, GridError> {
    let manifest = Manifest::read(dir)?;
    let protocol = manifest.protocol();
    let states = manifest
        .cells
        .iter()
        .map(|c| c.state(dir, protocol))
        .collect();
    let cells = cells_dir(dir);
    let mut leftovers = Vec::new();
    match std::fs::read_dir(&cells) {
        Ok(entries) => {
            for e in entries {
                let e = e.map_err(|e| GridError::io(&cells, e))?;
                let name = e.file_name().to_string_lossy().into_owned();
                if !manifest.cells.iter().any(|c| c.id == name) {
                    leftovers.push(name);
                }
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(e) => return Err(GridError::io(&cells, e)),
    }
    leftovers.sort();
    Ok(GridStatus {
        manifest,
        states,
        leftovers,
    })
}

/// A number of a measured column.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measure {
    /// A real number (empty in the CSV when not finite).
    Real(f64),
    /// A count.
    Count(u64),
}

impl Measure {
    /// As a real number.
    pub fn value(self) -> f64 {
        match self {
            Measure::Real(x) => x,
            Measure::Count(n) => n as f64,
        }
    }

    fn csv(self) -> String {
        match self {
            Measure::Real(x) if x.is_finite() => format!("{x:?}"),
            Measure::Real(_) => String::new(),
            Measure::Count(n) => n.to_string(),
        }
    }
}

/// A measured column: its name and how it is read from a cell's summary.
pub type MeasuredColumn = (&'static str, fn(&Summary) -> Measure);

fn dv_thruster(s: &Summary, i: usize) -> Measure {
    Measure::Real(per_year(
        s.metrics.delta_v_m_s.per_thruster[i],
        s.days_scored,
    ))
}

fn ops_day_mean(s: &Summary, i: usize) -> Measure {
    Measure::Real(s.operations.ignitions_per_day_mean[i])
}

/// The smallest of the present values (NaN, an empty cell, when none is).
fn min_of(v: &[Option<f64>]) -> f64 {
    v.iter().flatten().copied().fold(f64::NAN, f64::min)
}

/// The measured columns of `grid.csv`, after the axes, in order. Fractions are of the scored
/// time (`time`: on the truth at every integration step) or of the control samples
/// (`samples`); Δv is per Julian year over the scored window.
pub const MEASURED: &[MeasuredColumn] = &[
    ("dv_total_m_s_per_yr", |s| {
        Measure::Real(s.metrics.delta_v_m_s.total_per_year)
    }),
    ("dv_out_of_plane_m_s_per_yr", |s| {
        Measure::Real(s.out_of_plane_per_year_m_s())
    }),
    ("dv_out_of_plane_ideal_m_s_per_yr", |s| {
        Measure::Real(s.delta_v_split.out_of_plane_ideal_m_s_per_yr)
    }),
    ("out_of_plane_efficiency_ratio", |s| {
        Measure::Real(
            s.delta_v_split
                .out_of_plane_efficiency_ratio
                .unwrap_or(f64::NAN),
        )
    }),
    ("dv_thruster_1_m_s_per_yr", |s| dv_thruster(s, 0)),
    ("dv_thruster_2_m_s_per_yr", |s| dv_thruster(s, 1)),
    ("dv_thruster_3_m_s_per_yr", |s| dv_thruster(s, 2)),
    ("dv_thruster_4_m_s_per_yr", |s| dv_thruster(s, 3)),
    ("station_outside_time_fraction", |s| {
        Measure::Real(s.metrics.station_keeping.time_outside_fraction)
    }),
    ("station_outside_samples_fraction", |s| {
        Measure::Real(s.metrics.station_keeping.samples_outside_fraction)
    }),
    ("attitude_outside_time_fraction", |s| {
        Measure::Real(s.metrics.attitude.time_outside_fraction)
    }),
    ("attitude_outside_samples_fraction", |s| {
        Measure::Real(s.metrics.attitude.samples_outside_fraction)
    }),
    ("max_abs_lat_deg", |s| {
        Measure::Real(s.metrics.station_keeping.max_abs_lat_deg)
    }),
    ("max_abs_lon_deg", |s| {
        Measure::Real(s.metrics.station_keeping.max_abs_lon_deg)
    }),
    ("max_abs_att_err_deg", |s| {
        Measure::Real(
            s.metrics
                .attitude
                .max_abs_err_deg
                .iter()
                .fold(0.0_f64, |a, &b| a.max(b)),
        )
    }),
    ("wheel_max_rad_s", |s| {
        Measure::Real(s.metrics.wheels.max_abs_speed_rad_s)
    }),
    ("wheel_trend_rad_s_per_day", |s| {
        Measure::Real(s.metrics.wheels.trend_rad_s_per_day)
    }),
    ("pulses", |s| {
        Measure::Count(s.metrics.firings.pulses_per_thruster.iter().sum())
    }),
    ("solve_median_us", |s| {
        Measure::Real(s.metrics.solver.median_solve_us)
    }),
    ("solve_p99_us", |s| {
        Measure::Real(s.metrics.solver.p99_solve_us)
    }),
    ("solve_max_us", |s| {
        Measure::Real(s.metrics.solver.max_solve_us)
    }),
    ("failures", |s| Measure::Count(s.metrics.solver.failures)),
    ("numerical_failures", |s| {
        Measure::Count(s.metrics.solver.numerical_failures)
    }),
    ("fallbacks", |s| Measure::Count(s.metrics.solver.fallbacks)),
    ("ignitions_total", |s| {
        Measure::Count(s.operations.ignitions_per_thruster.iter().sum())
    }),
    ("ignitions_per_day_mean_1", |s| ops_day_mean(s, 0)),
    ("ignitions_per_day_mean_2", |s| ops_day_mean(s, 1)),
    ("ignitions_per_day_mean_3", |s| ops_day_mean(s, 2)),
    ("ignitions_per_day_mean_4", |s| ops_day_mean(s, 3)),
    ("ignitions_per_day_max", |s| {
        Measure::Count(
            s.operations
                .ignitions_per_day_max
                .iter()
                .copied()
                .max()
                .unwrap_or(0),
        )
    }),
    ("shortest_burn_s", |s| {
        Measure::Real(min_of(&s.operations.shortest_burn_s))
    }),
    ("shortest_gap_s", |s| {
        Measure::Real(min_of(&s.operations.shortest_gap_s))
    }),
    ("on_time_s", |s| {
        Measure::Real(s.operations.on_time_s.iter().sum())
    }),
    ("shadow_on_time_s", |s| {
        Measure::Real(s.operations.shadow_on_time_s.iter().sum())
    }),
    ("life_use_per_year_max", |s| {
        Measure::Real(
            s.operations
                .life_use_per_year
                .iter()
                .flatten()
                .copied()
                .fold(f64::NAN, f64::max),
        )
    }),
    ("dropped_impulse_share", |s| {
        Measure::Real(s.operations.dropped_share)
    }),
    ("nav_position_error_rms_radial_m", |s| {
        Measure::Real(s.navigation.position_error_rms_m[0])
    }),
    ("nav_position_error_rms_along_m", |s| {
        Measure::Real(s.navigation.position_error_rms_m[1])
    }),
    ("nav_position_error_rms_cross_m", |s| {
        Measure::Real(s.navigation.position_error_rms_m[2])
    }),
    ("nav_position_error_max_m", |s| {
        Measure::Real(
            s.navigation
                .position_error_max_m
                .iter()
                .fold(0.0_f64, |a, &b| a.max(b)),
        )
    }),
    ("nav_nees_mean", |s| {
        Measure::Real(s.navigation.nees_mean.unwrap_or(f64::NAN))
    }),
    ("nav_outliers_rejected", |s| {
        Measure::Count(s.navigation.outliers_rejected)
    }),
    ("fleet_satellites", |s| {
        fleet_figure(s, |f| f.satellites.len() as f64)
    }),
    ("fleet_closest_approach_km", |s| {
        fleet_figure(s, |f| f.closest_approach_km)
    }),
    ("fleet_time_below_min_separation_s", |s| {
        fleet_figure(s, |f| f.time_below_min_separation_s)
    }),
    ("fleet_dv_mean_m_s_per_yr", |s| {
        fleet_figure(s, |f| {
            f.satellites
                .iter()
                .map(|x| x.delta_v_m_s_per_yr)
                .sum::<f64>()
                / f.satellites.len() as f64
        })
    }),
    ("fleet_dv_max_m_s_per_yr", |s| {
        fleet_max(s, |x| x.delta_v_m_s_per_yr)
    }),
    ("fleet_station_outside_time_fraction_max", |s| {
        fleet_max(s, |x| x.station_outside_time_fraction)
    }),
    ("fleet_attitude_outside_time_fraction_max", |s| {
        fleet_max(s, |x| x.attitude_outside_time_fraction)
    }),
    ("fleet_ignitions_total", |s| {
        fleet_figure(s, |f| f.satellites.iter().map(|x| x.ignitions as f64).sum())
    }),
    ("warnings", |s| Measure::Count(s.warnings.len() as u64)),
    ("wall_time_s", |s| Measure::Real(s.wall_time_s)),
];

/// A figure of a fleet cell's `fleet` object (empty for a single satellite).
fn fleet_figure(s: &Summary, f: impl Fn(&crate::fleet::FleetSummary) -> f64) -> Measure {
    Measure::Real(s.fleet.as_ref().map_or(f64::NAN, f))
}

/// The largest of a figure over a fleet cell's satellites (empty for a single satellite).
fn fleet_max(s: &Summary, f: impl Fn(&crate::fleet::SatelliteFigures) -> f64) -> Measure {
    fleet_figure(s, |fl| {
        fl.satellites.iter().map(&f).fold(f64::NAN, f64::max)
    })
}

/// The columns measured with a clock, which differ from run to run of the same cell.
pub const CLOCKED_COLUMNS: [&str; 4] = [
    "solve_median_us",
    "solve_p99_us",
    "solve_max_us",
    "wall_time_s",
];

/// One row of the grid: a cell and what it measured (the summary's columns only, so that the
/// report holds a few numbers per cell, not its summaries).
#[derive(Debug, Clone)]
pub struct Row {
    /// Position in the canonical order.
    pub index: usize,
    /// Id.
    pub id: String,
    /// Its value of every axis, in the order of the axis columns.
    pub values: Vec<toml::Value>,
    /// The values alone, for labels.
    pub label: String,
    /// The measured columns ([`MEASURED`]), or the error of a failed cell.
    pub measured: Result<Vec<Measure>, String>,
    /// The cell's warnings.
    pub warnings: Vec<String>,
}

impl Row {
    /// The measured column `name` of a finished cell.
    pub fn get(&self, name: &str) -> Option<f64> {
        let i = MEASURED.iter().position(|(n, _)| *n == name)?;
        self.measured.as_ref().ok().map(|m| m[i].value())
    }
}

/// What a merge wrote.
#[derive(Debug, Clone)]
pub struct Merged {
    /// `DIR/grid.csv`.
    pub csv: PathBuf,
    /// One row per cell, in the spec's order: what `grid.csv` holds, for the report.
    pub rows: Vec<Row>,
    /// The status it merged.
    pub status: GridStatus,
}

/// Checks that every cell of the grid in `dir` is finished or failed, then writes `grid.csv`
/// and returns its rows (for the report, `geokeep_report::grid`). Missing cells are an error
/// that lists them, and nothing is written; failed cells are rows with `status = failed` (the
/// caller decides the exit status).
pub fn merge(dir: &Path) -> Result<Merged, GridError> {
    let status = status(dir)?;
    let missing = status.ids(|s| matches!(s, CellState::Missing));
    if !missing.is_empty() {
        let mut list = missing
            .iter()
            .take(20)
            .copied()
            .collect::<Vec<_>>()
            .join(", ");
        if missing.len() > 20 {
            list.push_str(&format!(", … ({} more)", missing.len() - 20));
        }
        return Err(GridError::Unfinished {
            count: missing.len(),
            total: status.manifest.cells.len(),
            list,
        });
    }
    let paths = status.manifest.axis_paths();
    let csv = dir.join("grid.csv");
    let mut rows = Vec::with_capacity(status.states.len());
    crate::atomic::write(&csv, |w| {
        let header: Vec<String> = ["cell", "status"]
            .into_iter()
            .map(String::from)
            .chain(paths.iter().cloned())
            .chain(MEASURED.iter().map(|(n, _)| n.to_string()))
            .chain(std::iter::once("error".to_string()))
            .collect();
        write_record(w, &header)?;
        for (cell, state) in status.manifest.cells.iter().zip(&status.states) {
            let values: Vec<toml::Value> = paths
                .iter()
                .map(|p| {
                    cell.overrides
                        .get(p)
                        .cloned()
                        .unwrap_or_else(|| toml::Value::String(String::new()))
                })
                .collect();
            let (measured, warnings) = match state {
                CellState::Finished(s) => (
                    Ok(MEASURED.iter().map(|(_, f)| f(s)).collect::<Vec<_>>()),
                    s.warnings.clone(),
                ),
                CellState::Failed(e) => (Err(e.clone()), Vec::new()),
                CellState::Missing => unreachable!("checked above"),
            };
            let mut record = vec![
                cell.id.clone(),
                if measured.is_ok() { "ok" } else { "failed" }.to_string(),
            ];
            record.extend(values.iter().map(display_value));
            match &measured {
                Ok(m) => {
                    record.extend(m.iter().map(|x| x.csv()));
                    record.push(String::new());
                }
                Err(e) => {
                    record.extend(MEASURED.iter().map(|_| String::new()));
                    record.push(e.clone());
                }
            }
            write_record(w, &record)?;
            rows.push(Row {
                index: cell.index,
                id: cell.id.clone(),
                values,
                label: cell.label(),
                measured,
                warnings,
            });
        }
        Ok::<(), std::io::Error>(())
    })?;
    Ok(Merged { csv, rows, status })
}

/// One CSV record, RFC 4180: fields with a comma, quote or line break are quoted.
fn write_record(w: &mut impl std::io::Write, fields: &[String]) -> std::io::Result<()> {
    let line: Vec<String> = fields
        .iter()
        .map(|f| {
            if f.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", f.replace('"', "\"\""))
            } else {
                f.clone()
            }
        })
        .collect();
    writeln!(w, "{}", line.join(","))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        let mut out = Vec::new();
        write_record(
            &mut out,
            &[
                "a".into(),
                "b,c".into(),
                "say \"x\"".into(),
                "l1\nl2".into(),
                "".into(),
            ],
        )
        .unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "a,\"b,c\",\"say \"\"x\"\"\",\"l1\nl2\",\n"
        );
    }

    #[test]
    fn measured_columns_are_unique_and_include_the_clocked_ones() {
        let names: Vec<&str> = MEASURED.iter().map(|(n, _)| *n).collect();
        for (i, n) in names.iter().enumerate() {
            assert!(!names[..i].contains(n), "{n} twice");
        }
        for c in CLOCKED_COLUMNS {
            assert!(names.contains(&c), "{c}");
        }
    }
}

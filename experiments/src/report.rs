//! The report generator: reads finished run directories (see [`crate::run`]) and writes
//! `report.md` with SVG figures under `figures/`.
//!
//! A report directory holds one run directory per case, `<dir>/<case>/`, each with
//! `summary.json`, `timeseries.csv` and `config.toml`. [`write_report`] writes
//!
//! 1. the title and a preamble,
//! 2. a table of the paper's figures against geokeep's (ratio, and hit or miss of a band),
//! 3. a table of constraints and resources per case,
//! 4. figures analogous to the paper's Figs. 2–5 (station keeping, attitude, wheels, thrust
//!    and gimbal angles) for up to two cases, and the Δv accumulation of every finished case,
//! 5. closing notes.
//!
//! `summary.json` is read as untyped JSON and looked up by key path, so keys added later are
//! ignored; `timeseries.csv` columns are looked up by header name. Every file is written to a
//! temporary name in its directory and renamed into place, `report.md` last.
//!
//! Quantities are SI inside (s, m, rad, N); degrees, days, kilometres and millinewtons appear
//! only in the files read and in the tables and figures written.

use crate::figures::{self, Curve, Panel};
use geokeep_model::constants::{DAY_S, JULIAN_YEAR_S};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::HashMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// One case of a report: a run directory `<report dir>/<name>/` and what the paper says of it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReportCase {
    /// Directory name of the run, e.g. `"continuous"`.
    pub name: String,
    /// One line for the tables, e.g. `"QP MPC, ideal throttle"`.
    pub description: String,
    /// The paper's figure this case is compared with, if any.
    pub paper: Option<PaperFigure>,
    /// `Some(reason)` when the run did not finish: the case is listed, not read or plotted.
    pub failed: Option<String>,
}

/// A figure the paper reports, and how close geokeep must come to it.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PaperFigure {
    /// What the figure is, e.g. `"annual Δv"` or `"out-of-plane Δv"`.
    pub label: String,
    /// Which geokeep number it is compared with.
    pub metric: PaperMetric,
    /// The paper's value (m/s per year), e.g. 84.3.
    pub value_m_s_per_year: f64,
    /// Relative half-width of the acceptance band, e.g. `Some(0.20)` for "within ±20 %".
    pub band_fraction: Option<f64>,
}

impl PaperFigure {
    /// Whether `value_m_s_per_year` lies within the band around the paper's value
    /// (`|value / paper − 1| ≤ band`); `None` without a band or when either value is not a
    /// finite number or the paper's value is zero.
    pub fn within_band(&self, value_m_s_per_year: f64) -> Option<bool> {
        let band = self.band_fraction?;
        let ratio = ratio(value_m_s_per_year, self.value_m_s_per_year)?;
        Some((ratio - 1.0).abs() <= band)
    }
}

/// The geokeep number a [`PaperFigure`] is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PaperMetric {
    /// Total Δv of all thrusters per Julian year over the scored window
    /// (`delta_v_m_s.total_per_year`).
    TotalDeltaV,
    /// Net cross-track (out-of-plane) Δv, `delta_v_m_s.hill_net[2]`, scaled to a Julian year
    /// by the scored days.
    OutOfPlaneDeltaV,
}

impl PaperMetric {
    /// A short description for the tables.
    pub fn description(self) -> &'static str {
        match self {
            PaperMetric::TotalDeltaV => "total Δv per year",
            PaperMetric::OutOfPlaneDeltaV => "out-of-plane Δv per year",
        }
    }
}

/// Why a report could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file or directory could not be read or written.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A JSON file is not valid JSON.
    #[error("{}: {message}", .path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A required key is missing from a JSON file.
    #[error("{}: missing key `{key}`", .path.display())]
    MissingKey {
        /// The file.
        path: PathBuf,
        /// The dotted key path, e.g. `solver.p99_solve_us`.
        key: String,
    },
    /// A key of a JSON or TOML file has a value of the wrong kind.
    #[error("{}: key `{key}`: {message}", .path.display())]
    BadValue {
        /// The file.
        path: PathBuf,
        /// The dotted key path.
        key: String,
        /// What was expected and found.
        message: String,
    },
    /// A required column is missing from a CSV header.
    #[error("{}: missing column `{column}`", .path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column name.
        column: String,
    },
    /// A CSV line is malformed.
    #[error("{}: line {line}: {message}", .path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The line number (1-based, the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A TOML file is not valid TOML.
    #[error("{}: {message}", .path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("{}: drawing failed: {message}", .path.display())]
    Plot {
        /// The figure's file.
        path: PathBuf,
        /// The drawing error.
        message: String,
    },
    /// A case name is not a plain directory name.
    #[error("case name {0:?} is not a plain directory name")]
    BadCaseName(String),
}

/// Writes `bytes` to `path` atomically ([`crate::atomic::write_with`]).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    crate::atomic::write_with(path, |w| w.write_all(bytes)).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Reads a whole text file, the error naming it.
fn read_text(path: &Path) -> Result<String, ReportError> {
    std::fs::read_to_string(path).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// `value / reference`, when both are finite and the reference is not zero.
fn ratio(value: f64, reference: f64) -> Option<f64> {
    (value.is_finite() && reference.is_finite() && reference != 0.0).then(|| value / reference)
}

// ---------------------------------------------------------------------------------------------
// Reading a run directory
// ---------------------------------------------------------------------------------------------

/// A JSON document and its file, for look-ups by dotted key path.
struct JsonDoc {
    path: PathBuf,
    root: Value,
}

impl JsonDoc {
    /// Reads and parses `path`.
    fn read(path: &Path) -> Result<Self, ReportError> {
        let text = read_text(path)?;
        let root = serde_json::from_str(&text).map_err(|e| ReportError::Json {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            root,
        })
    }

    /// The value at a dotted key path, e.g. `solver.p99_solve_us`.
    fn value(&self, key: &str) -> Result<&Value, ReportError> {
        key.split('.')
            .try_fold(&self.root, |v, part| v.get(part))
            .ok_or_else(|| ReportError::MissingKey {
                path: self.path.clone(),
                key: key.into(),
            })
    }

    /// A number (JSON `null`, which is how a non-finite number is written, reads as NaN).
    fn number_of(&self, value: &Value, key: &str) -> Result<f64, ReportError> {
        match value {
            Value::Null => Ok(f64::NAN),
            v => v.as_f64().ok_or_else(|| ReportError::BadValue {
                path: self.path.clone(),
                key: key.into(),
                message: format!("expected a number, found {v}"),
            }),
        }
    }

    /// The number at `key`.
    fn number(&self, key: &str) -> Result<f64, ReportError> {
        self.number_of(self.value(key)?, key)
    }

    /// The array of exactly `N` numbers at `key`.
    fn numbers<const N: usize>(&self, key: &str) -> Result<[f64; N], ReportError> {
        let bad = |message: String| ReportError::BadValue {
            path: self.path.clone(),
            key: key.into(),
            message,
        };
        let array = match self.value(key)? {
            Value::Array(a) => a,
            v => return Err(bad(format!("expected an array of {N} numbers, found {v}"))),
        };
        if array.len() != N {
            return Err(bad(format!(
                "expected {N} numbers, found {} elements",
                array.len()
            )));
        }
        let mut out = [0.0; N];
        for (i, v) in array.iter().enumerate() {
            out[i] = self.number_of(v, &format!("{key}[{i}]"))?;
        }
        Ok(out)
    }
}

/// The scored figures of one run, from its `summary.json` (SI).
#[derive(Debug, Clone)]
struct RunSummary {
    simulated_s: f64,
    scored_s: f64,
    dv_per_year_m_s: f64,
    dv_hill_m_s: [f64; 3],
    max_abs_lat_rad: f64,
    max_abs_lon_rad: f64,
    sk_outside_fraction: f64,
    att_max_abs_rad: [f64; 3],
    att_outside_fraction: f64,
    wheel_max_rad_s: f64,
    wheel_final_rad_s: f64,
    wheel_trend_rad_s2: f64,
    pulses: [f64; 4],
    solve_median_s: f64,
    solve_p99_s: f64,
    solve_max_s: f64,
    solver_failures: f64,
    solver_fallbacks: f64,
    wall_time_s: f64,
}

impl RunSummary {
    /// Reads `summary.json`; a missing key is an error naming the file and the key path.
    fn read(path: &Path) -> Result<Self, ReportError> {
        let j = JsonDoc::read(path)?;
        let deg = |key: &str| j.number(key).map(f64::to_radians);
        let us = |key: &str| j.number(key).map(|v| v * 1e-6);
        let att: [f64; 3] = j.numbers("attitude.max_abs_err_deg")?;
        Ok(Self {
            simulated_s: j.number("days_simulated")? * DAY_S,
            scored_s: j.number("days_scored")? * DAY_S,
            dv_per_year_m_s: j.number("delta_v_m_s.total_per_year")?,
            dv_hill_m_s: j.numbers("delta_v_m_s.hill_net")?,
            max_abs_lat_rad: deg("station_keeping.max_abs_lat_deg")?,
            max_abs_lon_rad: deg("station_keeping.max_abs_lon_deg")?,
            sk_outside_fraction: j.number("station_keeping.time_outside_fraction")?,
            att_max_abs_rad: att.map(f64::to_radians),
            att_outside_fraction: j.number("attitude.time_outside_fraction")?,
            wheel_max_rad_s: j.number("wheels.max_abs_speed_rad_s")?,
            wheel_final_rad_s: j.number("wheels.final_abs_speed_rad_s")?,
            wheel_trend_rad_s2: j.number("wheels.trend_rad_s_per_day")? / DAY_S,
            pulses: j.numbers("firings.pulses_per_thruster")?,
            solve_median_s: us("solver.median_solve_us")?,
            solve_p99_s: us("solver.p99_solve_us")?,
            solve_max_s: us("solver.max_solve_us")?,
            solver_failures: j.number("solver.failures")?,
            solver_fallbacks: j.number("solver.fallbacks")?,
            wall_time_s: j.number("wall_time_s")?,
        })
    }

    /// Start of the scored window (s from the start of the run).
    fn scored_start_s(&self) -> f64 {
        (self.simulated_s - self.scored_s).max(0.0)
    }

    /// Net out-of-plane Δv over the scored window scaled to a Julian year (m/s per year).
    fn out_of_plane_per_year_m_s(&self) -> f64 {
        if self.scored_s > 0.0 {
            self.dv_hill_m_s[2] * JULIAN_YEAR_S / self.scored_s
        } else {
            f64::NAN
        }
    }

    /// The number compared with a paper figure (m/s per year).
    fn metric(&self, metric: PaperMetric) -> f64 {
        match metric {
            PaperMetric::TotalDeltaV => self.dv_per_year_m_s,
            PaperMetric::OutOfPlaneDeltaV => self.out_of_plane_per_year_m_s(),
        }
    }
}

/// The hourly time series of one run, from its `timeseries.csv` (SI).
#[derive(Debug, Clone, Default)]
struct TimeSeries {
    t_s: Vec<f64>,
    lat_rad: Vec<f64>,
    lon_rad: Vec<f64>,
    dr_h_m: [Vec<f64>; 3],
    att_err_rad: [Vec<f64>; 3],
    wheel_rad_s: [Vec<f64>; 3],
    thrust_n: [Vec<f64>; 4],
    gamma_rad: [Vec<f64>; 4],
    dv_cum_m_s: Vec<f64>,
}

/// The columns of `timeseries.csv` the report reads.
const TIMESERIES_COLUMNS: [&str; 21] = [
    "t_s",
    "lat_deg",
    "lon_deg",
    "dr_h1_m",
    "dr_h2_m",
    "dr_h3_m",
    "att_err_1_deg",
    "att_err_2_deg",
    "att_err_3_deg",
    "wheel_1_rad_s",
    "wheel_2_rad_s",
    "wheel_3_rad_s",
    "thrust_1_N",
    "thrust_2_N",
    "thrust_3_N",
    "thrust_4_N",
    "gamma_1_deg",
    "gamma_2_deg",
    "gamma_3_deg",
    "gamma_4_deg",
    "dv_cum_m_s",
];

impl TimeSeries {
    /// Reads `timeseries.csv`, looking columns up by header name.
    fn read(path: &Path) -> Result<Self, ReportError> {
        let text = read_text(path)?;
        let mut lines = text.lines().enumerate();
        let header: Vec<&str> = match lines.next() {
            Some((_, h)) => h.split(',').map(str::trim).collect(),
            None => {
                return Err(ReportError::Csv {
                    path: path.to_path_buf(),
                    line: 1,
                    message: "empty file, expected a header".into(),
                })
            }
        };
        let position: HashMap<&str, usize> =
            header.iter().enumerate().map(|(i, h)| (*h, i)).collect();
        let index = TIMESERIES_COLUMNS
            .iter()
            .map(|name| {
                position
                    .get(name)
                    .copied()
                    .ok_or_else(|| ReportError::MissingColumn {
                        path: path.to_path_buf(),
                        column: (*name).into(),
                    })
            })
            .collect::<Result<Vec<usize>, _>>()?;
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); TIMESERIES_COLUMNS.len()];
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let csv_err = |message: String| ReportError::Csv {
                path: path.to_path_buf(),
                line: i + 1,
                message,
            };
            let fields: Vec<&str> = line.split(',').collect();
            if fields.len() != header.len() {
                return Err(csv_err(format!(
                    "expected {} fields, found {}",
                    header.len(),
                    fields.len()
                )));
            }
            for ((column, &k), name) in columns.iter_mut().zip(&index).zip(TIMESERIES_COLUMNS) {
                let field = fields[k].trim();
                let v = field
                    .parse::<f64>()
                    .map_err(|_| csv_err(format!("column `{name}`: {field:?} is not a number")))?;
                column.push(v);
            }
        }
        let mut c = columns.into_iter();
        let mut next = || c.next().unwrap_or_default();
        let rad = |v: Vec<f64>| v.into_iter().map(f64::to_radians).collect::<Vec<f64>>();
        Ok(Self {
            t_s: next(),
            lat_rad: rad(next()),
            lon_rad: rad(next()),
            dr_h_m: [next(), next(), next()],
            att_err_rad: [rad(next()), rad(next()), rad(next())],
            wheel_rad_s: [next(), next(), next()],
            thrust_n: [next(), next(), next(), next()],
            gamma_rad: [rad(next()), rad(next()), rad(next()), rad(next())],
            dv_cum_m_s: next(),
        })
    }

    /// The control period (s): the spacing of the first two samples, one hour without two.
    fn period_s(&self) -> f64 {
        match self.t_s.as_slice() {
            [a, b, ..] if b > a => b - a,
            _ => 3600.0,
        }
    }
}

/// The station-keeping and pointing windows of a run (rad).
#[derive(Debug, Clone, Copy)]
struct Windows {
    lon_rad: f64,
    lat_rad: f64,
    att_rad: [f64; 3],
}

impl Windows {
    /// Reads `[windows]` of `config.toml`; absent keys (or an absent file) give the paper's
    /// windows, ±0.01° in longitude and latitude and ±0.02° about each attitude axis.
    fn read(path: &Path) -> Result<Self, ReportError> {
        let mut w = Self {
            lon_rad: 0.01_f64.to_radians(),
            lat_rad: 0.01_f64.to_radians(),
            att_rad: [0.02_f64.to_radians(); 3],
        };
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(w),
            Err(source) => {
                return Err(ReportError::Io {
                    path: path.to_path_buf(),
                    source,
                })
            }
        };
        let table: toml::Table = toml::from_str(&text).map_err(|e| ReportError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let Some(windows) = table.get("windows") else {
            return Ok(w);
        };
        let bad = |key: &str, v: &toml::Value| ReportError::BadValue {
            path: path.to_path_buf(),
            key: format!("windows.{key}"),
            message: format!("expected a number of degrees, found {v}"),
        };
        let number = |key: &str, v: &toml::Value| match v {
            toml::Value::Float(f) => Ok(*f),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(bad(key, other)),
        };
        if let Some(v) = windows.get("longitude_deg") {
            w.lon_rad = number("longitude_deg", v)?.to_radians();
        }
        if let Some(v) = windows.get("latitude_deg") {
            w.lat_rad = number("latitude_deg", v)?.to_radians();
        }
        match windows.get("attitude_deg") {
            None => {}
            Some(toml::Value::Array(a)) if a.len() == 3 => {
                for (i, v) in a.iter().enumerate() {
                    w.att_rad[i] = number(&format!("attitude_deg[{i}]"), v)?.to_radians();
                }
            }
            Some(v @ toml::Value::Array(_)) => return Err(bad("attitude_deg", v)),
            Some(v) => w.att_rad = [number("attitude_deg", v)?.to_radians(); 3],
        }
        Ok(w)
    }
}

/// A finished run: its summary, time series and windows.
struct CaseRun {
    summary: RunSummary,
    series: TimeSeries,
    windows: Windows,
}

impl CaseRun {
    /// Reads the run directory `dir`.
    fn read(dir: &Path) -> Result<Self, ReportError> {
        Ok(Self {
            summary: RunSummary::read(&dir.join("summary.json"))?,
            series: TimeSeries::read(&dir.join("timeseries.csv"))?,
            windows: Windows::read(&dir.join("config.toml"))?,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// Formatting
// ---------------------------------------------------------------------------------------------

/// `x` with about `digits` significant digits; "—" when not finite.
fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        return format!("{:.*e}", digits.saturating_sub(1), x);
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A count; "—" when not finite.
fn count(x: f64) -> String {
    if x.is_finite() {
        format!("{}", x.round() as i64)
    } else {
        "—".into()
    }
}

/// A number as short as it is exact to six decimals (e.g. 20, 12.5).
fn plain(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e6)
}

/// Text safe inside a Markdown table cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|")
        .replace(['\n', '\r'], " ")
        .trim()
        .to_string()
}

/// A case name as a file-name fragment.
fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// Tables
// ---------------------------------------------------------------------------------------------

/// The table of the paper's figures against geokeep's.
fn paper_table(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    let mut md = String::from(
        "| Case | Description | Paper figure | geokeep (m/s/yr) | Ratio geokeep/paper | Band |\n\
         |---|---|---|---:|---:|---|\n",
    );
    for (case, run) in cases.iter().zip(runs) {
        let name = format!("`{}`", cell(&case.name));
        let description = cell(&case.description);
        let Some(paper) = &case.paper else {
            let value = if run.is_some() { "—" } else { "failed" };
            let _ = writeln!(md, "| {name} | {description} | — | {value} | — | — |");
            continue;
        };
        let figure = format!(
            "{}: {} m/s/yr ({})",
            cell(&paper.label),
            plain(paper.value_m_s_per_year),
            paper.metric.description()
        );
        let band_text = |hit: Option<bool>| match (paper.band_fraction, hit) {
            (Some(b), Some(h)) => format!(
                "within ±{} %: {}",
                plain(100.0 * b),
                if h { "yes" } else { "no" }
            ),
            (Some(b), None) => format!("within ±{} %: —", plain(100.0 * b)),
            (None, _) => "—".into(),
        };
        match run {
            Some(r) => {
                let value = r.summary.metric(paper.metric);
                let ratio =
                    ratio(value, paper.value_m_s_per_year).map_or("—".into(), |q| sig(q, 3));
                let band = band_text(paper.within_band(value));
                let _ = writeln!(
                    md,
                    "| {name} | {description} | {figure} | {} | {ratio} | {band} |",
                    sig(value, 4)
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {name} | {description} | {figure} | failed | — | {} |",
                    band_text(None)
                );
            }
        }
    }
    md
}

/// The table of constraints and resources per case.
fn resources_table(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    const COLUMNS: usize = 15;
    let mut md = String::from(
        "| Case | Days scored / simulated | Δv/yr total (m/s) | Out-of-plane Δv/yr (m/s) \
         | Max \\|lat\\| (deg) | Max \\|lon\\| (deg) | SK time outside (%) \
         | Max att. error p1 / p2 / p3 (deg) | Att. time outside (%) \
         | Wheel speed max / final (rad/s) | Wheel trend (rad/s/day) | Pulses \
         | Solve median / p99 / max (µs) | Solver failures + fallbacks | Wall time (s) |\n",
    );
    md.push('|');
    for i in 0..COLUMNS {
        md.push_str(if i == 0 { "---|" } else { "---:|" });
    }
    md.push('\n');
    for (case, run) in cases.iter().zip(runs) {
        let name = format!("`{}`", cell(&case.name));
        let Some(r) = run else {
            let reason = case.failed.as_deref().unwrap_or("not run");
            let _ = write!(md, "| {name} | failed: {} |", cell(reason));
            for _ in 2..COLUMNS {
                md.push_str(" — |");
            }
            md.push('\n');
            continue;
        };
        let s = &r.summary;
        let deg = |x: f64| sig(x.to_degrees(), 3);
        let us = |x: f64| sig(x * 1e6, 3);
        let _ = writeln!(
            md,
            "| {name} | {} / {} | {} | {} | {} | {} | {} | {} / {} / {} | {} | {} / {} | {} | {} \
             | {} / {} / {} | {} + {} | {} |",
            plain(s.scored_s / DAY_S),
            plain(s.simulated_s / DAY_S),
            sig(s.dv_per_year_m_s, 4),
            sig(s.out_of_plane_per_year_m_s(), 4),
            deg(s.max_abs_lat_rad),
            deg(s.max_abs_lon_rad),
            sig(100.0 * s.sk_outside_fraction, 3),
            deg(s.att_max_abs_rad[0]),
            deg(s.att_max_abs_rad[1]),
            deg(s.att_max_abs_rad[2]),
            sig(100.0 * s.att_outside_fraction, 3),
            sig(s.wheel_max_rad_s, 3),
            sig(s.wheel_final_rad_s, 3),
            sig(s.wheel_trend_rad_s2 * DAY_S, 3),
            count(s.pulses.iter().sum()),
            us(s.solve_median_s),
            us(s.solve_p99_s),
            us(s.solve_max_s),
            count(s.solver_failures),
            count(s.solver_fallbacks),
            sig(s.wall_time_s, 3),
        );
    }
    md
}

// ---------------------------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------------------------

/// Days of the scored window shown in the zoomed thrust figure.
const ZOOM_S: f64 = 3.0 * DAY_S;

/// A curve from SI samples: time in days, values times `scale`.
fn curve(label: &str, colour: usize, t_s: &[f64], v: &[f64], scale: f64) -> Curve {
    Curve {
        label: label.into(),
        colour,
        points: t_s
            .iter()
            .zip(v)
            .map(|(t, v)| (t / DAY_S, v * scale))
            .collect(),
    }
}

/// A per-period command held over its period, for the periods starting in `[t0_s, t1_s)`:
/// time in days, values times `scale`.
fn held_curve(
    label: &str,
    colour: usize,
    ts: &TimeSeries,
    v: &[f64],
    scale: f64,
    (t0_s, t1_s): (f64, f64),
) -> Curve {
    let (t, v): (Vec<f64>, Vec<f64>) = ts
        .t_s
        .iter()
        .zip(v)
        .filter(|(t, _)| **t >= t0_s && **t < t1_s)
        .map(|(t, v)| (*t, *v))
        .unzip();
    let mut c = curve(label, colour, &t, &v, scale);
    c.points = figures::step_points(&c.points, ts.period_s() / DAY_S);
    c
}

/// Whole-run time axis (days) and the scored window shading of one run.
fn time_panel(title: &str, y_label: &str, s: &RunSummary) -> Panel {
    let mut p = Panel::new(title, "time (days)", y_label, (0.0, s.simulated_s / DAY_S));
    if s.scored_s > 0.0 {
        p.shade = Some((
            (s.scored_start_s() / DAY_S, s.simulated_s / DAY_S),
            "scored window".into(),
        ));
    }
    p
}

/// `±level`, for window lines.
fn both_signs(level: f64) -> Vec<f64> {
    vec![level, -level]
}

/// A figure written, for the Markdown.
struct FigureEntry {
    heading: String,
    file: String,
    caption: String,
}

/// Draws the per-case figures (Figs. 2–5 analogues) of `case`.
fn case_figures(
    fig_dir: &Path,
    case: &ReportCase,
    run: &CaseRun,
) -> Result<Vec<FigureEntry>, ReportError> {
    let s = &run.summary;
    let ts = &run.series;
    let w = &run.windows;
    let stem = file_stem(&case.name);
    let who = format!("Case `{}` ({})", case.name, case.description);
    let scored = format!(
        "Shaded: the scored window (last {} of {} simulated days).",
        plain(s.scored_s / DAY_S),
        plain(s.simulated_s / DAY_S)
    );
    let hourly = "The curves are sampled once per control period; the maxima in the \
                  constraints table are taken at every integration step and can exceed them.";
    let deg = 1.0_f64.to_degrees();
    let mut out = Vec::new();

    // Fig. 2: station keeping.
    let mut lat = time_panel("Latitude", "latitude (deg)", s);
    lat.curves
        .push(curve("latitude", 0, &ts.t_s, &ts.lat_rad, deg));
    lat.limits = both_signs(w.lat_rad.to_degrees());
    lat.limit_label = format!("±{}° window", plain(w.lat_rad.to_degrees()));
    let mut lon = time_panel("Longitude relative to the station", "longitude (deg)", s);
    lon.curves
        .push(curve("longitude", 0, &ts.t_s, &ts.lon_rad, deg));
    lon.limits = both_signs(w.lon_rad.to_degrees());
    lon.limit_label = format!("±{}° window", plain(w.lon_rad.to_degrees()));
    let mut hill = time_panel("Position offset in the Hill frame", "δr_h (km)", s);
    for (i, axis) in ["h1 radial", "h2 along-track", "h3 cross-track"]
        .iter()
        .enumerate()
    {
        hill.curves
            .push(curve(axis, i, &ts.t_s, &ts.dr_h_m[i], 1e-3));
    }
    let file = format!("fig2_station_keeping_{stem}.svg");
    figures::render(
        &fig_dir.join(&file),
        &format!("Fig. 2 analogue: station keeping, {}", case.name),
        &[lat, lon, hill],
        1,
        figures::PANEL_HEIGHT_PX,
    )?;
    out.push(FigureEntry {
        heading: format!("Fig. 2 analogue: station keeping, `{}`", case.name),
        file,
        caption: format!(
            "Corresponds to the paper's Fig. 2 (station keeping). {who}: latitude and \
             station-relative longitude (deg), and the position offset δr_h from the nominal \
             station in the Hill frame (km), at the start of each control period. Dashed red: \
             the ±{}° latitude and ±{}° longitude windows. {scored} {hourly}",
            plain(w.lat_rad.to_degrees()),
            plain(w.lon_rad.to_degrees())
        ),
    });

    // Fig. 3: attitude errors.
    let panels: Vec<Panel> = (0..3)
        .map(|i| {
            let mut p = time_panel(
                &format!("Attitude error about p{}", i + 1),
                &format!("error p{} (deg)", i + 1),
                s,
            );
            p.curves.push(curve(
                &format!("p{}", i + 1),
                i,
                &ts.t_s,
                &ts.att_err_rad[i],
                deg,
            ));
            p.limits = both_signs(w.att_rad[i].to_degrees());
            p.limit_label = format!("±{}° window", plain(w.att_rad[i].to_degrees()));
            p
        })
        .collect();
    let file = format!("fig3_attitude_{stem}.svg");
    figures::render(
        &fig_dir.join(&file),
        &format!("Fig. 3 analogue: attitude errors, {}", case.name),
        &panels,
        1,
        figures::PANEL_HEIGHT_PX,
    )?;
    out.push(FigureEntry {
        heading: format!("Fig. 3 analogue: attitude errors, `{}`", case.name),
        file,
        caption: format!(
            "Corresponds to the paper's Fig. 3 (attitude). {who}: attitude error about the body \
             axes p1, p2, p3 (deg) at the start of each control period. Dashed red: the \
             ±{}°, ±{}°, ±{}° pointing windows. {scored} {hourly}",
            plain(w.att_rad[0].to_degrees()),
            plain(w.att_rad[1].to_degrees()),
            plain(w.att_rad[2].to_degrees())
        ),
    });

    // Fig. 4: wheel speeds.
    let mut wheels = time_panel("Reaction-wheel speeds", "wheel speed (rad/s)", s);
    for i in 0..3 {
        wheels.curves.push(curve(
            &format!("wheel {}", i + 1),
            i,
            &ts.t_s,
            &ts.wheel_rad_s[i],
            1.0,
        ));
    }
    let file = format!("fig4_wheels_{stem}.svg");
    figures::render(
        &fig_dir.join(&file),
        &format!("Fig. 4 analogue: wheel speeds, {}", case.name),
        &[wheels],
        1,
        figures::PANEL_HEIGHT_PX + 100,
    )?;
    out.push(FigureEntry {
        heading: format!("Fig. 4 analogue: wheel speeds, `{}`", case.name),
        file,
        caption: format!(
            "Corresponds to the paper's Fig. 4 (momentum management). {who}: speeds of the \
             three reaction wheels (rad/s) at the start of each control period. {scored}"
        ),
    });

    // Fig. 5: thrust magnitudes and gimbal angles, whole run and a zoom.
    let (z0, z1) = if s.scored_s > 0.0 {
        let z0 = s.scored_start_s();
        (z0, (z0 + ZOOM_S.min(s.scored_s)).min(s.simulated_s))
    } else {
        (0.0, ZOOM_S.min(s.simulated_s))
    };
    let whole = (0.0, s.simulated_s);
    let held = |v: &[Vec<f64>; 4], scale: f64, range: (f64, f64)| -> Vec<Curve> {
        (0..4)
            .map(|i| held_curve(&format!("thruster {}", i + 1), i, ts, &v[i], scale, range))
            .collect()
    };
    let mut thrust = time_panel("Commanded thrust magnitude, whole run", "thrust (mN)", s);
    thrust.curves = held(&ts.thrust_n, 1e3, whole);
    let mut gamma = time_panel("Commanded gimbal angle, whole run", "gimbal angle (deg)", s);
    gamma.curves = held(&ts.gamma_rad, deg, whole);
    let zoom_days = plain((z1 - z0) / DAY_S);
    let zoom_range = (z0 / DAY_S, z1 / DAY_S);
    let mut thrust_zoom = Panel::new(
        &format!("Commanded thrust magnitude, first {zoom_days} days of the scored window"),
        "time (days)",
        "thrust (mN)",
        zoom_range,
    );
    thrust_zoom.curves = held(&ts.thrust_n, 1e3, (z0, z1));
    let mut gamma_zoom = Panel::new(
        &format!("Commanded gimbal angle, first {zoom_days} days of the scored window"),
        "time (days)",
        "gimbal angle (deg)",
        zoom_range,
    );
    gamma_zoom.curves = held(&ts.gamma_rad, deg, (z0, z1));
    let file = format!("fig5_thrust_gimbal_{stem}.svg");
    figures::render(
        &fig_dir.join(&file),
        &format!("Fig. 5 analogue: thrust and gimbal angles, {}", case.name),
        &[thrust, gamma, thrust_zoom, gamma_zoom],
        1,
        figures::PANEL_HEIGHT_PX,
    )?;
    out.push(FigureEntry {
        heading: format!("Fig. 5 analogue: thrust and gimbal angles, `{}`", case.name),
        file,
        caption: format!(
            "Corresponds to the paper's Fig. 5 (thruster inputs). {who}: commanded thrust \
             magnitude ‖u_i‖ (mN) and gimbal angle γ_i (deg; the nominal angle while idle) of \
             the four thrusters, held over each control period; top two panels over the whole \
             run (shaded: the scored window), bottom two over days {} to {}, the first \
             {zoom_days} days of the scored window.",
            plain(zoom_range.0),
            plain(zoom_range.1),
        ),
    });
    Ok(out)
}

/// Draws the Δv accumulation of every finished case on one figure.
fn delta_v_figure(
    fig_dir: &Path,
    done: &[(&ReportCase, &CaseRun)],
) -> Result<FigureEntry, ReportError> {
    let end_s = done
        .iter()
        .map(|(_, r)| r.summary.simulated_s)
        .fold(0.0, f64::max);
    let mut panel = Panel::new(
        "Cumulative Δv since the start of the run",
        "time (days)",
        "Δv (m/s)",
        (0.0, end_s / DAY_S),
    );
    let windows: Vec<(f64, f64)> = done
        .iter()
        .map(|(_, r)| (r.summary.scored_start_s(), r.summary.simulated_s))
        .collect();
    let shared = windows.windows(2).all(|p| p[0] == p[1]);
    let scored_text = if shared && windows[0].1 > windows[0].0 {
        panel.shade = Some((
            (windows[0].0 / DAY_S, windows[0].1 / DAY_S),
            "scored window".into(),
        ));
        "Shaded: the scored window."
    } else {
        panel.marks = windows.iter().map(|w| w.0 / DAY_S).collect();
        panel.mark_label = "scored-window start".into();
        "Dashed grey: the start of each case's scored window."
    };
    for (i, (case, run)) in done.iter().enumerate() {
        panel.curves.push(curve(
            &case.name,
            i,
            &run.series.t_s,
            &run.series.dv_cum_m_s,
            1.0,
        ));
    }
    let file = "delta_v.svg".to_string();
    figures::render(
        &fig_dir.join(&file),
        "Δv accumulation, all finished cases",
        &[panel],
        1,
        (60 + 22 * done.len() as u32).max(figures::PANEL_HEIGHT_PX + 100),
    )?;
    Ok(FigureEntry {
        heading: "Δv accumulation".into(),
        file,
        caption: format!(
            "No single paper figure: the rise of each curve over the scored window, scaled to \
             a year, is the total Δv per year of the tables. Δv delivered by all thrusters \
             since the start of the run (m/s), at the start of each control period, for every \
             finished case. {scored_text}"
        ),
    })
}

/// Up to two finished cases for the per-case figures: `continuous` and `pwm` when present,
/// completed by the first other finished cases.
fn plotted_cases<'a>(done: &[(&'a ReportCase, &'a CaseRun)]) -> Vec<(&'a ReportCase, &'a CaseRun)> {
    let mut picked: Vec<(&ReportCase, &CaseRun)> = ["continuous", "pwm"]
        .iter()
        .filter_map(|name| done.iter().find(|(c, _)| c.name == *name).copied())
        .collect();
    for &(c, r) in done {
        if picked.len() >= 2 {
            break;
        }
        if !picked.iter().any(|(p, _)| p.name == c.name) {
            picked.push((c, r));
        }
    }
    picked
}

/// Writes `<dir>/report.md` and its figures under `<dir>/figures/` from the run directories
/// `<dir>/<case.name>/` of the cases that did not fail, and returns the path of `report.md`.
///
/// The report holds `# {title}`, `preamble_md` verbatim, a table of the paper's figures
/// against geokeep's, a table of constraints and resources, the figures with captions (the
/// paper's Figs. 2–5 analogues for `continuous` and `pwm` when present, otherwise the first two
/// finished cases, and the Δv accumulation of every finished case) and `notes_md` verbatim.
/// Every file is written atomically, `report.md` last.
pub fn write_report(
    dir: &Path,
    title: &str,
    preamble_md: &str,
    cases: &[ReportCase],
    notes_md: &str,
) -> Result<PathBuf, ReportError> {
    for case in cases {
        let n = case.name.as_str();
        if n.is_empty() || n == "." || n == ".." || n.contains(['/', '\\']) {
            return Err(ReportError::BadCaseName(case.name.clone()));
        }
    }
    let runs: Vec<Option<CaseRun>> = cases
        .iter()
        .map(|c| match c.failed {
            Some(_) => Ok(None),
            None => CaseRun::read(&dir.join(&c.name)).map(Some),
        })
        .collect::<Result<_, _>>()?;
    let done: Vec<(&ReportCase, &CaseRun)> = cases
        .iter()
        .zip(&runs)
        .filter_map(|(c, r)| r.as_ref().map(|r| (c, r)))
        .collect();

    let mut figures_written = Vec::new();
    if !done.is_empty() {
        let fig_dir = dir.join("figures");
        std::fs::create_dir_all(&fig_dir).map_err(|source| ReportError::Io {
            path: fig_dir.clone(),
            source,
        })?;
        for (case, run) in plotted_cases(&done) {
            figures_written.extend(case_figures(&fig_dir, case, run)?);
        }
        figures_written.push(delta_v_figure(&fig_dir, &done)?);
    }

    let mut md = format!("# {title}\n\n");
    md.push_str(preamble_md);
    if !preamble_md.ends_with('\n') {
        md.push('\n');
    }
    md.push_str("\n## Paper vs geokeep\n\n");
    md.push_str(
        "Paper figures against geokeep's over the scored window, in m/s per Julian year. \
         The band column says whether geokeep's value lies within the stated relative band \
         around the paper's.\n\n",
    );
    md.push_str(&paper_table(cases, &runs));
    md.push_str("\n## Constraints and resources\n\n");
    md.push_str(
        "Over the scored window of each case. SK: station keeping (latitude or longitude \
         outside its window); attitude errors about the body axes p1, p2, p3; wheel trend: \
         least-squares slope of the wheel speed magnitude; solve: wall time of one controller \
         step.\n\n",
    );
    md.push_str(&resources_table(cases, &runs));
    md.push_str("\n## Figures\n\n");
    if figures_written.is_empty() {
        md.push_str("No finished case to plot.\n");
    } else {
        md.push_str(
            "Time in days from the start of each run. A series with more samples than its \
             plot has pixel columns is drawn as the minimum and maximum of each column, so \
             every extreme is kept.\n",
        );
        for f in &figures_written {
            let _ = write!(
                md,
                "\n### {}\n\n![{}](figures/{})\n\n{}\n",
                f.heading,
                f.heading.replace('`', ""),
                f.file,
                f.caption
            );
        }
    }
    md.push('\n');
    md.push_str(notes_md);
    if !notes_md.ends_with('\n') {
        md.push('\n');
    }
    let path = dir.join("report.md");
    write_atomic(&path, md.as_bytes())?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_metric_names_are_kebab_case() {
        let json = serde_json::to_string(&PaperMetric::OutOfPlaneDeltaV).unwrap();
        assert_eq!(json, "\"out-of-plane-delta-v\"");
        let m: PaperMetric = serde_json::from_str("\"total-delta-v\"").unwrap();
        assert_eq!(m, PaperMetric::TotalDeltaV);
    }

    #[test]
    fn band_is_relative_to_the_paper_value() {
        let f = PaperFigure {
            label: "annual Δv".into(),
            metric: PaperMetric::TotalDeltaV,
            value_m_s_per_year: 100.0,
            band_fraction: Some(0.2),
        };
        assert_eq!(f.within_band(119.0), Some(true));
        assert_eq!(f.within_band(81.0), Some(true));
        assert_eq!(f.within_band(121.0), Some(false));
        assert_eq!(f.within_band(f64::NAN), None);
    }

    #[test]
    fn numbers_format_to_significant_digits() {
        assert_eq!(sig(35.676, 4), "35.68");
        assert_eq!(sig(0.0095237, 3), "0.00952");
        assert_eq!(sig(f64::NAN, 3), "—");
        assert_eq!(sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(plain(20.000000001), "20");
        assert_eq!(cell("a|b\nc"), "a\\|b c");
    }
}

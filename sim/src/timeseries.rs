//! `timeseries.csv`: one row per control period. The columns are defined once, by the fields
//! of one serde row struct that both the writer ([`write()`]) and the reader
//! ([`TimeSeries::read`]) go through; [`columns`] lists them in order.
//!
//! Each row holds the state at the start of the period (latitude, longitude, Hill offset,
//! attitude error, wheel speeds), the command and what the quantizer made of it, the Δv
//! delivered so far, the controller's status, the estimate's error on the truth and its σ
//! (`est_err_*`, `est_sigma_*`; zero with exact knowledge), and the envelope (minimum and maximum over every
//! integration step of the period) of the quantities judged against a window, so that a figure
//! drawn from the file shows the excursions between samples. Degrees at this edge, SI inside.
//!
//! The reader looks columns up by header name (any order), and rejects a header that lacks a
//! column or has one it does not know: a misspelt name is an error, not an empty column.

use crate::metrics::record::PeriodRecord;
use geokeep_controllers::controller::SolveStatus;
use geokeep_model::error::FileError;
use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A time written as Rust's shortest `Display` of the float (`3600`, `5400.5`), as the
/// integration clock produces it; read as any float.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(transparent)]
struct Time(f64);

impl Serialize for Time {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&self.0)
    }
}

/// A value written as `{:.9e}` (ten significant digits, enough to read back every figure the
/// reports draw); read as any float. The `csv` serializer's own float form would differ.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(transparent)]
struct Sci(f64);

impl Serialize for Sci {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:.9e}", self.0))
    }
}

/// The controller's status, written as [`SolveStatus::as_str`] (the name every output uses).
#[derive(Debug, Clone, Copy)]
struct Status(SolveStatus);

impl<'de> Deserialize<'de> for Status {
    /// The status by its name; the error names the column and the value (`csv` does not say
    /// which field an enum came from).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        SolveStatus::deserialize(de::value::StrDeserializer::<de::value::Error>::new(&name))
            .map(Status)
            .map_err(|e| de::Error::custom(format!("column `status`: {name:?} does not read: {e}")))
    }
}

impl Serialize for Status {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0.as_str())
    }
}

/// One row of `timeseries.csv`: the field names are the header, their order the column order.
/// The `_N` suffix (newtons) is the unit of the file, hence the non-snake-case names.
#[allow(non_snake_case)]
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Row {
    t_s: Time,
    lat_deg: Sci,
    lon_deg: Sci,
    dr_h1_m: Sci,
    dr_h2_m: Sci,
    dr_h3_m: Sci,
    att_err_1_deg: Sci,
    att_err_2_deg: Sci,
    att_err_3_deg: Sci,
    wheel_1_rad_s: Sci,
    wheel_2_rad_s: Sci,
    wheel_3_rad_s: Sci,
    u1_sin_N: Sci,
    u1_cos_N: Sci,
    u2_sin_N: Sci,
    u2_cos_N: Sci,
    u3_sin_N: Sci,
    u3_cos_N: Sci,
    u4_sin_N: Sci,
    u4_cos_N: Sci,
    thrust_1_N: Sci,
    thrust_2_N: Sci,
    thrust_3_N: Sci,
    thrust_4_N: Sci,
    gamma_1_deg: Sci,
    gamma_2_deg: Sci,
    gamma_3_deg: Sci,
    gamma_4_deg: Sci,
    on_time_1_s: Sci,
    on_time_2_s: Sci,
    on_time_3_s: Sci,
    on_time_4_s: Sci,
    dv_cum_m_s: Sci,
    lat_min_deg: Sci,
    lat_max_deg: Sci,
    lon_min_deg: Sci,
    lon_max_deg: Sci,
    att_err_1_min_deg: Sci,
    att_err_1_max_deg: Sci,
    att_err_2_min_deg: Sci,
    att_err_2_max_deg: Sci,
    att_err_3_min_deg: Sci,
    att_err_3_max_deg: Sci,
    dv_thruster_1_m_s: Sci,
    dv_thruster_2_m_s: Sci,
    dv_thruster_3_m_s: Sci,
    dv_thruster_4_m_s: Sci,
    dv_hill_1_m_s: Sci,
    dv_hill_2_m_s: Sci,
    dv_hill_3_m_s: Sci,
    est_err_dr_h1_m: Sci,
    est_err_dr_h2_m: Sci,
    est_err_dr_h3_m: Sci,
    est_err_dtheta1_deg: Sci,
    est_err_dtheta2_deg: Sci,
    est_err_dtheta3_deg: Sci,
    est_sigma_dr_h1_m: Sci,
    est_sigma_dr_h2_m: Sci,
    est_sigma_dr_h3_m: Sci,
    est_sigma_dtheta1_deg: Sci,
    est_sigma_dtheta2_deg: Sci,
    est_sigma_dtheta3_deg: Sci,
    status: Status,
}

impl From<&PeriodRecord> for Row {
    #[allow(non_snake_case)] // the fields' names
    fn from(r: &PeriodRecord) -> Self {
        let [dr_h1_m, dr_h2_m, dr_h3_m] = r.dr_h_m.map(Sci);
        let [att_err_1_deg, att_err_2_deg, att_err_3_deg] = r.att_err_deg.map(Sci);
        let [wheel_1_rad_s, wheel_2_rad_s, wheel_3_rad_s] = r.wheel_rad_s.map(Sci);
        let [u1_sin_N, u1_cos_N, u2_sin_N, u2_cos_N, u3_sin_N, u3_cos_N, u4_sin_N, u4_cos_N] =
            r.u.map(Sci);
        let [thrust_1_N, thrust_2_N, thrust_3_N, thrust_4_N] = r.thrust_cmd_n.map(Sci);
        let [gamma_1_deg, gamma_2_deg, gamma_3_deg, gamma_4_deg] = r.gamma_cmd_deg.map(Sci);
        let [on_time_1_s, on_time_2_s, on_time_3_s, on_time_4_s] = r.on_time_s.map(Sci);
        let e = &r.envelope;
        let [lat_min_deg, lat_max_deg] = e.lat_deg.map(Sci);
        let [lon_min_deg, lon_max_deg] = e.lon_deg.map(Sci);
        let [[att_err_1_min_deg, att_err_1_max_deg], [att_err_2_min_deg, att_err_2_max_deg], [att_err_3_min_deg, att_err_3_max_deg]] =
            e.att_err_deg.map(|a| a.map(Sci));
        let [dv_thruster_1_m_s, dv_thruster_2_m_s, dv_thruster_3_m_s, dv_thruster_4_m_s] =
            r.dv_thruster_m_s.map(Sci);
        let [dv_hill_1_m_s, dv_hill_2_m_s, dv_hill_3_m_s] = r.dv_hill_m_s.map(Sci);
        let n = &r.estimate;
        let [est_err_dr_h1_m, est_err_dr_h2_m, est_err_dr_h3_m] = n.position_error_m.map(Sci);
        let [est_err_dtheta1_deg, est_err_dtheta2_deg, est_err_dtheta3_deg] =
            n.attitude_error_deg.map(Sci);
        let [est_sigma_dr_h1_m, est_sigma_dr_h2_m, est_sigma_dr_h3_m] = n.position_sigma_m.map(Sci);
        let [est_sigma_dtheta1_deg, est_sigma_dtheta2_deg, est_sigma_dtheta3_deg] =
            n.attitude_sigma_deg.map(Sci);
        Self {
            t_s: Time(r.t_s),
            lat_deg: Sci(r.lat_deg),
            lon_deg: Sci(r.lon_deg),
            dr_h1_m,
            dr_h2_m,
            dr_h3_m,
            att_err_1_deg,
            att_err_2_deg,
            att_err_3_deg,
            wheel_1_rad_s,
            wheel_2_rad_s,
            wheel_3_rad_s,
            u1_sin_N,
            u1_cos_N,
            u2_sin_N,
            u2_cos_N,
            u3_sin_N,
            u3_cos_N,
            u4_sin_N,
            u4_cos_N,
            thrust_1_N,
            thrust_2_N,
            thrust_3_N,
            thrust_4_N,
            gamma_1_deg,
            gamma_2_deg,
            gamma_3_deg,
            gamma_4_deg,
            on_time_1_s,
            on_time_2_s,
            on_time_3_s,
            on_time_4_s,
            dv_cum_m_s: Sci(r.dv_cum_m_s),
            lat_min_deg,
            lat_max_deg,
            lon_min_deg,
            lon_max_deg,
            att_err_1_min_deg,
            att_err_1_max_deg,
            att_err_2_min_deg,
            att_err_2_max_deg,
            att_err_3_min_deg,
            att_err_3_max_deg,
            dv_thruster_1_m_s,
            dv_thruster_2_m_s,
            dv_thruster_3_m_s,
            dv_thruster_4_m_s,
            dv_hill_1_m_s,
            dv_hill_2_m_s,
            dv_hill_3_m_s,
            est_err_dr_h1_m,
            est_err_dr_h2_m,
            est_err_dr_h3_m,
            est_err_dtheta1_deg,
            est_err_dtheta2_deg,
            est_err_dtheta3_deg,
            est_sigma_dr_h1_m,
            est_sigma_dr_h2_m,
            est_sigma_dr_h3_m,
            est_sigma_dtheta1_deg,
            est_sigma_dtheta2_deg,
            est_sigma_dtheta3_deg,
            status: Status(r.status),
        }
    }
}

/// The header of `timeseries.csv`, in order: the fields of the row struct, as serde's derive
/// names them. `status` is the only non-numeric column.
pub fn columns() -> &'static [&'static str] {
    /// A deserializer that only records the field list a derived `Deserialize` hands to
    /// `deserialize_struct`, then stops.
    struct Fields<'a>(&'a mut &'static [&'static str]);
    impl<'de> Deserializer<'de> for Fields<'_> {
        type Error = de::value::Error;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Self::Error> {
            Err(de::Error::custom("not a struct"))
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _name: &'static str,
            fields: &'static [&'static str],
            _visitor: V,
        ) -> Result<V::Value, Self::Error> {
            *self.0 = fields;
            Err(de::Error::custom("fields recorded"))
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
            byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
            identifier ignored_any
        }
    }
    static COLUMNS: std::sync::OnceLock<&'static [&'static str]> = std::sync::OnceLock::new();
    COLUMNS.get_or_init(|| {
        let mut fields: &'static [&'static str] = &[];
        let _ = Row::deserialize(Fields(&mut fields));
        fields
    })
}

/// Writes the header and one row per period.
pub fn write(w: &mut impl Write, periods: &[PeriodRecord]) -> std::io::Result<()> {
    let mut out = csv::WriterBuilder::new()
        .has_headers(false)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w);
    out.write_record(columns())?;
    for r in periods {
        out.serialize(Row::from(r))?;
    }
    out.flush()
}

/// Why a time series could not be read.
#[derive(Debug, Error)]
pub enum TimeSeriesError {
    /// The file could not be read.
    #[error(transparent)]
    File(#[from] FileError),
    /// A column is missing from the header. When the header also has names that are not
    /// columns, they are listed: one of them is likely the missing column misspelt.
    #[error("{}: missing column `{column}`{}", .path.display(), unknown_note(.unknown))]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
        /// The header's names that are not columns, in header order.
        unknown: Vec<String>,
    },
    /// The header has a column that `timeseries.csv` does not have (a file of another kind or
    /// version).
    #[error("{}: unknown column `{column}`: not a column of timeseries.csv", .path.display())]
    UnknownColumn {
        /// The file.
        path: PathBuf,
        /// The column, as the header spells it.
        column: String,
    },
    /// A malformed line.
    #[error("{}: line {line}: {message}", .path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// Line number (1-based; the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// `" (the header has `a`, `b`, which are not columns)"`, or nothing.
fn unknown_note(unknown: &[String]) -> String {
    match unknown {
        [] => String::new(),
        [one] => format!(" (the header has `{one}`, which is not a column)"),
        many => format!(
            " (the header has {}, which are not columns)",
            many.iter()
                .map(|u| format!("`{u}`"))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// The numeric columns of a `timeseries.csv`, SI (s, rad, m, rad/s, N, m/s), and the status.
/// Angles in the file are degrees and are converted on reading.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    /// Start of each period (s).
    pub t_s: Vec<f64>,
    /// Latitude at the start (rad).
    pub lat_rad: Vec<f64>,
    /// Station-relative longitude at the start (rad).
    pub lon_rad: Vec<f64>,
    /// Hill offset at the start (m).
    pub dr_h_m: [Vec<f64>; 3],
    /// Attitude error at the start (rad).
    pub att_err_rad: [Vec<f64>; 3],
    /// Wheel speeds at the start (rad/s).
    pub wheel_rad_s: [Vec<f64>; 3],
    /// Commanded magnitude ‖u_i‖ (N).
    pub thrust_n: [Vec<f64>; 4],
    /// Commanded gimbal angle (rad).
    pub gamma_rad: [Vec<f64>; 4],
    /// On-time per thruster in the period (s).
    pub on_time_s: [Vec<f64>; 4],
    /// Δv delivered before the period (m/s).
    pub dv_cum_m_s: Vec<f64>,
    /// `[min, max]` of the latitude over the period (rad).
    pub lat_env_rad: [Vec<f64>; 2],
    /// `[min, max]` of the longitude over the period (rad).
    pub lon_env_rad: [Vec<f64>; 2],
    /// `[min, max]` of each attitude error over the period (rad).
    pub att_env_rad: [[Vec<f64>; 2]; 3],
    /// Δv delivered by each thruster in the period (m/s).
    pub dv_thruster_m_s: [Vec<f64>; 4],
    /// ∫ |f_net,h_j| / m dt in the period per Hill axis (m/s).
    pub dv_hill_m_s: [Vec<f64>; 3],
    /// The estimate's error on the truth of δr_h at the start (m; zero with exact knowledge).
    pub est_err_dr_h_m: [Vec<f64>; 3],
    /// The estimate's error of δθ at the start (rad).
    pub est_err_att_rad: [Vec<f64>; 3],
    /// The estimate's standard deviation of δr_h (m).
    pub est_sigma_dr_h_m: [Vec<f64>; 3],
    /// The estimate's standard deviation of δθ (rad).
    pub est_sigma_att_rad: [Vec<f64>; 3],
    /// The controller's status of each period.
    pub status: Vec<SolveStatus>,
}

/// Appends `values` to `columns`, one each, through `convert`.
fn push_each<const N: usize>(
    columns: &mut [Vec<f64>; N],
    values: [Sci; N],
    convert: fn(f64) -> f64,
) {
    for (column, v) in columns.iter_mut().zip(values) {
        column.push(convert(v.0));
    }
}

/// The identity, for the columns that are not converted.
fn same(v: f64) -> f64 {
    v
}

impl TimeSeries {
    /// Reads `timeseries.csv`, looking columns up by header name.
    pub fn read(path: &Path) -> Result<Self, TimeSeriesError> {
        let file = std::fs::File::open(path).map_err(|source| FileError::new(path, source))?;
        Self::read_from(file, path)
    }

    /// Reads a `timeseries.csv` from `source` (`path` names it in the messages).
    fn read_from(source: impl std::io::Read, path: &Path) -> Result<Self, TimeSeriesError> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(source);
        let headers = reader
            .headers()
            .map_err(|e| read_error(path, None, e))?
            .clone();
        check_header(path, &headers)?;
        let mut series = Self::default();
        let mut record = csv::StringRecord::new();
        while reader
            .read_record(&mut record)
            .map_err(|e| read_error(path, None, e))?
        {
            let row: Row = record
                .deserialize(Some(&headers))
                .map_err(|e| read_error(path, Some((&headers, &record)), e))?;
            series.push(&row);
        }
        Ok(series)
    }

    /// The time series of records kept in memory, exactly as [`TimeSeries::read`] gives it
    /// from the file [`write()`] makes of them: written and read back in memory, so that a report
    /// drawn from a run in memory and one drawn again from its directory are the same, to the
    /// file's ten significant digits.
    pub fn from_records(periods: &[PeriodRecord]) -> Self {
        let mut bytes = Vec::new();
        write(&mut bytes, periods).expect("writing to memory cannot fail");
        Self::read_from(bytes.as_slice(), Path::new("<memory>"))
            .expect("the writer's own output reads back")
    }

    /// Appends one row, degrees converted to radians.
    fn push(&mut self, r: &Row) {
        let rad = f64::to_radians;
        self.t_s.push(r.t_s.0);
        self.lat_rad.push(rad(r.lat_deg.0));
        self.lon_rad.push(rad(r.lon_deg.0));
        push_each(&mut self.dr_h_m, [r.dr_h1_m, r.dr_h2_m, r.dr_h3_m], same);
        let att = [r.att_err_1_deg, r.att_err_2_deg, r.att_err_3_deg];
        push_each(&mut self.att_err_rad, att, rad);
        let wheels = [r.wheel_1_rad_s, r.wheel_2_rad_s, r.wheel_3_rad_s];
        push_each(&mut self.wheel_rad_s, wheels, same);
        let thrust = [r.thrust_1_N, r.thrust_2_N, r.thrust_3_N, r.thrust_4_N];
        push_each(&mut self.thrust_n, thrust, same);
        let gamma = [r.gamma_1_deg, r.gamma_2_deg, r.gamma_3_deg, r.gamma_4_deg];
        push_each(&mut self.gamma_rad, gamma, rad);
        let on = [r.on_time_1_s, r.on_time_2_s, r.on_time_3_s, r.on_time_4_s];
        push_each(&mut self.on_time_s, on, same);
        self.dv_cum_m_s.push(r.dv_cum_m_s.0);
        push_each(&mut self.lat_env_rad, [r.lat_min_deg, r.lat_max_deg], rad);
        push_each(&mut self.lon_env_rad, [r.lon_min_deg, r.lon_max_deg], rad);
        let [a1, a2, a3] = &mut self.att_env_rad;
        push_each(a1, [r.att_err_1_min_deg, r.att_err_1_max_deg], rad);
        push_each(a2, [r.att_err_2_min_deg, r.att_err_2_max_deg], rad);
        push_each(a3, [r.att_err_3_min_deg, r.att_err_3_max_deg], rad);
        let dv = [
            r.dv_thruster_1_m_s,
            r.dv_thruster_2_m_s,
            r.dv_thruster_3_m_s,
            r.dv_thruster_4_m_s,
        ];
        push_each(&mut self.dv_thruster_m_s, dv, same);
        let hill = [r.dv_hill_1_m_s, r.dv_hill_2_m_s, r.dv_hill_3_m_s];
        push_each(&mut self.dv_hill_m_s, hill, same);
        let e = [r.est_err_dr_h1_m, r.est_err_dr_h2_m, r.est_err_dr_h3_m];
        push_each(&mut self.est_err_dr_h_m, e, same);
        let e = [
            r.est_err_dtheta1_deg,
            r.est_err_dtheta2_deg,
            r.est_err_dtheta3_deg,
        ];
        push_each(&mut self.est_err_att_rad, e, rad);
        let e = [
            r.est_sigma_dr_h1_m,
            r.est_sigma_dr_h2_m,
            r.est_sigma_dr_h3_m,
        ];
        push_each(&mut self.est_sigma_dr_h_m, e, same);
        let e = [
            r.est_sigma_dtheta1_deg,
            r.est_sigma_dtheta2_deg,
            r.est_sigma_dtheta3_deg,
        ];
        push_each(&mut self.est_sigma_att_rad, e, rad);
        self.status.push(r.status.0);
    }

    /// The control period (s): the spacing of the first two samples, one hour without two.
    pub fn period_s(&self) -> f64 {
        match self.t_s.as_slice() {
            [a, b, ..] if b > a => b - a,
            _ => 3600.0,
        }
    }

    /// Number of periods.
    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    /// Whether there is no period.
    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }
}

/// The header must name every column once and no other. A missing column is reported first
/// (with the unknown names beside it, which tell a misspelling), then an unknown one, then a
/// repeated one.
fn check_header(path: &Path, headers: &csv::StringRecord) -> Result<(), TimeSeriesError> {
    if headers.iter().all(str::is_empty) {
        return Err(TimeSeriesError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: "empty file, expected a header".into(),
        });
    }
    let known: HashSet<&str> = columns().iter().copied().collect();
    let given: HashSet<&str> = headers.iter().collect();
    let unknown: Vec<String> = headers
        .iter()
        .filter(|h| !known.contains(h))
        .map(String::from)
        .collect();
    if let Some(missing) = columns().iter().find(|c| !given.contains(*c)) {
        return Err(TimeSeriesError::MissingColumn {
            path: path.to_path_buf(),
            column: (*missing).into(),
            unknown,
        });
    }
    if let Some(column) = unknown.into_iter().next() {
        return Err(TimeSeriesError::UnknownColumn {
            path: path.to_path_buf(),
            column,
        });
    }
    if given.len() != headers.len() {
        let mut seen = HashSet::new();
        let twice = headers.iter().find(|h| !seen.insert(*h)).unwrap_or("");
        return Err(TimeSeriesError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: format!("column `{twice}` appears twice"),
        });
    }
    Ok(())
}

/// A `csv` error as a [`TimeSeriesError`] naming the line and, for a value that does not
/// read, its column (`record` is the row being read and the header).
fn read_error(
    path: &Path,
    record: Option<(&csv::StringRecord, &csv::StringRecord)>,
    e: csv::Error,
) -> TimeSeriesError {
    let line = e.position().map_or(0, |p| p.line() as usize);
    let message = e.to_string();
    let csv_err = |message: String| TimeSeriesError::Csv {
        path: path.to_path_buf(),
        line,
        message,
    };
    match e.into_kind() {
        csv::ErrorKind::Io(source) => FileError::new(path, source).into(),
        csv::ErrorKind::UnequalLengths {
            expected_len, len, ..
        } => csv_err(format!("expected {expected_len} fields, found {len}")),
        csv::ErrorKind::Deserialize { err, .. } => {
            let at = err.field().and_then(|i| {
                let (headers, row) = record?;
                let i = usize::try_from(i).ok()?;
                Some((headers.get(i)?, row.get(i)?))
            });
            let what = match err.kind() {
                csv::DeserializeErrorKind::ParseFloat(_) => "is not a number".to_string(),
                kind => format!("does not read: {kind}"),
            };
            match at {
                Some((column, value)) => csv_err(format!("column `{column}`: {value:?} {what}")),
                None => csv_err(err.to_string()),
            }
        }
        _ => csv_err(message),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_header_is_the_row_struct_in_order() {
        let c = columns();
        assert_eq!(c.len(), 63);
        assert_eq!(c[0], "t_s");
        assert_eq!(c[12], "u1_sin_N");
        assert_eq!(c[50], "est_err_dr_h1_m");
        assert_eq!(c[62], "status");
        let unique: HashSet<&str> = c.iter().copied().collect();
        assert_eq!(unique.len(), c.len());
    }

    #[test]
    fn statuses_are_written_by_their_output_names() {
        for s in [
            SolveStatus::Optimal,
            SolveStatus::Inaccurate,
            SolveStatus::Infeasible,
            SolveStatus::TimeLimit,
            SolveStatus::Fallback,
        ] {
            let mut w = csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(Vec::new());
            w.serialize((Status(s),)).unwrap();
            let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
            assert_eq!(text.trim_end(), s.as_str());
            let back: (Status,) = csv::ReaderBuilder::new()
                .has_headers(false)
                .from_reader(text.as_bytes())
                .deserialize()
                .next()
                .unwrap()
                .unwrap();
            assert_eq!(back.0 .0, s);
        }
    }
}

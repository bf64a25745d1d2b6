//! `timeseries.csv`: one row per control period. The header is defined here once
//! ([`COLUMNS`]) and used by the writer ([`write`]) and the reader ([`TimeSeries::read`]).
//!
//! Each row holds the state at the start of the period (latitude, longitude, Hill offset,
//! attitude error, wheel speeds), the command and what the quantizer made of it, the Δv
//! delivered so far, the controller's status, and the envelope (minimum and maximum over every
//! integration step of the period) of the quantities judged against a window, so that a figure
//! drawn from the file shows the excursions between samples. Degrees at this edge, SI inside.

use crate::metrics::PeriodRecord;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// The header of `timeseries.csv`, in order. `status` is the only non-numeric column.
pub const COLUMNS: [&str; 51] = [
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
    "u1_sin_N",
    "u1_cos_N",
    "u2_sin_N",
    "u2_cos_N",
    "u3_sin_N",
    "u3_cos_N",
    "u4_sin_N",
    "u4_cos_N",
    "thrust_1_N",
    "thrust_2_N",
    "thrust_3_N",
    "thrust_4_N",
    "gamma_1_deg",
    "gamma_2_deg",
    "gamma_3_deg",
    "gamma_4_deg",
    "on_time_1_s",
    "on_time_2_s",
    "on_time_3_s",
    "on_time_4_s",
    "dv_cum_m_s",
    "lat_min_deg",
    "lat_max_deg",
    "lon_min_deg",
    "lon_max_deg",
    "att_err_1_min_deg",
    "att_err_1_max_deg",
    "att_err_2_min_deg",
    "att_err_2_max_deg",
    "att_err_3_min_deg",
    "att_err_3_max_deg",
    "dv_thruster_1_m_s",
    "dv_thruster_2_m_s",
    "dv_thruster_3_m_s",
    "dv_thruster_4_m_s",
    "dv_hill_1_m_s",
    "dv_hill_2_m_s",
    "dv_hill_3_m_s",
    "status",
];

/// Writes the header and one row per period.
pub fn write(w: &mut impl Write, periods: &[PeriodRecord]) -> std::io::Result<()> {
    writeln!(w, "{}", COLUMNS.join(","))?;
    for r in periods {
        let mut line = format!("{},{:.9e},{:.9e}", r.t_s, r.lat_deg, r.lon_deg);
        let e = &r.envelope;
        let env = [
            e.lat_deg,
            e.lon_deg,
            e.att_err_deg[0],
            e.att_err_deg[1],
            e.att_err_deg[2],
        ];
        for v in r
            .dr_h_m
            .iter()
            .chain(&r.att_err_deg)
            .chain(&r.wheel_rad_s)
            .chain(&r.u)
            .chain(&r.thrust_cmd_n)
            .chain(&r.gamma_cmd_deg)
            .chain(&r.on_time_s)
            .chain(std::iter::once(&r.dv_cum_m_s))
            .chain(env.iter().flatten())
            .chain(&r.dv_thruster_m_s)
            .chain(&r.dv_hill_m_s)
        {
            line.push_str(&format!(",{v:.9e}"));
        }
        line.push(',');
        line.push_str(r.status.as_str());
        writeln!(w, "{line}")?;
    }
    Ok(())
}

/// Why a time series could not be read.
#[derive(Debug, Error)]
pub enum TimeSeriesError {
    /// The file could not be read.
    #[error("{}: {source}", .path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A column is missing from the header.
    #[error("{}: missing column `{column}`", .path.display())]
    MissingColumn {
        /// The file.
        path: PathBuf,
        /// The column.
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

/// The numeric columns of a `timeseries.csv`, SI (s, rad, m, rad/s, N, m/s). Angles in the
/// file are degrees and are converted on reading.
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
}

impl TimeSeries {
    /// Reads `timeseries.csv`, looking columns up by header name.
    pub fn read(path: &Path) -> Result<Self, TimeSeriesError> {
        let text = std::fs::read_to_string(path).map_err(|source| TimeSeriesError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut lines = text.lines().enumerate();
        let header: Vec<&str> = match lines.next() {
            Some((_, h)) => h.split(',').map(str::trim).collect(),
            None => {
                return Err(TimeSeriesError::Csv {
                    path: path.to_path_buf(),
                    line: 1,
                    message: "empty file, expected a header".into(),
                })
            }
        };
        let position: HashMap<&str, usize> =
            header.iter().enumerate().map(|(i, h)| (*h, i)).collect();
        let numeric: Vec<&str> = COLUMNS.iter().copied().filter(|c| *c != "status").collect();
        let index = numeric
            .iter()
            .map(|name| {
                position
                    .get(name)
                    .copied()
                    .ok_or_else(|| TimeSeriesError::MissingColumn {
                        path: path.to_path_buf(),
                        column: (*name).into(),
                    })
            })
            .collect::<Result<Vec<usize>, _>>()?;
        let mut columns: HashMap<&str, Vec<f64>> =
            numeric.iter().map(|n| (*n, Vec::new())).collect();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let csv_err = |message: String| TimeSeriesError::Csv {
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
            for (&k, name) in index.iter().zip(&numeric) {
                let field = fields[k].trim();
                let v = field
                    .parse::<f64>()
                    .map_err(|_| csv_err(format!("column `{name}`: {field:?} is not a number")))?;
                columns.get_mut(name).expect("known column").push(v);
            }
        }
        let mut take = |name: &str| columns.remove(name).unwrap_or_default();
        let rad = |v: Vec<f64>| v.into_iter().map(f64::to_radians).collect::<Vec<f64>>();
        Ok(Self {
            t_s: take("t_s"),
            lat_rad: rad(take("lat_deg")),
            lon_rad: rad(take("lon_deg")),
            dr_h_m: ["dr_h1_m", "dr_h2_m", "dr_h3_m"].map(&mut take),
            att_err_rad: ["att_err_1_deg", "att_err_2_deg", "att_err_3_deg"].map(|c| rad(take(c))),
            wheel_rad_s: ["wheel_1_rad_s", "wheel_2_rad_s", "wheel_3_rad_s"].map(&mut take),
            thrust_n: ["thrust_1_N", "thrust_2_N", "thrust_3_N", "thrust_4_N"].map(&mut take),
            gamma_rad: ["gamma_1_deg", "gamma_2_deg", "gamma_3_deg", "gamma_4_deg"]
                .map(|c| rad(take(c))),
            on_time_s: ["on_time_1_s", "on_time_2_s", "on_time_3_s", "on_time_4_s"].map(&mut take),
            dv_cum_m_s: take("dv_cum_m_s"),
            lat_env_rad: ["lat_min_deg", "lat_max_deg"].map(|c| rad(take(c))),
            lon_env_rad: ["lon_min_deg", "lon_max_deg"].map(|c| rad(take(c))),
            att_env_rad: [
                ["att_err_1_min_deg", "att_err_1_max_deg"].map(|c| rad(take(c))),
                ["att_err_2_min_deg", "att_err_2_max_deg"].map(|c| rad(take(c))),
                ["att_err_3_min_deg", "att_err_3_max_deg"].map(|c| rad(take(c))),
            ],
            dv_thruster_m_s: [
                "dv_thruster_1_m_s",
                "dv_thruster_2_m_s",
                "dv_thruster_3_m_s",
                "dv_thruster_4_m_s",
            ]
            .map(&mut take),
            dv_hill_m_s: ["dv_hill_1_m_s", "dv_hill_2_m_s", "dv_hill_3_m_s"].map(&mut take),
        })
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

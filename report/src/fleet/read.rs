//! A finished fleet run read from its directory: the fleet's `summary.json` through
//! [`Summary`], `separation.csv` reduced to the distances the report draws ([`Distances`]),
//! and each satellite's `timeseries.csv` through [`TimeSeries`].

use crate::ReportError;
use geokeep_experiments::fleet::FleetSummary;
use geokeep_experiments::summary::Summary;
use geokeep_model::constants::DAY_S;
use geokeep_model::error::FileError;
use geokeep_sim::timeseries::TimeSeries;
use std::path::{Path, PathBuf};

/// The distances of `separation.csv` that the report draws, in metres.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Distances {
    /// Sample times (s from t = 0).
    pub t_s: Vec<f64>,
    /// Whether each sample lies in the scored span.
    pub scored: Vec<bool>,
    /// The distance of the summary's closest pair at each sample (m; empty when the pair is
    /// not one of the columns, as for a fleet of one).
    pub closest_pair_m: Vec<f64>,
    /// The smallest distance over all pairs at each sample (m; empty without a pair).
    pub fleet_min_m: Vec<f64>,
    /// The number of pairs (distance columns).
    pub pairs: usize,
}

impl Distances {
    /// Reads `separation.csv` at `path` of the fleet `names` (in the fleet's order). Its
    /// columns must be `t_s`, `scored` and `<a>-<b>_km` for every pair `(i, j)`, `i < j`, in
    /// row-major order; the pair `closest` (names) picks the column of
    /// [`Distances::closest_pair_m`].
    pub fn read(path: &Path, names: &[String], closest: &[String; 2]) -> Result<Self, ReportError> {
        let csv_err = |message: String| ReportError::Csv {
            path: path.to_path_buf(),
            message,
        };
        let file = std::fs::File::open(path)
            .map_err(|source| ReportError::File(FileError::new(path, source)))?;
        let mut reader = csv::Reader::from_reader(std::io::BufReader::new(file));
        let n = names.len();
        let pairs: Vec<(usize, usize)> = (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .collect();
        let mut expected = vec!["t_s".to_string(), "scored".to_string()];
        expected.extend(
            pairs
                .iter()
                .map(|&(i, j)| format!("{}-{}_km", names[i], names[j])),
        );
        let header = reader.headers().map_err(|e| csv_err(e.to_string()))?;
        if header.iter().ne(expected.iter().map(String::as_str)) {
            return Err(csv_err(format!(
                "the header is `{}`, not `{}` (the pairs of the summary's satellites)",
                header.iter().collect::<Vec<_>>().join(","),
                expected.join(",")
            )));
        }
        let column = pairs
            .iter()
            .position(|&(i, j)| [&names[i], &names[j]] == [&closest[0], &closest[1]]);
        let mut out = Self {
            pairs: pairs.len(),
            ..Self::default()
        };
        let mut record = csv::StringRecord::new();
        while reader
            .read_record(&mut record)
            .map_err(|e| csv_err(e.to_string()))?
        {
            let line = record.position().map_or(0, |p| p.line());
            let number = |k: usize| -> Result<f64, ReportError> {
                let text = &record[k];
                text.trim().parse::<f64>().map_err(|_| {
                    csv_err(format!(
                        "line {line}, column `{}`: {text:?} is not a number",
                        expected[k]
                    ))
                })
            };
            let t = number(0)?;
            let scored = match record[1].trim() {
                "1" => true,
                "0" => false,
                other => {
                    return Err(csv_err(format!(
                        "line {line}, column `scored`: {other:?} is neither 0 nor 1"
                    )))
                }
            };
            let mut min_m = f64::INFINITY;
            for k in 0..pairs.len() {
                let d_m = number(k + 2)? * 1e3;
                min_m = min_m.min(d_m);
                if column == Some(k) {
                    out.closest_pair_m.push(d_m);
                }
            }
            out.t_s.push(t);
            out.scored.push(scored);
            if !pairs.is_empty() {
                out.fleet_min_m.push(min_m);
            }
        }
        Ok(out)
    }
}

/// A finished fleet run: the fleet's summary, the distances and each satellite's time series.
#[derive(Debug, Clone)]
pub struct FleetFiles {
    /// The fleet's `summary.json` (its `fleet` object is present).
    pub summary: Summary,
    /// `separation.csv`.
    pub distances: Distances,
    /// Each satellite's name and `<name>/timeseries.csv`, in the fleet's order.
    pub satellites: Vec<(String, TimeSeries)>,
}

impl FleetFiles {
    /// Reads the fleet run directory `dir`.
    pub fn read(dir: &Path) -> Result<Self, ReportError> {
        let summary = Summary::read(&dir.join("summary.json"))?;
        let fleet = fleet_of(dir, &summary)?;
        let names = satellite_names(fleet)?;
        let distances = Distances::read(
            &dir.join("separation.csv"),
            &names,
            &fleet.closest_approach_pair,
        )?;
        let satellites = names
            .into_iter()
            .map(|name| {
                let series = TimeSeries::read(&dir.join(&name).join("timeseries.csv"))?;
                Ok((name, series))
            })
            .collect::<Result<_, ReportError>>()?;
        Ok(Self {
            summary,
            distances,
            satellites,
        })
    }

    /// The fleet's figures.
    pub fn fleet(&self) -> &FleetSummary {
        self.summary
            .fleet
            .as_ref()
            .expect("FleetFiles::read checks the fleet object")
    }

    /// Simulated span (s).
    pub fn simulated_s(&self) -> f64 {
        self.summary.days_simulated * DAY_S
    }

    /// Start of the scored span (s from t = 0).
    pub fn scored_start_s(&self) -> f64 {
        ((self.summary.days_simulated - self.summary.days_scored) * DAY_S).max(0.0)
    }

    /// The scored span (s), or the whole run when nothing is scored.
    pub fn scored_range_s(&self) -> (f64, f64) {
        if self.summary.days_scored > 0.0 {
            (self.scored_start_s(), self.simulated_s())
        } else {
            (0.0, self.simulated_s())
        }
    }
}

/// The `fleet` object of the summary of `dir`, or an error naming the file.
pub(super) fn fleet_of<'a>(
    dir: &Path,
    summary: &'a Summary,
) -> Result<&'a FleetSummary, ReportError> {
    summary.fleet.as_ref().ok_or_else(|| ReportError::Json {
        path: dir.join("summary.json"),
        message: "no `fleet` object: not the summary of a fleet run".into(),
    })
}

/// The satellites' names, each checked to be a plain directory name.
pub(super) fn satellite_names(fleet: &FleetSummary) -> Result<Vec<String>, ReportError> {
    fleet
        .satellites
        .iter()
        .map(|s| {
            let n = s.name.as_str();
            if n.is_empty() || n == "." || n == ".." || n.contains(['/', '\\']) {
                Err(ReportError::BadCaseName(s.name.clone()))
            } else {
                Ok(s.name.clone())
            }
        })
        .collect()
}

/// The folder of each satellite of the fleet run `dir`.
pub(super) fn satellite_dirs(
    dir: &Path,
    fleet: &FleetSummary,
) -> Result<Vec<PathBuf>, ReportError> {
    Ok(satellite_names(fleet)?
        .iter()
        .map(|n| dir.join(n))
        .collect())
}

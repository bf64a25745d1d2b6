//! A finished run, from memory ([`CaseRun::from_output`]) or read from its directory
//! ([`CaseRun::read`]). Typed reading of a finished run directory: `summary.json` through [`Summary`],
//! `timeseries.csv` through [`TimeSeries`] and `config.toml` through [`Config`].

use super::ReportError;
use geokeep_experiments::config::Config;
use geokeep_experiments::summary::Summary;
use geokeep_model::constants::DAY_S;
use geokeep_model::error::FileError;
use geokeep_sim::ground::flight::read_contacts;
use geokeep_sim::ground::ContactRecord;
use geokeep_sim::timeseries::TimeSeries;
use geokeep_sim::RunOutput;
use std::path::Path;

/// A finished run: its summary, time series and resolved configuration.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// `summary.json`.
    pub summary: Summary,
    /// `timeseries.csv`.
    pub series: TimeSeries,
    /// `config.toml`.
    pub config: Config,
    /// `contacts.csv` of a run flown from the ground (`None` otherwise).
    pub contacts: Option<Vec<ContactRecord>>,
}

impl CaseRun {
    /// Reads the run directory `dir`.
    pub fn read(dir: &Path) -> Result<Self, ReportError> {
        let config_path = dir.join("config.toml");
        let config = Config::from_file(&config_path).map_err(|e| ReportError::Config {
            path: config_path,
            message: e.to_string(),
        })?;
        let summary = Summary::read(&dir.join("summary.json"))?;
        let contacts = match summary.ground {
            Some(_) => {
                let path = dir.join("contacts.csv");
                let file = std::fs::File::open(&path)
                    .map_err(|source| ReportError::File(FileError::new(path.clone(), source)))?;
                let contacts = read_contacts(file).map_err(|e| ReportError::Config {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
                Some(contacts)
            }
            None => None,
        };
        Ok(Self {
            summary,
            series: TimeSeries::read(&dir.join("timeseries.csv"))?,
            config,
            contacts,
        })
    }

    /// A run kept in memory: its summary, its output and its configuration (the report of a
    /// run just made, without reading back what it wrote).
    pub fn from_output(summary: Summary, out: &RunOutput, config: Config) -> Self {
        Self {
            summary,
            series: TimeSeries::from_records(&out.periods),
            config,
            contacts: out.ground.as_ref().map(|g| g.contacts.clone()),
        }
    }

    /// A run kept in memory whose outputs were just written into `dir`
    /// (`geokeep_experiments::run::write_outputs`): its time series is read from
    /// `dir/timeseries.csv` rather than written again in memory to be read back
    /// ([`TimeSeries::from_records`] does both), the same series for one formatting fewer.
    pub fn from_written(
        summary: Summary,
        out: &RunOutput,
        config: Config,
        dir: &Path,
    ) -> Result<Self, ReportError> {
        Ok(Self {
            summary,
            series: TimeSeries::read(&dir.join("timeseries.csv"))?,
            config,
            contacts: out.ground.as_ref().map(|g| g.contacts.clone()),
        })
    }

    /// Simulated span (s).
    pub fn simulated_s(&self) -> f64 {
        self.summary.days_simulated * DAY_S
    }

    /// Scored span (s).
    pub fn scored_s(&self) -> f64 {
        self.summary.days_scored * DAY_S
    }

    /// Start of the scored window (s from the start of the run).
    pub fn scored_start_s(&self) -> f64 {
        (self.simulated_s() - self.scored_s()).max(0.0)
    }
}

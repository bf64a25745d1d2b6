//! Why a report could not be written.

use crate::plot::PlotError;
use geokeep_experiments::summary::SummaryError;
use geokeep_model::error::FileError;
use geokeep_sim::timeseries::TimeSeriesError;
use std::path::PathBuf;
use thiserror::Error;

/// Why a report could not be written.
#[derive(Debug, Error)]
pub enum ReportError {
    /// A file or directory could not be read or written.
    #[error(transparent)]
    File(#[from] FileError),
    /// A `summary.json` could not be read.
    #[error(transparent)]
    Summary(#[from] SummaryError),
    /// A `timeseries.csv` could not be read.
    #[error(transparent)]
    TimeSeries(#[from] TimeSeriesError),
    /// A `config.toml` could not be read.
    #[error("{}: {message}", .path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// Another JSON file of the directory is malformed.
    #[error("{}: {message}", .path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// Another CSV file of the directory (`separation.csv`) is malformed.
    #[error("{}: {message}", .path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// What is wrong, with the line when it is known.
        message: String,
    },
    /// `reproduce.json` could not be read.
    #[error(transparent)]
    Reproduce(#[from] geokeep_experiments::reproduce::ReproduceError),
    /// A grid could not be merged.
    #[error(transparent)]
    Grid(#[from] geokeep_experiments::grid::GridError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A case name is not a plain directory name.
    #[error("case name {0:?} is not a plain directory name")]
    BadCaseName(String),
    /// The directory holds no finished run.
    #[error("{}: not a run directory (no summary.json), a reproduction (no reproduce.json) or a grid (no grid.toml)", .0.display())]
    NotAResultDirectory(PathBuf),
}

//! # geokeep-report
//!
//! The reports of geokeep's results (docs/architecture.md §8): Markdown with SVG figures
//! (plotters; no system font or C library needed).
//!
//! - [`run`]: the report of one run or of several cases (the paper's Fig. 2–5, the
//!   paper-vs-geokeep table, constraints and resources, operations, warnings);
//! - [`reproduction`]: `reproduce`'s report, with the paper's claims checked;
//! - [`grid`]: a grid's comparison table, Pareto front and one figure per numeric axis;
//! - [`plot`]: the figure primitives they share.
//!
//! Every report is built from what a run keeps in memory (a [`run::CaseRun`] made of its
//! summary, time series and configuration); `geokeep report DIR` builds the same from the
//! files through their one reader each (`summary.json`, `timeseries.csv`, `config.toml`,
//! `reproduce.json`, the grid's cells).

pub mod error;
pub mod grid;
pub mod plot;
pub mod reproduction;
pub mod run;

pub use error::ReportError;

//! # geokeep-report
//!
//! The reports of geokeep's results (docs/architecture.md §8): Markdown with SVG figures
//! (plotters; no system font or C library needed).
//!
//! - [`run`]: the report of one run or of several cases (the paper's Fig. 2–5, the
//!   paper-vs-geokeep table, constraints and resources, operations, warnings);
//! - [`reproduction`]: `reproduce`'s report, with the paper's claims checked;
//! - [`grid`]: a grid's comparison table, Pareto front and one figure per numeric axis;
//! - [`fleet`]: the report of a fleet in one slot (co-location): the fleet's and each
//!   satellite's figures, the relative motion in the box and the closest pair's distance;
//! - [`plot`]: the figure primitives they share.
//!
//! Every report is built from what a run keeps in memory (a [`run::CaseRun`] made of its
//! summary, time series and configuration); `geokeep report DIR` builds the same from the
//! files through their one reader each (`summary.json`, `timeseries.csv`, `config.toml`,
//! `reproduce.json`, the grid's cells).
//!
//! # Example
//!
//! The report of a two-day run of the `paper` scenario, from the run in memory:
//!
//! ```
//! use geokeep_experiments::config::Config;
//! use geokeep_report::run::{write_run_report, CaseRun};
//! use geokeep_sim::Protocol;
//!
//! let cfg = Config::builtin("paper")?.check()?;
//! let (summary, out) =
//!     geokeep_experiments::run::run(&cfg, Protocol { days: 2.0, scored_days: 1.0 }, |_| {})?;
//! let dir = std::env::temp_dir().join(format!("geokeep-report-doc-{}", std::process::id()));
//! let run = CaseRun::from_output(summary, &out, cfg.into_inner());
//! let report = std::fs::read_to_string(write_run_report(&dir, run)?)?;
//! assert!(report.starts_with("# geokeep run: qp-mpc + pwm"));
//! assert!(report.contains("![Fig. 2"));
//! std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod error;
pub mod fleet;
pub mod grid;
pub mod plot;
pub mod reproduction;
pub mod run;

pub use error::ReportError;

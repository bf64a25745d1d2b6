//! # geokeep-experiments
//!
//! Scenarios and configuration, the closed-loop simulator, metrics, experiment grids, results
//! and reports.

pub mod atomic;
pub mod config;
pub mod export;
pub mod faults;
pub mod grid;
pub mod ideal;
pub mod metrics;
pub mod navigation;
pub mod operations;
pub mod plot;
pub mod propagate;
pub mod qp_sample;
pub mod report;
pub mod reproduce;
pub mod run;
pub mod scenario;
#[doc(hidden)]
pub mod scratch;
pub mod simulate;
pub mod summary;
pub mod timeseries;
pub mod uncertainty;

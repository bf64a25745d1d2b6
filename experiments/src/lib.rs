//! # geokeep-experiments
//!
//! Scenarios and configuration, the closed-loop simulator, metrics, experiment grids, results
//! and reports.

pub mod config;
pub mod export;
pub mod propagate;
pub mod qp_sample;
pub mod scenario;

//! # geokeep-experiments
//!
//! Scenarios and configuration, runs (a configuration's closed loop, `geokeep-sim`, and its
//! outputs), `reproduce`, experiment grids, results and reports.

pub mod atomic;
pub mod cases;
pub mod config;
pub mod export;
pub mod grid;
pub mod ideal;
pub mod propagate;
pub mod qp_sample;
pub mod reproduce;
pub mod run;
pub mod scenario;
#[doc(hidden)]
pub mod scratch;
pub mod summary;

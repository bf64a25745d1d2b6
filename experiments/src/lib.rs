//! # geokeep-experiments
//!
//! Scenarios and configuration, runs (a configuration's closed loop, `geokeep-sim`, and its
//! outputs), `reproduce`, experiment grids, results and reports.
//!
//! # Example
//!
//! The built-in `paper` scenario run for two days, the last one scored:
//!
//! ```
//! use geokeep_experiments::config::Config;
//! use geokeep_experiments::run::run;
//! use geokeep_sim::Protocol;
//!
//! let cfg = Config::builtin("paper")?.check()?;
//! let (summary, out) = run(&cfg, Protocol { days: 2.0, scored_days: 1.0 }, |_| {})?;
//! assert_eq!(out.periods.len(), 48);
//! // The paper's QP MPC and sequential PWM.
//! assert_eq!((summary.controller.as_str(), summary.quantizer.as_str()), ("qp-mpc", "pwm"));
//! let m = &summary.metrics;
//! // The station window kept on the truth at every integration step, and fuel spent.
//! assert_eq!(m.station_keeping.time_outside_fraction, 0.0);
//! assert!(m.delta_v_m_s.total > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod atomic;
pub mod cases;
pub mod config;
pub mod export;
pub mod fleet;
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

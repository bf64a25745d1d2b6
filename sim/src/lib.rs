//! # geokeep-sim
//!
//! The closed loop of one satellite (docs/architecture.md §1): the nonlinear truth, the
//! navigation between it and the controller, the controller, the quantizer and the thrusters'
//! operating rules, stepped one control period at a time by a [`ClosedLoop`]; the observers
//! that watch it ([`Observer`]): the [`metrics`], the time series ([`timeseries`]), the firing
//! log ([`firings`]) and the operations counter ([`operations`]).
//!
//! A loop is built from a [`LoopSetup`] (the models, the initial state, the run's length and
//! the tables that act in the loop) and its two roles. `geokeep-experiments` turns a
//! configuration into a setup; this crate knows nothing of configuration files.
//!
//! # Example
//!
//! A loop of the paper's spacecraft built from the model's defaults (no configuration file),
//! with the QP MPC and sequential PWM, stepped for two days:
//!
//! ```
//! use geokeep_controllers::mpc::StateBounds;
//! use geokeep_controllers::registry::ControllerConfig;
//! use geokeep_model::ephemeris::SunMoonTable;
//! use geokeep_model::error::Checked;
//! use geokeep_model::linear::LinearModel;
//! use geokeep_model::precession::j2000_to_mean_of_epoch;
//! use geokeep_model::time::{gmst_rad, parse_utc};
//! use geokeep_model::truth::TruthModel;
//! use geokeep_quantizers::{QuantizerConfig, QuantizerKind};
//! use geokeep_sim::{ClosedLoop, LoopSetup, Protocol, Role};
//! use std::sync::Arc;
//!
//! let epoch = parse_utc("2017-01-01T00:00:00Z")?;
//! let table = SunMoonTable::new(epoch, 4.0 * 86_400.0, 3600.0, j2000_to_mean_of_epoch(&epoch));
//! let truth = Arc::new(TruthModel::new(
//!     &Default::default(),
//!     &Default::default(),
//!     &Default::default(),
//!     &Default::default(),
//!     Arc::new(table),
//!     gmst_rad(&epoch),
//!     0.0,
//! ));
//! let linear = Arc::new(LinearModel::new(&truth, 3600.0)?);
//! let controller = ControllerConfig::default();
//! let controller = geokeep_controllers::registry::build(
//!     Checked::new_ref(&controller, "controller")?,
//!     &linear,
//!     StateBounds::paper(linear.r_bar),
//! )?;
//! let pwm = QuantizerConfig { kind: QuantizerKind::Pwm, ..Default::default() };
//! let quantizer = geokeep_quantizers::build(Checked::new_ref(&pwm, "quantizer")?, &truth.geometry)?;
//! let setup = LoopSetup {
//!     initial: truth.initial_state(&Default::default()),
//!     plant: Arc::clone(&truth),
//!     truth,
//!     linear,
//!     protocol: Protocol { days: 2.0, scored_days: 1.0 },
//!     windows: Default::default(),
//!     operations: Default::default(),
//!     uncertainty: Default::default(),
//!     faults: Default::default(),
//!     navigation: Checked::new(Default::default(), "navigation")?,
//!     target: None,
//!     slot: None,
//! };
//! let mut sat = ClosedLoop::new(setup, Role::Owned(controller), Role::Owned(quantizer))?;
//! while !sat.is_done() {
//!     let period = sat.step_period()?;
//!     // Five pulses per thruster and hour at most, each at its own gimbal angle.
//!     assert!(period.delivered.firings.len() <= 4 * 5);
//! }
//! assert_eq!(sat.clock().t(), 2.0 * 86_400.0);
//! let out = sat.finish();
//! assert_eq!(out.periods.len(), 48);
//! // The bounds are the windows themselves (`StateBounds::paper`), which the MPC keeps at the
//! // control samples (the scenarios of `geokeep-experiments` tighten them for the motion
//! // between samples); fuel is spent.
//! let m = out.metrics.summary();
//! assert_eq!(m.station_keeping.samples_outside_fraction, 0.0);
//! assert!(m.station_keeping.max_abs_lon_deg < 0.02 && m.delta_v_m_s.total > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod closed_loop;
pub mod error;
pub mod faults;
pub mod firings;
pub mod fleet;
pub mod ground;
pub mod interrupt;
pub mod metrics;
pub mod navigation;
pub mod observer;
pub mod operations;
pub mod output;
pub mod setup;
pub mod simulate;
pub mod timeseries;
pub mod uncertainty;
pub mod windows;

pub use closed_loop::{
    ClosedLoop, ControllerRole, PeriodReport, PlannedPositions, QuantizerRole, Role,
};
pub use error::SimulationError;
pub use observer::{Observer, PeriodEnd, PeriodStart, Progress};
pub use output::RunOutput;
pub use setup::{Clock, LoopSetup, Protocol};
pub use simulate::{simulate, simulate_with};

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

pub mod closed_loop;
pub mod error;
pub mod faults;
pub mod firings;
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

pub use closed_loop::{ClosedLoop, ControllerRole, PeriodReport, QuantizerRole, Role};
pub use error::SimulationError;
pub use observer::{Observer, PeriodEnd, PeriodStart, Progress};
pub use output::RunOutput;
pub use setup::{Clock, LoopSetup, Protocol};
pub use simulate::{simulate, simulate_with};

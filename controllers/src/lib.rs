//! # geokeep-controllers
//!
//! The outer-loop controllers of geokeep (docs/architecture.md §6): each turns the measured
//! linear state (eq. 7) and the forecast forcing of a control period into the command `u` (8)
//! held over it ([`controller::Controller`]), and the QP back-ends they run on are chosen here.
//!
//! - [`qp_mpc`]: the paper's linear MPC (eq. 10), a condensed QP with soft state bounds, on
//!   one of three QP back-ends (`controller.qp_mpc.backend`): the project's warm-started dual
//!   active set (`backend = "active-set"`, the default, which solves the QP without slacks
//!   first), Clarabel's interior point on the sparse form (`backend = "clarabel"`, the
//!   reference and the only one with the magnitude cone), and the stage-wise interior point
//!   (`backend = "riccati"`), whose iterations cost O(N), for long horizons;
//! - [`milp_mpc`]: the same problem with one thruster at a time planned by binaries, by branch
//!   and bound over the active set (`backend = "bnb"`) or as a MILP on HiGHS
//!   (`backend = "highs"`);
//! - [`lqr`]: the saturated infinite-horizon LQR, a baseline that does not see the windows;
//! - [`mpc`]: what the two MPCs share: the soft state bounds, the condensed QP, the step's
//!   set-up and the fallback to the last plan;
//! - [`keep_out`]: the soft keep-out rows with which both MPCs keep a satellite of a
//!   coordinated fleet away from the others' predicted trajectories;
//! - [`weights`]: the cost weights of eq. 10, shared by every controller; [`riccati`]: the
//!   DARE behind the LQR gain and the MPCs' terminal cost;
//! - [`registered`]: what a controller that configuration can choose implements and is built
//!   from; [`registry`]: the list of them (`controller.kind`, `[controller.<kind>]`);
//! - [`linear_loop`]: a controller in closed loop on the linear model itself.
//!
//! # Example
//!
//! The paper's QP MPC (N = 15, soft windows, Δt = 1 h) on the linear model of the paper's
//! truth, one step from a radial offset of 300 m with the forecast forcing:
//!
//! ```
//! use geokeep_controllers::controller::{Controller, SolveStatus, StepContext};
//! use geokeep_controllers::mpc::StateBounds;
//! use geokeep_controllers::qp_mpc::{QpMpc, QpMpcConfig};
//! use geokeep_controllers::weights::MpcWeights;
//! use geokeep_model::attitude::AttitudeLoopConfig;
//! use geokeep_model::error::Checked;
//! use geokeep_model::forces::PerturbationConfig;
//! use geokeep_model::linear::{idx, LinearModel, StateVector};
//! use geokeep_model::truth::{IntegratorConfig, TruthModel};
//! use std::sync::Arc;
//!
//! let truth = TruthModel::at_epoch(
//!     "2017-01-01T00:00:00Z",
//!     2.0 * 86_400.0,
//!     &PerturbationConfig::default(),
//!     &AttitudeLoopConfig::default(),
//!     &IntegratorConfig::default(),
//! )?;
//! let lin = Arc::new(LinearModel::new(&truth, 3600.0)?);
//! let (weights, config) = (MpcWeights::default(), QpMpcConfig::default());
//! let mut mpc = QpMpc::new(
//!     lin.clone(),
//!     Checked::new_ref(&weights, "controller.weights")?,
//!     StateBounds::paper(lin.r_bar),
//!     Checked::new_ref(&config, "controller.qp_mpc")?,
//! )?;
//!
//! let mut x = StateVector::zeros();
//! x[idx::DR] = 300.0;
//! let forcing = lin.forcing_horizon(&truth, 0.0, mpc.horizon());
//! let ctx = StepContext { t: 0.0, x: &x, forcing: &forcing, operations: None, keep_out: None };
//! mpc.init(&ctx)?;
//! let cmd = mpc.step(&ctx)?;
//!
//! assert_eq!(cmd.status, SolveStatus::Optimal);
//! // Every input within the box of eq. 8–9, and the thrusters fire to correct the offset.
//! let f_max = lin.geometry.f_max;
//! assert!(cmd.u.iter().all(|&u| (0.0..=f_max).contains(&u)));
//! assert!(cmd.u.sum() > 0.0);
//! // The plan's predicted states cover the horizon.
//! assert_eq!(mpc.predicted_states().map(|p| p.len()), Some(15));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod controller;
pub mod keep_out;
pub mod linear_loop;
pub mod lqr;
pub mod milp_mpc;
pub mod mpc;
pub mod qp_mpc;
pub mod registered;
pub mod registry;
pub mod riccati;
pub mod weights;

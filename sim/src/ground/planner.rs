//! The ground planner: at a contact, the ground flies the closed loop forward on its own
//! prediction and records what it commands (docs/ground.md).
//!
//! The prediction is the loop of the scenario with the ground's knowledge: the determined
//! orbit at the contact, the attitude, rates, wheels and attitude observer from telemetry, the
//! truth model with the determined SRP coefficient, no thruster or SRP errors, no faults and
//! exact knowledge within it. Any controller of the registry plans it at its own period, with
//! the operating rules as on board (eclipses, dwell times, the price of ignitions), and any
//! quantizer turns its commands into firings; the firings the prediction delivers, gimbal
//! angles included, are the table. Because the prediction integrates the same attitude loop,
//! wheels and torques as the truth, the table keeps the wheels within their limits through the
//! torques the ground predicts.

use super::table::{PlannedPeriod, UploadTable};
use crate::closed_loop::{ClosedLoop, ControllerRole, QuantizerRole};
use crate::error::SimulationError;
use crate::faults::FaultConfig;
use crate::setup::{Clock, LoopSetup};
use crate::uncertainty::UncertaintyConfig;
use geokeep_estimators::NavigationConfig;
use geokeep_model::error::Checked;
use geokeep_model::truth::{TruthModel, TruthState};
use std::sync::Arc;

/// Makes a fresh controller and quantizer for each plan.
pub type RoleFactory<'a> = Box<
    dyn FnMut() -> Result<(ControllerRole<'a>, QuantizerRole<'a>), SimulationError> + Send + 'a,
>;

/// The ground's prediction at a contact.
#[derive(Debug, Clone)]
pub struct Prediction {
    /// The predicted truth state at the contact.
    pub state: TruthState,
    /// The factor on the SRP force the ground flies with (the determined coefficient).
    pub srp_scale: f64,
}

/// Plans one upload: the loop of `setup` flown from period `k0` for `periods` periods on the
/// ground's `prediction`, with the roles of `roles`.
pub fn plan(
    setup: &LoopSetup,
    roles: &mut RoleFactory<'_>,
    prediction: &Prediction,
    contact: usize,
    k0: usize,
    periods: usize,
) -> Result<UploadTable, SimulationError> {
    let mut model = TruthModel::clone(&setup.truth);
    model.perturbations.srp.force_at_1au *= prediction.srp_scale.max(0.0);
    let ground = LoopSetup {
        truth: Arc::clone(&setup.truth),
        plant: Arc::new(model),
        linear: Arc::clone(&setup.linear),
        initial: prediction.state,
        protocol: setup.protocol,
        windows: setup.windows.clone(),
        operations: setup.operations.clone(),
        uncertainty: UncertaintyConfig::default(),
        faults: FaultConfig::default(),
        navigation: Checked::new(NavigationConfig::default(), "navigation")
            .expect("the default navigation is valid"),
        target: setup.target,
        slot: setup.slot,
    };
    let dt = setup.linear.dt;
    let (controller, quantizer) = roles()?;
    let mut flight =
        ClosedLoop::with_clock(ground, controller, quantizer, Clock::span(dt, k0, periods));
    let mut table = UploadTable {
        contact,
        t0: k0 as f64 * dt,
        dt,
        periods: Vec::with_capacity(periods),
    };
    while !flight.is_done() {
        let report = flight.step_period()?;
        table.periods.push(PlannedPeriod {
            u: report.command.u,
            firings: report.delivered.firings,
        });
    }
    Ok(table)
}

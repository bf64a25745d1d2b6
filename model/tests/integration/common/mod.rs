//! Shared construction of truth models for the integration tests.
#![allow(dead_code)]

use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{IntegratorConfig, TruthModel};

pub const DAY: f64 = 86_400.0;

/// A truth model at `epoch` over `days`, station at longitude 0.
pub fn model(
    epoch: &str,
    days: f64,
    pert: PerturbationConfig,
    att: AttitudeLoopConfig,
    step_s: f64,
) -> TruthModel {
    let integ = IntegratorConfig {
        step_s,
        ..IntegratorConfig::default()
    };
    TruthModel::at_epoch(epoch, (days + 1.0) * DAY, &pert, &att, &integ).unwrap()
}

pub fn loop_off() -> AttitudeLoopConfig {
    AttitudeLoopConfig {
        enabled: false,
        ..AttitudeLoopConfig::default()
    }
}

//! Shared construction of truth models for the integration tests.
#![allow(dead_code)]

use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::precession::j2000_to_mean_of_epoch;
use geokeep_model::spacecraft::SpacecraftConfig;
use geokeep_model::time::{gmst_rad, parse_utc};
use geokeep_model::truth::{IntegratorConfig, TruthModel};
use std::sync::Arc;

pub const DAY: f64 = 86_400.0;

/// A truth model at `epoch` over `days`, station at longitude 0.
pub fn model(
    epoch: &str,
    days: f64,
    pert: PerturbationConfig,
    att: AttitudeLoopConfig,
    step_s: f64,
) -> TruthModel {
    let e = parse_utc(epoch).unwrap();
    let frame = j2000_to_mean_of_epoch(&e);
    let table = SunMoonTable::new(e, (days + 1.0) * DAY, 3600.0, frame);
    let integ = IntegratorConfig {
        step_s,
        ..IntegratorConfig::default()
    };
    TruthModel::new(
        &SpacecraftConfig::default(),
        &pert,
        &att,
        &integ,
        Arc::new(table),
        gmst_rad(&e),
        0.0,
    )
}

pub fn loop_off() -> AttitudeLoopConfig {
    AttitudeLoopConfig {
        enabled: false,
        ..AttitudeLoopConfig::default()
    }
}

//! A validated configuration turned into the objects a run needs: epoch, inertial frame,
//! interpolated ephemerides and the truth model.

use crate::config::Config;
use geokeep_model::constants::DAY_S;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::precession::j2000_to_mean_of_epoch;
use geokeep_model::time::{gmst_rad, parse_utc};
use geokeep_model::truth::{TruthModel, TruthState};
use hifitime::Epoch;
use nalgebra::Matrix3;
use std::sync::Arc;

/// Everything derived from a configuration for a run of a given length.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The configuration it was built from (validated).
    pub config: Config,
    /// Epoch (t = 0).
    pub epoch: Epoch,
    /// J2000 → scenario inertial frame (IAU-1976 precession to the epoch), held fixed.
    pub frame: Matrix3<f64>,
    /// The truth model.
    pub truth: Arc<TruthModel>,
}

impl Scenario {
    /// Builds a scenario covering `span_s` seconds after the epoch. The configuration must have
    /// passed [`Config::validate`].
    pub fn new(config: &Config, span_s: f64) -> Self {
        let epoch = parse_utc(&config.scenario.epoch_utc).expect("validated epoch");
        let frame = j2000_to_mean_of_epoch(&epoch);
        // One day of margin so that the last RK4 stages never leave the table.
        let table = SunMoonTable::new(
            epoch,
            span_s + DAY_S,
            config.integrator.ephemeris_node_s,
            frame,
        );
        let truth = TruthModel::new(
            &config.spacecraft,
            &config.perturbations,
            &config.attitude_loop,
            &config.integrator,
            Arc::new(table),
            gmst_rad(&epoch),
            config.scenario.station_longitude_deg.to_radians(),
        );
        Self {
            config: config.clone(),
            epoch,
            frame,
            truth: Arc::new(truth),
        }
    }

    /// The configured initial truth state.
    pub fn initial_state(&self) -> TruthState {
        self.truth.initial_state(&self.config.initial)
    }
}

//! A validated configuration turned into the objects a run needs: epoch, inertial frame,
//! interpolated ephemerides and the truth model.

use crate::config::CheckedConfig;
use geokeep_model::constants::DAY_S;
use geokeep_model::ephemeris::SunMoonTable;
use geokeep_model::linear::LinearModel;
use geokeep_model::precession::j2000_to_mean_of_epoch;
use geokeep_model::time::gmst_rad;
use geokeep_model::truth::{TruthModel, TruthState};
use geokeep_sim::{LoopSetup, Protocol};
use hifitime::Epoch;
use nalgebra::Matrix3;
use std::sync::Arc;

/// Everything derived from a configuration for a run of a given length.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The configuration it was built from.
    pub config: CheckedConfig,
    /// Epoch (t = 0).
    pub epoch: Epoch,
    /// J2000 → scenario inertial frame (IAU-1976 precession to the epoch), held fixed.
    pub frame: Matrix3<f64>,
    /// The truth model as the controller knows it: the linear model, the forecast, the
    /// bounds and the metrics' geometry come from it.
    pub truth: Arc<TruthModel>,
    /// The truth the run integrates: [`Scenario::truth`] itself unless `[uncertainty]`
    /// mis-models the SRP or misaligns the thrusters ([`geokeep_sim::uncertainty::plant`]).
    pub plant: Arc<TruthModel>,
}

impl Scenario {
    /// The controller's linear model of this scenario: eq. 7 at the configured control period,
    /// with the disturbance torque in the forecast when `controller.forecast_torque` is set.
    pub fn linear_model(&self) -> Result<LinearModel, geokeep_model::error::ConfigError> {
        let c = &self.config.controller;
        Ok(LinearModel::new(&self.truth, c.dt_s)?.with_torque_forecast(c.forecast_torque))
    }

    /// Builds a scenario covering `span_s` seconds after the epoch.
    pub fn new(config: &CheckedConfig, span_s: f64) -> Self {
        Self::with_ephemeris(config, Arc::new(Self::ephemeris(config, span_s)))
    }

    /// The Sun/Moon table a scenario of `config` covering `span_s` seconds needs: from its
    /// epoch, in its frame, with its node spacing. Configurations with the same
    /// [`Scenario::ephemeris_key`] can share one table that covers the longest of their spans.
    pub fn ephemeris(config: &CheckedConfig, span_s: f64) -> SunMoonTable {
        let epoch = config.epoch();
        // One day of margin so that the last RK4 stages never leave the table.
        SunMoonTable::new(
            epoch,
            span_s + DAY_S,
            config.integrator.ephemeris_node_s,
            j2000_to_mean_of_epoch(&epoch),
        )
    }

    /// What determines [`Scenario::ephemeris`] apart from its span: the epoch and the node
    /// spacing (the frame follows from the epoch).
    pub fn ephemeris_key(config: &crate::config::Config) -> (String, u64) {
        (
            config.scenario.epoch_utc.clone(),
            config.integrator.ephemeris_node_s.to_bits(),
        )
    }

    /// Builds a scenario on a Sun/Moon table made by [`Scenario::ephemeris`] for a
    /// configuration with the same [`Scenario::ephemeris_key`] (shared, read-only).
    pub fn with_ephemeris(config: &CheckedConfig, table: Arc<SunMoonTable>) -> Self {
        let epoch = config.epoch();
        let frame = j2000_to_mean_of_epoch(&epoch);
        let truth = TruthModel::new(
            &config.spacecraft,
            &config.perturbations,
            &config.attitude_loop,
            &config.integrator,
            table,
            gmst_rad(&epoch),
            config.scenario.station_longitude_deg.to_radians(),
        );
        let truth = Arc::new(truth);
        Self {
            config: config.clone(),
            epoch,
            frame,
            plant: geokeep_sim::uncertainty::plant(&truth, &config.uncertainty),
            truth,
        }
    }

    /// The largest |perturbation acceleration| along each Hill axis of the nominal orbit over
    /// `[0, span_s]` (m/s²), sampled every 10 min from the same model as the MPC's forecast;
    /// what [`Config::state_bounds`] allows for between samples.
    pub fn peak_perturbation_hill(&self, linear: &LinearModel, span_s: f64) -> [f64; 3] {
        let step = 600.0;
        let n = (span_s / step).ceil() as usize;
        let mut peak = [0.0_f64; 3];
        for k in 0..=n {
            let w = linear.w_hill(&self.truth, k as f64 * step);
            for j in 0..3 {
                peak[j] = peak[j].max(w[j].abs());
            }
        }
        peak
    }

    /// The MPC's state bounds for a run of `span_s` seconds ([`Config::state_bounds`]).
    pub fn state_bounds(
        &self,
        linear: &LinearModel,
        span_s: f64,
    ) -> geokeep_controllers::mpc::StateBounds {
        let mut peak = self.peak_perturbation_hill(linear, span_s);
        if self.config.controller.bounds
            == geokeep_controllers::registry::BoundsMode::IntersampleThrust
        {
            let thrust = peak_thrust_hill(linear);
            for j in 0..3 {
                peak[j] += thrust[j];
            }
        }
        self.config.state_bounds(peak)
    }

    /// The configured initial truth state.
    pub fn initial_state(&self) -> TruthState {
        match &self.config.target {
            None => self.truth.initial_state(&self.config.initial),
            Some(t) => {
                // A satellite with a target starts on it (crate::fleet::TargetConfig).
                use geokeep_model::linear::idx;
                let x = t.target().state(&self.truth.nominal, 0.0);
                let mut init = self.config.initial.clone();
                for j in 0..3 {
                    init.position_offset_hill_m[j] += x[idx::DR + j];
                    init.velocity_offset_hill_m_s[j] += x[idx::DV + j];
                }
                self.truth.initial_state(&init)
            }
        }
    }

    /// What a closed loop of this scenario on the control model `linear` needs for a run of
    /// `protocol`: the models, the initial state and the configuration's tables that act in
    /// the loop.
    pub fn loop_setup(&self, linear: &Arc<LinearModel>, protocol: Protocol) -> LoopSetup {
        let c = &self.config;
        LoopSetup {
            truth: Arc::clone(&self.truth),
            plant: Arc::clone(&self.plant),
            linear: Arc::clone(linear),
            initial: self.initial_state(),
            protocol,
            windows: c.windows.clone(),
            operations: c.operations.clone(),
            uncertainty: c.uncertainty.clone(),
            faults: c.faults.clone(),
            navigation: c.navigation().cloned(),
            target: c.target.as_ref().map(crate::fleet::TargetConfig::target),
            slot: None,
        }
    }
}

/// The largest thrust acceleration along each Hill axis at the nominal attitude (m/s²): for
/// each axis and sign, every thruster's component that pushes that way at `f_max` (both input
/// components in `[0, f_max]`, eq. 8–9), summed, and the larger of the two signs. The bound a
/// plan can reach when it fires every such thruster for the whole period.
pub fn peak_thrust_hill(linear: &LinearModel) -> [f64; 3] {
    let b = &linear.b_c;
    let f_max = linear.geometry.f_max;
    std::array::from_fn(|j| {
        let row = geokeep_model::linear::idx::DV + j;
        let (mut pos, mut neg) = (0.0_f64, 0.0_f64);
        for m in 0..geokeep_model::linear::NU {
            let c = b[(row, m)] * f_max;
            if c > 0.0 {
                pos += c;
            } else {
                neg -= c;
            }
        }
        pos.max(neg)
    })
}

//! The ideal throttle of the paper's §III: every thruster with a non-zero command fires over
//! the whole period at thrust `min(‖u_i‖, f_max)` and its own gimbal angle
//! `γ_i = atan2(u_i,sin, u_i,cos)`. Several thrusters may fire at once and the two thrusters
//! of an assembly may point differently — the reference the on-off quantizers are judged by.

use crate::registered::{NoSettings, Registered};
use crate::{
    check_input, magnitude_and_angle, FiringSchedule, Quantized, Quantizer, QuantizerError,
    QuantizerStats,
};
use geokeep_model::error::Checked;
use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::Firing;

/// The ideal throttle (no state).
#[derive(Debug, Clone)]
pub struct Continuous {
    f_max: f64,
}

impl Continuous {
    /// A throttle for thrusters of `geometry.f_max` newtons.
    pub fn new(geometry: &Geometry) -> Self {
        Self {
            f_max: geometry.f_max,
        }
    }
}

impl Registered for Continuous {
    const NAME: &'static str = "continuous";
    const HELP: &'static str = "ideal throttle of the paper's §III (every thruster at its \
                                commanded thrust over the whole period)";
    type Settings = NoSettings;

    fn build(_settings: Checked<&NoSettings>, geometry: &Geometry) -> Result<Self, QuantizerError> {
        Ok(Self::new(geometry))
    }
}

impl Quantizer for Continuous {
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError> {
        check_input(u, dt)?;
        let mut stats = QuantizerStats::default();
        let mut schedule = FiringSchedule::off(t0, dt);
        for i in 0..N_THRUSTERS {
            let (m, gamma) = magnitude_and_angle(u, i);
            if m <= 0.0 {
                continue;
            }
            if m > self.f_max {
                stats.magnitude_limited += 1;
            }
            schedule.firings.push(Firing {
                thruster: i,
                t_on: t0,
                t_off: t0 + dt,
                gamma,
                thrust: m.min(self.f_max),
            });
        }
        Ok(Quantized { schedule, stats })
    }
}

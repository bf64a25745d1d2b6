//! # geokeep-quantizers
//!
//! Quantizers turn a controller's continuous command `u` (8; `u_i = [sin γ_i f_i, cos γ_i f_i]`,
//! held over one control period) into a [`FiringSchedule`]: per thruster, on-intervals with the
//! gimbal angle during each (docs/architecture.md §7). Every quantizer keeps its own state
//! explicitly (an impulse residual, a warm start) and reports what it had to change
//! ([`QuantizerStats`]).
//!
//! The schedule is what the truth integrates: thrusters switch exactly at the on/off times and
//! push with `thrust` newtons at their own gimbal angle.
//!
//! The quantizers are [`continuous`], [`pwm`] (the paper's §IV), [`sigma_delta`] and
//! [`milp_exact`] (with its slot solver [`slot_bnb`]); [`operations`] holds every quantizer to
//! the thrusters' operating rules. What a quantizer that configuration can choose implements
//! is in [`registered`], the list of them (`quantizer.kind`) in [`registry`].
//!
//! # Example
//!
//! The paper's sequential PWM (`N_p = 5`) quantizing a plan's command for one hour: thruster 1
//! at half of `f_max` and thruster 3 at a quarter, both at their nominal gimbal angle. Each
//! fires in every one of the five pulse periods of 720 s, for the same fraction of it as of
//! `f_max`, one after the other: thruster 1 for 360 s from the pulse period's start, then
//! thruster 3 for 180 s.
//!
//! ```
//! use geokeep_model::error::Checked;
//! use geokeep_model::linear::InputVector;
//! use geokeep_model::spacecraft::{Geometry, SpacecraftConfig};
//! use geokeep_quantizers::pwm::{PwmConfig, SequentialPwm};
//! use geokeep_quantizers::Quantizer;
//!
//! let geometry = Geometry::new(&SpacecraftConfig::default());
//! let f_max = geometry.f_max;
//! let config = Checked::new(PwmConfig::default(), "quantizer.pwm")?;
//! let mut pwm = SequentialPwm::new(config, &geometry);
//! // u_i = [sin γ_i f_i, cos γ_i f_i] at the nominal angles γ̄_i.
//! let mut u = InputVector::zeros();
//! for (i, f) in [(0, 0.5 * f_max), (2, 0.25 * f_max)] {
//!     let g = geometry.gamma_nominal[i];
//!     u[2 * i] = g.sin() * f;
//!     u[2 * i + 1] = g.cos() * f;
//! }
//! let out = pwm.schedule(&u, 0.0, 3600.0)?;
//! let s = &out.schedule;
//! assert!(!out.stats.overflowed && out.stats.magnitude_limited == 0);
//!
//! // Five pulses of each commanded thruster: half and a quarter of the hour in all.
//! assert_eq!(s.pulses(), [5, 0, 5, 0]);
//! let on = s.on_time();
//! assert!((on[0] - 1800.0).abs() < 1e-9 && (on[2] - 900.0).abs() < 1e-9);
//! // One thruster at a time, each at its own gimbal angle.
//! assert_eq!(s.max_simultaneous(), 1);
//! let (first, second) = (&s.firings[0], &s.firings[1]);
//! assert_eq!((first.thruster, second.thruster), (0, 2));
//! assert_eq!((first.t_on, second.t_on), (0.0, first.t_off));
//! assert!((first.t_off - 360.0).abs() < 1e-9 && (second.t_off - 540.0).abs() < 1e-9);
//! assert!((first.gamma - geometry.gamma_nominal[0]).abs() < 1e-12);
//! // The next pulse period starts at 720 s.
//! assert_eq!(s.firings[2].t_on, 720.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod continuous;
pub mod milp_exact;
pub mod operations;
pub mod pwm;
pub mod registered;
pub mod registry;
pub mod sigma_delta;
pub mod slot_bnb;

use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::Geometry;
use serde::{Deserialize, Serialize};
use std::time::Duration;
use thiserror::Error;

pub use geokeep_model::firing::FiringSchedule;

/// What a quantizer had to do to the command in one period.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct QuantizerStats {
    /// Thrusters whose commanded magnitude ‖u_i‖ exceeded f_max and was limited.
    pub magnitude_limited: u32,
    /// The on-times did not fit the period (or the pulse period) and were scaled or clipped.
    pub overflowed: bool,
    /// On-times dropped or rounded because of the minimum on-time.
    pub below_min_on_time: u32,
    /// Wall time spent (for the optimising quantizers).
    pub solve_time: Duration,
    /// An optimising quantizer did not finish and fell back to a simpler rule.
    pub fallback: bool,
}

/// A quantizer's output for one period.
#[derive(Debug, Clone, PartialEq)]
pub struct Quantized {
    /// The firing schedule.
    pub schedule: FiringSchedule,
    /// What had to change.
    pub stats: QuantizerStats,
}

/// Bad configuration or input (not an outcome).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum QuantizerError {
    /// A rejected configuration value.
    #[error(transparent)]
    Config(#[from] geokeep_model::error::ConfigError),
    /// NaN or infinity in the command.
    #[error("non-finite command u[{index}] = {value}")]
    NonFinite {
        /// Component.
        index: usize,
        /// Value.
        value: f64,
    },
    /// The period is not positive.
    #[error("period dt = {0} s: must be > 0")]
    BadPeriod(f64),
    /// A quantizer defined outside geokeep failed (a Python quantizer raised, or returned
    /// firings that are not firings); the message is its own.
    #[error("{0}")]
    External(String),
}

/// Turns a continuous command into on-off firings, one control period at a time.
pub trait Quantizer: Send {
    /// Short name for outputs (`"continuous"`, `"pwm"`, `"sigma-delta"`, `"milp-exact"`).
    fn name(&self) -> &str;

    /// The firings for the period `[t0, t0 + dt]` given the command `u` held over it.
    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError>;
}

/// Magnitude `‖u_i‖` and gimbal angle `γ_i = atan2(u_sin, u_cos)` of thruster `i`'s command.
pub fn magnitude_and_angle(u: &InputVector, i: usize) -> (f64, f64) {
    let (s, c) = (u[2 * i], u[2 * i + 1]);
    ((s * s + c * c).sqrt(), s.atan2(c))
}

/// Checks a command and a period.
pub fn check_input(u: &InputVector, dt: f64) -> Result<(), QuantizerError> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(QuantizerError::BadPeriod(dt));
    }
    for (index, &value) in u.iter().enumerate() {
        if !value.is_finite() {
            return Err(QuantizerError::NonFinite { index, value });
        }
    }
    Ok(())
}

/// The gimbal angle used when a thruster's command is zero (no firing happens, but the angle
/// must be defined): the torque-free nominal angle.
pub fn idle_angle(geometry: &Geometry, i: usize) -> f64 {
    geometry.gamma_nominal[i]
}

/// `u_i` limited to the magnitude `f_max` (the QP's box allows up to `√2 f_max`), and whether
/// it had to be limited.
pub fn limit_magnitude(u: &InputVector, i: usize, f_max: f64) -> ([f64; 2], bool) {
    let (m, _) = magnitude_and_angle(u, i);
    let (s, c) = (u[2 * i], u[2 * i + 1]);
    if m > f_max {
        let k = f_max / m;
        ([s * k, c * k], true)
    } else {
        ([s, c], false)
    }
}

pub use registered::Registered;
pub use registry::{build, QuantizerConfig, QuantizerKind};

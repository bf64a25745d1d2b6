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

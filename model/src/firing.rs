//! Thruster firings: the on-intervals the truth integrates (eq. 2–4 with the gimbal angle of
//! each firing).

use serde::{Deserialize, Serialize};

/// One thruster on-interval: thruster `thruster` (0-based) delivers `thrust` N at gimbal angle
/// `gamma` (rad) over `[t_on, t_off)` (s since the epoch).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Firing {
    /// Thruster index 0..4.
    pub thruster: usize,
    /// Switch-on time (s).
    pub t_on: f64,
    /// Switch-off time (s).
    pub t_off: f64,
    /// Gimbal angle γ during the firing (rad).
    pub gamma: f64,
    /// Thrust magnitude (N): `f_max` for an on-off thruster.
    pub thrust: f64,
}

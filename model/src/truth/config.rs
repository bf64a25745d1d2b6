//! Integration settings and the initial deviation from the nominal station.

use crate::error::{require_finite, require_positive, ConfigError};
use serde::{Deserialize, Serialize};

/// Integration settings.
///
/// By default the integrator is multi-rate: the orbit (r, v; period one day) takes RK4 steps of
/// at most `orbit_step_s`, and within each of them the attitude, wheels and observer take an
/// even number of RK4 sub-steps of at most `step_s`. The attitude sees the position through a
/// quadratic predictor over the orbit step (SRP torque, shadow, gravity gradient); the orbit
/// sees the attitude (thrust direction) at its stage times from the sub-steps, exactly.
/// `single_rate = true` integrates the whole state with `step_s` instead.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// Maximum RK4 step of the attitude loop (s). Steps are shortened to land on every switch
    /// time.
    pub step_s: f64,
    /// Maximum RK4 step of the orbit in the multi-rate scheme (s); at least `2 step_s` is
    /// used.
    pub orbit_step_s: f64,
    /// Integrate orbit and attitude together with `step_s` (for validation).
    pub single_rate: bool,
    /// Node spacing of the interpolated Sun/Moon table (s).
    pub ephemeris_node_s: f64,
}

impl Default for IntegratorConfig {
    fn default() -> Self {
        Self {
            step_s: 5.0,
            orbit_step_s: 60.0,
            single_rate: false,
            ephemeris_node_s: 3600.0,
        }
    }
}

impl IntegratorConfig {
    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_positive(&format!("{prefix}.step_s"), self.step_s)?;
        require_positive(&format!("{prefix}.orbit_step_s"), self.orbit_step_s)?;
        require_positive(&format!("{prefix}.ephemeris_node_s"), self.ephemeris_node_s)?;
        if self.step_s > 60.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.step_s"),
                self.step_s,
                "must be ≤ 60 s (the inner attitude loop has time constants of ~5 s)",
            ));
        }
        if self.orbit_step_s > 600.0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.orbit_step_s"),
                self.orbit_step_s,
                "must be ≤ 600 s (RK4 on the one-day orbit)",
            ));
        }
        Ok(())
    }
}

/// Initial deviation from the nominal station and nadir attitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialStateConfig {
    /// Start on the J2 equilibrium radius, r̄ + Δr with Δr ≈ 0.52 km
    /// ([`crate::constants::j2_equilibrium_offset`]), where a J2-only orbit at angular rate
    /// n = ω_E does not drift in longitude; `position_offset_hill_m` is added on top. At r̄
    /// itself J2 drifts the station by 0.0067°/day, which the controller would have to cancel
    /// with radial thrust from the first hour. Ignored when J2 is off.
    pub j2_equilibrium: bool,
    /// Position offset from the nominal station in the Hill frame (m).
    pub position_offset_hill_m: [f64; 3],
    /// Velocity offset from the nominal circular velocity in the Hill frame (m/s).
    pub velocity_offset_hill_m_s: [f64; 3],
    /// Initial attitude error about p1, p2, p3 (deg), applied as `C_pd = C1 C2 C3`.
    pub attitude_error_deg: [f64; 3],
    /// Initial angular-rate error `δω` (rad/s).
    pub rate_error_rad_s: [f64; 3],
    /// Initial wheel speeds (rad/s).
    pub wheel_speed_rad_s: [f64; 3],
}

impl Default for InitialStateConfig {
    fn default() -> Self {
        Self {
            j2_equilibrium: true,
            position_offset_hill_m: [0.0; 3],
            velocity_offset_hill_m_s: [0.0; 3],
            attitude_error_deg: [0.0; 3],
            rate_error_rad_s: [0.0; 3],
            wheel_speed_rad_s: [0.0; 3],
        }
    }
}

impl InitialStateConfig {
    /// The deviation as given, from r̄ itself (no equilibrium offset).
    pub fn at_nominal_radius() -> Self {
        Self {
            j2_equilibrium: false,
            ..Self::default()
        }
    }

    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        require_finite(
            &format!("{prefix}.position_offset_hill_m"),
            &self.position_offset_hill_m,
        )?;
        require_finite(
            &format!("{prefix}.velocity_offset_hill_m_s"),
            &self.velocity_offset_hill_m_s,
        )?;
        require_finite(
            &format!("{prefix}.attitude_error_deg"),
            &self.attitude_error_deg,
        )?;
        require_finite(
            &format!("{prefix}.rate_error_rad_s"),
            &self.rate_error_rad_s,
        )?;
        require_finite(
            &format!("{prefix}.wheel_speed_rad_s"),
            &self.wheel_speed_rad_s,
        )?;
        Ok(())
    }
}

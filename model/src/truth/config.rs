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
/// `single_rate = true` integrates the whole state with RK4 at `step_s` instead.
///
/// `attitude_method` is how the attitude sub-steps are taken: the exponential integrator of
/// [`AttitudeMethod::Exponential`] (the default, at 30 s), which integrates the closed inner
/// loop's linear part exactly and so takes steps that its gain `k1` would not allow RK4, or
/// RK4 (at 5 s: `attitude_method = "rk4"` with `step_s = 5`). The default's 425-day figures
/// are those of RK4 at 5 s to 0.2 % (docs/validation.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegratorConfig {
    /// Maximum step of the attitude loop (s). Steps are shortened to land on every switch
    /// time.
    pub step_s: f64,
    /// How the attitude, wheels and observer are stepped in the multi-rate scheme: `"rk4"` or
    /// `"exponential"` ([`AttitudeMethod`]). `single_rate` always takes RK4.
    pub attitude_method: AttitudeMethod,
    /// Largest spacing (s) of the states handed to the observer (the run's metrics and
    /// outputs) with `attitude_method = "exponential"`: its steps are filled in by the
    /// scheme's continuous extension at every `observe_step_s` from each step's start. RK4
    /// hands on the state after every step.
    pub observe_step_s: f64,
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
            step_s: 30.0,
            attitude_method: AttitudeMethod::Exponential,
            observe_step_s: 5.0,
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
        require_positive(&format!("{prefix}.observe_step_s"), self.observe_step_s)?;
        require_positive(&format!("{prefix}.ephemeris_node_s"), self.ephemeris_node_s)?;
        let rk4 = self.single_rate || self.attitude_method == AttitudeMethod::Rk4;
        match self.attitude_method {
            _ if rk4 && self.step_s > RK4_MAX_STEP_S => {
                return Err(ConfigError::invalid(
                    format!("{prefix}.step_s"),
                    self.step_s,
                    "must be ≤ 10 s with attitude_method = \"rk4\" or single_rate (RK4 on the \
                     inner loop's fastest mode, −k1 = −0.2 /s, is unstable above 14 s; 5 s is \
                     the reference step)",
                ));
            }
            AttitudeMethod::Exponential if self.step_s > 300.0 => {
                return Err(ConfigError::invalid(
                    format!("{prefix}.step_s"),
                    self.step_s,
                    "must be ≤ 300 s with attitude_method = \"exponential\" (the orbit step \
                     holds at least two attitude steps and at most 600 s)",
                ));
            }
            _ => {}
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

/// The largest `step_s` RK4 takes (s): the inner loop's fastest mode, `−k1` = −0.2 /s, puts
/// `h k1` = 2 at 10 s, inside RK4's stability interval (2.785) but far from accurate.
pub const RK4_MAX_STEP_S: f64 = 10.0;

/// How the multi-rate integrator steps the attitude part (quaternion, body rate, wheel speeds,
/// observer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AttitudeMethod {
    /// Classical RK4 on the closed-loop vector field. Its step is held near 5 s by the inner
    /// loop's fastest mode (`k1` = 0.2 /s: `h λ` = 1 at 5 s).
    Rk4,
    /// Exponential time differencing (ETD2RK, Cox & Matthews 2002) in the attitude error
    /// coordinates: the inner loop linearised about nadir pointing (eq. 6 with the rigid body
    /// of eq. 1c–1d, per axis) is integrated exactly, the rest of the vector field (gyroscopic
    /// and kinematic nonlinearity, the ω_d coupling, SRP, gravity-gradient and thrust torques,
    /// an inexact attitude knowledge) as a remainder interpolated linearly over the step. A
    /// step in which a wheel saturates is retaken by RK4 at 5 s.
    Exponential,
}

impl AttitudeMethod {
    /// Every method, in the order of their names.
    pub const ALL: [Self; 2] = [Self::Rk4, Self::Exponential];

    /// The configuration name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Rk4 => "rk4",
            Self::Exponential => "exponential",
        }
    }
}

crate::registered_names!(
    AttitudeMethod,
    "attitude method",
    "integrator.attitude_method"
);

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_attitude_method_and_its_step_are_validated_naming_the_field() {
        assert!(IntegratorConfig::default().validate("integrator").is_ok());
        let exp = |step_s| IntegratorConfig {
            step_s,
            attitude_method: AttitudeMethod::Exponential,
            ..IntegratorConfig::default()
        };
        assert!(exp(30.0).validate("integrator").is_ok());
        assert!(exp(300.0).validate("integrator").is_ok());
        let e = exp(301.0).validate("integrator").unwrap_err().to_string();
        assert!(e.starts_with("integrator.step_s = 301"), "{e}");
        let rk4 = |step_s, single_rate| IntegratorConfig {
            step_s,
            single_rate,
            attitude_method: AttitudeMethod::Rk4,
            ..IntegratorConfig::default()
        };
        assert!(rk4(5.0, false).validate("integrator").is_ok());
        assert!(rk4(10.0, true).validate("integrator").is_ok());
        for c in [
            rk4(30.0, false),
            IntegratorConfig {
                single_rate: true,
                ..exp(30.0)
            },
        ] {
            let e = c.validate("integrator").unwrap_err().to_string();
            assert!(
                e.starts_with("integrator.step_s = 30") && e.contains("rk4"),
                "{e}"
            );
        }
        let bad = IntegratorConfig {
            observe_step_s: 0.0,
            ..IntegratorConfig::default()
        };
        let e = bad.validate("integrator").unwrap_err().to_string();
        assert!(e.starts_with("integrator.observe_step_s = 0"), "{e}");
        // Names: parsed, printed and deserialised; an unknown one named with the known ones.
        for m in AttitudeMethod::ALL {
            assert_eq!(AttitudeMethod::parse(m.as_str()).unwrap(), m);
            assert_eq!(m.to_string(), m.as_str());
        }
        let e = AttitudeMethod::parse("euler").unwrap_err().to_string();
        assert!(
            e.starts_with("integrator.attitude_method = \"euler\"")
                && e.contains("rk4, exponential"),
            "{e}"
        );
        let c: IntegratorConfig =
            serde_json::from_str(r#"{"attitude_method": "exponential"}"#).unwrap();
        assert_eq!(c.attitude_method, AttitudeMethod::Exponential);
        let e = serde_json::from_str::<IntegratorConfig>(r#"{"attitude_method": "euler"}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("unknown attitude method \"euler\" (known: rk4, exponential)"),
            "{e}"
        );
        assert!(
            serde_json::from_str::<IntegratorConfig>(r#"{"attitude_methods": "rk4"}"#).is_err()
        );
    }
}

//! Weights of the MPC cost (paper eq. 10, §III-D) shared by every controller that needs a
//! quadratic cost (QP MPC, LQR baseline, terminal cost from the DARE).

use geokeep_model::error::{require_non_negative, require_positive, ConfigError, Validate};
use geokeep_model::linear::{NU, NX};
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// The length unit in which the position and velocity weights are expressed.
///
/// The paper does not state the units behind Q. With `km`, `q_r` means "per km²": the SI weight is
/// `1e-6 q_r` per m² (and likewise `q_rdot` per (km/s)²), so a km-valued `q_r` of 1e-3 penalises a
/// 1 km error as much as an SI `q_r` of 1e-3 penalises a 1 m error (docs/architecture.md §6).
///
/// `km` is the default because it is the reading that reproduces the paper's Δv (76 m/s/yr
/// against its 84.3 over a year on the truth); the literal SI reading (`m`) holds the station
/// far tighter than its window for 4.9× the Δv and, with PWM, overflows the pulses and diverges.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum LengthUnit {
    /// Metres (the literal SI reading of the paper's weights).
    #[serde(rename = "m")]
    Metre,
    /// Kilometres (the default: the reading that reproduces the paper).
    #[default]
    #[serde(rename = "km")]
    Kilometre,
}

impl LengthUnit {
    /// Factor that turns a weight per unit² into a weight per m².
    pub fn weight_to_si(self) -> f64 {
        match self {
            LengthUnit::Metre => 1.0,
            LengthUnit::Kilometre => 1e-6,
        }
    }

    /// The unit's name as written in configuration files.
    pub fn as_str(self) -> &'static str {
        match self {
            LengthUnit::Metre => "m",
            LengthUnit::Kilometre => "km",
        }
    }
}

/// State and input weights. `Default` is the paper (§III-D):
/// `Q = diag{10⁻³ diag(0,1,1), 0, 10⁻³ I, 10⁻³ I, 10⁻² I, 0}`,
/// `R = R_thrust + R_torque = 10⁴ I + 10⁴ LᵀL`, `L = blkdiag(B_1^τ … B_4^τ)`, so that
/// `uᵀRu = 10⁴ Σ f_i² + 10⁴ Σ τ_i²`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MpcWeights {
    /// Diagonal of Q_r on δr_h (per `position_unit`²).
    pub q_r: [f64; 3],
    /// Diagonal of Q_ṙ on δṙ_h (per (`position_unit`/s)²).
    pub q_rdot: [f64; 3],
    /// Diagonal of Q_θ on δθ (per rad²).
    pub q_theta: [f64; 3],
    /// Diagonal of Q_ω on δω (per (rad/s)²).
    pub q_omega: [f64; 3],
    /// Diagonal of Q_γ̇ on the wheel speeds (per (rad/s)²).
    pub q_wheel: [f64; 3],
    /// Diagonal of Q_x̂d on the observer state.
    pub q_xd: [f64; 6],
    /// `R_thrust = r_thrust I` (per N²); must be > 0 so that R is positive definite.
    pub r_thrust: f64,
    /// `R_torque = r_torque LᵀL` (per (N m)²).
    pub r_torque: f64,
    /// Include `R_torque` (the paper's 87.35 m/s case switches it off).
    pub torque_penalty: bool,
    /// Length unit of `q_r` and `q_rdot`: `"km"` (default, the paper's reading) or `"m"`.
    pub position_unit: LengthUnit,
    /// `r₁`, a linear fuel term (per N of input): `r₁ Σ_k Σ_j u_j,k` is added to the MPC's
    /// cost. With `u ≥ 0` it is linear in the thrust, `r₁ Σ f_i (sin γ_i + cos γ_i)`, and
    /// prices fuel at the margin where the quadratic `R_thrust` prices it at nearly zero, so
    /// corrections gather nearer the nodes. 0 (the default) is the paper's cost. Used by the
    /// MPCs' QP (the QP MPC and the MILP MPC's branch and bound); the LQR has no linear term.
    pub fuel_linear: f64,
}

impl Default for MpcWeights {
    fn default() -> Self {
        Self {
            q_r: [0.0, 1e-3, 1e-3],
            q_rdot: [0.0; 3],
            q_theta: [1e-3; 3],
            q_omega: [1e-3; 3],
            q_wheel: [1e-2; 3],
            q_xd: [0.0; 6],
            r_thrust: 1e4,
            r_torque: 1e4,
            torque_penalty: true,
            position_unit: LengthUnit::Kilometre,
            fuel_linear: 0.0,
        }
    }
}

impl Validate for MpcWeights {
    /// Checks every field; `prefix` is the TOML path of this table (e.g. `"controller.weights"`).
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let groups: [(&str, &[f64]); 6] = [
            ("q_r", &self.q_r),
            ("q_rdot", &self.q_rdot),
            ("q_theta", &self.q_theta),
            ("q_omega", &self.q_omega),
            ("q_wheel", &self.q_wheel),
            ("q_xd", &self.q_xd),
        ];
        for (name, vals) in groups {
            for (i, v) in vals.iter().enumerate() {
                require_non_negative(&format!("{prefix}.{name}[{i}]"), *v)?;
            }
        }
        require_positive(&format!("{prefix}.r_thrust"), self.r_thrust)?;
        require_non_negative(&format!("{prefix}.r_torque"), self.r_torque)?;
        require_non_negative(&format!("{prefix}.fuel_linear"), self.fuel_linear)?;
        Ok(())
    }
}

impl MpcWeights {
    /// The diagonal of Q in SI units (position weights scaled by [`LengthUnit::weight_to_si`]).
    pub fn q_diagonal(&self) -> SVector<f64, NX> {
        let s = self.position_unit.weight_to_si();
        let mut d = SVector::<f64, NX>::zeros();
        let blocks: [(&[f64], usize, f64); 6] = [
            (&self.q_r, 0, s),
            (&self.q_rdot, 3, s),
            (&self.q_theta, 6, 1.0),
            (&self.q_omega, 9, 1.0),
            (&self.q_wheel, 12, 1.0),
            (&self.q_xd, 15, 1.0),
        ];
        for (vals, off, scale) in blocks {
            for (i, v) in vals.iter().enumerate() {
                d[off + i] = v * scale;
            }
        }
        d
    }

    /// `Q` (21×21, SI).
    pub fn q_matrix(&self) -> SMatrix<f64, NX, NX> {
        SMatrix::from_diagonal(&self.q_diagonal())
    }

    /// `R = r_thrust I + r_torque LᵀL` (8×8, SI), the torque term only with `torque_penalty`.
    pub fn r_matrix(&self, geometry: &Geometry) -> SMatrix<f64, NU, NU> {
        let mut r = SMatrix::<f64, NU, NU>::identity() * self.r_thrust;
        if self.torque_penalty && self.r_torque > 0.0 {
            // LᵀL is block diagonal: (B_i^τ)ᵀ B_i^τ on each thruster's 2×2 block.
            for i in 0..N_THRUSTERS {
                let bt = &geometry.b_torque[i];
                let blk = bt.transpose() * bt * self.r_torque;
                let mut v = r.fixed_view_mut::<2, 2>(2 * i, 2 * i);
                v += blk;
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geokeep_model::spacecraft::SpacecraftConfig;

    #[test]
    fn defaults_are_the_paper() {
        let w = MpcWeights::default();
        w.validate("w").unwrap();
        assert_eq!(w.position_unit, LengthUnit::Kilometre);
        let q = w.q_diagonal();
        assert_eq!(q[0], 0.0);
        assert!((q[1] - 1e-9).abs() < 1e-24, "1e-3 per km² is 1e-9 per m²");
        assert_eq!(q[12], 1e-2);
        assert_eq!(q[20], 0.0);
        let g = Geometry::new(&SpacecraftConfig::default());
        let r = w.r_matrix(&g);
        // uᵀ R u = 1e4 f² + 1e4 τ² for a single firing.
        let (s, c) = 0.3f64.sin_cos();
        let f = 0.07;
        let mut u = SVector::<f64, NU>::zeros();
        u[2] = s * f;
        u[3] = c * f;
        let tau = g.torque(1, f, 0.3).norm();
        let cost = (u.transpose() * r * u)[0];
        assert!((cost - 1e4 * (f * f + tau * tau)).abs() < 1e-12 * cost);
        assert!(r.cholesky().is_some());
    }

    #[test]
    fn km_scales_position_weights_and_serde_round_trips() {
        let w: MpcWeights =
            serde_json::from_str(r#"{"position_unit": "km", "torque_penalty": false}"#).unwrap();
        assert_eq!(w.position_unit, LengthUnit::Kilometre);
        assert!((w.q_diagonal()[1] - 1e-9).abs() < 1e-24);
        assert_eq!(w.q_diagonal()[6], 1e-3);
        let g = Geometry::new(&SpacecraftConfig::default());
        assert_eq!(w.r_matrix(&g), SMatrix::<f64, NU, NU>::identity() * 1e4);
        let back: MpcWeights = serde_json::from_str(&serde_json::to_string(&w).unwrap()).unwrap();
        assert_eq!(back, w);
        assert!(serde_json::from_str::<MpcWeights>(r#"{"q_r_typo": [0, 0, 0]}"#).is_err());
        assert!(serde_json::from_str::<MpcWeights>(r#"{"position_unit": "mm"}"#).is_err());
    }

    #[test]
    fn validate_names_field_and_value() {
        let w = MpcWeights {
            q_theta: [1e-3, -1.0, 1e-3],
            ..MpcWeights::default()
        };
        let e = w.validate("controller.weights").unwrap_err().to_string();
        assert!(
            e.contains("controller.weights.q_theta[1]") && e.contains("-1"),
            "{e}"
        );
        let w = MpcWeights {
            r_thrust: 0.0,
            ..MpcWeights::default()
        };
        let e = w.validate("w").unwrap_err().to_string();
        assert!(e.contains("w.r_thrust"), "{e}");
        for bad in [-1.0, f64::NAN, f64::INFINITY] {
            let w = MpcWeights {
                fuel_linear: bad,
                ..MpcWeights::default()
            };
            let e = w.validate("controller.weights").unwrap_err().to_string();
            assert!(
                e.contains("controller.weights.fuel_linear") && e.contains(&bad.to_string()),
                "{e}"
            );
        }
        assert_eq!(MpcWeights::default().fuel_linear, 0.0);
    }
}

//! What the inner loop believes of the attitude and rate when its knowledge is not exact
//! ([`TruthModel::propagate_with_knowledge`](super::TruthModel::propagate_with_knowledge)).

use nalgebra::{Matrix3, Rotation3, Vector3};

/// The error of the onboard attitude and rate knowledge, held constant over an integration
/// span.
///
/// The believed attitude is the true one rotated by the small angle `angle_error` about the
/// body axes, `C_p̂g = exp(−angle_error^×) C_pg ≈ (I − angle_error^×) C_pg`, the convention of
/// the linear model's `C_pd ≈ I − δθ^×`: the attitude error the spacecraft believes is
/// `δθ̂ = δθ + angle_error` to first order. The believed rate is `ω̂ = ω + rate_error`.
/// `Default` is exact knowledge.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AttitudeKnowledge {
    /// The rotation vector from the true attitude to the believed one, in body axes (rad).
    pub angle_error: Vector3<f64>,
    /// Believed minus true body rate `ω_p^{pg}`, in body axes (rad/s).
    pub rate_error: Vector3<f64>,
}

impl AttitudeKnowledge {
    /// Whether the knowledge is exact (both errors zero; `−0.0` counts as zero).
    pub fn is_exact(&self) -> bool {
        self.angle_error
            .iter()
            .chain(&self.rate_error)
            .all(|v| *v == 0.0)
    }

    /// `C_p̂p = exp(−angle_error^×)`, so that `C_p̂g = C_p̂p C_pg`.
    pub fn attitude_rotation(&self) -> Matrix3<f64> {
        Rotation3::from_scaled_axis(-self.angle_error).into_inner()
    }
}

/// An inexact knowledge prepared for the vector field.
#[derive(Debug, Clone, Copy)]
pub(super) struct Belief {
    /// `C_p̂p` row-major.
    pub(super) rotation: [[f64; 3]; 3],
    /// `ω̂ − ω` (rad/s, body).
    pub(super) rate_error: [f64; 3],
}

impl Belief {
    /// The knowledge as the vector field uses it, or `None` when it is exact (the field then
    /// takes the exact-knowledge arithmetic).
    pub(super) fn new(k: &AttitudeKnowledge) -> Option<Self> {
        if k.is_exact() {
            return None;
        }
        let r = k.attitude_rotation();
        Some(Self {
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
            rate_error: [k.rate_error.x, k.rate_error.y, k.rate_error.z],
        })
    }

    /// `C_p̂g` rows from `C_pg` rows (or both relative to the Earth of date).
    #[inline(always)]
    pub(super) fn attitude(&self, c: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
        let r = &self.rotation;
        std::array::from_fn(|i| {
            std::array::from_fn(|j| r[i][0] * c[0][j] + r[i][1] * c[1][j] + r[i][2] * c[2][j])
        })
    }

    /// `ω̂` from `ω`.
    #[inline(always)]
    pub(super) fn rate(&self, w: &[f64; 3]) -> [f64; 3] {
        let e = &self.rate_error;
        [w[0] + e[0], w[1] + e[1], w[2] + e[2]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::skew;

    #[test]
    fn the_believed_attitude_is_the_truth_rotated_by_minus_the_angle_error() {
        let e = Vector3::new(1e-4, -2e-4, 3e-4);
        let k = AttitudeKnowledge {
            angle_error: e,
            rate_error: Vector3::zeros(),
        };
        let r = k.attitude_rotation();
        // First order: I − e^×; exact: a rotation by |e| about e, orthonormal.
        assert!((r - (Matrix3::identity() - skew(&e))).norm() < 1e-7);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-15);
        assert!((r * e - e).norm() < 1e-18);
        assert!(!k.is_exact());
        assert!(AttitudeKnowledge::default().is_exact());
        let minus_zero = AttitudeKnowledge {
            angle_error: Vector3::new(-0.0, 0.0, -0.0),
            rate_error: Vector3::new(0.0, -0.0, 0.0),
        };
        assert!(minus_zero.is_exact());
        assert!(Belief::new(&minus_zero).is_none());
    }
}

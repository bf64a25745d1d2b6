//! The truth state and the block layout it shares with the linear state of
//! [`crate::linear`].

use crate::attitude::dcm_from_quat;
use crate::constants::MU_EARTH;
use nalgebra::{Matrix3, SVector, Vector3};

/// Length of the position block (`r_g` in the truth, `δr_h` in the linear model).
pub const POSITION_LEN: usize = 3;
/// Length of the velocity block (`v_g`, `δṙ_h`).
pub const VELOCITY_LEN: usize = 3;
/// Length of the angular-rate block (`ω_p^{pg}`, `δω`).
pub const RATE_LEN: usize = 3;
/// Length of the wheel-speed block (`γ̇`).
pub const WHEELS_LEN: usize = 3;
/// Length of the observer block (`x̂_d`).
pub const OBSERVER_LEN: usize = 6;

/// Offsets of the blocks of a state ordered position, velocity, attitude, angular rate, wheel
/// speeds, observer. The truth state and the linear state of [`crate::linear`] share this
/// order and differ only in the attitude: the quaternion of `C_pg` (4) in the truth, the small
/// angles `δθ` (3) in the linear model ([`StateLayout::TRUTH`], [`StateLayout::LINEAR`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    /// Offset of the position.
    pub position: usize,
    /// Offset of the velocity.
    pub velocity: usize,
    /// Offset of the attitude.
    pub attitude: usize,
    /// Length of the attitude.
    pub attitude_len: usize,
    /// Offset of the angular rate.
    pub rate: usize,
    /// Offset of the wheel speeds.
    pub wheels: usize,
    /// Offset of the observer state.
    pub observer: usize,
    /// Dimension of the state.
    pub dim: usize,
}

impl StateLayout {
    /// The truth state (22): `r_g (3), v_g (3), q_pg (4, vector part first), ω_p^{pg} (3),
    /// γ̇ (3), x̂_d (6)`.
    pub const TRUTH: Self = Self::with_attitude_len(4);
    /// The linear state (21): `δr_h (3), δṙ_h (3), δθ (3), δω (3), γ̇ (3), x̂_d (6)`.
    pub const LINEAR: Self = Self::with_attitude_len(3);

    /// The layout with an attitude of `attitude_len` components.
    pub const fn with_attitude_len(attitude_len: usize) -> Self {
        let position = 0;
        let velocity = position + POSITION_LEN;
        let attitude = velocity + VELOCITY_LEN;
        let rate = attitude + attitude_len;
        let wheels = rate + RATE_LEN;
        let observer = wheels + WHEELS_LEN;
        Self {
            position,
            velocity,
            attitude,
            attitude_len,
            rate,
            wheels,
            observer,
            dim: observer + OBSERVER_LEN,
        }
    }

    /// `(name, offset, length)` of every block, in order, with the names given in that order.
    pub const fn blocks(&self, names: [&'static str; 6]) -> [(&'static str, usize, usize); 6] {
        [
            (names[0], self.position, POSITION_LEN),
            (names[1], self.velocity, VELOCITY_LEN),
            (names[2], self.attitude, self.attitude_len),
            (names[3], self.rate, RATE_LEN),
            (names[4], self.wheels, WHEELS_LEN),
            (names[5], self.observer, OBSERVER_LEN),
        ]
    }
}

/// Offsets of the blocks of the truth state ([`StateLayout::TRUTH`]).
pub mod idx {
    use super::StateLayout;

    /// `r_g` (m).
    pub const R: usize = StateLayout::TRUTH.position;
    /// `v_g` (m/s).
    pub const V: usize = StateLayout::TRUTH.velocity;
    /// `q_pg` (vector part first).
    pub const Q: usize = StateLayout::TRUTH.attitude;
    /// `ω_p^{pg}` (rad/s).
    pub const OMEGA: usize = StateLayout::TRUTH.rate;
    /// `γ̇` (rad/s).
    pub const WHEEL: usize = StateLayout::TRUTH.wheels;
    /// `x̂_d`.
    pub const XD: usize = StateLayout::TRUTH.observer;
}

/// Dimension of the truth state.
pub const TRUTH_DIM: usize = StateLayout::TRUTH.dim;
/// The truth state vector.
pub type StateVec = SVector<f64, TRUTH_DIM>;

/// Dimension of the attitude part of the state, `q, ω, γ̇, x̂_d` (from [`idx::Q`]), which the
/// multi-rate integrator advances on its own.
pub(super) const ATT_DIM: usize = TRUTH_DIM - idx::Q;

/// Offsets of the blocks within the attitude part (relative to [`idx::Q`]).
pub(super) mod att {
    use super::idx;

    /// `q_pg`.
    pub const Q: usize = 0;
    /// `ω_p^{pg}`.
    pub const OMEGA: usize = idx::OMEGA - idx::Q;
    /// `γ̇`.
    pub const WHEEL: usize = idx::WHEEL - idx::Q;
    /// `x̂_d`.
    pub const XD: usize = idx::XD - idx::Q;
}

/// The quaternion of an attitude part.
#[inline(always)]
pub(super) fn att_quat(y: &[f64; ATT_DIM]) -> [f64; 4] {
    [y[att::Q], y[att::Q + 1], y[att::Q + 2], y[att::Q + 3]]
}

/// Named view of a truth state.
#[derive(Debug, Clone, Copy)]
pub struct TruthState(pub StateVec);

impl TruthState {
    /// Position in `g` (m).
    pub fn r(&self) -> Vector3<f64> {
        self.0.fixed_rows::<POSITION_LEN>(idx::R).into()
    }
    /// Velocity in `g` (m/s).
    pub fn v(&self) -> Vector3<f64> {
        self.0.fixed_rows::<VELOCITY_LEN>(idx::V).into()
    }
    /// Attitude quaternion of `C_pg`.
    pub fn q(&self) -> [f64; 4] {
        [
            self.0[idx::Q],
            self.0[idx::Q + 1],
            self.0[idx::Q + 2],
            self.0[idx::Q + 3],
        ]
    }
    /// `C_pg`.
    pub fn c_pg(&self) -> Matrix3<f64> {
        dcm_from_quat(&self.q())
    }
    /// `ω_p^{pg}` (rad/s).
    pub fn omega(&self) -> Vector3<f64> {
        self.0.fixed_rows::<RATE_LEN>(idx::OMEGA).into()
    }
    /// Wheel speeds γ̇ (rad/s).
    pub fn wheels(&self) -> Vector3<f64> {
        self.0.fixed_rows::<WHEELS_LEN>(idx::WHEEL).into()
    }
    /// Observer state x̂_d.
    pub fn xd(&self) -> SVector<f64, OBSERVER_LEN> {
        self.0.fixed_rows::<OBSERVER_LEN>(idx::XD).into()
    }
    /// Quaternion norm.
    pub fn quat_norm(&self) -> f64 {
        self.0.fixed_rows::<4>(idx::Q).norm()
    }
}

/// The state's components as an array.
#[inline(always)]
pub(super) fn as_array(x: &StateVec) -> &[f64; TRUTH_DIM] {
    &x.data.0[0]
}

/// The state's components as a mutable array.
#[inline(always)]
pub(super) fn as_array_mut(x: &mut StateVec) -> &mut [f64; TRUTH_DIM] {
    &mut x.data.0[0]
}

/// Specific orbital energy `v²/2 − μ/r` (J/kg).
pub fn orbital_energy(x: &TruthState) -> f64 {
    0.5 * x.v().norm_squared() - MU_EARTH / x.r().norm()
}

/// Specific orbital angular momentum `r × v` (m²/s).
pub fn orbital_angular_momentum(x: &TruthState) -> Vector3<f64> {
    x.r().cross(&x.v())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_tile_the_state() {
        for (layout, dim) in [(StateLayout::TRUTH, 22), (StateLayout::LINEAR, 21)] {
            let mut next = 0;
            for (_, offset, len) in layout.blocks(["r", "v", "att", "omega", "wheels", "xd"]) {
                assert_eq!(offset, next, "{layout:?}");
                next += len;
            }
            assert_eq!(next, layout.dim);
            assert_eq!(layout.dim, dim);
        }
        assert_eq!(StateLayout::TRUTH.attitude_len, 4);
        assert_eq!(ATT_DIM, TRUTH_DIM - idx::Q);
    }
}

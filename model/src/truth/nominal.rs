//! The nominal circular orbit and the desired (nadir-pointing) attitude.

use crate::constants::{geo_radius, OMEGA_EARTH};
use crate::rotation::c3;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// The nominal circular equatorial orbit at r̄ with n = ω_E, and its Hill and desired frames.
#[derive(Debug, Clone, Copy)]
pub struct NominalOrbit {
    /// r̄ (m).
    pub radius: f64,
    /// n (rad/s).
    pub rate: f64,
    /// Right ascension of the station at t = 0 (rad): GMST(epoch) + station longitude.
    pub theta0: f64,
}

impl NominalOrbit {
    /// The geostationary orbit over the given right ascension at t = 0.
    pub fn geostationary(theta0: f64) -> Self {
        Self {
            radius: geo_radius(),
            rate: OMEGA_EARTH,
            theta0,
        }
    }
    /// Angle of the nominal position at `t`.
    #[inline]
    pub fn angle(&self, t: f64) -> f64 {
        self.theta0 + self.rate * t
    }
    /// `C_hg(t) = C3(θ(t))`: h1 radial, h2 along-track, h3 orbit normal.
    #[inline]
    pub fn c_hg(&self, t: f64) -> Matrix3<f64> {
        c3(self.angle(t))
    }
    /// `C_dh = C3(π)`: nadir pointing, p1 = −h1, p3 = h3.
    pub fn c_dh() -> Matrix3<f64> {
        c3(PI)
    }
    /// `C_dg(t) = C_dh C_hg(t)`.
    #[inline]
    pub fn c_dg(&self, t: f64) -> Matrix3<f64> {
        c3(self.angle(t) + PI)
    }
    /// `ω_d^{dg}` resolved in `F_d` (= ω̄_p of §III-B).
    pub fn omega_d(&self) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.rate)
    }
    /// Nominal position and velocity at `t` (inertial).
    pub fn position_velocity(&self, t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (s, c) = self.angle(t).sin_cos();
        (
            Vector3::new(c, s, 0.0) * self.radius,
            Vector3::new(-s, c, 0.0) * self.radius * self.rate,
        )
    }
}

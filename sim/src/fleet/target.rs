//! A satellite's station target relative to the slot: a relative eccentricity vector, a
//! relative inclination vector and a longitude offset (docs/fleet.md §1).
//!
//! With the slot's nominal orbit as reference, `u(t) = θ(t)` its right ascension and `a = r̄`,
//! a satellite whose eccentricity vector is `δe = (δe_x, δe_y)` (towards its perigee),
//! whose inclination vector is `δi = (δi_x, δi_y)` (towards its ascending node) and whose mean
//! longitude is offset by `δλ` moves, to first order, on
//!
//! ```text
//! δr_h = a [ −(δe_x cos u + δe_y sin u),  δλ + 2 (δe_x sin u − δe_y cos u),  δi_x sin u − δi_y cos u ]
//! δṙ_h = a n [ δe_x sin u − δe_y cos u,  2 (δe_x cos u + δe_y sin u),  δi_x cos u + δi_y sin u ]
//! ```
//!
//! in the Hill frame (h1 radial, h2 along-track, h3 orbit normal). This is a free solution of
//! the Clohessy–Wiltshire block of the linear model (eq. 7): with `x_ref(t)` on it, the
//! tracking error `x − x_ref` obeys the same `x_{k+1} = A_d x_k + B_d u_k + f_k` as `x`, so every
//! controller tracks the target unchanged by planning from `x − x_ref(t)`
//! ([`crate::ClosedLoop`]).

use geokeep_model::linear::{idx, StateVector};
use geokeep_model::truth::NominalOrbit;

/// The relative orbit a satellite keeps in its slot (module docs), in SI.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RelativeTarget {
    /// Relative eccentricity vector `(δe_x, δe_y)`.
    pub delta_e: [f64; 2],
    /// Relative inclination vector `(δi_x, δi_y)` (rad).
    pub delta_i: [f64; 2],
    /// Mean longitude offset `δλ` (rad, east positive).
    pub delta_lon: f64,
}

impl RelativeTarget {
    /// Whether the target is the slot's centre itself.
    pub fn is_centre(&self) -> bool {
        self.delta_e == [0.0; 2] && self.delta_i == [0.0; 2] && self.delta_lon == 0.0
    }

    /// The largest along-track excursion `a (2 |δe| + |δλ|)` (m) of the target from the centre.
    pub fn along_track_amplitude_m(&self, a: f64) -> f64 {
        a * (2.0 * norm(self.delta_e) + self.delta_lon.abs())
    }

    /// The largest cross-track excursion `a |δi|` (m).
    pub fn cross_track_amplitude_m(&self, a: f64) -> f64 {
        a * norm(self.delta_i)
    }

    /// The largest radial excursion `a |δe|` (m).
    pub fn radial_amplitude_m(&self, a: f64) -> f64 {
        a * norm(self.delta_e)
    }

    /// The target's linear state at `t` on `nominal` (module docs): the orbit block, the
    /// attitude, wheels and observer at zero.
    pub fn state(&self, nominal: &NominalOrbit, t: f64) -> StateVector {
        let (a, n) = (nominal.radius, nominal.rate);
        let (s, c) = nominal.angle(t).sin_cos();
        let [ex, ey] = self.delta_e;
        let [ix, iy] = self.delta_i;
        let mut x = StateVector::zeros();
        x[idx::DR] = -a * (ex * c + ey * s);
        x[idx::DR + 1] = a * (self.delta_lon + 2.0 * (ex * s - ey * c));
        x[idx::DR + 2] = a * (ix * s - iy * c);
        x[idx::DV] = a * n * (ex * s - ey * c);
        x[idx::DV + 1] = 2.0 * a * n * (ex * c + ey * s);
        x[idx::DV + 2] = a * n * (ix * c + iy * s);
        x
    }
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

#[cfg(test)]
mod tests {
    use super::*;
    use geokeep_model::linear::MatA;

    fn nominal() -> NominalOrbit {
        NominalOrbit::geostationary(0.3)
    }

    /// The CW block of eq. 7: `ẍ = 3n²x + 2nẏ`, `ÿ = −2nẋ`, `z̈ = −n²z`.
    fn cw(n: f64) -> MatA {
        let mut a = MatA::zeros();
        for j in 0..3 {
            a[(idx::DR + j, idx::DV + j)] = 1.0;
        }
        a[(idx::DV, idx::DR)] = 3.0 * n * n;
        a[(idx::DV, idx::DV + 1)] = 2.0 * n;
        a[(idx::DV + 1, idx::DV)] = -2.0 * n;
        a[(idx::DV + 2, idx::DR + 2)] = -n * n;
        a
    }

    #[test]
    fn the_target_is_a_free_solution_of_the_clohessy_wiltshire_block() {
        let nom = nominal();
        let target = RelativeTarget {
            delta_e: [1.2e-4, -0.7e-4],
            delta_i: [0.8e-4, 1.1e-4],
            delta_lon: 2e-4,
        };
        let a = cw(nom.rate);
        for t in [0.0, 1234.5, 40_000.0, 3.0e6] {
            // The derivative of the state by central differences against A x.
            let h = 1.0;
            let dx = (target.state(&nom, t + h) - target.state(&nom, t - h)) / (2.0 * h);
            let ax = a * target.state(&nom, t);
            let scale = ax.norm();
            assert!((dx - ax).norm() < 1e-6 * scale, "t = {t}: {}", (dx - ax).norm());
        }
    }

    #[test]
    fn amplitudes_bound_the_motion() {
        let nom = nominal();
        let target = RelativeTarget {
            delta_e: [3e-4, 4e-4],
            delta_i: [0.0, 1e-3],
            delta_lon: -1e-4,
        };
        let a = nom.radius;
        let mut peak = [0.0_f64; 3];
        for k in 0..2000 {
            let x = target.state(&nom, k as f64 * 43.2);
            for j in 0..3 {
                peak[j] = peak[j].max(x[idx::DR + j].abs());
            }
        }
        assert!((peak[0] - target.radial_amplitude_m(a)).abs() < 1e-3 * peak[0]);
        assert!((peak[1] - a * (2.0 * 5e-4 + 1e-4)).abs() < 1e-3 * peak[1]);
        assert!(peak[1] <= target.along_track_amplitude_m(a) * (1.0 + 1e-12));
        assert!((peak[2] - target.cross_track_amplitude_m(a)).abs() < 1e-3 * peak[2]);
        assert!(!target.is_centre());
    }
}

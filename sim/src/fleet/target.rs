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
//! in the Hill frame (h1 radial, h2 along-track, h3 orbit normal): a free solution of the
//! Clohessy–Wiltshire block of the linear model (eq. 7). The target itself
//! ([`RelativeTarget::state`]) is the exact Keplerian orbit with these elements and the slot's
//! mean motion (equinoctial elements, so that zero e and i are not singular), measured in the
//! linear model's Cartesian Hill coordinates: at |δe| = 4·10⁻⁴ and |δi| = 0.05° its
//! second-order terms (the inclined orbit's figure of eight, `a δi²/4`, and the eccentric
//! orbit's second harmonic, `a δe²`) are some 8 m at twice the orbit rate, which a controller
//! tracking the first-order ellipse would spend fuel fighting.
//!
//! Every controller tracks the target unchanged: it plans from the tracking error
//! `x − x_ref(t)`, which obeys `e_{k+1} = A_d e_k + B_d u_k + f_k − ρ_k` with the target's own
//! residual `ρ_k = x_ref(t_{k+1}) − A_d x_ref(t_k)` (zero to first order) carried in its
//! forcing ([`RelativeTarget::residual`], [`crate::ClosedLoop`]).

use geokeep_model::linear::{idx, MatA, StateVector};
use geokeep_model::truth::NominalOrbit;
use nalgebra::{Matrix3, Vector3};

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

    /// The target's linear state at `t` on `nominal` (module docs): the exact Keplerian orbit
    /// of the target's elements in the Hill frame, attitude, wheels and observer at zero.
    pub fn state(&self, nominal: &NominalOrbit, t: f64) -> StateVector {
        let (a, n) = (nominal.radius, nominal.rate);
        let theta = nominal.angle(t);
        let (r, v) = self.kepler(a, n, theta + self.delta_lon);
        // The nominal in the same equatorial frame, and the Hill frame C3(θ) of eq. 7.
        let (s, c) = theta.sin_cos();
        let r_bar = Vector3::new(c, s, 0.0) * a;
        let v_bar = Vector3::new(-s, c, 0.0) * (a * n);
        let c_hg = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
        let dr = c_hg * (r - r_bar);
        let dv = c_hg * (v - v_bar) - Vector3::new(0.0, 0.0, n).cross(&dr);
        let mut x = StateVector::zeros();
        x.fixed_rows_mut::<3>(idx::DR).copy_from(&dr);
        x.fixed_rows_mut::<3>(idx::DV).copy_from(&dv);
        x
    }

    /// What the linear model does not explain of the target's motion over the period
    /// `[t, t + dt]`: `ρ = x_ref(t + dt) − A_d x_ref(t)` (module docs).
    pub fn residual(&self, nominal: &NominalOrbit, a_d: &MatA, t: f64, dt: f64) -> StateVector {
        self.state(nominal, t + dt) - a_d * self.state(nominal, t)
    }

    /// Position and velocity in the slot's equatorial frame of the Keplerian orbit with
    /// semi-major axis `a`, mean motion `n`, the target's e and i vectors, at mean longitude
    /// `lambda`, from equinoctial elements (Broucke and Cefola, 1972):
    /// `k + i h = δe_x + i δe_y`, `q + i p = tan(i/2) (cos Ω + i sin Ω)`.
    fn kepler(&self, a: f64, n: f64, lambda: f64) -> (Vector3<f64>, Vector3<f64>) {
        let [k, h] = self.delta_e;
        let i = norm(self.delta_i);
        let (p, q) = if i > 0.0 {
            let t = (0.5 * i).tan() / i;
            (t * self.delta_i[1], t * self.delta_i[0])
        } else {
            (0.0, 0.0)
        };
        // Kepler's equation in eccentric longitude F: λ = F + h cos F − k sin F.
        let mut f = lambda;
        for _ in 0..50 {
            let (sf, cf) = f.sin_cos();
            let g = f + h * cf - k * sf - lambda;
            let dg = 1.0 - h * sf - k * cf;
            let step = g / dg;
            f -= step;
            if step.abs() < 1e-15 {
                break;
            }
        }
        let (sf, cf) = f.sin_cos();
        let beta = 1.0 / (1.0 + (1.0 - h * h - k * k).sqrt());
        let x1 = a * ((1.0 - h * h * beta) * cf + h * k * beta * sf - k);
        let y1 = a * ((1.0 - k * k * beta) * sf + h * k * beta * cf - h);
        let r = a * (1.0 - k * cf - h * sf);
        let vx1 = a * a * n / r * (h * k * beta * cf - (1.0 - h * h * beta) * sf);
        let vy1 = a * a * n / r * ((1.0 - k * k * beta) * cf - h * k * beta * sf);
        let d = 1.0 + p * p + q * q;
        let fh = Vector3::new(1.0 - p * p + q * q, 2.0 * p * q, -2.0 * p) / d;
        let gh = Vector3::new(2.0 * p * q, 1.0 + p * p - q * q, 2.0 * q) / d;
        (fh * x1 + gh * y1, fh * vx1 + gh * vy1)
    }

    /// The first-order ellipse of the module docs (a free solution of the CW block).
    #[cfg(test)]
    fn first_order(&self, nominal: &NominalOrbit, t: f64) -> StateVector {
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
    use geokeep_model::constants::MU_EARTH;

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

    fn layout() -> RelativeTarget {
        // The default layout's size in a ±0.1° box (docs/fleet.md §2), at a 30° phase.
        let (e, i) = (0.1_f64.to_radians().tan() / 4.0, 0.05_f64.to_radians());
        let (s, c) = 30_f64.to_radians().sin_cos();
        RelativeTarget {
            delta_e: [e * c, e * s],
            delta_i: [i * c, i * s],
            delta_lon: 0.02_f64.to_radians(),
        }
    }

    #[test]
    fn the_first_order_ellipse_is_a_free_solution_of_the_clohessy_wiltshire_block() {
        let nom = nominal();
        let target = layout();
        let a = cw(nom.rate);
        for t in [0.0, 1234.5, 40_000.0, 3.0e6] {
            let h = 1.0;
            let dx =
                (target.first_order(&nom, t + h) - target.first_order(&nom, t - h)) / (2.0 * h);
            let ax = a * target.first_order(&nom, t);
            assert!(
                (dx - ax).norm() < 1e-6 * ax.norm(),
                "t = {t}: {}",
                (dx - ax).norm()
            );
        }
    }

    #[test]
    fn the_target_is_a_kepler_orbit_of_its_elements_within_second_order_of_the_ellipse() {
        let nom = nominal();
        let target = layout();
        let (a, n) = (nom.radius, nom.rate);
        let (e, i) = (norm(target.delta_e), norm(target.delta_i));
        let mut worst = 0.0_f64;
        for k in 0..400 {
            let t = k as f64 * 216.0;
            let (r, v) = target.kepler(a, n, nom.angle(t) + target.delta_lon);
            // Two-body energy of semi-major axis a, and the orbit's inclination |δi|.
            let energy = 0.5 * v.norm_squared() - MU_EARTH / r.norm();
            assert!(
                (energy / (-MU_EARTH / (2.0 * a)) - 1.0).abs() < 1e-9,
                "{energy}"
            );
            let hvec = r.cross(&v);
            assert!((hvec.z / hvec.norm() - i.cos()).abs() < 1e-12);
            let dx = target.state(&nom, t) - target.first_order(&nom, t);
            worst = worst.max(dx.fixed_rows::<3>(idx::DR).norm());
        }
        // Second order: a e², a i²/4 and the cross terms, some tens of metres.
        let second = a * (e * e + i * i / 4.0 + 2.0 * e * i);
        assert!(
            worst > 1.0 && worst < 2.0 * second,
            "{worst} against {second}"
        );
        // The centre is the nominal itself.
        assert_eq!(RelativeTarget::default().state(&nom, 5e5).norm(), 0.0);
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
        assert!((peak[0] - target.radial_amplitude_m(a)).abs() < 2e-3 * peak[0]);
        assert!((peak[1] - a * (2.0 * 5e-4 + 1e-4)).abs() < 2e-3 * peak[1]);
        assert!((peak[2] - target.cross_track_amplitude_m(a)).abs() < 2e-3 * peak[2]);
        assert!(!target.is_centre());
    }
}

//! Composable perturbation models for the truth (paper eq. 1a–1b; docs/architecture.md §4).
//!
//! All accelerations are in the scenario inertial frame `g` (mean equator and equinox of the
//! epoch, held fixed). By default J2 and J2,2 act about its z axis and the Earth's body-fixed
//! frame turns about z at ω_E from the Greenwich mean sidereal angle of the epoch. With
//! [`PerturbationConfig::earth_of_date`] they act about the true pole of date and the
//! Earth-fixed frame is the true-of-date one, `C3(θ_G0 + ω_E t) E(t)`
//! ([`crate::earth_of_date`]).

use crate::constants::{AU, C22, J2, MU_EARTH, MU_MOON, MU_SUN, OMEGA_EARTH, R_EARTH, R_SUN, S22};
use crate::earth_of_date::EarthOfDate;
use crate::error::ConfigError;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which perturbations the truth includes. `Default` is the paper (§III-D): J2, Sun, Moon and
/// SRP with its torque; no triaxiality, no gravity gradient.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PerturbationConfig {
    /// Earth oblateness J2.
    pub j2: bool,
    /// Earth triaxiality C22/S22 with Earth rotation (east-west realism).
    pub j22: bool,
    /// Solar third-body attraction.
    pub sun: bool,
    /// Lunar third-body attraction.
    pub moon: bool,
    /// Solar radiation pressure force.
    pub srp: bool,
    /// Solar radiation pressure torque about the centre of mass.
    pub srp_torque: bool,
    /// Conical Earth shadow on SRP (otherwise always sunlit).
    pub shadow: bool,
    /// Gravity-gradient torque.
    pub gravity_gradient: bool,
    /// The Earth of date: J2 and J2,2 about the true pole and in the true-of-date Earth-fixed
    /// frame (IAU-1976 precession, IAU-1980 nutation, GAST with the IAU-1994 equation of the
    /// equinoxes) instead of the fixed mean equator of the epoch; the nominal station, its Hill
    /// frame and the window metrics follow (see [`crate::earth_of_date`]). Off in the paper.
    pub earth_of_date: bool,
}

impl Default for PerturbationConfig {
    fn default() -> Self {
        Self {
            j2: true,
            j22: false,
            sun: true,
            moon: true,
            srp: true,
            srp_torque: true,
            shadow: true,
            gravity_gradient: false,
            earth_of_date: false,
        }
    }
}

impl PerturbationConfig {
    /// Every perturbation switched off (two-body, torque-free).
    pub fn none() -> Self {
        Self {
            j2: false,
            j22: false,
            sun: false,
            moon: false,
            srp: false,
            srp_torque: false,
            shadow: false,
            gravity_gradient: false,
            earth_of_date: false,
        }
    }

    /// Checks option combinations.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        if self.srp_torque && !self.srp {
            return Err(ConfigError::invalid(
                format!("{prefix}.srp_torque"),
                true,
                format!("needs {prefix}.srp = true"),
            ));
        }
        Ok(())
    }
}

/// Two-body point-mass acceleration.
#[inline]
pub fn two_body(r: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    -MU_EARTH / (r2 * r2.sqrt()) * r
}

/// J2 acceleration in a frame whose z axis is the Earth's rotation axis.
#[inline]
pub fn j2_accel(r: &Vector3<f64>) -> Vector3<f64> {
    let r2 = r.norm_squared();
    let r1 = r2.sqrt();
    let k = -1.5 * J2 * MU_EARTH * R_EARTH * R_EARTH / (r2 * r2 * r1);
    let zz = 5.0 * r.z * r.z / r2;
    Vector3::new(
        k * r.x * (1.0 - zz),
        k * r.y * (1.0 - zz),
        k * r.z * (3.0 - zz),
    )
}

/// Degree-2 order-2 (C22, S22) acceleration. `theta_g` is the Greenwich angle: the Earth-fixed
/// frame is `C3(θ_g)` from the inertial frame. Potential `U22 = 3 μ R² / r⁵ (C22 (x²−y²) + 2 S22 x y)`
/// in Earth-fixed coordinates.
#[inline]
pub fn j22_accel(r: &Vector3<f64>, theta_g: f64) -> Vector3<f64> {
    let (s, c) = theta_g.sin_cos();
    j22_accel_sc(r, s, c)
}

/// [`j22_accel`] with `sin θ_g`, `cos θ_g` given.
#[inline]
pub fn j22_accel_sc(r: &Vector3<f64>, s: f64, c: f64) -> Vector3<f64> {
    // Earth-fixed position.
    let x = c * r.x + s * r.y;
    let y = -s * r.x + c * r.y;
    let z = r.z;
    let r2 = x * x + y * y + z * z;
    let r5 = r2 * r2 * r2.sqrt();
    let k = 3.0 * MU_EARTH * R_EARTH * R_EARTH;
    let u = C22 * (x * x - y * y) + 2.0 * S22 * x * y;
    let ax = k * ((2.0 * C22 * x + 2.0 * S22 * y) / r5 - 5.0 * x * u / (r5 * r2));
    let ay = k * ((-2.0 * C22 * y + 2.0 * S22 * x) / r5 - 5.0 * y * u / (r5 * r2));
    let az = k * (-5.0 * z * u / (r5 * r2));
    // Back to inertial: C3(θ)ᵀ.
    Vector3::new(c * ax - s * ay, s * ax + c * ay, az)
}

/// Third-body acceleration of a body with parameter `mu` at geocentric position `s`.
#[inline]
pub fn third_body(r: &Vector3<f64>, s: &Vector3<f64>, mu: f64) -> Vector3<f64> {
    let d = s - r;
    let d2 = d.norm_squared();
    let s2 = s.norm_squared();
    mu * (d / (d2 * d2.sqrt()) - s / (s2 * s2.sqrt()))
}

/// Fraction of the solar disc visible from `r` (1 sunlit, 0 umbra): conical shadow with the
/// Earth as a sphere of radius R_E (Montenbruck & Gill §3.4.2).
pub fn sunlit_fraction(r: &Vector3<f64>, sun: &Vector3<f64>) -> f64 {
    // Cheap exits before the trigonometry: on the sunward side, or far enough from the shadow
    // axis that even the penumbra (half-angle < 0.3°, so < 0.006 r beyond R_E) cannot reach.
    let s_hat = sun.normalize();
    let along = r.dot(&s_hat);
    if along >= 0.0 {
        return 1.0;
    }
    let perp2 = r.norm_squared() - along * along;
    let reach = R_EARTH + 0.006 * r.norm();
    if perp2 > reach * reach {
        return 1.0;
    }
    conical_fraction(r, sun)
}

/// The conical shadow function without shortcuts.
fn conical_fraction(r: &Vector3<f64>, sun: &Vector3<f64>) -> f64 {
    let d = sun - r;
    let dn = d.norm();
    let rn = r.norm();
    let a = (R_SUN / dn).asin();
    let b = (R_EARTH / rn).asin();
    let c = (-(r.dot(&d)) / (rn * dn)).clamp(-1.0, 1.0).acos();
    if c >= a + b {
        1.0
    } else if c < b - a {
        0.0
    } else if c < a - b {
        1.0 - (b * b) / (a * a)
    } else {
        let x = (c * c + a * a - b * b) / (2.0 * c);
        let y = (a * a - x * x).max(0.0).sqrt();
        let area = a * a * (x / a).clamp(-1.0, 1.0).acos()
            + b * b * ((c - x) / b).clamp(-1.0, 1.0).acos()
            - c * y;
        1.0 - area / (std::f64::consts::PI * a * a)
    }
}

/// Parameters of the SRP model: force `C_srp S (1 + c_refl) (1 AU / d)²` directed away from the
/// Sun (docs/architecture.md §3).
#[derive(Debug, Clone, Copy)]
pub struct SrpModel {
    /// `C_srp · S_facing · (1 + c_refl)` at 1 AU (N).
    pub force_at_1au: f64,
    /// Apply the conical shadow.
    pub shadow: bool,
}

impl SrpModel {
    /// SRP force on the spacecraft in the inertial frame (N).
    #[inline]
    pub fn force(&self, r: &Vector3<f64>, sun: &Vector3<f64>) -> Vector3<f64> {
        let d = r - sun; // Sun → spacecraft
        let dn2 = d.norm_squared();
        let dn = dn2.sqrt();
        let nu = if self.shadow {
            sunlit_fraction(r, sun)
        } else {
            1.0
        };
        if nu == 0.0 {
            return Vector3::zeros();
        }
        (nu * self.force_at_1au * AU * AU / (dn2 * dn)) * d
    }
}

/// The orbital perturbation accelerations (everything but two-body and thrust), in `g`.
#[derive(Debug, Clone)]
pub struct OrbitPerturbations {
    /// Switches.
    pub config: PerturbationConfig,
    /// SRP model.
    pub srp: SrpModel,
    /// Spacecraft mass (kg).
    pub mass: f64,
    /// Greenwich mean sidereal angle at t = 0 (rad).
    pub gmst0: f64,
    /// The Earth of date (`Some` with [`PerturbationConfig::earth_of_date`]): J2 and J2,2 in
    /// the frame `E(t) g`.
    pub of_date: Option<Arc<EarthOfDate>>,
}

/// What one evaluation of the perturbations yields.
#[derive(Debug, Clone, Copy)]
pub struct PerturbationOutput {
    /// Perturbation acceleration in `g` (m/s²).
    pub accel: Vector3<f64>,
    /// SRP force in `g` (N); zero when SRP is off or in umbra.
    pub srp_force: Vector3<f64>,
}

impl OrbitPerturbations {
    /// Greenwich angle at `t` seconds after the epoch.
    #[inline]
    pub fn greenwich_angle(&self, t: f64) -> f64 {
        self.gmst0 + OMEGA_EARTH * t
    }

    /// `E(t)` of the Earth of date, or `None` for the fixed mean equator of the epoch.
    #[inline]
    pub fn of_date_at(&self, t: f64) -> Option<Matrix3<f64>> {
        self.of_date.as_ref().map(|e| e.at(t))
    }

    /// Perturbation acceleration and SRP force at time `t`, position `r`, with the Sun and Moon
    /// at `sun`, `moon` (geocentric, inertial).
    #[inline]
    pub fn eval(
        &self,
        t: f64,
        r: &Vector3<f64>,
        sun: &Vector3<f64>,
        moon: &Vector3<f64>,
    ) -> PerturbationOutput {
        let greenwich = if self.config.j22 {
            self.greenwich_angle(t).sin_cos()
        } else {
            (0.0, 1.0)
        };
        self.eval_with(greenwich, self.of_date_at(t).as_ref(), r, sun, moon)
    }

    /// As [`OrbitPerturbations::eval`], with `(sin θ_g, cos θ_g)` of the Greenwich angle and
    /// `E(t)` of the Earth of date given (the integrator computes them once per stage time).
    #[inline]
    pub fn eval_with(
        &self,
        greenwich_sin_cos: (f64, f64),
        of_date: Option<&Matrix3<f64>>,
        r: &Vector3<f64>,
        sun: &Vector3<f64>,
        moon: &Vector3<f64>,
    ) -> PerturbationOutput {
        let c = &self.config;
        let mut a = Vector3::zeros();
        if let Some(e) = of_date {
            // The zonal and tesseral terms in the frame of the true equator of date.
            let re = e * r;
            let mut ae = Vector3::zeros();
            if c.j2 {
                ae += j2_accel(&re);
            }
            if c.j22 {
                ae += j22_accel_sc(&re, greenwich_sin_cos.0, greenwich_sin_cos.1);
            }
            a += e.tr_mul(&ae);
        } else {
            if c.j2 {
                a += j2_accel(r);
            }
            if c.j22 {
                a += j22_accel_sc(r, greenwich_sin_cos.0, greenwich_sin_cos.1);
            }
        }
        if c.sun {
            a += third_body(r, sun, MU_SUN);
        }
        if c.moon {
            a += third_body(r, moon, MU_MOON);
        }
        let srp_force = if c.srp {
            self.srp.force(r, sun)
        } else {
            Vector3::zeros()
        };
        a += srp_force / self.mass;
        PerturbationOutput {
            accel: a,
            srp_force,
        }
    }
}

/// The time-only part of [`OrbitPerturbations::eval_with`] at one time: the Sun and Moon
/// positions with the indirect (Earth-centre) third-body terms, computed once per distinct
/// integrator stage time.
#[derive(Debug, Clone, Copy)]
pub struct PerturbationTimeTerms {
    /// Geocentric Sun (m).
    pub sun: Vector3<f64>,
    /// Geocentric Moon (m).
    pub moon: Vector3<f64>,
    /// `μ_S s / |s|³`, the Sun's attraction on the Earth (m/s²).
    pub sun_indirect: Vector3<f64>,
    /// `μ_M m / |m|³` (m/s²).
    pub moon_indirect: Vector3<f64>,
    /// `(sin θ_g, cos θ_g)` (only used with J2,2).
    pub greenwich: (f64, f64),
    /// `E(t)` of the Earth of date (`None`: the fixed mean equator of the epoch).
    pub of_date: Option<Matrix3<f64>>,
}

/// The vector from a position to a body and the inverse cube of its length, shared by the
/// solar third-body term and the SRP force.
#[derive(Debug, Clone, Copy)]
pub struct BodyOffset {
    /// Spacecraft → body (m).
    pub d: Vector3<f64>,
    /// `1 / |d|³` (1/m³).
    pub inv_d3: f64,
}

impl BodyOffset {
    /// From position `r` to the body at `s`.
    #[inline(always)]
    pub fn new(r: &Vector3<f64>, s: &Vector3<f64>) -> Self {
        let d = Vector3::new(s.x - r.x, s.y - r.y, s.z - r.z);
        let d2 = d.x * d.x + d.y * d.y + d.z * d.z;
        Self {
            d,
            inv_d3: 1.0 / (d2 * d2.sqrt()),
        }
    }
}

impl OrbitPerturbations {
    /// The time-only terms with the Sun and Moon at `sun`, `moon`, the Greenwich angle's
    /// `(sin, cos)` and `E(t)` of the Earth of date ([`OrbitPerturbations::of_date_at`]).
    #[inline]
    pub fn time_terms(
        &self,
        greenwich_sin_cos: (f64, f64),
        of_date: Option<Matrix3<f64>>,
        sun: &Vector3<f64>,
        moon: &Vector3<f64>,
    ) -> PerturbationTimeTerms {
        let indirect = |b: &Vector3<f64>, mu: f64| {
            let b2 = b.norm_squared();
            b * (mu / (b2 * b2.sqrt()))
        };
        PerturbationTimeTerms {
            sun: *sun,
            moon: *moon,
            sun_indirect: indirect(sun, MU_SUN),
            moon_indirect: indirect(moon, MU_MOON),
            greenwich: greenwich_sin_cos,
            of_date,
        }
    }

    /// The SRP force in `g` (N) at `r` with the Sun at `sun` and `sg = BodyOffset::new(r, sun)`:
    /// the same as [`SrpModel::force`] (the shadow function is only entered on the night side).
    #[inline(always)]
    pub fn srp_force_at(
        &self,
        r: &Vector3<f64>,
        sun: &Vector3<f64>,
        sg: &BodyOffset,
    ) -> Vector3<f64> {
        let nu = if self.srp.shadow && r.x * sun.x + r.y * sun.y + r.z * sun.z < 0.0 {
            sunlit_fraction(r, sun)
        } else {
            1.0
        };
        // Directed Sun → spacecraft, i.e. along −d.
        sg.d * (-nu * self.srp.force_at_1au * AU * AU * sg.inv_d3)
    }

    /// Two-body plus every configured perturbation (the orbital acceleration without thrust,
    /// m/s²) and the SRP force (N), both in `g`: [`two_body`] + [`OrbitPerturbations::eval_with`]
    /// with the shared powers of `|r|` and `|s − r|` computed once.
    #[inline(always)]
    pub fn gravity_and_srp(
        &self,
        tt: &PerturbationTimeTerms,
        r: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let c = &self.config;
        let r2 = r.x * r.x + r.y * r.y + r.z * r.z;
        let inv_r = 1.0 / r2.sqrt();
        let inv_r2 = inv_r * inv_r;
        let inv_r3 = inv_r2 * inv_r;
        let mut a = r * (-MU_EARTH * inv_r3);
        if let Some(e) = &tt.of_date {
            // The zonal and tesseral terms in the frame of the true equator of date (`|E r| =
            // |r|`, so the powers of |r| carry over).
            if c.j2 || c.j22 {
                let re = e * r;
                let mut ae = Vector3::zeros();
                if c.j2 {
                    let k = -1.5 * J2 * MU_EARTH * R_EARTH * R_EARTH * inv_r3 * inv_r2;
                    let zz = 5.0 * re.z * re.z * inv_r2;
                    let kxy = k * (1.0 - zz);
                    ae.x = kxy * re.x;
                    ae.y = kxy * re.y;
                    ae.z = k * (3.0 - zz) * re.z;
                }
                if c.j22 {
                    ae += j22_accel_sc(&re, tt.greenwich.0, tt.greenwich.1);
                }
                a += e.tr_mul(&ae);
            }
        } else {
            if c.j2 {
                let k = -1.5 * J2 * MU_EARTH * R_EARTH * R_EARTH * inv_r3 * inv_r2;
                let zz = 5.0 * r.z * r.z * inv_r2;
                let kxy = k * (1.0 - zz);
                a.x += kxy * r.x;
                a.y += kxy * r.y;
                a.z += k * (3.0 - zz) * r.z;
            }
            if c.j22 {
                a += j22_accel_sc(r, tt.greenwich.0, tt.greenwich.1);
            }
        }
        let mut srp_force = Vector3::zeros();
        if c.sun || c.srp {
            let sg = BodyOffset::new(r, &tt.sun);
            if c.sun {
                a += sg.d * (MU_SUN * sg.inv_d3) - tt.sun_indirect;
            }
            if c.srp {
                srp_force = self.srp_force_at(r, &tt.sun, &sg);
                a += srp_force * (1.0 / self.mass);
            }
        }
        if c.moon {
            let dm = BodyOffset::new(r, &tt.moon);
            a += dm.d * (MU_MOON * dm.inv_d3) - tt.moon_indirect;
        }
        (a, srp_force)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grad_fd(f: impl Fn(&Vector3<f64>) -> f64, r: &Vector3<f64>) -> Vector3<f64> {
        let h = 1.0;
        let mut g = Vector3::zeros();
        for i in 0..3 {
            let mut p = *r;
            let mut m = *r;
            p[i] += h;
            m[i] -= h;
            g[i] = (f(&p) - f(&m)) / (2.0 * h);
        }
        g
    }

    #[test]
    fn j2_is_gradient_of_its_potential() {
        let u = |r: &Vector3<f64>| {
            let rn = r.norm();
            let s = r.z / rn;
            -MU_EARTH / rn * J2 * (R_EARTH / rn).powi(2) * 0.5 * (3.0 * s * s - 1.0)
        };
        let r = Vector3::new(3.0e7, 2.5e7, 9.0e6);
        let g = grad_fd(u, &r);
        assert!(
            (j2_accel(&r) - g).norm() < 1e-6 * g.norm(),
            "{} {}",
            j2_accel(&r),
            g
        );
    }

    #[test]
    fn j22_is_gradient_of_its_potential() {
        let th = 0.7;
        let u = |r: &Vector3<f64>| {
            let (s, c) = f64::sin_cos(th);
            let x = c * r.x + s * r.y;
            let y = -s * r.x + c * r.y;
            let rn = r.norm();
            3.0 * MU_EARTH * R_EARTH * R_EARTH / rn.powi(5)
                * (C22 * (x * x - y * y) + 2.0 * S22 * x * y)
        };
        let r = Vector3::new(3.0e7, 2.5e7, 9.0e6);
        let g = grad_fd(u, &r);
        let a = j22_accel(&r, th);
        assert!((a - g).norm() < 1e-6 * g.norm(), "{a} {g}");
    }

    #[test]
    fn shadow_limits() {
        let sun = Vector3::new(AU, 0.0, 0.0);
        assert_eq!(sunlit_fraction(&Vector3::new(4.2e7, 0.0, 0.0), &sun), 1.0);
        assert_eq!(sunlit_fraction(&Vector3::new(-4.2e7, 0.0, 0.0), &sun), 0.0);
        // Penumbra edge: partially lit somewhere between.
        let mut seen_partial = false;
        for k in 0..2000 {
            let y = R_EARTH * (0.9 + 0.0002 * k as f64);
            let nu = sunlit_fraction(&Vector3::new(-4.2e7, y, 0.0), &sun);
            assert!((0.0..=1.0).contains(&nu));
            if nu > 0.0 && nu < 1.0 {
                seen_partial = true;
            }
        }
        assert!(seen_partial);
    }

    #[test]
    fn shortcuts_agree_with_the_full_shadow_function() {
        let sun = Vector3::new(0.3 * AU, -0.9 * AU, 0.2 * AU);
        let s = sun.normalize();
        let e1 = s.cross(&Vector3::z()).normalize();
        let e2 = s.cross(&e1);
        for i in 0..400 {
            for k in 0..40 {
                let ang = i as f64 / 400.0 * std::f64::consts::TAU;
                let rr = 4.2e7 * (0.5 + 0.03 * k as f64);
                // Sweep through and around the shadow cone.
                let off = (ang.cos() * 1.3) * R_EARTH;
                let r = -s * rr * ang.sin().abs() + e1 * off + e2 * (0.2 * R_EARTH * ang.sin());
                assert_eq!(sunlit_fraction(&r, &sun), conical_fraction(&r, &sun));
            }
        }
    }

    #[test]
    fn srp_magnitude_at_1au() {
        let m = SrpModel {
            force_at_1au: 4.5e-6 * 37.5 * 1.6,
            shadow: false,
        };
        let sun = Vector3::new(AU, 0.0, 0.0);
        let f = m.force(&Vector3::zeros(), &sun);
        assert!((f.x + 2.7e-4).abs() < 1e-12 && f.y == 0.0);
    }

    #[test]
    fn fused_evaluation_equals_the_separate_terms() {
        let mut config = PerturbationConfig {
            j22: true,
            ..PerturbationConfig::default()
        };
        // A small rotation standing in for the Earth of date, E(t).
        let tilt =
            crate::rotation::c1(4e-5) * crate::rotation::c2(-2e-4) * crate::rotation::c3(3e-4);
        for pass in 0..4 {
            if pass % 2 == 1 {
                config = PerturbationConfig::default();
            } else {
                config.j22 = true;
            }
            let of_date = (pass >= 2).then_some(tilt);
            let p = OrbitPerturbations {
                config: config.clone(),
                srp: SrpModel {
                    force_at_1au: 2.7e-4,
                    shadow: true,
                },
                mass: 3000.0,
                gmst0: 0.4,
                of_date: None,
            };
            let sun = Vector3::new(0.2 * AU, -0.97 * AU, 0.1 * AU);
            let moon = Vector3::new(2.0e8, 3.0e8, -1.0e8);
            let s_hat = sun.normalize();
            for k in 0..500 {
                let ang = k as f64 * 0.0137;
                let r = Vector3::new(ang.cos(), ang.sin(), 0.01 * (3.0 * ang).sin()) * 4.2164e7
                    - s_hat * (3.0e7 * (k % 3) as f64);
                let t = 100.0 * k as f64;
                let g = p.greenwich_angle(t).sin_cos();
                let want = p.eval_with(g, of_date.as_ref(), &r, &sun, &moon);
                let tt = p.time_terms(
                    if p.config.j22 { g } else { (0.0, 1.0) },
                    of_date,
                    &sun,
                    &moon,
                );
                let (a, f) = p.gravity_and_srp(&tt, &r);
                let a_want = two_body(&r) + want.accel;
                assert!(
                    (a - a_want).norm() <= 1e-14 * a_want.norm(),
                    "{a} vs {a_want}"
                );
                assert!((f - want.srp_force).norm() <= 1e-14 * want.srp_force.norm());
            }
        }
    }

    #[test]
    fn with_the_earth_of_date_j2_is_symmetric_about_the_rotated_pole() {
        // J2 about the pole k = Eᵀ e3: on the equator of that pole the acceleration has no
        // component along k, and it is the plain J2 field rotated by E.
        let e = crate::rotation::c1(3e-4) * crate::rotation::c2(-1e-4) * crate::rotation::c3(0.2);
        let k = e.transpose() * Vector3::z();
        let p = OrbitPerturbations {
            config: PerturbationConfig {
                sun: false,
                moon: false,
                srp: false,
                srp_torque: false,
                ..PerturbationConfig::default()
            },
            srp: SrpModel {
                force_at_1au: 0.0,
                shadow: false,
            },
            mass: 3000.0,
            gmst0: 0.0,
            of_date: None,
        };
        let (sun, moon) = (Vector3::new(AU, 0.0, 0.0), Vector3::new(4e8, 0.0, 0.0));
        for j in 0..36 {
            let ang = j as f64 * 10f64.to_radians();
            let eq = e.transpose() * Vector3::new(ang.cos(), ang.sin(), 0.0) * 4.2164e7;
            let a = p.eval_with((0.0, 1.0), Some(&e), &eq, &sun, &moon).accel;
            assert!(
                a.dot(&k).abs() < 1e-14 * a.norm(),
                "{a} has {} along k",
                a.dot(&k)
            );
            let r = Vector3::new(ang.cos(), 0.3 * ang.sin(), 0.2) * 4.2e7;
            let want = e.transpose() * j2_accel(&(e * r));
            let got = p.eval_with((0.0, 1.0), Some(&e), &r, &sun, &moon).accel;
            assert!((got - want).norm() <= 1e-15 * want.norm());
        }
    }
}

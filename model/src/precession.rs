//! IAU-1976 precession (Lieske et al. 1977, A&A 58, 1–16; Lieske 1979) from the mean equator and
//! equinox of J2000 to the mean equator and equinox of date.
//!
//! With T the Julian centuries of TT since J2000.0 and the fixed epoch J2000 (Lieske's T = 0),
//!
//! ```text
//! ζ_A = 2306.2181″ t + 0.30188″ t² + 0.017998″ t³
//! z_A = 2306.2181″ t + 1.09468″ t² + 0.018203″ t³
//! θ_A = 2004.3109″ t − 0.42665″ t² − 0.041833″ t³
//! P   = C3(−z_A) C2(θ_A) C3(−ζ_A)          (passive; r_mod = P r_J2000)
//! ```
//!
//! The scenario's inertial frame (docs/architecture.md §2) is the mean equator and equinox of the
//! epoch, i.e. `P(T_epoch)` applied once to ICRF/J2000 vectors and then held fixed: see
//! [`j2000_to_mean_of_epoch`]. (ICRF and the dynamical J2000 frame differ by a frame bias of ≈
//! 0.02″, ignored here.)

use hifitime::Epoch;
use nalgebra::Matrix3;

use crate::constants::ARCSEC;
use crate::rotation::{c1, c2, c3};
use crate::time::tt_centuries_j2000;

/// The three IAU-1976 precession angles (ζ_A, z_A, θ_A) in rad, for T in Julian centuries TT
/// since J2000.0.
pub fn precession_angles(t_tt_centuries: f64) -> (f64, f64, f64) {
    let t = t_tt_centuries;
    let zeta = ((0.017_998 * t + 0.301_88) * t + 2_306.218_1) * t * ARCSEC;
    let z = ((0.018_203 * t + 1.094_68) * t + 2_306.218_1) * t * ARCSEC;
    let theta = ((-0.041_833 * t - 0.426_65) * t + 2_004.310_9) * t * ARCSEC;
    (zeta, z, theta)
}

/// IAU-1976 precession DCM from the mean equator and equinox of J2000 to that of date:
/// `r_mod = P r_J2000` with `P = C3(−z) C2(θ) C3(−ζ)`. The inverse is the transpose.
pub fn precession_j2000_to_mean_of_date(t_tt_centuries: f64) -> Matrix3<f64> {
    let (zeta, z, theta) = precession_angles(t_tt_centuries);
    c3(-z) * c2(theta) * c3(-zeta)
}

/// Mean obliquity of the ecliptic of date ε_A (rad), IAU 1976 (Lieske et al. 1977):
/// 84 381.448″ − 46.8150″ T − 0.000 59″ T² + 0.001 813″ T³, T in Julian centuries TT.
pub fn mean_obliquity(t_tt_centuries: f64) -> f64 {
    let t = t_tt_centuries;
    (((0.001_813 * t - 0.000_59) * t - 46.815_0) * t + 84_381.448) * ARCSEC
}

/// DCM from the mean ecliptic and equinox of date to the mean equator and equinox of J2000:
/// `r_J2000 = Pᵀ C1(−ε_A) r_ecl_of_date`.
pub fn ecliptic_of_date_to_j2000(t_tt_centuries: f64) -> Matrix3<f64> {
    precession_j2000_to_mean_of_date(t_tt_centuries).transpose()
        * c1(-mean_obliquity(t_tt_centuries))
}

/// The scenario's inertial frame: DCM from J2000 to the mean equator and equinox of `epoch`
/// (docs/architecture.md §2), `P(T_TT(epoch))`.
pub fn j2000_to_mean_of_epoch(epoch: &Epoch) -> Matrix3<f64> {
    precession_j2000_to_mean_of_date(tt_centuries_j2000(epoch))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn ra_dec(v: &Vector3<f64>) -> (f64, f64) {
        let v = v.normalize();
        (v.y.atan2(v.x), v.z.asin())
    }

    #[test]
    fn identity_at_j2000_and_orthonormal() {
        assert!((precession_j2000_to_mean_of_date(0.0) - Matrix3::identity()).norm() < 1e-15);
        for t in [-1.0, -0.3, 0.17, 0.5, 2.0] {
            let p = precession_j2000_to_mean_of_date(t);
            assert!((p * p.transpose() - Matrix3::identity()).norm() < 1e-14);
            assert!((p.determinant() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn j2000_equinox_after_one_century() {
        // The J2000 x axis (equinox) seen in the mean equator of 2100: RA = ζ + z + O(θ²) ≈
        // 1.281 66°, Dec ≈ θ ≈ 0.556 59°; in the ecliptic of date its longitude is the general
        // precession in longitude p_A = 5029.0966″ T + 1.11113″ T² = 5030.2077″ (≈ 1.397°).
        let p = precession_j2000_to_mean_of_date(1.0);
        let x = p * Vector3::x();
        let (ra, dec) = ra_dec(&x);
        assert!(
            (ra.to_degrees() - 1.281_660_5).abs() < 1e-6,
            "{}",
            ra.to_degrees()
        );
        assert!(
            (dec.to_degrees() - 0.556_588_1).abs() < 1e-6,
            "{}",
            dec.to_degrees()
        );
        let e = c1(mean_obliquity(1.0)) * x;
        let lon = e.y.atan2(e.x) / ARCSEC;
        assert!((lon - 5_030.207_7).abs() < 0.05, "{lon}″");
    }

    #[test]
    fn meeus_example_21b_theta_persei() {
        // Meeus, Astronomical Algorithms (2nd ed.), Example 21.b: J2000 (α, δ) =
        // (41.054 063°, 49.227 750°) precessed to JD 2462088.69 TT → (41.547 214°, 49.348 483°).
        let t = (2_462_088.69 - 2_451_545.0) / 36_525.0;
        let (a0, d0) = (41.054_063_f64.to_radians(), 49.227_750_f64.to_radians());
        let v = Vector3::new(d0.cos() * a0.cos(), d0.cos() * a0.sin(), d0.sin());
        let (ra, dec) = ra_dec(&(precession_j2000_to_mean_of_date(t) * v));
        assert!(
            (ra.to_degrees() - 41.547_214).abs() < 2e-6,
            "{}",
            ra.to_degrees()
        );
        assert!(
            (dec.to_degrees() - 49.348_483).abs() < 2e-6,
            "{}",
            dec.to_degrees()
        );
    }

    #[test]
    fn inverse_is_transpose() {
        let t = 0.17;
        let p = precession_j2000_to_mean_of_date(t);
        let v = Vector3::new(0.3, -0.7, 0.2);
        assert!((p.transpose() * (p * v) - v).norm() < 1e-15);
        assert!((p.try_inverse().unwrap() - p.transpose()).norm() < 1e-15);
    }

    #[test]
    fn obliquity_at_j2000() {
        assert!((mean_obliquity(0.0).to_degrees() - 23.439_291_11).abs() < 1e-8);
        // The ecliptic pole of date is the z axis of the ecliptic frame.
        let m = ecliptic_of_date_to_j2000(0.0);
        let pole = m * Vector3::z();
        assert!((pole.z - mean_obliquity(0.0).cos()).abs() < 1e-15);
    }
}

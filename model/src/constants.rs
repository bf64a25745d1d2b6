//! Physical constants, SI units throughout.
//!
//! Earth values follow EGM2008 / IERS 2010 conventions (unnormalised zonal and
//! tesseral coefficients); the Sun and Moon gravitational parameters are those of DE421.

/// Earth's gravitational parameter μ (m³/s²), EGM2008.
pub const MU_EARTH: f64 = 3.986_004_418e14;
/// Earth's equatorial radius R_E (m), EGM2008.
pub const R_EARTH: f64 = 6_378_136.3;
/// Unnormalised second zonal harmonic J2 (EGM2008, C̄20 = −4.841 652e-4 × √5).
pub const J2: f64 = 1.082_626_68e-3;
/// Unnormalised tesseral coefficient C22 (EGM2008).
pub const C22: f64 = 1.574_460_6e-6;
/// Unnormalised tesseral coefficient S22 (EGM2008).
pub const S22: f64 = -9.038_038e-7;
/// Earth's sidereal rotation rate ω_E (rad/s), IERS.
pub const OMEGA_EARTH: f64 = 7.292_115_146_706_979e-5;
/// Astronomical unit (m), IAU 2012.
pub const AU: f64 = 1.495_978_707e11;
/// Sun's gravitational parameter (m³/s²), DE421.
pub const MU_SUN: f64 = 1.327_124_400_18e20;
/// Moon's gravitational parameter (m³/s²), DE421.
pub const MU_MOON: f64 = 4.902_800_066e12;
/// Mean equatorial radius of the Sun (m), used by the conical shadow model.
pub const R_SUN: f64 = 6.957e8;
/// Seconds per day.
pub const DAY_S: f64 = 86_400.0;
/// Seconds per Julian year.
pub const JULIAN_YEAR_S: f64 = 365.25 * DAY_S;
/// Julian date of J2000.0 (2000-01-01T12:00:00 TT).
pub const JD_J2000: f64 = 2_451_545.0;
/// Days per Julian century.
pub const DAYS_PER_CENTURY: f64 = 36_525.0;
/// Arcseconds to radians.
pub const ARCSEC: f64 = std::f64::consts::PI / (180.0 * 3600.0);

/// Radius of the geostationary circular orbit r̄ = (μ/ω_E²)^{1/3} (m), ≈ 42 164.17 km.
pub fn geo_radius() -> f64 {
    (MU_EARTH / (OMEGA_EARTH * OMEGA_EARTH)).cbrt()
}

/// The speed of the nominal geostationary orbit, `n r̄` (m/s).
pub fn geo_speed() -> f64 {
    OMEGA_EARTH * geo_radius()
}

/// How far above r̄ a circular equatorial orbit under J2 turns at ω_E:
/// `r̄ ((1 + 3/2 J2 (R_E/r̄)²)^{1/3} − 1)` (m), ≈ 0.52 km at GEO (docs/architecture.md §9).
/// Starting there, the station has no J2 drift.
pub fn j2_equilibrium_offset(r_bar: f64) -> f64 {
    r_bar * ((1.0 + 1.5 * J2 * (R_EARTH / r_bar).powi(2)).cbrt() - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn j2_equilibrium_is_0p52_km_up() {
        let d = j2_equilibrium_offset(geo_radius());
        assert!((d - 522.0).abs() < 1.0, "{d}");
    }

    #[test]
    fn geo_radius_is_42164_km() {
        assert!(
            (geo_radius() - 42_164_170.0).abs() < 50.0,
            "{}",
            geo_radius()
        );
    }
}

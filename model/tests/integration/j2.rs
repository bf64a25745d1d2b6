//! J2 only: the geostationary radius moves ≈ 0.52 km up (docs/architecture.md §9).

use crate::common;
use common::*;
use geokeep_model::constants::{J2, MU_EARTH, OMEGA_EARTH, R_EARTH};
use geokeep_model::forces::PerturbationConfig;
use nalgebra::{Matrix3, Vector3};

fn j2_only() -> PerturbationConfig {
    PerturbationConfig {
        j2: true,
        ..PerturbationConfig::none()
    }
}

/// Angular rate of a circular equatorial orbit of radius r under J2.
fn circular_rate(r: f64) -> f64 {
    (MU_EARTH / r.powi(3) * (1.0 + 1.5 * J2 * (R_EARTH / r).powi(2))).sqrt()
}

/// Longitude drift (rad) after `days` from a circular equatorial orbit at radius r̄ + dr.
fn drift(dr: f64, days: f64) -> (f64, f64) {
    let m = model("2017-01-01T00:00:00Z", days, j2_only(), loop_off(), 30.0);
    let (r0, _) = m.nominal.position_velocity(0.0);
    let r = r0.normalize() * (r0.norm() + dr);
    let w = circular_rate(r.norm());
    let v = Vector3::z().cross(&r) * w;
    let mut x = m.pack(
        r,
        v,
        &m.nominal.c_dg(0.0),
        m.nominal.omega_d(),
        Vector3::zeros(),
    );
    let mut worst: f64 = 0.0;
    m.propagate(&mut x, 0.0, days * DAY, &[], |t, s| {
        worst = worst.max(m.observables(t, s).lon.abs());
    });
    let _ = Matrix3::<f64>::identity();
    (m.observables(days * DAY, &x).lon, worst)
}

#[test]
fn j2_geostationary_radius_is_0p52_km_higher() {
    let (_, worst) = drift(520.0, 10.0);
    eprintln!(
        "max |lon| over 10 days at r̄ + 0.52 km: {:.2e}°",
        worst.to_degrees()
    );
    assert!(worst.to_degrees() < 0.001, "{}°", worst.to_degrees());
}

#[test]
fn j2_drift_at_the_keplerian_radius_matches_the_analytic_rate() {
    let days = 10.0;
    let (lon, _) = drift(0.0, days);
    let r = geokeep_model::constants::geo_radius();
    let analytic = (circular_rate(r) - OMEGA_EARTH) * days * DAY;
    eprintln!(
        "drift at r̄ over {days} d: {:.5}° (analytic {:.5}°)",
        lon.to_degrees(),
        analytic.to_degrees()
    );
    assert!(analytic > 0.0);
    assert!(
        (lon - analytic).abs() < 0.01 * analytic,
        "{lon} vs {analytic}"
    );
}

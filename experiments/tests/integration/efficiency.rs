//! The out-of-plane efficiency (`delta_v_split.out_of_plane_efficiency_ratio`): the ideal
//! out-of-plane Δv against an independent estimate of the luni-solar inclination drift, the
//! ratio of a short run, and the linear fuel term `controller.weights.fuel_linear`.

use geokeep_experiments::config::Config;
use geokeep_experiments::ideal::{orbital_speed, propagate_free_drift};
use geokeep_experiments::run::{run, Summary};
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::{AU, DAY_S, MU_MOON, MU_SUN, OMEGA_EARTH};
use geokeep_model::time::{parse_utc, tt_centuries_j2000};
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::Protocol;
use nalgebra::Vector3;

/// The secular drift rate of the inclination vector of a geostationary orbit (i ≈ 0) caused by
/// a body of gravitational parameter `mu` on a circular orbit of radius `a` (eccentricity `e`)
/// with unit normal `k` (equatorial frame): averaged over both orbits, the tidal torque turns
/// the orbit normal ẑ at `−3 μ (1 − e²)^{−3/2} / (4 n a³) k_z (k × ẑ)` (rad/s; Soop,
/// *Handbook of Geostationary Orbits*, §5; its magnitude `3 μ sin 2i_b / (8 n a³)`).
fn body_rate(mu: f64, a: f64, e: f64, k: Vector3<f64>) -> Vector3<f64> {
    let z = Vector3::z();
    -(3.0 * mu / (4.0 * OMEGA_EARTH * a.powi(3))) * (1.0 - e * e).powf(-1.5) * k.z * k.cross(&z)
}

/// Ecliptic coordinates to the mean equator of date (obliquity `eps`).
fn ecliptic_to_equator(v: Vector3<f64>, eps: f64) -> Vector3<f64> {
    let (s, c) = eps.sin_cos();
    Vector3::new(v.x, v.y * c - v.z * s, v.y * s + v.z * c)
}

/// The inclination change (rad) over `[t0, t1]` days after `epoch` from the luni-solar drift
/// rate formula: the Sun on the ecliptic, the Moon on its mean orbit (5.145° to the ecliptic,
/// its node regressing over 18.6 years, Meeus ch. 47), integrated over the span.
fn formula_drift(epoch: &str, t0_days: f64, t1_days: f64) -> f64 {
    let e0 = parse_utc(epoch).unwrap();
    let t_cent0 = tt_centuries_j2000(&e0);
    let eps = (23.439_291_f64 - 0.013_004_2 * t_cent0).to_radians();
    let pole = ecliptic_to_equator(Vector3::z(), eps);
    let sun = body_rate(MU_SUN, AU, 0.0167, pole);
    let i_m = 5.145_f64.to_radians();
    let steps = 1000;
    let dt = (t1_days - t0_days) / steps as f64;
    let mut sum = Vector3::zeros();
    for j in 0..steps {
        let t = t0_days + (j as f64 + 0.5) * dt;
        let node = (125.044_52 - 1_934.136_261 * (t_cent0 + t / 36_525.0)).to_radians();
        let k = Vector3::new(i_m.sin() * node.sin(), -i_m.sin() * node.cos(), i_m.cos());
        let moon = body_rate(MU_MOON, 384_399e3, 0.0549, ecliptic_to_equator(k, eps));
        sum += (sun + moon) * dt * DAY_S;
    }
    sum.norm()
}

/// The ideal out-of-plane Δv (m/s per year) over the paper's protocol from `epoch`, measured
/// on the truth with the thrusters off, and the formula's.
fn ideal_and_formula(epoch: &str) -> (f64, f64) {
    let mut c = Config::default();
    c.scenario.epoch_utc = epoch.into();
    let c = c.check().unwrap();
    let (t_end, t_score) = (425.0 * DAY_S, 60.0 * DAY_S);
    let sc = Scenario::new(&c, t_end + DAY_S);
    let drift = propagate_free_drift(&sc, t_score, t_end);
    let formula = formula_drift(epoch, 60.0, 425.0) * orbital_speed() * 365.25 / 365.0;
    (drift.ideal_m_s_per_yr(), formula)
}

#[test]
fn the_ideal_out_of_plane_dv_follows_the_luni_solar_drift_formula() {
    // The formula keeps the secular terms only: over a whole year the Sun's semi-annual term
    // returns to its phase and the Moon's fortnightly one leaves less than 1 %; the lunar
    // orbit's own perturbations (its inclination varies by ±0.15°) and the J2 coupling are
    // left out. Hence 3 %.
    let mut ideals = Vec::new();
    for epoch in ["2017-01-01T00:00:00Z", "2027-01-01T00:00:00Z"] {
        let (ideal, formula) = ideal_and_formula(epoch);
        let rate_deg = ideal / orbital_speed() * 180.0 / std::f64::consts::PI;
        eprintln!(
            "{epoch}: ideal {ideal:.2} m/s/yr ({rate_deg:.3}°/yr), formula {formula:.2} m/s/yr \
             ({:+.2} %)",
            100.0 * (ideal / formula - 1.0)
        );
        assert!((0.75..0.97).contains(&rate_deg), "{rate_deg}°/yr");
        assert!((ideal / formula - 1.0).abs() < 0.03, "{ideal} vs {formula}");
        ideals.push(ideal);
    }
    // The lunar node cycle: 2017 is two years past the minimum of the Moon's inclination to the
    // equator (18.3°), 2027 two years past its maximum (28.6°).
    assert!(ideals[1] > 1.1 * ideals[0], "{ideals:?}");
}

fn short_run(fuel_linear: f64) -> Summary {
    let mut c = Config::default();
    c.quantizer.kind = QuantizerKind::Continuous;
    c.controller.weights.fuel_linear = fuel_linear;
    run(
        &c.check().unwrap(),
        Protocol::scored_by_default(30.0),
        |_| {},
    )
    .unwrap()
    .0
}

#[test]
fn a_short_continuous_run_spends_more_than_the_ideal_and_the_fuel_term_lowers_its_dv() {
    let base = short_run(0.0);
    let fuel = short_run(1000.0);
    for (name, s) in [("r1 = 0", &base), ("r1 = 1000", &fuel)] {
        let d = &s.delta_v_split;
        eprintln!(
            "{name}: Δv {:.2} m/s/yr, out of plane {:.2} against the ideal {:.2} (ratio {:?}), \
             outside the station window {:.3} %",
            s.metrics.delta_v_m_s.total_per_year,
            s.out_of_plane_per_year_m_s(),
            d.out_of_plane_ideal_m_s_per_yr,
            d.out_of_plane_efficiency_ratio,
            100.0 * s.metrics.station_keeping.time_outside_fraction
        );
    }
    let d = &base.delta_v_split;
    assert!(d.out_of_plane_ideal_m_s_per_yr.is_finite() && d.out_of_plane_ideal_m_s_per_yr > 0.0);
    let ratio = d.out_of_plane_efficiency_ratio.expect("a ratio");
    assert!(ratio.is_finite() && ratio > 1.0, "{ratio}");
    // Same truth, same span: the same ideal.
    assert_eq!(
        fuel.delta_v_split.out_of_plane_ideal_m_s_per_yr,
        d.out_of_plane_ideal_m_s_per_yr
    );
    let (dv0, dv1) = (
        base.metrics.delta_v_m_s.total_per_year,
        fuel.metrics.delta_v_m_s.total_per_year,
    );
    assert!(dv1 < 0.98 * dv0, "{dv1} vs {dv0}");
    assert!(fuel.metrics.station_keeping.time_outside_fraction < 0.01);
}

//! The Earth of date (`perturbations.earth_of_date`) on short spans: off leaves the model as it
//! was; on, J2 acts about the true pole of the precession–nutation matrix, the window metrics
//! are over the true equator and in the true-of-date Earth-fixed frame, and the nominal station
//! stays at its Earth-fixed longitude.

use crate::common;
use common::*;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::LinearModel;
use geokeep_model::nutation::{gast_rad, precession_nutation};
use geokeep_model::precession::j2000_to_mean_of_epoch;
use geokeep_model::rotation::c3;
use geokeep_model::time::{parse_utc, tt_centuries_j2000};
use geokeep_model::truth::{InitialStateConfig, TruthModel};
use hifitime::Unit;
use nalgebra::{Matrix3, Vector3};

const EPOCH: &str = "2017-01-01T00:00:00Z";

fn j2_only(earth_of_date: bool) -> PerturbationConfig {
    PerturbationConfig {
        j2: true,
        earth_of_date,
        ..PerturbationConfig::none()
    }
}

/// `N P P0ᵀ` straight from the nutation and precession modules: the scenario frame (mean
/// equator and equinox of the epoch) to the true equator and equinox of date at `t` seconds.
fn np_from_scenario(t: f64) -> Matrix3<f64> {
    let e0 = parse_utc(EPOCH).unwrap();
    let e = e0 + t * Unit::Second;
    precession_nutation(tt_centuries_j2000(&e)) * j2000_to_mean_of_epoch(&e0).transpose()
}

fn pole_of_date(t: f64) -> Vector3<f64> {
    np_from_scenario(t).transpose() * Vector3::z()
}

#[test]
fn off_builds_no_frame_of_date() {
    let m = model(EPOCH, 2.0, PerturbationConfig::default(), loop_off(), 5.0);
    assert!(m.nominal.of_date.is_none() && m.perturbations.of_date.is_none());
    assert!(!PerturbationConfig::default().earth_of_date);
    let m = model(EPOCH, 2.0, j2_only(true), loop_off(), 5.0);
    assert!(m.nominal.of_date.is_some() && m.perturbations.of_date.is_some());
}

#[test]
fn j2_symmetry_axis_is_the_true_pole_of_date() {
    let on = model(EPOCH, 2.0, j2_only(true), loop_off(), 5.0);
    let off = model(EPOCH, 2.0, j2_only(false), loop_off(), 5.0);
    let sun = Vector3::new(1.5e11, 0.0, 0.0);
    let moon = Vector3::new(3.8e8, 0.0, 0.0);
    for t in [0.0, 0.3 * DAY, 1.0 * DAY, 2.0 * DAY] {
        let np = np_from_scenario(t);
        let k = pole_of_date(t);
        // The pole of date is off the mean pole of the epoch by the nutation (≈ 1e-5 rad).
        let offset = k.cross(&Vector3::z()).norm();
        assert!(offset > 1e-5, "offset {offset:e}");
        let mut worst_on: f64 = 0.0;
        let mut worst_off: f64 = 0.0;
        for j in 0..24 {
            let ang = j as f64 * 15f64.to_radians();
            // A point on the true equator of date, at GEO radius.
            let r = np.transpose() * Vector3::new(ang.cos(), ang.sin(), 0.0) * 4.2164e7;
            let a_on = on.perturbations.eval(t, &r, &sun, &moon).accel;
            let a_off = off.perturbations.eval(t, &r, &sun, &moon).accel;
            worst_on = worst_on.max(a_on.dot(&k).abs() / a_on.norm());
            worst_off = worst_off.max(a_off.dot(&k).abs() / a_off.norm());
            // Off the equator: the field is J2 about k, i.e. the mean-frame formula rotated by
            // the NP matrix (the turn about the pole by δ does not change a zonal field).
            let r = np.transpose() * Vector3::new(ang.cos(), 0.2 * ang.sin(), 0.3) * 4.2e7;
            let want = np.transpose() * geokeep_model::forces::j2_accel(&(np * r));
            let got = on.perturbations.eval(t, &r, &sun, &moon).accel;
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "t = {t}: {got} vs {want}"
            );
        }
        // On: no component along the true pole (to the table's 1e-10 interpolation); off: the
        // component the offset of the poles gives.
        assert!(worst_on < 1e-9, "t = {t}: a·k / |a| up to {worst_on:e}");
        assert!(
            worst_off > 0.3 * offset,
            "t = {t}: {worst_off:e} vs offset {offset:e}"
        );
    }
}

#[test]
fn latitude_on_the_true_equator_reads_zero_and_stays_there_under_j2() {
    let days = 2.0;
    let on = model(EPOCH, days, j2_only(true), loop_off(), 30.0);
    let off = model(EPOCH, days, j2_only(false), loop_off(), 30.0);
    let mut x = on.initial_state(&InitialStateConfig::default());
    // The initial station lies on the true equator of date (the NP matrix's), at longitude 0.
    let r0 = x.r();
    let k0 = pole_of_date(0.0);
    assert!(
        r0.dot(&k0).abs() < 1e-9 * r0.norm(),
        "{:e}",
        r0.dot(&k0) / r0.norm()
    );
    let o = on.observables(0.0, &x);
    assert!(o.lat.abs() < 1e-12 && o.lon.abs() < 1e-12, "{o:?}");
    let offset = k0.cross(&Vector3::z()).norm();
    // Under J2 about the true pole the orbit stays in the true equator: the latitude over it
    // moves only by the pole's own motion in two days (≈ 0.1″ of precession, ≈ 0.2″ of
    // nutation), while measured over the mean equator it swings by the offset.
    let mut worst_on: f64 = 0.0;
    let mut worst_mean: f64 = 0.0;
    on.propagate(&mut x, 0.0, days * DAY, &[], |t, s| {
        worst_on = worst_on.max(on.observables(t, s).lat.abs());
        worst_mean = worst_mean.max(off.observables(t, s).lat.abs());
    });
    eprintln!(
        "2 days, J2 of date: max |lat| of date {:.2e}°, over the mean equator {:.2e}°",
        worst_on.to_degrees(),
        worst_mean.to_degrees()
    );
    assert!(worst_on < 3e-6, "{:e} rad", worst_on);
    // Over a day the orbit passes every right ascension, so over the mean equator its
    // latitude reaches the offset of the two poles.
    assert!(
        worst_mean > 0.9 * offset,
        "{worst_mean:e} vs offset {offset:e}"
    );
}

#[test]
fn the_nominal_station_holds_its_earth_fixed_longitude() {
    let lon = 0.0;
    let m = model(EPOCH, 2.0, j2_only(true), loop_off(), 5.0);
    let e0 = parse_utc(EPOCH).unwrap();
    for t in [10.0, 0.4 * DAY, 1.01 * DAY, 1.9 * DAY] {
        let (r, v) = m.nominal.position_velocity(t);
        // The true-of-date Earth-fixed frame, C3(GAST) N P P0ᵀ, from the series.
        let e = e0 + t * Unit::Second;
        let c_eg = c3(gast_rad(&e)) * np_from_scenario(t);
        let re = c_eg * r;
        assert!(
            (re.y.atan2(re.x) - lon).abs() < 1e-9 && re.z.abs() < 1e-9 * re.norm(),
            "t = {t}: {re}"
        );
        // The Hill frame: h1 along r̄, h3 the true pole of date.
        let c_hg = m.nominal.c_hg(t);
        let h3 = c_hg.transpose() * Vector3::z();
        assert!((h3 - pole_of_date(t)).norm() < 1e-10);
        assert!((c_hg * r - Vector3::x() * r.norm()).norm() < 1e-6);
        // The nominal velocity is the derivative of the nominal position, E's rate included
        // (|Ėᵀ r̄| ≈ 3e-4 m/s; the centred difference itself errs by v (n h)²/6 ≈ 3e-6 m/s).
        let h = 1.0;
        let fd = (m.nominal.position_velocity(t + h).0 - m.nominal.position_velocity(t - h).0)
            / (2.0 * h);
        assert!((v - fd).norm() < 1e-5, "t = {t}: {v} vs {fd}");
        // The controller's linear state at the nominal truth is zero.
        let lin = LinearModel::new(&m, 3600.0).unwrap();
        let x = lin.truth_state(&m, t, &nalgebra::SVector::<f64, 21>::zeros());
        assert!(lin.linear_state(&m, t, &x).norm() < 1e-7);
    }
}

#[test]
fn the_fused_truth_field_carries_the_earth_of_date() {
    // The truth's fused gravity evaluation (per integrator stage) and the separate one (the
    // forecast's) apply E the same way.
    let on: TruthModel = model(EPOCH, 2.0, j2_only(true), loop_off(), 5.0);
    let x0 = on.initial_state(&InitialStateConfig::at_nominal_radius());
    for t in [100.0, 0.7 * DAY, 1.9 * DAY] {
        let d = on.derivative(t, &x0.0, &Default::default());
        let r = x0.r();
        let want = geokeep_model::forces::two_body(&r)
            + on.perturbations
                .eval(t, &r, &Vector3::zeros(), &Vector3::zeros())
                .accel;
        let got = Vector3::new(d[3], d[4], d[5]);
        assert!((got - want).norm() < 1e-15 * want.norm(), "{got} vs {want}");
    }
}

//! Ground tracking and batch orbit determination on arcs of the truth.

use geokeep_estimators::nees::interval;
use geokeep_estimators::od::tracking::{Site, MIN_ELEVATION_RAD};
use geokeep_estimators::od::{
    build, orbit_nees, position_error_rtn, position_sigma_rtn, OdKind, OdProblem, Tracker,
    TrackingConfig,
};
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::constants::geo_radius;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{Firing, InitialStateConfig, IntegratorConfig, TruthModel};
use nalgebra::Vector3;
use std::sync::{Arc, OnceLock};
use std::time::Instant;

const ARC_S: f64 = 3.0 * 86_400.0;

/// One truth arc: the model, its samples `(t, r, v)` every integration step from t = 0, and
/// the firings it was integrated with.
struct Arc3 {
    truth: Arc<TruthModel>,
    samples: Vec<(f64, Vector3<f64>, Vector3<f64>)>,
    firings: Vec<Firing>,
}

impl Arc3 {
    fn new(firings: Vec<Firing>) -> Self {
        let truth = Arc::new(
            TruthModel::at_epoch(
                "2017-03-20T00:00:00Z",
                ARC_S + 86_400.0,
                &PerturbationConfig::default(),
                &AttitudeLoopConfig::default(),
                &IntegratorConfig::default(),
            )
            .unwrap(),
        );
        let mut x = truth.initial_state(&InitialStateConfig::default());
        let mut samples = vec![(0.0, x.r(), x.v())];
        truth.propagate(&mut x, 0.0, ARC_S, &firings, |t, s| {
            samples.push((t, s.r(), s.v()))
        });
        Self {
            truth,
            samples,
            firings,
        }
    }

    /// The truth at the arc's end.
    fn end(&self) -> (f64, Vector3<f64>, Vector3<f64>) {
        *self.samples.last().unwrap()
    }

    fn track(&self, mut tracker: Tracker) -> Tracker {
        for (t, r, v) in &self.samples {
            tracker.sample(*t, r, v);
        }
        tracker
    }
}

fn free_arc() -> &'static Arc3 {
    static ARC: OnceLock<Arc3> = OnceLock::new();
    ARC.get_or_init(|| Arc3::new(Vec::new()))
}

/// A first guess off by about 1 km and 0.1 m/s.
fn guess(r: &Vector3<f64>, v: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        r + Vector3::new(700.0, -600.0, 400.0),
        v + Vector3::new(-0.06, 0.07, 0.03),
    )
}

#[test]
fn default_stations_see_longitude_zero_above_10_deg_and_are_1000_km_apart() {
    let cfg = TrackingConfig::default();
    cfg.validate("ground.tracking", 0.0).unwrap();
    let slot = Vector3::new(geo_radius(), 0.0, 0.0);
    let sites: Vec<Site> = cfg.stations.iter().map(Site::new).collect();
    for (s, site) in cfg.stations.iter().zip(&sites) {
        let el = site.elevation_earth_fixed(&slot);
        println!("{}: elevation {:.2}°", s.name, el.to_degrees());
        assert!(el > MIN_ELEVATION_RAD, "{}: {}°", s.name, el.to_degrees());
    }
    let d = (sites[0].earth_fixed - sites[1].earth_fixed).norm();
    println!("baseline {:.0} km", d / 1e3);
    assert!(d >= 1e6, "{d} m");
}

#[test]
fn bad_values_are_rejected_naming_the_field_and_the_value() {
    let msg = |cfg: TrackingConfig| {
        cfg.validate("ground.tracking", 0.0)
            .unwrap_err()
            .to_string()
    };
    let m = msg(TrackingConfig {
        range_sigma_m: -1.0,
        ..TrackingConfig::default()
    });
    assert_eq!(m, "ground.tracking.range_sigma_m = -1: must be > 0");
    let m = msg(TrackingConfig {
        range_bias_sigma_m: -2.0,
        ..TrackingConfig::default()
    });
    assert!(
        m.starts_with("ground.tracking.range_bias_sigma_m = -2"),
        "{m}"
    );
    let m = msg(TrackingConfig {
        interval_s: 0.0,
        ..TrackingConfig::default()
    });
    assert_eq!(m, "ground.tracking.interval_s = 0: must be > 0");
    let m = msg(TrackingConfig {
        angle_sigma_deg: f64::NAN,
        ..TrackingConfig::default()
    });
    assert!(
        m.starts_with("ground.tracking.angle_sigma_deg = NaN"),
        "{m}"
    );
    let mut far = TrackingConfig::default();
    far.stations[1].lon_deg = 180.0;
    let m = msg(far);
    assert!(
        m.starts_with("ground.tracking.stations[1] = \"Kourou\"") && m.contains("elevation -"),
        "{m}"
    );
    let mut polar = TrackingConfig::default();
    polar.stations[0].lat_deg = 91.0;
    assert_eq!(
        msg(polar),
        "ground.tracking.stations[0].lat_deg = 91: must be in [-90, 90]"
    );
    let m = msg(TrackingConfig {
        stations: Vec::new(),
        ..TrackingConfig::default()
    });
    assert!(m.starts_with("ground.tracking.stations = []"), "{m}");
    assert!(
        toml::from_str::<TrackingConfig>("range_sigma = 1.0").is_err(),
        "unknown keys are rejected"
    );
}

#[test]
fn the_registry_names_batch_the_default() {
    assert_eq!(OdKind::default(), OdKind::Batch);
    assert_eq!(OdKind::parse("batch").unwrap(), OdKind::Batch);
    assert_eq!(build(OdKind::Batch).name(), "batch");
    let e = OdKind::parse("kalman").unwrap_err().to_string();
    assert_eq!(
        e,
        "ground.od = \"kalman\": unknown orbit determination (known: batch)"
    );
}

#[test]
fn a_noise_free_arc_recovers_the_epoch_state() {
    let arc = free_arc();
    let cfg = TrackingConfig::default();
    let tracker = arc.track(Tracker::noise_free(&cfg, arc.truth.clone()));
    let meas = tracker.measurements();
    assert_eq!(meas.len(), 2 * 288, "every station every 900 s");
    let (t, r, v) = arc.end();
    let (gr, gv) = guess(&r, &v);
    let problem = OdProblem {
        truth: &arc.truth,
        t_epoch: t,
        guess_r: gr,
        guess_v: gv,
        measurements: meas,
        firings: &[],
        tracking: &cfg,
    };
    let sol = build(OdKind::Batch).determine(&problem).unwrap();
    let (er, ev) = ((sol.r - r).norm(), (sol.v - v).norm());
    println!(
        "noise-free: |δr| = {er:.2e} m, |δv| = {ev:.2e} m/s, SRP scale − 1 = {:.1e}, biases {:?}, \
         {} iterations, weighted RMS {:.1e}",
        sol.srp_scale - 1.0,
        sol.range_bias_m,
        sol.iterations,
        sol.residual_rms
    );
    assert!(er < 1e-3, "{er} m");
    assert!(ev < 1e-6, "{ev} m/s");
    assert!((sol.srp_scale - 1.0).abs() < 1e-5);
    assert!(sol.range_bias_m.iter().all(|b| b.abs() < 1e-3));
}

#[test]
fn over_100_seeds_the_orbit_nees_is_consistent() {
    let arc = free_arc();
    let cfg = TrackingConfig::default();
    let (t, r, v) = arc.end();
    let (gr, gv) = guess(&r, &v);
    let mut od = build(OdKind::Batch);
    let (mut nees, mut sq, mut sig, mut rms) = (Vec::new(), [0.0; 3], [0.0; 3], 0.0);
    let mut solve_s = 0.0;
    let n = 100;
    for seed in 0..n {
        let tracker = arc.track(Tracker::new(&cfg, arc.truth.clone(), seed));
        let problem = OdProblem {
            truth: &arc.truth,
            t_epoch: t,
            guess_r: gr,
            guess_v: gv,
            measurements: tracker.arc(t - cfg.arc_days * 86_400.0, t),
            firings: &[],
            tracking: &cfg,
        };
        let start = Instant::now();
        let sol = od.determine(&problem).unwrap();
        solve_s += start.elapsed().as_secs_f64();
        let e = position_error_rtn(&sol, &r, &v);
        let s = position_sigma_rtn(&sol, &r, &v);
        for k in 0..3 {
            sq[k] += e[k] * e[k];
            sig[k] += s[k] / n as f64;
        }
        rms += sol.residual_rms / n as f64;
        nees.push(orbit_nees(&sol, &r, &v));
    }
    let mean = nees.iter().sum::<f64>() / n as f64;
    let [lo, hi] = interval(n as usize, 6);
    let err = sq.map(|s| (s / n as f64).sqrt());
    println!(
        "3-day arc, default tracking: RMS position error R/T/N = {:.2}/{:.2}/{:.2} m, \
         mean 1σ {:.2}/{:.2}/{:.2} m; weighted residual RMS {rms:.3}; NEES mean {mean:.2} in \
         [{lo:.2}, {hi:.2}]; {:.1} ms per solve",
        err[0],
        err[1],
        err[2],
        sig[0],
        sig[1],
        sig[2],
        1e3 * solve_s / n as f64
    );
    assert!(
        mean > lo && mean < hi,
        "NEES mean {mean} outside [{lo}, {hi}]"
    );
    assert!((rms - 1.0).abs() < 0.1, "weighted residual RMS {rms}");
}

#[test]
fn an_arc_with_known_firings_recovers_the_orbit_to_a_few_metres() {
    // Each thruster once a day for an hour at its torque-free gimbal angle.
    let gamma = TruthModel::at_epoch(
        "2017-03-20T00:00:00Z",
        86_400.0,
        &PerturbationConfig::default(),
        &AttitudeLoopConfig::default(),
        &IntegratorConfig::default(),
    )
    .unwrap()
    .geometry
    .gamma_nominal;
    let mut firings = Vec::new();
    for day in 0..3 {
        let t0 = day as f64 * 86_400.0 + 20_000.0;
        for (k, thruster) in [0usize, 1, 2, 3].into_iter().enumerate() {
            let t_on = t0 + k as f64 * 21_600.0;
            firings.push(Firing {
                thruster,
                t_on,
                t_off: t_on + 3600.0,
                gamma: gamma[thruster],
                thrust: 0.1,
            });
        }
    }
    let arc = Arc3::new(firings);
    // Calibrated stations (no range bias): the along-track error of the default's unknown
    // 5 m biases (≈ 38 m 1σ) would hide the firings.
    let cfg = TrackingConfig {
        range_bias_sigma_m: 0.0,
        ..TrackingConfig::default()
    };
    let tracker = arc.track(Tracker::new(&cfg, arc.truth.clone(), 3));
    let (t, r, v) = arc.end();
    let (gr, gv) = guess(&r, &v);
    let problem = OdProblem {
        truth: &arc.truth,
        t_epoch: t,
        guess_r: gr,
        guess_v: gv,
        measurements: tracker.measurements(),
        firings: &arc.firings,
        tracking: &cfg,
    };
    let sol = build(OdKind::Batch).determine(&problem).unwrap();
    let e = position_error_rtn(&sol, &r, &v);
    let s = position_sigma_rtn(&sol, &r, &v);
    println!(
        "with firings: error R/T/N = {:.2}/{:.2}/{:.2} m (1σ {:.2}/{:.2}/{:.2}), NEES {:.1}, \
         weighted RMS {:.3}",
        e[0],
        e[1],
        e[2],
        s[0],
        s[1],
        s[2],
        orbit_nees(&sol, &r, &v),
        sol.residual_rms
    );
    let norm = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt();
    assert!(norm < 5.0, "{norm} m");
    for k in 0..3 {
        assert!(
            e[k].abs() < 4.0 * s[k],
            "axis {k}: {} m, 1σ {} m",
            e[k],
            s[k]
        );
    }
    assert!((sol.residual_rms - 1.0).abs() < 0.1, "{}", sol.residual_rms);
    // Ignoring the firings, the fit is far worse.
    let ignored = OdProblem {
        firings: &[],
        ..problem
    };
    if let Ok(bad) = build(OdKind::Batch).determine(&ignored) {
        println!(
            "firings ignored: |δr| = {:.0} m, weighted RMS {:.1}",
            (bad.r - r).norm(),
            bad.residual_rms
        );
        assert!(bad.residual_rms > 2.0 * sol.residual_rms);
    }
}

#[test]
fn irregular_samples_give_the_same_measurements() {
    let arc = free_arc();
    let cfg = TrackingConfig::default();
    let regular = arc.track(Tracker::noise_free(&cfg, arc.truth.clone()));
    // Every fourth sample dropped (the one before each measurement time): steps of 5 and 10 s.
    let mut irregular = Tracker::noise_free(&cfg, arc.truth.clone());
    for (i, (t, r, v)) in arc.samples.iter().enumerate() {
        if i % 4 != 3 {
            irregular.sample(*t, r, v);
        }
    }
    assert_eq!(regular.measurements().len(), irregular.measurements().len());
    let worst = regular
        .measurements()
        .iter()
        .zip(irregular.measurements())
        .map(|(a, b)| {
            assert_eq!((a.t, a.station), (b.t, b.station));
            (a.range_m - b.range_m).abs()
        })
        .fold(0.0, f64::max);
    println!("irregular samples: worst range difference {worst:.1e} m");
    assert!(worst < 1e-5, "{worst} m");
    // The arc of the last day: 96 times, both stations.
    let day = regular.arc(2.0 * 86_400.0 + 1.0, ARC_S);
    assert_eq!(day.len(), 2 * 96);
    assert!(day.iter().all(|m| m.t > 2.0 * 86_400.0 && m.t <= ARC_S));
}

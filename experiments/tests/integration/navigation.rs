//! Navigation in the loop on short runs: `perfect` is today's exact state, the Kalman
//! filter's covariance converges to the DARE's steady state, a run's mean NEES lies in its
//! interval, the gate rejects a 1 km fix and counts it, and `raw` hands on the fixes.

use crate::common::config;
use geokeep_controllers::riccati::dare;
use geokeep_estimators::kalman::Kalman;
use geokeep_estimators::process::ProcessNoise;
use geokeep_estimators::registry::Registered;
use geokeep_estimators::{BuildContext, FixOutcome, NavigationConfig};
use geokeep_experiments::run::{run, span_s};
use geokeep_experiments::scenario::Scenario;
use geokeep_model::error::Checked;
use geokeep_model::linear::{idx, StateVector};
use geokeep_sim::navigation::Navigation;
use geokeep_sim::{Protocol, RunOutput};
use nalgebra::{DMatrix, Vector3};

fn days(toml: &str, days: f64) -> RunOutput {
    let protocol = Protocol {
        days,
        scored_days: days - 1.0,
    };
    run(&config(toml), protocol, |_| {}).unwrap().1
}

const PWM: &str = "[quantizer]\nkind = \"pwm\"\n";

const KALMAN: &str = "[navigation]\nestimator = \"kalman\"\n\
                      position_sigma_m = [10.0, 30.0, 10.0]\n";

#[test]
fn perfect_ignores_every_sensor_and_is_the_exact_state() {
    let exact = days(PWM, 2.0);
    let with_sensors = days(
        &format!(
            "{PWM}[navigation]\nestimator = \"perfect\"\nposition_sigma_m = [100.0, 100.0, \
             100.0]\nattitude_sigma_deg = [0.01, 0.01, 0.01]\ngyro_noise_deg_per_sqrt_h = 0.1\n"
        ),
        2.0,
    );
    assert_eq!(exact.firings, with_sensors.firings);
    for (a, b) in exact.periods.iter().zip(&with_sensors.periods) {
        assert_eq!(a.u, b.u);
        assert_eq!(a.dr_h_m, b.dr_h_m);
        assert_eq!(a.att_err_deg, b.att_err_deg);
        assert_eq!(a.estimate, Default::default());
    }
    assert_eq!(with_sensors.navigation.estimator, "perfect");
    assert_eq!(with_sensors.navigation.fixes, 0);
}

#[test]
fn the_filter_covariance_converges_to_the_dare_steady_state() {
    // The orbit block with a known white acceleration noise and hourly fixes: the filter's
    // covariance after each fix is the DARE's a-priori steady state updated by one fix.
    let cfg = config("");
    let sc = Scenario::new(&cfg, 5.0 * 86_400.0);
    let linear = sc.linear_model().unwrap();
    let nav = NavigationConfig {
        estimator: geokeep_estimators::EstimatorKind::Kalman,
        position_sigma_m: [10.0, 30.0, 10.0],
        ..NavigationConfig::default()
    };
    // White acceleration only: no calibration prior, no empirical acceleration.
    let process = ProcessNoise {
        accel_psd_m2_s3: [1e-12, 4e-12, 2e-12],
        ..ProcessNoise::default()
    };
    let ctx = BuildContext {
        step: &linear,
        substeps: 60,
        steps_per_period: 1,
        steps_per_fix: 1,
        nav: Checked::new_ref(&nav, "navigation").unwrap(),
        process,
    };
    let kf = Kalman::build(&ctx).unwrap();
    let p_filter = kf.covariance_recursion(100_000, 1, 1);
    // DARE of the dual: P = A P Aᵀ − A P Hᵀ (H P Hᵀ + R)⁻¹ H P Aᵀ + Q, i.e. the control DARE
    // of (Aᵀ, Hᵀ).
    let n = 6;
    let a = DMatrix::from_fn(n, n, |r, c| linear.a_d[(idx::DR + r, idx::DR + c)]);
    let q_full = process.acceleration_part(&linear);
    let q = DMatrix::from_fn(n, n, |r, c| q_full[(idx::DR + r, idx::DR + c)]);
    let h = DMatrix::from_fn(n, 3, |r, c| if r == c { 1.0 } else { 0.0 });
    let r = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(vec![100.0, 900.0, 100.0]));
    let p_prior = dare(&a.transpose(), &h, &q, &r).unwrap().0;
    let hp = h.transpose() * &p_prior;
    let s = h.transpose() * &p_prior * &h + &r;
    let p_post = &p_prior - hp.transpose() * s.try_inverse().unwrap() * hp;
    for i in 0..n {
        for j in 0..n {
            let (f, d) = (p_filter[(idx::DR + i, idx::DR + j)], p_post[(i, j)]);
            let scale = (p_post[(i, i)] * p_post[(j, j)]).sqrt();
            assert!(
                (f - d).abs() <= 1e-6 * scale,
                "P[{i},{j}]: filter {f:e}, DARE {d:e}"
            );
        }
    }
}

#[test]
fn a_runs_mean_nees_lies_in_its_interval() {
    // `realistic` (every thruster error and its sensors) with the extended filter, 60 days.
    // (`kalman`, which carries the second-order central field as noise at the box's RMS
    // offset, is conservative over a year: docs/navigation.md.)
    let out = days(
        "[scenario]\nname = \"realistic\"\n[navigation]\nestimator = \"ekf\"\n",
        60.0,
    );
    let nav = &out.navigation;
    assert_eq!(nav.estimator, "ekf");
    let (mean, [lo, hi]) = (nav.nees_mean.unwrap(), nav.nees_interval.unwrap());
    assert!(lo <= mean && mean <= hi, "NEES {mean} outside [{lo}, {hi}]");
    // The interval counts the correlated hourly samples for fewer: wider than that of the
    // 59 × 24 independent ones, and still around the 6 degrees of freedom.
    let naive = geokeep_estimators::nees::interval(59 * 24, 6);
    assert!(lo < naive[0] && hi > naive[1] && lo < 6.0 && hi > 6.0);
    // The estimate beats the fixes: its along-track error below the 30 m of a fix.
    assert!(nav.position_error_rms_m[1] < 30.0, "{nav:?}");
    assert_eq!(nav.fixes, 60 * 24 + 1);
}

#[test]
fn fixes_between_control_steps_are_all_taken() {
    // Four fixes an hour: the filter steps every 900 s and takes each.
    let out = days(&format!("{KALMAN}position_period_s = 900.0\n"), 2.0);
    let nav = &out.navigation;
    assert_eq!(nav.fixes, 2 * 96 + 1);
    let hourly = days(KALMAN, 2.0).navigation;
    assert_eq!(hourly.fixes, 2 * 24 + 1);
    // Four times the fixes: a smaller along-track error.
    assert!(
        nav.position_error_rms_m[1] < hourly.position_error_rms_m[1],
        "{nav:?} {hourly:?}"
    );
}

#[test]
fn the_gate_rejects_a_1_km_fix_and_counts_it() {
    let cfg = config(&format!("{KALMAN}outlier_gate = 16.27\n"));
    let sc = Scenario::new(&cfg, span_s(&cfg, Protocol::scored_by_default(1.0)));
    let linear = std::sync::Arc::new(sc.linear_model().unwrap());
    let setup = sc.loop_setup(&linear, Protocol::scored_by_default(1.0));
    let mut nav = Navigation::new(&setup).unwrap().unwrap();
    let x = sc.initial_state();
    let x_lin = linear.linear_state(&sc.truth, 0.0, &x);
    nav.begin(&x, &x_lin);
    let (est, _) = nav.control_step(&x_lin, true);
    let at = |d: [f64; 3]| Vector3::from_fn(|j, _| est.x[idx::DR + j] + d[j]);
    assert!(matches!(
        nav.inject_fix(&at([5.0, -10.0, 3.0])),
        FixOutcome::Accepted(_)
    ));
    let outcome = nav.inject_fix(&at([1000.0, 0.0, 0.0]));
    assert!(
        matches!(outcome, FixOutcome::Rejected(d2) if d2 > 1000.0),
        "{outcome:?}"
    );
    let s = nav.summary();
    assert_eq!(s.outliers_rejected, 1);
    assert_eq!(s.fixes, 3);
}

#[test]
fn raw_hands_the_controller_the_fix_as_it_is() {
    let cfg = config(
        "[uncertainty]\nseed = 4\n[navigation]\nestimator = \"raw\"\n\
         position_sigma_m = [10.0, 30.0, 10.0]\nbias_m = [0.0, 50.0, 0.0]\n",
    );
    let sc = Scenario::new(&cfg, span_s(&cfg, Protocol::scored_by_default(1.0)));
    let linear = std::sync::Arc::new(sc.linear_model().unwrap());
    let setup = sc.loop_setup(&linear, Protocol::scored_by_default(1.0));
    let mut nav = Navigation::new(&setup).unwrap().unwrap();
    let x = sc.initial_state();
    let x_lin: StateVector = linear.linear_state(&sc.truth, 0.0, &x);
    nav.begin(&x, &x_lin);
    let (est, rec) = nav.control_step(&x_lin, true);
    // Off by the noise and the 50 m bias along-track; every other state exact.
    let e = est.x - x_lin;
    assert!(e[idx::DR + 1] > 50.0 - 5.0 * 30.0 && e[idx::DR + 1] != 50.0);
    assert_eq!(e.rows(idx::DV, 3).norm(), 0.0);
    assert_eq!(rec.position_error_m[1], e[idx::DR + 1]);
}

//! One update of each navigation filter: the Kalman filter's prediction over an hour (60
//! sub-steps of commanded input, four of them firing), a position fix, and the attitude
//! filter's sample (gyro propagation and star-tracker update). Each runs at every fix or
//! sample, so each must stay far below the QP's solve time.

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_estimators::attitude::{AttitudeFilter, AttitudeSensors};
use geokeep_estimators::{build, BuildContext, NavigationConfig};
use geokeep_experiments::config::Config;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::error::Checked;
use geokeep_model::linear::{InputVector, StateVector};
use geokeep_model::rng::SplitMix64;
use geokeep_sim::navigation::process_noise;
use nalgebra::Vector3;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let cfg = Config::builtin("realistic").unwrap().check().unwrap();
    let sc = Scenario::new(&cfg, 3.0 * 86_400.0);
    let linear = std::sync::Arc::new(sc.linear_model().unwrap());
    let setup = sc.loop_setup(&linear, geokeep_sim::Protocol::paper());
    let nav = NavigationConfig::realistic();
    let ctx = BuildContext {
        step: &linear,
        substeps: 60,
        steps_per_period: 1,
        steps_per_fix: 1,
        nav: Checked::new_ref(&nav, "navigation").unwrap(),
        process: process_noise(&setup),
    };
    let mut kf = build(&ctx).unwrap();
    kf.init(&StateVector::zeros());
    let forcing = linear.forcing(&sc.truth, 0.0);
    let mut inputs = vec![InputVector::zeros(); 60];
    for (j, u) in inputs.iter_mut().enumerate().take(4) {
        u[2 * j] = 0.02;
        u[2 * j + 1] = 0.07;
    }
    let mut group = c.benchmark_group("navigation");
    group.bench_function("kalman_predict_hour", |b| {
        b.iter(|| kf.predict(black_box(&forcing), black_box(&inputs)))
    });
    let mut k = 0.0;
    group.bench_function("kalman_fix", |b| {
        b.iter(|| {
            k += 1.0;
            kf.fix(black_box(&Vector3::new(3.0, -2.0 + 1e-3 * k, 1.0)))
        })
    });
    let sensors = AttitudeSensors {
        star_tracker_sigma_rad: nav.attitude_sigma_deg.map(f64::to_radians),
        period_s: nav.attitude_period_s,
        gyro_arw_rad_per_sqrt_s: nav.gyro_noise_deg_per_sqrt_h.to_radians() / 60.0,
        gyro_bias_sigma_rad_per_s: nav.gyro_bias_sigma_deg_per_h.to_radians() / 3600.0,
    };
    let mut rng = SplitMix64::new(7);
    let q0 = [0.0, 0.0, 0.0, 1.0];
    let mut filter = AttitudeFilter::new(&sensors, &q0, &mut rng);
    // The true attitude turning at the orbit rate about p2.
    let n = linear.n;
    let quat = |t: f64| {
        let half = 0.5 * n * t;
        [0.0, half.sin(), 0.0, half.cos()]
    };
    let mut t = 0.0;
    group.bench_function("attitude_sample", |b| {
        b.iter(|| {
            let (qa, qb) = (quat(t), quat(t + 60.0));
            t += 60.0;
            filter.sample(black_box(&qa), black_box(&qb), 60.0, &mut rng)
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

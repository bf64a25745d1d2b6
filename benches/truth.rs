//! Truth-model benches: one simulated day with thrusters off, one day of pulses with each
//! attitude method at its step, and one force-model evaluation.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_experiments::config::Config;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::truth::{AttitudeMethod, Firing, ThrustInput};
use std::hint::black_box;

fn truth_day(c: &mut Criterion) {
    let cfg = Config::builtin("paper").unwrap().check().unwrap();
    let sc = Scenario::new(&cfg, 3.0 * DAY_S);
    let x0 = sc.initial_state();
    c.bench_function("truth/one_day_thrusters_off", |b| {
        b.iter(|| {
            let mut x = x0;
            sc.truth.propagate(&mut x, 0.0, DAY_S, &[], |_, _| {});
            black_box(x)
        })
    });
    // A day of pulses as PWM fires them: one every 400 s on each thruster in turn, 37 s long
    // (the 425-day run's mean), 3° off the nominal gimbal angle; the attitude part by RK4 at
    // 5 s and by the exponential integrator at 30 s (continuous extension every 5 s).
    let pulses: Vec<Firing> = (0..216)
        .map(|k| {
            let thruster = k % 4;
            let t_on = 100.0 + 400.0 * k as f64 + 0.37 * k as f64;
            Firing {
                thruster,
                t_on,
                t_off: t_on + 37.0,
                gamma: sc.truth.geometry.gamma_nominal[thruster] + 3f64.to_radians(),
                thrust: 0.02,
            }
        })
        .collect();
    for (name, method, step) in [
        ("truth/one_day_pulses_rk4_5s", AttitudeMethod::Rk4, 5.0),
        (
            "truth/one_day_pulses_exponential_30s",
            AttitudeMethod::Exponential,
            30.0,
        ),
    ] {
        let mut truth = (*sc.truth).clone();
        truth.attitude_method = method;
        truth.step = step;
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut x = x0;
                let mut n = 0usize;
                truth.propagate(&mut x, 0.0, DAY_S, &pulses, |_, _| n += 1);
                black_box((x, n))
            })
        });
    }
    let t = 12_345.0;
    let r = x0.r();
    c.bench_function("truth/perturbations_eval", |b| {
        b.iter(|| {
            let (sun, moon) = sc.truth.ephemeris.sun_moon(black_box(t));
            black_box(sc.truth.perturbations.eval(t, black_box(&r), &sun, &moon))
        })
    });
    let u = ThrustInput::default();
    c.bench_function("truth/vector_field_eval", |b| {
        b.iter(|| black_box(sc.truth.derivative(black_box(t), black_box(&x0.0), &u)))
    });
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = truth_day
}
criterion_main!(benches);

//! Truth-model benches: one simulated day with thrusters off, and one force-model evaluation.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_experiments::config::Config;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::truth::ThrustInput;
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

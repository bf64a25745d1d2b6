//! One simulated day in closed loop (truth + QP MPC + sequential PWM, metrics on), the unit
//! of a year-long run: 24 QPs, 24 quantizations and a day of multi-rate RK4 with its switch
//! times. Building the controller (DARE, condensed Hessian) is setup, outside the timing.

mod common;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use geokeep_controllers::weights::LengthUnit;
use geokeep_experiments::config::Config;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::linear::LinearModel;
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::{simulate, Protocol};
use std::hint::black_box;
use std::sync::Arc;

fn one_day(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop");
    for (name, unit) in [("km", LengthUnit::Kilometre), ("si", LengthUnit::Metre)] {
        let mut cfg = Config::builtin("paper").unwrap();
        cfg.controller.weights.position_unit = unit;
        cfg.quantizer.kind = QuantizerKind::Pwm;
        let cfg = cfg.check().unwrap();
        let sc = Scenario::new(&cfg, 3.0 * DAY_S);
        let linear = Arc::new(LinearModel::new(&sc.truth, cfg.controller.dt_s).unwrap());
        let bounds = sc.state_bounds(&linear, 3.0 * DAY_S);
        let protocol = Protocol {
            days: 1.0,
            scored_days: 1.0,
        };
        g.bench_function(format!("one_day_qp_mpc_pwm_{name}"), |b| {
            b.iter_batched(
                || {
                    let ctrl =
                        geokeep_controllers::registry::build(cfg.controller(), &linear, bounds)
                            .unwrap();
                    let q = geokeep_quantizers::build(cfg.quantizer(), &sc.truth.geometry).unwrap();
                    (ctrl, q, sc.loop_setup(&linear, protocol))
                },
                |(mut ctrl, mut q, setup)| {
                    let out = simulate(setup, ctrl.as_mut(), q.as_mut(), |_| {}).unwrap();
                    black_box(out.final_state)
                },
                BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = one_day
}
criterion_main!(benches);

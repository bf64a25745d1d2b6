//! The ground segment's two costs at a contact: one batch orbit determination over the default
//! 3-day, two-station arc (ranges and antenna angles every 900 s), and one 7-day plan of the
//! `ground-weekly` scenario flown on the ground's prediction (the MILP MPC with PWM, one
//! thruster at a time, a price on ignitions), the part that makes a ground-planned year cost
//! more than an on-board one.

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_estimators::od::{build, OdKind, OdProblem, Tracker, TrackingConfig};
use geokeep_experiments::config::Config;
use geokeep_experiments::run::build_grounded;
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{InitialStateConfig, IntegratorConfig, TruthModel};
use geokeep_sim::Protocol;
use nalgebra::Vector3;
use std::hint::black_box;
use std::sync::Arc;

mod common;

const ARC_S: f64 = 3.0 * 86_400.0;

fn bench(c: &mut Criterion) {
    let truth = Arc::new(
        TruthModel::at_epoch(
            "2017-01-01T00:00:00Z",
            ARC_S + 86_400.0,
            &PerturbationConfig::default(),
            &AttitudeLoopConfig::default(),
            &IntegratorConfig::default(),
        )
        .unwrap(),
    );
    let mut x = truth.initial_state(&InitialStateConfig::default());
    let tracking = TrackingConfig::default();
    let mut tracker = Tracker::new(&tracking, Arc::clone(&truth), 7);
    tracker.sample(0.0, &x.r(), &x.v());
    truth.propagate(&mut x, 0.0, ARC_S, &[], |t, s| {
        tracker.sample(t, &s.r(), &s.v())
    });
    let (guess_r, guess_v) = (
        x.r() + Vector3::new(500.0, -400.0, 300.0),
        x.v() + Vector3::new(-0.03, 0.04, 0.02),
    );
    let mut od = build(OdKind::Batch);
    let mut group = c.benchmark_group("ground");
    group.bench_function("batch_od_3_day_arc", |b| {
        b.iter(|| {
            let problem = OdProblem {
                truth: &truth,
                t_epoch: ARC_S,
                guess_r,
                guess_v,
                measurements: tracker.measurements(),
                firings: &[],
                tracking: &tracking,
            };
            black_box(od.determine(&problem).unwrap())
        })
    });
    // The contact at t = 0 of `ground-weekly` (no arc yet: the hand-over orbit) planning 7 days
    // (of the default 14), and the first hour flown on board.
    let toml = "[scenario]\nname = \"ground-weekly\"\n[ground]\nplan_days = 7\n";
    let cfg = Config::from_toml_str(toml, "<bench>")
        .unwrap()
        .check()
        .unwrap();
    let protocol = Protocol {
        days: 7.0,
        scored_days: 7.0,
    };
    group.sample_size(10);
    group.bench_function("plan_7_days_at_a_contact", |b| {
        b.iter(|| {
            let (mut grounded, _, _) = build_grounded(&cfg, protocol, Default::default()).unwrap();
            grounded.step_period().unwrap();
            black_box(grounded.uploads().len())
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = bench
}
criterion_main!(benches);

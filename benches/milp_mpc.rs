//! One MILP MPC step per back-end and binary horizon, on recorded closed-loop problems.
//!
//! The states and forecasts are recorded from the default MILP MPC (`bnb`, N_b = 6) in closed
//! loop on the paper's linear model for `RECORDED_STEPS` periods from the J2-equilibrium start;
//! each configuration then steps its own controller through them in order (cycling), so every
//! step is warm-started from its predecessor as in closed loop. Before criterion's estimates, a
//! first pass times every step once and prints the median, p99 and max step time, the median
//! and p99 nodes and the limit hits.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_controllers::controller::{Controller, StepContext};
use geokeep_controllers::milp_mpc::testing::{paper_milp_mpc, paper_models};
use geokeep_controllers::milp_mpc::{MilpBackend, MilpMpcConfig};
use geokeep_model::linear::{idx, LinearModel, StateVector};

/// Closed-loop periods recorded.
const RECORDED_STEPS: usize = 96;

struct Recorded {
    lin: std::sync::Arc<LinearModel>,
    steps: Vec<(f64, StateVector, Vec<StateVector>)>,
}

fn record() -> Recorded {
    let config = MilpMpcConfig::default();
    let n = config.horizon;
    let (truth, lin) = paper_models((RECORDED_STEPS + n + 48) as f64 * 3600.0 + 86_400.0);
    let mut mpc = paper_milp_mpc(&lin, &config);
    let mut x = StateVector::zeros();
    x[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(lin.r_bar);
    let mut steps = Vec::with_capacity(RECORDED_STEPS);
    for k in 0..RECORDED_STEPS {
        let t = k as f64 * lin.dt;
        let forcing = lin.forcing_horizon(&truth, t, n);
        let ctx = StepContext {
            t,
            x: &x,
            forcing: &forcing,
            operations: None,
        };
        if k == 0 {
            mpc.init(&ctx).unwrap();
        }
        let cmd = mpc.step(&ctx).unwrap();
        let next = lin.step(&x, &cmd.u, &forcing[0]);
        steps.push((t, x, forcing));
        x = next;
    }
    Recorded { lin, steps }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

fn bench(c: &mut Criterion) {
    let rec = record();
    let mut group = c.benchmark_group("milp_mpc_step");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1));
    let cases: Vec<(MilpBackend, usize)> = [1, 2, 3, 4, 6]
        .iter()
        .map(|&nb| (MilpBackend::Bnb, nb))
        .chain([1, 2, 3].iter().map(|&nb| (MilpBackend::Highs, nb)))
        .collect();
    for (backend, nb) in cases {
        let config = MilpMpcConfig {
            backend,
            binary_horizon: nb,
            ..MilpMpcConfig::default()
        };
        let mut mpc = paper_milp_mpc(&rec.lin, &config);
        let ctx = |i: usize| {
            let (t, x, f) = &rec.steps[i % rec.steps.len()];
            StepContext {
                t: *t,
                x,
                forcing: f,
                operations: None,
            }
        };
        mpc.init(&ctx(0)).unwrap();
        // First pass: every step once.
        let (mut times, mut nodes, mut hits) = (Vec::new(), Vec::new(), 0);
        for i in 0..rec.steps.len() {
            let cmd = mpc.step(&ctx(i)).unwrap();
            times.push(cmd.stats.solve_time.as_secs_f64() * 1e3);
            nodes.push(cmd.stats.nodes as f64);
            hits +=
                usize::from(cmd.status != geokeep_controllers::controller::SolveStatus::Optimal);
        }
        times.sort_by(f64::total_cmp);
        nodes.sort_by(f64::total_cmp);
        let name = format!("{}/nb{nb}", backend.as_str());
        eprintln!(
            "{name}: step median {:.2} ms, p99 {:.2} ms, max {:.2} ms; nodes median {:.0}, p99 {:.0}; \
             {hits} of {} steps on a limit",
            percentile(&times, 0.5),
            percentile(&times, 0.99),
            times.last().unwrap(),
            percentile(&nodes, 0.5),
            percentile(&nodes, 0.99),
            times.len()
        );
        let mut i = 0;
        group.bench_function(&name, |b| {
            b.iter(|| {
                let cmd = mpc.step(&ctx(i)).unwrap();
                i += 1;
                black_box(cmd)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Per-period schedule time of each quantizer on a fixed set of commands.
//!
//! 64 commands from a fixed splitmix64 stream, in the QP's box `0 ≤ u ≤ scale · f_max` with
//! scales cycling through light (0.03), moderate (0.2, 0.5) and saturating (1.0) loads and
//! a quarter of the thrusters off. Each criterion iteration schedules one period, cycling
//! through the set (the sigma-delta state evolves as it would in closed loop). A first pass
//! also times every command once per quantizer and prints the median and the max.
//! `milp-exact` runs with its default solver (the crate's branch and bound) and, as
//! `milp-exact-highs`, with HiGHS on the same commands.

mod common;

use geokeep_model::error::Checked;
use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, SpacecraftConfig};
use geokeep_quantizers::milp_exact::MilpExactSolver;
use geokeep_quantizers::{build, QuantizerConfig, QuantizerKind};

const DT: f64 = 3600.0;
const N_COMMANDS: usize = 64;

fn commands(f_max: f64) -> Vec<InputVector> {
    let mut state = 0x5EED_u64;
    let mut uniform = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..N_COMMANDS)
        .map(|k| {
            let scale = [0.03, 0.2, 0.5, 1.0][k % 4];
            let mut u = InputVector::zeros();
            for i in 0..4 {
                if uniform() < 0.25 {
                    continue;
                }
                u[2 * i] = uniform() * scale * f_max;
                u[2 * i + 1] = uniform() * scale * f_max;
            }
            u
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let geometry = Geometry::new(&SpacecraftConfig::default());
    let cmds = commands(geometry.f_max);
    let mut group = c.benchmark_group("quantizer_period");
    // Every quantizer with its defaults, and milp-exact once more with HiGHS as the solver.
    let mut highs = QuantizerConfig {
        kind: QuantizerKind::MilpExact,
        ..QuantizerConfig::default()
    };
    highs.milp_exact.solver = MilpExactSolver::Highs;
    let cases = QuantizerKind::ALL
        .map(|kind| {
            let cfg = QuantizerConfig {
                kind,
                ..QuantizerConfig::default()
            };
            (kind.as_str().to_string(), cfg)
        })
        .into_iter()
        .chain([("milp-exact-highs".to_string(), highs)]);
    for (name, cfg) in cases {
        let checked = Checked::new_ref(&cfg, "quantizer").expect("default configuration");
        let mut q = build(checked, &geometry).expect("default configuration");

        let mut times: Vec<f64> = cmds
            .iter()
            .enumerate()
            .map(|(k, u)| {
                let start = Instant::now();
                black_box(q.schedule(u, k as f64 * DT, DT).expect("valid command"));
                start.elapsed().as_secs_f64()
            })
            .collect();
        times.sort_by(|a, b| a.partial_cmp(b).unwrap());
        println!(
            "{name}: single pass over {N_COMMANDS} commands: median {:.2} µs, max {:.2} µs",
            1e6 * times[N_COMMANDS / 2],
            1e6 * times[N_COMMANDS - 1]
        );

        let mut k = 0usize;
        group.bench_function(name.as_str(), |b| {
            b.iter(|| {
                let u = &cmds[k % N_COMMANDS];
                let out = q
                    .schedule(black_box(u), k as f64 * DT, DT)
                    .expect("valid command");
                k += 1;
                black_box(out)
            })
        });
    }
    group.finish();
}

fn config() -> Criterion {
    common::criterion()
}

criterion_group! {
    name = benches;
    config = config();
    targets = bench
}
criterion_main!(benches);

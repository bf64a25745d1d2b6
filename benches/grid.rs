//! An 8-cell grid (continuous and PWM × R_torque ∈ {0, 10⁴} × two epochs, 10 simulated days
//! each) with one worker thread and with two: the speed-up of `grid run --jobs 2` over
//! `--jobs 1` is the ratio of the two times (the goal on two cores: ≥ 1.8). Each iteration
//! runs the whole grid into a fresh directory (cells, summaries, time series, firings, the
//! merged grid.csv and report), so nothing is resumed.

mod common;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use geokeep_experiments::grid::{merge, run_grid, Grid, GridSpec, Shard};
use std::path::Path;

const SPEC: &str = r#"
name = "speed-up"
days = 10
[axes]
"quantizer.kind" = ["continuous", "pwm"]
"controller.weights.r_torque" = [0.0, 1e4]
"scenario.epoch_utc" = ["2017-01-01T00:00:00Z", "2027-01-01T00:00:00Z"]
"#;

fn jobs(c: &mut Criterion) {
    let grid = Grid::resolve(
        GridSpec::from_toml_str(SPEC, Path::new("<bench>")).unwrap(),
        Path::new("."),
    )
    .unwrap();
    assert_eq!(grid.cells.len(), 8);
    let mut g = c.benchmark_group("grid");
    g.sample_size(10);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("eight_cells_10_days_jobs_{threads}"), |b| {
            b.iter_batched(
                || geokeep_experiments::scratch::tempdir().unwrap(),
                |dir| {
                    let ran = pool
                        .install(|| run_grid(&grid, dir.path(), Shard::All, &|_| {}))
                        .unwrap();
                    assert_eq!(ran.failed(), 0);
                    merge(dir.path()).unwrap();
                    dir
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
    targets = jobs
}
criterion_main!(benches);

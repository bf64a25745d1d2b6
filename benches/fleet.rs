//! A fleet's day against one satellite's: the `colocation` scenario (the `operations`
//! satellite, navigation in the loop, the MILP MPC with PWM) flown for one day, alone and as
//! fleets of 4 and 8 kept apart by e/i separation, every satellite's period stepped in
//! parallel. On 2 cores the fleet of 8 is at best 4 times the satellite alone; the ratio of the
//! medians is the fleet's overhead on top of that.

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_experiments::config::Config;
use geokeep_experiments::fleet::run_fleet;
use geokeep_sim::Protocol;
use std::hint::black_box;

mod common;

fn bench(c: &mut Criterion) {
    let protocol = Protocol {
        days: 1.0,
        scored_days: 1.0,
    };
    let mut group = c.benchmark_group("fleet");
    group.sample_size(10);
    for n in [1, 4, 8] {
        let toml = format!("[scenario]\nname = \"colocation\"\n[fleet]\ncount = {n}\n");
        let cfg = Config::from_toml_str(&toml, "<bench>")
            .unwrap()
            .check()
            .unwrap();
        group.bench_function(format!("colocation_day_{n}_satellites"), |b| {
            b.iter(|| {
                let (summary, _) = run_fleet(&cfg, protocol, |_| {}).unwrap();
                black_box(summary.fleet.map(|f| f.closest_approach_km))
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = common::criterion();
    targets = bench
}
criterion_main!(benches);

//! A fleet's day against one satellite's: the `colocation` scenario (the `operations`
//! satellite, navigation in the loop, the MILP MPC with PWM) flown for one day, alone and as
//! fleets of 4 and 8 kept apart by e/i separation, every satellite's period stepped in
//! parallel. On 2 cores the fleet of 8 is at best 4 times the satellite alone; the ratio of the
//! medians is the fleet's overhead on top of that. Then the price of coordination: the 8 again
//! with `strategy = "coordinated"`, and a pair whose targets are designed 4 km apart (below
//! the 5 km threshold, so that the keep-out rows bind) kept apart by e/i separation alone and
//! coordinated.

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
    let close_pair = |strategy: &str| {
        format!(
            "[scenario]\nname = \"colocation\"\n[fleet]\nstrategy = \"{strategy}\"\n\
             [[fleet.satellite]]\nname = \"a\"\ndelta_e = [1.0e-4, 0.0]\ndelta_i_deg = [0.0057, 0.0]\n\
             [[fleet.satellite]]\nname = \"b\"\ndelta_e = [1.95e-4, 0.0]\ndelta_i_deg = [0.01114, 0.0]\n"
        )
    };
    let mut cases: Vec<(String, String)> = [1, 4, 8]
        .iter()
        .map(|n| {
            (
                format!("colocation_day_{n}_satellites"),
                format!("[scenario]\nname = \"colocation\"\n[fleet]\ncount = {n}\n"),
            )
        })
        .collect();
    cases.push((
        "colocation_day_8_satellites_coordinated".into(),
        "[scenario]\nname = \"colocation\"\n[fleet]\ncount = 8\nstrategy = \"coordinated\"\n"
            .into(),
    ));
    for strategy in ["ei-separation", "coordinated"] {
        cases.push((format!("close_pair_day_{strategy}"), close_pair(strategy)));
    }
    for (name, toml) in cases {
        let cfg = Config::from_toml_str(&toml, "<bench>")
            .unwrap()
            .check()
            .unwrap();
        group.bench_function(name, |b| {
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

//! One MILP MPC step per back-end and binary horizon, on recorded closed-loop problems.
//!
//! The states and forecasts are recorded from the default MILP MPC (`bnb`, N_b = 6) in closed
//! loop on the paper's linear model for `RECORDED_STEPS` periods from the J2-equilibrium start;
//! each configuration then steps its own controller through them in order (cycling), so every
//! step is warm-started from its predecessor as in closed loop. Before criterion's estimates, a
//! first pass times every step once and prints the median, p99 and max step time, the median
//! and p99 nodes and the limit hits.
//!
//! Beside today's step (no operating rules), the default step with start-up binaries
//! (`bnb/nb6/ignitions`: a price per ignition of `IGNITION_COST` and at most
//! `MAX_IGNITIONS_PER_DAY` per thruster and day) replays the same recorded states; its burn
//! states follow its own commands (a thruster commanded in a period fires to its end, so
//! consecutive periods are one burn), restarting with the recording.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use geokeep_controllers::controller::{Command, Controller, StepContext};
use geokeep_controllers::milp_mpc::testing::{paper_milp_mpc, record_states};
use geokeep_controllers::milp_mpc::{MilpBackend, MilpMpcConfig};
use geokeep_model::constants::DAY_S;
use geokeep_model::linear::{LinearModel, StateVector};
use geokeep_model::operations::{BurnState, DwellRules, PlanningContext};
use geokeep_model::spacecraft::N_THRUSTERS;

/// Closed-loop periods recorded.
const RECORDED_STEPS: usize = 96;

struct Recorded {
    lin: std::sync::Arc<LinearModel>,
    steps: Vec<(f64, StateVector, Vec<StateVector>)>,
}

fn record() -> Recorded {
    let (lin, steps) = record_states(RECORDED_STEPS);
    Recorded { lin, steps }
}

/// The price of an ignition in the step with start-up binaries (cost units; the full cost of
/// a recorded step is of the order of 1 to 50, so it removes about half the ignitions).
const IGNITION_COST: f64 = 0.5;

/// The daily limit of the step with start-up binaries.
const MAX_IGNITIONS_PER_DAY: u32 = 3;

/// The burn states of a replay, following its commands.
struct Burns {
    burns: [BurnState; N_THRUSTERS],
    ignitions: usize,
}

impl Burns {
    fn new() -> Self {
        Self {
            burns: [BurnState::default(); N_THRUSTERS],
            ignitions: 0,
        }
    }

    fn context(&self, t: f64, n: usize) -> PlanningContext {
        PlanningContext {
            usable: vec![[1.0; N_THRUSTERS]; n],
            dwell: DwellRules {
                ignition_cost: IGNITION_COST,
                max_ignitions_per_day: MAX_IGNITIONS_PER_DAY,
                ..DwellRules::default()
            },
            burns: self.burns,
            day_start_s: (t / DAY_S).floor() * DAY_S,
        }
    }

    /// The state at `t + dt` after the period `[t, t + dt)` with command `cmd`.
    fn advance(&mut self, t: f64, dt: f64, cmd: &Command) {
        let day = |s: f64| (s / DAY_S).floor();
        for (i, b) in self.burns.iter_mut().enumerate() {
            if day(t + dt) != day(t) {
                b.ignitions_today = 0;
            }
            let fired = cmd.u[2 * i] > 0.0 || cmd.u[2 * i + 1] > 0.0;
            if fired && !b.on {
                b.burn_start_s = t;
                if day(t + dt) == day(t) {
                    b.ignitions_today += 1;
                }
                self.ignitions += 1;
            }
            if !fired && b.on {
                b.last_off_s = t;
            }
            b.on = fired;
        }
    }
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
    let cases: Vec<(MilpBackend, usize, bool)> = [1, 2, 3, 4, 6]
        .iter()
        .map(|&nb| (MilpBackend::Bnb, nb, false))
        .chain([(MilpBackend::Bnb, 6, true)])
        .chain([1, 2, 3].iter().map(|&nb| (MilpBackend::Highs, nb, false)))
        .collect();
    for (backend, nb, rules) in cases {
        let config = MilpMpcConfig {
            backend,
            binary_horizon: nb,
            ..MilpMpcConfig::default()
        };
        let mut mpc = paper_milp_mpc(&rec.lin, &config);
        let n = config.horizon;
        let len = rec.steps.len();
        let mut burns = Burns::new();
        // One step of the replay at recorded period i (the burn states follow the commands).
        let mut step = |mpc: &mut geokeep_controllers::milp_mpc::MilpMpc, i: usize| {
            let (t, x, f) = &rec.steps[i % len];
            if i % len == 0 {
                burns = Burns::new();
            }
            let ops = rules.then(|| burns.context(*t, n));
            let ctx = StepContext {
                t: *t,
                x,
                forcing: f,
                operations: ops.as_ref(),
                keep_out: None,
            };
            let cmd = mpc.step(&ctx).unwrap();
            burns.advance(*t, rec.lin.dt, &cmd);
            (cmd, burns.ignitions)
        };
        let (t0, x0, f0) = &rec.steps[0];
        mpc.init(&StepContext {
            t: *t0,
            x: x0,
            forcing: f0,
            operations: None,
            keep_out: None,
        })
        .unwrap();
        // First pass: every step once.
        let (mut times, mut nodes, mut hits, mut ignitions) = (Vec::new(), Vec::new(), 0, 0);
        for i in 0..len {
            let (cmd, ign) = step(&mut mpc, i);
            ignitions = ign;
            times.push(cmd.stats.solve_time.as_secs_f64() * 1e3);
            nodes.push(cmd.stats.nodes as f64);
            hits +=
                usize::from(cmd.status != geokeep_controllers::controller::SolveStatus::Optimal);
        }
        times.sort_by(f64::total_cmp);
        nodes.sort_by(f64::total_cmp);
        let name = if rules {
            format!("{}/nb{nb}/ignitions", backend.as_str())
        } else {
            format!("{}/nb{nb}", backend.as_str())
        };
        eprintln!(
            "{name}: step median {:.2} ms, p99 {:.2} ms, max {:.2} ms; nodes median {:.0}, p99 {:.0}; \
             {hits} of {} steps on a limit; {ignitions} ignitions applied",
            percentile(&times, 0.5),
            percentile(&times, 0.99),
            times.last().unwrap(),
            percentile(&nodes, 0.5),
            percentile(&nodes, 0.99),
            times.len()
        );
        let mut i = len;
        group.bench_function(&name, |b| {
            b.iter(|| {
                let cmd = step(&mut mpc, i);
                i += 1;
                black_box(cmd)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

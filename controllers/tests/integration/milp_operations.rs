//! The MILP MPC with the operating rules of real thrusters (usable fractions, start-up
//! binaries, the price of an ignition, the daily limit and the dwell times) on recorded
//! closed-loop states of the paper's linear model, on both back-ends.

use geokeep_controllers::controller::{Controller, SolveStatus, StepContext};
use geokeep_controllers::milp_mpc::operations::PlanRules;
use geokeep_controllers::milp_mpc::testing::{paper_milp_mpc, record_states};
use geokeep_controllers::milp_mpc::{MilpBackend, MilpMpc, MilpMpcConfig, MilpOutcome};
use geokeep_model::constants::DAY_S;
use geokeep_model::linear::{LinearModel, StateVector, NU};
use geokeep_model::operations::{BurnState, DwellRules, PlanningContext};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::bnb::{AssignmentRules, Choice};
use std::sync::{Arc, OnceLock};

/// Recorded periods.
const STEPS: usize = 48;
const DT: f64 = 3600.0;

struct Recording {
    lin: Arc<LinearModel>,
    /// (t, x, forecast) of each period.
    steps: Vec<(f64, StateVector, Vec<StateVector>)>,
}

/// `STEPS` periods of the default MILP MPC in closed loop on the linear model from the J2
/// equilibrium (recorded once).
fn recording() -> &'static Recording {
    static REC: OnceLock<Recording> = OnceLock::new();
    REC.get_or_init(|| {
        let (lin, steps) = record_states(STEPS);
        Recording { lin, steps }
    })
}

fn config(backend: MilpBackend, nb: usize) -> MilpMpcConfig {
    MilpMpcConfig {
        backend,
        binary_horizon: nb,
        time_limit_s: 30.0,
        node_limit: 20_000,
        ..MilpMpcConfig::default()
    }
}

/// One step of `mpc` at recorded period `i` with `ops`.
fn step(mpc: &mut MilpMpc, i: usize, ops: Option<&PlanningContext>) -> MilpOutcome {
    let (t, x, f) = &recording().steps[i];
    let ctx = StepContext {
        t: *t,
        x,
        forcing: f,
        operations: ops,
        keep_out: None,
    };
    let cmd = mpc.step(&ctx).unwrap();
    assert!(
        matches!(cmd.status, SolveStatus::Optimal | SolveStatus::TimeLimit),
        "{:?}",
        cmd.status
    );
    mpc.last_outcome().unwrap().clone()
}

/// A fresh controller's step at recorded period `i`.
fn fresh_step(c: &MilpMpcConfig, i: usize, ops: Option<&PlanningContext>) -> MilpOutcome {
    let rec = recording();
    let mut mpc = paper_milp_mpc(&rec.lin, c);
    step(&mut mpc, i, ops)
}

/// The rules of recorded period `i` for `ops` (as the controller derives them).
fn rules(i: usize, ops: &PlanningContext, c: &MilpMpcConfig) -> PlanRules {
    PlanRules::new(ops, recording().steps[i].0, DT, c.horizon, c.binary_horizon)
}

fn context(dwell: DwellRules) -> PlanningContext {
    PlanningContext {
        dwell,
        ..PlanningContext::unrestricted(15)
    }
}

/// The largest input of thruster `i` at step `k` of the plan.
fn thrust(o: &MilpOutcome, k: usize, i: usize) -> f64 {
    let x = o.x.as_ref().unwrap();
    x[NU * k + 2 * i].max(x[NU * k + 2 * i + 1])
}

/// The first recorded period whose plan (no rules) fires a thruster in step 0, with it.
fn a_firing_period(c: &MilpMpcConfig, from: usize) -> (usize, usize) {
    (from..STEPS)
        .find_map(|i| match fresh_step(c, i, None).choices[0] {
            Choice::Only(j) => Some((i, j)),
            _ => None,
        })
        .expect("a firing period")
}

fn total_ignitions(r: &PlanRules, o: &MilpOutcome) -> u32 {
    r.ignitions(&o.choices).iter().sum()
}

#[test]
fn without_operations_and_with_unrestricted_ones_every_plan_is_identical() {
    let rec = recording();
    for (backend, nb, steps) in [(MilpBackend::Bnb, 6, STEPS), (MilpBackend::Highs, 2, 12)] {
        let c = config(backend, nb);
        let (mut a, mut b) = (paper_milp_mpc(&rec.lin, &c), paper_milp_mpc(&rec.lin, &c));
        let free = PlanningContext::unrestricted(15);
        for i in 0..steps {
            let oa = step(&mut a, i, None);
            let ob = step(&mut b, i, Some(&free));
            assert_eq!(oa.x, ob.x, "{backend:?} step {i}");
            assert_eq!(oa.objective.to_bits(), ob.objective.to_bits());
            assert_eq!(
                (oa.nodes, oa.status, &oa.choices),
                (ob.nodes, ob.status, &ob.choices)
            );
            assert_eq!(ob.rule_cost, 0.0);
        }
    }
}

#[test]
fn a_price_on_ignitions_plans_fewer_and_is_part_of_the_reported_objective() {
    let c = config(MilpBackend::Bnb, 6);
    let (mut cheap, mut priced) = (0, 0);
    let ops0 = context(DwellRules::default());
    for i in (0..STEPS).step_by(3) {
        let r0 = rules(i, &ops0, &c);
        let free = fresh_step(&c, i, Some(&ops0));
        let n0 = total_ignitions(&r0, &free);
        // A price of the order of the full cost: an ignition has to pay for itself.
        let cost = 0.05 * (free.objective + fresh_offset(&c, i)).abs();
        let ops = context(DwellRules {
            ignition_cost: cost,
            ..DwellRules::default()
        });
        let r = rules(i, &ops, &c);
        let mut mpc = paper_milp_mpc(&recording().lin, &c);
        let o = step(&mut mpc, i, Some(&ops));
        let n = total_ignitions(&r, &o);
        let qp = mpc.last_problem().objective(o.x.as_ref().unwrap());
        let want = qp + cost * f64::from(n);
        eprintln!(
            "period {i}: {n0} ignitions free, {n} at {cost:.3e} each; objective {:.9e} = QP \
             {qp:.9e} + {:.3e}",
            o.objective, o.rule_cost
        );
        assert!(
            (o.objective - want).abs() <= 1e-9 * want.abs().max(cost),
            "{} against {want}",
            o.objective
        );
        assert_eq!(o.rule_cost, cost * f64::from(n));
        assert!(n <= n0, "period {i}: {n} > {n0}");
        // The gap is on the full cost, the price included.
        assert!(o.gap <= c.mip_rel_gap + 1e-12, "{}", o.gap);
        cheap += n0;
        priced += n;
    }
    eprintln!("ignitions planned: {cheap} free, {priced} priced");
    assert!(priced < cheap, "{priced} of {cheap}");
}

/// The full-cost constant of recorded period `i`.
fn fresh_offset(c: &MilpMpcConfig, i: usize) -> f64 {
    let rec = recording();
    let mut mpc = paper_milp_mpc(&rec.lin, c);
    step(&mut mpc, i, None);
    mpc.objective_offset()
}

#[test]
fn an_unusable_thruster_never_fires_in_the_plan() {
    for backend in [MilpBackend::Bnb, MilpBackend::Highs] {
        let c = config(backend, if backend == MilpBackend::Bnb { 6 } else { 3 });
        let (i, j) = a_firing_period(&c, 0);
        let mut ops = context(DwellRules {
            ignition_cost: 1e-3,
            ..DwellRules::default()
        });
        for u in &mut ops.usable {
            u[j] = 0.0;
        }
        // Usable fractions alone (no dwell rule), then with the start-up binaries.
        for ops in [
            PlanningContext {
                dwell: DwellRules::default(),
                ..ops.clone()
            },
            ops,
        ] {
            let o = fresh_step(&c, i, Some(&ops));
            for k in 0..c.horizon {
                assert_eq!(
                    thrust(&o, k, j),
                    0.0,
                    "{backend:?}: thruster {j} at step {k}"
                );
            }
            assert!(o.choices.iter().all(|&ch| ch != Choice::Only(j)));
            // Half usable: at most half the thrust.
            let mut half = ops.clone();
            for u in &mut half.usable {
                u[j] = 0.5;
            }
            let o = fresh_step(&c, i, Some(&half));
            let f_max = recording().lin.geometry.f_max;
            for k in 0..c.horizon {
                assert!(thrust(&o, k, j) <= 0.5 * f_max * (1.0 + 1e-9));
            }
        }
    }
}

#[test]
fn a_burn_in_progress_short_of_its_minimum_stays_on() {
    for backend in [MilpBackend::Bnb, MilpBackend::Highs] {
        let c = config(backend, if backend == MilpBackend::Bnb { 6 } else { 3 });
        // A period whose free plan fires thruster j first: keep another one, j2, on.
        let (i, j) = a_firing_period(&c, 0);
        let j2 = (j + 1) % N_THRUSTERS;
        let t = recording().steps[i].0;
        let mut ops = context(DwellRules {
            min_on_time_s: 7200.0,
            ..DwellRules::default()
        });
        ops.burns[j2] = BurnState {
            on: true,
            burn_start_s: t - 600.0,
            last_off_s: t - 5000.0,
            ignitions_today: 1,
        };
        let o = fresh_step(&c, i, Some(&ops));
        eprintln!("{backend:?}: period {i}, thruster {j2} on: {:?}", o.choices);
        // On 600 s of 7200 s: steps 0 (t) and 1 (t + 3600 s < t + 6600 s) stay on.
        assert_eq!(o.choices[0], Choice::Only(j2));
        assert_eq!(o.choices[1], Choice::Only(j2));
        for k in 0..2 {
            for other in (0..N_THRUSTERS).filter(|&m| m != j2) {
                assert_eq!(thrust(&o, k, other), 0.0);
            }
        }
        // Past its minimum, it may stop at once.
        ops.burns[j2].burn_start_s = t - 7200.0;
        let o = fresh_step(&c, i, Some(&ops));
        assert_eq!(o.choices[0], Choice::Only(j), "{:?}", o.choices);
    }
}

#[test]
fn a_thruster_that_just_stopped_is_not_restarted_within_its_minimum_pause() {
    for backend in [MilpBackend::Bnb, MilpBackend::Highs] {
        let c = config(backend, if backend == MilpBackend::Bnb { 6 } else { 3 });
        let (i, j) = a_firing_period(&c, 0);
        let t = recording().steps[i].0;
        let mut ops = context(DwellRules {
            min_off_time_s: 3.0 * 3600.0,
            ..DwellRules::default()
        });
        // Thruster j stopped 600 s ago: no start before t + 10 200 s, i.e. in steps 0 to 2.
        ops.burns[j] = BurnState {
            on: false,
            burn_start_s: t - 4200.0,
            last_off_s: t - 600.0,
            ignitions_today: 1,
        };
        let o = fresh_step(&c, i, Some(&ops));
        eprintln!(
            "{backend:?}: period {i}, thruster {j} paused: {:?}",
            o.choices
        );
        for k in 0..3 {
            assert_eq!(thrust(&o, k, j), 0.0, "step {k}");
            assert_ne!(o.choices[k], Choice::Only(j));
        }
        // Every planned pause is at least D = 3 periods (the rules accept the plan).
        let r = rules(i, &ops, &c);
        assert!(r.cost(&o.choices).is_some(), "{:?}", o.choices);
    }
}

#[test]
fn the_daily_ignition_limit_counts_todays_ignitions_and_restarts_with_the_day() {
    for backend in [MilpBackend::Bnb, MilpBackend::Highs] {
        let c = config(backend, if backend == MilpBackend::Bnb { 6 } else { 3 });
        let (i, j) = a_firing_period(&c, 0);
        let t = recording().steps[i].0;
        let mut ops = context(DwellRules {
            max_ignitions_per_day: 3,
            ..DwellRules::default()
        });
        // Thruster j has used its three ignitions of the day, which ends after step 1.
        ops.day_start_s = t + 2.0 * 3600.0 - DAY_S;
        ops.burns[j].ignitions_today = 3;
        let o = fresh_step(&c, i, Some(&ops));
        eprintln!(
            "{backend:?}: period {i}, thruster {j} at its limit: {:?}",
            o.choices
        );
        for k in 0..2 {
            assert_eq!(thrust(&o, k, j), 0.0, "step {k}");
        }
        let r = rules(i, &ops, &c);
        assert_eq!(r.day[..3], [0, 0, 1]);
        assert!(r.cost(&o.choices).is_some());
        // The next day counts afresh: with one of three used, the plan is as without a limit
        // whenever that plan starts thruster j at most twice today.
        ops.burns[j].ignitions_today = 1;
        let o = fresh_step(&c, i, Some(&ops));
        let r = rules(i, &ops, &c);
        assert!(r.cost(&o.choices).is_some());
        let per_day = |ch: &[Choice], day: usize| {
            let mut prev = false;
            let mut n = 0;
            for (k, &cc) in ch.iter().enumerate() {
                let on = cc == Choice::Only(j);
                n += usize::from(on && !prev && r.day[k] == day);
                prev = on;
            }
            n
        };
        assert!(per_day(&o.choices, 0) < 3);
        assert!(per_day(&o.choices, 1) <= 3);
    }
}

#[test]
fn both_back_ends_keep_the_same_rules_on_recorded_problems() {
    let dwell = DwellRules {
        min_on_time_s: 5400.0,
        min_off_time_s: 7200.0,
        max_ignitions_per_day: 3,
        ignition_cost: 0.0,
    };
    let (cb, ch) = (config(MilpBackend::Bnb, 4), config(MilpBackend::Highs, 4));
    let mut agree = 0;
    let mut checked = 0;
    for i in (1..STEPS).step_by(7) {
        let mut ops = context(dwell);
        let t = recording().steps[i].0;
        // Thruster 1 just stopped, thruster 2 is 1800 s into a burn.
        ops.burns[0] = BurnState {
            on: false,
            burn_start_s: t - 5000.0,
            last_off_s: t - 1000.0,
            ignitions_today: 2,
        };
        ops.burns[2] = BurnState {
            on: true,
            burn_start_s: t - 1800.0,
            last_off_s: t - 20_000.0,
            ignitions_today: 1,
        };
        for priced in [0.0, 1.0] {
            ops.dwell.ignition_cost = priced * 0.05 * fresh_offset(&cb, i).abs();
            let r = rules(i, &ops, &cb);
            let ob = fresh_step(&cb, i, Some(&ops));
            let oh = fresh_step(&ch, i, Some(&ops));
            for (name, o) in [("bnb", &ob), ("highs", &oh)] {
                assert!(
                    r.cost(&o.choices).is_some(),
                    "{name}, period {i}: {:?}",
                    o.choices
                );
                // Every thruster fires only where committed.
                for k in 0..r.nb {
                    for m in 0..N_THRUSTERS {
                        if thrust(o, k, m) > 1e-9 {
                            assert_eq!(o.choices[k], Choice::Only(m), "{name} step {k}");
                        }
                    }
                }
                assert_eq!(o.choices[0], Choice::Only(2), "{name}");
            }
            let (nb_, nh) = (total_ignitions(&r, &ob), total_ignitions(&r, &oh));
            eprintln!(
                "period {i}, price {:.2e}: bnb {:?} ({nb_} ignitions), highs {:?} ({nh})",
                ops.dwell.ignition_cost, ob.choices, oh.choices
            );
            agree += usize::from(nb_ == nh);
            checked += 1;
        }
    }
    eprintln!("ignition counts agree on {agree} of {checked}");
    assert!(2 * agree >= checked, "{agree} of {checked}");
}

/// In closed loop on the recorded states, with the burn states following the committed
/// thruster of each period's first step, the shifted previous plan (the warm start) is kept or
/// dropped without a failure, and the applied burns keep every rule across periods.
#[test]
fn in_closed_loop_the_applied_burns_keep_the_rules_and_the_warm_start_never_fails() {
    let dwell = DwellRules {
        min_on_time_s: 5400.0,
        min_off_time_s: 7200.0,
        max_ignitions_per_day: 3,
        ignition_cost: 0.5,
    };
    for (backend, nb, steps) in [(MilpBackend::Bnb, 6, STEPS), (MilpBackend::Highs, 3, 16)] {
        let c = config(backend, nb);
        let rec = recording();
        let mut mpc = paper_milp_mpc(&rec.lin, &c);
        let mut burns = [BurnState::default(); N_THRUSTERS];
        // The committed thruster of every period.
        let mut applied: Vec<Option<usize>> = Vec::new();
        for i in 0..steps {
            let t = rec.steps[i].0;
            let ops = PlanningContext {
                burns,
                day_start_s: (t / DAY_S).floor() * DAY_S,
                ..context(dwell)
            };
            let o = step(&mut mpc, i, Some(&ops));
            let on = match o.choices[0] {
                Choice::Only(j) => Some(j),
                _ => None,
            };
            applied.push(on);
            for (j, b) in burns.iter_mut().enumerate() {
                if ((t + DT) / DAY_S).floor() != (t / DAY_S).floor() {
                    b.ignitions_today = 0;
                }
                let fires = on == Some(j);
                if fires && !b.on {
                    b.burn_start_s = t;
                    b.ignitions_today += 1;
                }
                if !fires && b.on {
                    b.last_off_s = t;
                }
                b.on = fires;
            }
        }
        assert_eq!(mpc.fallbacks(), 0);
        eprintln!("{backend:?}: applied {applied:?}");
        for j in 0..N_THRUSTERS {
            let runs: Vec<(usize, bool)> = applied
                .chunk_by(|a, b| (*a == Some(j)) == (*b == Some(j)))
                .scan(0, |start, run| {
                    let s = *start;
                    *start += run.len();
                    Some((s, run[0] == Some(j)))
                })
                .collect();
            for w in runs.windows(3) {
                let len = w[2].0 - w[1].0;
                if w[1].1 {
                    assert!(
                        len >= 2,
                        "thruster {j}: a burn of {len} period(s) at {}",
                        w[1].0
                    );
                } else {
                    assert!(
                        len >= 2,
                        "thruster {j}: a pause of {len} period(s) at {}",
                        w[1].0
                    );
                }
            }
            let starts = runs.iter().filter(|r| r.1).map(|r| r.0);
            let mut per_day = std::collections::BTreeMap::<usize, u32>::new();
            for s in starts {
                *per_day.entry(s * 3600 / 86_400).or_default() += 1;
            }
            assert!(
                per_day.values().all(|&n| n <= 3),
                "thruster {j}: {per_day:?}"
            );
        }
    }
}

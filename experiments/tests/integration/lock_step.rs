//! Closed loops owned by a type (`geokeep_sim::ClosedLoop`): several loops stepped in lock-step
//! give each one's output bit for bit as when it runs alone; a planner replaced between two
//! periods; the errors of a loop asked for too much.

use geokeep_controllers::registry::ControllerKind;
use geokeep_experiments::config::Config;
use geokeep_experiments::run::{build_loop, BuiltLoop, Parts};
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::{Protocol, RunOutput, SimulationError};

const TWO_DAYS: Protocol = Protocol {
    days: 2.0,
    scored_days: 1.5,
};

fn built(cfg: &Config) -> BuiltLoop<'static> {
    build_loop(&cfg.clone().check().unwrap(), TWO_DAYS, Parts::default()).unwrap()
}

/// The paper's QP MPC with PWM, and the LQR with sigma-delta on the `realistic` scenario (its
/// epoch, station, J2,2 and Earth of date): two loops that share nothing but the code.
fn two_configs() -> [Config; 2] {
    let mut a = Config::builtin("paper").unwrap();
    a.quantizer.kind = QuantizerKind::Pwm;
    let mut b = Config::builtin("realistic").unwrap();
    b.controller.kind = ControllerKind::Lqr;
    b.quantizer.kind = QuantizerKind::SigmaDelta;
    [a, b]
}

/// Every output of a run that does not depend on the wall clock, as bytes.
fn fingerprint(out: &RunOutput) -> Vec<u8> {
    let mut bytes = Vec::new();
    geokeep_sim::timeseries::write(&mut bytes, &out.periods).unwrap();
    geokeep_sim::firings::write(&mut bytes, &out.firings).unwrap();
    let mut m = out.metrics.summary();
    // Wall-clock figures.
    m.solver.median_solve_us = 0.0;
    m.solver.p99_solve_us = 0.0;
    m.solver.max_solve_us = 0.0;
    m.quantizer_stats.median_time_us = 0.0;
    bytes.extend(format!("{m:?}{:?}{:?}", out.operations, out.navigation).bytes());
    bytes.extend(
        out.final_state
            .0
            .iter()
            .flat_map(|v| v.to_bits().to_le_bytes()),
    );
    bytes
}

#[test]
fn two_loops_in_lock_step_give_each_ones_output_alone() {
    let configs = two_configs();
    let alone: Vec<Vec<u8>> = configs
        .iter()
        .map(|c| fingerprint(&built(c).closed_loop.run(|_| {}).unwrap()))
        .collect();
    let mut loops: Vec<_> = configs.iter().map(|c| built(c).closed_loop).collect();
    let mut periods = 0;
    while loops.iter().any(|l| !l.is_done()) {
        for l in &mut loops {
            let t = l.clock().t();
            let report = l.step_period().unwrap();
            assert_eq!(report.record.t_s, t);
            assert_eq!(l.clock().t(), t + l.clock().dt);
            assert_eq!(l.plan().unwrap().u, report.command.u);
        }
        periods += 1;
    }
    assert_eq!(periods, 48);
    for (mut l, a) in loops.into_iter().zip(&alone) {
        assert!(l
            .step_period()
            .is_err_and(|e| matches!(e, SimulationError::Finished(_))));
        assert!(
            fingerprint(&l.finish()) == *a,
            "lock-step output differs from the run alone"
        );
    }
}

#[test]
fn a_fresh_lqr_put_in_mid_run_changes_nothing() {
    // The LQR's command depends on the state alone, so a new one in its place after a day
    // must give the same run.
    let mut cfg = Config::builtin("paper").unwrap();
    cfg.controller.kind = ControllerKind::Lqr;
    let alone = fingerprint(&built(&cfg).closed_loop.run(|_| {}).unwrap());
    let mut b = built(&cfg);
    for _ in 0..24 {
        b.closed_loop.step_period().unwrap();
    }
    let fresh = built(&cfg);
    let BuiltLoop { closed_loop, .. } = fresh;
    let replacement = closed_loop.into_roles().0;
    b.closed_loop.set_controller(replacement).unwrap();
    assert!(fingerprint(&b.closed_loop.run(|_| {}).unwrap()) == alone);
}

#[test]
fn a_planner_whose_horizon_the_forecast_does_not_hold_is_refused() {
    let mut cfg = Config::builtin("paper").unwrap();
    cfg.controller.kind = ControllerKind::Lqr;
    let mut lqr = built(&cfg);
    let mpc = built(&Config::builtin("paper").unwrap());
    let err = lqr
        .closed_loop
        .set_controller(mpc.closed_loop.into_roles().0)
        .unwrap_err();
    assert!(
        matches!(
            err,
            SimulationError::Horizon {
                needed: 15,
                available: 1,
                ..
            }
        ),
        "{err}"
    );
}

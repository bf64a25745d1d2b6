//! The stage-wise (Riccati) back-end on the QPs recorded from the paper's MPC in closed loop:
//! the same optimum as the dense active set at every horizon of the benches, and the MPC's
//! stage-wise form is the condensed QP it solves.

use geokeep_controllers::qp_mpc::testing::{closed_loop_stage, record_closed_loop};
use geokeep_controllers::qp_mpc::QpMpcConfig;
use geokeep_qp::{
    ActiveSetSettings, QpSolver, QpStatus, SoftBoundSolver, StagewiseSettings, StagewiseSolver,
};

#[test]
fn the_stagewise_form_condenses_to_the_mpc_qp() {
    for config in [
        QpMpcConfig::default(),
        QpMpcConfig {
            horizon: 6,
            inclination_horizon: Some(3),
            gimbal_limits_deg: Some([20.0, 40.0]),
            ..QpMpcConfig::default()
        },
    ] {
        let stage = closed_loop_stage(&config);
        let recorded = record_closed_loop(2, &config);
        let twin = stage.condensed(None);
        let p = &recorded[0];
        let scale = p.h.amax();
        assert!((&twin.h - &p.h).amax() <= 1e-12 * scale, "H differs");
        assert!((&twin.a - &p.a).amax() <= 1e-12 * p.a.amax(), "A differs");
    }
}

#[test]
fn the_riccati_back_end_finds_the_active_sets_optimum_at_every_horizon() {
    for (n, count) in [(5, 8), (15, 12), (30, 6), (60, 4), (120, 2)] {
        let config = QpMpcConfig {
            horizon: n,
            ..QpMpcConfig::default()
        };
        let problems = record_closed_loop(count, &config);
        let stage = closed_loop_stage(&config);
        let mut ipm = StagewiseSolver::new(&stage, StagewiseSettings::default()).unwrap();
        let mut dense = SoftBoundSolver::new(&problems[0], ActiveSetSettings::default()).unwrap();
        let mut worst: f64 = 0.0;
        let mut iterations = 0;
        for p in &problems {
            let a = dense.solve(&p.data).unwrap();
            let b = ipm.solve(&p.data).unwrap();
            assert_eq!(a.status, QpStatus::Optimal);
            assert_eq!(b.status, QpStatus::Optimal, "N = {n}");
            let rel = (a.objective - b.objective).abs() / a.objective.abs().max(1e-300);

            worst = worst.max(rel);
            iterations += b.iterations;
            // Its objective is the condensed QP's at its point.
            let direct = p.objective(&b.x);
            assert!((direct - b.objective).abs() <= 1e-9 * direct.abs().max(1.0));
        }
        eprintln!(
            "N = {n}: worst relative objective gap {worst:.1e}, {:.1} iterations",
            iterations as f64 / problems.len() as f64
        );
        assert!(worst <= 1e-8, "N = {n}: {worst:e}");
    }
}

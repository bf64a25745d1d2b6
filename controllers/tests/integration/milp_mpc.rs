//! The MILP MPC's branch and bound against exhaustive enumeration, and the controller in
//! closed loop on the linear model.

use geokeep_controllers::controller::{ControllerError, SolveStatus};
use geokeep_controllers::linear_loop::run_on_linear_model;
use geokeep_controllers::milp_mpc::testing::{paper_milp_mpc, paper_models, record_closed_loop};
use geokeep_controllers::milp_mpc::{step_group, MilpMpcConfig};
use geokeep_model::linear::{idx, StateVector};
use geokeep_qp::bnb::{apply_choices, BnbSettings, BnbStatus, BranchAndBound, Choice};
use geokeep_qp::{
    ActiveSetSettings, ActiveSetSolver, ClarabelSettings, ClarabelSolver, QpProblem, QpSolver,
};

/// The best objective over all 5^nb assignments of the binary steps, by the active set (cold)
/// and by Clarabel, with the assignment.
fn enumerate(p: &QpProblem, nb: usize) -> (f64, f64, Vec<Choice>) {
    let groups: Vec<_> = (0..nb).map(step_group).collect();
    let mut active = ActiveSetSolver::new(
        p,
        ActiveSetSettings {
            warm_start: false,
            ..ActiveSetSettings::default()
        },
    )
    .unwrap();
    let mut ipm = ClarabelSolver::new(p, ClarabelSettings::default()).unwrap();
    let mut node = p.data.clone();
    let (mut best_as, mut best_ipm, mut arg) = (f64::INFINITY, f64::INFINITY, Vec::new());
    for code in 0..5usize.pow(nb as u32) {
        let choices: Vec<Choice> = (0..nb)
            .map(|k| match (code / 5usize.pow(k as u32)) % 5 {
                4 => Choice::Off,
                i => Choice::Only(i),
            })
            .collect();
        apply_choices(&mut node, &p.data, &groups, &choices);
        let a = active.solve(&node).unwrap();
        assert!(a.status.is_solved(), "{:?} for {choices:?}", a.status);
        let b = ipm.solve(&node).unwrap();
        assert!(b.status.is_solved(), "{:?} for {choices:?}", b.status);
        if a.objective < best_as {
            best_as = a.objective;
            arg = choices;
        }
        best_ipm = best_ipm.min(b.objective);
    }
    (best_as, best_ipm, arg)
}

#[test]
fn branch_and_bound_equals_enumeration_on_recorded_problems() {
    for nb in 1..=3 {
        let config = MilpMpcConfig {
            binary_horizon: nb,
            ..MilpMpcConfig::default()
        };
        let recorded = record_closed_loop(24, &config);
        let f_max = 0.1;
        let mut worst_as = 0.0f64;
        let mut worst_ipm = 0.0f64;
        let mut nodes = Vec::new();
        for r in recorded.iter().skip(2).step_by(5) {
            let p = &r.problem;
            let groups = (0..nb).map(step_group).collect();
            let mut bnb = BranchAndBound::new(
                p,
                groups,
                BnbSettings {
                    rel_gap: 0.0,
                    node_limit: usize::MAX,
                    time_limit: None,
                    warm_start: false,
                    on_tol: 1e-7 * f_max,
                },
            )
            .unwrap();
            let res = bnb.solve(&p.data, r.offset, None).unwrap();
            assert_eq!(res.status, BnbStatus::Optimal);
            assert_eq!(res.failed_qps, 0);
            let (e_as, e_ipm, arg) = enumerate(p, nb);
            let scale = (e_as + r.offset).abs().max(e_as.abs());
            let rel_as = (res.objective - e_as).abs() / scale;
            let rel_ipm = (res.objective - e_ipm).abs() / scale;
            worst_as = worst_as.max(rel_as);
            worst_ipm = worst_ipm.max(rel_ipm);
            nodes.push(res.nodes);
            // The plan fires at most one thruster per binary step.
            let x = res.x.as_ref().unwrap();
            for k in 0..nb {
                let (_, count) = bnb.firing(x, k);
                assert!(count <= 1, "step {k} fires {count} thrusters");
            }
            eprintln!(
                "Nb = {nb}: bnb {:.12e} in {} nodes, enumeration {:.12e} ({arg:?}, bnb {:?}), \
                 Clarabel {:.12e}",
                res.objective, res.nodes, e_as, res.choices, e_ipm
            );
            assert!(rel_as <= 1e-9, "Nb = {nb}: {rel_as:e}");
            assert!(rel_ipm <= 1e-9, "Nb = {nb}: Clarabel {rel_ipm:e}");
        }
        eprintln!(
            "Nb = {nb}: worst relative difference to enumeration: active set {worst_as:.1e}, \
             Clarabel {worst_ipm:.1e}; nodes {nodes:?}"
        );
        // Pruning works: fewer nodes than a full 4-ary tree.
        let full: usize = (0..=nb).map(|d| 4usize.pow(d as u32)).sum();
        assert!(
            nodes.iter().all(|&n| n <= full),
            "{nodes:?} (full tree {full})"
        );
    }
}

#[test]
fn closed_loop_fires_one_thruster_at_a_time_and_counts_limits() {
    let days = 3.0;
    let (truth, lin) = paper_models((days + 2.0) * 86_400.0);
    let steps = (days * 24.0) as usize;
    let mut x0 = StateVector::zeros();
    x0[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(lin.r_bar);
    let run = |config: &MilpMpcConfig| {
        let mut mpc = paper_milp_mpc(&lin, config);
        let mut statuses = Vec::new();
        let mut worst_lon = 0.0f64;
        run_on_linear_model(&mut mpc, &lin, &truth, x0, steps, |_, _, x, cmd| {
            let firing = (0..4)
                .filter(|&i| cmd.u[2 * i] > 0.0 || cmd.u[2 * i + 1] > 0.0)
                .count();
            assert!(firing <= 1, "{firing} thrusters commanded: {:?}", cmd.u);
            assert!(cmd
                .u
                .iter()
                .all(|&v| (0.0..=lin.geometry.f_max).contains(&v)));
            statuses.push(cmd.status);
            worst_lon = worst_lon.max(x[idx::DR + 1].abs());
            Ok::<(), ControllerError>(())
        })
        .unwrap();
        (statuses, worst_lon, mpc.limit_hits(), mpc.fallbacks())
    };
    let window = geokeep_controllers::mpc::StateBounds::paper(lin.r_bar).along_track_m;

    // On the linear model with the sampled windows as bounds, a binary horizon of 6 steps
    // keeps the longitude window (shorter ones plan on the hull's simultaneous firings they
    // will not get, and overshoot it by 10-30 %).
    let long = MilpMpcConfig {
        binary_horizon: 6,
        ..MilpMpcConfig::default()
    };
    let (statuses, worst_lon, hits, _) = run(&long);
    let limited = statuses
        .iter()
        .filter(|&&s| s != SolveStatus::Optimal)
        .count();
    eprintln!(
        "Nb = 6: {limited} of {steps} steps not optimal, worst |δr_y| {worst_lon:.1} m of \
         {window:.1} m"
    );
    assert_eq!(hits as usize, limited);
    assert!(worst_lon <= window * 1.001, "{worst_lon} m");

    // A node limit of one: the root alone is searched; with the shifted previous plan as
    // incumbent the step ends on the limit with that incumbent.
    let tight = MilpMpcConfig {
        node_limit: 1,
        ..MilpMpcConfig::default()
    };
    let (statuses, _, hits, fallbacks) = run(&tight);
    let limit = statuses
        .iter()
        .filter(|&&s| s == SolveStatus::TimeLimit)
        .count();
    eprintln!("node limit 1: {limit} time-limit steps, {hits} hits, {fallbacks} fallbacks");
    assert!(limit > steps / 4, "{limit}");
    assert_eq!(hits as usize, limit + fallbacks as usize);
}

/// The rank-one tightening of the binary steps' input cost is exact on the one-at-a-time set:
/// branch and bound on the tightened QP finds the optimum that enumeration finds on the QP
/// MPC's cost, and its root relaxation is no weaker.
#[test]
fn tightened_relaxation_keeps_the_optimum_and_raises_the_root_bound() {
    use geokeep_controllers::milp_mpc::{tighten_hessian, tightening_vectors};
    use geokeep_controllers::weights::MpcWeights;
    let nb = 3;
    let config = MilpMpcConfig {
        binary_horizon: nb,
        tightened_relaxation: false,
        ..MilpMpcConfig::default()
    };
    let recorded = record_closed_loop(24, &config);
    let (_, lin) = paper_models(86_400.0 * 3.0);
    let a = tightening_vectors(
        &MpcWeights::default().r_matrix(&lin.geometry),
        &lin.geometry.gamma_nominal,
    );
    assert!(a
        .iter()
        .all(|v| v.iter().all(|&c| c >= 0.0) && v.norm() > 0.0));
    let settings = BnbSettings {
        rel_gap: 0.0,
        node_limit: usize::MAX,
        time_limit: None,
        warm_start: false,
        on_tol: 1e-7 * lin.geometry.f_max,
    };
    let mut raised = 0;
    let (mut nodes_plain, mut nodes_tight) = (0, 0);
    for r in recorded.iter().skip(1).step_by(4) {
        let plain = &r.problem;
        let mut tight = plain.clone();
        tighten_hessian(&mut tight.h, &a, nb);
        let groups: Vec<_> = (0..nb).map(step_group).collect();
        let (e_as, _, arg) = enumerate(plain, nb);
        let mut b_tight = BranchAndBound::new(&tight, groups.clone(), settings.clone()).unwrap();
        let res = b_tight.solve(&tight.data, r.offset, None).unwrap();
        assert_eq!(res.status, BnbStatus::Optimal);
        let scale = (e_as + r.offset).abs().max(e_as.abs());
        assert!(
            (res.objective - e_as).abs() <= 1e-9 * scale,
            "tightened bnb {:.12e} ({:?}) against enumeration {:.12e} ({arg:?})",
            res.objective,
            res.choices,
            e_as
        );
        let mut b_plain = BranchAndBound::new(plain, groups, settings.clone()).unwrap();
        nodes_plain += b_plain.solve(&plain.data, r.offset, None).unwrap().nodes;
        nodes_tight += res.nodes;
        // The root relaxations: the tightened one is at least as high.
        let root = |p: &QpProblem| {
            let mut s = ActiveSetSolver::new(p, ActiveSetSettings::default()).unwrap();
            s.solve(&p.data).unwrap().objective
        };
        let (rp, rt) = (root(plain), root(&tight));
        assert!(rt >= rp - 1e-9 * scale, "root {rt:e} below {rp:e}");
        if rt > rp + 1e-6 * scale {
            raised += 1;
        }
    }
    eprintln!(
        "nodes to optimality: plain {nodes_plain}, tightened {nodes_tight}; roots raised {raised}"
    );
    assert!(nodes_tight <= nodes_plain, "{nodes_tight} > {nodes_plain}");
}

//! Tests of the active-set solver on small exact cases and on MPC-like sequences.

use super::*;
use crate::testing::{mpc_like_sequence, normal_matrix, MpcLikeConfig, MPC_LIKE_SEED};
use crate::{QpData, QpProblem, QpSolution, QpSolver, QpStatus};
use geokeep_model::rng::SplitMix64;
use nalgebra::{DMatrix, DVector};
use std::time::Duration;

/// Inputs per QP of the MPC-like sequence (8 inputs × 15 steps), then 75 slacks.
const NU_ALL: usize = 120;

fn mpc_qps(steps: usize) -> Vec<QpProblem> {
    let mut rng = SplitMix64::new(MPC_LIKE_SEED);
    let cfg = MpcLikeConfig {
        steps,
        ..MpcLikeConfig::default()
    };
    mpc_like_sequence(&cfg, || rng.normal())
}

fn solver(p: &QpProblem) -> ActiveSetSolver {
    ActiveSetSolver::new(p, ActiveSetSettings::default()).unwrap()
}

fn cold(p: &QpProblem, data: &QpData) -> QpSolution {
    solver(p).solve(data).unwrap()
}

fn dist(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax().max(1.0)
}

/// `data` with the variables `fix` pinned to zero (`lb = ub = 0`), as a branch and bound
/// node with those binaries at 0 has them.
fn pinned(data: &QpData, fix: &[usize]) -> QpData {
    let mut d = data.clone();
    for &i in fix {
        d.lb[i] = 0.0;
        d.ub[i] = 0.0;
    }
    d
}

/// A small strictly convex QP with a box and general rows (feasible: contains 0).
fn random_qp(rng: &mut SplitMix64, n: usize, m: usize) -> QpProblem {
    let g = normal_matrix(n, n, &mut || rng.normal());
    let h = (g.transpose() * &g) / n as f64 + DMatrix::identity(n, n) * 0.1;
    let h = (&h + h.transpose()) * 0.5;
    let f = DVector::from_fn(n, |_, _| 5.0 * rng.normal());
    let mut p = QpProblem::unconstrained(h, f);
    p.data.lb = DVector::from_fn(n, |_, _| -rng.range(0.2, 1.0));
    p.data.ub = DVector::from_fn(n, |_, _| rng.range(0.2, 1.0));
    p.a = normal_matrix(m, n, &mut || rng.normal());
    p.data.bl = DVector::from_fn(m, |_, _| -rng.range(0.1, 1.0));
    p.data.bu = DVector::from_fn(m, |_, _| rng.range(0.1, 1.0));
    p
}

#[test]
fn a_solve_ends_with_its_working_set_and_restarts_from_it() {
    let qps = mpc_qps(30);
    let p = &qps[5];
    let mut s = solver(p);
    let first = s.solve(&p.data).unwrap();
    assert_eq!(first.status, QpStatus::Optimal);
    let ws = s.working_set();
    assert!(ws.len() >= 10, "{}", ws.len());
    // Every entry is a constraint held at the side it names.
    let ax = &p.a * &first.x;
    for (j, up) in ws.iter() {
        let (lo, hi) = p.data.limits(j);
        let v = if j < p.n() { first.x[j] } else { ax[j - p.n()] };
        let b = if up { hi } else { lo };
        assert!(
            (v - b).abs() <= 1e-8 * (1.0 + b.abs()),
            "{j} {up}: {v} vs {b}"
        );
        assert_eq!(ws.side(j), Some(up));
    }
    // Elsewhere and back from the stored set: one iteration to confirm it, the same
    // solution and the same set.
    s.solve(&qps[25].data).unwrap();
    let again = s.solve_from(&p.data, &ws).unwrap();
    assert_eq!(again.status, QpStatus::Optimal);
    assert_eq!(again.iterations, 1);
    assert!(
        dist(&again.x, &first.x) <= 1e-10,
        "{:e}",
        dist(&again.x, &first.x)
    );
    let back: Vec<_> = s.working_set().iter().collect();
    assert_eq!(back, ws.iter().collect::<Vec<_>>());
}

#[test]
fn children_started_from_their_parent_match_cold_solves() {
    let qps = mpc_qps(10);
    let root = &qps[3];
    let mut s = solver(root);
    let parent = s.solve(&root.data).unwrap();
    assert_eq!(parent.status, QpStatus::Optimal);
    let parent_ws = s.working_set();
    // Inputs the parent uses, and inputs it holds at their lower bound.
    let used: Vec<usize> = (0..NU_ALL).filter(|&i| parent.x[i] > 1e-6).collect();
    let at_zero: Vec<usize> = (0..NU_ALL)
        .filter(|&i| parent_ws.side(i) == Some(false))
        .collect();
    assert!(
        used.len() >= 6 && at_zero.len() >= 2,
        "{used:?} {at_zero:?}"
    );
    // Branching children (inputs pinned to 0) in depth-first order, siblings restarting
    // from the same parent set; then a node whose lower bounds at 0 are released, so that
    // the parent's entries for them are no longer valid and must be dropped.
    let mut released = root.data.clone();
    for &i in &at_zero[..2] {
        released.lb[i] = f64::NEG_INFINITY;
    }
    let nodes = [
        (pinned(&root.data, &used[..1]), true),
        (pinned(&root.data, &used[1..2]), true),
        (pinned(&root.data, &used[..3]), true),
        (pinned(&root.data, &used[3..6]), true),
        (released, false),
    ];
    let (mut warm_iters, mut cold_iters) = (0, 0);
    for (k, (data, restriction)) in nodes.iter().enumerate() {
        let w = s.solve_from(data, &parent_ws).unwrap();
        let c = cold(root, data);
        assert_eq!(w.status, QpStatus::Optimal, "node {k}");
        assert_eq!(c.status, QpStatus::Optimal, "node {k}");
        assert!(dist(&w.x, &c.x) <= 1e-8, "node {k}: {:e}", dist(&w.x, &c.x));
        assert!((w.objective - c.objective).abs() <= 1e-9 * c.objective.abs().max(1.0));
        let scale = parent.objective.abs().max(1.0);
        if *restriction {
            assert!(w.objective >= parent.objective - 1e-9 * scale, "node {k}");
        } else {
            assert!(w.objective <= parent.objective + 1e-9 * scale, "node {k}");
        }
        warm_iters += w.iterations;
        cold_iters += c.iterations;
    }
    eprintln!(
        "{} nodes: {warm_iters} iterations from the parent, {cold_iters} cold",
        nodes.len()
    );
    assert!(
        warm_iters < cold_iters,
        "from the parent {warm_iters} iterations, cold {cold_iters}"
    );
}

#[test]
fn a_working_set_naming_a_missing_or_repeated_constraint_is_an_error() {
    let mut rng = SplitMix64::new(3);
    let p = random_qp(&mut rng, 6, 3);
    let nc = 9;
    let mut s = solver(&p);
    let bad = WorkingSet::from_constraints([(0, true), (nc, false)]);
    assert_eq!(
        s.solve_from(&p.data, &bad).unwrap_err(),
        QpError::InvalidWorkingSet {
            position: 1,
            index: nc,
            reason: "no such constraint"
        }
    );
    let twice = WorkingSet::from_constraints([(2, true), (7, true), (2, false)]);
    let e = s.solve_from(&p.data, &twice).unwrap_err();
    assert_eq!(
        e.to_string(),
        "working set entry 2 (constraint 2): named twice"
    );
    // A hand-made set (zero multipliers) is a valid start, also twice in a row.
    let reference = cold(&p, &p.data);
    let guess = WorkingSet::from_constraints([(0, true), (1, false), (6, true)]);
    for _ in 0..2 {
        let r = s.solve_from(&p.data, &guess).unwrap();
        assert_eq!(r.status, QpStatus::Optimal);
        assert!(dist(&r.x, &reference.x) <= 1e-9);
    }
    assert!(WorkingSet::new().is_empty());
    let r = s.solve_from(&p.data, &WorkingSet::new()).unwrap();
    assert!(dist(&r.x, &reference.x) <= 1e-9);
}

#[test]
fn the_time_limit_ends_a_solve_with_max_time() {
    let qps = mpc_qps(2);
    let p = &qps[1];
    let reference = cold(p, &p.data);
    assert_eq!(reference.status, QpStatus::Optimal);
    let settings = ActiveSetSettings {
        time_limit: Some(Duration::from_nanos(1)),
        ..ActiveSetSettings::default()
    };
    let mut s = ActiveSetSolver::new(p, settings).unwrap();
    let r = s.solve(&p.data).unwrap();
    assert_eq!(r.status, QpStatus::MaxTime);
    assert_eq!(r.iterations, 0);
    assert!(r.x.iter().all(|v| v.is_finite()));
    assert!(s.dual_objective() <= reference.objective);
    // Lifted or generous, the limit changes nothing.
    for limit in [None, Some(Duration::from_secs(60))] {
        s.set_time_limit(limit).unwrap();
        s.reset_warm_start();
        let r = s.solve(&p.data).unwrap();
        assert_eq!(r.status, QpStatus::Optimal);
        assert_eq!(r.x, reference.x);
    }
    let e = s.set_time_limit(Some(Duration::ZERO)).unwrap_err();
    assert!(
        matches!(
            e,
            QpError::InvalidSetting {
                field: "time_limit",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn the_dual_objective_is_a_lower_bound_that_rises_to_the_optimum() {
    let mut rng = SplitMix64::new(0xB0B);
    let mut problems: Vec<QpProblem> = (0..4).map(|_| random_qp(&mut rng, 30, 20)).collect();
    problems.push(mpc_qps(8).swap_remove(7));
    for (t, p) in problems.iter().enumerate() {
        let mut s = solver(p);
        assert_eq!(s.dual_objective(), f64::NEG_INFINITY, "before any solve");
        let opt = s.solve(&p.data).unwrap();
        assert_eq!(opt.status, QpStatus::Optimal);
        assert!(opt.iterations >= 5, "QP {t}: {} iterations", opt.iterations);
        let tol = 1e-9 * opt.objective.abs().max(1.0);
        let at_opt = s.dual_objective();
        assert!(
            (at_opt - opt.objective).abs() <= tol,
            "QP {t}: {at_opt} vs {}",
            opt.objective
        );
        let mut prev = f64::NEG_INFINITY;
        for cap in 1..opt.iterations {
            let settings = ActiveSetSettings {
                max_iter: cap,
                ..ActiveSetSettings::default()
            };
            let mut capped = ActiveSetSolver::new(p, settings).unwrap();
            let r = capped.solve(&p.data).unwrap();
            assert_eq!(r.status, QpStatus::MaxIterations);
            let d = capped.dual_objective();
            assert!(
                d <= opt.objective + tol,
                "QP {t} cap {cap}: {d} > {}",
                opt.objective
            );
            assert!(d >= prev - tol, "QP {t} cap {cap}: {d} < {prev}");
            prev = d;
        }
    }
    // A proof of infeasibility is an infinite bound.
    let mut p = random_qp(&mut rng, 10, 2);
    let reach: f64 = p.a.row(0).iter().map(|v| v.abs()).sum::<f64>();
    p.data.bl[0] = 2.0 * reach;
    p.data.bu[0] = 3.0 * reach;
    let mut s = solver(&p);
    assert_eq!(s.solve(&p.data).unwrap().status, QpStatus::Infeasible);
    assert_eq!(s.dual_objective(), f64::INFINITY);
}

#[test]
fn an_objective_cutoff_stops_a_solve_that_cannot_beat_it() {
    let qps = mpc_qps(4);
    let p = &qps[3];
    let opt = cold(p, &p.data);
    assert_eq!(opt.status, QpStatus::Optimal);
    let margin = 1e-3 * opt.objective.abs().max(1.0);
    let settings = ActiveSetSettings {
        objective_cutoff: Some(opt.objective - margin),
        ..ActiveSetSettings::default()
    };
    let mut s = ActiveSetSolver::new(p, settings).unwrap();
    let r = s.solve(&p.data).unwrap();
    assert_eq!(r.status, QpStatus::Cutoff);
    assert!(r.iterations <= opt.iterations);
    let d = s.dual_objective();
    assert!(
        d > opt.objective - margin && d <= opt.objective + 1e-9 * margin,
        "{d}"
    );
    // Above the optimum the cutoff changes nothing.
    s.set_objective_cutoff(Some(opt.objective + margin))
        .unwrap();
    let r = s.solve(&p.data).unwrap();
    assert_eq!(r.status, QpStatus::Optimal);
    assert_eq!(r.x, opt.x);
    let e = s.set_objective_cutoff(Some(f64::NAN)).unwrap_err();
    assert!(
        matches!(
            e,
            QpError::InvalidSetting {
                field: "objective_cutoff",
                ..
            }
        ),
        "{e}"
    );
}

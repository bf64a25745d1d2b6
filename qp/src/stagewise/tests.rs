// The free response and its costs are indexed by step alongside the stage matrices.
#![allow(clippy::needless_range_loop)]

use super::*;
use crate::testing::normal_matrix;
use crate::{ActiveSetSettings, ActiveSetSolver, QpProblem, QpStatus};
use geokeep_model::rng::SplitMix64;
use nalgebra::{DMatrix, DVector};

/// A small random stable system with soft outputs, an input box and one input row.
fn random_stage(seed: u64, n: usize) -> StageQp {
    let mut rng = SplitMix64::new(seed);
    let (nx, nu) = (5, 3);
    let mut a = normal_matrix(nx, nx, &mut || rng.normal()) * 0.3;
    for i in 0..nx {
        a[(i, i)] += 0.7;
    }
    let b = normal_matrix(nx, nu, &mut || rng.normal()) * 0.5;
    let lq = normal_matrix(nx, nx, &mut || rng.normal());
    let q = &lq * lq.transpose() * 0.1 + DMatrix::identity(nx, nx) * 0.01;
    let mut qs = vec![q.clone(); n];
    qs[n - 1] = &q * 3.0;
    let lr = normal_matrix(nu, nu, &mut || rng.normal());
    let r = &lr * lr.transpose() * 0.1 + DMatrix::identity(nu, nu);
    StageQp {
        a,
        b,
        q: qs,
        r,
        outputs: vec![(0, 0.5), (3, 2.0)],
        slack_hessian: 10.0,
        input_rows: DMatrix::from_row_slice(1, nu, &[1.0, -0.5, 0.25]),
    }
}

/// Data of the condensed twin for a random free response: inputs in [0, 1] (some fixed),
/// the soft rows around the free response, the input row ≤ 0.6.
fn random_data(stage: &StageQp, seed: u64, fixed: usize) -> QpData {
    let mut rng = SplitMix64::new(seed);
    let (nu, ny, nd, n) = (stage.nu(), stage.ny(), stage.nd(), stage.horizon());
    let twin = stage.condensed(None);
    let mut d = twin.data.clone();
    for i in 0..(nu * n) {
        d.f[i] = rng.range(-3.0, 1.0);
        d.lb[i] = 0.0;
        d.ub[i] = 1.0;
    }
    for _ in 0..fixed {
        let i = rng.int(0, nu * n - 1);
        d.ub[i] = 0.0;
    }
    for j in 0..(ny * n) {
        d.f[nu * n + j] = 50.0;
        let c = rng.range(-1.5, 1.5);
        d.bu[2 * j] = 1.0 - c;
        d.bl[2 * j + 1] = -1.0 - c;
    }
    for r in 0..(nd * n) {
        d.bu[2 * ny * n + r] = 0.6;
    }
    d
}

fn dense(problem: &QpProblem) -> crate::QpSolution {
    let mut s = ActiveSetSolver::new(problem, ActiveSetSettings::default()).expect("setup");
    s.solve(&problem.data).expect("solve")
}

#[test]
fn the_interior_point_matches_the_dense_active_set_on_the_condensed_twin() {
    for (seed, n, fixed) in [(1, 1, 0), (2, 4, 0), (3, 12, 5), (4, 30, 20)] {
        let stage = random_stage(seed, n);
        let data = random_data(&stage, 100 + seed, fixed);
        let mut problem = stage.condensed(None);
        problem.data = data.clone();
        let reference = dense(&problem);
        assert_eq!(reference.status, QpStatus::Optimal, "seed {seed}");
        let mut ipm = StagewiseSolver::new(&stage, StagewiseSettings::default()).unwrap();
        let sol = ipm.solve(&data).unwrap();
        assert_eq!(sol.status, QpStatus::Optimal, "seed {seed}: {sol:?}");
        let rel = (sol.objective - reference.objective).abs() / reference.objective.abs().max(1.0);
        assert!(
            rel <= 1e-9,
            "seed {seed}: {} vs {} ({rel:e})",
            sol.objective,
            reference.objective
        );
        // Its own objective is the twin's at its point.
        let twin_obj = problem.objective(&sol.x);
        assert!((twin_obj - sol.objective).abs() <= 1e-9 * (1.0 + twin_obj.abs()));
        let dx = (&sol.x - &reference.x).amax();
        assert!(dx <= 1e-5, "seed {seed}: x differs by {dx:e}");
        // Multipliers in the crate's convention: H x + f + y_bounds + Aᵀ y_rows = 0.
        let kkt = &problem.h * &sol.x
            + &problem.data.f
            + &sol.y_bounds
            + problem.a.transpose() * &sol.y_rows;
        assert!(
            kkt.amax() <= 1e-6 * (1.0 + problem.data.f.amax()),
            "seed {seed}: {:e}",
            kkt.amax()
        );
        for i in 0..data.f.len() {
            if data.lb[i] == data.ub[i] {
                assert_eq!(sol.x[i], data.lb[i], "fixed input {i} moved");
            }
        }
    }
}

#[test]
fn the_natural_form_differs_from_the_condensed_one_by_the_free_response_cost() {
    let n = 8;
    let stage = random_stage(7, n);
    let (nx, nu) = (stage.nx(), stage.nu());
    let mut rng = SplitMix64::new(9);
    let x0 = DVector::from_fn(nx, |_, _| rng.normal());
    let forcing = DVector::from_fn(nx * n, |_, _| 0.1 * rng.normal());
    let q_lin = DVector::zeros(nx * n);
    // The natural data: the soft bounds are ±1 on y itself.
    let mut natural = stage.condensed(None).data;
    for i in 0..(nu * n) {
        natural.f[i] = -0.5;
        natural.lb[i] = 0.0;
        natural.ub[i] = 1.0;
    }
    for j in 0..(stage.ny() * n) {
        natural.f[nu * n + j] = 50.0;
        natural.bu[2 * j] = 1.0;
        natural.bl[2 * j + 1] = -1.0;
    }
    // The free response c̄ and the condensed data: f_U += Γᵀ Q̄ c̄ (+ q), bounds shifted by c̄.
    let mut c = vec![DVector::zeros(nx); n];
    let mut prev = x0.clone();
    for k in 0..n {
        c[k] = &stage.a * &prev + forcing.rows(nx * k, nx);
        prev = c[k].clone();
    }
    let gamma = stage.prediction_matrix();
    let mut qc = DVector::zeros(nx * n);
    let mut free_cost = 0.0;
    for k in 0..n {
        let v = &stage.q[k] * &c[k];
        free_cost += 0.5 * c[k].dot(&v);
        qc.rows_mut(nx * k, nx).copy_from(&v);
    }
    let mut condensed = natural.clone();
    let fu = gamma.transpose() * qc;
    for i in 0..(nu * n) {
        condensed.f[i] += fu[i];
    }
    for k in 0..n {
        for (j, &(si, w)) in stage.outputs.iter().enumerate() {
            let y = c[k][si] / w;
            let r = stage.ny() * k + j;
            condensed.bu[2 * r] -= y;
            condensed.bl[2 * r + 1] -= y;
        }
    }
    let mut ipm = StagewiseSolver::new(&stage, StagewiseSettings::default()).unwrap();
    let a = ipm
        .solve_stagewise(&StageData {
            x0,
            forcing,
            q_lin,
            qp: natural,
        })
        .unwrap();
    let b = ipm.solve(&condensed).unwrap();
    assert_eq!((a.status, b.status), (QpStatus::Optimal, QpStatus::Optimal));
    let gap = a.objective - (b.objective + free_cost);
    assert!(gap.abs() <= 1e-8 * (1.0 + a.objective.abs()), "{gap:e}");
    assert!((&a.x - &b.x).amax() <= 1e-6);
}

#[test]
fn bad_layouts_and_settings_are_named() {
    let stage = random_stage(1, 3);
    let mut data = random_data(&stage, 2, 0);
    data.ub[stage.nu() * 3] = 5.0;
    let mut ipm = StagewiseSolver::new(&stage, StagewiseSettings::default()).unwrap();
    let e = ipm.solve(&data).unwrap_err().to_string();
    assert!(e.contains("ub[9]") && e.contains("slack"), "{e}");
    let e = StagewiseSolver::new(
        &stage,
        StagewiseSettings {
            tol: -1.0,
            ..StagewiseSettings::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("tol") && e.contains("-1"), "{e}");
    let mut bad = stage.clone();
    bad.outputs.push((17, 1.0));
    assert!(StagewiseSolver::new(&bad, StagewiseSettings::default())
        .unwrap_err()
        .to_string()
        .contains("outputs"));
}

#[test]
fn a_violated_row_on_fixed_inputs_is_infeasible() {
    let stage = random_stage(3, 2);
    let mut data = random_data(&stage, 4, 0);
    let nu = stage.nu();
    for i in 0..nu {
        data.lb[i] = 1.0;
        data.ub[i] = 1.0;
    }
    // Row 0 at stage 0: 1 − 0.5 + 0.25 = 0.75 > 0.6.
    let mut ipm = StagewiseSolver::new(&stage, StagewiseSettings::default()).unwrap();
    assert_eq!(ipm.solve(&data).unwrap().status, QpStatus::Infeasible);
}

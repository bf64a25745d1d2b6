//! The paper's QP MPC (eq. 10): equivalence with the LQR, agreement of the two back-ends on
//! closed-loop QPs, and a month in closed loop on the linear model.

use geokeep_controllers::controller::{Controller, ControllerError, StepContext};
use geokeep_controllers::linear_loop::run_on_linear_model;
use geokeep_controllers::mpc::StateBounds;
use geokeep_controllers::qp_mpc::{QpBackend, QpMpc, QpMpcConfig};
use geokeep_controllers::riccati::dare_fixed;
use geokeep_controllers::weights::{LengthUnit, MpcWeights};
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::error::Checked;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::{idx, LinearModel, StateVector};
use geokeep_model::truth::{IntegratorConfig, TruthModel};
use geokeep_qp::{ClarabelSettings, ClarabelSolver, QpSolution, QpSolver, QpStatus};
use std::sync::Arc;

const DAY: f64 = 86_400.0;

fn paper_truth(days: f64) -> TruthModel {
    TruthModel::at_epoch(
        "2017-01-01T00:00:00Z",
        (days + 2.0) * DAY,
        &PerturbationConfig::default(),
        &AttitudeLoopConfig::default(),
        &IntegratorConfig::default(),
    )
    .unwrap()
}

fn setup(days: f64) -> (TruthModel, Arc<LinearModel>, StateBounds) {
    let truth = paper_truth(days);
    let lin = Arc::new(LinearModel::new(&truth, 3600.0).unwrap());
    let bounds = StateBounds::paper(lin.r_bar);
    (truth, lin, bounds)
}

#[test]
fn without_input_bounds_or_forecast_the_first_move_is_the_lqr_move() {
    let (_truth, lin, bounds) = setup(1.0);
    let weights = MpcWeights::default();
    let cfg = QpMpcConfig {
        input_bounds: false,
        ..QpMpcConfig::default()
    };
    let q = weights.q_matrix();
    let r = weights.r_matrix(&lin.geometry);
    let (_p, k) = dare_fixed(&lin.a_d, &lin.b_d, &q, &r).unwrap();
    for backend in [QpBackend::ActiveSet, QpBackend::Clarabel] {
        let mpc_cfg = QpMpcConfig {
            backend,
            ..cfg.clone()
        };
        let mut mpc = QpMpc::new(
            lin.clone(),
            Checked::new_ref(&weights, "w").unwrap(),
            bounds,
            Checked::new_ref(&mpc_cfg, "c").unwrap(),
        )
        .unwrap();
        let zero = vec![StateVector::zeros(); 15];
        let mut x = StateVector::zeros();
        x[idx::DR + 1] = 300.0;
        x[idx::DR + 2] = -200.0;
        x[idx::DV] = 0.01;
        x[idx::DTHETA + 1] = 5e-5;
        x[idx::WHEEL] = 2.0;
        let ctx = StepContext {
            t: 0.0,
            x: &x,
            forcing: &zero,
            operations: None,
            keep_out: None,
        };
        mpc.init(&ctx).unwrap();
        let cmd = mpc.step(&ctx).unwrap();
        let lqr = -k * x;
        let err = (cmd.u - lqr).amax();
        eprintln!(
            "{backend:?}: |u_mpc − u_lqr|∞ = {err:.2e} N (|u_lqr|∞ = {:.2e})",
            lqr.amax()
        );
        assert!(err <= 1e-6 * lqr.amax().max(1e-3), "{cmd:?} vs {lqr}");
    }
}

/// Runs the MPC in closed loop on the discrete linear model with the forecast forcing.
fn closed_loop(
    truth: &TruthModel,
    lin: &Arc<LinearModel>,
    mpc: &mut QpMpc,
    x0: StateVector,
    steps: usize,
    mut each: impl FnMut(usize, &QpMpc, &StateVector),
) -> StateVector {
    run_on_linear_model(mpc, lin, truth, x0, steps, |k, m, x, _| {
        each(k, m, x);
        Ok::<(), ControllerError>(())
    })
    .unwrap()
}

#[test]
fn both_back_ends_agree_on_closed_loop_qps() {
    let (truth, lin, bounds) = setup(12.0);
    let weights = MpcWeights::default();
    let mut mpc = QpMpc::new(
        lin.clone(),
        Checked::new_ref(&weights, "w").unwrap(),
        bounds,
        Checked::new(QpMpcConfig::default(), "c").unwrap().as_ref(),
    )
    .unwrap();
    let mut reference: Option<ClarabelSolver> = None;
    // Start near the corners of the windows so that state bounds are active early on.
    let mut x0 = StateVector::zeros();
    x0[idx::DR + 1] = 0.97 * bounds.along_track_m;
    x0[idx::DR + 2] = -0.97 * bounds.cross_track_m;
    x0[idx::DV + 1] = -0.05;
    x0[idx::DV + 2] = -0.2;
    x0[idx::DTHETA] = 0.9 * bounds.attitude_rad[0];
    x0[idx::DTHETA + 1] = -0.9 * bounds.attitude_rad[1];
    let f_max = lin.geometry.f_max;
    let (mut count, mut with_active_bounds, mut worst_obj, mut worst_u) = (0, 0, 0.0f64, 0.0f64);
    let (mut worst_stat, mut worst_stat_ref) = (0.0f64, 0.0f64);
    closed_loop(&truth, &lin, &mut mpc, x0, 240, |_, mpc, _| {
        let p = mpc.last_problem();
        let fast = mpc.last_solution().unwrap();
        if fast.status != QpStatus::Optimal {
            eprintln!(
                "active set: {:?} after {} iterations",
                fast.status, fast.iterations
            );
        }
        let r = reference
            .get_or_insert_with(|| ClarabelSolver::new(p, ClarabelSettings::default()).unwrap());
        let slow = r.solve(&p.data).unwrap();
        assert!(matches!(
            slow.status,
            QpStatus::Optimal | QpStatus::Inaccurate
        ));
        let rel = (fast.objective - slow.objective).abs() / slow.objective.abs().max(1.0);
        let du = (fast.x.rows(0, 120) - slow.x.rows(0, 120)).amax();
        let stationarity = |q: &QpSolution| {
            (&p.h * &q.x + &p.data.f + &q.y_bounds + p.a.transpose() * &q.y_rows).amax()
        };
        worst_stat = worst_stat.max(stationarity(fast));
        worst_stat_ref = worst_stat_ref.max(stationarity(&slow));
        worst_obj = worst_obj.max(rel);
        worst_u = worst_u.max(du);
        // A soft row is active when its multiplier is non-zero.
        if fast.y_rows.iter().take(150).any(|y| y.abs() > 0.0) {
            with_active_bounds += 1;
        }
        count += 1;
    });
    eprintln!(
        "{count} QPs, {with_active_bounds} with active state bounds; worst relative objective \
         gap {worst_obj:.2e}, worst input gap {:.2e} f_max; worst KKT stationarity residual \
         active set {worst_stat:.1e}, Clarabel {worst_stat_ref:.1e}",
        worst_u / f_max
    );
    assert!(count >= 200);
    assert!(with_active_bounds >= 10, "{with_active_bounds}");
    assert!(worst_obj <= 1e-6, "{worst_obj}");
    assert!(worst_u <= 1e-6 * f_max, "{worst_u}");
}

#[test]
fn thirty_days_on_the_linear_model_stay_inside_the_bounds() {
    let days = 30.0;
    let (truth, lin, bounds) = setup(days + 1.0);
    for unit in [LengthUnit::Metre, LengthUnit::Kilometre] {
        let weights = MpcWeights {
            position_unit: unit,
            ..MpcWeights::default()
        };
        month_inside_bounds(&truth, &lin, bounds, &weights, days);
    }
}

/// The J2-corrected geostationary radius offset r̄((1 + 3/2 J2 (R/r̄)²)^{1/3} − 1) (≈ 0.52 km):
/// a circular orbit there turns at ω_E, so the station starts without drift.
fn equilibrium_start(r_bar: f64) -> StateVector {
    let mut x0 = StateVector::zeros();
    x0[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(r_bar);
    x0
}

fn month_inside_bounds(
    truth: &TruthModel,
    lin: &Arc<LinearModel>,
    bounds: StateBounds,
    weights: &MpcWeights,
    days: f64,
) {
    let mut mpc = QpMpc::new(
        lin.clone(),
        Checked::new_ref(weights, "w").unwrap(),
        bounds,
        Checked::new(QpMpcConfig::default(), "c").unwrap().as_ref(),
    )
    .unwrap();
    let steps = (days * 24.0) as usize;
    let mut worst = [0.0f64; 5];
    let mut dv = 0.0;
    let mut iters = vec![];
    let f_max = lin.geometry.f_max;
    let x0 = equilibrium_start(lin.r_bar);
    closed_loop(truth, lin, &mut mpc, x0, steps, |_, mpc, x| {
        let y = [
            x[idx::DR + 1] / bounds.along_track_m,
            x[idx::DR + 2] / bounds.cross_track_m,
            x[idx::DTHETA] / bounds.attitude_rad[0],
            x[idx::DTHETA + 1] / bounds.attitude_rad[1],
            x[idx::DTHETA + 2] / bounds.attitude_rad[2],
        ];
        for (w, v) in worst.iter_mut().zip(y) {
            *w = w.max(v.abs());
        }
        let sol = mpc.last_solution().unwrap();
        iters.push(sol.iterations);
        let u = sol.x.rows(0, 8);
        for i in 0..4 {
            dv += (u[2 * i].powi(2) + u[2 * i + 1].powi(2)).sqrt().min(f_max) * 3600.0 / lin.mass;
        }
    });
    iters.sort_unstable();
    eprintln!(
        "{days} days, position weights per {}²: worst |y|/window = {worst:.3?}; Δv {dv:.2} m/s \
         ({:.1} m/s/yr); median iterations {}",
        weights.position_unit.as_str(),
        dv * 365.25 / days,
        iters[iters.len() / 2]
    );
    // Active soft bounds sit on the window to the solver's primal tolerance.
    assert!(worst.iter().all(|w| *w <= 1.0 + 1e-6), "{worst:?}");
}

#[test]
fn the_linear_term_is_two_gamma_transpose_qbar_times_the_free_response() {
    let (truth, lin, bounds) = setup(2.0);
    let weights = MpcWeights::default();
    let cfg = QpMpcConfig::default();
    let mut mpc = QpMpc::new(
        lin.clone(),
        Checked::new_ref(&weights, "w").unwrap(),
        bounds,
        Checked::new_ref(&cfg, "c").unwrap(),
    )
    .unwrap();
    let n = cfg.horizon;
    let forcing: Vec<StateVector> = (0..n)
        .map(|k| lin.forcing(&truth, k as f64 * 3600.0))
        .collect();
    let mut x = StateVector::zeros();
    x[idx::DR + 1] = 300.0;
    x[idx::DV + 2] = 0.01;
    x[idx::DTHETA] = 1e-4;
    x[idx::WHEEL + 1] = 3.0;
    let ctx = StepContext {
        t: 0.0,
        x: &x,
        forcing: &forcing,
        operations: None,
        keep_out: None,
    };
    mpc.step(&ctx).unwrap();
    // The free response by its definition, c_1 = A x_0 + f_0, c_{k+1} = A c_k + f_k.
    let nx = 21;
    let mut c = nalgebra::DVector::zeros(nx * n);
    let mut ck = x;
    for (k, f) in forcing.iter().enumerate() {
        ck = lin.a_d * ck + f;
        c.rows_mut(nx * k, nx).copy_from(&ck);
    }
    // Q̄ = blkdiag(Q, …, Q, P).
    let q = weights.q_matrix();
    let p = mpc.terminal_weight();
    let mut qbar = nalgebra::DMatrix::zeros(nx * n, nx * n);
    for k in 0..n {
        let w = if k + 1 == n { *p } else { q };
        for i in 0..nx {
            for j in 0..nx {
                qbar[(nx * k + i, nx * k + j)] = w[(i, j)];
            }
        }
    }
    let gamma = mpc.prediction_matrix();
    let want = gamma.transpose() * (&qbar * &c) * 2.0;
    let f = &mpc.last_problem().data.f;
    let scale = want.amax();
    let err = (f.rows(0, 8 * n) - &want).amax();
    assert!(scale > 0.0);
    assert!(err <= 1e-12 * scale, "{err:e} of {scale:e}");
}

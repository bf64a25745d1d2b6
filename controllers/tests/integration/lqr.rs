//! The LQR baseline on the discrete linear model (eq. 7): the loop converges from a small offset,
//! saturated and not, and commands respect the box 0 ≤ u ≤ f_max.

use geokeep_controllers::controller::{Controller, ControllerError, SolveStatus, StepContext};
use geokeep_controllers::lqr::LqrController;
use geokeep_controllers::riccati::spectral_radius;
use geokeep_controllers::weights::{LengthUnit, MpcWeights};
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::error::Checked;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::{idx, InputVector, LinearModel, StateVector};
use geokeep_model::truth::{IntegratorConfig, TruthModel};
use nalgebra::{DMatrix, Vector3};
use std::sync::Arc;

fn linear_model() -> Arc<LinearModel> {
    let truth = TruthModel::at_epoch(
        "2017-01-01T00:00:00",
        2.0 * 86_400.0,
        &PerturbationConfig::none(),
        &AttitudeLoopConfig::default(),
        &IntegratorConfig::default(),
    )
    .unwrap();
    Arc::new(LinearModel::new(&truth, 3600.0).unwrap())
}

fn offset() -> StateVector {
    let mut x = StateVector::zeros();
    x.fixed_rows_mut::<3>(idx::DR)
        .copy_from(&Vector3::new(300.0, -800.0, 500.0));
    x.fixed_rows_mut::<3>(idx::DV)
        .copy_from(&Vector3::new(0.01, -0.005, 0.02));
    x.fixed_rows_mut::<3>(idx::DTHETA)
        .copy_from(&Vector3::new(1e-4, -2e-4, 5e-5));
    x.fixed_rows_mut::<3>(idx::WHEEL)
        .copy_from(&Vector3::new(2.0, -1.0, 3.0));
    x
}

/// Runs the loop for `steps` periods; returns the trajectory of xᵀPx and the largest and
/// smallest command component.
fn run(
    lin: &LinearModel,
    c: &mut LqrController,
    x0: StateVector,
    steps: usize,
) -> (Vec<f64>, f64, f64) {
    let p = *c.riccati_solution();
    let mut x = x0;
    let ctx = StepContext {
        t: 0.0,
        x: &x,
        forcing: &[],
        operations: None,
        keep_out: None,
    };
    c.init(&ctx).unwrap();
    let (mut umax, mut umin) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut v = Vec::with_capacity(steps + 1);
    v.push((x.transpose() * p * x)[0]);
    for k in 0..steps {
        let ctx = StepContext {
            t: k as f64 * lin.dt,
            x: &x,
            forcing: &[],
            operations: None,
            keep_out: None,
        };
        let cmd = c.step(&ctx).unwrap();
        assert_eq!(cmd.status, SolveStatus::Optimal);
        umax = umax.max(cmd.u.max());
        umin = umin.min(cmd.u.min());
        x = lin.step(&x, &cmd.u, &StateVector::zeros());
        v.push((x.transpose() * p * x)[0]);
    }
    (v, umin, umax)
}

#[test]
fn unsaturated_loop_is_stable() {
    let lin = linear_model();
    // The SI (metre) weights: their gain settles the position fastest.
    let w = MpcWeights {
        position_unit: LengthUnit::Metre,
        ..MpcWeights::default()
    };
    let c = LqrController::new(lin.clone(), Checked::new_ref(&w, "w").unwrap()).unwrap();
    let k = c.gain();
    let acl = lin.a_d - lin.b_d * k;
    let rho = spectral_radius(&DMatrix::from_column_slice(21, 21, acl.as_slice()));
    println!("ρ(A_d − B_d K) = {rho:.9}");
    assert!(rho < 1.0);
    let mut x = offset();
    let n0 = x.norm();
    for _ in 0..24 * 60 {
        x = acl * x;
    }
    println!("unsaturated: ‖x‖ {n0:.3e} → {:.3e} after 60 days", x.norm());
    assert!(x.norm() < 1e-6 * n0);
}

/// Every admissible firing (u_i in the box) pushes the spacecraft towards nadir or sideways,
/// never anti-nadir: the box of eq. 8–9 is one-sided. The clipped law is positively homogeneous
/// (the lower bound is 0, the upper one inactive near the origin), so the offset's size does not
/// matter, only the weights do.
#[test]
fn every_admissible_firing_has_a_nadir_component() {
    let lin = linear_model();
    for (i, bf) in lin.geometry.b_force.iter().enumerate() {
        for c in 0..2 {
            assert!(
                bf[(0, c)] >= -1e-12,
                "thruster {} column {c} pushes anti-nadir: {}",
                i + 1,
                bf[(0, c)]
            );
        }
    }
}

#[test]
fn clipped_loop_converges_from_a_small_offset_with_km_position_weights() {
    let lin = linear_model();
    let w = MpcWeights {
        position_unit: LengthUnit::Kilometre,
        ..MpcWeights::default()
    };
    for scale in [1.0, 1e-3] {
        let mut c = LqrController::new(lin.clone(), Checked::new_ref(&w, "w").unwrap()).unwrap();
        let (v, umin, umax) = run(&lin, &mut c, offset() * scale, 24 * 120);
        let (steps, sat) = c.saturation_count();
        let day = |d: usize| v[24 * d];
        println!(
            "km weights, offset × {scale}: xᵀPx day 0 {:.3e}, 10 {:.3e}, 30 {:.3e}, 60 {:.3e}, \
             120 {:.3e}; {sat}/{steps} steps clipped, u in [{umin:.2e}, {umax:.2e}] N",
            day(0),
            day(10),
            day(30),
            day(60),
            day(120)
        );
        assert!(umin >= 0.0 && umax <= lin.geometry.f_max);
        assert!(day(120) < 1e-4 * day(0), "{} → {}", day(0), day(120));
    }
}

/// With the SI (metre) position weights the unconstrained LQR asks for symmetric ± commands
/// that the one-sided box cannot deliver, and the clipped loop drifts away (at every scale).
/// This records the baseline's behaviour; the MPC, which plans with the box, is the remedy.
#[test]
fn clipped_loop_drifts_with_si_position_weights() {
    let lin = linear_model();
    let w = MpcWeights {
        position_unit: LengthUnit::Metre,
        ..MpcWeights::default()
    };
    for scale in [1.0, 1e-3] {
        let mut c = LqrController::new(lin.clone(), Checked::new_ref(&w, "w").unwrap()).unwrap();
        let (v, umin, umax) = run(&lin, &mut c, offset() * scale, 24 * 30);
        let (steps, sat) = c.saturation_count();
        println!(
            "m weights, offset × {scale}: xᵀPx {:.3e} → {:.3e} in 30 days, {sat}/{steps} steps \
             clipped, u in [{umin:.2e}, {umax:.2e}] N",
            v[0],
            v.last().unwrap()
        );
        assert!(umin >= 0.0 && umax <= lin.geometry.f_max);
        assert!(*v.last().unwrap() > 1e6 * v[0]);
    }
}

#[test]
fn saturation_is_respected_for_large_offsets() {
    let lin = linear_model();
    let mut c = LqrController::new(
        lin.clone(),
        Checked::new_ref(&MpcWeights::default(), "w").unwrap(),
    )
    .unwrap();
    let x0 = offset() * 100.0;
    let (_, umin, umax) = run(&lin, &mut c, x0, 200);
    assert!(umin >= 0.0, "{umin}");
    assert!(umax <= lin.geometry.f_max, "{umax}");
    assert!(
        (umax - lin.geometry.f_max).abs() < 1e-15,
        "the box is reached: {umax}"
    );
    let (steps, sat) = c.saturation_count();
    assert_eq!(steps, 200);
    assert!(sat > 0);
    // Inside the box the law is linear: −K x.
    let x = offset() * 1e-6;
    let ctx = StepContext {
        t: 0.0,
        x: &x,
        forcing: &[],
        operations: None,
        keep_out: None,
    };
    let cmd = c.step(&ctx).unwrap();
    let raw = c.unsaturated(&x);
    for i in 0..8 {
        let expect = raw[i].clamp(0.0, lin.geometry.f_max);
        assert_eq!(cmd.u[i], expect);
    }
    let _ = InputVector::zeros();
}

#[test]
fn step_before_init_and_bad_weights_are_errors() {
    let lin = linear_model();
    let mut c = LqrController::new(
        lin.clone(),
        Checked::new_ref(&MpcWeights::default(), "w").unwrap(),
    )
    .unwrap();
    let x = StateVector::zeros();
    let ctx = StepContext {
        t: 0.0,
        x: &x,
        forcing: &[],
        operations: None,
        keep_out: None,
    };
    assert_eq!(c.step(&ctx).unwrap_err(), ControllerError::NotInitialised);
    assert_eq!(c.name(), "lqr");
    assert_eq!(c.horizon(), 0);
    let bad = MpcWeights {
        r_thrust: -1.0,
        ..MpcWeights::default()
    };
    let e = Checked::new_ref(&bad, "controller.weights").unwrap_err();
    assert!(e.to_string().contains("controller.weights.r_thrust"), "{e}");
}

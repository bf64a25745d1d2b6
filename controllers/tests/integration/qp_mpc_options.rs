//! Options of the QP MPC beyond the paper: the exact magnitude cone and gimbal-range limits.

use geokeep_controllers::controller::{Controller, ControllerError, SolveStatus};
use geokeep_controllers::linear_loop::run_on_linear_model;
use geokeep_controllers::mpc::StateBounds;
use geokeep_controllers::qp_mpc::{QpBackend, QpMpc, QpMpcConfig};
use geokeep_controllers::weights::{LengthUnit, MpcWeights};
use geokeep_model::error::Checked;
// SI position weights make the controller thrust hard, which is what these options bound.
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::{LinearModel, StateVector};
use geokeep_model::truth::{IntegratorConfig, TruthModel};
use std::sync::Arc;

fn setup() -> (TruthModel, Arc<LinearModel>) {
    let truth = TruthModel::at_epoch(
        "2017-01-01T00:00:00Z",
        4.0 * 86_400.0,
        &PerturbationConfig::default(),
        &AttitudeLoopConfig::default(),
        &IntegratorConfig::default(),
    )
    .unwrap();
    let lin = Arc::new(LinearModel::new(&truth, 3600.0).unwrap());
    (truth, lin)
}

/// Runs `steps` periods on the linear model; returns every commanded u.
fn commands(cfg: &QpMpcConfig, steps: usize) -> Vec<geokeep_model::linear::InputVector> {
    let (truth, lin) = setup();
    let weights = MpcWeights {
        position_unit: LengthUnit::Metre,
        ..MpcWeights::default()
    };
    let mut mpc = QpMpc::new(
        lin.clone(),
        Checked::new_ref(&weights, "w").unwrap(),
        StateBounds::paper(lin.r_bar),
        Checked::new_ref(cfg, "c").unwrap(),
    )
    .unwrap();
    // Start at r̄, 0.52 km below the J2-equilibrium radius: the drift makes the controller
    // thrust hard in the first hours.
    let x = StateVector::zeros();
    let mut out = vec![];
    run_on_linear_model(&mut mpc, &lin, &truth, x, steps, |_, _, _, cmd| {
        assert!(
            matches!(cmd.status, SolveStatus::Optimal | SolveStatus::Inaccurate),
            "{cmd:?}"
        );
        out.push(cmd.u);
        Ok::<(), ControllerError>(())
    })
    .unwrap();
    out
}

#[test]
fn the_magnitude_cone_keeps_every_thruster_within_f_max() {
    let boxed = commands(&QpMpcConfig::default(), 12);
    let worst_box = boxed
        .iter()
        .flat_map(|u| (0..4).map(move |i| u[2 * i].hypot(u[2 * i + 1])))
        .fold(0.0f64, f64::max);
    let cfg = QpMpcConfig {
        backend: QpBackend::Clarabel,
        magnitude_cone: true,
        ..QpMpcConfig::default()
    };
    let coned = commands(&cfg, 12);
    let worst_cone = coned
        .iter()
        .flat_map(|u| (0..4).map(move |i| u[2 * i].hypot(u[2 * i + 1])))
        .fold(0.0f64, f64::max);
    eprintln!("max ‖u_i‖: box {worst_box:.4} N, cone {worst_cone:.4} N");
    // The paper's box admits up to √2 f_max; the cone admits f_max.
    assert!(
        worst_box > 0.1 * 1.05,
        "the box case should exceed f_max here: {worst_box}"
    );
    assert!(worst_cone <= 0.1 * (1.0 + 1e-6), "{worst_cone}");
}

#[test]
fn gimbal_limits_bound_the_commanded_angles() {
    let (lo, hi) = (35.0f64, 45.0f64);
    let cfg = QpMpcConfig {
        gimbal_limits_deg: Some([lo, hi]),
        ..QpMpcConfig::default()
    };
    let mut fired = 0;
    for u in commands(&cfg, 12) {
        for i in 0..4 {
            let (s, c) = (u[2 * i], u[2 * i + 1]);
            if s.hypot(c) > 1e-6 {
                fired += 1;
                let g = s.atan2(c).to_degrees();
                assert!(
                    g >= lo - 1e-3 && g <= hi + 1e-3,
                    "thruster {} at {g}°",
                    i + 1
                );
            }
        }
    }
    assert!(fired > 0);
}

#[test]
fn unbounded_outputs_are_left_out_of_the_qp() {
    let (truth, lin) = setup();
    let weights = MpcWeights::default();
    let mut bounds = StateBounds::paper(lin.r_bar);
    bounds.attitude_rad = [f64::INFINITY; 3];
    let paper = QpMpcConfig::default();
    let checked = || Checked::new_ref(&paper, "c").unwrap();
    let w = Checked::new_ref(&weights, "w").unwrap();
    let mut mpc = QpMpc::new(lin.clone(), w, bounds, checked()).unwrap();
    let n = mpc.horizon();
    // 8 inputs and 2 position slacks per step; 2 rows per slack.
    assert_eq!(mpc.last_problem().h.nrows(), 10 * n);
    assert_eq!(mpc.last_problem().a.nrows(), 4 * n);
    let x = StateVector::zeros();
    run_on_linear_model(&mut mpc, &lin, &truth, x, 6, |_, _, _, cmd| {
        assert_eq!(cmd.status, SolveStatus::Optimal, "{cmd:?}");
        Ok::<(), ControllerError>(())
    })
    .unwrap();
    // A NaN or non-positive half-width is still an error.
    bounds.attitude_rad[1] = f64::NAN;
    assert!(QpMpc::new(lin.clone(), w, bounds, checked()).is_err());
}

#[test]
fn the_linear_fuel_term_adds_r1_to_every_input_entry_of_f() {
    let (truth, lin) = setup();
    let f_of = |fuel_linear: f64| {
        let weights = MpcWeights {
            fuel_linear,
            ..MpcWeights::default()
        };
        let cfg = QpMpcConfig::default();
        let mut mpc = QpMpc::new(
            lin.clone(),
            Checked::new_ref(&weights, "w").unwrap(),
            StateBounds::paper(lin.r_bar),
            Checked::new_ref(&cfg, "c").unwrap(),
        )
        .unwrap();
        let mut f = None;
        run_on_linear_model(
            &mut mpc,
            &lin,
            &truth,
            StateVector::zeros(),
            1,
            |_, m, _, _| {
                f = Some(m.last_problem().data.f.clone());
                Ok::<(), ControllerError>(())
            },
        )
        .unwrap();
        f.unwrap()
    };
    let (f0, f1) = (f_of(0.0), f_of(300.0));
    let nu_all = 8 * QpMpcConfig::default().horizon;
    for i in 0..f0.len() {
        let expected = if i < nu_all { f0[i] + 300.0 } else { f0[i] };
        assert!(
            (f1[i] - expected).abs() < 1e-9 * (1.0 + expected.abs()),
            "f[{i}]"
        );
    }
}

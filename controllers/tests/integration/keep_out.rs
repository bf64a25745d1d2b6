//! Keep-out rows (`geokeep_controllers::keep_out`): both MPCs built with them plan as without
//! them while every row is open, keep a bounded row, and the controllers without rows refuse
//! bounds.

use geokeep_controllers::controller::{Command, Controller, ControllerError, StepContext};
use geokeep_controllers::keep_out::{keep_out_direction, KeepOut};
use geokeep_controllers::milp_mpc::{MilpMpc, MilpMpcConfig};
use geokeep_controllers::mpc::StateBounds;
use geokeep_controllers::qp_mpc::{QpMpc, QpMpcConfig};
use geokeep_controllers::weights::MpcWeights;
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::error::Checked;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::linear::{idx, LinearModel, StateVector};
use geokeep_model::truth::{IntegratorConfig, TruthModel};
use std::sync::Arc;

const SEPARATION_M: f64 = 5_000.0;

fn models() -> (TruthModel, Arc<LinearModel>) {
    let truth = TruthModel::at_epoch(
        "2017-01-01T00:00:00Z",
        3.0 * 86_400.0,
        &PerturbationConfig::default(),
        &AttitudeLoopConfig::default(),
        &IntegratorConfig::default(),
    )
    .unwrap();
    let lin = Arc::new(LinearModel::new(&truth, 3600.0).unwrap());
    (truth, lin)
}

/// The two MPCs on the ±0.1° box, each without and with keep-out rows.
fn mpcs(lin: &Arc<LinearModel>) -> Vec<(Box<dyn Controller>, Box<dyn Controller>)> {
    let weights = MpcWeights::default();
    let w = || Checked::new_ref(&weights, "controller.weights").unwrap();
    let bounds = StateBounds::from_windows(lin.r_bar, 0.1, 0.1, [0.02; 3]);
    let (qp, milp) = (QpMpcConfig::default(), MilpMpcConfig::default());
    let q = || Checked::new_ref(&qp, "controller.qp_mpc").unwrap();
    let m = || Checked::new_ref(&milp, "controller.milp_mpc").unwrap();
    let d = Some(SEPARATION_M);
    vec![
        (
            Box::new(QpMpc::new(lin.clone(), w(), bounds, q()).unwrap()),
            Box::new(QpMpc::keeping_out(lin.clone(), w(), bounds, q(), d).unwrap()),
        ),
        (
            Box::new(MilpMpc::new(lin.clone(), w(), bounds, m()).unwrap()),
            Box::new(MilpMpc::keeping_out(lin.clone(), w(), bounds, m(), d).unwrap()),
        ),
    ]
}

fn step(c: &mut dyn Controller, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
    c.init(ctx)?;
    c.step(ctx)
}

#[test]
fn open_rows_change_no_plan_a_bounded_row_is_kept_and_a_plain_mpc_refuses_bounds() {
    let (truth, lin) = models();
    let n = 15;
    let forcing = lin.forcing_horizon(&truth, 0.0, n);
    let mut x = StateVector::zeros();
    x[idx::DR] = 300.0;
    x[idx::DR + 1] = -2_000.0;
    let open = KeepOut::open(n);
    for (mut plain, mut keeping) in mpcs(&lin) {
        let ctx = StepContext {
            t: 0.0,
            x: &x,
            forcing: &forcing,
            operations: None,
            keep_out: Some(&open),
        };
        let a = step(
            plain.as_mut(),
            &StepContext {
                keep_out: None,
                ..ctx
            },
        )
        .unwrap();
        let b = step(keeping.as_mut(), &ctx).unwrap();
        assert_eq!(a.u, b.u, "{}: open rows change the plan", plain.name());
        // The plain MPC predicts nothing outside a fleet; the keeping one does with bounds.
        assert!(plain.predicted_positions().is_none());
        let free = keeping.predicted_positions().expect("a plan");
        assert_eq!(free.len(), n);

        // Bound the last step 400 m further out radially than the open plan goes, and 300 m
        // further back along-track at step 10: both are kept.
        let mut ko = KeepOut::open(n);
        ko.lower_m[n - 1][0] = free[n - 1].x + 400.0;
        ko.lower_m[9][9] = -free[9].y + 300.0;
        let ctx = StepContext {
            keep_out: Some(&ko),
            ..ctx
        };
        let c = keeping.step(&ctx).unwrap();
        assert_ne!(c.u, b.u, "{}: the bound changes nothing", keeping.name());
        let p = keeping.predicted_positions().expect("a plan");
        for (k, m) in [(n - 1, 0), (9, 9)] {
            let got = keep_out_direction(m).dot(&p[k]);
            assert!(
                got >= ko.lower_m[k][m] - 1.0,
                "{}: row ({k}, {m}) at {got} against {}",
                keeping.name(),
                ko.lower_m[k][m]
            );
        }
        assert_eq!(
            plain.step(&ctx).unwrap_err(),
            ControllerError::NoKeepOut,
            "{}",
            plain.name()
        );
        // Bounds shorter than the horizon are an error.
        let short = KeepOut {
            lower_m: ko.lower_m[..3].to_vec(),
        };
        let e = keeping
            .step(&StepContext {
                keep_out: Some(&short),
                ..ctx
            })
            .unwrap_err();
        assert_eq!(e, ControllerError::ShortKeepOut { needed: n, got: 3 });
    }
}

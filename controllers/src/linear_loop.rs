//! A controller in closed loop on the discrete linear model itself (eq. 7, ZOH) with the
//! exact-discretised forecast forcing: no truth, no quantizer. The plant of the controller
//! tests, of `geokeep qp-sample` and of the QP bench's recorded problems.

use crate::controller::{Command, Controller, ControllerError, StepContext};
use geokeep_model::linear::{LinearModel, StateVector};
use geokeep_model::truth::TruthModel;

/// Runs `ctrl` for `steps` periods from `x0`: at each period k it builds the forecast over the
/// controller's horizon, steps the controller (calling `init` first at k = 0), hands
/// `(k, controller, x_k, command)` to `each`, and advances `x_{k+1} = A x_k + B u_k + forcing_k`.
/// Returns the final state.
pub fn run_on_linear_model<C, E>(
    ctrl: &mut C,
    lin: &LinearModel,
    truth: &TruthModel,
    x0: StateVector,
    steps: usize,
    mut each: impl FnMut(usize, &C, &StateVector, &Command) -> Result<(), E>,
) -> Result<StateVector, E>
where
    C: Controller + ?Sized,
    E: From<ControllerError>,
{
    let n = ctrl.horizon().max(1);
    let mut x = x0;
    for k in 0..steps {
        let t = k as f64 * lin.dt;
        let forcing = lin.forcing_horizon(truth, t, n);
        let ctx = StepContext {
            t,
            x: &x,
            forcing: &forcing,
            operations: None,
            keep_out: None,
        };
        if k == 0 {
            ctrl.init(&ctx)?;
        }
        let cmd = ctrl.step(&ctx)?;
        each(k, ctrl, &x, &cmd)?;
        x = lin.step(&x, &cmd.u, &forcing[0]);
    }
    Ok(x)
}

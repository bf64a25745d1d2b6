//! A whole run in one call: [`simulate`] builds a [`ClosedLoop`] with the caller's controller
//! and quantizer and steps it to the end.

use crate::closed_loop::{ClosedLoop, Role};
use crate::error::SimulationError;
use crate::navigation::Navigation;
use crate::output::RunOutput;
use crate::setup::LoopSetup;
use geokeep_controllers::controller::{Controller, SolveStatus};
use geokeep_quantizers::Quantizer;

/// Runs `controller` and `quantizer` in closed loop with the truth of `setup`, with the
/// navigation of its `navigation` table. `progress(fraction)` is called once per period.
pub fn simulate<'a>(
    setup: LoopSetup,
    controller: &'a mut (dyn Controller + Send + 'a),
    quantizer: &'a mut (dyn Quantizer + 'a),
    progress: impl FnMut(f64),
) -> Result<RunOutput, SimulationError> {
    ClosedLoop::new(setup, Role::Borrowed(controller), Role::Borrowed(quantizer))?.run(progress)
}

/// [`simulate`] with the run's navigation built by the caller (`None`: exact knowledge).
pub fn simulate_with<'a>(
    setup: LoopSetup,
    controller: &'a mut (dyn Controller + Send + 'a),
    quantizer: &'a mut (dyn Quantizer + 'a),
    navigation: Option<Navigation>,
    progress: impl FnMut(f64),
) -> Result<RunOutput, SimulationError> {
    let (c, q) = (Role::Borrowed(controller), Role::Borrowed(quantizer));
    ClosedLoop::with_navigation(setup, c, q, navigation).run(progress)
}

/// Whether a status counts as a solver failure in the statistics.
pub fn is_failure(s: SolveStatus) -> bool {
    matches!(
        s,
        SolveStatus::Infeasible | SolveStatus::TimeLimit | SolveStatus::Failed
    )
}

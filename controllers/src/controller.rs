//! The controller interface (docs/architecture.md §6), in the spirit of argmin's `Solver`: a
//! controller is set up once ([`Controller::init`]) and then asked for one command per control
//! period ([`Controller::step`]).
//!
//! Controllers see the plant only through the shared, read-only linear model
//! (`Arc<geokeep_model::linear::LinearModel>`, paper eq. 7) they are built with, and through the
//! [`StepContext`] of each period: the measured linear state and the forecast forcing over the
//! horizon. A solver that fails to find a solution is an *outcome* ([`SolveStatus`]), reported
//! in the [`Command`]; [`ControllerError`] is reserved for bugs and bad configuration.

use crate::keep_out::KeepOut;
use crate::riccati::RiccatiError;
use geokeep_model::error::ConfigError;
use geokeep_model::firing::FiringSchedule;
use geokeep_model::linear::{idx, InputVector, StateVector};
use geokeep_model::operations::PlanningContext;
use geokeep_qp::QpError;
use serde::{Deserialize, Serialize};
use std::time::Duration;
use thiserror::Error;

/// What a controller is given each control period.
#[derive(Debug, Clone, Copy)]
pub struct StepContext<'a> {
    /// Time of the period's start (s after the epoch).
    pub t: f64,
    /// The measured linear state x(t) (21).
    pub x: &'a StateVector,
    /// Forecast forcing of the next periods, `f_k = ∫₀^Δt e^{A(Δt−s)} B_w ŵ(t + kΔt + s) ds`,
    /// one entry per step, at least [`Controller::horizon`] long.
    pub forcing: &'a [StateVector],
    /// The thrusters' operating rules over the horizon (usable fraction per step and thruster,
    /// dwell rules, each thruster's burn in progress; [`geokeep_model::operations`]); `None`
    /// for the idealised thruster, which may fire at any time. A controller that ignores it
    /// still cannot cheat: the simulator delivers only what the rules allow.
    pub operations: Option<&'a PlanningContext>,
    /// The keep-out bounds of a coordinated fleet over the horizon ([`crate::keep_out`]):
    /// where the others' predicted trajectories say this satellite must not go. `None` outside
    /// a coordinated fleet; a controller built without keep-out rows refuses bounds
    /// ([`ControllerError::NoKeepOut`]).
    pub keep_out: Option<&'a KeepOut>,
}

impl StepContext<'_> {
    /// Checks that the state is finite and the forecast covers `horizon` steps.
    pub fn check(&self, horizon: usize) -> Result<(), ControllerError> {
        if !self.t.is_finite() {
            return Err(ControllerError::NonFinite("t"));
        }
        if self.x.iter().any(|v| !v.is_finite()) {
            return Err(ControllerError::NonFinite("x"));
        }
        if self.forcing.len() < horizon {
            return Err(ControllerError::ShortForecast {
                needed: horizon,
                got: self.forcing.len(),
            });
        }
        if self.forcing[..horizon]
            .iter()
            .any(|f| f.iter().any(|v| !v.is_finite()))
        {
            return Err(ControllerError::NonFinite("forcing"));
        }
        Ok(())
    }
}

/// How a step's solve ended. Everything but `Optimal` is still a usable command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Solved to the requested tolerance (or a closed-form law such as the LQR).
    Optimal,
    /// Solved to a reduced accuracy.
    Inaccurate,
    /// The problem was infeasible; the command is the controller's safe choice.
    Infeasible,
    /// The solver hit its time or iteration limit; the command is its best iterate.
    TimeLimit,
    /// The solver failed and the controller fell back (e.g. to the shifted previous plan).
    Fallback,
    /// The solver failed numerically (or its back-end reported an error) and there was no
    /// plan to fall back on; the command is zero input.
    Failed,
}

impl SolveStatus {
    /// The name used in outputs (`"optimal"`, `"time_limit"`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            SolveStatus::Optimal => "optimal",
            SolveStatus::Inaccurate => "inaccurate",
            SolveStatus::Infeasible => "infeasible",
            SolveStatus::TimeLimit => "time_limit",
            SolveStatus::Fallback => "fallback",
            SolveStatus::Failed => "failed",
        }
    }
}

/// Solver statistics of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveStats {
    /// Solver iterations (0 for closed-form laws).
    pub iterations: usize,
    /// Wall-clock time of the step.
    pub solve_time: Duration,
    /// Branch-and-bound nodes explored (0 for controllers without branching).
    pub nodes: usize,
}

/// A controller's output for one period: the input u (8; `u_i = [sin γ_i f_i, cos γ_i f_i]`,
/// held over the period) with its status and statistics, and, for a controller that decides
/// the on/off timing itself, the firings that deliver it.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// The commanded input (N).
    pub u: InputVector,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Statistics.
    pub stats: SolveStats,
    /// The controller's own firing schedule for the period, when it plans one: the simulator
    /// then hands it to the truth as it is, and the quantizer is not asked. `None` for
    /// controllers that command a continuous `u` (the quantizer turns it into firings).
    pub schedule: Option<FiringSchedule>,
}

impl Command {
    /// A command without a firing schedule of its own.
    pub fn new(u: InputVector, status: SolveStatus, stats: SolveStats) -> Self {
        Self {
            u,
            status,
            stats,
            schedule: None,
        }
    }
}

/// Bugs and bad configuration (not solver outcomes).
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ControllerError {
    /// A rejected configuration value.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The DARE behind a gain or terminal cost could not be solved.
    #[error("Riccati equation: {0}")]
    Riccati(#[from] RiccatiError),
    /// The forecast is shorter than the horizon.
    #[error("forecast has {got} steps, the controller needs {needed}")]
    ShortForecast {
        /// Steps needed.
        needed: usize,
        /// Steps given.
        got: usize,
    },
    /// NaN or infinity in the step context.
    #[error("non-finite {0} in the step context")]
    NonFinite(&'static str),
    /// `step` before `init`.
    #[error("step called before init")]
    NotInitialised,
    /// A back-end reported malformed input (a bug in the problem set-up).
    #[error("solver back-end: {0}")]
    Backend(#[from] QpError),
    /// A controller defined outside geokeep failed (a Python controller raised); the message
    /// is its own.
    #[error("{0}")]
    External(String),
    /// Keep-out bounds given to a controller built without keep-out rows.
    #[error(
        "keep-out bounds given to a controller built without keep-out rows \
         (build it with the fleet's separation, BuildContext::keep_out_m)"
    )]
    NoKeepOut,
    /// Keep-out bounds shorter than the horizon.
    #[error("keep-out bounds cover {got} steps, the controller needs {needed}")]
    ShortKeepOut {
        /// Steps needed.
        needed: usize,
        /// Steps given.
        got: usize,
    },
}

/// A receding-horizon (or static) feedback law on the linear model of eq. 7.
pub trait Controller {
    /// Short name for outputs and logs (`"lqr"`, `"qp_mpc"`, …).
    fn name(&self) -> &str;

    /// Number of forecast steps [`StepContext::forcing`] must hold (0 when the forecast is not
    /// used).
    fn horizon(&self) -> usize;

    /// Called once, with the first period's context, before the first [`Controller::step`]:
    /// build and factor what does not change from step to step. By default it only checks
    /// the context against [`Controller::horizon`].
    fn init(&mut self, ctx: &StepContext<'_>) -> Result<(), ControllerError> {
        ctx.check(self.horizon())
    }

    /// The command for the period starting at `ctx.t`.
    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError>;

    /// The positions δr_h of x_1 … x_N that the plan of the last [`Controller::step`]
    /// predicts (in the coordinates of [`StepContext::x`]), when that step solved a plan of
    /// its own; `None` otherwise (a fallback, a failure, a controller without a plan). A
    /// coordinated fleet exchanges them ([`crate::keep_out`]).
    fn predicted_positions(&self) -> Option<Vec<nalgebra::Vector3<f64>>> {
        None
    }
}

/// The positions δr_h of predicted states.
pub fn positions_of(states: &[StateVector]) -> Vec<nalgebra::Vector3<f64>> {
    states
        .iter()
        .map(|x| x.fixed_rows::<3>(idx::DR).into_owned())
        .collect()
}

/// Clips `u` component-wise to the box `0 ≤ u ≤ u_max` of eq. 8–9; returns the clipped input
/// and whether any component was changed.
pub fn saturate(u: &InputVector, u_max: &InputVector) -> (InputVector, bool) {
    let mut out = *u;
    let mut clipped = false;
    for (v, m) in out.iter_mut().zip(u_max.iter()) {
        let c = v.clamp(0.0, *m);
        if c != *v {
            clipped = true;
        }
        *v = c;
    }
    (out, clipped)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn context_checks() {
        let x = StateVector::zeros();
        let f = vec![StateVector::zeros(); 3];
        let ctx = StepContext {
            t: 0.0,
            x: &x,
            forcing: &f,
            operations: None,
            keep_out: None,
        };
        ctx.check(3).unwrap();
        assert_eq!(
            ctx.check(4).unwrap_err(),
            ControllerError::ShortForecast { needed: 4, got: 3 }
        );
        let mut bad = x;
        bad[4] = f64::NAN;
        let ctx = StepContext { x: &bad, ..ctx };
        assert_eq!(ctx.check(0).unwrap_err(), ControllerError::NonFinite("x"));
    }

    #[test]
    fn saturation_and_status_names() {
        let u = InputVector::from_column_slice(&[-1.0, 0.05, 0.2, 0.0, 0.1, 0.3, -0.0, 0.01]);
        let (s, c) = saturate(&u, &InputVector::repeat(0.1));
        assert!(c);
        assert_eq!(s.as_slice(), &[0.0, 0.05, 0.1, 0.0, 0.1, 0.1, 0.0, 0.01]);
        assert_eq!(
            serde_json::to_string(&SolveStatus::TimeLimit).unwrap(),
            "\"time_limit\""
        );
        assert_eq!(SolveStatus::TimeLimit.as_str(), "time_limit");
        // Every status is written under the same name by serde and by `as_str` (the
        // timeseries' status column), and a numerical failure has its own.
        for st in [
            SolveStatus::Optimal,
            SolveStatus::Inaccurate,
            SolveStatus::Infeasible,
            SolveStatus::TimeLimit,
            SolveStatus::Fallback,
            SolveStatus::Failed,
        ] {
            let json = serde_json::to_string(&st).unwrap();
            assert_eq!(json, format!("\"{}\"", st.as_str()));
        }
        assert_eq!(SolveStatus::Failed.as_str(), "failed");
    }
}

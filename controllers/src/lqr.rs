//! The LQR baseline (docs/architecture.md §6): the infinite-horizon gain of the discrete model
//! (eq. 7) for the same Q and R as the MPC (eq. 10), saturated to the input box of eq. 8–9:
//!
//! `u = sat_[0, f_max](−K x)`,  `K = (R + B_dᵀ P B_d)⁻¹ B_dᵀ P A_d`, P from the DARE.
//!
//! The forecast is not used. The law is optimal only while no component clips. The box is
//! one-sided — every admissible firing pushes towards nadir or sideways, never anti-nadir — and
//! the clipped law is positively homogeneous (the lower bound is 0), so whether the loop
//! converges depends on the weights, not on the size of the offset: on the discrete model it
//! converges with the position weights in km (`position_unit = "km"`) and drifts away with the
//! SI-metre weights, whose unconstrained gain relies on symmetric ± commands
//! (`controllers/tests/integration/lqr.rs`).

use crate::controller::{
    saturate, Command, Controller, ControllerError, SolveStats, SolveStatus, StepContext,
};
use crate::registered::{BuildContext, Registered};
use crate::riccati::dare_fixed;
use crate::weights::MpcWeights;
use geokeep_model::error::{Checked, ConfigError, Validate};
use geokeep_model::linear::{InputVector, LinearModel, NU, NX};
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// The `[controller.lqr]` table: the LQR has no settings of its own (it uses the shared
/// weights).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LqrConfig {}

impl Validate for LqrConfig {
    fn validate(&self, _prefix: &str) -> Result<(), ConfigError> {
        Ok(())
    }
}

/// The saturated LQR law.
#[derive(Debug, Clone)]
pub struct LqrController {
    model: Arc<LinearModel>,
    k: SMatrix<f64, NU, NX>,
    p: SMatrix<f64, NX, NX>,
    u_max: InputVector,
    steps: u64,
    saturated_steps: u64,
    initialised: bool,
}

impl LqrController {
    /// Solves the DARE for `(A_d, B_d, Q, R)` of `weights` (validated here).
    pub fn new(
        model: Arc<LinearModel>,
        weights: Checked<&MpcWeights>,
    ) -> Result<Self, ControllerError> {
        let q = weights.q_matrix();
        let r = weights.r_matrix(&model.geometry);
        let (p, k) = dare_fixed(&model.a_d, &model.b_d, &q, &r)?;
        let u_max = model.u_max();
        Ok(Self {
            model,
            k,
            p,
            u_max,
            steps: 0,
            saturated_steps: 0,
            initialised: false,
        })
    }

    /// The gain K (u = −K x before saturation).
    pub fn gain(&self) -> &SMatrix<f64, NU, NX> {
        &self.k
    }

    /// The DARE solution P.
    pub fn riccati_solution(&self) -> &SMatrix<f64, NX, NX> {
        &self.p
    }

    /// The model the gain was computed for.
    pub fn model(&self) -> &Arc<LinearModel> {
        &self.model
    }

    /// The unsaturated law `−K x`.
    pub fn unsaturated(&self, x: &geokeep_model::linear::StateVector) -> InputVector {
        -(self.k * x)
    }

    /// Steps taken and steps in which at least one component was clipped.
    pub fn saturation_count(&self) -> (u64, u64) {
        (self.steps, self.saturated_steps)
    }
}

impl Registered for LqrController {
    const NAME: &'static str = "lqr";
    const HELP: &'static str = "saturated infinite-horizon LQR, a baseline that does not see \
                                the windows";
    type Settings = LqrConfig;

    fn horizon(_settings: &LqrConfig) -> usize {
        0
    }

    fn build(
        ctx: &BuildContext<'_>,
        _settings: Checked<&LqrConfig>,
    ) -> Result<Self, ControllerError> {
        if ctx.keep_out_m.is_some() {
            return Err(geokeep_model::error::ConfigError::invalid(
                "controller.kind",
                "\"lqr\"",
                "has no horizon to keep a coordinated fleet apart on (fleet.strategy = \
                 \"coordinated\"); use \"qp-mpc\" or \"milp-mpc\"",
            )
            .into());
        }
        Self::new(ctx.model.clone(), ctx.weights)
    }
}

impl Controller for LqrController {
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    fn horizon(&self) -> usize {
        0
    }

    fn init(&mut self, ctx: &StepContext<'_>) -> Result<(), ControllerError> {
        ctx.check(0)?;
        self.steps = 0;
        self.saturated_steps = 0;
        self.initialised = true;
        Ok(())
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        if !self.initialised {
            return Err(ControllerError::NotInitialised);
        }
        let t0 = Instant::now();
        ctx.check(0)?;
        let (u, clipped) = saturate(&self.unsaturated(ctx.x), &self.u_max);
        self.steps += 1;
        if clipped {
            self.saturated_steps += 1;
        }
        Ok(Command {
            u,
            status: SolveStatus::Optimal,
            stats: SolveStats {
                iterations: 0,
                solve_time: t0.elapsed(),
                ..SolveStats::default()
            },
            schedule: None,
        })
    }
}

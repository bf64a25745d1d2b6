//! The paper's linear MPC (eq. 10) as a condensed QP.
//!
//! ```text
//! min  x_Nᵀ P x_N + Σ_{k<N} x_kᵀ Q x_k + u_kᵀ R u_k  (+ ρ Σ s + q_s Σ s²)
//! s.t. x_{k+1} = A_d x_k + B_d u_k + f_k,   x_0 = x(t)                         (eq. 7)
//!      0 ≤ u_k ≤ f_max                                                        (eq. 8–9)
//!      |δr_{h,2}| ≤ r̄ tan λ1 + s, |δr_{h,3}| ≤ r̄ tan λ2 + s, |δθ_i| ≤ θ_max + s,  s ≥ 0
//! ```
//!
//! The state bounds are **soft**: one slack per bounded output and step (k = 1 … N), measured in
//! units of its window half-width, with an exact L1 penalty ρ (plus a small quadratic term that
//! keeps the Hessian positive definite), so the QP is always feasible and the honest measure of
//! violations is the truth. The forcing `f_k` is the exact-discretised disturbance forecast
//! ([`LinearModel::forcing`]); `P` is the DARE solution for the same `Q` and `R`.
//!
//! The QP is the condensed one of [`crate::mpc::condense`], shared with the MILP MPC: built
//! once, with only the free response, the linear term and the row bounds updated each step.
//!
//! Options beyond the paper: the horizon; the split horizon of Caverly, Di Cairano and Weiss
//! (ACC 2018; TCST 2021), a short horizon `N_i` on the inclination states (the out-of-plane
//! δr_{h,3}, δṙ_{h,3}) and the full `N` on the rest ([`QpMpcConfig::inclination_horizon`]); the
//! exact magnitude limit ‖u_i‖₂ ≤ f_max as a
//! second-order cone (Clarabel only); absolute gimbal-range limits γ_min ≤ γ_i ≤ γ_max as the
//! linear rows `u_sin − tan γ_max u_cos ≤ 0 ≤ u_sin − tan γ_min u_cos`.

use crate::controller::{
    positions_of, Command, Controller, ControllerError, SolveStats, StepContext,
};
use crate::mpc::{
    command_status, exchange, keep_out_due, register_mpc, start_step, CondenseOptions, CondensedQp,
    KeepOutQp, LastPlan, StateBounds, NY,
};
use crate::registered::Registered;
use crate::weights::MpcWeights;
use geokeep_model::error::{require_finite, require_positive, Checked, ConfigError, Validate};
use geokeep_model::linear::{InputVector, LinearModel, StateVector, NU, NX};
use geokeep_qp::{
    ActiveSetSettings, ActiveSetSolver, ClarabelSettings, ClarabelSolver, QpProblem, QpSolution,
    QpSolver, SoftBoundSolver, StageData, StageQp, StagewiseSettings, StagewiseSolver,
};
use nalgebra::{DMatrix, DVector, SMatrix};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Which QP back-end the MPC runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum QpBackend {
    /// The project's warm-started dual active-set solver (fast; no cones).
    #[default]
    #[serde(rename = "active-set")]
    ActiveSet,
    /// Clarabel's interior-point solver on the sparse form (reference; cones).
    #[serde(rename = "clarabel")]
    Clarabel,
    /// The interior point on the stage-wise form with a Riccati factorisation
    /// ([`geokeep_qp::stagewise`]): an iteration costs O(N), for long horizons.
    #[serde(rename = "riccati")]
    Riccati,
}

impl QpBackend {
    /// The name used in configuration files.
    pub fn as_str(self) -> &'static str {
        match self {
            QpBackend::ActiveSet => "active-set",
            QpBackend::Clarabel => "clarabel",
            QpBackend::Riccati => "riccati",
        }
    }
}

/// Settings of the QP MPC. `Default` is the paper (N = 15) with soft state bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QpMpcConfig {
    /// Prediction horizon N (steps of Δt).
    pub horizon: usize,
    /// QP back-end.
    pub backend: QpBackend,
    /// Exact L1 penalty ρ per unit of slack (a slack of 1 is a full window half-width).
    pub slack_penalty: f64,
    /// Quadratic slack weight q_s (keeps the Hessian positive definite).
    pub slack_quadratic: f64,
    /// Impose ‖u_i‖₂ ≤ f_max as a second-order cone (Clarabel only).
    pub magnitude_cone: bool,
    /// Absolute gimbal range `[γ_min, γ_max]` (deg) for every thruster; none by default.
    /// `γ_min = γ_max` fixes the gimbal (at γ̄: thrust through the centre of mass).
    pub gimbal_limits_deg: Option<[f64; 2]>,
    /// Keep the input box `0 ≤ u ≤ f_max` (eq. 8–9). Off only for validation against the LQR.
    pub input_bounds: bool,
    /// Warm-start each solve from the previous one (active-set back-end).
    pub warm_start: bool,
    /// Solve the QP without slacks first and keep its answer when it is the soft QP's optimum
    /// (feasible, every soft-bound multiplier below `slack_penalty`); otherwise solve the soft
    /// QP ([`geokeep_qp::soft`]; active-set back-end). Same optimum, a smaller QP. Default true.
    pub hard_first: bool,
    /// The split horizon (Caverly, Di Cairano, Weiss, ACC 2018): the inclination states
    /// δr_{h,3}, δṙ_{h,3} are weighted on x_1 … x_{N_i} only, with the terminal weight P's
    /// inclination block at x_{N_i}, while every other state keeps the full horizon N and its
    /// terminal P at x_N. The latitude bound stays on the whole horizon (the window is a
    /// constraint, not a preference). Absent (the paper): N_i = N.
    pub inclination_horizon: Option<usize>,
}

impl Default for QpMpcConfig {
    fn default() -> Self {
        Self {
            horizon: 15,
            backend: QpBackend::ActiveSet,
            // ρ = 1e6 per window half-width: a 1 % violation costs as much as ~100 thruster-hours
            // at f_max under the paper's R, far above the multipliers of the state bounds with
            // either length unit, while keeping the QP well scaled (at ρ = 1e8 the active-set
            // solver still converges, but the interior-point reference no longer agrees with
            // it to 1e-6 f_max on the closed-loop QPs).
            slack_penalty: 1e6,
            slack_quadratic: 1e3,
            magnitude_cone: false,
            gimbal_limits_deg: None,
            input_bounds: true,
            warm_start: true,
            hard_first: true,
            inclination_horizon: None,
        }
    }
}

impl QpMpcConfig {
    /// What the condensed QP is built from.
    pub(crate) fn condense_options(&self) -> CondenseOptions {
        CondenseOptions {
            horizon: self.horizon,
            inclination_horizon: self.inclination_horizon,
            slack_penalty: self.slack_penalty,
            slack_quadratic: self.slack_quadratic,
            gimbal_limits_deg: self.gimbal_limits_deg,
            input_bounds: self.input_bounds,
            magnitude_cone: self.magnitude_cone,
            keep_out_m: None,
        }
    }
}

impl Validate for QpMpcConfig {
    /// Checks every field; `prefix` is the TOML path of this table.
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        if self.horizon == 0 || self.horizon > 200 {
            return Err(ConfigError::invalid(
                format!("{prefix}.horizon"),
                self.horizon,
                "must be in 1..=200",
            ));
        }
        require_positive(&format!("{prefix}.slack_penalty"), self.slack_penalty)?;
        require_positive(&format!("{prefix}.slack_quadratic"), self.slack_quadratic)?;
        if let Some(ni) = self.inclination_horizon {
            if ni == 0 || ni > self.horizon {
                return Err(ConfigError::invalid(
                    format!("{prefix}.inclination_horizon"),
                    ni,
                    format!("must be in 1..={} (the horizon)", self.horizon),
                ));
            }
        }
        if self.magnitude_cone && self.backend != QpBackend::Clarabel {
            return Err(ConfigError::invalid(
                format!("{prefix}.magnitude_cone"),
                true,
                "needs backend = \"clarabel\" (the active-set back-end has no cones)",
            ));
        }
        if let Some(g) = self.gimbal_limits_deg {
            require_finite(&format!("{prefix}.gimbal_limits_deg"), &g)?;
            if !(0.0..90.0).contains(&g[0]) || !(0.0..90.0).contains(&g[1]) || g[0] > g[1] {
                return Err(ConfigError::invalid(
                    format!("{prefix}.gimbal_limits_deg"),
                    format!("{g:?}"),
                    "must satisfy 0 ≤ γ_min ≤ γ_max < 90° (equal: a fixed gimbal)",
                ));
            }
        }
        Ok(())
    }
}

/// The QP MPC of eq. 10 (see the module docs).
pub struct QpMpc {
    model: Arc<LinearModel>,
    config: QpMpcConfig,
    bounds: StateBounds,
    qp: CondensedQp,
    backend: Box<dyn QpSolver>,
    last_solution: Option<QpSolution>,
    /// x_0 and the forcing of the most recent step (for its stage-wise form).
    last_inputs: Option<(StateVector, Vec<StateVector>)>,
    plan: LastPlan,
    /// The same QP with the keep-out rows of a coordinated fleet and its back-end, solved in
    /// the periods a neighbour bounds ([`Self::keeping_out`]).
    keep: KeepOutQp<Box<dyn QpSolver>>,
    /// The positions the last plan predicts, kept when the step had keep-out bounds.
    predicted: Option<Vec<nalgebra::Vector3<f64>>>,
}

impl std::fmt::Debug for QpMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QpMpc")
            .field("config", &self.config)
            .field("bounds", &self.bounds)
            .field("variables", &self.qp.nv)
            .field("rows", &self.qp.problem.m())
            .field("backend", &self.backend.name())
            .finish()
    }
}

impl QpMpc {
    /// Builds the condensed QP for `model` with the given weights, bounds and settings (all
    /// validated here), and sets up its back-end.
    pub fn new(
        model: Arc<LinearModel>,
        weights: Checked<&MpcWeights>,
        bounds: StateBounds,
        config: Checked<&QpMpcConfig>,
    ) -> Result<Self, ControllerError> {
        Self::keeping_out(model, weights, bounds, config, None)
    }

    /// [`Self::new`] with the keep-out rows of a coordinated fleet in units of the separation
    /// `keep_out_m` (m; [`crate::keep_out`]) when it is given. The stage-wise back-end holds
    /// no such rows and refuses it.
    pub fn keeping_out(
        model: Arc<LinearModel>,
        weights: Checked<&MpcWeights>,
        bounds: StateBounds,
        config: Checked<&QpMpcConfig>,
        keep_out_m: Option<f64>,
    ) -> Result<Self, ControllerError> {
        let (weights, config): (&MpcWeights, &QpMpcConfig) = (&weights, &config);
        if keep_out_m.is_some() && config.backend == QpBackend::Riccati {
            return Err(geokeep_model::error::ConfigError::invalid(
                "controller.qp_mpc.backend",
                "\"riccati\"",
                "holds no keep-out rows (fleet.strategy = \"coordinated\"); use \"active-set\" \
                 or \"clarabel\"",
            )
            .into());
        }
        let qp = CondensedQp::build(&model, weights, bounds, &config.condense_options(), None)?;
        let backend = make_backend(config, &qp)?;
        // With keep-out rows, a second QP that has them: the QP of a period that no neighbour
        // bounds is the one without them (open rows change no optimum), at its cost.
        let keep = keep_out_m
            .map(|d| {
                let options = CondenseOptions {
                    keep_out_m: Some(d),
                    ..config.condense_options()
                };
                let qp = CondensedQp::build(&model, weights, bounds, &options, None)?;
                let backend = make_backend(config, &qp)?;
                Ok::<_, ControllerError>(Box::new((qp, backend)))
            })
            .transpose()?;
        Ok(Self {
            model,
            config: config.clone(),
            bounds,
            qp,
            backend,
            last_solution: None,
            last_inputs: None,
            plan: LastPlan::default(),
            keep,
            predicted: None,
        })
    }

    /// The settings.
    pub fn config(&self) -> &QpMpcConfig {
        &self.config
    }

    /// The terminal weight P (DARE solution).
    pub fn terminal_weight(&self) -> &SMatrix<f64, NX, NX> {
        &self.qp.p
    }

    /// The prediction matrix Γ (21N × 8N).
    pub fn prediction_matrix(&self) -> &DMatrix<f64> {
        &self.qp.gamma
    }

    /// The QP of the most recent step (H, A fixed; f and bounds of that step).
    pub fn last_problem(&self) -> &QpProblem {
        &self.qp.problem
    }

    /// The QP of the most recent step in its stage-wise form: the fixed part and the natural
    /// data (x_0, the forecast forcing; [`geokeep_qp::stagewise`]). Its objective is the
    /// condensed one plus [`Self::free_cost`].
    pub fn last_stage_problem(&self) -> Option<(&StageQp, StageData)> {
        let stage = self.qp.stage.as_ref()?;
        let (x0, forcing) = self.last_inputs.as_ref()?;
        Some((stage, self.qp.stage_data(x0, forcing)))
    }

    /// The cost of the free response of the most recent step: eq. 10's cost is the QP
    /// objective plus this.
    pub fn free_cost(&self) -> f64 {
        self.qp.free_cost()
    }

    /// The back-end's solution of the most recent step.
    pub fn last_solution(&self) -> Option<&QpSolution> {
        self.last_solution.as_ref()
    }

    /// Steps that fell back to the previous plan.
    pub fn fallbacks(&self) -> u64 {
        self.plan.fallbacks()
    }

    /// Forget warm-start information (the next solve is cold).
    pub fn reset_warm_start(&mut self) {
        self.backend.reset_warm_start();
    }

    /// The predicted states x_1 … x_N of the last solution.
    pub fn predicted_states(&self) -> Option<Vec<StateVector>> {
        let sol = self.last_solution.as_ref()?;
        Some(self.qp.predicted_states(&sol.x))
    }
}

/// The back-end of `config` set up on `qp`.
fn make_backend(
    config: &QpMpcConfig,
    qp: &CondensedQp,
) -> Result<Box<dyn QpSolver>, ControllerError> {
    let problem = &qp.problem;
    Ok(match config.backend {
        QpBackend::ActiveSet => {
            let settings = ActiveSetSettings {
                warm_start: config.warm_start,
                ..ActiveSetSettings::default()
            };
            if config.hard_first {
                // The working set shifted by one period (`SoftBoundSolver::set_shift`)
                // saves 40 % of the iterations but not time (the shifted set is factorised
                // afresh; `cargo bench --bench qp`), so the same set is reused.
                Box::new(SoftBoundSolver::new(problem, settings)?)
            } else {
                Box::new(ActiveSetSolver::new(problem, settings)?)
            }
        }
        QpBackend::Clarabel => Box::new(ClarabelSolver::new(problem, ClarabelSettings::default())?),
        QpBackend::Riccati => {
            let stage = qp.stage.as_ref().expect("the QP MPC has no extra rows");
            Box::new(StagewiseSolver::new(stage, StagewiseSettings::default())?)
        }
    })
}

/// Move `offset` of plan `z`, clamped to `[0, f_max]` when the input box is imposed
/// (`f_max` is `None` otherwise).
fn plan_move(z: &DVector<f64>, offset: usize, f_max: Option<f64>) -> InputVector {
    let mut u = InputVector::from_column_slice(z.rows(NU * offset, NU).as_slice());
    if let Some(f_max) = f_max {
        u.iter_mut().for_each(|v| *v = v.clamp(0.0, f_max));
    }
    u
}

register_mpc!(
    QpMpc,
    QpMpcConfig,
    "qp-mpc",
    "the paper's linear MPC (eq. 10), a QP with soft state bounds",
);

impl Controller for QpMpc {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn horizon(&self) -> usize {
        self.qp.n
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        // A period a neighbour bounds is solved on the QP with the keep-out rows.
        let swap = keep_out_due(self.keep.is_some(), ctx)?;
        if swap {
            exchange(&mut self.qp, &mut self.backend, &mut self.keep);
        }
        let out = self.solve_step(ctx);
        if ctx.keep_out.is_some() {
            self.predicted = self
                .last_solution
                .as_ref()
                .filter(|s| out.is_ok() && s.status.is_solved())
                .map(|s| positions_of(&self.qp.predicted_states(&s.x)));
        }
        if swap {
            exchange(&mut self.qp, &mut self.backend, &mut self.keep);
        }
        out
    }

    fn predicted_positions(&self) -> Option<Vec<nalgebra::Vector3<f64>>> {
        self.predicted.clone()
    }
}

impl QpMpc {
    /// One step on the QP in place (`self.qp`, `self.backend`).
    fn solve_step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        let start = start_step(&mut self.qp, &self.model, ctx)?;
        let (x0, forcing) = self
            .last_inputs
            .get_or_insert_with(|| (StateVector::zeros(), Vec::new()));
        *x0 = *ctx.x;
        forcing.clear();
        forcing.extend(ctx.forcing.iter().take(self.qp.n));
        // The operating rules over the horizon (outages known to the controller, forbidden
        // eclipses) as time-varying input bounds.
        let usable = ctx.operations.map(|o| &o.usable[..]);
        self.qp.set_input_limits(usable, self.model.geometry.f_max);
        let sol = self.backend.solve(&self.qp.problem.data)?;
        let iterations = sol.iterations;
        let solved = sol.status.is_solved();
        if !solved {
            // The command falls back to the next move of the last good plan, if there is one.
            self.reset_warm_start();
        }
        let f_max = self
            .config
            .input_bounds
            .then_some(self.model.geometry.f_max);
        let (u, status) = self.plan.command(
            solved.then_some(&sol.x),
            self.qp.n,
            command_status(sol.status),
            |z, k| plan_move(z, k, f_max),
        );
        self.last_solution = Some(sol);
        let stats = SolveStats {
            iterations,
            solve_time: start.elapsed(),
            ..SolveStats::default()
        };
        Ok(Command::new(u, status, stats))
    }
}

/// Number of decision variables of the condensed QP for horizon `n` (inputs and slacks) with
/// every window finite.
pub fn variable_count(n: usize) -> usize {
    (NU + NY) * n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_validation_names_fields() {
        let c = QpMpcConfig {
            horizon: 0,
            ..QpMpcConfig::default()
        };
        let e = c.validate("controller.qp_mpc").unwrap_err().to_string();
        assert!(
            e.contains("controller.qp_mpc.horizon") && e.contains('0'),
            "{e}"
        );
        let c = QpMpcConfig {
            magnitude_cone: true,
            ..QpMpcConfig::default()
        };
        assert!(c
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("x.magnitude_cone"));
        let c = QpMpcConfig {
            gimbal_limits_deg: Some([50.0, 30.0]),
            ..QpMpcConfig::default()
        };
        assert!(c
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("x.gimbal_limits_deg"));
        QpMpcConfig::default().validate("x").unwrap();
        assert_eq!(variable_count(15), 195);
        for bad in [0, 16] {
            let c = QpMpcConfig {
                inclination_horizon: Some(bad),
                ..QpMpcConfig::default()
            };
            let e = c.validate("x").unwrap_err().to_string();
            assert!(
                e.contains("x.inclination_horizon") && e.contains(&bad.to_string()),
                "{e}"
            );
        }
    }
}

/// Closed-loop QP recordings for benches and tests (not a stable API).
#[doc(hidden)]
pub mod testing {
    use super::{QpMpc, QpMpcConfig};
    use crate::controller::ControllerError;
    use crate::mpc::StateBounds;
    use crate::weights::MpcWeights;
    use geokeep_model::attitude::AttitudeLoopConfig;
    use geokeep_model::error::Checked;
    use geokeep_model::forces::PerturbationConfig;
    use geokeep_model::linear::{idx, LinearModel, StateVector};
    use geokeep_model::truth::{IntegratorConfig, TruthModel};
    use geokeep_qp::QpProblem;
    use std::sync::Arc;

    /// The paper's truth model over `span` seconds from 2017-01-01, its linear model at
    /// Δt = 1 h and the paper's MPC on it (default weights, paper windows, `config`).
    fn paper_mpc(span: f64, config: &QpMpcConfig) -> (TruthModel, Arc<LinearModel>, QpMpc) {
        paper_mpc_at(span, config, 3600.0)
    }

    /// As [`paper_mpc`] with the control period `dt` (s).
    fn paper_mpc_at(
        span: f64,
        config: &QpMpcConfig,
        dt: f64,
    ) -> (TruthModel, Arc<LinearModel>, QpMpc) {
        let truth = TruthModel::at_epoch(
            "2017-01-01T00:00:00Z",
            span,
            &PerturbationConfig::default(),
            &AttitudeLoopConfig::default(),
            &IntegratorConfig::default(),
        )
        .expect("valid epoch");
        let lin = Arc::new(LinearModel::new(&truth, dt).expect("paper linear model"));
        let weights = MpcWeights::default();
        let mpc = QpMpc::new(
            lin.clone(),
            Checked::new_ref(&weights, "controller.weights").expect("paper weights"),
            StateBounds::paper(lin.r_bar),
            Checked::new_ref(config, "controller.qp_mpc").expect("a valid configuration"),
        )
        .expect("paper MPC");
        (truth, lin, mpc)
    }

    /// The shift of the constraints from one period to the next of the MPC that
    /// [`record_closed_loop`] runs (see `SoftBoundSolver::set_shift`).
    pub fn closed_loop_shift(config: &QpMpcConfig) -> Vec<Option<usize>> {
        paper_mpc(86_400.0 * 3.0, config).2.qp.shift_map()
    }

    /// The stage-wise form of the QP that [`record_closed_loop`] records (its condensed twin
    /// has the recorded QPs' H and A).
    pub fn closed_loop_stage(config: &QpMpcConfig) -> geokeep_qp::StageQp {
        closed_loop_stage_at(config, 3600.0)
    }

    /// As [`closed_loop_stage`] for the control period `dt` (s) of [`record_closed_loop_at`].
    pub fn closed_loop_stage_at(config: &QpMpcConfig, dt: f64) -> geokeep_qp::StageQp {
        paper_mpc_at(86_400.0 * 3.0, config, dt)
            .2
            .qp
            .stage
            .expect("the QP MPC has a stage-wise form")
    }

    /// The QPs of `steps` periods of the paper's MPC (default weights, paper windows, `config`)
    /// in closed loop on the discrete linear model of the paper's truth model (epoch
    /// 2017-01-01, Δt = 1 h) with the forecast forcing, starting at the J2-equilibrium radius
    /// offset δr_h1 = r̄((1 + 3/2 J2 (R_E/r̄)²)^{1/3} − 1). All share H and A.
    pub fn record_closed_loop(steps: usize, config: &QpMpcConfig) -> Vec<QpProblem> {
        record_closed_loop_at(steps, config, 3600.0)
    }

    /// As [`record_closed_loop`] with the control period `dt` (s).
    pub fn record_closed_loop_at(steps: usize, config: &QpMpcConfig, dt: f64) -> Vec<QpProblem> {
        const DAY: f64 = 86_400.0;
        let span = steps as f64 * dt + (config.horizon as f64 + 48.0) * dt + DAY;
        let (truth, lin, mut mpc) = paper_mpc_at(span, config, dt);
        let mut x = StateVector::zeros();
        x[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(lin.r_bar);
        let mut out = Vec::with_capacity(steps);
        crate::linear_loop::run_on_linear_model(&mut mpc, &lin, &truth, x, steps, |_, m, _, _| {
            out.push(m.last_problem().clone());
            Ok::<(), ControllerError>(())
        })
        .expect("MPC step");
        out
    }
}

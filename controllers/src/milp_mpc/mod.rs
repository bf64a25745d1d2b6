//! The MILP MPC: the QP MPC's problem (eq. 10) with one thruster at a time planned by the
//! controller.
//!
//! On the first `binary_horizon` steps N_b the inputs obey the one-at-a-time set
//!
//! ```text
//! Σ_i b_{i,k} ≤ 1,   0 ≤ u_{i,k} ≤ f_max b_{i,k}  (both components of u_i),   b_{i,k} ∈ {0, 1}
//! ```
//!
//! and after them its convex hull, so the tail stays a QP (`binary_horizon = horizon` is the
//! full MIQP). Everything else is the QP MPC's: the same linear model, forecast, weights, soft
//! state bounds with slacks, terminal cost and gimbal rows ([`crate::qp_mpc`], built by the same
//! code).
//!
//! **The convex hull.** A step's one-at-a-time set is the union of the four boxes
//! `B_i = {u : u_i ∈ [0, f_max]², u_j = 0 (j ≠ i)}`, each containing the origin. Its hull is
//! `{u = Σ_i λ_i v_i : v_i ∈ B_i, λ ≥ 0, Σ λ_i ≤ 1}`, i.e. `u ≥ 0`, `max(u_{i,s}, u_{i,c}) ≤
//! λ_i f_max`, `Σ λ_i ≤ 1`. Projecting out λ: `Σ_i max(u_{i,s}, u_{i,c}) ≤ f_max`, which is the
//! 16 linear rows
//!
//! ```text
//! Σ_i u_{i, c_i} ≤ f_max   for every choice c ∈ {sin, cos}⁴
//! ```
//!
//! on top of the box of eq. 8–9 (which they imply with `u ≥ 0`). The same rows are the LP
//! relaxation of the binaries (b_i ≥ max(u_i)/f_max), so a relaxed node of the branch and bound
//! is the relaxed QP with some inputs bounded to zero. Gimbal-range rows are homogeneous (a
//! cone), so the hull of the boxes cut by them is the hull rows and the gimbal rows together.
//!
//! **A tighter relaxation, exact on the one-at-a-time set.** The input cost of eq. 10 is
//! separable by thruster: `u_kᵀ R u_k = Σ_i u_iᵀ R_ii u_i` (R is block diagonal,
//! [`MpcWeights::r_matrix`]). On the hull two half firings cost half of one full firing, so
//! the relaxation underestimates the cost of serialising by up to the input cost itself, and
//! the tree has to close that gap step by step. With `tightened_relaxation` every binary step's
//! input cost is replaced by
//!
//! ```text
//! R̃_k:  uᵀ R̃ u = (Σ_i a_iᵀ u_i)² + Σ_i u_iᵀ (R_ii − a_i a_iᵀ) u_i = uᵀ R u + Σ_{i≠j} (a_iᵀu_i)(a_jᵀu_j)
//! ```
//!
//! with `a_i ≥ 0` and `a_iᵀ R_ii⁻¹ a_i ≤ κ² < 1`, so R̃ is positive definite (Schur complement).
//! On a point that fires at most one thruster the cross terms vanish: **the objective is the
//! same on every feasible point of the MIQP** (same optimum, same leaves), while on mixed points
//! of the hull (`u ≥ 0`) it is larger — a relaxation closer to the convex envelope
//! `(Σ_i ‖u_i‖_{R_ii})²` of the one-at-a-time cost (the perspective relaxation of Frangioni and
//! Gentile, 2006, to which it is the tangent at `a_i`; Atamtürk and Gómez's rank-one
//! strengthening is the same idea). The tangent is taken at the nominal torque-free gimbal angle
//! γ̄_i, where station-keeping firings sit: `a_i = κ R_ii d_i / √(d_iᵀ R_ii d_i)`,
//! `d_i = (sin γ̄_i, cos γ̄_i)`, with κ² = [`TIGHTENING_KAPPA2`]. It only changes H of the binary
//! steps; the hull tail keeps the QP MPC's cost.
//!
//! **Realisable as planned.** Each period of the plan fires at most one thruster, so its
//! boom's gimbal is set for it alone (the paper's §III caveat about two thrusters on one boom
//! driven at once does not arise). The command carries that thruster's input only; a PWM
//! quantizer downstream then fires exactly one thruster per period.
//!
//! **Operating rules** (`StepContext::operations`, [`operations`]). The usable fraction of each
//! thruster and step bounds its inputs, `0 ≤ u_{i,k} ≤ usable[k][i] f_max` (with the steps a
//! thruster is known to be unable to start at 0), through the condensed QP's input bounds; on
//! the binary steps start-up binaries price each ignition (`ignition_cost`, part of the
//! objective and of the gap), limit them per day and impose the minimum burn and pause in
//! whole periods, with the burn in progress at the period's start continuing without an
//! ignition. The formulation per back-end is in [`operations`]. Without operations, or with
//! rules that restrict nothing, every plan is the one of the idealised thruster, bit for bit.
//! With dwell rules a binary step's choice is a commitment: `Only(i)` keeps thruster i's burn
//! going (no other fires) even where its planned thrust is zero ([`MilpOutcome::choices`]).
//!
//! **Back-ends.** `bnb` ([`geokeep_qp::bnb`]): branch and bound over the project's
//! warm-started dual active-set QP, the paper's quadratic cost, with one exclusive set per
//! binary step ([`step_group`]). `highs` ([`highs`]): a MILP with L1 costs on HiGHS.
//!
//! **Stops and fallback.** A search ends optimal (to `mip_rel_gap`), or on the node limit
//! (deterministic, the primary stop) or the time limit (a safety net); each outcome is a
//! [`MilpStatus`]. On a limit the command is the best incumbent's first move with
//! [`SolveStatus::TimeLimit`] (counted in the run's `time_limit_hits`); with no incumbent, the
//! next move of the previous plan ([`SolveStatus::Fallback`], counted in
//! [`MilpMpc::fallbacks`]). A back-end failure without a plan is [`SolveStatus::Failed`].

pub mod highs;
pub mod operations;

use crate::controller::{
    Command, Controller, ControllerError, SolveStats, SolveStatus, StepContext,
};
use crate::mpc::{
    exchange, keep_out_due, register_mpc, start_step, CondensedQp, ExtraRows, KeepOutQp, LastPlan,
    StateBounds,
};
use crate::qp_mpc::QpMpcConfig;
use crate::registered::Registered;
use crate::weights::MpcWeights;
use geokeep_model::error::{require_finite, require_positive, Checked, ConfigError, Validate};
use geokeep_model::linear::{InputVector, LinearModel, NU};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::bnb::{
    AssignmentRules, BnbSettings, BnbStatus, BranchAndBound, Choice, ExclusiveSet,
};
use geokeep_qp::{QpProblem, INFINITY};
use nalgebra::{DMatrix, DVector};
use operations::PlanRules;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Duration;

/// Which solver plans the one-at-a-time inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MilpBackend {
    /// Branch and bound over the warm-started dual active-set QP (quadratic cost).
    #[default]
    Bnb,
    /// A MILP with L1 costs on HiGHS.
    Highs,
}

impl MilpBackend {
    /// The configuration name.
    pub fn as_str(self) -> &'static str {
        match self {
            MilpBackend::Bnb => "bnb",
            MilpBackend::Highs => "highs",
        }
    }
}

/// The `[controller.milp_mpc]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MilpMpcConfig {
    /// Prediction horizon N (steps of Δt).
    pub horizon: usize,
    /// Steps N_b (1 ≤ N_b ≤ N) with binaries; the convex hull after them.
    pub binary_horizon: usize,
    /// Back-end: `"bnb"` or `"highs"`.
    pub backend: MilpBackend,
    /// Wall-clock limit of one step's search (s): a safety net far above the typical solve,
    /// so that results do not depend on the machine's speed.
    pub time_limit_s: f64,
    /// Node limit of one step's search (`bnb`: node QPs; `highs`: its MIP node limit): the
    /// deterministic stop.
    pub node_limit: usize,
    /// Relative gap at which a search stops (on the full cost).
    pub mip_rel_gap: f64,
    /// Start from the previous step: the shifted previous plan as the first incumbent (MIP
    /// start on HiGHS) and, on `bnb`, the previous root's working set.
    pub warm_start: bool,
    /// Exact L1 penalty ρ per unit of slack (as the QP MPC's).
    pub slack_penalty: f64,
    /// Quadratic slack weight (as the QP MPC's).
    pub slack_quadratic: f64,
    /// Absolute gimbal range `[γ_min, γ_max]` (deg) for every thruster (as the QP MPC's).
    pub gimbal_limits_deg: Option<[f64; 2]>,
    /// Strengthen the relaxation of the binary steps' input cost with the rank-one terms of
    /// the module docs (`bnb`; exact on the one-at-a-time set, so it changes the search, not
    /// the optimum).
    pub tightened_relaxation: bool,
    /// L1 weights of the `highs` back-end.
    pub l1: highs::L1Weights,
}

impl Default for MilpMpcConfig {
    fn default() -> Self {
        let qp = QpMpcConfig::default();
        Self {
            horizon: qp.horizon,
            // Shorter binary horizons plan on the hull tail's simultaneous firings, which they
            // then do not get, and leave the station window (4 days on the truth with PWM:
            // N_b = 3 2.5 % of the time, N_b = 4 1.4 %, N_b = 6 none).
            binary_horizon: 6,
            backend: MilpBackend::Bnb,
            time_limit_s: 1.0,
            node_limit: 500,
            // 1 % of the full cost: at N_b = 6 a quarter of the nodes of 1e-4 (median 37
            // against 169 over 4 days) for the same Δv and windows.
            mip_rel_gap: 1e-2,
            warm_start: true,
            slack_penalty: qp.slack_penalty,
            slack_quadratic: qp.slack_quadratic,
            gimbal_limits_deg: qp.gimbal_limits_deg,
            tightened_relaxation: true,
            l1: highs::L1Weights::default(),
        }
    }
}

impl MilpMpcConfig {
    /// The QP MPC settings of the same problem (active-set back-end).
    pub fn qp_config(&self) -> QpMpcConfig {
        QpMpcConfig {
            horizon: self.horizon,
            slack_penalty: self.slack_penalty,
            slack_quadratic: self.slack_quadratic,
            gimbal_limits_deg: self.gimbal_limits_deg,
            warm_start: self.warm_start,
            ..QpMpcConfig::default()
        }
    }
}

impl Validate for MilpMpcConfig {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        self.qp_config().validate(prefix)?;
        if self.binary_horizon == 0 || self.binary_horizon > self.horizon {
            return Err(ConfigError::invalid(
                format!("{prefix}.binary_horizon"),
                self.binary_horizon,
                format!("must be in 1..={} (the horizon)", self.horizon),
            ));
        }
        require_positive(&format!("{prefix}.time_limit_s"), self.time_limit_s)?;
        if self.node_limit == 0 {
            return Err(ConfigError::invalid(
                format!("{prefix}.node_limit"),
                0,
                "must be at least 1",
            ));
        }
        require_finite(&format!("{prefix}.mip_rel_gap"), &[self.mip_rel_gap])?;
        if !(0.0..1.0).contains(&self.mip_rel_gap) {
            return Err(ConfigError::invalid(
                format!("{prefix}.mip_rel_gap"),
                self.mip_rel_gap,
                "must be in [0, 1)",
            ));
        }
        self.l1.validate(&format!("{prefix}.l1"))
    }
}

/// The 16 hull rows of every step (see the module docs) over `nv` variables.
fn hull_rows(n: usize, nv: usize, f_max: f64) -> ExtraRows {
    let per = 1 << N_THRUSTERS;
    let m = per * n;
    let mut rows = DMatrix::zeros(m, nv);
    for k in 0..n {
        for mask in 0..per {
            for i in 0..N_THRUSTERS {
                rows[(per * k + mask, NU * k + 2 * i + ((mask >> i) & 1))] = 1.0;
            }
        }
    }
    ExtraRows {
        rows,
        bl: DVector::from_element(m, -INFINITY),
        bu: DVector::from_element(m, f_max),
    }
}

/// κ² of the rank-one tightening (module docs): the share of the input cost along the nominal
/// firing direction moved into the cross-thruster terms. Below 1 so that `R_ii − a_i a_iᵀ`
/// stays positive definite along that direction (and H well conditioned).
pub const TIGHTENING_KAPPA2: f64 = 0.9;

/// The tangent vectors `a_i` of the rank-one tightening for the 2×2 blocks `R_ii` of `r` and the
/// nominal gimbal angles (module docs): nonnegative, with `a_iᵀ R_ii⁻¹ a_i ≤ κ²`.
pub fn tightening_vectors(
    r: &nalgebra::SMatrix<f64, NU, NU>,
    gamma_nominal: &[f64; N_THRUSTERS],
) -> [nalgebra::Vector2<f64>; N_THRUSTERS] {
    let kappa = TIGHTENING_KAPPA2.sqrt();
    std::array::from_fn(|i| {
        let rii: nalgebra::Matrix2<f64> = r.fixed_view::<2, 2>(2 * i, 2 * i).into_owned();
        let d = nalgebra::Vector2::new(gamma_nominal[i].sin(), gamma_nominal[i].cos());
        let dn = d.dot(&(rii * d)).sqrt();
        let mut a = (rii * d * (kappa / dn)).map(|v| v.max(0.0));
        // Clipping can only lengthen a in R⁻¹'s norm relative to the tangent in rare
        // geometries; rescale to keep aᵀR⁻¹a ≤ κ².
        let s = rii
            .try_inverse()
            .map_or(f64::INFINITY, |ri| a.dot(&(ri * a)));
        if s > TIGHTENING_KAPPA2 {
            a *= (TIGHTENING_KAPPA2 / s).sqrt();
        }
        a
    })
}

/// Adds the cross-thruster blocks `2 a_i a_jᵀ` (i ≠ j) of the rank-one tightening to the input
/// blocks of the first `nb` steps of the condensed H (`H = 2(ΓᵀQ̄Γ + R̄)`).
pub fn tighten_hessian(h: &mut DMatrix<f64>, a: &[nalgebra::Vector2<f64>; N_THRUSTERS], nb: usize) {
    for k in 0..nb {
        for i in 0..N_THRUSTERS {
            for j in 0..N_THRUSTERS {
                if i == j {
                    continue;
                }
                for ci in 0..2 {
                    for cj in 0..2 {
                        h[(NU * k + 2 * i + ci, NU * k + 2 * j + cj)] += 2.0 * a[i][ci] * a[j][cj];
                    }
                }
            }
        }
    }
}

/// The one-at-a-time set of step `k`: one group per thruster 1…4, its two input variables.
pub fn step_group(k: usize) -> ExclusiveSet {
    ExclusiveSet::new(
        (0..N_THRUSTERS)
            .map(|i| vec![NU * k + 2 * i, NU * k + 2 * i + 1])
            .collect(),
    )
}

/// How one step's search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MilpStatus {
    /// The search closed the gap to `mip_rel_gap`.
    Optimal,
    /// The node limit ended the search (`bnb`; HiGHS's `mip_max_nodes`, which it reports as
    /// its solution limit).
    NodeLimit,
    /// The time limit ended the search.
    TimeLimit,
    /// HiGHS ended on another limit (iterations, memory, an objective bound or target).
    OtherLimit,
    /// The problem has no feasible point (HiGHS `Infeasible`): with soft state bounds a sign
    /// of malformed data.
    Infeasible,
    /// HiGHS found the MILP unbounded (or unbounded or infeasible): a numerical breakdown.
    Unbounded,
    /// The back-end failed (HiGHS's error statuses, an interrupt, an unknown status).
    Failed,
}

impl MilpStatus {
    /// The name in outputs (`"optimal"`, `"node_limit"`, …), the same as serde's.
    pub fn as_str(self) -> &'static str {
        match self {
            MilpStatus::Optimal => "optimal",
            MilpStatus::NodeLimit => "node_limit",
            MilpStatus::TimeLimit => "time_limit",
            MilpStatus::OtherLimit => "other_limit",
            MilpStatus::Infeasible => "infeasible",
            MilpStatus::Unbounded => "unbounded",
            MilpStatus::Failed => "failed",
        }
    }

    /// The search stopped on a limit with its best plan (if it found one).
    pub fn is_limit(self) -> bool {
        matches!(
            self,
            MilpStatus::NodeLimit | MilpStatus::TimeLimit | MilpStatus::OtherLimit
        )
    }
}

impl From<BnbStatus> for MilpStatus {
    fn from(s: BnbStatus) -> Self {
        match s {
            BnbStatus::Optimal => MilpStatus::Optimal,
            BnbStatus::NodeLimit => MilpStatus::NodeLimit,
            BnbStatus::TimeLimit => MilpStatus::TimeLimit,
            BnbStatus::Infeasible => MilpStatus::Infeasible,
        }
    }
}

/// How one step's search ended, with its statistics.
#[derive(Debug, Clone, PartialEq)]
pub struct MilpOutcome {
    /// The plan (the QP's variables), when one was found.
    pub x: Option<DVector<f64>>,
    /// `½ xᵀHx + fᵀx` of the relaxed QP at `x` plus the price of the plan's ignitions
    /// ([`Self::rule_cost`]; the `bnb` objective; for `highs` evaluated at its plan, so the two
    /// compare on the quadratic cost).
    pub objective: f64,
    /// The committed thruster of each binary step (`Only(i)`: b_{i,k} = 1, which a burn kept
    /// on may hold at zero thrust; `Off`), or the plan's firing without operating rules.
    pub choices: Vec<Choice>,
    /// `ignition_cost` × the plan's ignitions ([`operations`]; 0 without operating rules).
    pub rule_cost: f64,
    /// How the search ended.
    pub status: MilpStatus,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// QPs (or LPs) solved.
    pub qps: usize,
    /// Lower bound on the objective (the relaxed QP's `½ xᵀHx + fᵀx` plus the ignitions'
    /// price) over the one-at-a-time set and the operating rules at stop (`bnb`; `None` for `highs`, whose bound is of its L1 cost).
    pub bound: Option<f64>,
    /// Relative gap at stop, on the full cost (the objective plus the free response's cost,
    /// [`MilpMpc::objective_offset`]): `(objective − bound) / (objective + offset)`. For
    /// `highs`, 0 when optimal and ∞ otherwise.
    pub gap: f64,
    /// Wall time of the search.
    pub solve_time: Duration,
}

enum Engine {
    Bnb(Box<BranchAndBound>),
    Highs(Box<highs::HighsMilp>),
}

/// The MILP MPC (see the module docs).
pub struct MilpMpc {
    model: Arc<LinearModel>,
    config: MilpMpcConfig,
    qp: CondensedQp,
    engine: Engine,
    groups: Vec<ExclusiveSet>,
    plan: LastPlan,
    /// The committed choices of the plan in `plan` when it was solved with operating rules.
    plan_choices: Option<Vec<Choice>>,
    limit_hits: u64,
    last: Option<MilpOutcome>,
    /// The relaxed QP with the keep-out rows of a coordinated fleet and its back-end, solved
    /// in the periods a neighbour bounds ([`Self::keeping_out`]).
    keep: KeepOutQp<Engine>,
    /// The positions the last plan predicts, kept when the step had keep-out bounds.
    predicted: Option<Vec<nalgebra::Vector3<f64>>>,
}

/// The relaxed QP (the QP MPC's, the hull rows, with `keep_out_m` the keep-out rows; the
/// tightened Hessian on `bnb`) and the back-end on it.
fn build_engine(
    model: &LinearModel,
    weights: &MpcWeights,
    bounds: StateBounds,
    config: &MilpMpcConfig,
    keep_out_m: Option<f64>,
) -> Result<(CondensedQp, Engine), ControllerError> {
    let qp_config = config.qp_config();
    let f_max = model.geometry.f_max;
    let hull = move |n: usize, nv: usize| hull_rows(n, nv, f_max);
    let options = crate::mpc::CondenseOptions {
        keep_out_m,
        ..qp_config.condense_options()
    };
    let mut qp = CondensedQp::build(model, weights, bounds, &options, Some(&hull))?;
    if config.tightened_relaxation && config.backend == MilpBackend::Bnb {
        let a = tightening_vectors(
            &weights.r_matrix(&model.geometry),
            &model.geometry.gamma_nominal,
        );
        tighten_hessian(&mut qp.problem.h, &a, config.binary_horizon);
    }
    let groups: Vec<ExclusiveSet> = (0..config.binary_horizon).map(step_group).collect();
    let engine = match config.backend {
        MilpBackend::Bnb => Engine::Bnb(Box::new(BranchAndBound::new(
            &qp.problem,
            groups,
            BnbSettings {
                rel_gap: config.mip_rel_gap,
                node_limit: config.node_limit,
                time_limit: Some(Duration::from_secs_f64(config.time_limit_s)),
                warm_start: config.warm_start,
                on_tol: ON_TOL * f_max,
            },
        )?)),
        MilpBackend::Highs => {
            Engine::Highs(Box::new(highs::HighsMilp::new(model, weights, config)?))
        }
    };
    Ok((qp, engine))
}

impl std::fmt::Debug for MilpMpc {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MilpMpc")
            .field("config", &self.config)
            .field("variables", &self.qp.nv)
            .field("rows", &self.qp.problem.m())
            .finish()
    }
}

impl MilpMpc {
    /// Builds the relaxed QP (the QP MPC's plus the hull rows) and the back-end.
    pub fn new(
        model: Arc<LinearModel>,
        weights: Checked<&MpcWeights>,
        bounds: StateBounds,
        config: Checked<&MilpMpcConfig>,
    ) -> Result<Self, ControllerError> {
        Self::keeping_out(model, weights, bounds, config, None)
    }

    /// [`Self::new`] with the keep-out rows of a coordinated fleet in units of the separation
    /// `keep_out_m` (m; [`crate::keep_out`]) when it is given (`bnb` only: the HiGHS MILP is
    /// built from its own rows and refuses it).
    pub fn keeping_out(
        model: Arc<LinearModel>,
        weights: Checked<&MpcWeights>,
        bounds: StateBounds,
        config: Checked<&MilpMpcConfig>,
        keep_out_m: Option<f64>,
    ) -> Result<Self, ControllerError> {
        let config: &MilpMpcConfig = &config;
        if keep_out_m.is_some() && config.backend == MilpBackend::Highs {
            return Err(ConfigError::invalid(
                "controller.milp_mpc.backend",
                "\"highs\"",
                "holds no keep-out rows (fleet.strategy = \"coordinated\"); use \"bnb\"",
            )
            .into());
        }
        let (qp, engine) = build_engine(&model, &weights, bounds, config, None)?;
        // With keep-out rows, a second relaxed QP and back-end that have them: a period that no
        // neighbour bounds is solved without them (open rows change no optimum), at its cost.
        let keep = keep_out_m
            .map(|d| build_engine(&model, &weights, bounds, config, Some(d)).map(Box::new))
            .transpose()?;
        let groups: Vec<ExclusiveSet> = (0..config.binary_horizon).map(step_group).collect();
        Ok(Self {
            model,
            config: config.clone(),
            qp,
            engine,
            groups,
            plan: LastPlan::default(),
            plan_choices: None,
            limit_hits: 0,
            last: None,
            keep,
            predicted: None,
        })
    }

    /// The settings.
    pub fn config(&self) -> &MilpMpcConfig {
        &self.config
    }

    /// The relaxed QP of the most recent step (the QP MPC's rows, then the hull rows).
    pub fn last_problem(&self) -> &QpProblem {
        &self.qp.problem
    }

    /// The constant the relaxed QP's objective leaves out of eq. 10's cost at the most recent
    /// step (the cost of the free response).
    pub fn objective_offset(&self) -> f64 {
        self.qp.free_cost()
    }

    /// The one-at-a-time set of every binary step ([`step_group`]).
    pub fn sos1_groups(&self) -> &[ExclusiveSet] {
        &self.groups
    }

    /// The outcome of the most recent step's search.
    pub fn last_outcome(&self) -> Option<&MilpOutcome> {
        self.last.as_ref()
    }

    /// Steps that fell back to the previous plan.
    pub fn fallbacks(&self) -> u64 {
        self.plan.fallbacks()
    }

    /// Steps whose search ended on the node or time limit.
    pub fn limit_hits(&self) -> u64 {
        self.limit_hits
    }

    /// The shifted previous plan's choice per binary step: the dominant thruster of step
    /// `k + 1`, or off; with operating rules, the committed choice of step `k + 1` where the
    /// previous plan had one (a guess that breaks the rules is dropped by the search).
    fn guess(&self, with_rules: bool) -> Option<Vec<Choice>> {
        let (plan, age) = self.plan.get()?;
        let n = self.qp.n;
        let on_tol = ON_TOL * self.model.geometry.f_max;
        let committed = self.plan_choices.as_deref().filter(|_| with_rules);
        Some(
            (0..self.groups.len())
                .map(|k| {
                    let j = k + 1 + age;
                    match committed.and_then(|c| c.get(j)) {
                        Some(&c) => c,
                        None if j < n => step_group(j).firing(plan, on_tol).0,
                        None => Choice::Off,
                    }
                })
                .collect(),
        )
    }
}

/// Step `k` of plan `z` with only its dominant thruster, clamped to the box `[0, f_max]`.
fn one_thruster_move(z: &DVector<f64>, k: usize, f_max: f64) -> InputVector {
    let g = step_group(k);
    let (c, _) = g.firing(z, ON_TOL * f_max);
    let mut u = InputVector::zeros();
    if let Choice::Only(i) = c {
        for &j in &g.groups[i] {
            u[j - NU * k] = z[j].clamp(0.0, f_max);
        }
    }
    u
}

/// A thruster fires when an input component exceeds this fraction of f_max.
const ON_TOL: f64 = 1e-7;

/// The command status of a search's outcome: optimal, a limit (the best plan, or zero input
/// without one), or a failure.
fn command_status(status: MilpStatus) -> SolveStatus {
    match status {
        MilpStatus::Optimal => SolveStatus::Optimal,
        MilpStatus::NodeLimit | MilpStatus::TimeLimit | MilpStatus::OtherLimit => {
            SolveStatus::TimeLimit
        }
        MilpStatus::Infeasible => SolveStatus::Infeasible,
        MilpStatus::Unbounded | MilpStatus::Failed => SolveStatus::Failed,
    }
}

register_mpc!(
    MilpMpc,
    MilpMpcConfig,
    "milp-mpc",
    "the MPC with one thruster at a time planned by binaries (branch and bound or HiGHS)",
);

impl Controller for MilpMpc {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn horizon(&self) -> usize {
        self.qp.n
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        // A period a neighbour bounds is solved on the relaxed QP with the keep-out rows.
        let swap = keep_out_due(self.keep.is_some(), ctx)?;
        if swap {
            exchange(&mut self.qp, &mut self.engine, &mut self.keep);
        }
        let out = self.solve_step(ctx);
        if ctx.keep_out.is_some() {
            self.predicted = self
                .last
                .as_ref()
                .and_then(|o| o.x.as_ref())
                .filter(|_| out.is_ok())
                .map(|x| crate::controller::positions_of(&self.qp.predicted_states(x)));
        }
        if swap {
            exchange(&mut self.qp, &mut self.engine, &mut self.keep);
        }
        out
    }

    fn predicted_positions(&self) -> Option<Vec<nalgebra::Vector3<f64>>> {
        self.predicted.clone()
    }
}

impl MilpMpc {
    /// One step on the relaxed QP and back-end in place (`self.qp`, `self.engine`).
    fn solve_step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        let start = start_step(&mut self.qp, &self.model, ctx)?;
        let f_max = self.model.geometry.f_max;
        // The operating rules: usable fractions (with the forced-off steps) as input bounds,
        // and the dwell rules and the price of ignitions on the binary steps.
        let rules = ctx
            .operations
            .map(|p| PlanRules::new(p, ctx.t, self.model.dt, self.qp.n, self.groups.len()));
        let limits = rules
            .as_ref()
            .zip(ctx.operations)
            .map(|(r, p)| r.input_limits(p));
        self.qp.set_input_limits(limits.as_deref(), f_max);
        let rules = rules.filter(|_| ctx.operations.is_some_and(PlanRules::has_dwell));
        let guess = if self.config.warm_start {
            self.guess(rules.is_some())
        } else {
            None
        };
        let outcome = match &mut self.engine {
            Engine::Bnb(b) => {
                let offset = self.qp.free_cost();
                let r = match &rules {
                    None => b.solve(&self.qp.problem.data, offset, guess.as_deref())?,
                    Some(rules) => b.solve_with(
                        &self.qp.problem.data,
                        offset,
                        guess.as_deref(),
                        Some(rules as &dyn AssignmentRules),
                        Some(&rules.root_choices()),
                    )?,
                };
                MilpOutcome {
                    x: r.x,
                    objective: r.objective,
                    choices: r.choices,
                    rule_cost: r.rule_cost,
                    status: r.status.into(),
                    nodes: r.nodes,
                    qps: r.qps,
                    bound: Some(r.bound),
                    gap: r.gap,
                    solve_time: start.elapsed(),
                }
            }
            Engine::Highs(h) => {
                // Without a previous plan, all thrusters off: always feasible (soft bounds),
                // so HiGHS never starts without an incumbent.
                let off = DVector::zeros(self.qp.nv);
                let plan = match (self.plan.get(), self.config.warm_start) {
                    (Some((p, age)), true) => Some((p, age + 1)),
                    (None, true) => Some((&off, 0)),
                    (_, false) => None,
                };
                let committed = self.plan_choices.as_deref().filter(|_| rules.is_some());
                h.solve(&self.qp, plan, rules.as_ref(), committed)?
            }
        };
        if outcome.status.is_limit() {
            self.limit_hits += 1;
        }
        let (u, status) = self.plan.command(
            outcome.x.as_ref(),
            self.qp.n,
            command_status(outcome.status),
            |z, k| one_thruster_move(z, k, f_max),
        );
        if outcome.x.is_some() {
            self.plan_choices = rules.is_some().then(|| outcome.choices.clone());
        }
        let stats = SolveStats {
            iterations: outcome.qps,
            solve_time: start.elapsed(),
            nodes: outcome.nodes,
        };
        self.last = Some(outcome);
        Ok(Command::new(u, status, stats))
    }
}

/// Closed-loop MILP MPC recordings for benches and tests (not a stable API).
#[doc(hidden)]
pub mod testing {
    use super::{MilpMpc, MilpMpcConfig};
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

    /// One recorded step: the relaxed QP and the constant of its full cost.
    #[derive(Debug, Clone)]
    pub struct Recorded {
        pub problem: QpProblem,
        pub offset: f64,
    }

    /// The paper's truth model at 2017-01-01 over `span_s` and its linear model (Δt = 1 h).
    pub fn paper_models(span_s: f64) -> (TruthModel, Arc<LinearModel>) {
        let truth = TruthModel::at_epoch(
            "2017-01-01T00:00:00Z",
            span_s,
            &PerturbationConfig::default(),
            &AttitudeLoopConfig::default(),
            &IntegratorConfig::default(),
        )
        .expect("valid epoch");
        let lin = Arc::new(LinearModel::new(&truth, 3600.0).expect("paper linear model"));
        (truth, lin)
    }

    /// Builds the MILP MPC with the paper's weights and windows.
    pub fn paper_milp_mpc(lin: &Arc<LinearModel>, config: &MilpMpcConfig) -> MilpMpc {
        let weights = MpcWeights::default();
        MilpMpc::new(
            lin.clone(),
            Checked::new_ref(&weights, "controller.weights").expect("paper weights"),
            StateBounds::paper(lin.r_bar),
            Checked::new_ref(config, "controller.milp_mpc").expect("a valid configuration"),
        )
        .expect("paper MILP MPC")
    }

    /// The relaxed QPs of `steps` periods of the MILP MPC in closed loop on the discrete linear
    /// model (as [`crate::qp_mpc::testing::record_closed_loop`]).
    pub fn record_closed_loop(steps: usize, config: &MilpMpcConfig) -> Vec<Recorded> {
        let dt = 3600.0;
        let span = steps as f64 * dt + (config.horizon as f64 + 48.0) * dt + 86_400.0;
        let (truth, lin) = paper_models(span);
        let mut mpc = paper_milp_mpc(&lin, config);
        let mut x = StateVector::zeros();
        x[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(lin.r_bar);
        let mut out = Vec::with_capacity(steps);
        crate::linear_loop::run_on_linear_model(&mut mpc, &lin, &truth, x, steps, |_, m, _, _| {
            out.push(Recorded {
                problem: m.last_problem().clone(),
                offset: m.objective_offset(),
            });
            Ok::<(), ControllerError>(())
        })
        .expect("MILP MPC step");
        out
    }

    /// `(t, x, forecast)` of `steps` periods of the default MILP MPC in closed loop on the
    /// discrete linear model from the J2 equilibrium, with that linear model: the states on
    /// which tests and benches replay one step with other settings or operating rules.
    pub fn record_states(steps: usize) -> (Arc<LinearModel>, Vec<RecordedState>) {
        let config = MilpMpcConfig::default();
        let dt = 3600.0;
        let span = steps as f64 * dt + (config.horizon as f64 + 48.0) * dt + 86_400.0;
        let (truth, lin) = paper_models(span);
        let mut mpc = paper_milp_mpc(&lin, &config);
        let mut x = StateVector::zeros();
        x[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(lin.r_bar);
        let mut out = Vec::with_capacity(steps);
        let n = config.horizon;
        crate::linear_loop::run_on_linear_model(&mut mpc, &lin, &truth, x, steps, |k, _, x, _| {
            let t = k as f64 * lin.dt;
            out.push((t, *x, lin.forcing_horizon(&truth, t, n)));
            Ok::<(), ControllerError>(())
        })
        .expect("MILP MPC step");
        (lin, out)
    }

    /// One recorded period: its start (s), the linear state and the forecast over the horizon.
    pub type RecordedState = (f64, StateVector, Vec<StateVector>);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn config_validation_names_fields() {
        MilpMpcConfig::default().validate("c").unwrap();
        let c = MilpMpcConfig {
            binary_horizon: 16,
            ..MilpMpcConfig::default()
        };
        let e = c.validate("controller.milp_mpc").unwrap_err().to_string();
        assert!(
            e.contains("controller.milp_mpc.binary_horizon") && e.contains("16"),
            "{e}"
        );
        let c = MilpMpcConfig {
            mip_rel_gap: 1.5,
            ..MilpMpcConfig::default()
        };
        let e = c.validate("x").unwrap_err().to_string();
        assert!(e.contains("x.mip_rel_gap") && e.contains("1.5"), "{e}");
        let c = MilpMpcConfig {
            time_limit_s: 0.0,
            ..MilpMpcConfig::default()
        };
        assert!(c
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("x.time_limit_s"));
        let c = MilpMpcConfig {
            node_limit: 0,
            ..MilpMpcConfig::default()
        };
        assert!(c
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("x.node_limit"));
        let c = MilpMpcConfig {
            horizon: 0,
            ..MilpMpcConfig::default()
        };
        assert!(c
            .validate("x")
            .unwrap_err()
            .to_string()
            .contains("x.horizon"));
    }

    #[test]
    fn hull_rows_are_the_hull_of_the_one_at_a_time_set() {
        let f_max = 0.1;
        let e = hull_rows(1, NU, f_max);
        assert_eq!(e.rows.nrows(), 16);
        let inside = |u: &[f64]| {
            let u = DVector::from_column_slice(u);
            u.iter().all(|&v| v >= 0.0)
                && (0..16).all(|r| e.rows.row(r).dot(&u.transpose()) <= f_max + 1e-15)
        };
        // Every point of the one-at-a-time set (a corner of one box) is inside.
        for i in 0..4 {
            let mut u = [0.0; NU];
            u[2 * i] = f_max;
            u[2 * i + 1] = f_max;
            assert!(inside(&u));
        }
        // Midpoint of two corners of different boxes: inside the hull.
        let mut u = [0.0; NU];
        u[0] = 0.5 * f_max;
        u[1] = 0.5 * f_max;
        u[2] = 0.5 * f_max;
        u[3] = 0.5 * f_max;
        assert!(inside(&u));
        // Two thrusters at 0.6 f_max each: outside (Σ max = 1.2 f_max).
        let mut u = [0.0; NU];
        u[0] = 0.6 * f_max;
        u[5] = 0.6 * f_max;
        assert!(!inside(&u));
    }
}

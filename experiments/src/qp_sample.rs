//! `geokeep qp-sample`: the QPs of the MPC in closed loop on the discrete linear model, written
//! out so that anyone can check them with another solver.

use crate::config::CheckedConfig;
use crate::scenario::Scenario;
use geokeep_controllers::controller::ControllerError;
use geokeep_controllers::linear_loop::run_on_linear_model;
use geokeep_controllers::milp_mpc::{MilpMpc, MilpStatus};
use geokeep_controllers::mpc::StateBounds;
use geokeep_controllers::qp_mpc::QpMpc;
use geokeep_model::constants::j2_equilibrium_offset;
use geokeep_model::linear::{idx, StateVector};
use geokeep_qp::QpProblem;
use serde::Serialize;
use std::sync::Arc;

/// One sampled QP with the fast back-end's answer.
#[derive(Debug, Clone, Serialize)]
pub struct SampledQp {
    /// The QP (`H, f, lb, ub, A, bl, bu`; ±1e30 for no bound; slacks included).
    #[serde(flatten)]
    pub problem: QpProblem,
    /// The back-end's solution.
    pub x_opt: Vec<f64>,
    /// `½ xᵀHx + fᵀx` at `x_opt`.
    pub objective: f64,
    /// Wall time of the solve (µs).
    pub solve_us: f64,
    /// Back-end iterations.
    pub iterations: usize,
    /// The back-end's status.
    pub status: String,
    /// The same QP in its stage-wise form (states as variables, the dynamics as equalities).
    pub stagewise: StagewiseQp,
}

/// A sampled QP in its stage-wise form ([`geokeep_qp::stagewise`]):
///
/// ```text
/// min  Σ_{k=1}^{N} ½ x_kᵀ Q_k x_k + Σ_{k=0}^{N−1} ½ u_kᵀ R u_k + fᵀ z + Σ ½ q_s s²
/// s.t. x_{k+1} = A x_k + B u_k + c_k (x_0 given),  lb ≤ z ≤ ub,
///      y_{k,j} − s_{k,j} ≤ bu[2 r],  y_{k,j} + s_{k,j} ≥ bl[2 r + 1]  (r = n_y (k−1) + j,
///      y_{k,j} = x_k[state_j] / half_width_j),  bl ≤ D u_k ≤ bu (the rows after the 2 n_y N)
/// ```
///
/// with `z = (u_0 … u_{N−1}, s_1 … s_N)` in the order of the dense form's variables. Its
/// objective at the dense form's `x_opt` is `objective + objective_offset`.
#[derive(Debug, Clone, Serialize)]
pub struct StagewiseQp {
    /// A (n_x × n_x), rows.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// B (n_x × n_u), rows.
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// Q_1 … Q_N (the ½ xᵀQx convention), each as rows.
    #[serde(rename = "Q")]
    pub q: Vec<Vec<Vec<f64>>>,
    /// R (½ uᵀRu), rows.
    #[serde(rename = "R")]
    pub r: Vec<Vec<f64>>,
    /// The bounded outputs of every step: `{state, half_width}`.
    pub outputs: Vec<StagewiseOutput>,
    /// q_s of every slack (½ q_s s²).
    pub slack_hessian: f64,
    /// D (n_d × n_u), the rows on the inputs of every stage (empty without gimbal limits).
    #[serde(rename = "D")]
    pub d: Vec<Vec<f64>>,
    /// x_0.
    pub x0: Vec<f64>,
    /// c_0 … c_{N−1} (the forecast forcing), each n_x.
    pub forcing: Vec<Vec<f64>>,
    /// Linear term of z (the fuel price on the inputs, ρ on the slacks).
    pub f: Vec<f64>,
    /// Bounds of z (±1e30: no bound).
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    /// Bounds of the rows: the soft rows (±1 on the outputs), then D's.
    pub bl: Vec<f64>,
    pub bu: Vec<f64>,
    /// The cost of the free response: the stage-wise objective is the dense one plus this.
    pub objective_offset: f64,
}

/// One bounded output of [`StagewiseQp`]: `y = x[state] / half_width`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct StagewiseOutput {
    pub state: usize,
    pub half_width: f64,
}

impl StagewiseQp {
    /// From the MPC's stage-wise form, its natural data and the free response's cost.
    pub fn new(
        stage: &geokeep_qp::StageQp,
        data: &geokeep_qp::StageData,
        objective_offset: f64,
    ) -> Self {
        let rows = |m: &nalgebra::DMatrix<f64>| -> Vec<Vec<f64>> {
            (0..m.nrows())
                .map(|i| m.row(i).iter().copied().collect())
                .collect()
        };
        let vec = |v: &nalgebra::DVector<f64>| -> Vec<f64> {
            v.iter()
                .map(|&x| {
                    if x.is_infinite() {
                        x.signum() * geokeep_qp::INFINITY
                    } else {
                        x
                    }
                })
                .collect()
        };
        let nx = stage.nx();
        StagewiseQp {
            a: rows(&stage.a),
            b: rows(&stage.b),
            q: stage.q.iter().map(rows).collect(),
            r: rows(&stage.r),
            outputs: stage
                .outputs
                .iter()
                .map(|&(state, half_width)| StagewiseOutput { state, half_width })
                .collect(),
            slack_hessian: stage.slack_hessian,
            d: rows(&stage.input_rows),
            x0: vec(&data.x0),
            forcing: data
                .forcing
                .as_slice()
                .chunks(nx)
                .map(|c| c.to_vec())
                .collect(),
            f: vec(&data.qp.f),
            lb: vec(&data.qp.lb),
            ub: vec(&data.qp.ub),
            bl: vec(&data.qp.bl),
            bu: vec(&data.qp.bu),
            objective_offset,
        }
    }
}

/// The sampling start: the J2-equilibrium radius, 90 % of the way to the longitude and
/// latitude bounds, 80 % and 50 % of the attitude bounds, so that bounds are active early.
pub fn start_near_bounds(b: &StateBounds, r_bar: f64) -> StateVector {
    let mut x = StateVector::zeros();
    x[idx::DR] = j2_equilibrium_offset(r_bar);
    x[idx::DR + 1] = 0.9 * b.along_track_m;
    x[idx::DR + 2] = -0.9 * b.cross_track_m;
    x[idx::DTHETA] = 0.8 * b.attitude_rad[0];
    x[idx::DTHETA + 1] = -0.8 * b.attitude_rad[1];
    x[idx::DTHETA + 2] = 0.5 * b.attitude_rad[2];
    x
}

/// Runs the configured QP MPC for `count` periods on the discrete linear model of `cfg` with
/// the forecast forcing, from [`start_near_bounds`]; calls `each(k, qp)` for every solved QP.
pub fn sample_qps(
    cfg: &CheckedConfig,
    count: usize,
    mut each: impl FnMut(usize, SampledQp) -> std::io::Result<()>,
) -> Result<(), SampleError> {
    let c = &cfg.controller;
    let n = c.qp_mpc.horizon;
    let span = (count + n + 1) as f64 * c.dt_s;
    let sc = Scenario::new(cfg, span);
    let lin = Arc::new(sc.linear_model()?);
    let bounds = sc.state_bounds(&lin, span);
    let checked = cfg.controller();
    let mut mpc = QpMpc::new(
        lin.clone(),
        checked.map(|c| &c.weights),
        bounds,
        checked.map(|c| &c.qp_mpc),
    )?;
    let x = start_near_bounds(&bounds, lin.r_bar);
    run_on_linear_model(&mut mpc, &lin, &sc.truth, x, count, |k, mpc, _, _| {
        let sol = mpc.last_solution().expect("a step solves");
        let (stage, data) = mpc
            .last_stage_problem()
            .expect("the QP MPC has a stage-wise form");
        let stagewise = StagewiseQp::new(stage, &data, mpc.free_cost());
        each(
            k,
            SampledQp {
                stagewise,
                problem: mpc.last_problem().clone(),
                x_opt: sol.x.iter().copied().collect(),
                objective: sol.objective,
                solve_us: sol.solve_time.as_secs_f64() * 1e6,
                iterations: sol.iterations,
                status: format!("{:?}", sol.status),
            },
        )
        .map_err(SampleError::from)
    })?;
    Ok(())
}

/// One sampled MIQP of the MILP MPC with its back-end's answer, with what it takes to check
/// the answer's claim from the file alone.
///
/// The search's gap is measured on the **full** cost of eq. 10: the relaxed QP's objective
/// `½ xᵀHx + fᵀx` plus `objective_offset`, the constant cost of the free response that the
/// condensed QP leaves out. So `status = "optimal"` claims
/// `objective − bound ≤ mip_rel_gap · (objective + objective_offset)`, which anyone can
/// recompute from `objective`, `bound`, `objective_offset` and `mip_rel_gap`.
#[derive(Debug, Clone, Serialize)]
pub struct SampledMiqp {
    /// The relaxed QP in the variables the solver sees (`H, f, lb, ub, A, bl, bu`; ±1e30 for no
    /// bound): the QP MPC's rows, then the convex-hull rows of every step.
    #[serde(flatten)]
    pub problem: QpProblem,
    /// One entry per binary step: the variable indices of thruster 1…4 in that step. In a
    /// feasible point at most one of the four lists is nonzero.
    pub sos1_groups: Vec<Vec<Vec<usize>>>,
    /// The back-end's plan (empty when it found none).
    pub x_opt: Vec<f64>,
    /// `½ xᵀHx + fᵀx` at `x_opt` (null without a plan).
    pub objective: Option<f64>,
    /// The constant of the full cost that the QP's objective leaves out (the cost of the free
    /// response): full cost = objective + objective_offset.
    pub objective_offset: f64,
    /// Lower bound on `½ xᵀHx + fᵀx` over the feasible set of the MIQP at stop (`bnb`; null for
    /// `highs`, whose own bound is of its L1 cost).
    pub bound: Option<f64>,
    /// Relative gap at stop on the full cost: `(objective − bound) / (objective +
    /// objective_offset)` (`highs`: 0 when optimal, null otherwise).
    pub gap: Option<f64>,
    /// The relative gap the search was run to (`controller.milp_mpc.mip_rel_gap`).
    pub mip_rel_gap: f64,
    /// The search's status (`"optimal"`, `"node_limit"`, `"time_limit"`, `"other_limit"`,
    /// `"infeasible"`, `"unbounded"`, `"failed"`).
    pub status: MilpStatus,
    /// Branch-and-bound nodes.
    pub nodes: usize,
    /// Wall time of the search (µs).
    pub solve_us: f64,
}

/// As [`sample_qps`] for the configured MILP MPC (`[controller.milp_mpc]`): calls
/// `each(k, miqp)` for every step.
pub fn sample_miqps(
    cfg: &CheckedConfig,
    count: usize,
    mut each: impl FnMut(usize, SampledMiqp) -> std::io::Result<()>,
) -> Result<(), SampleError> {
    let c = &cfg.controller;
    let n = c.milp_mpc.horizon;
    let span = (count + n + 1) as f64 * c.dt_s;
    let sc = Scenario::new(cfg, span);
    let lin = Arc::new(sc.linear_model()?);
    let bounds = sc.state_bounds(&lin, span);
    let checked = cfg.controller();
    let mut mpc = MilpMpc::new(
        lin.clone(),
        checked.map(|c| &c.weights),
        bounds,
        checked.map(|c| &c.milp_mpc),
    )?;
    let x = start_near_bounds(&bounds, lin.r_bar);
    run_on_linear_model(&mut mpc, &lin, &sc.truth, x, count, |k, mpc, _, _| {
        let out = mpc.last_outcome().expect("a step searches");
        each(
            k,
            SampledMiqp {
                problem: mpc.last_problem().clone(),
                sos1_groups: mpc.sos1_groups().iter().map(|s| s.groups.clone()).collect(),
                x_opt: out
                    .x
                    .as_ref()
                    .map_or(Vec::new(), |x| x.iter().copied().collect()),
                objective: out.x.as_ref().map(|_| out.objective),
                objective_offset: mpc.objective_offset(),
                bound: out.bound,
                gap: out.gap.is_finite().then_some(out.gap),
                mip_rel_gap: mpc.config().mip_rel_gap,
                status: out.status,
                nodes: out.nodes,
                solve_us: out.solve_time.as_secs_f64() * 1e6,
            },
        )
        .map_err(SampleError::from)
    })?;
    Ok(())
}

/// Why sampling stopped.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] geokeep_model::error::ConfigError),
    /// The controller failed.
    #[error(transparent)]
    Controller(#[from] ControllerError),
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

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
//! Condensing: with the free response `c_k` (`c_1 = A x_0 + f_0`, `c_{k+1} = A c_k + f_k`) the
//! predictions are `X = c + Γ U`, so the Hessian `H = 2(Γᵀ Q̄ Γ + R̄)` and the constraint rows
//! are built once; each step only recomputes `c`, the linear term `2 Γᵀ Q̄ c` and the row bounds.
//!
//! Options beyond the paper: the horizon; the split horizon of Caverly, Di Cairano and Weiss
//! (ACC 2018; TCST 2021), a short horizon `N_i` on the inclination states (the out-of-plane
//! δr_{h,3}, δṙ_{h,3}) and the full `N` on the rest ([`QpMpcConfig::inclination_horizon`]); the
//! exact magnitude limit ‖u_i‖₂ ≤ f_max as a
//! second-order cone (Clarabel only); absolute gimbal-range limits γ_min ≤ γ_i ≤ γ_max as the
//! linear rows `u_sin − tan γ_max u_cos ≤ 0 ≤ u_sin − tan γ_min u_cos`.

use crate::controller::{
    Command, Controller, ControllerError, SolveStats, SolveStatus, StepContext,
};
use crate::riccati::{dare_fixed_with, DareOptions};
use crate::weights::MpcWeights;
use geokeep_model::error::{require_finite, require_positive, Checked, ConfigError, Validate};
use geokeep_model::linear::{idx, InputVector, LinearModel, StateVector, NU, NX};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::{
    ActiveSetSettings, ActiveSetSolver, ClarabelSettings, ClarabelSolver, QpData, QpProblem,
    QpSolution, QpSolver, QpStatus, SocConstraint, SoftBoundSolver, INFINITY,
};
use nalgebra::{DMatrix, DVector, SMatrix};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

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
}

impl QpBackend {
    /// The name used in configuration files.
    pub fn as_str(self) -> &'static str {
        match self {
            QpBackend::ActiveSet => "active-set",
            QpBackend::Clarabel => "clarabel",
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

/// Half-widths of the soft state bounds (SI): `|δr_{h,2}| ≤ along_track_m`,
/// `|δr_{h,3}| ≤ cross_track_m`, `|δθ_i| ≤ attitude_rad[i]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateBounds {
    /// `r̄ tan λ1` (m).
    pub along_track_m: f64,
    /// `r̄ tan λ2` (m).
    pub cross_track_m: f64,
    /// Attitude half-widths (rad).
    pub attitude_rad: [f64; 3],
}

impl StateBounds {
    /// From the longitude/latitude windows λ1, λ2 and the attitude windows (deg).
    pub fn from_windows(r_bar: f64, lon_deg: f64, lat_deg: f64, attitude_deg: [f64; 3]) -> Self {
        Self {
            along_track_m: r_bar * lon_deg.to_radians().tan(),
            cross_track_m: r_bar * lat_deg.to_radians().tan(),
            attitude_rad: attitude_deg.map(f64::to_radians),
        }
    }

    /// The paper's windows: ±0.01° latitude/longitude, ±0.02° attitude.
    pub fn paper(r_bar: f64) -> Self {
        Self::from_windows(r_bar, 0.01, 0.01, [0.02; 3])
    }

    /// `(state index, half-width)` of the bounded outputs: of the five, those with a finite
    /// half-width (an infinite one leaves its output, its slack and its rows out of the QP).
    fn outputs(&self) -> Vec<(usize, f64)> {
        [
            (idx::DR + 1, self.along_track_m),
            (idx::DR + 2, self.cross_track_m),
            (idx::DTHETA, self.attitude_rad[0]),
            (idx::DTHETA + 1, self.attitude_rad[1]),
            (idx::DTHETA + 2, self.attitude_rad[2]),
        ]
        .into_iter()
        .filter(|(_, w)| w.is_finite())
        .collect()
    }
}

/// Number of bounded outputs per step with every window finite (the paper's).
const NY: usize = 5;

/// The inclination states of the split horizon: the out-of-plane position and velocity.
pub const INCLINATION_STATES: [usize; 2] = [idx::DR + 2, idx::DV + 2];

/// The weights W_1 … W_N of the predicted states x_1 … x_N: `Q, …, Q, P` with one horizon;
/// with the split horizon `N_i < N` the inclination rows and columns of W_k are Q's for
/// k < N_i, P's inclination block at k = N_i (its terminal cost) and zero for k > N_i, while
/// the other states keep `Q, …, Q, P` (the DARE's cross terms between the two groups are kept
/// only at x_N, where the inclination rows and columns are zero).
pub(crate) fn stage_weights(
    q: &SMatrix<f64, NX, NX>,
    p: &SMatrix<f64, NX, NX>,
    n: usize,
    inclination_horizon: Option<usize>,
) -> Vec<SMatrix<f64, NX, NX>> {
    (1..=n)
        .map(|k| {
            let mut w = if k == n { *p } else { *q };
            match inclination_horizon {
                Some(ni) if ni < n => {
                    for &i in &INCLINATION_STATES {
                        w.row_mut(i).fill(0.0);
                        w.column_mut(i).fill(0.0);
                    }
                    if k < ni {
                        for &i in &INCLINATION_STATES {
                            for &j in &INCLINATION_STATES {
                                w[(i, j)] = q[(i, j)];
                            }
                        }
                    } else if k == ni {
                        for &i in &INCLINATION_STATES {
                            for &j in &INCLINATION_STATES {
                                w[(i, j)] = p[(i, j)];
                            }
                        }
                    }
                    w
                }
                _ => w,
            }
        })
        .collect()
}

/// The command status of a step that uses its own solve: the solution when the QP solved,
/// zero input when it did not and there is no plan to fall back on.
fn command_status(status: QpStatus) -> SolveStatus {
    match status {
        QpStatus::Optimal => SolveStatus::Optimal,
        QpStatus::Inaccurate => SolveStatus::Inaccurate,
        QpStatus::Infeasible | QpStatus::AlmostInfeasible => SolveStatus::Infeasible,
        QpStatus::DualInfeasible
        | QpStatus::AlmostDualInfeasible
        | QpStatus::MaxIterations
        | QpStatus::MaxTime
        | QpStatus::NumericalError
        | QpStatus::InsufficientProgress
        | QpStatus::Interrupted
        | QpStatus::Unsolved
        | QpStatus::Cutoff => SolveStatus::TimeLimit,
    }
}

/// Extra general rows appended below the soft-bound and gimbal rows of the condensed QP: `rows`
/// (m×nv over the QP's variables, inputs then slacks) with their bounds.
#[derive(Debug, Clone)]
pub(crate) struct ExtraRows {
    pub rows: DMatrix<f64>,
    pub bl: DVector<f64>,
    pub bu: DVector<f64>,
}

/// The condensed QP of eq. 10 shared by the MPCs: prediction matrices, fixed H and A, the
/// per-step update of f and the row bounds.
#[derive(Debug, Clone)]
pub(crate) struct CondensedQp {
    /// `(state index, half-width)` of the bounded outputs ([`StateBounds::outputs`]).
    pub outputs: Vec<(usize, f64)>,
    pub n: usize,
    /// Variables: 8N inputs then one slack per bounded output and step.
    pub nv: usize,
    /// `Γ` (21N × 8N): stacked x_1 … x_N in terms of U.
    pub gamma: DMatrix<f64>,
    /// `A_dᵀ` and `B_dᵀ`, for the adjoint recursion of the linear term ([`Self::update`]).
    pub a_t: SMatrix<f64, NX, NX>,
    pub b_t: SMatrix<f64, NU, NX>,
    /// The QP: H, A and lb, ub are fixed; f and the row bounds are updated each step.
    pub problem: QpProblem,
    /// Number of soft-constraint rows (2 per output and step) at the top of A.
    pub n_soft_rows: usize,
    /// Number of gimbal-range rows (2 per thruster and step) below them.
    pub n_gimbal_rows: usize,
    /// Terminal weight P (the DARE solution).
    pub p: SMatrix<f64, NX, NX>,
    /// The weight of each predicted state x_1 … x_N (Q, …, Q, P; see
    /// [`QpMpcConfig::inclination_horizon`] for the split horizon's).
    pub stage_weights: Vec<SMatrix<f64, NX, NX>>,
    /// Free response c_1 … c_N of the last update.
    pub free: DVector<f64>,
    /// The linear fuel term `r₁` added to every input entry of f ([`MpcWeights::fuel_linear`]).
    pub fuel_linear: f64,
}

/// The last solved plan of an MPC and the periods since it was solved: a step whose solve
/// fails applies the plan's next move instead (shared by the QP and the MILP MPC).
#[derive(Debug, Clone, Default)]
pub(crate) struct LastPlan {
    plan: Option<DVector<f64>>,
    age: usize,
    fallbacks: u64,
}

impl LastPlan {
    /// A new plan, solved this period.
    pub fn accept(&mut self, plan: DVector<f64>) {
        self.plan = Some(plan);
        self.age = 0;
    }

    /// The plan, if any, and the periods since it was solved.
    pub fn get(&self) -> Option<(&DVector<f64>, usize)> {
        self.plan.as_ref().map(|p| (p, self.age))
    }

    /// Falls back one more period: the index of the plan's next move when it has one within
    /// a horizon of `n` steps (counted as a fallback), else `None`.
    pub fn fall_back(&mut self, n: usize) -> Option<usize> {
        let next = self.age + 1;
        (self.plan.is_some() && next < n).then(|| {
            self.age = next;
            self.fallbacks += 1;
            next
        })
    }

    /// Steps that fell back.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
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
    plan: LastPlan,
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

impl CondensedQp {
    /// Builds the condensed QP for `model` with the given weights, bounds and settings, with
    /// `extra(n, nv)` rows appended (the MILP MPC's convex-hull rows).
    pub(crate) fn build(
        model: &LinearModel,
        weights: &MpcWeights,
        bounds: StateBounds,
        config: &QpMpcConfig,
        extra: Option<&dyn Fn(usize, usize) -> ExtraRows>,
    ) -> Result<Self, ControllerError> {
        for (i, w) in [bounds.along_track_m, bounds.cross_track_m]
            .iter()
            .chain(bounds.attitude_rad.iter())
            .enumerate()
        {
            // +∞ is allowed: the output is then unbounded and left out of the QP.
            if w.is_nan() || *w <= 0.0 {
                return Err(ConfigError::invalid(
                    format!("windows[{i}]"),
                    w,
                    "must be > 0 (or +inf for no bound)",
                )
                .into());
            }
        }
        let n = config.horizon;
        let q = weights.q_matrix();
        let r = weights.r_matrix(&model.geometry);
        // The terminal cost only needs the minimal solution: with zero weight on the wheels
        // (station keeping alone) their integrator stays on the unit circle.
        let dare_opts = DareOptions {
            marginal_tol: 1e-8,
            ..DareOptions::default()
        };
        let (p, _k) = dare_fixed_with(&model.a_d, &model.b_d, &q, &r, &dare_opts)?;
        let (a, b) = (&model.a_d, &model.b_d);

        // Γ: block (k, j) = A^{k-j} B for j ≤ k (row block k is x_{k+1}).
        let mut gamma = DMatrix::<f64>::zeros(NX * n, NU * n);
        let mut apow_b = vec![*b];
        for _ in 1..n {
            let last = *apow_b.last().expect("non-empty");
            apow_b.push(a * last);
        }
        for k in 0..n {
            for j in 0..=k {
                gamma
                    .view_mut((NX * k, NU * j), (NX, NU))
                    .copy_from(&apow_b[k - j]);
            }
        }
        // Q̄ = blkdiag(W_1, …, W_N) on x_1 … x_N: Q, …, Q, P for the paper.
        let stage_weights = stage_weights(&q, &p, n, config.inclination_horizon);
        let mut qbar = DMatrix::<f64>::zeros(NX * n, NX * n);
        for (k, w) in stage_weights.iter().enumerate() {
            let blk = DMatrix::from_column_slice(NX, NX, w.as_slice());
            qbar.view_mut((NX * k, NX * k), (NX, NX)).copy_from(&blk);
        }
        let gtq = gamma.transpose() * &qbar;
        let outs = bounds.outputs();
        let ny = outs.len();
        let nu_all = NU * n;
        let ns = ny * n;
        let nv = nu_all + ns;
        let mut h = DMatrix::<f64>::zeros(nv, nv);
        let mut huu = &gtq * &gamma;
        for k in 0..n {
            let mut blk = huu.view_mut((NU * k, NU * k), (NU, NU));
            blk += DMatrix::from_column_slice(NU, NU, r.as_slice());
        }
        huu *= 2.0;
        // Symmetrise exactly (round-off in the products).
        let huu = (&huu + huu.transpose()) * 0.5;
        h.view_mut((0, 0), (nu_all, nu_all)).copy_from(&huu);
        for i in 0..ns {
            h[(nu_all + i, nu_all + i)] = 2.0 * config.slack_quadratic;
        }

        // Rows: soft bounds (upper then lower for each output and step), then gimbal rows.
        let n_soft_rows = 2 * ns;
        let n_gimbal_rows = if config.gimbal_limits_deg.is_some() {
            2 * N_THRUSTERS * n
        } else {
            0
        };
        let extra = extra.map(|e| e(n, nv));
        let n_extra = extra.as_ref().map_or(0, |e| e.rows.nrows());
        let m = n_soft_rows + n_gimbal_rows + n_extra;
        let mut arows = DMatrix::<f64>::zeros(m, nv);
        let mut bl = DVector::<f64>::from_element(m, -INFINITY);
        let mut bu = DVector::<f64>::from_element(m, INFINITY);
        for k in 0..n {
            for (j, (si, w)) in outs.iter().enumerate() {
                let row = gamma.row(NX * k + si) / *w;
                let s_col = nu_all + ny * k + j;
                let up = 2 * (ny * k + j);
                let lo = up + 1;
                arows.view_mut((up, 0), (1, nu_all)).copy_from(&row);
                arows.view_mut((lo, 0), (1, nu_all)).copy_from(&row);
                arows[(up, s_col)] = -1.0;
                arows[(lo, s_col)] = 1.0;
            }
        }
        if let Some([gmin, gmax]) = config.gimbal_limits_deg {
            let (tmin, tmax) = (gmin.to_radians().tan(), gmax.to_radians().tan());
            for k in 0..n {
                for i in 0..N_THRUSTERS {
                    let base = n_soft_rows + 2 * (N_THRUSTERS * k + i);
                    let (cs, cc) = (NU * k + 2 * i, NU * k + 2 * i + 1);
                    arows[(base, cs)] = 1.0;
                    arows[(base, cc)] = -tmax;
                    bu[base] = 0.0;
                    arows[(base + 1, cs)] = 1.0;
                    arows[(base + 1, cc)] = -tmin;
                    bl[base + 1] = 0.0;
                }
            }
        }
        if let Some(e) = &extra {
            let base = n_soft_rows + n_gimbal_rows;
            arows.view_mut((base, 0), (n_extra, nv)).copy_from(&e.rows);
            bl.rows_mut(base, n_extra).copy_from(&e.bl);
            bu.rows_mut(base, n_extra).copy_from(&e.bu);
        }
        let f_max = model.geometry.f_max;
        let mut lb = DVector::<f64>::zeros(nv);
        let mut ub = DVector::<f64>::from_element(nv, INFINITY);
        for i in 0..nu_all {
            if config.input_bounds {
                ub[i] = f_max;
            } else {
                lb[i] = -INFINITY;
            }
        }
        let mut f = DVector::<f64>::zeros(nv);
        for i in nu_all..nv {
            f[i] = config.slack_penalty;
        }
        let mut socs = Vec::new();
        if config.magnitude_cone {
            for k in 0..n {
                for i in 0..N_THRUSTERS {
                    let mut g = DMatrix::<f64>::zeros(3, nv);
                    g[(1, NU * k + 2 * i)] = 1.0;
                    g[(2, NU * k + 2 * i + 1)] = 1.0;
                    socs.push(SocConstraint {
                        g,
                        h: DVector::from_vec(vec![f_max, 0.0, 0.0]),
                    });
                }
            }
        }
        let problem = QpProblem {
            h,
            a: arows,
            socs,
            data: QpData { f, lb, ub, bl, bu },
        };
        Ok(Self {
            outputs: outs,
            n,
            nv,
            gamma,
            a_t: a.transpose(),
            b_t: b.transpose(),
            problem,
            n_soft_rows,
            n_gimbal_rows,
            p,
            stage_weights,
            free: DVector::zeros(NX * n),
            fuel_linear: weights.fuel_linear,
        })
    }

    /// Updates the per-step data of the QP from the measured state and the forecast.
    ///
    /// The linear term of the inputs is `2 Γᵀ Q̄ c`; its block j is
    /// `2 B_dᵀ Σ_{k ≥ j} (A_dᵀ)^{k−j} W_k c_k`, computed by the adjoint (costate) recursion
    /// `λ_{N−1} = W_{N−1} c_{N−1}`, `λ_j = W_j c_j + A_dᵀ λ_{j+1}`, `f_j = 2 B_dᵀ λ_j`: O(N n_x²)
    /// instead of the dense product's O(N² n_x n_u), and Γ's zero blocks are never touched.
    pub(crate) fn update(
        &mut self,
        a: &SMatrix<f64, NX, NX>,
        x0: &StateVector,
        forcing: &[StateVector],
    ) {
        let mut c = *x0;
        for (k, f) in forcing.iter().take(self.n).enumerate() {
            c = a * c + f;
            self.free.rows_mut(NX * k, NX).copy_from(&c);
        }
        let data = &mut self.problem.data;
        let mut lam = StateVector::zeros();
        for k in (0..self.n).rev() {
            let ck = StateVector::from_column_slice(self.free.rows(NX * k, NX).as_slice());
            lam = self.stage_weights[k] * ck + self.a_t * lam;
            let fk: InputVector = (self.b_t * lam) * 2.0;
            // u ≥ 0, so r₁ Σ u is a linear price on the thrust (zero for the paper's cost).
            for (i, v) in fk.iter().enumerate() {
                data.f[NU * k + i] = v + self.fuel_linear;
            }
        }
        let ny = self.outputs.len();
        for k in 0..self.n {
            for (j, &(si, w)) in self.outputs.iter().enumerate() {
                let y = self.free[NX * k + si] / w;
                let up = 2 * (ny * k + j);
                data.bu[up] = 1.0 - y;
                data.bl[up + 1] = -1.0 - y;
            }
        }
        debug_assert!(self.n_soft_rows == 2 * ny * self.n);
    }

    /// How the QP's constraints (bounds then rows, [`SoftBoundSolver::set_shift`]) move from
    /// one period to the next: every bound and row of step k ≥ 1 becomes the same one of
    /// step k − 1; step 0's and the extra rows have no successor.
    pub(crate) fn shift_map(&self) -> Vec<Option<usize>> {
        let (n, nv, m) = (self.n, self.nv, self.problem.m());
        let ny = self.outputs.len();
        let nu_all = NU * n;
        let mut map = vec![None; nv + m];
        // Per-step blocks: (first index, block size) of inputs, slacks, soft rows, gimbal rows.
        let n_gimbal = if self.n_gimbal_rows > 0 {
            2 * N_THRUSTERS
        } else {
            0
        };
        let blocks = [
            (0, NU),
            (nu_all, ny),
            (nv, 2 * ny),
            (nv + self.n_soft_rows, n_gimbal),
        ];
        for (start, size) in blocks {
            for k in 1..n {
                for i in 0..size {
                    map[start + size * k + i] = Some(start + size * (k - 1) + i);
                }
            }
        }
        map
    }

    /// The cost of the free response, `Σ_{k<N} c_kᵀ Q c_k + c_Nᵀ P c_N`: the constant that
    /// the QP objective `½ zᵀHz + fᵀz` leaves out of eq. 10's cost (the full cost is the sum).
    pub(crate) fn free_cost(&self) -> f64 {
        let mut total = 0.0;
        for (k, w) in self.stage_weights.iter().enumerate() {
            let c = StateVector::from_column_slice(self.free.rows(NX * k, NX).as_slice());
            total += c.dot(&(w * c));
        }
        total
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
        let (weights, config): (&MpcWeights, &QpMpcConfig) = (&weights, &config);
        let qp = CondensedQp::build(&model, weights, bounds, config, None)?;
        let problem = &qp.problem;
        let backend: Box<dyn QpSolver> = match config.backend {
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
            QpBackend::Clarabel => {
                Box::new(ClarabelSolver::new(problem, ClarabelSettings::default())?)
            }
        };
        Ok(Self {
            model,
            config: config.clone(),
            bounds,
            qp,
            backend,
            last_solution: None,
            plan: LastPlan::default(),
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
        let u = sol.x.rows(0, NU * self.qp.n);
        let x = &self.qp.free + &self.qp.gamma * u;
        Some(
            (0..self.qp.n)
                .map(|k| StateVector::from_column_slice(x.rows(NX * k, NX).as_slice()))
                .collect(),
        )
    }

    fn first_move(&self, z: &DVector<f64>, offset: usize) -> InputVector {
        let mut u = InputVector::from_column_slice(z.rows(NU * offset, NU).as_slice());
        if self.config.input_bounds {
            let f_max = self.model.geometry.f_max;
            u.iter_mut().for_each(|v| *v = v.clamp(0.0, f_max));
        }
        u
    }
}

impl crate::registry::Registered for QpMpc {
    const NAME: &'static str = "qp-mpc";
    const HELP: &'static str = "the paper's linear MPC (eq. 10), a QP with soft state bounds";
    type Settings = QpMpcConfig;

    fn horizon(settings: &QpMpcConfig) -> usize {
        settings.horizon
    }

    fn build(
        ctx: &crate::registry::BuildContext<'_>,
        settings: Checked<&QpMpcConfig>,
    ) -> Result<Self, ControllerError> {
        Self::new(ctx.model.clone(), ctx.weights, ctx.bounds, settings)
    }
}

impl Controller for QpMpc {
    fn name(&self) -> &str {
        "qp-mpc"
    }

    fn horizon(&self) -> usize {
        self.qp.n
    }

    fn init(&mut self, ctx: &StepContext<'_>) -> Result<(), ControllerError> {
        ctx.check(self.qp.n)
    }

    fn step(&mut self, ctx: &StepContext<'_>) -> Result<Command, ControllerError> {
        ctx.check(self.qp.n)?;
        let start = Instant::now();
        self.qp.update(&self.model.a_d, ctx.x, ctx.forcing);
        let sol = self.backend.solve(&self.qp.problem.data)?;
        let iterations = sol.iterations;
        let (u, status) = match sol.status {
            solved if solved.is_solved() => {
                self.plan.accept(sol.x.clone());
                (self.first_move(&sol.x, 0), command_status(solved))
            }
            failed => {
                // Fall back to the next move of the last good plan, when there is one.
                self.reset_warm_start();
                match (self.plan.fall_back(self.qp.n), self.plan.get()) {
                    (Some(next), Some((plan, _))) => {
                        (self.first_move(plan, next), SolveStatus::Fallback)
                    }
                    _ => (InputVector::zeros(), command_status(failed)),
                }
            }
        };
        self.last_solution = Some(sol);
        Ok(Command {
            u,
            status,
            stats: SolveStats {
                iterations,
                solve_time: start.elapsed(),
                ..SolveStats::default()
            },
            schedule: None,
        })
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
    fn the_last_plan_falls_back_through_its_moves_and_restarts_on_a_new_plan() {
        let mut p = LastPlan::default();
        assert_eq!(p.fall_back(3), None, "no plan, no fallback");
        p.accept(DVector::from_element(6, 1.0));
        assert_eq!(p.fall_back(3), Some(1));
        assert_eq!(p.get().map(|(_, age)| age), Some(1));
        assert_eq!(p.fall_back(3), Some(2));
        // Move 3 is past a horizon of 3: nothing left to apply, not counted.
        assert_eq!(p.fall_back(3), None);
        assert_eq!(p.fallbacks(), 2);
        p.accept(DVector::from_element(6, 2.0));
        assert_eq!(p.get().map(|(x, age)| (x[0], age)), Some((2.0, 0)));
        assert_eq!(p.fall_back(3), Some(1));
        assert_eq!(p.fallbacks(), 3);
    }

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

    #[test]
    fn split_horizon_weights_drop_the_inclination_states_after_their_terminal_step() {
        let q = SMatrix::<f64, NX, NX>::from_fn(|i, j| if i == j { 1.0 + i as f64 } else { 0.0 });
        // A dense symmetric P, so that cross terms show.
        let p = SMatrix::<f64, NX, NX>::from_fn(|i, j| 1.0 / (1.0 + (i + j) as f64));
        let n = 15;
        let paper = stage_weights(&q, &p, n, None);
        assert_eq!(paper, stage_weights(&q, &p, n, Some(n)));
        for (k, w) in paper.iter().enumerate() {
            assert_eq!(*w, if k + 1 == n { p } else { q });
        }
        let ni = 4;
        let split = stage_weights(&q, &p, n, Some(ni));
        let incl = |i: usize| INCLINATION_STATES.contains(&i);
        for (k, w) in split.iter().enumerate() {
            let step = k + 1;
            let base = if step == n { p } else { q };
            for i in 0..NX {
                for j in 0..NX {
                    let want = match (incl(i), incl(j)) {
                        (false, false) => base[(i, j)],
                        (true, true) if step < ni => q[(i, j)],
                        (true, true) if step == ni => p[(i, j)],
                        _ => 0.0,
                    };
                    assert_eq!(w[(i, j)], want, "step {step}, entry ({i}, {j})");
                }
            }
        }
    }
}

/// Closed-loop QP recordings for benches and tests (not a stable API).
#[doc(hidden)]
pub mod testing {
    use super::{QpMpc, QpMpcConfig, StateBounds};
    use crate::controller::ControllerError;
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
        let truth = TruthModel::at_epoch(
            "2017-01-01T00:00:00Z",
            span,
            &PerturbationConfig::default(),
            &AttitudeLoopConfig::default(),
            &IntegratorConfig::default(),
        )
        .expect("valid epoch");
        let lin = Arc::new(LinearModel::new(&truth, 3600.0).expect("paper linear model"));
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

    /// The QPs of `steps` periods of the paper's MPC (default weights, paper windows, `config`)
    /// in closed loop on the discrete linear model of the paper's truth model (epoch
    /// 2017-01-01, Δt = 1 h) with the forecast forcing, starting at the J2-equilibrium radius
    /// offset δr_h1 = r̄((1 + 3/2 J2 (R_E/r̄)²)^{1/3} − 1). All share H and A.
    pub fn record_closed_loop(steps: usize, config: &QpMpcConfig) -> Vec<QpProblem> {
        const DAY: f64 = 86_400.0;
        let dt = 3600.0;
        let span = steps as f64 * dt + (config.horizon as f64 + 48.0) * dt + DAY;
        let (truth, lin, mut mpc) = paper_mpc(span, config);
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

//! The `highs` back-end: the MILP MPC as a mixed-integer linear program on HiGHS (the `highs`
//! crate, the solver the project already uses through `good_lp`).
//!
//! Same variables, rows and bounds as the relaxed QP (inputs U, slacks s; soft-bound, gimbal
//! and hull rows), plus the binaries of the binary steps and epigraph variables for the L1
//! state cost:
//!
//! ```text
//! min  w_u Σ_{k,i,c} u_{i,k,c}  +  Σ_{k=1..N} Σ_j w_j e_{k,j}  +  ρ Σ s
//! s.t. −e_{k,j} ≤ w-weighted… x_{k,j} = (c + Γ U)_{k,j} ≤ e_{k,j}      (j with Q_jj > 0)
//!      the relaxed QP's rows and bounds
//!      u_{i,k,c} ≤ ū_{i,k} f_max b_{i,k},  Σ_i b_{i,k} ≤ 1,  b ∈ {0, 1}  (k < N_b)
//! ```
//!
//! (ū the usable fraction of the operating rules, 1 without them). With dwell rules or a price
//! of ignitions, the start-up columns and rows of [`super::operations`] are added as they
//! stand, the price `ignition_cost` per start-up in the L1 objective.
//!
//! **L1 weights, beside the quadratic ones.** The quadratic cost prices a deviation x_j by
//! `Q_jj x_j²` and an input by `R u²`; the L1 cost prices them by `w_j |x_j|` and `w_u u`.
//! The defaults of [`L1Weights`] match the marginal costs `2 Q_jj x̄_j` and `2 R_thrust ū` of
//! the paper's weights at reference magnitudes: ū = f_max = 0.1 N, x̄ = the window
//! half-widths (r̄ tan 0.01° ≈ 7.36 km, 0.02°) for position and attitude, 1e-6 rad/s for the
//! body rates and 10 rad/s for the wheels. The L1 weight applies to the states whose Q_jj is
//! positive (the paper's Q leaves the radial position out). The slack penalty is the QP's
//! exact penalty ρ; the quadratic slack term has no L1 counterpart.
//!
//! **Limits and statuses.** One thread, `time_limit_s`, `mip_rel_gap`, `node_limit` as
//! `mip_max_nodes`; each HiGHS model status maps to a [`MilpStatus`] ([`milp_status`]: its
//! solution limit is the node limit, its error statuses a failure). On a limit the best
//! feasible point HiGHS holds is used. **MIP start:** the shifted previous plan (each binary step's dominant thruster, the
//! others zeroed), completed with the slacks and epigraph values it implies, is passed as a
//! feasible starting solution.

use super::operations::PlanRules;
use super::{step_group, MilpMpcConfig, MilpOutcome, MilpStatus, ON_TOL};
use crate::controller::ControllerError;
use crate::mpc::CondensedQp;
use crate::weights::MpcWeights;
use geokeep_model::error::{require_non_negative, ConfigError, Validate};
use geokeep_model::linear::{idx, LinearModel, NU, NX};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::bnb::Choice;
use geokeep_qp::{QpError, INFINITY};
use highs::{HighsModelStatus, HighsSolutionStatus, RowProblem, Sense};
use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The L1 weights of the `highs` back-end (`[controller.milp_mpc.l1]`); see the module docs
/// for how the defaults follow from the quadratic weights.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct L1Weights {
    /// Per N of each input component and step (2 R_thrust f_max = 2e3).
    pub fuel_per_n: f64,
    /// Per m of along- and cross-track position (2 · 1e-3 km⁻² · 7.36 km = 1.47e-5 m⁻¹).
    pub position_per_m: f64,
    /// Per rad of attitude error (2 · 1e-3 · 3.49e-4 = 6.98e-7).
    pub attitude_per_rad: f64,
    /// Per rad/s of body rate (2 · 1e-3 · 1e-6 = 2e-9).
    pub rate_per_rad_s: f64,
    /// Per rad/s of wheel speed (2 · 1e-2 · 10 = 0.2).
    pub wheel_per_rad_s: f64,
}

impl Default for L1Weights {
    fn default() -> Self {
        Self {
            fuel_per_n: 2e3,
            position_per_m: 1.47e-5,
            attitude_per_rad: 6.98e-7,
            rate_per_rad_s: 2e-9,
            wheel_per_rad_s: 0.2,
        }
    }
}

impl Validate for L1Weights {
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        for (name, v) in [
            ("fuel_per_n", self.fuel_per_n),
            ("position_per_m", self.position_per_m),
            ("attitude_per_rad", self.attitude_per_rad),
            ("rate_per_rad_s", self.rate_per_rad_s),
            ("wheel_per_rad_s", self.wheel_per_rad_s),
        ] {
            require_non_negative(&format!("{prefix}.{name}"), v)?;
        }
        Ok(())
    }
}

/// The outcome of a HiGHS model status. HiGHS reports its `mip_max_nodes` stop as its
/// solution limit (`kSolutionLimit`), so that is the node limit here.
pub fn milp_status(s: HighsModelStatus) -> MilpStatus {
    match s {
        HighsModelStatus::Optimal => MilpStatus::Optimal,
        HighsModelStatus::ReachedSolutionLimit => MilpStatus::NodeLimit,
        HighsModelStatus::ReachedTimeLimit => MilpStatus::TimeLimit,
        HighsModelStatus::ReachedIterationLimit
        | HighsModelStatus::ReachedMemoryLimit
        | HighsModelStatus::ObjectiveBound
        | HighsModelStatus::ObjectiveTarget => MilpStatus::OtherLimit,
        HighsModelStatus::Infeasible => MilpStatus::Infeasible,
        HighsModelStatus::Unbounded | HighsModelStatus::UnboundedOrInfeasible => {
            MilpStatus::Unbounded
        }
        HighsModelStatus::NotSet
        | HighsModelStatus::LoadError
        | HighsModelStatus::ModelError
        | HighsModelStatus::PresolveError
        | HighsModelStatus::SolveError
        | HighsModelStatus::PostsolveError
        | HighsModelStatus::ModelEmpty
        | HighsModelStatus::Unknown
        | HighsModelStatus::ReachedInterrupt => MilpStatus::Failed,
        // The enum is non-exhaustive: a status added by a later HiGHS is not a success.
        _ => MilpStatus::Failed,
    }
}

/// The MILP of one step and its solve (see the module docs).
#[derive(Debug, Clone)]
pub struct HighsMilp {
    /// `(state index, L1 weight)` of the weighted states.
    weighted: Vec<(usize, f64)>,
    fuel: f64,
    slack_penalty: f64,
    f_max: f64,
    nb: usize,
    time_limit_s: f64,
    mip_rel_gap: f64,
    node_limit: usize,
}

/// Status, the columns of the best point (if any), the MILP objective and the nodes.
type RunResult = (HighsModelStatus, Option<Vec<f64>>, f64, usize);

/// One step's MILP in the variables `[U, s, b, e]`.
struct Built {
    problem: RowProblem,
    nv: usize,
}

impl HighsMilp {
    pub(crate) fn new(
        model: &LinearModel,
        weights: &MpcWeights,
        config: &MilpMpcConfig,
    ) -> Result<Self, ControllerError> {
        let q = weights.q_diagonal();
        let l1 = &config.l1;
        let group = |j: usize| -> f64 {
            if (idx::DR..idx::DR + 3).contains(&j) {
                l1.position_per_m
            } else if (idx::DTHETA..idx::DTHETA + 3).contains(&j) {
                l1.attitude_per_rad
            } else if (idx::DOMEGA..idx::DOMEGA + 3).contains(&j) {
                l1.rate_per_rad_s
            } else if (idx::WHEEL..idx::WHEEL + 3).contains(&j) {
                l1.wheel_per_rad_s
            } else {
                0.0
            }
        };
        let weighted = (0..NX)
            .filter(|&j| q[j] > 0.0 && group(j) > 0.0)
            .map(|j| (j, group(j)))
            .collect();
        Ok(Self {
            weighted,
            fuel: l1.fuel_per_n,
            slack_penalty: config.slack_penalty,
            f_max: model.geometry.f_max,
            nb: config.binary_horizon,
            time_limit_s: config.time_limit_s,
            mip_rel_gap: config.mip_rel_gap,
            node_limit: config.node_limit,
        })
    }

    /// Builds the MILP from the condensed QP's current data, with the operating rules when
    /// given; without binaries when `fixed` gives each binary step's thruster (4: off; the
    /// enumeration check).
    fn build(&self, qp: &CondensedQp, fixed: Option<&[u8]>, rules: Option<&PlanRules>) -> Built {
        let p = &qp.problem;
        let d = &p.data;
        let nv = qp.nv;
        let nu_all = NU * qp.n;
        let mut pb = RowProblem::new();
        let inf = |v: f64| {
            if v >= INFINITY {
                f64::INFINITY
            } else if v <= -INFINITY {
                f64::NEG_INFINITY
            } else {
                v
            }
        };
        let mut cols = Vec::with_capacity(nv);
        for j in 0..nv {
            let cost = if j < nu_all {
                self.fuel
            } else {
                self.slack_penalty
            };
            let (mut lo, mut hi) = (inf(d.lb[j]), inf(d.ub[j]));
            if let Some(fixed) = fixed {
                let k = j / NU;
                if j < nu_all && k < fixed.len() && (j % NU) / 2 != fixed[k] as usize {
                    lo = 0.0;
                    hi = 0.0;
                }
            }
            cols.push(pb.add_column(cost, lo..=hi));
        }
        // The relaxed QP's rows.
        for r in 0..p.a.nrows() {
            let row: Vec<_> = (0..nv)
                .filter(|&j| p.a[(r, j)] != 0.0)
                .map(|j| (cols[j], p.a[(r, j)]))
                .collect();
            pb.add_row(inf(d.bl[r])..=inf(d.bu[r]), row);
        }
        // Binaries: u ≤ ū f_max b with ū f_max the input's upper bound (f_max without rules).
        let mut binaries = Vec::with_capacity(self.nb);
        if fixed.is_none() {
            for k in 0..self.nb {
                let g = step_group(k);
                let b: Vec<_> = (0..g.groups.len())
                    .map(|i| {
                        let (lo, hi) = match rules {
                            Some(r) if r.forced[k] == Some(i) => (1.0, 1.0),
                            Some(r) if r.forbidden[k][i] || r.forced[k].is_some() => (0.0, 0.0),
                            _ => (0.0, 1.0),
                        };
                        pb.add_integer_column(0.0, lo..=hi)
                    })
                    .collect();
                for (group, &bi) in g.groups.iter().zip(&b) {
                    for &j in group {
                        let cap = inf(d.ub[j]).clamp(0.0, self.f_max);
                        pb.add_row(f64::NEG_INFINITY..=0.0, [(cols[j], 1.0), (bi, -cap)]);
                    }
                }
                pb.add_row(f64::NEG_INFINITY..=1.0, b.iter().map(|&c| (c, 1.0)));
                binaries.push(b);
            }
        }
        // Epigraphs of the weighted states: e ≥ ±(c + Γ U)_j.
        for k in 0..qp.n {
            for &(j, w) in &self.weighted {
                let e = pb.add_column(w, 0.0..);
                let r = NX * k + j;
                let c = qp.free[r];
                let g: Vec<_> = (0..NU * (k + 1))
                    .filter(|&m| qp.gamma[(r, m)] != 0.0)
                    .map(|m| (cols[m], qp.gamma[(r, m)]))
                    .collect();
                // e − Γ U ≥ c and e + Γ U ≥ −c.
                let mut up = vec![(e, 1.0)];
                up.extend(g.iter().map(|&(col, v)| (col, -v)));
                pb.add_row(c..=f64::INFINITY, up);
                let mut lo = vec![(e, 1.0)];
                lo.extend(g.iter().copied());
                pb.add_row(-c..=f64::INFINITY, lo);
            }
        }
        if let Some(r) = rules.filter(|_| fixed.is_none()) {
            self.add_startups(&mut pb, &binaries, r);
        }
        Built { problem: pb, nv }
    }

    /// The start-up columns s_{i,k} and the rows of the operating rules
    /// ([`super::operations`]) over the binaries `b[k][i]`.
    fn add_startups(&self, pb: &mut RowProblem, b: &[Vec<highs::Col>], r: &PlanRules) {
        let nb = b.len();
        let s: Vec<Vec<_>> = (0..nb)
            .map(|_| {
                (0..N_THRUSTERS)
                    .map(|_| pb.add_column(r.ignition_cost, 0.0..=1.0))
                    .collect()
            })
            .collect();
        for i in 0..N_THRUSTERS {
            let on0 = if r.initially_on[i] { 1.0 } else { 0.0 };
            // b_{i,k−1} as (column, or the constant at k = 0).
            for k in 0..nb {
                // s − b_k + b_{k−1} ≥ 0.
                if k == 0 {
                    pb.add_row(-on0..=f64::INFINITY, [(s[0][i], 1.0), (b[0][i], -1.0)]);
                } else {
                    pb.add_row(
                        0.0..=f64::INFINITY,
                        [(s[k][i], 1.0), (b[k][i], -1.0), (b[k - 1][i], 1.0)],
                    );
                }
                // Min on: b_τ ≥ s_k for τ = k + 1 … k + U − 1.
                for bt in &b[k + 1..(k + r.min_up).min(nb)] {
                    pb.add_row(0.0..=f64::INFINITY, [(bt[i], 1.0), (s[k][i], -1.0)]);
                }
                // Min off: b_τ + b_{k−1} − b_k ≤ 1 for τ = k + 1 … k + D − 1.
                for tau in k + 1..(k + r.min_down).min(nb) {
                    if k == 0 {
                        pb.add_row(
                            f64::NEG_INFINITY..=1.0 - on0,
                            [(b[tau][i], 1.0), (b[0][i], -1.0)],
                        );
                    } else {
                        pb.add_row(
                            f64::NEG_INFINITY..=1.0,
                            [(b[tau][i], 1.0), (b[k - 1][i], 1.0), (b[k][i], -1.0)],
                        );
                    }
                }
            }
            // The daily limit.
            if r.max_per_day > 0 {
                let last = r.day.iter().copied().max().unwrap_or(0);
                for day in 0..=last {
                    let used = if day == 0 { r.ignitions_today[i] } else { 0 };
                    let room = f64::from(r.max_per_day.saturating_sub(used));
                    let row: Vec<_> = (0..nb)
                        .filter(|&k| r.day[k] == day)
                        .map(|k| (s[k][i], 1.0))
                        .collect();
                    if !row.is_empty() {
                        pb.add_row(f64::NEG_INFINITY..=room, row);
                    }
                }
            }
        }
    }

    /// A feasible point of the MILP from a plan `u` (inputs only, one thruster per binary
    /// step): slacks, binaries and epigraph values completed; with rules, the binaries are the
    /// `committed` choices where given (else the firing, a forced step committed) and the
    /// start-ups follow. A start that breaks a rule is rejected by HiGHS: a lost warm start.
    fn complete(
        &self,
        qp: &CondensedQp,
        u: &DVector<f64>,
        rules: Option<&PlanRules>,
        committed: Option<&[Choice]>,
    ) -> Vec<f64> {
        let p = &qp.problem;
        let nu_all = NU * qp.n;
        let nv = qp.nv;
        let mut x = DVector::<f64>::zeros(nv);
        x.rows_mut(0, nu_all).copy_from(&u.rows(0, nu_all));
        // Slacks: the smallest that meets the soft rows (two rows per slack, see qp_mpc).
        let ny = qp.outputs.len();
        for s in 0..ny * qp.n {
            let (up, lo) = (2 * s, 2 * s + 1);
            let v_up =
                p.a.row(up)
                    .columns(0, nu_all)
                    .dot(&u.rows(0, nu_all).transpose());
            let v_lo =
                p.a.row(lo)
                    .columns(0, nu_all)
                    .dot(&u.rows(0, nu_all).transpose());
            x[nu_all + s] = (v_up - p.data.bu[up]).max(p.data.bl[lo] - v_lo).max(0.0);
        }
        let mut out: Vec<f64> = x.iter().copied().collect();
        let mut choices = Vec::with_capacity(self.nb);
        for k in 0..self.nb {
            let (mut c, _) = step_group(k).firing(u, ON_TOL * self.f_max);
            if let Some(r) = rules {
                if let Some(&given) = committed.and_then(|cm| cm.get(k)) {
                    c = given;
                }
                if let (Choice::Off, Some(f)) = (c, r.forced[k]) {
                    c = Choice::Only(f);
                }
            }
            for i in 0..N_THRUSTERS {
                out.push(if c == Choice::Only(i) { 1.0 } else { 0.0 });
            }
            choices.push(c);
        }
        let xs = &qp.free + &qp.gamma * u.rows(0, nu_all);
        for k in 0..qp.n {
            for &(j, _) in &self.weighted {
                out.push(xs[NX * k + j].abs());
            }
        }
        if let Some(r) = rules {
            for k in 0..self.nb {
                for i in 0..N_THRUSTERS {
                    let on = choices[k] == Choice::Only(i);
                    let before = if k == 0 {
                        r.initially_on[i]
                    } else {
                        choices[k - 1] == Choice::Only(i)
                    };
                    out.push(if on && !before { 1.0 } else { 0.0 });
                }
            }
        }
        out
    }

    fn run(&self, built: Built, start: Option<Vec<f64>>, lp: bool) -> Result<RunResult, QpError> {
        let nv = built.nv;
        let mut model = built.problem.optimise(Sense::Minimise);
        model.make_quiet();
        model.set_option("threads", 1);
        model.set_option("time_limit", self.time_limit_s);
        if !lp {
            model.set_option("mip_rel_gap", self.mip_rel_gap);
            model.set_option(
                "mip_max_nodes",
                self.node_limit.min(i32::MAX as usize) as i32,
            );
        }
        if let Some(s) = start {
            // A start HiGHS rejects is only a lost warm start.
            let _ = model.try_set_solution(Some(&s), None, None, None);
        }
        let solved = model.try_solve().map_err(|e| QpError::Backend {
            backend: "highs",
            message: format!("{e:?}"),
        })?;
        let status = solved.status();
        let nodes = if lp {
            0
        } else {
            solved
                .int_info_value(c"mip_node_count")
                .map_or(0, |v| v.max(0) as usize)
        };
        let feasible = matches!(
            solved.primal_solution_status(),
            HighsSolutionStatus::Feasible
        );
        let x = feasible
            .then(|| solved.get_solution().columns()[..nv + N_THRUSTERS * self.nb].to_vec());
        Ok((status, x, solved.objective_value(), nodes))
    }

    /// Solves the step's MILP; `plan` is the previous plan and its age + 1 (the shift),
    /// `committed` that plan's committed choices (with rules).
    pub(crate) fn solve(
        &mut self,
        qp: &CondensedQp,
        plan: Option<(&DVector<f64>, usize)>,
        rules: Option<&PlanRules>,
        committed: Option<&[Choice]>,
    ) -> Result<MilpOutcome, ControllerError> {
        let t0 = Instant::now();
        let start = plan.map(|(p, shift)| {
            let u = shifted(p, shift, qp.n, self.nb, self.f_max);
            let c = committed.map(|c| c.get(shift..).unwrap_or(&[]));
            // Without a committed choice beyond the previous plan, the guess is off.
            let c = c.map(|c| {
                let mut v = c.to_vec();
                v.resize(self.nb, Choice::Off);
                v
            });
            self.complete(qp, &u, rules, c.as_deref())
        });
        let built = self.build(qp, None, rules);
        let (status, cols, _obj, nodes) = self.run(built, start, false)?;
        let nv = qp.nv;
        let choices: Vec<Choice> = cols.as_ref().map_or_else(Vec::new, |c| {
            (0..self.nb)
                .map(|k| {
                    (0..N_THRUSTERS)
                        .find(|&i| c[nv + N_THRUSTERS * k + i] > 0.5)
                        .map_or(Choice::Off, Choice::Only)
                })
                .collect()
        });
        let x = cols.map(|c| DVector::from_column_slice(&c[..nv]));
        let rule_cost = match (rules, &x) {
            (Some(r), Some(_)) => {
                let n: u32 = r.ignitions(&choices).iter().sum();
                r.ignition_cost * f64::from(n)
            }
            _ => 0.0,
        };
        let objective = x
            .as_ref()
            .map_or(f64::INFINITY, |x| qp.problem.objective(x) + rule_cost);
        let gap = if status == HighsModelStatus::Optimal {
            0.0
        } else {
            f64::INFINITY
        };
        Ok(MilpOutcome {
            x,
            objective,
            choices,
            rule_cost,
            status: milp_status(status),
            nodes,
            qps: nodes.max(1),
            bound: None,
            gap,
            solve_time: t0.elapsed(),
        })
    }

    /// The L1 objective of the MILP with every binary step fixed to `choices` (an LP; for the
    /// enumeration check), or `None` when HiGHS finds no feasible point.
    #[cfg(test)]
    pub(crate) fn solve_fixed(
        &self,
        qp: &CondensedQp,
        choices: &[u8],
    ) -> Result<Option<f64>, QpError> {
        let built = self.build(qp, Some(choices), None);
        let (status, x, obj, _) = self.run(built, None, true)?;
        Ok((status == HighsModelStatus::Optimal && x.is_some()).then_some(obj))
    }

    /// The L1 objective of the MILP at its optimum, or `None`.
    #[cfg(test)]
    pub(crate) fn solve_objective(
        &self,
        qp: &CondensedQp,
    ) -> Result<(Option<f64>, MilpStatus), QpError> {
        let built = self.build(qp, None, None);
        let (status, x, obj, _) = self.run(built, None, false)?;
        Ok((x.map(|_| obj), milp_status(status)))
    }
}

/// The plan `p` shifted by `shift` steps (zeros at the end), with only the dominant thruster of
/// each binary step kept.
fn shifted(p: &DVector<f64>, shift: usize, n: usize, nb: usize, f_max: f64) -> DVector<f64> {
    let mut u = DVector::zeros(NU * n);
    for k in 0..n.saturating_sub(shift) {
        let src = k + shift;
        u.rows_mut(NU * k, NU).copy_from(&p.rows(NU * src, NU));
        if k < nb {
            let g = step_group(k);
            let (c, _) = g.firing(&u, ON_TOL * f_max);
            g.zero_forbidden(c, &mut u);
        }
    }
    u
}

#[cfg(test)]
mod tests {
    use super::super::testing::{paper_milp_mpc, paper_models};
    use super::super::{Engine, MilpBackend, MilpMpcConfig};
    use crate::controller::ControllerError;
    use crate::linear_loop::run_on_linear_model;
    use geokeep_model::linear::{idx, StateVector};

    /// The MILP's optimum equals the best of the LPs of every assignment of the binary steps.
    #[test]
    fn highs_equals_enumeration_of_the_lps() {
        for nb in 1..=2 {
            let config = MilpMpcConfig {
                binary_horizon: nb,
                backend: MilpBackend::Highs,
                mip_rel_gap: 0.0,
                time_limit_s: 60.0,
                node_limit: 1_000_000,
                ..MilpMpcConfig::default()
            };
            let (truth, lin) = paper_models(4.0 * 86_400.0);
            let mut mpc = paper_milp_mpc(&lin, &config);
            let mut x0 = StateVector::zeros();
            x0[idx::DR] = geokeep_model::constants::j2_equilibrium_offset(lin.r_bar);
            let mut checked = 0;
            run_on_linear_model(&mut mpc, &lin, &truth, x0, 30, |k, m, _, cmd| {
                let fired = (0..4).filter(|&i| cmd.u[2 * i] > 0.0 || cmd.u[2 * i + 1] > 0.0);
                assert!(fired.count() <= 1);
                if k % 6 != 5 {
                    return Ok::<(), ControllerError>(());
                }
                let Engine::Highs(h) = &m.engine else {
                    unreachable!()
                };
                let (milp, status) = h.solve_objective(&m.qp).unwrap();
                let milp = milp.unwrap_or_else(|| panic!("{status:?}"));
                let mut best = f64::INFINITY;
                for code in 0..5usize.pow(nb as u32) {
                    let choices: Vec<u8> = (0..nb)
                        .map(|k| ((code / 5usize.pow(k as u32)) % 5) as u8)
                        .collect();
                    if let Some(v) = h.solve_fixed(&m.qp, &choices).unwrap() {
                        best = best.min(v);
                    }
                }
                let rel = (milp - best).abs() / best.abs().max(1e-12);
                eprintln!(
                    "Nb = {nb}, step {k}: MILP {milp:.10e}, enumeration {best:.10e} ({rel:.1e})"
                );
                assert!(rel <= 1e-7, "{rel:e}");
                checked += 1;
                Ok(())
            })
            .unwrap();
            assert_eq!(checked, 5);
        }
    }
}

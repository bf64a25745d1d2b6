//! Exact slot assignment by mixed-integer linear programming: the crate's own branch and
//! bound ([`crate::slot_bnb`], the default) or HiGHS through `good_lp`.
//!
//! The period `[t0, t0 + Δt]` is split into `S` slots of `L = Δt / S`. Per period the MILP
//! chooses which thruster fires in which slot and for how long:
//!
//! ```text
//! min  Σ_k e^f_k + w Σ_k e^τ_k + ε f_max Σ_{i,s} τ_{i,s}
//! s.t. Σ_i b_{i,s} ≤ 1                                  (one thruster at a time)
//!      t_min b_{i,s} ≤ τ_{i,s} ≤ L b_{i,s}               (minimum on-time, slot length)
//!      b_{i,s+1} ≤ Σ_{j≤i} b_{j,s}                       (slot order, see below)
//!      −e^f ≤ Σ_i a^f_i Σ_s τ_{i,s} − F_c ≤ e^f          (L1 force-impulse mismatch)
//!      −e^τ ≤ Σ_i a^τ_i Σ_s τ_{i,s} − T_c ≤ e^τ          (L1 torque-impulse mismatch)
//!      b_{i,s} ∈ {0, 1}
//! ```
//!
//! where `a^f_i = force(i, f_max, γ_i)` and `a^τ_i = torque(i, f_max, γ_i)` are the body-frame
//! force and torque per second of on-time of thruster `i` at its commanded angle `γ_i` (the
//! torque-free `γ̄_i` when its command is zero), and `F_c = Σ_i B_i^f u_i Δt`,
//! `T_c = Σ_i B_i^τ u_i Δt` the commanded impulses with every `u_i` limited to `‖u_i‖ ≤ f_max`
//! (counted in `magnitude_limited`). `w` is `torque_weight` (N s per N m s) and `ε`
//! `on_time_penalty`, a tie-breaker towards less firing.
//!
//! **Slot order.** The impulses depend only on each thruster's total on-time, so permuting
//! slots changes nothing; the order constraint keeps one representative of each class — used
//! slots first, thrusters in the order 1..4, each on consecutive slots — which removes the
//! symmetry that would otherwise dominate the branch and bound. Every firing starts at its
//! slot's start; back-to-back pieces of the same thruster are merged into one firing.
//!
//! **Aggregated form (the default).** For the same reason the model only needs, per thruster,
//! its slot count `n_i = Σ_s b_{i,s}` and total on-time `T_i = Σ_s τ_{i,s}`: `n_i` pieces in
//! `[t_min, L]` can add up to `T_i` exactly when `t_min n_i ≤ T_i ≤ L n_i`, and the slots are
//! shared when `Σ_i n_i ≤ S`. [`Formulation::Aggregated`] solves that (four integers `n_i`,
//! four continuous `T_i`) and lays the pieces out afterwards (fewest slots, full slots first);
//! it has the same optimum as the slot model ([`Formulation::Slots`], kept for checking).
//! With HiGHS it solves several times faster than the slot model (about 5–60 ms against
//! 30–700 ms per period on the paper's spacecraft, most of it HiGHS's fixed cost).
//!
//! **Solvers.** `solver = "exact"` (the default, [`MilpExactSolver::Exact`]) solves the
//! aggregated model by the crate's LP-based branch and bound over the counts `n_i`, each
//! node's LP relaxation by a dense primal simplex with Bland's anti-cycling rule
//! ([`crate::slot_bnb`] derives the relaxation and the branching). It finds the same optimum
//! as HiGHS (checked against it on several hundred periods: equal within `1e-9` relative, or
//! lower by HiGHS's own tolerances) in tens of microseconds per period, against tens of
//! milliseconds with `solver = "highs"`, which is kept. The slot model is always solved by
//! HiGHS, whatever `solver` says.
//!
//! **The off-grid candidate.** Starting every firing at a slot start costs up to one slot per
//! thruster: a thruster needs `⌈T_i / L⌉` slots for an on-time `T_i`, and four of those may not
//! fit in `S` slots even when `Σ T_i ≤ Δt` (e.g. four on-times of `0.24 Δt` need 12 of 10
//! slots). The sequential one-pulse schedule of the paper's §IV (`N_p = 1`, same minimum
//! on-time) is then better yet outside the grid. With `sequential_candidate` (the default)
//! that schedule is evaluated by the same objective and returned instead of the MILP's when it
//! is strictly better ([`MilpExact::sequential_chosen`] counts those periods), so the result is
//! never worse than sequential PWM with one pulse per period.
//!
//! **Limits and fallback.** Each solve runs single-threaded with a wall-clock limit
//! `time_limit_s` (the exact solver checks it before every node). If the solver fails (HiGHS
//! errs, or a node LP of the exact solver reaches its pivot limit) or stops at the limit, the
//! period falls back to the sequential PWM schedule with one pulse per period and the same
//! minimum on-time ([`crate::pwm::SequentialPwm`], overflow `scale`), `fallback` is set and
//! [`MilpExact::fallbacks`] counts it. With a fixed input and a solve that finishes, the
//! output is deterministic (the exact solver has a fixed order of nodes and pivots; HiGHS is
//! deterministic on one thread); only whether the time limit is reached depends on the
//! machine.

use crate::pwm::{Overflow, PwmConfig, SequentialPwm};
use crate::registered::Registered;
use crate::slot_bnb::{AggregatedProblem, Outcome};
use crate::{
    check_input, idle_angle, limit_magnitude, FiringSchedule, Quantized, Quantizer, QuantizerError,
    QuantizerStats,
};
use geokeep_model::error::{
    require_non_negative, require_positive, Checked, ConfigError, Validate,
};
use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, N_THRUSTERS};
use geokeep_model::truth::Firing;
use good_lp::{
    highs, variable, Expression, ProblemVariables, Solution, SolutionStatus, SolverModel, Variable,
};
use nalgebra::{Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

/// How the slot MILP is given to the solver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// Per thruster a slot count `n_i = Σ_s b_{i,s}` (integer) and a total on-time
    /// `T_i = Σ_s τ_{i,s}`: an exact reformulation of the slot model, four integers instead
    /// of `4 S` binaries.
    #[default]
    Aggregated,
    /// The slot model as written, `b_{i,s}` binary and `τ_{i,s}` per slot.
    Slots,
}

/// Which solver takes the aggregated MILP (`quantizer.milp_exact.solver`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum MilpExactSolver {
    /// The crate's own branch and bound ([`crate::slot_bnb`]): the same optimum, well under a
    /// millisecond per period.
    #[default]
    Exact,
    /// HiGHS through `good_lp`.
    Highs,
}

impl MilpExactSolver {
    /// Every solver, in documentation order.
    pub const ALL: [MilpExactSolver; 2] = [MilpExactSolver::Exact, MilpExactSolver::Highs];

    /// The configuration name.
    pub fn as_str(self) -> &'static str {
        match self {
            MilpExactSolver::Exact => "exact",
            MilpExactSolver::Highs => "highs",
        }
    }

    /// Parses a configuration name; the error names `quantizer.milp_exact.solver`, the value
    /// and the known names.
    pub fn parse(name: &str) -> Result<Self, ConfigError> {
        Self::ALL
            .into_iter()
            .find(|s| s.as_str() == name)
            .ok_or_else(|| {
                ConfigError::invalid(
                    "quantizer.milp_exact.solver",
                    format!("\"{name}\""),
                    "unknown solver (known: exact, highs)",
                )
            })
    }
}

impl std::fmt::Display for MilpExactSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for MilpExactSolver {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for MilpExactSolver {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        Self::parse(&name).map_err(serde::de::Error::custom)
    }
}

/// The `[quantizer.milp_exact]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MilpExactConfig {
    /// Slots per period `S` (1..=200).
    pub slots: usize,
    /// Minimum on-time of a firing `t_min` (s); must not exceed the slot length `Δt / S`.
    pub min_on_time_s: f64,
    /// Weight `w` of the torque-impulse mismatch (N s per N m s).
    pub torque_weight: f64,
    /// Tie-breaking penalty `ε` on on-time, relative: `ε f_max` N s per second of on-time.
    pub on_time_penalty: f64,
    /// Wall-clock limit of one solve (s); a period that reaches it falls back to sequential
    /// PWM (see the module docs). Applies to both solvers.
    pub time_limit_s: f64,
    /// How the MILP is posed: `"aggregated"` (default) or `"slots"` (see the module docs);
    /// both have the same optimum.
    pub formulation: Formulation,
    /// The solver of the aggregated formulation: `"exact"` (default; the crate's branch and
    /// bound, [`crate::slot_bnb`]) or `"highs"` (HiGHS). Both find the optimum; `"exact"`
    /// takes tens of microseconds per period against tens of milliseconds. The `"slots"`
    /// formulation is always solved by HiGHS, whatever this field says.
    pub solver: MilpExactSolver,
    /// Also evaluate the off-grid sequential one-pulse schedule and keep it when strictly
    /// better (see the module docs).
    pub sequential_candidate: bool,
}

impl Default for MilpExactConfig {
    fn default() -> Self {
        Self {
            slots: 10,
            min_on_time_s: 30.0,
            torque_weight: 1.0,
            on_time_penalty: 1e-6,
            time_limit_s: 1.0,
            formulation: Formulation::Aggregated,
            solver: MilpExactSolver::Exact,
            sequential_candidate: true,
        }
    }
}

impl Validate for MilpExactConfig {
    /// Checks every field; `prefix` is the TOML path of this table.
    fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        if !(1..=200).contains(&self.slots) {
            return Err(ConfigError::invalid(
                format!("{prefix}.slots"),
                self.slots,
                "must be in 1..=200",
            ));
        }
        require_non_negative(&format!("{prefix}.min_on_time_s"), self.min_on_time_s)?;
        require_non_negative(&format!("{prefix}.torque_weight"), self.torque_weight)?;
        require_non_negative(&format!("{prefix}.on_time_penalty"), self.on_time_penalty)?;
        require_positive(&format!("{prefix}.time_limit_s"), self.time_limit_s)
    }
}

/// The commanded net force and torque impulses `Σ_i B_i^f u_i Δt`, `Σ_i B_i^τ u_i Δt` (body
/// frame; N s, N m s) with every `u_i` limited to `f_max`, and the number of limited thrusters.
pub fn commanded_impulse(
    geometry: &Geometry,
    u: &InputVector,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>, u32) {
    let (mut f, mut t, mut n) = (Vector3::zeros(), Vector3::zeros(), 0);
    for i in 0..N_THRUSTERS {
        let ([s, c], limited) = limit_magnitude(u, i, geometry.f_max);
        n += u32::from(limited);
        let ui = Vector2::new(s, c) * dt;
        f += geometry.b_force[i] * ui;
        t += geometry.b_torque[i] * ui;
    }
    (f, t, n)
}

/// The net force and torque impulses a schedule delivers (body frame; N s, N m s).
pub fn delivered_impulse(
    geometry: &Geometry,
    schedule: &FiringSchedule,
) -> (Vector3<f64>, Vector3<f64>) {
    let (mut f, mut t) = (Vector3::zeros(), Vector3::zeros());
    for fi in &schedule.firings {
        let d = fi.t_off - fi.t_on;
        f += geometry.force(fi.thruster, fi.thrust, fi.gamma) * d;
        t += geometry.torque(fi.thruster, fi.thrust, fi.gamma) * d;
    }
    (f, t)
}

/// The L1 mismatch `‖F − F_c‖₁ + w ‖T − T_c‖₁` between what `schedule` delivers and what `u`
/// commands over `dt` (magnitude-limited), the quantity [`MilpExact`] minimises (without its
/// tie-breaking term).
pub fn l1_mismatch(
    geometry: &Geometry,
    schedule: &FiringSchedule,
    u: &InputVector,
    dt: f64,
    torque_weight: f64,
) -> f64 {
    let (fc, tc, _) = commanded_impulse(geometry, u, dt);
    let (fd, td) = delivered_impulse(geometry, schedule);
    (fd - fc).lp_norm(1) + torque_weight * (td - tc).lp_norm(1)
}

/// The MILP quantizer.
#[derive(Debug, Clone)]
pub struct MilpExact {
    cfg: MilpExactConfig,
    geometry: Geometry,
    fallback: SequentialPwm,
    fallbacks: u64,
    sequential_chosen: u64,
}

/// What a solve produced: per (thruster, slot) on-times.
type SlotTimes = Vec<[f64; N_THRUSTERS]>;

impl MilpExact {
    /// A MILP quantizer for `geometry`.
    pub fn new(cfg: Checked<MilpExactConfig>, geometry: &Geometry) -> Result<Self, QuantizerError> {
        let cfg = cfg.into_inner();
        // The fallback's settings are valid when the MILP's are (one pulse, the same minimum
        // on-time); checking them costs nothing.
        let fallback = SequentialPwm::new(
            Checked::new(
                PwmConfig {
                    pulses_per_period: 1,
                    min_on_time_s: cfg.min_on_time_s,
                    overflow: Overflow::Scale,
                    ..PwmConfig::default()
                },
                "quantizer.milp_exact",
            )?,
            geometry,
        );
        Ok(Self {
            cfg,
            geometry: geometry.clone(),
            fallback,
            fallbacks: 0,
            sequential_chosen: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &MilpExactConfig {
        &self.cfg
    }

    /// Periods that fell back to sequential PWM since construction.
    pub fn fallbacks(&self) -> u64 {
        self.fallbacks
    }

    /// Periods in which the off-grid sequential candidate was strictly better and returned.
    pub fn sequential_chosen(&self) -> u64 {
        self.sequential_chosen
    }

    /// The L1 objective of a schedule for the command `u` (without the tie-breaking term).
    pub fn mismatch(&self, schedule: &FiringSchedule, u: &InputVector, dt: f64) -> f64 {
        l1_mismatch(&self.geometry, schedule, u, dt, self.cfg.torque_weight)
    }

    /// The MILP objective of a schedule: the L1 mismatch plus the tie-breaking term
    /// `ε f_max Σ` on-time (N s).
    pub fn objective(&self, schedule: &FiringSchedule, u: &InputVector, dt: f64) -> f64 {
        let on: f64 = schedule.firings.iter().map(|f| f.t_off - f.t_on).sum();
        self.mismatch(schedule, u, dt) + self.cfg.on_time_penalty * self.geometry.f_max * on
    }

    /// The aggregated MILP of one period for the command `u` at the gimbal angles `gamma`.
    pub fn aggregated_problem(
        &self,
        u: &InputVector,
        dt: f64,
        gamma: &[f64; N_THRUSTERS],
    ) -> AggregatedProblem {
        let g = &self.geometry;
        let (fc, tc, _) = commanded_impulse(g, u, dt);
        let w = self.cfg.torque_weight;
        AggregatedProblem {
            per_second: std::array::from_fn(|i| {
                let (f, t) = (
                    g.force(i, g.f_max, gamma[i]),
                    g.torque(i, g.f_max, gamma[i]),
                );
                [f[0], f[1], f[2], t[0], t[1], t[2]]
            }),
            target: [fc[0], fc[1], fc[2], tc[0], tc[1], tc[2]],
            weight: [1.0, 1.0, 1.0, w, w, w],
            on_time_cost: self.cfg.on_time_penalty * g.f_max,
            slots: self.cfg.slots,
            slot_len: dt / self.cfg.slots as f64,
            min_on_time: self.cfg.min_on_time_s,
        }
    }

    /// Solves the MILP with the configured solver; `None` when the solver fails or stops at
    /// the time limit.
    fn solve(&self, u: &InputVector, dt: f64, gamma: &[f64; N_THRUSTERS]) -> Option<SlotTimes> {
        match (self.cfg.formulation, self.cfg.solver) {
            (Formulation::Aggregated, MilpExactSolver::Exact) => self.solve_exact(u, dt, gamma),
            _ => self.solve_highs(u, dt, gamma),
        }
    }

    /// The aggregated MILP by [`crate::slot_bnb`], laid out by [`slot_layout`].
    fn solve_exact(
        &self,
        u: &InputVector,
        dt: f64,
        gamma: &[f64; N_THRUSTERS],
    ) -> Option<SlotTimes> {
        let start = Instant::now();
        let deadline = Duration::try_from_secs_f64(self.cfg.time_limit_s)
            .ok()
            .and_then(|d| start.checked_add(d));
        let problem = self.aggregated_problem(u, dt, gamma);
        match problem.solve(deadline) {
            Outcome::Optimal(sol) => Some(slot_layout(
                &sol.counts,
                &sol.totals,
                problem.slots,
                problem.slot_len,
                problem.min_on_time,
            )),
            Outcome::TimeLimit { .. } | Outcome::LpFailure => None,
        }
    }

    /// Builds and solves the MILP with HiGHS; `None` when HiGHS fails or stops at the time
    /// limit.
    fn solve_highs(
        &self,
        u: &InputVector,
        dt: f64,
        gamma: &[f64; N_THRUSTERS],
    ) -> Option<SlotTimes> {
        let g = &self.geometry;
        let n_s = self.cfg.slots;
        let len = dt / n_s as f64;
        let t_min = self.cfg.min_on_time_s;
        let (fc, tc, _) = commanded_impulse(g, u, dt);
        let af: [Vector3<f64>; N_THRUSTERS] =
            std::array::from_fn(|i| g.force(i, g.f_max, gamma[i]));
        let at: [Vector3<f64>; N_THRUSTERS] =
            std::array::from_fn(|i| g.torque(i, g.f_max, gamma[i]));

        let mut vars = ProblemVariables::new();
        let ef: [Variable; 3] = std::array::from_fn(|_| vars.add(variable().min(0.0)));
        let et: [Variable; 3] = std::array::from_fn(|_| vars.add(variable().min(0.0)));
        // Slots: b_{i,s}, τ_{i,s}. Aggregated: n_i = Σ_s b_{i,s} and T_i = Σ_s τ_{i,s}.
        let (b, tau, n, big_t) = match self.cfg.formulation {
            Formulation::Slots => {
                let b: Vec<[Variable; N_THRUSTERS]> = (0..n_s)
                    .map(|_| std::array::from_fn(|_| vars.add(variable().binary())))
                    .collect();
                let tau: Vec<[Variable; N_THRUSTERS]> = (0..n_s)
                    .map(|_| std::array::from_fn(|_| vars.add(variable().min(0.0).max(len))))
                    .collect();
                (b, tau, Vec::new(), Vec::new())
            }
            Formulation::Aggregated => {
                let n: Vec<Variable> = (0..N_THRUSTERS)
                    .map(|_| vars.add(variable().integer().min(0.0).max(n_s as f64)))
                    .collect();
                let big_t: Vec<Variable> = (0..N_THRUSTERS)
                    .map(|_| vars.add(variable().min(0.0).max(dt)))
                    .collect();
                (Vec::new(), Vec::new(), n, big_t)
            }
        };
        let total: [Expression; N_THRUSTERS] = std::array::from_fn(|i| {
            let mut e = Expression::default();
            match self.cfg.formulation {
                Formulation::Slots => tau.iter().for_each(|row| e.add_mul(1.0, row[i])),
                Formulation::Aggregated => e.add_mul(1.0, big_t[i]),
            }
            e
        });

        let mut objective = Expression::default();
        for k in 0..3 {
            objective.add_mul(1.0, ef[k]);
            objective.add_mul(self.cfg.torque_weight, et[k]);
        }
        let eps = self.cfg.on_time_penalty * g.f_max;
        if eps > 0.0 {
            for t in &total {
                objective += eps * t.clone();
            }
        }

        let mut model = vars
            .minimise(objective)
            .using(highs)
            .set_threads(1)
            .set_time_limit(self.cfg.time_limit_s);
        match self.cfg.formulation {
            Formulation::Slots => {
                for s in 0..n_s {
                    let mut used = Expression::default();
                    for i in 0..N_THRUSTERS {
                        used.add_mul(1.0, b[s][i]);
                        model.add_constraint((tau[s][i] - len * b[s][i]).leq(0.0));
                        if t_min > 0.0 {
                            model.add_constraint((tau[s][i] - t_min * b[s][i]).geq(0.0));
                        }
                        if s + 1 < n_s {
                            let mut before = Expression::default();
                            for &bj in &b[s][..=i] {
                                before.add_mul(1.0, bj);
                            }
                            model.add_constraint((b[s + 1][i] - before).leq(0.0));
                        }
                    }
                    model.add_constraint(used.leq(1.0));
                }
            }
            Formulation::Aggregated => {
                let mut used = Expression::default();
                for i in 0..N_THRUSTERS {
                    used.add_mul(1.0, n[i]);
                    model.add_constraint((big_t[i] - len * n[i]).leq(0.0));
                    if t_min > 0.0 {
                        model.add_constraint((big_t[i] - t_min * n[i]).geq(0.0));
                    }
                }
                model.add_constraint(used.leq(n_s as f64));
            }
        }
        for k in 0..3 {
            let mut df = Expression::default();
            let mut dtq = Expression::default();
            for i in 0..N_THRUSTERS {
                df += af[i][k] * total[i].clone();
                dtq += at[i][k] * total[i].clone();
            }
            model.add_constraint((df.clone() - ef[k]).leq(fc[k]));
            model.add_constraint((df + ef[k]).geq(fc[k]));
            model.add_constraint((dtq.clone() - et[k]).leq(tc[k]));
            model.add_constraint((dtq + et[k]).geq(tc[k]));
        }

        let sol = model.solve().ok()?;
        if matches!(sol.status(), SolutionStatus::TimeLimit) {
            return None;
        }
        Some(match self.cfg.formulation {
            Formulation::Slots => (0..n_s)
                .map(|s| {
                    std::array::from_fn(|i| {
                        if sol.value(b[s][i]) > 0.5 {
                            sol.value(tau[s][i]).clamp(t_min, len)
                        } else {
                            0.0
                        }
                    })
                })
                .collect(),
            Formulation::Aggregated => {
                let counts: [usize; N_THRUSTERS] =
                    std::array::from_fn(|i| sol.value(n[i]).round().max(0.0) as usize);
                let totals: [f64; N_THRUSTERS] = std::array::from_fn(|i| sol.value(big_t[i]));
                slot_layout(&counts, &totals, n_s, len, t_min)
            }
        })
    }
}

/// Lays out per-thruster totals `T_i` over at most `n_i` slots each (thrusters in order, on
/// consecutive slots from the first): the fewest slots `⌈T_i / L⌉` (at least one, at most
/// `n_i`) with pieces in `[t_min, L]`, the first ones full, so that consecutive full slots
/// merge into one firing.
fn slot_layout(
    counts: &[usize; N_THRUSTERS],
    totals: &[f64; N_THRUSTERS],
    n_s: usize,
    len: f64,
    t_min: f64,
) -> SlotTimes {
    let mut out = vec![[0.0; N_THRUSTERS]; n_s];
    let mut s = 0;
    for i in 0..N_THRUSTERS {
        let total = totals[i].min(counts[i] as f64 * len);
        if counts[i] == 0 || total <= 1e-9 {
            continue;
        }
        let k = ((total / len - 1e-9).ceil() as usize).clamp(1, counts[i]);
        let total = total.max(k as f64 * t_min);
        // Every piece starts at t_min; the rest fills the pieces up to L in order.
        let mut rest = total - k as f64 * t_min;
        for _ in 0..k {
            if s >= n_s {
                break;
            }
            let extra = rest.min(len - t_min).max(0.0);
            out[s][i] = t_min + extra;
            rest -= extra;
            s += 1;
        }
    }
    out
}

impl Registered for MilpExact {
    const NAME: &'static str = "milp-exact";
    const HELP: &'static str =
        "per-period slot assignment by an exact MILP (branch and bound, or HiGHS), one thruster at a time";
    type Settings = MilpExactConfig;

    fn build(
        settings: Checked<&MilpExactConfig>,
        geometry: &Geometry,
    ) -> Result<Self, QuantizerError> {
        Self::new(settings.cloned(), geometry)
    }
}

impl Quantizer for MilpExact {
    fn name(&self) -> &str {
        <Self as Registered>::NAME
    }

    fn schedule(&mut self, u: &InputVector, t0: f64, dt: f64) -> Result<Quantized, QuantizerError> {
        let start = Instant::now();
        check_input(u, dt)?;
        let n_s = self.cfg.slots;
        let len = dt / n_s as f64;
        if self.cfg.min_on_time_s > len {
            return Err(ConfigError::invalid(
                "quantizer.milp_exact.min_on_time_s",
                self.cfg.min_on_time_s,
                format!("exceeds the slot length Δt / slots = {len} s"),
            )
            .into());
        }
        let mut stats = QuantizerStats::default();
        let mut gamma = [0.0; N_THRUSTERS];
        let mut any = false;
        for (i, g) in gamma.iter_mut().enumerate() {
            let ([s, c], limited) = limit_magnitude(u, i, self.geometry.f_max);
            stats.magnitude_limited += u32::from(limited);
            if s != 0.0 || c != 0.0 {
                *g = s.atan2(c);
                any = true;
            } else {
                *g = idle_angle(&self.geometry, i);
            }
        }
        if !any {
            stats.solve_time = start.elapsed();
            return Ok(Quantized {
                schedule: FiringSchedule::off(t0, dt),
                stats,
            });
        }

        let Some(times) = self.solve(u, dt, &gamma) else {
            self.fallbacks += 1;
            let mut q = self.fallback.schedule(u, t0, dt)?;
            q.stats.fallback = true;
            q.stats.solve_time = start.elapsed();
            return Ok(q);
        };

        let t_end = t0 + dt;
        let f_max = self.geometry.f_max;
        let mut firings: Vec<Firing> = Vec::new();
        for (s, row) in times.iter().enumerate() {
            for (i, &on) in row.iter().enumerate() {
                if on <= 0.0 {
                    continue;
                }
                let t_on = t0 + s as f64 * len;
                let slot_end = if s + 1 == n_s {
                    t_end
                } else {
                    t0 + (s + 1) as f64 * len
                };
                let t_off = (t_on + on).min(slot_end);
                match firings.last_mut() {
                    // A full slot followed by the same thruster: one continuous firing.
                    Some(last) if last.thruster == i && last.t_off >= t_on - 1e-6 => {
                        last.t_off = t_off
                    }
                    _ => firings.push(Firing {
                        thruster: i,
                        t_on,
                        t_off,
                        gamma: gamma[i],
                        thrust: f_max,
                    }),
                }
            }
        }
        let schedule = FiringSchedule { t0, dt, firings };
        if self.cfg.sequential_candidate {
            let seq = self.fallback.schedule(u, t0, dt)?;
            // Relative margin: prefer the MILP's schedule unless the other is clearly better.
            let (m_grid, m_seq) = (
                self.mismatch(&schedule, u, dt),
                self.mismatch(&seq.schedule, u, dt),
            );
            if m_seq < m_grid - 1e-9 * (1.0 + m_grid) {
                self.sequential_chosen += 1;
                let mut stats = seq.stats;
                stats.solve_time = start.elapsed();
                return Ok(Quantized {
                    schedule: seq.schedule,
                    stats,
                });
            }
        }
        stats.solve_time = start.elapsed();
        Ok(Quantized { schedule, stats })
    }
}

//! The condensed QP of eq. 10 that both MPCs solve.
//!
//! With the free response `c_k` (`c_1 = A x_0 + f_0`, `c_{k+1} = A c_k + f_k`) the predictions
//! are `X = c + Γ U` ([`prediction`]), so the Hessian `H = 2(Γᵀ Q̄ Γ + R̄)` ([`hessian`]), the
//! constraint rows ([`rows`]) and the cones ([`cones`]) are built once; each step only
//! recomputes `c`, the linear term (by the adjoint recursion, [`CondensedQp::update`]) and the
//! row bounds.

mod cones;
mod hessian;
mod prediction;
mod rows;

pub(crate) use prediction::stage_weights;
pub use prediction::INCLINATION_STATES;
pub(crate) use rows::ExtraRows;

use crate::controller::ControllerError;
use crate::keep_out::{keep_out_direction, KeepOut, KEEP_OUT_DIRECTIONS};
use crate::mpc::StateBounds;
use crate::riccati::{dare_fixed_with, DareOptions};
use crate::weights::MpcWeights;
use geokeep_model::linear::{idx, InputVector, LinearModel, StateVector, NU, NX};
use geokeep_model::spacecraft::N_THRUSTERS;
use geokeep_qp::{QpData, QpProblem, StageQp, INFINITY};
use nalgebra::{DMatrix, DVector, SMatrix};

/// What the condensed QP is built from besides the model, the weights and the bounds (the QP
/// MPC's settings, [`crate::qp_mpc::QpMpcConfig::condense_options`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CondenseOptions {
    /// Prediction horizon N.
    pub horizon: usize,
    /// The split horizon N_i of the inclination states (None: N).
    pub inclination_horizon: Option<usize>,
    /// Exact L1 penalty ρ per unit of slack.
    pub slack_penalty: f64,
    /// Quadratic slack weight q_s.
    pub slack_quadratic: f64,
    /// Absolute gimbal range `[γ_min, γ_max]` (deg), or none.
    pub gimbal_limits_deg: Option<[f64; 2]>,
    /// Keep the input box `0 ≤ u ≤ f_max`.
    pub input_bounds: bool,
    /// ‖u_i‖₂ ≤ f_max as second-order cones.
    pub magnitude_cone: bool,
    /// The soft keep-out rows of a coordinated fleet, in units of this separation (m;
    /// [`crate::keep_out`]), or none.
    pub keep_out_m: Option<f64>,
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
    /// Number of keep-out rows (2 per direction and step) below those, with their separation
    /// (m; [`CondenseOptions::keep_out_m`]).
    pub n_keep_out_rows: usize,
    pub keep_out_m: Option<f64>,
    /// Terminal weight P (the DARE solution).
    pub p: SMatrix<f64, NX, NX>,
    /// The weight of each predicted state x_1 … x_N (Q, …, Q, P; see
    /// [`crate::qp_mpc::QpMpcConfig::inclination_horizon`] for the split horizon's).
    pub stage_weights: Vec<SMatrix<f64, NX, NX>>,
    /// Free response c_1 … c_N of the last update.
    pub free: DVector<f64>,
    /// The linear fuel term `r₁` added to every input entry of f ([`MpcWeights::fuel_linear`]).
    pub fuel_linear: f64,
    /// Whether the input box `0 ≤ u ≤ f_max` is kept ([`CondenseOptions::input_bounds`]).
    pub input_bounds: bool,
    /// The same QP in its stage-wise form (states as variables, the dynamics as equalities;
    /// [`geokeep_qp::stagewise`]), whose condensed twin is `problem`; `None` with extra or
    /// keep-out rows, which the stage-wise form does not hold.
    pub stage: Option<StageQp>,
}

impl CondensedQp {
    /// Builds the condensed QP for `model` with the given weights, bounds and options, with
    /// `extra(n, nv)` rows appended (the MILP MPC's convex-hull rows).
    pub(crate) fn build(
        model: &LinearModel,
        weights: &MpcWeights,
        bounds: StateBounds,
        options: &CondenseOptions,
        extra: Option<&dyn Fn(usize, usize) -> ExtraRows>,
    ) -> Result<Self, ControllerError> {
        bounds.validate()?;
        let n = options.horizon;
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

        let gamma = prediction::prediction_matrix(a, b, n);
        // Q̄ = blkdiag(W_1, …, W_N) on x_1 … x_N: Q, …, Q, P for the paper.
        let stage_weights = stage_weights(&q, &p, n, options.inclination_horizon);
        let outs = bounds.outputs();
        let nu_all = NU * n;
        let ns = outs.len() * n;
        let nk = options.keep_out_m.map_or(0, |_| KEEP_OUT_DIRECTIONS * n);
        let nv = nu_all + ns + nk;
        let h = hessian::condensed_hessian(
            &gamma,
            &stage_weights,
            &r,
            ns + nk,
            options.slack_quadratic,
        );
        let rows = rows::condensed_rows(
            &gamma,
            &outs,
            n,
            nv,
            options.gimbal_limits_deg,
            options.keep_out_m,
            extra.map(|e| e(n, nv)),
        );
        let f_max = model.geometry.f_max;
        let mut lb = DVector::<f64>::zeros(nv);
        let mut ub = DVector::<f64>::from_element(nv, INFINITY);
        for i in 0..nu_all {
            if options.input_bounds {
                ub[i] = f_max;
            } else {
                lb[i] = -INFINITY;
            }
        }
        let mut f = DVector::<f64>::zeros(nv);
        for i in nu_all..nv {
            f[i] = options.slack_penalty;
        }
        let socs = if options.magnitude_cone {
            cones::magnitude_cones(n, nv, f_max)
        } else {
            Vec::new()
        };
        let stage = (extra.is_none() && options.keep_out_m.is_none()).then(|| {
            stage_form(
                model,
                &stage_weights,
                &r,
                &outs,
                options.slack_quadratic,
                options.gimbal_limits_deg,
            )
        });
        let problem = QpProblem {
            h,
            a: rows.a,
            socs,
            data: QpData {
                f,
                lb,
                ub,
                bl: rows.bl,
                bu: rows.bu,
            },
        };
        Ok(Self {
            outputs: outs,
            n,
            nv,
            gamma,
            a_t: a.transpose(),
            b_t: b.transpose(),
            problem,
            n_soft_rows: rows.n_soft,
            n_gimbal_rows: rows.n_gimbal,
            n_keep_out_rows: rows.n_keep_out,
            keep_out_m: options.keep_out_m,
            p,
            stage_weights,
            free: DVector::zeros(NX * n),
            fuel_linear: weights.fuel_linear,
            input_bounds: options.input_bounds,
            stage,
        })
    }

    /// The natural stage-wise data of the last update ([`geokeep_qp::StageData`]): x_0 and the
    /// forecast forcing instead of the free response, the windows as ±1 on the outputs, the
    /// fuel price and the slack penalty in f. Its objective is the QP's plus
    /// [`Self::free_cost`].
    pub(crate) fn stage_data(
        &self,
        x0: &StateVector,
        forcing: &[StateVector],
    ) -> geokeep_qp::StageData {
        let n = self.n;
        let mut qp = self.problem.data.clone();
        for i in 0..(NU * n) {
            qp.f[i] = self.fuel_linear;
        }
        let ny = self.outputs.len();
        for r in 0..(ny * n) {
            qp.bu[2 * r] = 1.0;
            qp.bl[2 * r + 1] = -1.0;
        }
        let mut f = DVector::zeros(NX * n);
        for (k, fk) in forcing.iter().take(n).enumerate() {
            f.rows_mut(NX * k, NX).copy_from(fk);
        }
        geokeep_qp::StageData {
            x0: DVector::from_column_slice(x0.as_slice()),
            forcing: f,
            q_lin: DVector::zeros(NX * n),
            qp,
        }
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

    /// Sets the keep-out rows' bounds for the free response of the last [`Self::update`]: row
    /// `(k, m)` keeps `d_mᵀ δr(x_{k+1}) ≥ keep_out.lower_m[k][m]` (soft), and every row is
    /// open with `None`. Errors when the QP was built without keep-out rows and `keep_out`
    /// bounds one, or when it covers fewer steps than the horizon.
    pub(crate) fn set_keep_out(
        &mut self,
        keep_out: Option<&KeepOut>,
    ) -> Result<(), ControllerError> {
        if let Some(k) = keep_out.filter(|k| k.len() < self.n) {
            return Err(ControllerError::ShortKeepOut {
                needed: self.n,
                got: k.len(),
            });
        }
        let Some(d) = self.keep_out_m else {
            return match keep_out {
                Some(k) if !k.is_open() => Err(ControllerError::NoKeepOut),
                _ => Ok(()),
            };
        };
        let base = self.n_soft_rows + self.n_gimbal_rows;
        let data = &mut self.problem.data;
        for k in 0..self.n {
            let c = self.free.fixed_rows::<3>(NX * k + idx::DR);
            for m in 0..KEEP_OUT_DIRECTIONS {
                let lower = keep_out.map_or(f64::NEG_INFINITY, |ko| ko.lower_m[k][m]);
                let lo = base + 2 * (KEEP_OUT_DIRECTIONS * k + m) + 1;
                data.bl[lo] = if lower == f64::NEG_INFINITY {
                    -INFINITY
                } else {
                    (lower - keep_out_direction(m).dot(&c)) / d
                };
            }
        }
        Ok(())
    }

    /// Sets the input box of every step k and thruster i to `0 ≤ u_{i,k} ≤ usable[k][i] f_max`
    /// (both components of u_i): the time-varying input bounds of the operating rules
    /// ([`geokeep_model::operations::PlanningContext::usable`]: 0 in a known outage, the
    /// sunlit share of a period under a forbidden eclipse). `None` restores the plain box of
    /// eq. 8–9. Without `input_bounds` (an unbounded QP, a test aid) only the upper bound of a
    /// restricted input is set. The warm start stays valid: the bounds are data of the QP.
    pub(crate) fn set_input_limits(&mut self, usable: Option<&[[f64; N_THRUSTERS]]>, f_max: f64) {
        let data = &mut self.problem.data;
        for k in 0..self.n {
            for i in 0..N_THRUSTERS {
                let frac = usable.map_or(1.0, |u| u[k][i].clamp(0.0, 1.0));
                for j in 0..2 {
                    let v = NU * k + 2 * i + j;
                    if self.input_bounds {
                        data.ub[v] = frac * f_max;
                    } else if frac < 1.0 {
                        data.lb[v] = 0.0;
                        data.ub[v] = frac * f_max;
                    } else {
                        data.lb[v] = -INFINITY;
                        data.ub[v] = INFINITY;
                    }
                }
            }
        }
    }

    /// How the QP's constraints (bounds then rows, [`geokeep_qp::SoftBoundSolver::set_shift`])
    /// move from one period to the next: every bound and row of step k ≥ 1 becomes the same one
    /// of step k − 1; step 0's and the extra rows have no successor.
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
        let n_keep_out = if self.n_keep_out_rows > 0 {
            KEEP_OUT_DIRECTIONS
        } else {
            0
        };
        let blocks = [
            (0, NU),
            (nu_all, ny),
            (nu_all + ny * n, n_keep_out),
            (nv, 2 * ny),
            (nv + self.n_soft_rows, n_gimbal),
            (nv + self.n_soft_rows + self.n_gimbal_rows, 2 * n_keep_out),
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

    /// The predicted states x_1 … x_N for the plan `z` (inputs first).
    pub(crate) fn predicted_states(&self, z: &DVector<f64>) -> Vec<StateVector> {
        let u = z.rows(0, NU * self.n);
        let x = &self.free + &self.gamma * u;
        (0..self.n)
            .map(|k| StateVector::from_column_slice(x.rows(NX * k, NX).as_slice()))
            .collect()
    }
}

/// The stage-wise form of the condensed QP (the ½ convention: `Q_k = 2 W_k`, `R = 2 R`,
/// `q_s = 2 × the quadratic slack weight`); the gimbal rows of [`rows`] as the stage's input
/// rows, in the same order.
fn stage_form(
    model: &LinearModel,
    stage_weights: &[SMatrix<f64, NX, NX>],
    r: &SMatrix<f64, NU, NU>,
    outputs: &[(usize, f64)],
    slack_quadratic: f64,
    gimbal_limits_deg: Option<[f64; 2]>,
) -> StageQp {
    let dense = |m: &[f64], rows: usize, cols: usize| DMatrix::from_column_slice(rows, cols, m);
    let input_rows = match gimbal_limits_deg {
        Some([gmin, gmax]) => {
            let (tmin, tmax) = (gmin.to_radians().tan(), gmax.to_radians().tan());
            let mut d = DMatrix::zeros(2 * N_THRUSTERS, NU);
            for i in 0..N_THRUSTERS {
                d[(2 * i, 2 * i)] = 1.0;
                d[(2 * i, 2 * i + 1)] = -tmax;
                d[(2 * i + 1, 2 * i)] = 1.0;
                d[(2 * i + 1, 2 * i + 1)] = -tmin;
            }
            d
        }
        None => DMatrix::zeros(0, NU),
    };
    StageQp {
        a: dense(model.a_d.as_slice(), NX, NX),
        b: dense(model.b_d.as_slice(), NX, NU),
        q: stage_weights
            .iter()
            .map(|w| dense(w.as_slice(), NX, NX) * 2.0)
            .collect(),
        r: dense(r.as_slice(), NU, NU) * 2.0,
        outputs: outputs.to_vec(),
        slack_hessian: 2.0 * slack_quadratic,
        input_rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use geokeep_model::attitude::AttitudeLoopConfig;
    use geokeep_model::forces::PerturbationConfig;
    use geokeep_model::truth::{IntegratorConfig, TruthModel};
    use geokeep_qp::{ActiveSetSettings, QpSolver, SoftBoundSolver};

    /// The QP of one step from `x` with and without keep-out rows.
    fn pair(x: &StateVector) -> (CondensedQp, CondensedQp) {
        let truth = TruthModel::at_epoch(
            "2017-01-01T00:00:00Z",
            3.0 * 86_400.0,
            &PerturbationConfig::default(),
            &AttitudeLoopConfig::default(),
            &IntegratorConfig::default(),
        )
        .unwrap();
        let lin = LinearModel::new(&truth, 3600.0).unwrap();
        let bounds = StateBounds::from_windows(lin.r_bar, 0.1, 0.1, [0.02; 3]);
        let options = crate::qp_mpc::QpMpcConfig::default().condense_options();
        let with = CondenseOptions {
            keep_out_m: Some(5_000.0),
            ..options.clone()
        };
        let forcing = lin.forcing_horizon(&truth, 0.0, options.horizon);
        let w = MpcWeights::default();
        let mut a = CondensedQp::build(&lin, &w, bounds, &options, None).unwrap();
        let mut b = CondensedQp::build(&lin, &w, bounds, &with, None).unwrap();
        for qp in [&mut a, &mut b] {
            qp.update(&lin.a_d, x, &forcing);
            qp.set_keep_out(None).unwrap();
        }
        (a, b)
    }

    #[test]
    fn open_keep_out_rows_and_their_slacks_leave_the_optimum_where_it_is() {
        let mut x = StateVector::zeros();
        x[idx::DR] = 300.0;
        x[idx::DR + 1] = -2_000.0;
        let (a, b) = pair(&x);
        assert_eq!(b.nv, a.nv + KEEP_OUT_DIRECTIONS * a.n);
        assert_eq!(b.n_keep_out_rows, 2 * KEEP_OUT_DIRECTIONS * a.n);
        assert!(b.stage.is_none());
        let solve = |qp: &CondensedQp| {
            SoftBoundSolver::new(&qp.problem, ActiveSetSettings::default())
                .unwrap()
                .solve(&qp.problem.data)
                .unwrap()
        };
        let (sa, sb) = (solve(&a), solve(&b));
        assert!(sa.status.is_solved() && sb.status.is_solved());
        let nu = NU * a.n;
        let diff = (sa.x.rows(0, nu) - sb.x.rows(0, nu)).amax();
        assert!(diff < 1e-9, "inputs differ by {diff} N");
        assert!(sa.x.amax() > 1e-3, "the plan fires");
        // Every keep-out slack is zero.
        assert!(sb.x.rows(a.nv, b.nv - a.nv).amax() < 1e-12);
    }
}

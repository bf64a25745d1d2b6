//! `kalman`: a discrete Kalman filter on the shared linear model (eq. 7, 21 states), with
//! the thrusters' calibration and an empirical acceleration beside it (the filter's own
//! 11 states, [`crate::process`]).
//!
//! - **Prediction** over each filter step `h`:
//!   `x ← A_h x + f_h + Σ_j M_j ū_j + G θ + B_{w,h} a`, with the forecast forcing `f_h` of
//!   the step and the mean commanded input `ū_j` over each of its sub-steps of length `δ`
//!   (≤ 60 s), `M_j = e^{A(h − (j+1)δ)} B_δ`: the filter knows when within a period the
//!   quantizer fires, not only the period's mean (a PWM pulse at the start or the end of an
//!   hour moves the position by metres against the zero-order hold). `θ` are the thruster
//!   calibration states with their effect `G` over the step, `a` the empirical acceleration
//!   (Gauss–Markov, `a ← e^{−h/τ} a`). `P ← F P Fᵀ + Q` ([`crate::process`]).
//! - **Position fixes** `y = δr_h + v`, `v ~ N(0, diag σ²)` (the linearised measurement of
//!   the truth, `H = [I₃ 0]`): the innovation's χ² `d² = νᵀ S⁻¹ ν` is tested against
//!   `navigation.outlier_gate`; an accepted fix updates `x` and `P` in Joseph form. After
//!   [`MAX_REJECTED_IN_A_ROW`] rejections in a row the filter no longer trusts itself: the
//!   next fix is taken with the orbit block's covariance reset to its initial value (a gate
//!   must not lock a diverged filter out of its measurements).
//! - **The attitude block** (δθ, δω, γ̇, x̂_d) is taken from the on-board knowledge at each
//!   control step with its covariance ([`crate::process`]).

use crate::estimator::{Estimate, Estimator, FixOutcome, Onboard};
use crate::process::{ProcessNoise, N_CAL};
use crate::registered::{BuildContext, EstimatorError, Registered};
use geokeep_model::constants::DAY_S;
use geokeep_model::linear::{
    idx, InputVector, LinearModel, MatA, MatB, MatBw, StateVector, NU, NX,
};
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector3};

/// Number of control periods the steady-state covariance recursion runs at most.
const STEADY_PERIODS: usize = 20_000;

/// Rejected fixes in a row after which the next is taken with a reset covariance.
pub const MAX_REJECTED_IN_A_ROW: usize = 3;

/// The filter's state: the 21 linear states, the calibration, the empirical acceleration.
const NK: usize = NX + N_CAL + 3;
/// Offset of the calibration states.
const CAL: usize = NX;
/// Offset of the empirical acceleration.
const EMP: usize = NX + N_CAL;
/// Index of the attitude block (δθ, δω, γ̇, x̂_d): `ATT..NX`.
const ATT: usize = idx::DTHETA;
/// The orbit block: `0..ORBIT`.
const ORBIT: usize = 6;

type MatK = SMatrix<f64, NK, NK>;
type VecK = SVector<f64, NK>;

/// The filter.
#[derive(Debug, Clone)]
pub struct Kalman {
    /// `A_h`.
    phi: MatA,
    /// `M_j` for each sub-step.
    responses: Vec<MatB>,
    /// `B_{w,h}`: a constant acceleration over the step.
    bw: MatBw,
    /// `e^{−h/τ}` of the empirical acceleration.
    decay: f64,
    /// The white-acceleration part of Q over one step.
    q_floor: MatA,
    process: ProcessNoise,
    /// Spacecraft mass (kg).
    mass: f64,
    /// Step length (s).
    h: f64,
    /// Running mean over about a day of the commanded thrust acceleration (m/s²).
    thrust_accel: f64,
    /// Fix noise covariance (m²).
    r_fix: Matrix3<f64>,
    gate: f64,
    rejected_in_a_row: usize,
    /// Model the central field's second-order term (`ekf`).
    second_order: bool,
    /// `3 n² / r̄` (1/(m s²)).
    k2: f64,
    p0: MatK,
    x: VecK,
    p: MatK,
    steady: Option<MatA>,
}

impl Kalman {
    /// The estimate of the 21 linear states.
    pub fn state(&self) -> StateVector {
        self.x.fixed_rows::<NX>(0).into()
    }

    /// The estimate's error covariance on the 21 linear states.
    pub fn covariance(&self) -> MatA {
        self.p.fixed_view::<NX, NX>(0, 0).into()
    }

    /// The estimated thruster calibration `[b_1, g_1, …, b_4, g_4]` (relative magnitude
    /// error, angle error in rad).
    pub fn calibration(&self) -> [f64; N_CAL] {
        std::array::from_fn(|i| self.x[CAL + i])
    }

    /// The central field's second-order relative acceleration at the Hill offset `r` (m/s²):
    /// `(3 n² / r̄) [−x² + (y² + z²)/2, x y, x z]`.
    fn second_order_accel(&self, r: &Vector3<f64>) -> Vector3<f64> {
        let (x, y, z) = (r.x, r.y, r.z);
        Vector3::new(-x * x + 0.5 * (y * y + z * z), x * y, x * z) * self.k2
    }

    /// The filter with the central field's second-order term in its prediction and
    /// transition (the `ekf` estimator), from the same context.
    pub fn build_second_order(ctx: &BuildContext<'_>) -> Result<Self, EstimatorError> {
        Self::build_with(ctx, true)
    }

    /// The transition over a step without thrust.
    fn transition(&self) -> MatK {
        let mut f = MatK::identity();
        f.fixed_view_mut::<NX, NX>(0, 0).copy_from(&self.phi);
        f.fixed_view_mut::<NX, 3>(0, EMP).copy_from(&self.bw);
        for j in 0..3 {
            f[(EMP + j, EMP + j)] = self.decay;
        }
        f
    }

    /// The process noise of a step with the 21-state part `q21`.
    fn process_matrix(&self, q21: &MatA) -> MatK {
        let mut q = MatK::zeros();
        q.fixed_view_mut::<NX, NX>(0, 0).copy_from(q21);
        let s = self
            .process
            .empirical_sigma(self.thrust_accel, self.second_order);
        let qa = s * s * (1.0 - self.decay * self.decay);
        for j in 0..3 {
            q[(EMP + j, EMP + j)] = qa;
        }
        q
    }

    /// The covariance recursion alone (no state), from the initial covariance: `periods`
    /// control periods of `steps_per_period` steps with a fix every `steps_per_fix` steps,
    /// without thrust. Returns the covariance of the 21 linear states at the last control
    /// step.
    pub fn covariance_recursion(
        &self,
        periods: usize,
        steps_per_period: usize,
        steps_per_fix: usize,
    ) -> MatA {
        let f = self.transition();
        let q = self.process_matrix(&self.q_floor);
        let mut p = self.p0;
        let mut step = 0usize;
        let mut last = p;
        for _ in 0..periods {
            for _ in 0..steps_per_period {
                p = f * p * f.transpose() + q;
                step += 1;
                if step % steps_per_fix == 0 {
                    p = self.joseph(&p).0;
                }
            }
            let change = (p - last).abs().max() / p.abs().max().max(1e-300);
            last = p;
            if change < 1e-12 {
                break;
            }
        }
        p.fixed_view::<NX, NX>(0, 0).into()
    }

    /// The Joseph-form update of `p` by a fix, and its gain.
    fn joseph(&self, p: &MatK) -> (MatK, SMatrix<f64, NK, 3>) {
        let s = p.fixed_view::<3, 3>(idx::DR, idx::DR) + self.r_fix;
        let s_inv = s.try_inverse().unwrap_or_else(Matrix3::zeros);
        let pht: SMatrix<f64, NK, 3> = p.fixed_view::<NK, 3>(0, idx::DR).into();
        let k = pht * s_inv;
        let mut ikh = MatK::identity();
        for r in 0..NK {
            for c in 0..3 {
                ikh[(r, idx::DR + c)] -= k[(r, c)];
            }
        }
        let p_new = ikh * p * ikh.transpose() + k * self.r_fix * k.transpose();
        (0.5 * (p_new + p_new.transpose()), k)
    }
}

impl Estimator for Kalman {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn init(&mut self, x0: &StateVector) {
        self.x = VecK::zeros();
        self.x.fixed_rows_mut::<NX>(0).copy_from(x0);
        self.p = self.p0;
        self.rejected_in_a_row = 0;
    }

    fn predict(&mut self, forcing: &StateVector, inputs: &[InputVector]) {
        let mut q21 = self.q_floor;
        let g = self.process.thrust_parts(&self.responses, inputs, &mut q21);
        let x21: StateVector = self.x.fixed_rows::<NX>(0).into();
        let theta: SVector<f64, N_CAL> = self.x.fixed_rows::<N_CAL>(CAL).into();
        let a: Vector3<f64> = self.x.fixed_rows::<3>(EMP).into();
        let mut next = self.phi * x21 + forcing + g * theta + self.bw * a;
        for (m, u) in self.responses.iter().zip(inputs) {
            if u.iter().any(|&v| v != 0.0) {
                next += m * u;
            }
        }
        let mut f = self.transition();
        if self.second_order {
            // The central field's second-order term (module docs), by the trapezoid over the
            // step between the estimate and its linear prediction, and its Jacobian at the
            // estimate.
            let r0: Vector3<f64> = x21.fixed_rows::<3>(idx::DR).into();
            let r1: Vector3<f64> = next.fixed_rows::<3>(idx::DR).into();
            let mean = 0.5 * (self.second_order_accel(&r0) + self.second_order_accel(&r1));
            next += self.bw * mean;
            let (x, y, z) = (r0.x, r0.y, r0.z);
            let jac = Matrix3::new(-2.0 * x, y, z, y, x, 0.0, z, 0.0, x) * self.k2;
            let d = self.bw * jac;
            let mut block = f.fixed_view_mut::<NX, 3>(0, idx::DR);
            block += d;
        }
        self.x.fixed_rows_mut::<NX>(0).copy_from(&next);
        self.x.fixed_rows_mut::<3>(EMP).copy_from(&(a * self.decay));
        f.fixed_view_mut::<NX, N_CAL>(0, CAL).copy_from(&g);
        let p = f * self.p * f.transpose() + self.process_matrix(&q21);
        self.p = 0.5 * (p + p.transpose());
        // The mean commanded thrust acceleration, over about a day.
        let accel = inputs
            .iter()
            .map(|u| {
                (0..NU / 2)
                    .map(|i| u[2 * i].hypot(u[2 * i + 1]))
                    .sum::<f64>()
            })
            .sum::<f64>()
            / (inputs.len().max(1) as f64 * self.mass);
        let w = (self.h / DAY_S).min(1.0);
        self.thrust_accel += w * (accel - self.thrust_accel);
    }

    fn fix(&mut self, y: &Vector3<f64>) -> FixOutcome {
        let nu = y - self.x.fixed_rows::<3>(idx::DR);
        let s = self.p.fixed_view::<3, 3>(idx::DR, idx::DR) + self.r_fix;
        let d2 = match s.try_inverse() {
            Some(s_inv) => (nu.transpose() * s_inv * nu)[0],
            None => f64::INFINITY,
        };
        if self.gate > 0.0 && (d2.is_nan() || d2 > self.gate) {
            if self.rejected_in_a_row < MAX_REJECTED_IN_A_ROW {
                self.rejected_in_a_row += 1;
                return FixOutcome::Rejected(d2);
            }
            // Lost: take this fix with the orbit block's covariance as at the start.
            for r in 0..NK {
                for c in 0..NK {
                    if r < ORBIT || c < ORBIT {
                        self.p[(r, c)] = self.p0[(r, c)];
                    }
                }
            }
        }
        self.rejected_in_a_row = 0;
        let (p, k) = self.joseph(&self.p);
        self.x += k * nu;
        self.p = p;
        FixOutcome::Accepted(d2)
    }

    fn control_step(&mut self, onboard: &Onboard, _exact: &StateVector) -> Estimate {
        self.x
            .rows_mut(ATT, NX - ATT)
            .copy_from(&onboard.x.rows(ATT, NX - ATT));
        for r in 0..NK {
            for c in 0..NK {
                if (ATT..NX).contains(&r) || (ATT..NX).contains(&c) {
                    self.p[(r, c)] = 0.0;
                }
            }
        }
        self.p
            .fixed_view_mut::<3, 3>(idx::DTHETA, idx::DTHETA)
            .copy_from(&onboard.attitude_covariance);
        self.p
            .fixed_view_mut::<3, 3>(idx::DOMEGA, idx::DOMEGA)
            .copy_from(&onboard.rate_covariance);
        Estimate {
            x: self.state(),
            covariance: Some(self.covariance()),
        }
    }

    fn steady_covariance(&self) -> Option<MatA> {
        self.steady
    }
}

/// `(A_δ, B_δ)` of the zero-order hold over `delta` from the exponential of the augmented
/// matrix (as [`LinearModel`] discretises over its Δt).
fn zoh(model: &LinearModel, delta: f64) -> (MatA, MatB) {
    let n = NX + NU;
    let mut m = DMatrix::<f64>::zeros(n, n);
    m.view_mut((0, 0), (NX, NX)).copy_from(&(model.a_c * delta));
    m.view_mut((0, NX), (NX, NU))
        .copy_from(&(model.b_c * delta));
    let e = m.exp();
    (
        e.fixed_view::<NX, NX>(0, 0).into(),
        e.fixed_view::<NX, NU>(0, NX).into(),
    )
}

impl Registered for Kalman {
    const NAME: &'static str = "kalman";
    const HELP: &'static str =
        "a Kalman filter on the linear model, fed by the fixes and the commanded input";

    fn build(ctx: &BuildContext<'_>) -> Result<Self, EstimatorError> {
        Self::build_with(ctx, false)
    }
}

impl Kalman {
    fn build_with(ctx: &BuildContext<'_>, second_order: bool) -> Result<Self, EstimatorError> {
        let model = ctx.step;
        let m = ctx.substeps.max(1);
        let (a_delta, b_delta) = zoh(model, model.dt / m as f64);
        let mut responses = vec![MatB::zeros(); m];
        responses[m - 1] = b_delta;
        for j in (0..m - 1).rev() {
            responses[j] = a_delta * responses[j + 1];
        }
        let sigma = ctx.nav.position_sigma_m;
        let r_fix = Matrix3::from_diagonal(&Vector3::from(sigma.map(|s| s * s)));
        let process = ctx.process;
        let tau = process.correlation_time_s;
        let decay = if tau > 0.0 {
            (-model.dt / tau).exp()
        } else {
            0.0
        };
        // The injection orbit known to the fixes' accuracy: σ on δr_h, σ/1000 s on δṙ_h;
        // the calibration at its priors; the empirical acceleration at its steady σ.
        let mut p0 = MatK::zeros();
        for j in 0..3 {
            let s = sigma[j].max(1e-3);
            p0[(idx::DR + j, idx::DR + j)] = s * s;
            p0[(idx::DV + j, idx::DV + j)] = (s / 1000.0).powi(2);
            if tau > 0.0 {
                p0[(EMP + j, EMP + j)] = process.empirical_sigma(0.0, second_order).powi(2);
            }
        }
        for i in 0..NU / 2 {
            p0[(CAL + 2 * i, CAL + 2 * i)] = process.thrust_bias_sigma.powi(2);
            p0[(CAL + 2 * i + 1, CAL + 2 * i + 1)] = process.thrust_angle_bias_sigma_rad.powi(2);
        }
        let mut kf = Self {
            phi: model.a_d,
            responses,
            bw: model.bw_d,
            decay,
            q_floor: process.acceleration_part(model),
            process,
            mass: model.mass,
            h: model.dt,
            thrust_accel: 0.0,
            r_fix,
            gate: ctx.nav.outlier_gate,
            rejected_in_a_row: 0,
            second_order,
            k2: 3.0 * model.n * model.n / model.r_bar,
            p0,
            x: VecK::zeros(),
            p: p0,
            steady: None,
        };
        if tau <= 0.0 {
            kf.process.accel_sigma_m_s2 = 0.0;
            kf.process.linearisation_sigma_m_s2 = 0.0;
            kf.process.out_of_plane_sigma_rad = 0.0;
        }
        let steady =
            kf.covariance_recursion(STEADY_PERIODS, ctx.steps_per_period, ctx.steps_per_fix);
        if !steady.iter().all(|v| v.is_finite()) {
            return Err(EstimatorError::Build {
                estimator: Self::NAME,
                why: "the covariance recursion did not stay finite".into(),
            });
        }
        kf.steady = Some(steady);
        Ok(kf)
    }
}

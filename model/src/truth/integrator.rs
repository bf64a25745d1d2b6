//! The fixed-step RK4 integrator: single-rate, or multi-rate (the orbit with long steps, the
//! attitude, wheels and observer with short sub-steps inside each), always stopping exactly at
//! every thruster switch time.

use super::config::AttitudeMethod;
use super::exponential::{LoopExponential, StepMatrices};
use super::field::{AttitudeContext, Drive, ThrustInput, TimeContext};
use super::knowledge::{AttitudeKnowledge, Belief};
use super::state::{as_array_mut, att, att_quat, idx, StateVec, TruthState, ATT_DIM};
use super::{Firing, TruthModel};
use crate::attitude::dcm_rows_from_quat;
use crate::spacecraft::N_THRUSTERS;
use nalgebra::Vector3;

impl TruthModel {
    /// One classical RK4 step of length `h` from `t`, with the quaternion renormalised.
    #[inline]
    pub fn rk4_step(&self, t: f64, x: &mut StateVec, h: f64, u: &ThrustInput) {
        let tc0 = self.time_context(t);
        let tch = self.time_context(t + 0.5 * h);
        let tc1 = self.time_context(t + h);
        let u = self.drive(u);
        rk4(
            [&tc0, &tch, &tc1],
            as_array_mut(x),
            h,
            idx::Q,
            #[inline(always)]
            |tc, y| self.field(tc, y, &u),
        );
    }

    /// One RK4 step of the attitude part over `h` with the attitude contexts at its start,
    /// midpoint and end; the quaternion is renormalised.
    #[inline(always)]
    fn attitude_rk4(&self, ac: [&AttitudeContext; 3], y: &mut [f64; ATT_DIM], h: f64, u: &Drive) {
        rk4(
            ac,
            y,
            h,
            att::Q,
            #[inline(always)]
            |ac, z| self.attitude_field(ac, z, u),
        );
    }

    /// Integrates from `t0` to `t1` with the given firings (absolute times; intervals outside
    /// `[t0, t1]` are ignored). Steps never straddle a switch time. `observe(t, x)` is called
    /// after every (attitude) step, not at `t0`; within a multi-rate orbit step the position
    /// and velocity it sees are the cubic Hermite interpolant of the step's end points.
    pub fn propagate(
        &self,
        x: &mut TruthState,
        t0: f64,
        t1: f64,
        firings: &[Firing],
        observe: impl FnMut(f64, &TruthState),
    ) {
        self.propagate_with_known(x, t0, t1, firings, firings, observe);
    }

    /// [`TruthModel::propagate`] when the firings the thrusters deliver (`firings`) differ
    /// from the commanded ones (`known`, e.g. under thrust magnitude or gimbal angle errors):
    /// the force and torque come from `firings` (through the misalignment, if any), the inner
    /// loop's thrust-torque feed-forward from `known` on the nominal geometry. With `known`
    /// the same slice as `firings` and no misalignment this is [`TruthModel::propagate`].
    pub fn propagate_with_known(
        &self,
        x: &mut TruthState,
        t0: f64,
        t1: f64,
        firings: &[Firing],
        known: &[Firing],
        observe: impl FnMut(f64, &TruthState),
    ) {
        self.propagate_with_knowledge(
            x,
            (t0, t1),
            firings,
            known,
            &AttitudeKnowledge::default(),
            observe,
        );
    }

    /// [`TruthModel::propagate_with_known`] with the inner loop's controller and disturbance
    /// observer evaluated on a believed attitude and rate, in error from the truth by
    /// `knowledge` (constant over `[t0, t1]`; see [`AttitudeKnowledge`]). The physics stays on
    /// the truth: the kinematics from the true rate, the rigid-body dynamics, the disturbance
    /// torques and the thrust direction. Exact knowledge (both errors zero) is
    /// [`TruthModel::propagate_with_known`] bit for bit, with nothing extra computed. The span
    /// `[t0, t1]` is given as one pair.
    pub fn propagate_with_knowledge(
        &self,
        x: &mut TruthState,
        (t0, t1): (f64, f64),
        firings: &[Firing],
        known: &[Firing],
        knowledge: &AttitudeKnowledge,
        mut observe: impl FnMut(f64, &TruthState),
    ) {
        debug_assert!(t1 >= t0);
        let belief = Belief::new(knowledge);
        let separate = !std::ptr::eq(firings, known) || self.thruster_misalignment.is_some();
        let mut breaks: Vec<f64> = Vec::with_capacity(2 * firings.len() + 2);
        breaks.push(t0);
        let extra: &[Firing] = if separate { known } else { &[] };
        for f in firings.iter().chain(extra) {
            debug_assert!(f.thruster < N_THRUSTERS);
            for tb in [f.t_on, f.t_off] {
                if tb > t0 && tb < t1 {
                    breaks.push(tb);
                }
            }
        }
        breaks.push(t1);
        breaks.sort_by(f64::total_cmp);
        breaks.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let mut buffer = Vec::new();
        for seg in breaks.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            if b - a <= 0.0 {
                continue;
            }
            let mid = 0.5 * (a + b);
            let mut u = self.drive(&self.thrust_at(firings, mid));
            if separate {
                u = u.with_known_torque(&self.known_thrust_torque(known, mid));
            }
            u = u.with_belief(belief);
            self.segment(x, a, b, &u, &mut buffer, &mut observe);
        }
    }

    /// The orbit steps of the multi-rate scheme over a segment of length `len`: their number
    /// and length (at most `orbit_step`, and at least two attitude steps of `step` each).
    #[inline(always)]
    fn orbit_steps(&self, len: f64) -> (usize, f64) {
        let orbit_step = self.orbit_step.max(2.0 * self.step);
        let n_orbit = (len / orbit_step - 1e-9).ceil().max(1.0) as usize;
        (n_orbit, len / n_orbit as f64)
    }

    /// Stages 2–4 of one orbit RK4 step of length `hb` and its end point `(r1, v1)`, from the
    /// start `(r0, v0)` and stage 1's acceleration `a0`, with the time contexts and attitudes
    /// (`C_pg` rows) at the step's midpoint and end.
    #[inline(always)]
    fn orbit_rk4_end(
        &self,
        [tch, tc1]: [&TimeContext; 2],
        (r0, v0, a0): (&Vector3<f64>, &Vector3<f64>, &Vector3<f64>),
        hb: f64,
        [c_mid, c_end]: [&[[f64; 3]; 3]; 2],
        u: &Drive,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (r0, v0, a0) = (*r0, *v0, *a0);
        let hh = 0.5 * hb;
        let (r2, v2) = (r0 + v0 * hh, v0 + a0 * hh);
        let (a2, _) = self.orbit_accel(&tch.terms, &r2, c_mid, u);
        let (r3, v3) = (r0 + v2 * hh, v0 + a2 * hh);
        let (a3, _) = self.orbit_accel(&tch.terms, &r3, c_mid, u);
        let (r4, v4) = (r0 + v3 * hb, v0 + a3 * hb);
        let (a4, _) = self.orbit_accel(&tc1.terms, &r4, c_end, u);
        let h6 = hb / 6.0;
        let r1 = r0 + (v0 + (v2 + v3) * 2.0 + v4) * h6;
        let v1 = v0 + (a0 + (a2 + a3) * 2.0 + a4) * h6;
        (r1, v1)
    }

    /// The orbit alone from `t0` to `t1` with the thrusters off: `r` and `v` of `x` are
    /// propagated, its attitude part is left as it is. With no thrust the orbit's acceleration
    /// does not depend on the attitude (eq. 1a), so in the multi-rate scheme this takes the
    /// orbit steps of [`TruthModel::propagate`] with no firings, with the same arithmetic, and
    /// gives its `r` and `v` bit for bit, without the attitude sub-steps that are most of its
    /// cost (e.g. for the thrusters-off reference of the out-of-plane efficiency). With
    /// `single_rate` it is [`TruthModel::propagate`].
    pub fn propagate_orbit_free(&self, x: &mut TruthState, t0: f64, t1: f64) {
        debug_assert!(t1 >= t0);
        if self.single_rate {
            let y = x.0;
            self.propagate(x, t0, t1, &[], |_, _| {});
            x.0.as_mut_slice()[idx::Q..].copy_from_slice(&y.as_slice()[idx::Q..]);
            return;
        }
        if t1 - t0 <= 0.0 {
            return;
        }
        let off = self.drive(&ThrustInput::default());
        // Unused with the thrusters off (the thrust is the only term that reads it).
        let no_attitude = [[0.0; 3]; 3];
        // The orbit steps of `multirate_segment` over one segment [t0, t1].
        let (n_orbit, big) = self.orbit_steps(t1 - t0);
        let mut tc0 = self.time_context(t0);
        for k in 0..n_orbit {
            let ts = tc0.t;
            let te = if k + 1 == n_orbit {
                t1
            } else {
                t0 + (k + 1) as f64 * big
            };
            let hb = te - ts;
            let xs = as_array_mut(&mut x.0);
            let r0 = Vector3::new(xs[idx::R], xs[idx::R + 1], xs[idx::R + 2]);
            let v0 = Vector3::new(xs[idx::V], xs[idx::V + 1], xs[idx::V + 2]);
            let (a0, _) = self.orbit_accel(&tc0.terms, &r0, &no_attitude, &off);
            let tch = self.time_context(ts + 0.5 * hb);
            let tc1 = self.time_context(te);
            let (r1, v1) = self.orbit_rk4_end(
                [&tch, &tc1],
                (&r0, &v0, &a0),
                hb,
                [&no_attitude, &no_attitude],
                &off,
            );
            xs[idx::R..idx::V].copy_from_slice(r1.as_slice());
            xs[idx::V..idx::Q].copy_from_slice(v1.as_slice());
            tc0 = tc1;
        }
    }

    /// One segment between switch times, compiled for AVX where the CPU has it. AVX only
    /// changes the instruction encoding (three-operand forms, wider registers), never the
    /// arithmetic: no fused multiply-add, no reassociation, so results are bit-identical.
    fn segment(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<Sample>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX (detected at run time just above).
            return unsafe { self.segment_avx(x, a, b, u, buffer, observe) };
        }
        self.segment_body(x, a, b, u, buffer, observe)
    }

    /// [`TruthModel::segment_body`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU must support AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn segment_avx(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<Sample>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        self.segment_body(x, a, b, u, buffer, observe)
    }

    #[inline(always)]
    fn segment_body(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<Sample>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        if self.single_rate {
            self.single_rate_segment(x, a, b, u, observe);
        } else {
            self.multirate_segment(x, a, b, u, buffer, observe);
        }
    }

    /// Single-rate RK4 over `[a, b]` (no switch inside).
    #[inline(always)]
    fn single_rate_segment(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        let n = ((b - a) / self.step - 1e-9).ceil().max(1.0) as usize;
        let h = (b - a) / n as f64;
        // The midpoint's nominal angle by one exact rotation from the step's start; the end
        // point's from the sine and cosine of its own angle (no accumulation).
        let half = (0.5 * h * self.nominal.rate).sin_cos();
        let mut th = self.nominal.angle(a).sin_cos();
        let mut tc = self.time_context_with(a, th);
        for k in 0..n {
            let t_end = if k + 1 == n {
                b
            } else {
                a + (k + 1) as f64 * h
            };
            let hk = t_end - tc.t;
            let th_mid = if k + 1 == n {
                self.nominal.angle(tc.t + 0.5 * hk).sin_cos()
            } else {
                rotate(th, half)
            };
            let tch = self.time_context_with(tc.t + 0.5 * hk, th_mid);
            th = self.nominal.angle(t_end).sin_cos();
            let tc1 = self.time_context_with(t_end, th);
            // Steps of equal length; the end context carries over to the next step.
            rk4(
                [&tc, &tch, &tc1],
                as_array_mut(&mut x.0),
                hk,
                idx::Q,
                #[inline(always)]
                |tc, y| self.field(tc, y, u),
            );
            tc = tc1;
            observe(t_end, x);
        }
    }

    /// RK4 on the attitude part over `[t0 + ta, t0 + tb]` in steps of at most
    /// [`EXPONENTIAL_FALLBACK_STEP_S`], the position from `predict` (of the time since `t0`):
    /// the exponential integrator's fallback.
    fn attitude_rk4_span(
        &self,
        t0: f64,
        (ta, tb): (f64, f64),
        predict: &impl Fn(f64) -> Vector3<f64>,
        y: &mut [f64; ATT_DIM],
        u: &Drive,
    ) {
        let n = ((tb - ta) / EXPONENTIAL_FALLBACK_STEP_S - 1e-9)
            .ceil()
            .max(1.0) as usize;
        let h = (tb - ta) / n as f64;
        let ctx = |tau: f64| {
            let (s, c) = self.nominal.angle(t0 + tau).sin_cos();
            // C3(θ + π): both sine and cosine change sign.
            self.attitude_context_at(t0 + tau, (-s, -c), &predict(tau))
        };
        let mut ac0 = ctx(ta);
        for k in 0..n {
            let t = ta + k as f64 * h;
            let te = if k + 1 == n { tb } else { t + h };
            let acm = ctx(0.5 * (t + te));
            let ace = ctx(te);
            self.attitude_rk4([&ac0, &acm, &ace], y, te - t, u);
            ac0 = ace;
        }
    }

    /// Multi-rate RK4 over `[a, b]` (no switch inside): orbit steps of at most `orbit_step`,
    /// each split into an even number of attitude sub-steps of at most `step`, taken by RK4 or
    /// by the exponential integrator ([`TruthModel::attitude_method`]).
    #[inline(always)]
    fn multirate_segment(
        &self,
        x: &mut TruthState,
        a: f64,
        b: f64,
        u: &Drive,
        buffer: &mut Vec<Sample>,
        observe: &mut impl FnMut(f64, &TruthState),
    ) {
        let (n_orbit, big) = self.orbit_steps(b - a);
        let mut m = (big / self.step - 1e-9).ceil().max(1.0) as usize;
        m += m % 2;
        let h = big / m as f64;
        // Nominal-angle rotations by j h / 2 (j = 0..=2m) from the start of an orbit step.
        let rot: Vec<(f64, f64)> = (0..=2 * m)
            .map(|j| (0.5 * j as f64 * h * self.nominal.rate).sin_cos())
            .collect();
        // The exponential integrator's matrices, once for the segment's step length.
        let stepper = match (self.attitude_method, self.loop_modes()) {
            (AttitudeMethod::Rk4, _) => AttitudeStepper::Rk4,
            (AttitudeMethod::Exponential, Some(modes)) => {
                AttitudeStepper::Exponential(modes, Box::new(modes.step(h)))
            }
            (AttitudeMethod::Exponential, None) => AttitudeStepper::Fallback,
        };
        let mut tc0 = self.time_context(a);
        for k in 0..n_orbit {
            let t0 = tc0.t;
            let t1 = if k + 1 == n_orbit {
                b
            } else {
                a + (k + 1) as f64 * big
            };
            let hb = t1 - t0;
            let hs = hb / m as f64;
            let xs = as_array_mut(&mut x.0);
            let r0 = Vector3::new(xs[idx::R], xs[idx::R + 1], xs[idx::R + 2]);
            let v0 = Vector3::new(xs[idx::V], xs[idx::V + 1], xs[idx::V + 2]);
            let mut y: [f64; ATT_DIM] = xs[idx::Q..].try_into().expect("attitude part");

            // Orbit stage 1 (also the predictor's acceleration).
            let c0 = dcm_rows_from_quat(&att_quat(&y));
            let (a0, f0) = self.orbit_accel(&tc0.terms, &r0, &c0, u);
            let predict = |tau: f64| r0 + v0 * tau + a0 * (0.5 * tau * tau);

            // Attitude sub-steps; the quaternion at the orbit step's midpoint and end.
            let mut ac0 = self.attitude_context(tc0.dg_sin_cos, tc0.terms.of_date, &r0, &f0);
            let mut q_mid = [0.0; 4];
            buffer.clear();
            for j in 0..m {
                let tm = (j as f64 + 0.5) * hs;
                let te = if j + 1 == m { hb } else { (j + 1) as f64 * hs };
                let dg_e = rotate(tc0.dg_sin_cos, rot[2 * j + 2]);
                let ace = self.attitude_context_at(t0 + te, dg_e, &predict(te));
                let done = match &stepper {
                    AttitudeStepper::Rk4 => {
                        let dg_m = rotate(tc0.dg_sin_cos, rot[2 * j + 1]);
                        let acm = self.attitude_context_at(t0 + tm, dg_m, &predict(tm));
                        self.attitude_rk4([&ac0, &acm, &ace], &mut y, hs, u);
                        true
                    }
                    AttitudeStepper::Exponential(modes, mats) => {
                        let ts = j as f64 * hs;
                        self.attitude_exponential(
                            modes,
                            mats,
                            [&ac0, &ace],
                            &mut y,
                            u,
                            |tau, yt| {
                                buffer.push(Sample {
                                    t: t0 + ts + tau,
                                    s: (ts + tau) / hb,
                                    y: yt,
                                })
                            },
                        )
                    }
                    AttitudeStepper::Fallback => false,
                };
                if !done {
                    let ts = j as f64 * hs;
                    self.attitude_rk4_span(t0, (ts, te), &predict, &mut y, u);
                }
                buffer.push(Sample {
                    t: t0 + (j + 1) as f64 * hs,
                    s: (j + 1) as f64 / m as f64,
                    y,
                });
                if 2 * (j + 1) == m {
                    q_mid = att_quat(&y);
                }
                ac0 = ace;
            }

            // Orbit stages 2–4 with the attitude at their times.
            let tch = self.time_context(t0 + 0.5 * hb);
            let tc1 = self.time_context(t1);
            let c_mid = dcm_rows_from_quat(&q_mid);
            let c_end = dcm_rows_from_quat(&att_quat(&y));
            let (r1, v1) =
                self.orbit_rk4_end([&tch, &tc1], (&r0, &v0, &a0), hb, [&c_mid, &c_end], u);

            // Observe every sample: position and velocity from the cubic Hermite interpolant
            // of the orbit step's end points, exact at its end.
            let last = buffer.len() - 1;
            for (j, smp) in buffer.iter().enumerate() {
                let (t, r, v) = if j == last {
                    (t1, r1, v1)
                } else {
                    let (r, v) = hermite(&r0, &v0, &r1, &v1, hb, smp.s);
                    (smp.t, r, v)
                };
                let xs = as_array_mut(&mut x.0);
                xs[idx::R..idx::V].copy_from_slice(r.as_slice());
                xs[idx::V..idx::Q].copy_from_slice(v.as_slice());
                xs[idx::Q..].copy_from_slice(&smp.y);
                observe(t, x);
            }
            tc0 = tc1;
        }
    }
}

/// The RK4 step (s) that the exponential integrator falls back on for a step it cannot take
/// (a saturated wheel, an attitude beyond 120° from the desired one, or a loop whose linear
/// part has repeated eigenvalues): the default RK4 step.
pub const EXPONENTIAL_FALLBACK_STEP_S: f64 = 5.0;

/// An attitude state of the multi-rate scheme to observe: its time, its fraction of the
/// orbit step and the attitude part.
#[derive(Debug, Clone, Copy)]
pub(super) struct Sample {
    /// Time (s).
    t: f64,
    /// Fraction of the orbit step.
    s: f64,
    /// The attitude part.
    y: [f64; ATT_DIM],
}

/// How a segment's attitude sub-steps are taken.
enum AttitudeStepper<'a> {
    /// RK4 at the sub-step.
    Rk4,
    /// The exponential integrator with the segment's step matrices.
    Exponential(&'a LoopExponential, Box<StepMatrices>),
    /// RK4 at [`EXPONENTIAL_FALLBACK_STEP_S`] within each sub-step.
    Fallback,
}

/// One classical RK4 step of length `h` of `ẋ = f(c, x)` from `x`, with the contexts `c` of
/// the step's start, midpoint and end; the quaternion `x[q..q + 4]` is renormalised after it.
/// The truth's single-rate step and the attitude sub-steps of the multi-rate scheme are both
/// this one. Callers pass `f` as an `#[inline(always)]` closure: inlined, it is compiled with
/// the segment that steps it (for AVX in [`TruthModel::segment`]'s AVX build), as the vector
/// field itself is.
#[inline(always)]
fn rk4<C, const N: usize>(
    [c0, ch, c1]: [&C; 3],
    x: &mut [f64; N],
    h: f64,
    q: usize,
    f: impl Fn(&C, &[f64; N]) -> [f64; N],
) {
    let hh = 0.5 * h;
    let mut y = [0.0; N];
    let mut acc = [0.0; N];
    let k1 = f(c0, x);
    for i in 0..N {
        y[i] = x[i] + hh * k1[i];
    }
    let k2 = f(ch, &y);
    for i in 0..N {
        y[i] = x[i] + hh * k2[i];
        acc[i] = k1[i] + 2.0 * k2[i];
    }
    let k3 = f(ch, &y);
    for i in 0..N {
        y[i] = x[i] + h * k3[i];
        acc[i] += 2.0 * k3[i];
    }
    let k4 = f(c1, &y);
    let h6 = h / 6.0;
    for i in 0..N {
        x[i] += h6 * (acc[i] + k4[i]);
    }
    let n = (x[q] * x[q] + x[q + 1] * x[q + 1] + x[q + 2] * x[q + 2] + x[q + 3] * x[q + 3]).sqrt();
    let inv = 1.0 / n;
    for v in &mut x[q..q + 4] {
        *v *= inv;
    }
}

/// `(sin(α + β), cos(α + β))` from `(sin α, cos α)` and `(sin β, cos β)`.
#[inline(always)]
fn rotate(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 * b.1 + a.1 * b.0, a.1 * b.1 - a.0 * b.0)
}

/// Cubic Hermite interpolation over a step of length `h` with end points `(r0, v0)` and
/// `(r1, v1)`: position and velocity at the fraction `s` of the step.
#[inline]
pub fn hermite(
    r0: &Vector3<f64>,
    v0: &Vector3<f64>,
    r1: &Vector3<f64>,
    v1: &Vector3<f64>,
    h: f64,
    s: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let (s2, s3) = (s * s, s * s * s);
    let r = r0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + v0 * (h * (s3 - 2.0 * s2 + s))
        + r1 * (3.0 * s2 - 2.0 * s3)
        + v1 * (h * (s3 - s2));
    let v = (r1 - r0) * ((6.0 * s - 6.0 * s2) / h)
        + v0 * (3.0 * s2 - 4.0 * s + 1.0)
        + v1 * (3.0 * s2 - 2.0 * s);
    (r, v)
}

#[cfg(test)]
mod tests {
    use super::super::testing::model;
    use super::*;
    use crate::attitude::AttitudeLoopConfig;
    use crate::forces::PerturbationConfig;
    use crate::truth::InitialStateConfig;

    #[test]
    fn the_free_orbit_alone_is_the_free_truths_orbit_bit_for_bit() {
        for single_rate in [false, true] {
            let mut m = model(PerturbationConfig::default(), AttitudeLoopConfig::default());
            m.single_rate = single_rate;
            if single_rate {
                m.step = 5.0;
            }
            let init = InitialStateConfig {
                attitude_error_deg: [0.1, -0.1, 0.2],
                ..Default::default()
            };
            let (mut full, mut orbit) = (m.initial_state(&init), m.initial_state(&init));
            // Two spans, as the thrusters-off reference takes them, the first not a whole
            // number of orbit steps.
            for (a, b) in [(0.0, 7_000.3), (7_000.3, 2.0 * 86_400.0)] {
                m.propagate(&mut full, a, b, &[], |_, _| {});
                m.propagate_orbit_free(&mut orbit, a, b);
                assert_eq!(full.r(), orbit.r(), "single_rate = {single_rate}");
                assert_eq!(full.v(), orbit.v(), "single_rate = {single_rate}");
            }
            // The attitude part is the initial one, untouched.
            let x0 = m.initial_state(&init);
            assert_eq!(orbit.0.as_slice()[idx::Q..], x0.0.as_slice()[idx::Q..]);
            assert_ne!(full.0.as_slice()[idx::Q..], x0.0.as_slice()[idx::Q..]);
        }
    }

    #[test]
    fn avx_and_generic_segments_are_bit_identical() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            for single_rate in [false, true] {
                let mut m = model(PerturbationConfig::default(), AttitudeLoopConfig::default());
                m.single_rate = single_rate;
                if single_rate {
                    m.step = 5.0;
                }
                let init = InitialStateConfig {
                    j2_equilibrium: false,
                    attitude_error_deg: [0.1, -0.1, 0.2],
                    ..Default::default()
                };
                let exact = m.drive(&ThrustInput {
                    force_p: Vector3::new(0.01, -0.1, 0.05),
                    torque_p: Vector3::new(1e-3, 2e-4, -5e-4),
                });
                let inexact = exact.with_belief(Belief::new(&AttitudeKnowledge {
                    angle_error: Vector3::new(1e-4, -2e-4, 3e-4),
                    rate_error: Vector3::new(-1e-6, 2e-6, 5e-7),
                }));
                for u in [exact, inexact] {
                    let (mut x, mut y) = (m.initial_state(&init), m.initial_state(&init));
                    let (mut bx, mut by) = (Vec::new(), Vec::new());
                    let (mut ox, mut oy) = (Vec::new(), Vec::new());
                    m.segment_body(
                        &mut x,
                        0.0,
                        7_000.3,
                        &u,
                        &mut bx,
                        &mut |_, s: &TruthState| ox.push(s.0),
                    );
                    // SAFETY: AVX was detected above.
                    unsafe {
                        m.segment_avx(
                            &mut y,
                            0.0,
                            7_000.3,
                            &u,
                            &mut by,
                            &mut |_, s: &TruthState| oy.push(s.0),
                        )
                    };
                    assert_eq!(ox, oy);
                    assert_eq!(x.0, y.0);
                }
            }
        }
    }

    /// Three firings over the first hour, one of them delivered with less thrust than
    /// commanded.
    fn hour_of_firings() -> (Vec<Firing>, Vec<Firing>) {
        let f = |thruster, t_on, t_off, gamma| Firing {
            thruster,
            t_on,
            t_off,
            gamma,
            thrust: 0.1,
        };
        let known = vec![
            f(0, 100.0, 700.3, 0.1),
            f(2, 500.0, 1900.0, -0.05),
            f(3, 2500.7, 3100.0, 0.0),
        ];
        let mut delivered = known.clone();
        delivered[1].thrust = 0.09;
        (delivered, known)
    }

    #[test]
    fn exact_knowledge_is_the_propagation_with_known_firings_bit_for_bit() {
        let (delivered, known) = hour_of_firings();
        let exact = [
            AttitudeKnowledge::default(),
            AttitudeKnowledge {
                angle_error: Vector3::new(-0.0, 0.0, -0.0),
                rate_error: Vector3::new(0.0, -0.0, 0.0),
            },
        ];
        for single_rate in [false, true] {
            let mut m = model(PerturbationConfig::default(), AttitudeLoopConfig::default());
            m.single_rate = single_rate;
            if single_rate {
                m.step = 5.0;
            }
            let init = InitialStateConfig {
                attitude_error_deg: [0.1, -0.1, 0.2],
                rate_error_rad_s: [1e-4, -2e-4, 5e-5],
                ..Default::default()
            };
            let mut reference = m.initial_state(&init);
            let mut trace = Vec::new();
            m.propagate_with_known(&mut reference, 0.0, 3600.0, &delivered, &known, |_, s| {
                trace.push(s.0)
            });
            for k in &exact {
                let mut x = m.initial_state(&init);
                let mut other = Vec::new();
                m.propagate_with_knowledge(&mut x, (0.0, 3600.0), &delivered, &known, k, |_, s| {
                    other.push(s.0)
                });
                assert_eq!(x.0, reference.0, "single_rate = {single_rate}");
                assert_eq!(other, trace, "single_rate = {single_rate}");
            }
            // An inexact knowledge does change the run.
            let mut x = m.initial_state(&init);
            let k = AttitudeKnowledge {
                angle_error: Vector3::new(0.0, 0.0, 1e-6),
                ..Default::default()
            };
            m.propagate_with_knowledge(&mut x, (0.0, 3600.0), &delivered, &known, &k, |_, _| {});
            assert_ne!(x.0, reference.0);
        }
    }

    /// The true attitude error `δθ` (3-2-1 small angles of `C_pd`) at the end of each of `hours`
    /// hours from the nominal state, with the inner loop on `knowledge`, minus the same with
    /// exact knowledge.
    fn attitude_offsets(
        m: &TruthModel,
        knowledge: &AttitudeKnowledge,
        hours: usize,
    ) -> Vec<Vector3<f64>> {
        let x0 = m.initial_state(&InitialStateConfig::default());
        let (mut exact, mut believed) = (x0, x0);
        (0..hours)
            .map(|h| {
                let (t0, t1) = (h as f64 * 3600.0, (h + 1) as f64 * 3600.0);
                m.propagate(&mut exact, t0, t1, &[], |_, _| {});
                m.propagate_with_knowledge(&mut believed, (t0, t1), &[], &[], knowledge, |_, _| {});
                m.observables(t1, &believed).att_err - m.observables(t1, &exact).att_err
            })
            .collect()
    }

    #[test]
    fn a_constant_angle_error_about_p3_settles_the_true_attitude_at_minus_it() {
        // The loop drives the believed attitude to nadir: the true one settles at −e. About p3,
        // the axis of the desired rate, nothing else enters (about p1 and p2 the believed
        // C_p̂d also resolves ω_d into a spurious rate e × ω_d, which adds an offset of
        // 0.5 % of e; see the rate-error test).
        let e = 1e-4;
        let k = AttitudeKnowledge {
            angle_error: Vector3::new(0.0, 0.0, e),
            ..Default::default()
        };
        for m in both_methods() {
            for (h, d) in attitude_offsets(&m, &k, 12).iter().enumerate().skip(1) {
                assert!((d.z + e).abs() < 1e-4 * e, "hour {h}: {d}");
                assert!(d.x.abs().max(d.y.abs()) < 1e-4 * e, "hour {h}: {d}");
            }
        }
    }

    #[test]
    fn a_constant_rate_error_settles_the_attitude_at_a_bounded_offset() {
        // Steady state with the true body at rest relative to the desired frame: the
        // controller sees ω̂_pd = r and Ŝ̇ = r, the observer's τ̂ = c u_d with c its DC gain, and
        // the torque balance about each axis, −τ̂ − Kν u_d − Kp S − J K1 r = 0 with
        // u_d = r + K1 S, gives S = −(c + Kν + J K1) r / ((c + Kν) K1 + Kp): the true attitude
        // settles opposite the rate error, by 42 s (p3) to 75 s (p1, p2) times it with the
        // paper's gains.
        for m in both_methods() {
            let l = &m.inner;
            let a = l.a_d.fixed_view::<2, 2>(0, 0).into_owned();
            let b = l.b_d.fixed_view::<2, 1>(0, 0).into_owned();
            let c = -(a.try_inverse().unwrap() * b)[0];
            for axis in [2, 0] {
                let r = 1e-6;
                let mut k = AttitudeKnowledge::default();
                k.rate_error[axis] = r;
                let j = m.inertia[(axis, axis)];
                let expected = -(c + l.k_nu + j * l.k1) * r / ((c + l.k_nu) * l.k1 + l.kp);
                assert!(expected < -40.0 * r && expected > -80.0 * r, "{expected}");
                for (h, d) in attitude_offsets(&m, &k, 12).iter().enumerate().skip(1) {
                    assert!(
                        (d[axis] - expected).abs() < 1e-3 * expected.abs(),
                        "hour {h}: {d}"
                    );
                    // Off-axis: the gyroscopic residual and the slightly rotated disturbance
                    // torques, small and slow.
                    let off = (0..3)
                        .filter(|&i| i != axis)
                        .map(|i| d[i].abs())
                        .fold(0.0, f64::max);
                    assert!(off < 0.02 * expected.abs(), "hour {h}: {d}");
                }
            }
        }
    }

    /// The default model with RK4 at 5 s and with the exponential integrator at 30 s.
    fn both_methods() -> [TruthModel; 2] {
        let mut rk4 = model(PerturbationConfig::default(), AttitudeLoopConfig::default());
        rk4.attitude_method = AttitudeMethod::Rk4;
        rk4.step = 5.0;
        let mut exp = model(PerturbationConfig::default(), AttitudeLoopConfig::default());
        exp.attitude_method = AttitudeMethod::Exponential;
        exp.step = 30.0;
        [rk4, exp]
    }
}

//! The closed-loop vector field (eq. 1a–1d with the inner loop of §III-A): its time-only part
//! ([`TimeContext`]), the thrust input as it enters ([`ThrustInput`]), and the orbit and
//! attitude rates on plain arrays that the integrator steps.

use super::knowledge::Belief;
use super::state::{as_array, att, att_quat, idx, StateVec, ATT_DIM, TRUTH_DIM};
use super::TruthModel;
use crate::attitude::{dcm_rows_from_quat, ClosedLoopInput, DiagonalBody};
use crate::constants::MU_EARTH;
use crate::forces::{BodyOffset, PerturbationTimeTerms};
use nalgebra::{Matrix3, Vector3};

/// Body-frame thrust force and torque, constant over an integration segment.
#[derive(Debug, Clone, Copy, Default)]
pub struct ThrustInput {
    /// Net thrust force in `F_p` (N).
    pub force_p: Vector3<f64>,
    /// Net thrust torque about the centre of mass in `F_p` (N m).
    pub torque_p: Vector3<f64>,
}

/// Everything in the vector field that depends on time only: evaluated once per distinct stage
/// time (RK4 shares the midpoint between two stages and the end point with the next step).
#[derive(Debug, Clone, Copy)]
pub struct TimeContext {
    /// Time (s since the epoch).
    pub t: f64,
    /// Sun, Moon, their indirect terms and the Greenwich angle.
    pub terms: PerturbationTimeTerms,
    /// `(sin φ, cos φ)` of the desired attitude `C_dg(t) = C3(φ)`, `φ = θ(t) + π`.
    pub dg_sin_cos: (f64, f64),
}

impl TimeContext {
    /// Geocentric Sun (m, inertial).
    pub fn sun(&self) -> Vector3<f64> {
        self.terms.sun
    }
    /// Geocentric Moon (m, inertial).
    pub fn moon(&self) -> Vector3<f64> {
        self.terms.moon
    }
    /// Desired attitude `C_dg(t)`.
    pub fn c_dg(&self) -> Matrix3<f64> {
        let (s, c) = self.dg_sin_cos;
        Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
    }
}

/// `C v` for a row-major 3×3 `C` (the array form of the vector field).
#[inline(always)]
fn rows_mul(c: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    [
        c[0][0] * v[0] + c[0][1] * v[1] + c[0][2] * v[2],
        c[1][0] * v[0] + c[1][1] * v[1] + c[1][2] * v[2],
        c[2][0] * v[0] + c[2][1] * v[1] + c[2][2] * v[2],
    ]
}

/// A thrust input prepared for the vector field: acceleration instead of force.
#[derive(Debug, Clone, Copy)]
pub(super) struct Drive {
    /// Thrust acceleration in `F_p` (m/s²).
    accel_p: [f64; 3],
    /// Thrust torque in `F_p` (N m).
    torque_p: [f64; 3],
    /// The thrust torque the inner loop's feed-forward knows (N m, `F_p`): `torque_p` unless
    /// the delivered firings differ from the commanded ones
    /// ([`TruthModel::propagate_with_known`]).
    ff_torque_p: [f64; 3],
    /// Whether any thrust acts (or any known thrust torque is fed forward).
    on: bool,
    /// The inner loop's inexact attitude knowledge, or `None` when it sees the truth
    /// ([`TruthModel::propagate_with_knowledge`]).
    belief: Option<Belief>,
}

impl Drive {
    /// The same drive with the feed-forward's known thrust torque `ff` instead of the
    /// delivered one.
    pub(super) fn with_known_torque(mut self, ff: &Vector3<f64>) -> Self {
        self.ff_torque_p = [ff.x, ff.y, ff.z];
        self.on |= (ff.x != 0.0) | (ff.y != 0.0) | (ff.z != 0.0);
        self
    }

    /// The same drive with the inner loop's attitude knowledge `belief` (`None`: exact).
    pub(super) fn with_belief(mut self, belief: Option<Belief>) -> Self {
        self.belief = belief;
        self
    }
}

/// What the attitude, wheel and observer rates need besides their own state: the desired
/// attitude and the position-dependent torque inputs, in `g`.
#[derive(Debug, Clone, Copy)]
pub(super) struct AttitudeContext {
    /// `(sin φ, cos φ)` of `C_dg = C3(φ)` (`C3(φ) E` with the Earth of date).
    dg_sin_cos: (f64, f64),
    /// `E(t)` of the Earth of date, or `None`.
    of_date: Option<Matrix3<f64>>,
    /// SRP force in `g` (N), for the SRP torque (zero when that is off).
    srp_force: [f64; 3],
    /// Unit position vector in `g` (gravity gradient only).
    r_hat: [f64; 3],
    /// `3 μ / r³` (1/s²; zero when the gravity gradient is off).
    gg: f64,
}

impl AttitudeContext {
    /// The same context with the desired attitude turned on by the angle of `(sin, cos)`
    /// about `d3`, the torque inputs kept.
    #[inline(always)]
    pub(super) fn turned(&self, (sb, cb): (f64, f64)) -> Self {
        let (sa, ca) = self.dg_sin_cos;
        Self {
            dg_sin_cos: (sa * cb + ca * sb, ca * cb - sa * sb),
            ..*self
        }
    }

    /// `C_dg = C3(φ) E` (`E` the Earth of date, or I) as row-major arrays.
    #[inline(always)]
    pub(super) fn c_dg_rows(&self) -> [[f64; 3]; 3] {
        let (s, c) = self.dg_sin_cos;
        let c3 = [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]];
        match &self.of_date {
            None => c3,
            Some(e) => std::array::from_fn(|i| {
                std::array::from_fn(|j| {
                    c3[i][0] * e[(0, j)] + c3[i][1] * e[(1, j)] + c3[i][2] * e[(2, j)]
                })
            }),
        }
    }
}

impl TruthModel {
    /// The time-only part of the vector field at `t`.
    #[inline]
    pub fn time_context(&self, t: f64) -> TimeContext {
        self.time_context_with(t, self.nominal.angle(t).sin_cos())
    }

    /// [`TruthModel::time_context`] with `(sin θ(t), cos θ(t))` of the nominal angle given.
    #[inline]
    pub(super) fn time_context_with(&self, t: f64, theta_sin_cos: (f64, f64)) -> TimeContext {
        let (sun, moon) = self.ephemeris.sun_moon(t);
        let greenwich = if self.perturbations.config.j22 {
            self.perturbations.greenwich_angle(t).sin_cos()
        } else {
            (0.0, 1.0)
        };
        // C3(θ + π): both sine and cosine change sign.
        let (s, c) = theta_sin_cos;
        TimeContext {
            t,
            terms: self.perturbations.time_terms(
                greenwich,
                self.perturbations.of_date_at(t),
                &sun,
                &moon,
            ),
            dg_sin_cos: (-s, -c),
        }
    }

    /// The closed-loop vector field ẋ = F(t, x) for a constant thrust input.
    #[inline]
    pub fn derivative(&self, t: f64, x: &StateVec, u: &ThrustInput) -> StateVec {
        self.derivative_at(&self.time_context(t), x, u)
    }

    /// [`TruthModel::derivative`] with the time-only quantities precomputed.
    #[inline]
    pub fn derivative_at(&self, tc: &TimeContext, x: &StateVec, u: &ThrustInput) -> StateVec {
        StateVec::from(self.field(tc, as_array(x), &self.drive(u)))
    }

    /// The thrust input as the vector field uses it.
    pub(super) fn drive(&self, u: &ThrustInput) -> Drive {
        let (f, t) = (&u.force_p, &u.torque_p);
        let k = self.inv_mass;
        Drive {
            accel_p: [f.x * k, f.y * k, f.z * k],
            torque_p: [t.x, t.y, t.z],
            ff_torque_p: [t.x, t.y, t.z],
            on: (f.x != 0.0)
                | (f.y != 0.0)
                | (f.z != 0.0)
                | (t.x != 0.0)
                | (t.y != 0.0)
                | (t.z != 0.0),
            belief: None,
        }
    }

    /// The vector field on plain arrays (eq. 1a–1d with the inner loop closed).
    #[inline(always)]
    pub(super) fn field(
        &self,
        tc: &TimeContext,
        x: &[f64; TRUTH_DIM],
        u: &Drive,
    ) -> [f64; TRUTH_DIM] {
        let r = Vector3::new(x[idx::R], x[idx::R + 1], x[idx::R + 2]);
        let c = dcm_rows_from_quat(&[x[idx::Q], x[idx::Q + 1], x[idx::Q + 2], x[idx::Q + 3]]);
        let (acc, srp_force) = self.orbit_accel(&tc.terms, &r, &c, u);
        let ac = self.attitude_context(tc.dg_sin_cos, tc.terms.of_date, &r, &srp_force);
        let y: &[f64; ATT_DIM] = x[idx::Q..].try_into().expect("attitude part");
        let ya = self.attitude_rates(&ac, &c, y, u);
        let mut d = [0.0; TRUTH_DIM];
        d[idx::R..idx::V].copy_from_slice(&x[idx::V..idx::Q]);
        d[idx::V] = acc.x;
        d[idx::V + 1] = acc.y;
        d[idx::V + 2] = acc.z;
        d[idx::Q..].copy_from_slice(&ya);
        d
    }

    /// Orbital acceleration (eq. 1a: gravity, perturbations and the thrust rotated by the
    /// actual attitude, `C_pgᵀ a_p`) and the SRP force in `g`.
    #[inline(always)]
    pub(super) fn orbit_accel(
        &self,
        terms: &PerturbationTimeTerms,
        r: &Vector3<f64>,
        c: &[[f64; 3]; 3],
        u: &Drive,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (mut acc, srp_force) = self.perturbations.gravity_and_srp(terms, r);
        if u.on {
            let a = &u.accel_p;
            for i in 0..3 {
                acc[i] += c[0][i] * a[0] + c[1][i] * a[1] + c[2][i] * a[2];
            }
        }
        (acc, srp_force)
    }

    /// The attitude context at position `r` with SRP force `srp_force` (both in `g`).
    #[inline(always)]
    pub(super) fn attitude_context(
        &self,
        dg_sin_cos: (f64, f64),
        of_date: Option<Matrix3<f64>>,
        r: &Vector3<f64>,
        srp_force: &Vector3<f64>,
    ) -> AttitudeContext {
        let cfg = &self.perturbations.config;
        let mut ac = AttitudeContext {
            dg_sin_cos,
            of_date,
            srp_force: [0.0; 3],
            r_hat: [0.0; 3],
            gg: 0.0,
        };
        if cfg.srp_torque {
            ac.srp_force = [srp_force.x, srp_force.y, srp_force.z];
        }
        if cfg.gravity_gradient {
            let rn = r.norm();
            let rh = r / rn;
            ac.r_hat = [rh.x, rh.y, rh.z];
            ac.gg = 3.0 * MU_EARTH / (rn * rn * rn);
        }
        ac
    }

    /// The attitude context of the multi-rate scheme at time `t`, position `r`: the SRP force
    /// is evaluated here (once per distinct time) instead of in the orbit's vector field.
    #[inline(always)]
    pub(super) fn attitude_context_at(
        &self,
        t: f64,
        dg_sin_cos: (f64, f64),
        r: &Vector3<f64>,
    ) -> AttitudeContext {
        let f = if self.perturbations.config.srp_torque {
            let sun = self.ephemeris.sun(t);
            let sg = BodyOffset::new(r, &sun);
            self.perturbations.srp_force_at(r, &sun, &sg)
        } else {
            Vector3::zeros()
        };
        self.attitude_context(dg_sin_cos, self.perturbations.of_date_at(t), r, &f)
    }

    /// Rates of the attitude part `q, ω, γ̇, x̂_d` (eq. 1b–1d with the inner loop closed) with
    /// `C_pg = c` (from `y`'s quaternion).
    #[inline(always)]
    pub(super) fn attitude_rates(
        &self,
        ac: &AttitudeContext,
        c: &[[f64; 3]; 3],
        y: &[f64; ATT_DIM],
        u: &Drive,
    ) -> [f64; ATT_DIM] {
        let tau_thrust = if u.on { u.torque_p } else { [0.0; 3] };
        let tau_known = if u.on { u.ff_torque_p } else { [0.0; 3] };
        let mut tau = tau_thrust;
        if self.perturbations.config.srp_torque {
            // SRP at the centre of pressure: r_cp × C_pg f_g.
            let f = rows_mul(c, &ac.srp_force);
            let p = &self.centre_of_pressure;
            tau[0] += p.y * f[2] - p.z * f[1];
            tau[1] += p.z * f[0] - p.x * f[2];
            tau[2] += p.x * f[1] - p.y * f[0];
        }
        let jd = [
            self.inertia[(0, 0)],
            self.inertia[(1, 1)],
            self.inertia[(2, 2)],
        ];
        if self.perturbations.config.gravity_gradient {
            // 3 μ / r³ r_p × J r_p with r_p = C_pg r̂ and diagonal J.
            let rp = rows_mul(c, &ac.r_hat);
            let k = ac.gg;
            tau[0] += k * (jd[2] - jd[1]) * rp[1] * rp[2];
            tau[1] += k * (jd[0] - jd[2]) * rp[2] * rp[0];
            tau[2] += k * (jd[1] - jd[0]) * rp[0] * rp[1];
        }
        let jinv = [
            self.inertia_inv[(0, 0)],
            self.inertia_inv[(1, 1)],
            self.inertia_inv[(2, 2)],
        ];
        let w = [y[att::OMEGA], y[att::OMEGA + 1], y[att::OMEGA + 2]];
        // The inner loop tracks C_dg = C3(φ) E: it sees the body relative to E, C_pg Eᵀ (E's
        // own rate, < 1e-11 rad/s, is left out of ω_d).
        let c_rel;
        let c_in = match &ac.of_date {
            None => c,
            Some(e) => {
                c_rel = std::array::from_fn(|i| {
                    std::array::from_fn(|j| {
                        c[i][0] * e[(j, 0)] + c[i][1] * e[(j, 1)] + c[i][2] * e[(j, 2)]
                    })
                });
                &c_rel
            }
        };
        let wheels = [y[att::WHEEL], y[att::WHEEL + 1], y[att::WHEEL + 2]];
        let xd = [
            y[att::XD],
            y[att::XD + 1],
            y[att::XD + 2],
            y[att::XD + 3],
            y[att::XD + 4],
            y[att::XD + 5],
        ];
        let body = DiagonalBody {
            inertia: jd,
            inertia_inv: jinv,
            js: self.js,
            inv_js: self.inv_js,
        };
        let input = ClosedLoopInput {
            c_pg: *c_in,
            dg_sin_cos: ac.dg_sin_cos,
            rate_d: self.nominal.rate,
            omega: w,
            wheel: wheels,
            xd,
            tau,
            tau_thrust: tau_known,
        };
        let att = match &u.belief {
            None => self.inner.closed_loop_rates(&body, &input),
            // The controller and its observer on the believed attitude and rate, the body on
            // the true ones.
            Some(b) => {
                self.inner
                    .closed_loop_rates_believed(&body, &input, &b.attitude(c_in), &b.rate(&w))
            }
        };
        // Quaternion rate for Ċ = −ω^× C: ε̇ = ½ (η ω + ε × ω), η̇ = −½ εᵀ ω.
        let (e, n) = ([y[att::Q], y[att::Q + 1], y[att::Q + 2]], y[att::Q + 3]);
        // In the order of the attitude part: q̇, ω̇, γ̈ = η, dx̂_d/dt.
        [
            0.5 * (n * w[0] + e[1] * w[2] - e[2] * w[1]),
            0.5 * (n * w[1] + e[2] * w[0] - e[0] * w[2]),
            0.5 * (n * w[2] + e[0] * w[1] - e[1] * w[0]),
            -0.5 * (e[0] * w[0] + e[1] * w[1] + e[2] * w[2]),
            att.omega_dot[0],
            att.omega_dot[1],
            att.omega_dot[2],
            att.eta[0],
            att.eta[1],
            att.eta[2],
            att.xd_dot[0],
            att.xd_dot[1],
            att.xd_dot[2],
            att.xd_dot[3],
            att.xd_dot[4],
            att.xd_dot[5],
        ]
    }

    /// [`TruthModel::attitude_rates`] from the quaternion in `y`.
    #[inline(always)]
    pub(super) fn attitude_field(
        &self,
        ac: &AttitudeContext,
        y: &[f64; ATT_DIM],
        u: &Drive,
    ) -> [f64; ATT_DIM] {
        let c = dcm_rows_from_quat(&att_quat(y));
        self.attitude_rates(ac, &c, y, u)
    }
}

#[cfg(test)]
mod tests {
    use super::super::testing::model;
    use super::*;
    use crate::attitude::{dcm_from_quat, quat_rate, AttitudeLoopConfig, LoopState};
    use crate::constants::geo_radius;
    use crate::forces::{two_body, PerturbationConfig};
    use crate::truth::{AttitudeKnowledge, InitialStateConfig, StateLayout, TruthState};

    /// The vector field written with generic matrix algebra, straight from eq. 1 and the
    /// public inner-loop evaluation.
    fn reference(m: &TruthModel, t: f64, x: &StateVec, u: &ThrustInput) -> StateVec {
        reference_believed(m, t, x, u, &AttitudeKnowledge::default())
    }

    /// [`reference`] with the inner loop evaluated on the believed attitude
    /// `exp(−e^×) C_pg` and rate `ω + rate_error`, the rest on the truth.
    fn reference_believed(
        m: &TruthModel,
        t: f64,
        x: &StateVec,
        u: &ThrustInput,
        k: &AttitudeKnowledge,
    ) -> StateVec {
        let xs = TruthState(*x);
        let (r, v, q, w, wheels, xd) = (xs.r(), xs.v(), xs.q(), xs.omega(), xs.wheels(), xs.xd());
        let c_pg = dcm_from_quat(&q);
        let sun = m.ephemeris.sun(t);
        let moon = m.ephemeris.moon(t);
        let pert = m.perturbations.eval(t, &r, &sun, &moon);
        let acc = two_body(&r) + pert.accel + c_pg.transpose() * u.force_p / m.mass;
        let c = &m.perturbations.config;
        let mut tau = u.torque_p;
        if c.srp_torque {
            tau += m.centre_of_pressure.cross(&(c_pg * pert.srp_force));
        }
        if c.gravity_gradient {
            let rn = r.norm();
            let rp = c_pg * (r / rn);
            tau += 3.0 * MU_EARTH / (rn * rn * rn) * rp.cross(&(m.inertia * rp));
        }
        let il = m.inner.eval(
            &LoopState {
                c_pg: k.attitude_rotation() * c_pg,
                omega: w + k.rate_error,
                wheel: wheels,
                xd,
            },
            &m.nominal.c_dg(t),
            &m.nominal.omega_d(),
            &m.inertia,
            m.js,
        );
        let h = m.inertia * w + m.js * wheels;
        let wdot = m.inertia_inv * (-w.cross(&h) - m.js * il.eta + tau);
        let qd = quat_rate(&q, &w);
        let mut d = StateVec::zeros();
        d.fixed_rows_mut::<3>(idx::R).copy_from(&v);
        d.fixed_rows_mut::<3>(idx::V).copy_from(&acc);
        for i in 0..4 {
            d[idx::Q + i] = qd[i];
        }
        d.fixed_rows_mut::<3>(idx::OMEGA).copy_from(&wdot);
        d.fixed_rows_mut::<3>(idx::WHEEL).copy_from(&il.eta);
        d.fixed_rows_mut::<6>(idx::XD).copy_from(&il.xd_dot);
        d
    }

    /// A deterministic pseudo-random number in [−1, 1).
    fn noise(k: &mut u64) -> f64 {
        *k = k
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((*k >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn vector_field_equals_the_generic_formulation() {
        let all = PerturbationConfig {
            j22: true,
            gravity_gradient: true,
            ..PerturbationConfig::default()
        };
        let off = AttitudeLoopConfig {
            enabled: false,
            ..AttitudeLoopConfig::default()
        };
        let of_date = PerturbationConfig {
            earth_of_date: true,
            ..all.clone()
        };
        let cases = [
            (PerturbationConfig::default(), AttitudeLoopConfig::default()),
            (all.clone(), AttitudeLoopConfig::default()),
            (of_date, AttitudeLoopConfig::default()),
            (all, off),
            (PerturbationConfig::none(), AttitudeLoopConfig::default()),
        ];
        let mut seed = 7;
        for (pert, att) in cases {
            let m = model(pert, att);
            for k in 0..200 {
                let t = 1000.0 + 1234.5 * k as f64;
                let init = InitialStateConfig {
                    j2_equilibrium: false,
                    position_offset_hill_m: [1e4 * noise(&mut seed), 2e4 * noise(&mut seed), 0.0],
                    velocity_offset_hill_m_s: [noise(&mut seed), noise(&mut seed), 0.0],
                    attitude_error_deg: [
                        noise(&mut seed),
                        noise(&mut seed),
                        5.0 * noise(&mut seed),
                    ],
                    rate_error_rad_s: [1e-3 * noise(&mut seed), 1e-3 * noise(&mut seed), 0.0],
                    wheel_speed_rad_s: [10.0 * noise(&mut seed), noise(&mut seed), 0.0],
                };
                let mut x = m.initial_state(&init).0;
                // Put every other sample at the nominal station at time t, which in this eclipse
                // season passes the umbra and penumbra near local midnight.
                if k % 2 == 0 {
                    let sun = m.ephemeris.sun(t);
                    let r = -sun.normalize() * geo_radius()
                        + Vector3::new(0.0, 0.0, 6.4e6 * noise(&mut seed));
                    x.fixed_rows_mut::<3>(idx::R).copy_from(&r);
                }
                for i in 0..6 {
                    x[idx::XD + i] = 1e-5 * noise(&mut seed);
                }
                let u = if k % 3 == 0 {
                    ThrustInput::default()
                } else {
                    ThrustInput {
                        force_p: Vector3::new(0.01, -0.1, 0.05),
                        torque_p: Vector3::new(1e-3, 2e-4, -5e-4),
                    }
                };
                let fast = m.derivative(t, &x, &u);
                let slow = reference(&m, t, &x, &u);
                let blocks = StateLayout::TRUTH.blocks(["r", "v", "q", "omega", "wheels", "xd"]);
                for (name, lo, len) in blocks {
                    let a = fast.rows(lo, len);
                    let b = slow.rows(lo, len);
                    let err = (a - b).norm();
                    assert!(
                        err <= 1e-12 * b.norm() + 1e-300,
                        "{name}, rows {lo}..{}: {a} vs {b} (k = {k})",
                        lo + len
                    );
                }
                // The same with an inexact attitude knowledge.
                let knowledge = AttitudeKnowledge {
                    angle_error: Vector3::new(
                        1e-3 * noise(&mut seed),
                        1e-3 * noise(&mut seed),
                        1e-3 * noise(&mut seed),
                    ),
                    rate_error: Vector3::new(
                        1e-5 * noise(&mut seed),
                        1e-5 * noise(&mut seed),
                        1e-5 * noise(&mut seed),
                    ),
                };
                let drive = m.drive(&u).with_belief(Belief::new(&knowledge));
                let fast = StateVec::from(m.field(&m.time_context(t), as_array(&x), &drive));
                let slow = reference_believed(&m, t, &x, &u, &knowledge);
                for (name, lo, len) in blocks {
                    let a = fast.rows(lo, len);
                    let b = slow.rows(lo, len);
                    let err = (a - b).norm();
                    assert!(
                        err <= 1e-12 * b.norm() + 1e-300,
                        "believed {name}, rows {lo}..{}: {a} vs {b} (k = {k})",
                        lo + len
                    );
                }
            }
        }
    }
}

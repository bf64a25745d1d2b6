//! Quaternion kinematics and the inner-loop attitude controller with its disturbance observer
//! (paper §III-A, after Weiss et al. 2013, eq. 5–6 and 11).

use crate::error::{require_non_negative, require_positive, ConfigError};
use crate::rotation::{skew, vee_antisym};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};
use serde::{Deserialize, Serialize};

/// Gains and disturbance model of the inner loop. `Default` is the paper (§III-D, eq. 11).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AttitudeLoopConfig {
    /// Run the inner loop (otherwise the wheels are idle and the body is uncontrolled).
    pub enabled: bool,
    /// `K1 = k1 I` (1/s).
    pub k1: f64,
    /// `Kp = kp I` (N m).
    pub kp: f64,
    /// `Kν = k_nu I` (N m s).
    pub k_nu: f64,
    /// Damping of the disturbance model, the 0.001 of `Ā_d` (1/s).
    pub observer_damping_per_s: f64,
    /// `ω_d` of `Ā_d` (rad/day); the paper uses 2π rad/day.
    pub omega_d_rad_per_day: f64,
    /// `Q_d = q_d I` of the Lyapunov equation `A_dᵀ P_d + P_d A_d = −Q_d`.
    pub q_d: f64,
    /// Add the known torque of the thrusters' current firing to the wheel torque command, so
    /// that the wheels absorb it as it arrives instead of after the attitude has moved (as
    /// attitude control systems do with known disturbance torques). Not in the paper, whose
    /// inner loop (§III-A) sees the thrust torque only through its error: `false` there.
    pub thrust_torque_feedforward: bool,
}

impl Default for AttitudeLoopConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            k1: 0.2,
            kp: 2.0,
            k_nu: 100.0,
            observer_damping_per_s: 0.001,
            omega_d_rad_per_day: 2.0 * std::f64::consts::PI,
            q_d: 0.001,
            thrust_torque_feedforward: false,
        }
    }
}

impl AttitudeLoopConfig {
    /// Checks every field.
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let f = |n: &str| format!("{prefix}.{n}");
        require_positive(&f("k1"), self.k1)?;
        require_positive(&f("kp"), self.kp)?;
        require_positive(&f("k_nu"), self.k_nu)?;
        require_positive(&f("observer_damping_per_s"), self.observer_damping_per_s)?;
        require_non_negative(&f("omega_d_rad_per_day"), self.omega_d_rad_per_day)?;
        require_positive(&f("q_d"), self.q_d)?;
        Ok(())
    }
}

/// The inner loop's matrices: `A_d = blkdiag(Ā_d)`, `C_d = blkdiag([1 0])`,
/// `B_d = P_d⁻¹ C_dᵀ` (the paper prints `C_dᵀ P_d⁻¹`, which does not conform).
#[derive(Debug, Clone)]
pub struct InnerLoop {
    /// Whether the loop runs.
    pub enabled: bool,
    /// K1 (scalar multiple of I).
    pub k1: f64,
    /// Kp.
    pub kp: f64,
    /// Kν.
    pub k_nu: f64,
    /// `A_d` (6×6).
    pub a_d: SMatrix<f64, 6, 6>,
    /// `B_d` (6×3).
    pub b_d: SMatrix<f64, 6, 3>,
    /// `C_d` (3×6).
    pub c_d: SMatrix<f64, 3, 6>,
    /// `P_d` (6×6), the Lyapunov solution.
    pub p_d: SMatrix<f64, 6, 6>,
    /// Whether the wheel command carries the thrust torque as a feed-forward term
    /// ([`AttitudeLoopConfig::thrust_torque_feedforward`]).
    pub thrust_torque_feedforward: bool,
    /// Largest wheel torque `J_s |η|` per wheel (N m); `f64::INFINITY` for none. Set from the
    /// spacecraft's `wheel_max_torque_nm`.
    pub wheel_max_torque: f64,
    /// The identical 2×2 diagonal block `Ā_d` of `A_d` (the vector field uses the blocks).
    block_a: SMatrix<f64, 2, 2>,
    /// The identical 2×1 block of `B_d`.
    block_b: nalgebra::Vector2<f64>,
}

/// Solves `Aᵀ P + P A = −Q` for a 2×2 block by the Kronecker form.
fn lyapunov_2x2(a: &SMatrix<f64, 2, 2>, q: &SMatrix<f64, 2, 2>) -> SMatrix<f64, 2, 2> {
    // vec(AᵀP + PA) = (I⊗Aᵀ + Aᵀ⊗I) vec(P), column-major vec.
    let at = a.transpose();
    let i2 = SMatrix::<f64, 2, 2>::identity();
    let k: SMatrix<f64, 4, 4> = i2.kronecker(&at) + at.kronecker(&i2);
    let rhs = SVector::<f64, 4>::from_column_slice((-q).as_slice());
    let p = k
        .lu()
        .solve(&rhs)
        .expect("A_d is Hurwitz, so the Lyapunov equation is solvable");
    let p = SMatrix::<f64, 2, 2>::from_column_slice(p.as_slice());
    0.5 * (p + p.transpose())
}

impl InnerLoop {
    /// Builds the loop from its configuration.
    pub fn new(cfg: &AttitudeLoopConfig) -> Self {
        let wd = cfg.omega_d_rad_per_day / crate::constants::DAY_S;
        let z = cfg.observer_damping_per_s;
        let ab = SMatrix::<f64, 2, 2>::new(-z, -wd * wd, 1.0, -z);
        // closed_loop_rates relies on this structure: equal diagonal, unit lower entry.
        let qb = SMatrix::<f64, 2, 2>::identity() * cfg.q_d;
        let pb = lyapunov_2x2(&ab, &qb);
        let cb = SMatrix::<f64, 1, 2>::new(1.0, 0.0);
        let bb = pb.try_inverse().expect("P_d is positive definite") * cb.transpose();
        let mut a_d = SMatrix::<f64, 6, 6>::zeros();
        let mut b_d = SMatrix::<f64, 6, 3>::zeros();
        let mut c_d = SMatrix::<f64, 3, 6>::zeros();
        let mut p_d = SMatrix::<f64, 6, 6>::zeros();
        for k in 0..3 {
            a_d.fixed_view_mut::<2, 2>(2 * k, 2 * k).copy_from(&ab);
            p_d.fixed_view_mut::<2, 2>(2 * k, 2 * k).copy_from(&pb);
            b_d.fixed_view_mut::<2, 1>(2 * k, k).copy_from(&bb);
            c_d.fixed_view_mut::<1, 2>(k, 2 * k).copy_from(&cb);
        }
        Self {
            enabled: cfg.enabled,
            k1: cfg.k1,
            kp: cfg.kp,
            k_nu: cfg.k_nu,
            a_d,
            b_d,
            c_d,
            p_d,
            thrust_torque_feedforward: cfg.thrust_torque_feedforward,
            wheel_max_torque: f64::INFINITY,
            block_a: ab,
            block_b: bb,
        }
    }
}

/// Everything the inner loop computes from the current attitude state.
#[derive(Debug, Clone, Copy)]
pub struct InnerLoopOutput {
    /// Wheel acceleration command η (rad/s²).
    pub eta: Vector3<f64>,
    /// Observer state derivative.
    pub xd_dot: SVector<f64, 6>,
    /// Attitude error DCM `C_pd`.
    pub c_pd: Matrix3<f64>,
    /// `ω_p^{pd}` (rad/s).
    pub omega_pd: Vector3<f64>,
}

/// The attitude state the inner loop is evaluated on ([`InnerLoop::eval`]).
#[derive(Debug, Clone, Copy)]
pub struct LoopState {
    /// `C_pg`.
    pub c_pg: Matrix3<f64>,
    /// `ω_p^{pg}` (rad/s).
    pub omega: Vector3<f64>,
    /// Wheel speeds `γ̇` (rad/s).
    pub wheel: Vector3<f64>,
    /// Observer state `x̂_d`.
    pub xd: SVector<f64, 6>,
}

impl InnerLoop {
    /// Evaluates the controller `η = −J_s⁻¹ (ν1 + ν2 + ν3)` and the observer (eq. 6).
    ///
    /// On the state `x`; the desired attitude `c_dg` turns at `omega_d_d` (= ω_d^{dg} resolved
    /// in `F_d`, constant); `inertia` is J_p and `js` the wheel axial inertia.
    #[inline]
    pub fn eval(
        &self,
        x: &LoopState,
        c_dg: &Matrix3<f64>,
        omega_d_d: &Vector3<f64>,
        inertia: &Matrix3<f64>,
        js: f64,
    ) -> InnerLoopOutput {
        let (c_pg, omega, wheel, xd) = (&x.c_pg, &x.omega, &x.wheel, &x.xd);
        let c_pd = c_pg * c_dg.transpose();
        let omega_pd = omega - c_pd * omega_d_d;
        // S = −P_a(C_pd)^∨ and Ṡ = −P_a(Ċ_pd)^∨ with Ċ_pd = −ω_pd^× C_pd.
        let s = -vee_antisym(&c_pd);
        let s_dot = vee_antisym(&(skew(&omega_pd) * c_pd));
        let ud = omega_pd + self.k1 * s;
        // x̂̇_d = A_d x̂_d + B_d u_d, one 2×2 block per axis (A_d, B_d are block diagonal).
        let (a, b) = (&self.block_a, &self.block_b);
        let mut xd_dot = SVector::<f64, 6>::zeros();
        for k in 0..3 {
            let (x1, x2) = (xd[2 * k], xd[2 * k + 1]);
            xd_dot[2 * k] = a[(0, 0)] * x1 + a[(0, 1)] * x2 + b[0] * ud[k];
            xd_dot[2 * k + 1] = a[(1, 0)] * x1 + a[(1, 1)] * x2 + b[1] * ud[k];
        }
        if !self.enabled {
            return InnerLoopOutput {
                eta: Vector3::zeros(),
                xd_dot,
                c_pd,
                omega_pd,
            };
        }
        // τ̂ = C_d x̂_d picks the first state of each block.
        let tau_hat = Vector3::new(xd[0], xd[2], xd[4]);
        let h = inertia * omega + js * wheel;
        let nu1 = omega.cross(&h) - inertia * (self.k1 * s_dot + omega_pd.cross(omega));
        let nu2 = -tau_hat;
        let nu3 = -self.k_nu * ud - self.kp * s;
        InnerLoopOutput {
            eta: -(nu1 + nu2 + nu3) / js,
            xd_dot,
            c_pd,
            omega_pd,
        }
    }
}

impl InnerLoop {
    /// The loop with the wheels' torque limited to `limit` (N m; `f64::INFINITY` for none).
    pub fn with_wheel_max_torque(mut self, limit: f64) -> Self {
        self.wheel_max_torque = limit;
        self
    }
}

/// The closed-loop attitude rates: body angular acceleration, wheel acceleration command and
/// observer derivative.
#[derive(Debug, Clone, Copy)]
pub struct ClosedLoopRates {
    /// `ω̇_p^{pg}` (rad/s²).
    pub omega_dot: [f64; 3],
    /// Wheel acceleration η (rad/s²).
    pub eta: [f64; 3],
    /// Observer state derivative.
    pub xd_dot: [f64; 6],
}

/// The rigid body of the closed-loop rates, specialised to the truth's case: diagonal `J_p`
/// and the wheels' axial inertia `J_s`, each with its inverse.
#[derive(Debug, Clone, Copy)]
pub struct DiagonalBody {
    /// The diagonal of `J_p` (kg m²).
    pub inertia: [f64; 3],
    /// The diagonal of `J_p⁻¹`.
    pub inertia_inv: [f64; 3],
    /// `J_s` (kg m²).
    pub js: f64,
    /// `1 / J_s`.
    pub inv_js: f64,
}

/// The state and inputs of one evaluation of the closed-loop rates
/// ([`InnerLoop::closed_loop_rates`]).
#[derive(Debug, Clone, Copy)]
pub struct ClosedLoopInput {
    /// `C_pg`, row-major.
    pub c_pg: [[f64; 3]; 3],
    /// `(sin φ, cos φ)` of the desired attitude `C_dg = C3(φ)`.
    pub dg_sin_cos: (f64, f64),
    /// The desired attitude's rate about `d3` (rad/s).
    pub rate_d: f64,
    /// `ω_p^{pg}` (rad/s).
    pub omega: [f64; 3],
    /// Wheel speeds `γ̇` (rad/s).
    pub wheel: [f64; 3],
    /// Observer state `x̂_d`.
    pub xd: [f64; 6],
    /// The external torque in `F_p`, all of it, thrust included (N m).
    pub tau: [f64; 3],
    /// The thrusters' part of `tau` (N m).
    pub tau_thrust: [f64; 3],
}

impl InnerLoop {
    /// [`InnerLoop::eval`] followed by the rigid-body equation
    /// `J ω̇ = −ω × (J ω + J_s γ̇) − J_s η + τ`, specialised to the truth's case: diagonal `J`
    /// (`body`), desired attitude `C_dg = C3(φ)` given by `(sin φ, cos φ)` turning at `rate_d`
    /// about `d3` (see [`ClosedLoopInput`]).
    ///
    /// With the loop closed the gyroscopic term cancels: `−ω×h − J_s η = −J (K1 Ṡ + ω_pd × ω)
    /// + ν2 + ν3`, so `ω̇ = −(K1 Ṡ + ω_pd × ω) + J⁻¹ (τ − τ̂ − Kν u_d − Kp S)`. With the
    /// thrust-torque feed-forward, `ν2 + ν3` also carries `−τ_thrust`: the wheels take the
    /// thrust torque and the body does not see it. A wheel whose torque `J_s |η|` would exceed
    /// [`InnerLoop::wheel_max_torque`] gives its largest, and the body takes the rest through
    /// `J ω̇ = −ω × h − J_s η + τ`.
    #[inline(always)]
    pub fn closed_loop_rates(&self, body: &DiagonalBody, x: &ClosedLoopInput) -> ClosedLoopRates {
        self.rates::<false>(body, x, &x.c_pg, &x.omega)
    }

    /// [`InnerLoop::closed_loop_rates`] when the controller and its observer see a believed
    /// attitude `c_pg_believed` (`C_p̂g`, row-major) and rate `omega_believed` (`ω̂`) instead of
    /// the true ones of `x`, while the rigid body moves with the true rate `x.omega` (`x.c_pg`
    /// is not read: the torques of `x` are those of the true attitude).
    ///
    /// The wheel command `η̂ = −J_s⁻¹ ν̂` is evaluated on the believed state; the body obeys
    /// `J ω̇ = −ω × h − J_s η̂ + τ` with the true `h = J ω + J_s γ̇`, so the gyroscopic term
    /// no longer cancels exactly: `ω̇ = −(K1 Ŝ̇ + ω̂_pd × ω̂) + J⁻¹ (τ + ν̂2 + ν̂3 + ω̂ × ĥ − ω × h)`.
    /// With the believed state equal to the truth this is [`InnerLoop::closed_loop_rates`] up to
    /// round-off (that function is the exact-knowledge case, with its own arithmetic).
    #[inline(always)]
    pub fn closed_loop_rates_believed(
        &self,
        body: &DiagonalBody,
        x: &ClosedLoopInput,
        c_pg_believed: &[[f64; 3]; 3],
        omega_believed: &[f64; 3],
    ) -> ClosedLoopRates {
        self.rates::<true>(body, x, c_pg_believed, omega_believed)
    }

    /// The closed-loop rates with the controller on `(c_pg, omega_c)` and the body on the
    /// true rate `x.omega`. `BELIEVED = false` is the exact-knowledge case (`omega_c` is
    /// `x.omega`): its arithmetic is that of the cancelled gyroscopic term, and nothing of the
    /// believed case is computed.
    #[inline(always)]
    fn rates<const BELIEVED: bool>(
        &self,
        body: &DiagonalBody,
        x: &ClosedLoopInput,
        c_pg: &[[f64; 3]; 3],
        omega_c: &[f64; 3],
    ) -> ClosedLoopRates {
        let ClosedLoopInput {
            dg_sin_cos,
            rate_d,
            ref omega,
            ref wheel,
            ref xd,
            ref tau,
            ref tau_thrust,
            ..
        } = *x;
        let DiagonalBody {
            ref inertia,
            ref inertia_inv,
            js,
            inv_js,
        } = *body;
        let (sf, cf) = dg_sin_cos;
        let c = c_pg;
        // C_pd = C_pg C3(φ)ᵀ.
        let mut p = [[0.0; 3]; 3];
        for i in 0..3 {
            p[i][0] = c[i][0] * cf + c[i][1] * sf;
            p[i][1] = c[i][1] * cf - c[i][0] * sf;
            p[i][2] = c[i][2];
        }
        // ω_pd = ω − C_pd ω_d with ω_d = rate_d d3.
        let w = [
            omega_c[0] - rate_d * p[0][2],
            omega_c[1] - rate_d * p[1][2],
            omega_c[2] - rate_d * p[2][2],
        ];
        // S = −P_a(C_pd)^∨.
        let s = [
            -0.5 * (p[2][1] - p[1][2]),
            -0.5 * (p[0][2] - p[2][0]),
            -0.5 * (p[1][0] - p[0][1]),
        ];
        // Ṡ = P_a(ω_pd^× C_pd)^∨ from the six off-diagonal entries of ω_pd^× C_pd.
        let m21 = w[0] * p[1][1] - w[1] * p[0][1];
        let m12 = w[2] * p[0][2] - w[0] * p[2][2];
        let m02 = w[1] * p[2][2] - w[2] * p[1][2];
        let m20 = w[0] * p[1][0] - w[1] * p[0][0];
        let m10 = w[2] * p[0][0] - w[0] * p[2][0];
        let m01 = w[1] * p[2][1] - w[2] * p[1][1];
        let s_dot = [0.5 * (m21 - m12), 0.5 * (m02 - m20), 0.5 * (m10 - m01)];
        let k1 = self.k1;
        let ud = [w[0] + k1 * s[0], w[1] + k1 * s[1], w[2] + k1 * s[2]];
        // Ā_d = [[−ζ, −ω_d²], [1, −ζ]] (see `new`): the unit entry needs no product.
        let (a, b) = (&self.block_a, &self.block_b);
        let (a00, a01) = (a[(0, 0)], a[(0, 1)]);
        let mut xd_dot = [0.0; 6];
        for k in 0..3 {
            let (x1, x2) = (xd[2 * k], xd[2 * k + 1]);
            xd_dot[2 * k] = a00 * x1 + a01 * x2 + b[0] * ud[k];
            xd_dot[2 * k + 1] = x1 + a00 * x2 + b[1] * ud[k];
        }
        if !self.enabled {
            // Idle wheels: J ω̇ = −ω × (J ω + J_s γ̇) + τ (the true rate).
            let h = [
                inertia[0] * omega[0] + js * wheel[0],
                inertia[1] * omega[1] + js * wheel[1],
                inertia[2] * omega[2] + js * wheel[2],
            ];
            let wxh = cross(omega, &h);
            return ClosedLoopRates {
                omega_dot: [
                    inertia_inv[0] * (tau[0] - wxh[0]),
                    inertia_inv[1] * (tau[1] - wxh[1]),
                    inertia_inv[2] * (tau[2] - wxh[2]),
                ],
                eta: [0.0; 3],
                xd_dot,
            };
        }
        // The controller's ω × h.
        let h = [
            inertia[0] * omega_c[0] + js * wheel[0],
            inertia[1] * omega_c[1] + js * wheel[1],
            inertia[2] * omega_c[2] + js * wheel[2],
        ];
        let wxh = cross(omega_c, &h);
        // The body's ω × h (the controller's when it knows the rate).
        let wxh_true = if BELIEVED {
            let h_true = [
                inertia[0] * omega[0] + js * wheel[0],
                inertia[1] * omega[1] + js * wheel[1],
                inertia[2] * omega[2] + js * wheel[2],
            ];
            cross(omega, &h_true)
        } else {
            wxh
        };
        let wpd_x_w = cross(&w, omega_c);
        let tau_hat = [xd[0], xd[2], xd[4]];
        let (kp, kn) = (self.kp, self.k_nu);
        let mut omega_dot = [0.0; 3];
        let mut eta = [0.0; 3];
        let ff = self.thrust_torque_feedforward;
        let limit = self.wheel_max_torque;
        for i in 0..3 {
            // J (K1 Ṡ + ω_pd × ω) and ν2 + ν3.
            let jr = k1 * s_dot[i] + wpd_x_w[i];
            let mut n23 = -tau_hat[i] - kn * ud[i] - kp * s[i];
            if ff {
                n23 -= tau_thrust[i];
            }
            let nu = wxh[i] - inertia[i] * jr + n23;
            eta[i] = -nu * inv_js;
            omega_dot[i] = if BELIEVED {
                // The residual of the gyroscopic term, ω̂ × ĥ − ω × h.
                inertia_inv[i] * (tau[i] + n23 + (wxh[i] - wxh_true[i])) - jr
            } else {
                inertia_inv[i] * (tau[i] + n23) - jr
            };
            if nu.abs() > limit {
                // Saturated wheel: J_s η = −sign(ν) τ_max, the body takes the remainder.
                let wheel_torque = limit.copysign(-nu);
                eta[i] = wheel_torque * inv_js;
                omega_dot[i] = inertia_inv[i] * (tau[i] - wxh_true[i] - wheel_torque);
            }
        }
        ClosedLoopRates {
            omega_dot,
            eta,
            xd_dot,
        }
    }
}

#[inline(always)]
fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `C_pg` of [`dcm_from_quat`] as row-major arrays.
#[inline(always)]
pub fn dcm_rows_from_quat(q: &[f64; 4]) -> [[f64; 3]; 3] {
    let [e1, e2, e3, n] = *q;
    let (e11, e22, e33, nn) = (e1 * e1, e2 * e2, e3 * e3, n * n);
    let (e12, e13, e23) = (e1 * e2, e1 * e3, e2 * e3);
    let (ne1, ne2, ne3) = (n * e1, n * e2, n * e3);
    [
        [nn + e11 - e22 - e33, 2.0 * (e12 + ne3), 2.0 * (e13 - ne2)],
        [2.0 * (e12 - ne3), nn - e11 + e22 - e33, 2.0 * (e23 + ne1)],
        [2.0 * (e13 + ne2), 2.0 * (e23 - ne1), nn - e11 - e22 + e33],
    ]
}

/// Quaternion `[ε1, ε2, ε3, η]` (vector part first, Hughes) of a passive DCM `C_ba`:
/// `C = (η² − εᵀε) I + 2 ε εᵀ − 2 η ε^×`.
#[inline]
pub fn dcm_from_quat(q: &[f64; 4]) -> Matrix3<f64> {
    let [e1, e2, e3, n] = *q;
    let (e11, e22, e33, nn) = (e1 * e1, e2 * e2, e3 * e3, n * n);
    let (e12, e13, e23) = (e1 * e2, e1 * e3, e2 * e3);
    let (ne1, ne2, ne3) = (n * e1, n * e2, n * e3);
    Matrix3::new(
        nn + e11 - e22 - e33,
        2.0 * (e12 + ne3),
        2.0 * (e13 - ne2),
        2.0 * (e12 - ne3),
        nn - e11 + e22 - e33,
        2.0 * (e23 + ne1),
        2.0 * (e13 + ne2),
        2.0 * (e23 - ne1),
        nn - e11 - e22 + e33,
    )
}

/// The inverse of [`dcm_from_quat`] (Shepperd's method), with η ≥ 0.
pub fn quat_from_dcm(c: &Matrix3<f64>) -> [f64; 4] {
    let tr = c.trace();
    let cands = [tr, c[(0, 0)], c[(1, 1)], c[(2, 2)]];
    let k = (0..4)
        .max_by(|&a, &b| cands[a].total_cmp(&cands[b]))
        .unwrap();
    let (e1, e2, e3, n);
    match k {
        0 => {
            n = 0.5 * (1.0 + tr).sqrt();
            let f = 0.25 / n;
            e1 = f * (c[(1, 2)] - c[(2, 1)]);
            e2 = f * (c[(2, 0)] - c[(0, 2)]);
            e3 = f * (c[(0, 1)] - c[(1, 0)]);
        }
        1 => {
            e1 = 0.5 * (1.0 + 2.0 * c[(0, 0)] - tr).sqrt();
            let f = 0.25 / e1;
            n = f * (c[(1, 2)] - c[(2, 1)]);
            e2 = f * (c[(0, 1)] + c[(1, 0)]);
            e3 = f * (c[(0, 2)] + c[(2, 0)]);
        }
        2 => {
            e2 = 0.5 * (1.0 + 2.0 * c[(1, 1)] - tr).sqrt();
            let f = 0.25 / e2;
            n = f * (c[(2, 0)] - c[(0, 2)]);
            e1 = f * (c[(0, 1)] + c[(1, 0)]);
            e3 = f * (c[(1, 2)] + c[(2, 1)]);
        }
        _ => {
            e3 = 0.5 * (1.0 + 2.0 * c[(2, 2)] - tr).sqrt();
            let f = 0.25 / e3;
            n = f * (c[(0, 1)] - c[(1, 0)]);
            e1 = f * (c[(0, 2)] + c[(2, 0)]);
            e2 = f * (c[(1, 2)] + c[(2, 1)]);
        }
    }
    let s = if n < 0.0 { -1.0 } else { 1.0 };
    [s * e1, s * e2, s * e3, s * n]
}

/// Quaternion rate for `Ċ = −ω^× C` (Hughes): `ε̇ = ½ (η I + ε^×) ω`, `η̇ = −½ εᵀ ω`.
#[inline]
pub fn quat_rate(q: &[f64; 4], w: &Vector3<f64>) -> [f64; 4] {
    let e = Vector3::new(q[0], q[1], q[2]);
    let n = q[3];
    let ed = 0.5 * (n * w + e.cross(w));
    [ed.x, ed.y, ed.z, -0.5 * e.dot(w)]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation::{c1, c2, c3};

    /// The inputs of one closed-loop evaluation: a body near the desired attitude, rates,
    /// wheels, observer and torques drawn from `g`.
    struct Inputs {
        c: [[f64; 3]; 3],
        dg: (f64, f64),
        omega: [f64; 3],
        wheel: [f64; 3],
        xd: [f64; 6],
        tau: [f64; 3],
    }

    fn draw_inputs(g: &mut crate::rng::SplitMix64) -> Inputs {
        let phi = g.range(-3.0, 3.0);
        let c_pd = c1(g.range(-1e-2, 1e-2)) * c2(g.range(-1e-2, 1e-2)) * c3(g.range(-1e-2, 1e-2));
        let c_pg = c_pd * c3(phi);
        let mut v = |k: f64| g.range(-k, k);
        Inputs {
            c: std::array::from_fn(|i| std::array::from_fn(|j| c_pg[(i, j)])),
            dg: phi.sin_cos(),
            omega: [v(1e-3), v(1e-3), 7.29e-5 + v(1e-3)],
            wheel: [v(50.0), v(50.0), v(50.0)],
            xd: std::array::from_fn(|_| v(1e-4)),
            tau: [v(1e-3), v(1e-3), v(1e-3)],
        }
    }

    const JD: [f64; 3] = [7700.0, 7700.0, 4100.0];
    const JS: f64 = 5.625;

    /// The loops the comparisons run: the paper's, with the feed-forward, with wheels that
    /// saturate on some inputs, and idle.
    fn loops() -> Vec<InnerLoop> {
        let ff = AttitudeLoopConfig {
            thrust_torque_feedforward: true,
            ..Default::default()
        };
        let idle = AttitudeLoopConfig {
            enabled: false,
            ..Default::default()
        };
        vec![
            InnerLoop::new(&AttitudeLoopConfig::default()),
            InnerLoop::new(&ff),
            InnerLoop::new(&ff).with_wheel_max_torque(0.05),
            InnerLoop::new(&idle),
        ]
    }

    #[test]
    fn believed_rates_are_the_controller_on_the_belief_and_the_body_on_the_truth() {
        let mut g = crate::rng::SplitMix64::new(11);
        let body = DiagonalBody {
            inertia: JD,
            inertia_inv: JD.map(|j| 1.0 / j),
            js: JS,
            inv_js: 1.0 / JS,
        };
        let inertia = Matrix3::from_diagonal(&Vector3::from(JD));
        let rate_d = 7.29e-5;
        for l in loops()
            .into_iter()
            .filter(|l| l.wheel_max_torque.is_infinite())
        {
            for _ in 0..500 {
                let x = draw_inputs(&mut g);
                let c_pg = Matrix3::from_fn(|i, j| x.c[i][j]);
                let c_hat = nalgebra::Rotation3::from_scaled_axis(Vector3::new(
                    g.range(-1e-3, 1e-3),
                    g.range(-1e-3, 1e-3),
                    g.range(-1e-3, 1e-3),
                ))
                .into_inner()
                    * c_pg;
                let w = Vector3::from(x.omega);
                let w_hat = w + Vector3::new(
                    g.range(-1e-5, 1e-5),
                    g.range(-1e-5, 1e-5),
                    g.range(-1e-5, 1e-5),
                );
                let rows = std::array::from_fn(|i| std::array::from_fn(|j| c_hat[(i, j)]));
                let input = ClosedLoopInput {
                    c_pg: x.c,
                    dg_sin_cos: x.dg,
                    rate_d,
                    omega: x.omega,
                    wheel: x.wheel,
                    xd: x.xd,
                    tau: x.tau,
                    tau_thrust: [0.0; 3],
                };
                let got = l.closed_loop_rates_believed(
                    &body,
                    &input,
                    &rows,
                    &[w_hat.x, w_hat.y, w_hat.z],
                );
                // The reference: the generic controller on the belief, the rigid body on the
                // truth.
                let (s, c) = x.dg;
                let c_dg = Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0);
                let wheel = Vector3::from(x.wheel);
                let il = l.eval(
                    &LoopState {
                        c_pg: c_hat,
                        omega: w_hat,
                        wheel,
                        xd: SVector::<f64, 6>::from(x.xd),
                    },
                    &c_dg,
                    &Vector3::new(0.0, 0.0, rate_d),
                    &inertia,
                    JS,
                );
                let h = inertia * w + JS * wheel;
                let wdot = inertia.try_inverse().unwrap()
                    * (-w.cross(&h) - JS * il.eta + Vector3::from(x.tau));
                let scale = wdot.norm() + 1e-9;
                assert!(
                    (Vector3::from(got.omega_dot) - wdot).norm() < 1e-9 * scale,
                    "{:?} vs {wdot}",
                    got.omega_dot
                );
                assert!((Vector3::from(got.eta) - il.eta).norm() < 1e-9 * (il.eta.norm() + 1e-9));
                let xdd = SVector::<f64, 6>::from(got.xd_dot);
                assert!((xdd - il.xd_dot).norm() < 1e-9 * (il.xd_dot.norm() + 1e-12));
                // The same belief as the truth: the exact-knowledge rates, to round-off.
                let same = l.closed_loop_rates_believed(&body, &input, &x.c, &x.omega);
                let exact = l.closed_loop_rates(&body, &input);
                let d = Vector3::from(same.omega_dot) - Vector3::from(exact.omega_dot);
                assert!(d.norm() < 1e-12 * (Vector3::from(exact.omega_dot).norm() + 1e-9));
                assert_eq!(same.eta, exact.eta);
                assert_eq!(same.xd_dot, exact.xd_dot);
            }
        }
    }

    #[test]
    fn dcm_from_quat_is_the_hughes_formula() {
        let q = quat_from_dcm(&(c1(0.7) * c2(0.2) * c3(-1.9)));
        let e = Vector3::new(q[0], q[1], q[2]);
        let n = q[3];
        let hughes = Matrix3::identity() * (n * n - e.dot(&e)) + 2.0 * e * e.transpose()
            - 2.0 * n * skew(&e);
        assert!((dcm_from_quat(&q) - hughes).norm() < 1e-15);
    }

    #[test]
    fn quat_from_dcm_propagates_nan_instead_of_panicking() {
        let mut c = c1(0.7) * c2(0.2) * c3(-1.9);
        c[(1, 1)] = f64::NAN;
        let q = quat_from_dcm(&c);
        assert!(q.iter().any(|v| v.is_nan()), "{q:?}");
    }

    #[test]
    fn block_observer_equals_the_full_matrices() {
        let l = InnerLoop::new(&AttitudeLoopConfig::default());
        let c_pg = c1(1e-3) * c2(-2e-3) * c3(0.5);
        let c_dg = c3(0.5);
        let w = Vector3::new(1e-4, -2e-4, 7.3e-5);
        let xd = SVector::<f64, 6>::from_fn(|i, _| (i as f64 - 2.5) * 1e-5);
        let out = l.eval(
            &LoopState {
                c_pg,
                omega: w,
                wheel: Vector3::zeros(),
                xd,
            },
            &c_dg,
            &Vector3::new(0.0, 0.0, 7.29e-5),
            &Matrix3::from_diagonal(&Vector3::new(7700.0, 7700.0, 4100.0)),
            5.625,
        );
        let s = -vee_antisym(&out.c_pd);
        let ud = out.omega_pd + l.k1 * s;
        let full = l.a_d * xd + l.b_d * ud;
        assert!((out.xd_dot - full).norm() < 1e-15 * (1.0 + full.norm()));
        let tau_hat = l.c_d * xd;
        assert_eq!(tau_hat, Vector3::new(xd[0], xd[2], xd[4]));
    }

    #[test]
    fn quaternion_round_trip_and_kinematics() {
        let c = c1(0.3) * c2(-1.1) * c3(2.5);
        let q = quat_from_dcm(&c);
        assert!((dcm_from_quat(&q) - c).norm() < 1e-14);
        // Ċ = −ω^× C: compare a small step of the quaternion rate with the DCM rate.
        let w = Vector3::new(0.01, -0.02, 0.03);
        let qd = quat_rate(&q, &w);
        let h = 1e-6;
        let qp: Vec<f64> = (0..4).map(|i| q[i] + h * qd[i]).collect();
        let cp = dcm_from_quat(&[qp[0], qp[1], qp[2], qp[3]]);
        let cdot_fd = (cp - c) / h;
        let cdot = -skew(&w) * c;
        assert!(
            (cdot_fd - cdot).norm() < 1e-6,
            "{}",
            (cdot_fd - cdot).norm()
        );
    }

    #[test]
    fn observer_lyapunov_and_bd() {
        let l = InnerLoop::new(&AttitudeLoopConfig::default());
        let res =
            l.a_d.transpose() * l.p_d + l.p_d * l.a_d + SMatrix::<f64, 6, 6>::identity() * 0.001;
        assert!(res.norm() < 1e-9 * l.p_d.norm(), "{}", res.norm());
        let bd = l.p_d.try_inverse().unwrap() * l.c_d.transpose();
        assert!((bd - l.b_d).norm() < 1e-9 * bd.norm());
    }

    #[test]
    fn s_dot_matches_finite_difference() {
        let c0 = c1(0.01) * c2(0.02) * c3(-0.015);
        let w = Vector3::new(1e-3, -2e-3, 5e-4);
        let sdot = vee_antisym(&(skew(&w) * c0));
        let h = 1e-4;
        // C(t+h) ≈ exp(−h ω^×) C
        let rot = nalgebra::Rotation3::from_scaled_axis(-h * w).into_inner();
        let c_h = rot * c0;
        let s0 = -vee_antisym(&c0);
        let s1 = -vee_antisym(&c_h);
        assert!(
            ((s1 - s0) / h - sdot).norm() < 1e-7,
            "{} vs {}",
            (s1 - s0) / h,
            sdot
        );
    }
}

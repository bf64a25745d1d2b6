//! The linear model of the MPC (paper §III-B, eq. 7; docs/architecture.md §5), derived analytically
//! from the closed-loop vector field of [`crate::truth`], and its zero-order-hold discretisation.
//!
//! # State, input, disturbance
//!
//! `x = [δr_h (3), δṙ_h (3), δθ (3), δω (3), γ̇ (3), x̂_d (6)]` (21), `u = [u_1 … u_4]` with
//! `u_i = [sin γ_i f_i, cos γ_i f_i]` (8), `w` = perturbation acceleration in the nominal Hill
//! frame (3). With respect to the truth state at time `t` (see [`LinearModel::linear_state`]):
//!
//! - `δr_h = C_hg(t) (r_g − r̄_g(t))`;
//! - `δṙ_h = C_hg(t) (v_g − v̄_g(t)) − ω_h^× δr_h`, `ω_h = [0, 0, n]`: the derivative of `δr_h`
//!   *in the rotating Hill frame*, which is what Clohessy–Wiltshire propagates;
//! - `δθ` = the 3-2-1 angles of `C_pd = C_pg C_dgᵀ` in body-axis order, `C_pd ≈ I − δθ^×`;
//! - `δω = ω_p^{pg} − ω̄_p`, `ω̄_p = [0, 0, n]` (the paper's `ω_p^{pg} = ω̄_p + δω`, §III-B).
//!   This choice, not `δω = ω_p^{pd}`, is the one under which the paper's observer line
//!   `dx̂_d/dt = A_d x̂_d + B_d δω + B_d (K1 − ω̄^×) δθ` holds; the Jacobian test uses it;
//! - `γ̇` and `x̂_d` as in the truth.
//!
//! # Orbit block (eq. 1a → Clohessy–Wiltshire)
//!
//! `Ċ_hg = −ω_h^× C_hg`, so `d/dt δr_h = δṙ_h` and
//! `d/dt δṙ_h = C_hg (r̈ − r̄̈) − 2 ω_h^× δṙ_h − ω_h^× ω_h^× δr_h`. The gravity gradient at `r̄`
//! is `C_hg ∂(−μ r/|r|³)/∂r C_ghᵀ = μ/r̄³ diag(2, −1, −1)`; with `n² = μ/r̄³` the sum is
//! `−Ω δr_h`, `Ω = diag(−3n², 0, n²)`. Thrust enters as `(1/m) C_hg C_pgᵀ f_p ≈ (1/m) C_dhᵀ
//! Σ B_i^f u_i` (the attitude error multiplies u, a second-order term), and the perturbation
//! as `+w`:
//!
//! `δr̈_h = −2 ω_0^× δṙ_h − Ω δr_h + w + (1/m) C_dhᵀ Σ_i B_i^f u_i`.
//!
//! # Attitude block (eq. 1b–1d closed by the inner loop of §III-A)
//!
//! Kinematics: `Ċ_pd = −ω_p^{pd×} C_pd` with `ω_p^{pd} = ω − C_pd ω̄`. To first order
//! `S = −P_a(C_pd)^∨ = δθ`, `ω_p^{pd} = δω − ω̄^× δθ`, `Ṡ = ω_p^{pd}`, hence
//!
//! `δθ̇ = δω − ω̄^× δθ`.
//!
//! Dynamics: the truth integrates `ω̇ = J⁻¹(−ω^×(Jω + J_s γ̇) − J_s η + τ)` with
//! `J_s η = −(ν1 + ν2 + ν3)`. The first term of ν1 cancels the gyroscopic term *exactly*, so
//!
//! `ω̇ = −K1 Ṡ − ω_p^{pd×} ω + J⁻¹(−C_d x̂_d − Kν(ω_p^{pd} + K1 S) − Kp S + τ)`.
//!
//! Linearising with `ω_p^{pd×} ω ≈ −ω̄^× δω + (ω̄^×)² δθ` and `K = Kν K1 + Kp`:
//!
//! ```text
//! δω̇ = [−K1 + ω̄^× − J⁻¹Kν] δω
//!    + [K1 ω̄^× − (ω̄^×)² + J⁻¹(Kν ω̄^× − K)] δθ
//!    − J⁻¹ C_d x̂_d + J⁻¹ τ_p^thrust          (τ_p^thrust = Σ_i B_i^τ u_i)
//! ```
//!
//! The paper prints `−J_p Kν` for `−J_p⁻¹ Kν`, `−J_p⁻¹ C_d τ̂_p^p` for `−J_p⁻¹ C_d x̂_d` and
//! `τ_p^thrust` without `J_p⁻¹`; the test `model/tests/integration/linear.rs` checks the form above against a
//! finite-difference Jacobian of the truth. The wheels (eq. 1d, `γ̈ = η`) follow from the same
//! terms, or from angular momentum, `J δω̇ + J_s γ̈ = ((Jω̄)^× − ω̄^× J) δω − J_s ω̄^× γ̇ + τ`:
//!
//! ```text
//! γ̈ = −J_s⁻¹ [ (ω̄^× J − (Jω̄)^× − J K1 + J ω̄^× − Kν) δω
//!            + (J K1 ω̄^× − J (ω̄^×)² + Kν ω̄^× − K) δθ + J_s ω̄^× γ̇ − C_d x̂_d ]
//! ```
//!
//! and the observer (eq. 6, `u_d = ω_p^{pd} + K1 S`) gives
//! `dx̂_d/dt = A_d x̂_d + B_d δω + B_d (K1 − ω̄^×) δθ`, as printed. With the inner loop
//! disabled, `η = 0` and `δω̇ = J⁻¹[((Jω̄)^× − ω̄^× J) δω − J_s ω̄^× γ̇ + τ]`. With the
//! thrust-torque feed-forward (`attitude_loop.thrust_torque_feedforward`, not in the paper) the
//! wheel command carries `−τ_thrust`: the thrust torque leaves `δω̇` and enters `γ̈` as
//! `+J_s⁻¹ τ_thrust`.
//!
//! Not linearised (they are disturbances, absent from the paper's `w`): the SRP torque, which the
//! observer estimates, and the optional gravity-gradient torque.
//!
//! # Discretisation and forecast
//!
//! Zero-order hold over Δt from the exponential of the augmented matrix
//! `exp([[A, B, B_w], [0, 0, 0]] Δt) = [[A_d, B_d, B_{w,d}], [0, I, 0], [0, 0, I]]` (eq. 7).
//! The forecast of a time-varying `w` enters as the exact forcing
//! `f_k = ∫₀^Δt e^{A(Δt−s)} B_w w(t_k + s) ds` by Gauss–Legendre quadrature, so that
//! `x_{k+1} = A_d x_k + B_d u_k + f_k`; for constant `w`, `f_k = B_{w,d} w`.

use crate::attitude::{dcm_from_quat, quat_from_dcm};
use crate::constants::MU_EARTH;
use crate::error::{require_positive, ConfigError};
use crate::rotation::{c1, c2, c3, skew, small_angles_321};
use crate::spacecraft::{Geometry, N_THRUSTERS};
use crate::truth::idx as truth_idx;
use crate::truth::{NominalOrbit, StateLayout, StateVec, ThrustInput, TruthModel, TruthState};
use nalgebra::{DMatrix, Matrix3, SMatrix, SVector, Vector2, Vector3};

/// Dimension of the linear state.
pub const NX: usize = StateLayout::LINEAR.dim;
/// Dimension of the input.
pub const NU: usize = 8;
/// Dimension of the disturbance (Hill-frame perturbation acceleration).
pub const NW: usize = 3;
/// Dimension of the augmented matrix used for the ZOH discretisation.
const NAUG: usize = NX + NU + NW;

/// Linear state vector.
pub type StateVector = SVector<f64, NX>;
/// Input vector.
pub type InputVector = SVector<f64, NU>;
/// State matrix (21×21).
pub type MatA = SMatrix<f64, NX, NX>;
/// Input matrix (21×8).
pub type MatB = SMatrix<f64, NX, NU>;
/// Disturbance matrix (21×3).
pub type MatBw = SMatrix<f64, NX, NW>;

/// Offsets of the state blocks in `x`: [`StateLayout::LINEAR`], the block order of the truth
/// state with the small angles δθ in place of the quaternion.
pub mod idx {
    use crate::truth::StateLayout;

    /// δr_h (m).
    pub const DR: usize = StateLayout::LINEAR.position;
    /// δṙ_h (m/s).
    pub const DV: usize = StateLayout::LINEAR.velocity;
    /// δθ (rad).
    pub const DTHETA: usize = StateLayout::LINEAR.attitude;
    /// δω (rad/s).
    pub const DOMEGA: usize = StateLayout::LINEAR.rate;
    /// γ̇ (rad/s).
    pub const WHEEL: usize = StateLayout::LINEAR.wheels;
    /// x̂_d (observer state; first components in N m).
    pub const XD: usize = StateLayout::LINEAR.observer;
    /// `(name, offset, length)` of every block, in order.
    pub const BLOCKS: [(&str, usize, usize); 6] =
        StateLayout::LINEAR.blocks(["dr_h", "dv_h", "dtheta", "domega", "wheel", "xd"]);
}

const STATE_NAMES: [&str; NX] = [
    "dr_h1_m",
    "dr_h2_m",
    "dr_h3_m",
    "dv_h1_m_s",
    "dv_h2_m_s",
    "dv_h3_m_s",
    "dtheta1_rad",
    "dtheta2_rad",
    "dtheta3_rad",
    "domega1_rad_s",
    "domega2_rad_s",
    "domega3_rad_s",
    "wheel1_rad_s",
    "wheel2_rad_s",
    "wheel3_rad_s",
    "xd1",
    "xd2",
    "xd3",
    "xd4",
    "xd5",
    "xd6",
];

const INPUT_NAMES: [&str; NU] = [
    "u1_sin_N", "u1_cos_N", "u2_sin_N", "u2_cos_N", "u3_sin_N", "u3_cos_N", "u4_sin_N", "u4_cos_N",
];

/// Names of the 21 linear states (SI units in the suffix).
pub fn state_names() -> &'static [&'static str; NX] {
    &STATE_NAMES
}

/// Names of the 8 inputs: `u{i}_sin_N = sin γ_i f_i`, `u{i}_cos_N = cos γ_i f_i`.
pub fn input_names() -> &'static [&'static str; NU] {
    &INPUT_NAMES
}

/// Number of Gauss–Legendre nodes of the forcing quadrature by default.
pub const DEFAULT_QUADRATURE_NODES: usize = 8;

/// One node of the forcing quadrature: `f_k += e^{A(Δt−s)} B_w w(t_k + s) · weight`.
#[derive(Debug, Clone)]
struct ForcingNode {
    /// Offset `s` in the interval (s).
    s: f64,
    /// `weight · e^{A(Δt−s)} B_w`.
    gain: MatBw,
    /// `weight · e^{A(Δt−s)} B_τ`: the same for a body torque (`B_τ = J⁻¹` on δω̇).
    gain_tau: MatBw,
}

/// The continuous and discrete linear model of §III-B (eq. 7) about the nominal station and
/// nadir attitude. Built once per scenario and shared read-only.
#[derive(Debug, Clone)]
pub struct LinearModel {
    /// Continuous state matrix A.
    pub a_c: MatA,
    /// Continuous input matrix B.
    pub b_c: MatB,
    /// Continuous disturbance matrix B_w (identity on δṙ_h).
    pub bw_c: MatBw,
    /// Discrete (ZOH) state matrix A_d = e^{AΔt}.
    pub a_d: MatA,
    /// Discrete input matrix B_d = ∫₀^Δt e^{As} ds B.
    pub b_d: MatB,
    /// Discrete disturbance matrix B_{w,d} = ∫₀^Δt e^{As} ds B_w.
    pub bw_d: MatBw,
    /// Sampling period Δt (s).
    pub dt: f64,
    /// Mean motion n (rad/s).
    pub n: f64,
    /// Nominal radius r̄ (m).
    pub r_bar: f64,
    /// Spacecraft mass (kg).
    pub mass: f64,
    /// J_p (kg m²).
    pub inertia: Matrix3<f64>,
    /// Wheel axial inertia (kg m²).
    pub js: f64,
    /// Whether the inner attitude loop is closed in the model.
    pub inner_loop: bool,
    /// The thruster geometry (B_i^f, B_i^τ, f_max, nominal angles).
    pub geometry: Geometry,
    /// Whether the forecast carries the disturbance torque at the nominal state
    /// ([`LinearModel::with_torque_forecast`]).
    pub torque_forecast: bool,
    nodes: Vec<ForcingNode>,
}

/// Gauss–Legendre nodes and weights on [−1, 1] (Newton on P_n from Chebyshev guesses).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    assert!(n >= 1, "at least one quadrature node");
    if n == 1 {
        return (vec![0.0], vec![2.0]);
    }
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    let nf = n as f64;
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // Recurrence for P_n(z) and P_{n-1}(z), then P_n'(z).
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * z * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = nf * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = -z;
        x[n - 1 - i] = z;
        let wi = 2.0 / ((1.0 - z * z) * dp * dp);
        w[i] = wi;
        w[n - 1 - i] = wi;
    }
    (x, w)
}

/// Diagonal balancing by powers of two (Parlett–Reinsch): returns `d` such that
/// `D⁻¹ M D` has rows and columns of comparable norm. The attitude rows of the model are
/// ~10⁶ times larger than the orbit rows; balancing keeps the scaling-and-squaring of the
/// exponential from amplifying that spread.
fn balance(m: &mut DMatrix<f64>) -> Vec<f64> {
    let n = m.nrows();
    let mut d = vec![1.0; n];
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < 0.5 * r {
                c *= 2.0;
                r *= 0.5;
                f *= 2.0;
            }
            while c >= 2.0 * r {
                c *= 0.5;
                r *= 2.0;
                f *= 0.5;
            }
            if c + r < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    m[(j, i)] *= f;
                    m[(i, j)] /= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// `exp(M)` with power-of-two balancing before nalgebra's Padé/scaling-and-squaring `exp`.
pub fn expm_balanced<const N: usize>(m: &SMatrix<f64, N, N>) -> SMatrix<f64, N, N> {
    let mut b = DMatrix::from_column_slice(N, N, m.as_slice());
    let d = balance(&mut b);
    let e = b.exp();
    // exp(M) = D exp(D⁻¹ M D) D⁻¹
    SMatrix::<f64, N, N>::from_fn(|i, j| e[(i, j)] * d[i] / d[j])
}

/// ZOH discretisation `(A_d, B_d, B_{w,d})` of `(A, B, B_w)` over `dt` by the exponential of the
/// augmented matrix `[[A, B, B_w], [0, 0, 0]] dt` (balanced, then nalgebra's Padé `exp`).
pub fn discretize(a: &MatA, b: &MatB, bw: &MatBw, dt: f64) -> (MatA, MatB, MatBw) {
    let mut m = SMatrix::<f64, NAUG, NAUG>::zeros();
    m.fixed_view_mut::<NX, NX>(0, 0).copy_from(&(a * dt));
    m.fixed_view_mut::<NX, NU>(0, NX).copy_from(&(b * dt));
    m.fixed_view_mut::<NX, NW>(0, NX + NU).copy_from(&(bw * dt));
    let e = expm_balanced(&m);
    (
        e.fixed_view::<NX, NX>(0, 0).into_owned(),
        e.fixed_view::<NX, NU>(0, NX).into_owned(),
        e.fixed_view::<NX, NW>(0, NX + NU).into_owned(),
    )
}

impl LinearModel {
    /// Linearises `truth` about its nominal orbit and attitude and discretises at `dt` with the
    /// default quadrature.
    pub fn new(truth: &TruthModel, dt: f64) -> Result<Self, ConfigError> {
        Self::with_quadrature(truth, dt, DEFAULT_QUADRATURE_NODES)
    }

    /// As [`LinearModel::new`] with `nodes` Gauss–Legendre nodes for the forcing (≥ 1).
    pub fn with_quadrature(truth: &TruthModel, dt: f64, nodes: usize) -> Result<Self, ConfigError> {
        require_positive("linear_model.dt_s", dt)?;
        if nodes == 0 || nodes > 64 {
            return Err(ConfigError::invalid(
                "linear_model.quadrature_nodes",
                nodes,
                "must be in 1..=64",
            ));
        }
        let (a_c, b_c, bw_c) = continuous(truth);
        let (a_d, b_d, bw_d) = discretize(&a_c, &b_c, &bw_c, dt);
        let (gx, gw) = gauss_legendre(nodes);
        let mut out = Self {
            a_c,
            b_c,
            bw_c,
            a_d,
            b_d,
            bw_d,
            dt,
            n: truth.nominal.rate,
            r_bar: truth.nominal.radius,
            mass: truth.mass,
            inertia: truth.inertia,
            js: truth.js,
            inner_loop: truth.inner.enabled,
            geometry: truth.geometry.clone(),
            torque_forecast: false,
            nodes: Vec::with_capacity(nodes),
        };
        // A body torque enters like the thrust torque without feed-forward: δω̇ += J⁻¹ τ.
        let mut b_tau = MatBw::zeros();
        b_tau
            .fixed_view_mut::<3, 3>(idx::DOMEGA, 0)
            .copy_from(&truth.inertia_inv);
        for (x, w) in gx.iter().zip(&gw) {
            let s = 0.5 * dt * (x + 1.0);
            let phi = expm_balanced(&(a_c * (dt - s)));
            out.nodes.push(ForcingNode {
                s,
                gain: phi * bw_c * (0.5 * dt * w),
                gain_tau: phi * b_tau * (0.5 * dt * w),
            });
        }
        Ok(out)
    }

    /// The nominal truth quantities at `t`: `(r̄, v̄, C_hg, C_dg)`.
    fn nominal_at(
        nominal: &NominalOrbit,
        t: f64,
    ) -> (Vector3<f64>, Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
        let (r, v) = nominal.position_velocity(t);
        (r, v, nominal.c_hg(t), nominal.c_dg(t))
    }

    /// Measures the truth in linear coordinates at time `t` (see the module docs).
    pub fn linear_state(&self, truth: &TruthModel, t: f64, x: &TruthState) -> StateVector {
        let (rn, vn, c_hg, c_dg) = Self::nominal_at(&truth.nominal, t);
        let w_h = Vector3::new(0.0, 0.0, truth.nominal.rate);
        let dr = c_hg * (x.r() - rn);
        let dv = c_hg * (x.v() - vn) - w_h.cross(&dr);
        let c_pd = x.c_pg() * c_dg.transpose();
        let dth = small_angles_321(&c_pd);
        let dw = x.omega() - truth.nominal.omega_d();
        let mut out = StateVector::zeros();
        out.fixed_rows_mut::<3>(idx::DR).copy_from(&dr);
        out.fixed_rows_mut::<3>(idx::DV).copy_from(&dv);
        out.fixed_rows_mut::<3>(idx::DTHETA).copy_from(&dth);
        out.fixed_rows_mut::<3>(idx::DOMEGA).copy_from(&dw);
        out.fixed_rows_mut::<3>(idx::WHEEL).copy_from(&x.wheels());
        out.fixed_rows_mut::<6>(idx::XD).copy_from(&x.xd());
        out
    }

    /// The inverse of [`LinearModel::linear_state`]: the truth state at `t` whose linear
    /// coordinates are `x` (`C_pd = C1(δθ1) C2(δθ2) C3(δθ3)` exactly).
    pub fn truth_state(&self, truth: &TruthModel, t: f64, x: &StateVector) -> TruthState {
        let (rn, vn, c_hg, c_dg) = Self::nominal_at(&truth.nominal, t);
        let w_h = Vector3::new(0.0, 0.0, truth.nominal.rate);
        let dr: Vector3<f64> = x.fixed_rows::<3>(idx::DR).into();
        let dv: Vector3<f64> = x.fixed_rows::<3>(idx::DV).into();
        let th: Vector3<f64> = x.fixed_rows::<3>(idx::DTHETA).into();
        let dw: Vector3<f64> = x.fixed_rows::<3>(idx::DOMEGA).into();
        let c_gh = c_hg.transpose();
        let r = rn + c_gh * dr;
        let v = vn + c_gh * (dv + w_h.cross(&dr));
        let c_pg = c1(th.x) * c2(th.y) * c3(th.z) * c_dg;
        let mut s = StateVec::zeros();
        s.fixed_rows_mut::<3>(truth_idx::R).copy_from(&r);
        s.fixed_rows_mut::<3>(truth_idx::V).copy_from(&v);
        let q = quat_from_dcm(&c_pg);
        for i in 0..4 {
            s[truth_idx::Q + i] = q[i];
        }
        debug_assert!((dcm_from_quat(&q) - c_pg).norm() < 1e-12);
        s.fixed_rows_mut::<3>(truth_idx::OMEGA)
            .copy_from(&(truth.nominal.omega_d() + dw));
        s.fixed_rows_mut::<3>(truth_idx::WHEEL)
            .copy_from(&x.fixed_rows::<3>(idx::WHEEL));
        s.fixed_rows_mut::<6>(truth_idx::XD)
            .copy_from(&x.fixed_rows::<6>(idx::XD));
        TruthState(s)
    }

    /// The perturbation acceleration along the nominal orbit, resolved in the Hill frame:
    /// `w(t) = C_hg(t) a_g^p(t, r̄(t))` (the forecast ŵ of eq. 10).
    pub fn w_hill(&self, truth: &TruthModel, t: f64) -> Vector3<f64> {
        let (rn, _) = truth.nominal.position_velocity(t);
        let (sun, moon) = truth.ephemeris.sun_moon(t);
        let p = truth.perturbations.eval(t, &rn, &sun, &moon);
        truth.nominal.c_hg(t) * p.accel
    }

    /// With `on`, the forecast also carries the disturbance torque of the truth at the nominal
    /// state ([`TruthModel::nominal_disturbance_torque`]: the SRP torque at the nominal
    /// position with the body on the desired attitude), through `B_τ = J⁻¹` on δω̇. Without it
    /// (the paper's eq. 7) the attitude prediction misses that torque, which the inner loop's
    /// observer only learns after the fact.
    pub fn with_torque_forecast(mut self, on: bool) -> Self {
        self.torque_forecast = on;
        self
    }

    /// The discrete forcing of the interval `[t_k, t_k + Δt]`:
    /// `∫₀^Δt e^{A(Δt−s)} (B_w w(t_k + s) + B_τ τ(t_k + s)) ds` by Gauss–Legendre quadrature,
    /// the torque term only with [`LinearModel::with_torque_forecast`].
    pub fn forcing(&self, truth: &TruthModel, t_k: f64) -> StateVector {
        self.nodes.iter().fold(StateVector::zeros(), |acc, nd| {
            let t = t_k + nd.s;
            // One evaluation of the perturbations at the nominal position serves both terms.
            let (rn, _) = truth.nominal.position_velocity(t);
            let (sun, moon) = truth.ephemeris.sun_moon(t);
            let p = truth.perturbations.eval(t, &rn, &sun, &moon);
            let f = acc + nd.gain * (truth.nominal.c_hg(t) * p.accel);
            if self.torque_forecast {
                f + nd.gain_tau * truth.nominal_srp_torque(t, &p.srp_force)
            } else {
                f
            }
        })
    }

    /// The forcing of `n` consecutive intervals starting at `t_k`.
    pub fn forcing_horizon(&self, truth: &TruthModel, t_k: f64, n: usize) -> Vec<StateVector> {
        (0..n)
            .map(|k| self.forcing(truth, t_k + k as f64 * self.dt))
            .collect()
    }

    /// The forcing of a *constant* disturbance computed by the same quadrature (for checks).
    pub fn forcing_constant(&self, w: &Vector3<f64>) -> StateVector {
        self.nodes
            .iter()
            .fold(StateVector::zeros(), |acc, nd| acc + nd.gain * w)
    }

    /// Offsets of the quadrature nodes within an interval (s).
    pub fn quadrature_offsets(&self) -> Vec<f64> {
        self.nodes.iter().map(|n| n.s).collect()
    }

    /// One step of eq. 7: `A_d x + B_d u + f`.
    pub fn step(&self, x: &StateVector, u: &InputVector, forcing: &StateVector) -> StateVector {
        self.a_d * x + self.b_d * u + forcing
    }

    /// The body-frame force and torque of an input (`Σ B_i^f u_i`, `Σ B_i^τ u_i`).
    pub fn thrust_input(&self, u: &InputVector) -> ThrustInput {
        let mut out = ThrustInput::default();
        for i in 0..N_THRUSTERS {
            let ui = Vector2::new(u[2 * i], u[2 * i + 1]);
            out.force_p += self.geometry.b_force[i] * ui;
            out.torque_p += self.geometry.b_torque[i] * ui;
        }
        out
    }

    /// The upper input bound `u_max = f_max [1 … 1]` of eq. 8–9 (the lower bound is 0).
    pub fn u_max(&self) -> InputVector {
        InputVector::repeat(self.geometry.f_max)
    }

    /// `L = blkdiag(B_1^τ … B_4^τ)` (12×8), so that `‖L_i u_i‖` is the torque of thruster i.
    pub fn torque_map(&self) -> SMatrix<f64, 12, NU> {
        let mut l = SMatrix::<f64, 12, NU>::zeros();
        for i in 0..N_THRUSTERS {
            l.fixed_view_mut::<3, 2>(3 * i, 2 * i)
                .copy_from(&self.geometry.b_torque[i]);
        }
        l
    }
}

/// The continuous-time `(A, B, B_w)` of `truth` (see the module docs for the derivation).
fn continuous(truth: &TruthModel) -> (MatA, MatB, MatBw) {
    let n = truth.nominal.rate;
    let rb = truth.nominal.radius;
    let w_h = Vector3::new(0.0, 0.0, n);
    let wx = skew(&w_h);
    let i3 = Matrix3::<f64>::identity();
    let mut a = MatA::zeros();
    let mut b = MatB::zeros();
    let mut bw = MatBw::zeros();

    // Orbit: d δr = δṙ; d δṙ = −2ω^× δṙ + (G − ω^×ω^×) δr (= −Ω δr when n² = μ/r̄³).
    let gg = Matrix3::from_diagonal(&Vector3::new(2.0, -1.0, -1.0)) * (MU_EARTH / rb.powi(3));
    a.fixed_view_mut::<3, 3>(idx::DR, idx::DV).copy_from(&i3);
    a.fixed_view_mut::<3, 3>(idx::DV, idx::DR)
        .copy_from(&(gg - wx * wx));
    a.fixed_view_mut::<3, 3>(idx::DV, idx::DV)
        .copy_from(&(-2.0 * wx));
    bw.fixed_view_mut::<3, 3>(idx::DV, 0).copy_from(&i3);
    let c_hd = NominalOrbit::c_dh().transpose();
    let g = &truth.geometry;
    let jinv = truth.inertia_inv;
    // With the thrust-torque feed-forward (and the loop closed) the wheels take the thrust
    // torque, γ̈ gains J_s⁻¹ τ_thrust and ω̇ loses J⁻¹ τ_thrust.
    let feedforward = truth.inner.enabled && truth.inner.thrust_torque_feedforward;
    for i in 0..N_THRUSTERS {
        b.fixed_view_mut::<3, 2>(idx::DV, 2 * i)
            .copy_from(&(c_hd * g.b_force[i] / truth.mass));
        if feedforward {
            b.fixed_view_mut::<3, 2>(idx::WHEEL, 2 * i)
                .copy_from(&(g.b_torque[i] / truth.js));
        } else {
            b.fixed_view_mut::<3, 2>(idx::DOMEGA, 2 * i)
                .copy_from(&(jinv * g.b_torque[i]));
        }
    }

    // Attitude about nadir pointing, ω̄ = [0, 0, n] in F_p, zero wheel speeds.
    let wb = truth.nominal.omega_d();
    let w = skew(&wb);
    let w2 = w * w;
    let j = truth.inertia;
    let js = truth.js;
    let il = &truth.inner;
    let k1 = i3 * il.k1;
    let kp = i3 * il.kp;
    let knu = i3 * il.k_nu;
    let kk = knu * k1 + kp;
    let cd = il.c_d;
    let gyro = skew(&(j * wb)) - w * j; // ∂(−ω × Jω)/∂ω at ω̄

    // δθ̇ = δω − ω̄^× δθ
    a.fixed_view_mut::<3, 3>(idx::DTHETA, idx::DTHETA)
        .copy_from(&(-w));
    a.fixed_view_mut::<3, 3>(idx::DTHETA, idx::DOMEGA)
        .copy_from(&i3);

    if il.enabled {
        let a_ww = -k1 + w - jinv * knu;
        let a_wt = k1 * w - w2 + jinv * (knu * w - kk);
        let a_wx = -jinv * cd;
        a.fixed_view_mut::<3, 3>(idx::DOMEGA, idx::DOMEGA)
            .copy_from(&a_ww);
        a.fixed_view_mut::<3, 3>(idx::DOMEGA, idx::DTHETA)
            .copy_from(&a_wt);
        a.fixed_view_mut::<3, 6>(idx::DOMEGA, idx::XD)
            .copy_from(&a_wx);
        // γ̈ = −J_s⁻¹ [ … ]
        let g_w = -(w * j - skew(&(j * wb)) - j * k1 + j * w - knu) / js;
        let g_t = -(j * k1 * w - j * w2 + knu * w - kk) / js;
        let g_g = -w;
        let g_x = cd / js;
        a.fixed_view_mut::<3, 3>(idx::WHEEL, idx::DOMEGA)
            .copy_from(&g_w);
        a.fixed_view_mut::<3, 3>(idx::WHEEL, idx::DTHETA)
            .copy_from(&g_t);
        a.fixed_view_mut::<3, 3>(idx::WHEEL, idx::WHEEL)
            .copy_from(&g_g);
        a.fixed_view_mut::<3, 6>(idx::WHEEL, idx::XD)
            .copy_from(&g_x);
    } else {
        a.fixed_view_mut::<3, 3>(idx::DOMEGA, idx::DOMEGA)
            .copy_from(&(jinv * gyro));
        a.fixed_view_mut::<3, 3>(idx::DOMEGA, idx::WHEEL)
            .copy_from(&(-jinv * w * js));
    }
    // Observer: dx̂_d = A_d x̂_d + B_d δω + B_d (K1 − ω̄^×) δθ (runs even with the loop off).
    a.fixed_view_mut::<6, 6>(idx::XD, idx::XD)
        .copy_from(&il.a_d);
    a.fixed_view_mut::<6, 3>(idx::XD, idx::DOMEGA)
        .copy_from(&il.b_d);
    a.fixed_view_mut::<6, 3>(idx::XD, idx::DTHETA)
        .copy_from(&(il.b_d * (k1 - w)));
    (a, b, bw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_is_exact_to_degree_2n_minus_1() {
        for n in [1, 2, 3, 8, 9, 16] {
            let (x, w) = gauss_legendre(n);
            for deg in 0..2 * n {
                let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(deg as i32)).sum();
                let exact = if deg % 2 == 1 {
                    0.0
                } else {
                    2.0 / (deg as f64 + 1.0)
                };
                assert!((q - exact).abs() < 1e-14, "n {n} deg {deg}: {q} vs {exact}");
            }
        }
    }

    #[test]
    fn names_have_the_right_length() {
        assert_eq!(state_names().len(), NX);
        assert_eq!(input_names().len(), NU);
        assert_eq!(idx::BLOCKS.iter().map(|b| b.2).sum::<usize>(), NX);
    }
}

//! The exponential integrator of the attitude part ([`AttitudeMethod::Exponential`]): the
//! closed inner loop's linear part integrated exactly, the rest of the vector field by a
//! second-order correction.
//!
//! **Coordinates.** The attitude part is stepped in error coordinates
//! `z = (ε, w, γ̇, x̂_d)`: `ε` the vector part of the quaternion of `C_pd = C_pg C_dgᵀ`
//! (`η = √(1 − εᵀε)`), `w = ω_pd = ω − C_pd ω_d` the body rate relative to the desired frame,
//! the wheel speeds and the observer as in the truth. The desired attitude `C_dg = C3(φ(t))`
//! turns at a constant rate, so about nadir pointing (`z = 0`, an equilibrium with the torques
//! off) the loop is time-invariant in these coordinates. Their rates follow from the truth's
//! vector field exactly: `ε̇ = ½ (η w + ε × w)` (from `Ċ_pd = −ω_pd^× C_pd`) and
//! `ẇ = ω̇ + w × C_pd ω_d`. With the Earth of date `C_dg = C3(φ) E(t)` and E's own rate
//! (< 1e-11 rad/s) is left out of `ε̇`, as the inner loop leaves it out of `ω_d`.
//!
//! **The linear part**, per body axis `i` on `(ε_i, w_i, x̂_{2i}, x̂_{2i+1})` with `S ≈ 2ε` and
//! `Ṡ ≈ w` (§III-A, eq. 5–6; with the gyroscopic term cancelled by the loop, `ẇ = −K1 Ṡ +
//! J⁻¹ (τ − τ̂ − Kν u_d − Kp S)` exactly):
//!
//! ```text
//! ε̇ = ½ w
//! ẇ = −2 (Kν k1 + Kp)/J_i ε − (k1 + Kν/J_i) w − x̂_1/J_i
//! x̂̇_1 = b_1 (w + 2 k1 ε) + Ā_11 x̂_1 + Ā_12 x̂_2         (Ā_d, B_d of eq. 6)
//! x̂̇_2 = b_2 (w + 2 k1 ε) + x̂_1 + Ā_22 x̂_2
//! γ̈ = g_i (ε, w, x̂) = (2 (Kν k1 + Kp) ε + (J_i k1 + Kν) w + x̂_1) / J_s
//! ```
//!
//! (with the loop off, the rows of `ẇ` and `γ̈` are zero). What this leaves out is the
//! remainder `N(t, z) = F(t, z) − L z`: the coupling of the axes through `ω_d` (7.3e-5 rad/s),
//! the gyroscopic and kinematic terms of second order, the disturbance and thrust torques, the
//! feed-forward, an inexact attitude knowledge. All of it is slow against the loop's fastest
//! mode (`−k1`, 5 s), so the step is set by how fast the remainder varies.
//!
//! **The scheme** is ETD2RK (Cox & Matthews 2002, eq. 22): with `φ_0 = exp`,
//! `φ_{k+1}(x) = (φ_k(x) − 1/k!)/x`,
//!
//! ```text
//! a       = e^{hL} z_n + h φ_1(hL) N(t_n, z_n)
//! z_{n+1} = a + h φ_2(hL) (N(t_n + h, a) − N(t_n, z_n)),
//! ```
//!
//! exact for the linear part with any forcing linear in time, second order in the
//! remainder's variation. The wheels are a quadrature of the loop states (`L` is block
//! lower-triangular, `[[L_i, 0], [g_i, 0]]`), so their rows of `φ_k` are `g_i h φ_{k+1}(hL_i)`.
//!
//! **The matrix functions** are exact for every step length (switch times put steps of any
//! length between thruster switches): each axis's 4×4 `L_i` has four distinct eigenvalues
//! (`−k1`-like, `−Kν/J`-like and the observer's pair near `−ζ ± i ω_d`), and Sylvester's formula
//! `f(hL_i) = Σ_j f(h λ_j) M_j` with the spectral projectors `M_j = Π_{k≠j} (L_i − λ_k I)/(λ_j −
//! λ_k)`, computed once, gives them from four scalar `φ_k(hλ_j)` a step length, where a
//! scaled-and-squared Padé exponential of the augmented matrix would cost far more per switch.
//! A loop whose `L_i` has (nearly) repeated eigenvalues, where the projectors are ill-posed, is
//! stepped by RK4 instead ([`LoopExponential::new`] returns `None`).

use nalgebra::{Complex, Matrix3, Matrix4};

use super::field::{AttitudeContext, Drive};
use super::state::{att, ATT_DIM};
use super::TruthModel;
use crate::attitude::{dcm_rows_from_quat, quat_from_dcm, InnerLoop};

/// Dimension of the error coordinates `z = (ε, w, γ̇, x̂_d)`.
pub(super) const Z_DIM: usize = 15;

/// Offsets of the blocks of `z`.
pub(super) mod zi {
    /// `ε` (vector part of the quaternion of `C_pd`).
    pub const EPS: usize = 0;
    /// `w = ω_pd` (rad/s).
    pub const W: usize = 3;
    /// `γ̇` (rad/s).
    pub const WHEEL: usize = 6;
    /// `x̂_d`.
    pub const XD: usize = 9;
}

/// The loop vector of axis `i`, `(ε_i, w_i, x̂_{2i}, x̂_{2i+1})`, from `z`.
#[inline(always)]
pub(super) fn axis_state(z: &[f64; Z_DIM], i: usize) -> [f64; 4] {
    [
        z[zi::EPS + i],
        z[zi::W + i],
        z[zi::XD + 2 * i],
        z[zi::XD + 2 * i + 1],
    ]
}

/// One axis's linear part, its spectral decomposition and its wheel row.
#[derive(Debug, Clone)]
pub(super) struct AxisModes {
    /// `L_i` on `(ε_i, w_i, x̂_{2i}, x̂_{2i+1})`.
    pub(super) l: Matrix4<f64>,
    /// The wheel row `g_i` (`γ̈_i = g_i · (ε_i, w_i, x̂_{2i}, x̂_{2i+1})` in the linear part).
    pub(super) g: [f64; 4],
    /// Eigenvalues `λ_j` of `L_i` (1/s).
    lambda: [Complex<f64>; 4],
    /// Spectral projectors `M_j`.
    proj: [Matrix4<Complex<f64>>; 4],
    /// `g_i M_j`.
    gproj: [[Complex<f64>; 4]; 4],
}

/// The linear part of the closed inner loop about nadir pointing, per axis.
#[derive(Debug, Clone)]
pub(super) struct LoopExponential {
    /// The three axes.
    pub(super) axes: [AxisModes; 3],
}

/// The matrices of one ETD2RK step of length `h` for one axis.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct AxisStep {
    /// `e^{h L_i}`.
    pub(super) e: [[f64; 4]; 4],
    /// `h φ_1(h L_i)`.
    pub(super) p1: [[f64; 4]; 4],
    /// `h φ_2(h L_i)`.
    pub(super) p2: [[f64; 4]; 4],
    /// `g_i h φ_1(h L_i)`: the wheels' share of the free response.
    pub(super) w1: [f64; 4],
    /// `g_i h² φ_2(h L_i)`: of the remainder at the step's start.
    pub(super) w2: [f64; 4],
    /// `g_i h² φ_3(h L_i)`: of the remainder's change over the step.
    pub(super) w3: [f64; 4],
    /// The `w_i` row of `h² φ_3(h L_i)` (with those of `h φ_1` and `h φ_2`, the integral of
    /// `w_i` over the step).
    pub(super) q3w: [f64; 4],
}

/// The matrices of one ETD2RK step of length `h`, every axis.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepMatrices {
    /// The step length (s).
    pub(super) h: f64,
    /// Per axis.
    pub(super) axes: [AxisStep; 3],
}

/// A point of the continuous extension, a fixed time `step.h` into a step: its matrices and
/// the desired attitude's turn over that time.
#[derive(Debug, Clone, Copy)]
pub(super) struct DenseStep {
    /// The matrices of a step of length `τ`.
    pub(super) step: StepMatrices,
    /// `(sin, cos)` of `ω_d τ`.
    pub(super) turn: (f64, f64),
}

impl LoopExponential {
    /// The points `τ = k δ` (`k = 1, 2, …`, `τ < h_max`) of the continuous extension, for a
    /// desired attitude turning at `rate`.
    pub(super) fn dense_steps(&self, delta: f64, h_max: f64, rate: f64) -> Vec<DenseStep> {
        (1..)
            .map(|k| k as f64 * delta)
            .take_while(|&tau| tau < h_max)
            .map(|tau| DenseStep {
                step: self.step(tau),
                turn: (rate * tau).sin_cos(),
            })
            .collect()
    }
}

/// `φ_0 … φ_3` at `x`: by their Taylor series below |x| = 1/2 (where the recurrence
/// `φ_{k+1} = (φ_k − 1/k!)/x` cancels), by that recurrence above.
pub(super) fn phi(x: Complex<f64>) -> [Complex<f64>; 4] {
    let one = Complex::new(1.0, 0.0);
    if x.norm() < 0.5 {
        // φ_3(x) = Σ_i x^i / (i + 3)!: 0.5^16 / 19! < 1e-21.
        let mut term = Complex::new(1.0 / 6.0, 0.0);
        let mut p3 = term;
        for i in 1..17 {
            term *= x / (i as f64 + 3.0);
            p3 += term;
        }
        let p2 = 0.5 * one + x * p3;
        let p1 = one + x * p2;
        let p0 = one + x * p1;
        [p0, p1, p2, p3]
    } else {
        let p0 = x.exp();
        let p1 = (p0 - one) / x;
        let p2 = (p1 - one) / x;
        let p3 = (p2 - 0.5 * one) / x;
        [p0, p1, p2, p3]
    }
}

impl AxisModes {
    /// The axis's linear part from the loop, the axis's moment of inertia `j` and the wheel
    /// inertia `js`; `None` when its eigenvalues are too close for the projectors.
    fn new(inner: &InnerLoop, j: f64, js: f64) -> Option<Self> {
        let (k1, kp, kn) = (inner.k1, inner.kp, inner.k_nu);
        let a = inner.a_d.fixed_view::<2, 2>(0, 0);
        let b = inner.b_d.fixed_view::<2, 1>(0, 0);
        let kk = kn * k1 + kp;
        let (w_eps, w_w, w_x) = if inner.enabled {
            (-2.0 * kk / j, -(k1 + kn / j), -1.0 / j)
        } else {
            (0.0, 0.0, 0.0)
        };
        #[rustfmt::skip]
        let l = Matrix4::new(
            0.0, 0.5, 0.0, 0.0,
            w_eps, w_w, w_x, 0.0,
            2.0 * k1 * b[0], b[0], a[(0, 0)], a[(0, 1)],
            2.0 * k1 * b[1], b[1], a[(1, 0)], a[(1, 1)],
        );
        let g = if inner.enabled {
            [2.0 * kk / js, (j * k1 + kn) / js, 1.0 / js, 0.0]
        } else {
            [0.0; 4]
        };
        let ev = l.complex_eigenvalues();
        let lambda = [ev[0], ev[1], ev[2], ev[3]];
        let scale = lambda.iter().map(|v| v.norm()).fold(0.0, f64::max);
        for p in 0..4 {
            for q in 0..p {
                if (lambda[p] - lambda[q]).norm() <= 1e-9 * scale {
                    return None;
                }
            }
        }
        let lc = l.map(|v| Complex::new(v, 0.0));
        let id = Matrix4::<Complex<f64>>::identity();
        let proj: [Matrix4<Complex<f64>>; 4] = std::array::from_fn(|p| {
            let mut m = id;
            for (q, lq) in lambda.iter().enumerate() {
                if q != p {
                    m = m * (lc - id * *lq) / (lambda[p] - *lq);
                }
            }
            m
        });
        // The decomposition must give back I and L.
        let sum: Matrix4<Complex<f64>> = proj.iter().sum();
        let back: Matrix4<Complex<f64>> = proj.iter().zip(&lambda).map(|(m, v)| m * *v).sum();
        if (sum - id).norm() > 1e-9 || (back - lc).norm() > 1e-9 * lc.norm() {
            return None;
        }
        let gproj = std::array::from_fn(|p| {
            std::array::from_fn(|c| (0..4).map(|r| proj[p][(r, c)] * g[r]).sum())
        });
        Some(Self {
            l,
            g,
            lambda,
            proj,
            gproj,
        })
    }

    /// The matrices of a step of length `h`.
    fn step(&self, h: f64) -> AxisStep {
        let mut s = AxisStep::default();
        for (p, lam) in self.lambda.iter().enumerate() {
            let f = phi(*lam * h);
            let (m, gm) = (&self.proj[p], &self.gproj[p]);
            // Re(c m) for a complex scalar c and entry m.
            let re = |c: Complex<f64>, v: Complex<f64>| c.re * v.re - c.im * v.im;
            for r in 0..4 {
                for c in 0..4 {
                    let v = m[(r, c)];
                    s.e[r][c] += re(f[0], v);
                    s.p1[r][c] += h * re(f[1], v);
                    s.p2[r][c] += h * re(f[2], v);
                }
            }
            for c in 0..4 {
                s.q3w[c] += h * h * re(f[3], m[(1, c)]);
                s.w1[c] += h * re(f[1], gm[c]);
                s.w2[c] += h * h * re(f[2], gm[c]);
                s.w3[c] += h * h * re(f[3], gm[c]);
            }
        }
        s
    }
}

impl LoopExponential {
    /// The loop's linear part for a body of principal moments `inertia` and wheels of axial
    /// inertia `js`; `None` when an axis's eigenvalues are (nearly) repeated.
    pub(super) fn new(inner: &InnerLoop, inertia: [f64; 3], js: f64) -> Option<Self> {
        let a0 = AxisModes::new(inner, inertia[0], js)?;
        let a1 = AxisModes::new(inner, inertia[1], js)?;
        let a2 = AxisModes::new(inner, inertia[2], js)?;
        Some(Self { axes: [a0, a1, a2] })
    }

    /// The matrices of a step of length `h`.
    pub(super) fn step(&self, h: f64) -> StepMatrices {
        StepMatrices {
            h,
            axes: std::array::from_fn(|i| self.axes[i].step(h)),
        }
    }

    /// `L z` with the wheels' rows: the linear part of the vector field in `z`.
    #[inline(always)]
    pub(super) fn apply(&self, z: &[f64; Z_DIM]) -> [f64; Z_DIM] {
        let mut out = [0.0; Z_DIM];
        for (i, ax) in self.axes.iter().enumerate() {
            let v = axis_state(z, i);
            let lv = mat4_vec(&ax.l, &v);
            out[zi::EPS + i] = lv[0];
            out[zi::W + i] = lv[1];
            out[zi::XD + 2 * i] = lv[2];
            out[zi::XD + 2 * i + 1] = lv[3];
            out[zi::WHEEL + i] = dot4(&ax.g, &v);
        }
        out
    }
}

#[inline(always)]
fn mat4_vec(m: &Matrix4<f64>, v: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|r| {
        m[(r, 0)] * v[0] + m[(r, 1)] * v[1] + m[(r, 2)] * v[2] + m[(r, 3)] * v[3]
    })
}

#[inline(always)]
pub(super) fn rows4_vec(m: &[[f64; 4]; 4], v: &[f64; 4]) -> [f64; 4] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2] + m[r][3] * v[3])
}

#[inline(always)]
pub(super) fn dot4(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
}

/// `e^{hL} z + h φ_1(hL) n + h φ_2(hL) d` with the wheels' rows, for the matrices `s` of a
/// step of length `h`: the free response, the remainder `n` at the start and its change `d`
/// over the step, as ETD2RK combines them. The wheels also take `gw ∫ w dt`, the coupling
/// `gw` of [`wheel_rate_coupling`] times the integral of the loops' `w` over the step.
#[inline(always)]
fn combine(
    s: &StepMatrices,
    z: &[f64; Z_DIM],
    n: &[f64; Z_DIM],
    d: Option<&[f64; Z_DIM]>,
    gw: &[[f64; 3]; 3],
) -> [f64; Z_DIM] {
    let h = s.h;
    let mut out = [0.0; Z_DIM];
    let mut int_w = [0.0; 3];
    for i in 0..3 {
        let m = &s.axes[i];
        let v = axis_state(z, i);
        let nv = axis_state(n, i);
        let ev = rows4_vec(&m.e, &v);
        let pn = rows4_vec(&m.p1, &nv);
        let mut x = [ev[0] + pn[0], ev[1] + pn[1], ev[2] + pn[2], ev[3] + pn[3]];
        let mut wheel =
            z[zi::WHEEL + i] + dot4(&m.w1, &v) + dot4(&m.w2, &nv) + h * n[zi::WHEEL + i];
        // ∫ w_i = [h φ_1 z + h² φ_2 n + h² φ_3 d]_w.
        int_w[i] = dot4(&m.p1[1], &v) + h * dot4(&m.p2[1], &nv);
        if let Some(d) = d {
            let dv = axis_state(d, i);
            let pd = rows4_vec(&m.p2, &dv);
            for k in 0..4 {
                x[k] += pd[k];
            }
            wheel += dot4(&m.w3, &dv) + 0.5 * h * d[zi::WHEEL + i];
            int_w[i] += dot4(&m.q3w, &dv);
        }
        out[zi::EPS + i] = x[0];
        out[zi::W + i] = x[1];
        out[zi::XD + 2 * i] = x[2];
        out[zi::XD + 2 * i + 1] = x[3];
        out[zi::WHEEL + i] = wheel;
    }
    for i in 0..3 {
        out[zi::WHEEL + i] += gw[i][0] * int_w[0] + gw[i][1] * int_w[1] + gw[i][2] * int_w[2];
    }
    out
}

/// `∂γ̈/∂w` beyond the loops' linear part, frozen at the wheel speeds `wheels` of a step's
/// start: the wheel command's gyroscopic terms `−J_s⁻¹ (ω × (J ω + J_s γ̇) − J ω_pd × ω)`
/// linearised in `w` about `ω = ω_d = [0, 0, rate]`. They are linear in the loop's fast rate
/// with a coefficient of the wheel speed (`γ̇ × w`), so a remainder that carried them would
/// follow every thrust transient; in the linear part they are integrated with it exactly.
#[inline(always)]
pub(super) fn wheel_rate_coupling(
    jd: &[f64; 3],
    js: f64,
    rate: f64,
    wheels: &[f64; 3],
    enabled: bool,
) -> [[f64; 3]; 3] {
    if !enabled {
        return [[0.0; 3]; 3];
    }
    let skew = |a: [f64; 3]| [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
    let wd = skew([0.0, 0.0, rate]);
    let jwd = skew([0.0, 0.0, jd[2] * rate]);
    let g = skew(*wheels);
    // ∂ν/∂w = ω_d^× J − (J ω_d)^× + J ω_d^× − J_s γ̇^×, and γ̈ = −ν / J_s.
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            -(wd[i][j] * jd[j] - jwd[i][j] + jd[i] * wd[i][j] - js * g[i][j]) / js
        })
    })
}

/// The remainder at a step's start and its change over the step, from which ETD2RK's step
/// and its continuous extension are formed.
#[derive(Debug, Clone, Copy)]
pub(super) struct StepRemainder {
    /// `N(t_n, z_n)`.
    n0: [f64; Z_DIM],
    /// `N(t_n + h, a) − N(t_n, z_n)`.
    d: [f64; Z_DIM],
}

/// One ETD2RK step of `z` by `s.h`: `remainder(stage, z)` is `N` at the step's start
/// (`stage = 0`, `z_n`) and end (`stage = 1`, the predictor `a`). Returns the remainder the
/// step used, or `None` (with `z` unchanged) if `remainder` does.
#[inline(always)]
pub(super) fn etd2rk_step(
    s: &StepMatrices,
    gw: &[[f64; 3]; 3],
    z: &mut [f64; Z_DIM],
    mut remainder: impl FnMut(usize, &[f64; Z_DIM]) -> Option<[f64; Z_DIM]>,
) -> Option<StepRemainder> {
    let n0 = remainder(0, z)?;
    let a = combine(s, z, &n0, None, gw);
    let n1 = remainder(1, &a)?;
    let d = std::array::from_fn(|k| n1[k] - n0[k]);
    *z = combine(s, z, &n0, Some(&d), gw);
    Some(StepRemainder { n0, d })
}

/// The continuous extension of an ETD2RK step of length `h` from `z` at `τ = s.h` into it:
/// the linear part exact and the remainder linear in time, `e^{τL} z + τ φ_1(τL) N_0 +
/// τ φ_2(τL) (τ/h) ΔN`.
#[inline(always)]
pub(super) fn etd2rk_dense(
    s: &StepMatrices,
    gw: &[[f64; 3]; 3],
    z: &[f64; Z_DIM],
    r: &StepRemainder,
    h: f64,
) -> [f64; Z_DIM] {
    let f = s.h / h;
    let d = r.d.map(|v| v * f);
    combine(s, z, &r.n0, Some(&d), gw)
}

/// `C_pd` and `C_pg` (row-major) and `ω` of a state in error coordinates.
type ErrorAttitude = ([[f64; 3]; 3], [[f64; 3]; 3], [f64; 3]);

impl TruthModel {
    /// The attitude part `y = (q_pg, ω, γ̇, x̂_d)` in the error coordinates `z` at the context
    /// `ac`; `None` beyond 120° from the desired attitude (`η_pd < 1/2`).
    #[inline(always)]
    pub(super) fn error_coordinates(
        &self,
        ac: &AttitudeContext,
        y: &[f64; ATT_DIM],
    ) -> Option<[f64; Z_DIM]> {
        let c = dcm_rows_from_quat(&[y[att::Q], y[att::Q + 1], y[att::Q + 2], y[att::Q + 3]]);
        let d = ac.c_dg_rows();
        // C_pd = C_pg C_dgᵀ.
        let p: [[f64; 3]; 3] = std::array::from_fn(|i| {
            std::array::from_fn(|j| c[i][0] * d[j][0] + c[i][1] * d[j][1] + c[i][2] * d[j][2])
        });
        let tr = p[0][0] + p[1][1] + p[2][2];
        if tr <= 0.0 {
            return None;
        }
        let n = 0.5 * (1.0 + tr).sqrt();
        let f = 0.25 / n;
        let rate = self.nominal.rate;
        let mut z = [0.0; Z_DIM];
        z[zi::EPS] = f * (p[1][2] - p[2][1]);
        z[zi::EPS + 1] = f * (p[2][0] - p[0][2]);
        z[zi::EPS + 2] = f * (p[0][1] - p[1][0]);
        for i in 0..3 {
            z[zi::W + i] = y[att::OMEGA + i] - rate * p[i][2];
            z[zi::WHEEL + i] = y[att::WHEEL + i];
        }
        z[zi::XD..].copy_from_slice(&y[att::XD..]);
        Some(z)
    }

    /// `C_pd` rows, `C_pg` rows and `ω` from `z` at the context `ac`; `None` beyond 120°.
    #[inline(always)]
    fn error_attitude(&self, ac: &AttitudeContext, z: &[f64; Z_DIM]) -> Option<ErrorAttitude> {
        let e = [z[zi::EPS], z[zi::EPS + 1], z[zi::EPS + 2]];
        let ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
        if ee >= 0.75 {
            return None;
        }
        let p = dcm_rows_from_quat(&[e[0], e[1], e[2], (1.0 - ee).sqrt()]);
        let d = ac.c_dg_rows();
        // C_pg = C_pd C_dg.
        let c = std::array::from_fn(|i| {
            std::array::from_fn(|j| p[i][0] * d[0][j] + p[i][1] * d[1][j] + p[i][2] * d[2][j])
        });
        let rate = self.nominal.rate;
        let w = std::array::from_fn(|i| z[zi::W + i] + rate * p[i][2]);
        Some((p, c, w))
    }

    /// The attitude part from `z` at the context `ac`, its quaternion of the sign of `q_ref`'s.
    #[inline(always)]
    pub(super) fn attitude_part(
        &self,
        ac: &AttitudeContext,
        z: &[f64; Z_DIM],
        q_ref: &[f64; 4],
    ) -> Option<[f64; ATT_DIM]> {
        let (_, c, w) = self.error_attitude(ac, z)?;
        let mut q = quat_from_dcm(&Matrix3::from_fn(|i, j| c[i][j]));
        if q[0] * q_ref[0] + q[1] * q_ref[1] + q[2] * q_ref[2] + q[3] * q_ref[3] < 0.0 {
            q = q.map(|v| -v);
        }
        let mut y = [0.0; ATT_DIM];
        y[att::Q..att::OMEGA].copy_from_slice(&q);
        y[att::OMEGA..att::WHEEL].copy_from_slice(&w);
        y[att::WHEEL..att::XD].copy_from_slice(&z[zi::WHEEL..zi::XD]);
        y[att::XD..].copy_from_slice(&z[zi::XD..]);
        Some(y)
    }

    /// The vector field in `z` (eq. 1b–1d with the inner loop closed, through
    /// [`TruthModel::attitude_rates`]): `ε̇ = ½ (η w + ε × w)`, `ẇ = ω̇ + w × C_pd ω_d`, `γ̈`
    /// and `dx̂_d/dt` as in the truth. `None` beyond 120°, or when a wheel's torque is at its
    /// limit ([`InnerLoop::wheel_max_torque`]), where the linear part is not the loop's.
    #[inline(always)]
    pub(super) fn error_field(
        &self,
        ac: &AttitudeContext,
        z: &[f64; Z_DIM],
        u: &Drive,
    ) -> Option<[f64; Z_DIM]> {
        let (p, c, w) = self.error_attitude(ac, z)?;
        let mut y = [0.0; ATT_DIM];
        // The quaternion only feeds q̇, which is not used here.
        y[att::Q + 3] = 1.0;
        y[att::OMEGA..att::WHEEL].copy_from_slice(&w);
        y[att::WHEEL..att::XD].copy_from_slice(&z[zi::WHEEL..zi::XD]);
        y[att::XD..].copy_from_slice(&z[zi::XD..]);
        let r = self.attitude_rates(ac, &c, &y, u);
        let limit = self.inner.wheel_max_torque;
        if limit.is_finite()
            && (0..3).any(|i| self.js * r[att::WHEEL + i].abs() >= limit * (1.0 - 1e-12))
        {
            return None;
        }
        let e = [z[zi::EPS], z[zi::EPS + 1], z[zi::EPS + 2]];
        let n = (1.0 - (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])).sqrt();
        let wr = [z[zi::W], z[zi::W + 1], z[zi::W + 2]];
        let rate = self.nominal.rate;
        let wd = [rate * p[0][2], rate * p[1][2], rate * p[2][2]];
        let mut f = [0.0; Z_DIM];
        f[zi::EPS] = 0.5 * (n * wr[0] + e[1] * wr[2] - e[2] * wr[1]);
        f[zi::EPS + 1] = 0.5 * (n * wr[1] + e[2] * wr[0] - e[0] * wr[2]);
        f[zi::EPS + 2] = 0.5 * (n * wr[2] + e[0] * wr[1] - e[1] * wr[0]);
        f[zi::W] = r[att::OMEGA] + wr[1] * wd[2] - wr[2] * wd[1];
        f[zi::W + 1] = r[att::OMEGA + 1] + wr[2] * wd[0] - wr[0] * wd[2];
        f[zi::W + 2] = r[att::OMEGA + 2] + wr[0] * wd[1] - wr[1] * wd[0];
        f[zi::WHEEL..zi::XD].copy_from_slice(&r[att::WHEEL..att::XD]);
        f[zi::XD..].copy_from_slice(&r[att::XD..]);
        Some(f)
    }

    /// One exponential step of the attitude part `y` by `s.h` between the contexts `ac0`
    /// (start) and `ac1` (end), with the states at the times of the continuous extension
    /// ([`TruthModel::dense_steps`]) into the step handed to `sample` (those below `s.h`
    /// only). `false`, with `y` unchanged and nothing sampled, when the step must be taken
    /// otherwise (a saturated wheel, or beyond 120° from the desired attitude).
    #[inline(always)]
    pub(super) fn attitude_exponential(
        &self,
        modes: &LoopExponential,
        s: &StepMatrices,
        [ac0, ac1]: [&AttitudeContext; 2],
        y: &mut [f64; ATT_DIM],
        u: &Drive,
        mut sample: impl FnMut(f64, [f64; ATT_DIM]),
    ) -> bool {
        let Some(z0) = self.error_coordinates(ac0, y) else {
            return false;
        };
        let mut z = z0;
        let jd = [
            self.inertia[(0, 0)],
            self.inertia[(1, 1)],
            self.inertia[(2, 2)],
        ];
        let wheels = [z0[zi::WHEEL], z0[zi::WHEEL + 1], z0[zi::WHEEL + 2]];
        let gw = wheel_rate_coupling(&jd, self.js, self.nominal.rate, &wheels, self.inner.enabled);
        let step = etd2rk_step(s, &gw, &mut z, |stage, v| {
            let ac = if stage == 0 { ac0 } else { ac1 };
            let f = self.error_field(ac, v, u)?;
            let mut lz = modes.apply(v);
            for i in 0..3 {
                let w = &v[zi::W..zi::WHEEL];
                lz[zi::WHEEL + i] += gw[i][0] * w[0] + gw[i][1] * w[1] + gw[i][2] * w[2];
            }
            Some(std::array::from_fn(|k| f[k] - lz[k]))
        });
        let Some(step) = step else {
            return false;
        };
        let q_ref = [y[att::Q], y[att::Q + 1], y[att::Q + 2], y[att::Q + 3]];
        let Some(next) = self.attitude_part(ac1, &z, &q_ref) else {
            return false;
        };
        // The dense states, with the desired attitude at their own times.
        let limit = s.h * (1.0 - 1e-9);
        let mut q_prev = q_ref;
        for ds in self.dense_steps().iter().take_while(|ds| ds.step.h < limit) {
            let zt = etd2rk_dense(&ds.step, &gw, &z0, &step, s.h);
            let act = ac0.turned(ds.turn);
            if let Some(yt) = self.attitude_part(&act, &zt, &q_prev) {
                q_prev = [yt[att::Q], yt[att::Q + 1], yt[att::Q + 2], yt[att::Q + 3]];
                sample(ds.step.h, yt);
            }
        }
        *y = next;
        true
    }

    /// The inner loop's linear part, when the exponential integrator can use it.
    pub(super) fn loop_modes(&self) -> Option<&LoopExponential> {
        self.loop_modes.as_deref()
    }

    /// The continuous extension's points within an exponential step.
    pub(super) fn dense_steps(&self) -> &[DenseStep] {
        &self.dense_steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::attitude::AttitudeLoopConfig;
    use crate::linear::expm_balanced;
    use nalgebra::SMatrix;

    fn modes() -> LoopExponential {
        let inner = InnerLoop::new(&AttitudeLoopConfig::default());
        LoopExponential::new(&inner, [7700.0, 7700.0, 4100.0], 5.625).unwrap()
    }

    #[test]
    fn phi_functions_are_continuous_across_the_series_threshold() {
        for x in [
            Complex::new(0.4999999, 0.0),
            Complex::new(-0.5000001, 0.0),
            Complex::new(0.3, 0.3999),
            Complex::new(0.3, 0.4001),
        ] {
            let f = phi(x);
            // φ_k(x) = 1/k! + x φ_{k+1}(x) and φ_0 = exp, whichever branch.
            assert!((f[0] - x.exp()).norm() < 1e-15);
            for (k, fact) in [(0, 1.0), (1, 1.0), (2, 2.0)] {
                let r = f[k] - (Complex::new(1.0 / fact, 0.0) + x * f[k + 1]);
                assert!(r.norm() < 1e-15, "k = {k}, x = {x}: {r}");
            }
        }
        // The series at a small argument against its first terms.
        let x = Complex::new(-1e-3, 2e-4);
        let f = phi(x);
        let p3 = Complex::new(1.0 / 6.0, 0.0) + x / 24.0 + x * x / 120.0 + x * x * x / 720.0;
        assert!((f[3] - p3).norm() < 1e-12);
    }

    #[test]
    fn step_matrices_are_the_exponential_of_the_augmented_matrix() {
        // exp of [[hL_f, hI, 0], [0, 0, I], [0, 0, 0]] with the loop and its wheel row,
        // L_f = [[L, 0], [g, 0]] (5×5), holds e^{hL_f}, h φ_1(hL_f) and h φ_2(hL_f) in its first
        // block row (nalgebra's Padé exponential, independent of the projectors); the wheel
        // rows of those are g h φ_1(hL), g h² φ_2(hL) and g h² φ_3(hL).
        let m = modes();
        for ax in &m.axes {
            for h in [0.7, 5.0, 30.0, 60.0, 300.0] {
                let s = ax.step(h);
                let mut lf = SMatrix::<f64, 5, 5>::zeros();
                lf.fixed_view_mut::<4, 4>(0, 0).copy_from(&ax.l);
                for c in 0..4 {
                    lf[(4, c)] = ax.g[c];
                }
                let i5 = SMatrix::<f64, 5, 5>::identity();
                let mut w = SMatrix::<f64, 15, 15>::zeros();
                w.fixed_view_mut::<5, 5>(0, 0).copy_from(&(lf * h));
                w.fixed_view_mut::<5, 5>(0, 5).copy_from(&(i5 * h));
                w.fixed_view_mut::<5, 5>(5, 10).copy_from(&i5);
                let e = expm_balanced(&w);
                let blk = |k: usize| e.fixed_view::<5, 5>(0, 5 * k).into_owned();
                let (e0, e1, e2) = (blk(0), blk(1), blk(2));
                // Relative to each block's largest entry.
                let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-10 * scale;
                let (s0, s1, s2) = (e0.amax(), e1.amax(), e2.amax());
                for r in 0..4 {
                    for c in 0..4 {
                        assert!(close(s.e[r][c], e0[(r, c)], s0), "h = {h}");
                        assert!(close(s.p1[r][c], e1[(r, c)], s1), "h = {h}");
                        assert!(close(s.p2[r][c], e2[(r, c)], s2), "h = {h}");
                    }
                    assert!(close(s.w1[r], e0[(4, r)], s0), "h = {h}");
                    assert!(close(s.w2[r], e1[(4, r)], s1), "h = {h}");
                    assert!(close(s.w3[r], e2[(4, r)], s2), "h = {h}");
                }
                // The wheel's own entries: 1, h and h/2, as the step uses them.
                assert!(close(e0[(4, 4)], 1.0, 1.0));
                assert!(close(e1[(4, 4)], h, h));
                assert!(close(e2[(4, 4)], 0.5 * h, h));
            }
        }
    }

    #[test]
    fn the_step_is_exact_for_the_linear_loop_with_forcing_linear_in_time() {
        // ż = L z + c0 + (t/h)(c1 − c0) (per axis with the wheels) has the solution
        // e^{hL} z0 + h φ_1 c0 + h φ_2 (c1 − c0) at t = h: one step with N = c0, then c1, is it.
        // Against RK4 with 20 000 steps of the same linear system.
        let m = modes();
        let h = 60.0;
        let s = m.step(h);
        let z0: [f64; Z_DIM] = std::array::from_fn(|k| 1e-4 * ((k as f64) * 0.7).sin());
        let c0: [f64; Z_DIM] = std::array::from_fn(|k| 1e-6 * ((k as f64) * 1.3).cos());
        let c1: [f64; Z_DIM] = std::array::from_fn(|k| 2e-6 * ((k as f64) * 0.4).sin());
        let mut z = z0;
        assert!(
            etd2rk_step(&s, &[[0.0; 3]; 3], &mut z, |stage, _| Some(if stage == 0 {
                c0
            } else {
                c1
            }))
            .is_some()
        );
        let f = |t: f64, y: &[f64; Z_DIM]| -> [f64; Z_DIM] {
            let ly = m.apply(y);
            std::array::from_fn(|k| ly[k] + c0[k] + t / h * (c1[k] - c0[k]))
        };
        let n = 20_000;
        let dt = h / n as f64;
        let mut y = z0;
        for j in 0..n {
            let t = j as f64 * dt;
            let k1 = f(t, &y);
            let k2 = f(
                t + 0.5 * dt,
                &std::array::from_fn(|k| y[k] + 0.5 * dt * k1[k]),
            );
            let k3 = f(
                t + 0.5 * dt,
                &std::array::from_fn(|k| y[k] + 0.5 * dt * k2[k]),
            );
            let k4 = f(t + dt, &std::array::from_fn(|k| y[k] + dt * k3[k]));
            for k in 0..Z_DIM {
                y[k] += dt / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
            }
        }
        for k in 0..Z_DIM {
            assert!(
                (z[k] - y[k]).abs() < 1e-12 * (1.0 + y[k].abs()) + 1e-13 * y[k].abs().max(1e-4),
                "component {k}: {} vs {}",
                z[k],
                y[k]
            );
        }
    }
}

//! The filter's model of what the linear model (eq. 7) misses, derived from the error budget
//! instead of tuned. Three kinds of error, three treatments:
//!
//! 1. **Thruster calibration** (`[uncertainty]`'s thrust magnitude bias and gimbal bias,
//!    drawn once per run): constant, so the filter estimates them. A commanded sub-step input
//!    `ū_i = [sin γ f, cos γ f]` of thruster `i` is delivered to first order as
//!    `ū_i + b_i ū_i + g_i J ū_i`, `J ū = ∂ū/∂γ = [ū₂, −ū₁]`, with the relative magnitude error
//!    `b_i` and the angle error `g_i` (rad). Their effect over a step is linear in them,
//!    `Σ_j M_j D(ū_j) θ`, `θ = [b_1, g_1, …, b_4, g_4]`, with `M_j = e^{A(h − (j+1)δ)} B_δ` the
//!    response at the step's end to sub-step `j` of length `δ`: eight states with the prior
//!    `σ_b²` and `σ_g² = σ_gimbal,bias² + σ_mis²` (the misalignment's in-plane part acts as a
//!    gimbal error) and no process noise.
//! 2. **Per-period thrust noise** (magnitude `σ_n`, angle `σ_gn`, drawn per control period):
//!    white, `Q_thrust = Σ_j M_j Cov(δū_j) M_jᵀ`,
//!    `Cov(δū_i) = σ_n² ū_i ū_iᵀ + σ_gn² J ū_i ū_iᵀ Jᵀ`.
//! 3. **Unmodelled accelerations on the orbit**: the SRP coefficient error `σ_srp |a_srp|`,
//!    the perturbations' gradients times the offset (the forecast evaluates J2, the Moon and
//!    the Sun on the nominal orbit: `(6 J2 μ R²/r̄⁵ + 2 μ_☾/d_☾³ + 2 μ_☉/d_☉³) |δr|`), the
//!    misalignment's out-of-plane part `σ_mis |ā_thrust|` (the mean commanded thrust
//!    acceleration over the last day, which the filter knows), and, for `kalman`, the gravity
//!    the linear model drops, `3 n² |δr|² / r̄` at the station box's RMS offset (the
//!    second-order term of the central field, which `ekf` models instead). They vary at the orbit rate, so they enter as three empirical
//!    acceleration states on δṙ_h, first-order Gauss–Markov with the correlation time
//!    `τ = 1/n` (one radian of orbit) and the steady σ of their sum, the usual device of
//!    orbit determination (Tapley, Schutz & Born, *Statistical Orbit Determination*, 2004,
//!    §4.9).
//!
//! The attitude block (δθ, δω, γ̇, x̂_d) is not predicted: the on-board knowledge (the
//! attitude filter, tachometers, the observer's own state) replaces it at every control step,
//! which is the filter's limit of an unbounded process noise on those states (the linear
//! model does not couple them into the orbit block).

use geokeep_model::linear::{idx, InputVector, LinearModel, MatA, MatB, NU};
use nalgebra::{DMatrix, Matrix2, SMatrix, Vector2};

/// Number of thruster calibration states (a magnitude and an angle per thruster).
pub const N_CAL: usize = NU;

/// What the filter is told about the truth's errors (one-sigma values, SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ProcessNoise {
    /// Relative thrust magnitude bias σ_b (fraction), a calibration state's prior.
    pub thrust_bias_sigma: f64,
    /// Thrust angle bias σ_g (rad), a calibration state's prior.
    pub thrust_angle_bias_sigma_rad: f64,
    /// Relative thrust magnitude noise per period σ_n (fraction).
    pub thrust_noise_sigma: f64,
    /// Thrust angle noise per period σ_gn (rad).
    pub thrust_angle_noise_sigma_rad: f64,
    /// The out-of-plane thrust direction error σ_mis (rad), times the mean commanded thrust
    /// acceleration in the empirical acceleration's σ.
    pub out_of_plane_sigma_rad: f64,
    /// The thrust-independent part of the empirical acceleration's σ (m/s²): the SRP
    /// coefficient error and the perturbations' gradients over the offset from the nominal
    /// orbit, where the forecast evaluates them.
    pub accel_sigma_m_s2: f64,
    /// The central field's second-order term at the station box's RMS offset (m/s²), a
    /// further part of that σ for a filter that does not model it (`kalman`; `ekf` does).
    pub linearisation_sigma_m_s2: f64,
    /// The empirical acceleration's correlation time τ (s; 0: no empirical acceleration).
    pub correlation_time_s: f64,
    /// White acceleration noise on δṙ_h, power spectral density per Hill axis (m²/s³).
    pub accel_psd_m2_s3: [f64; 3],
}

impl ProcessNoise {
    /// The white-acceleration part over one step of `model` (its `dt`), on the orbit block
    /// (Van Loan's exact discretisation; zero elsewhere).
    pub fn acceleration_part(&self, model: &LinearModel) -> MatA {
        const N: usize = 6;
        let a: SMatrix<f64, N, N> = model.a_c.fixed_view::<N, N>(idx::DR, idx::DR).into();
        let mut gqg = SMatrix::<f64, N, N>::zeros();
        for j in 0..3 {
            gqg[(3 + j, 3 + j)] = self.accel_psd_m2_s3[j];
        }
        let h = model.dt;
        let mut m = DMatrix::<f64>::zeros(2 * N, 2 * N);
        m.view_mut((0, 0), (N, N)).copy_from(&(-a * h));
        m.view_mut((0, N), (N, N)).copy_from(&(gqg * h));
        m.view_mut((N, N), (N, N)).copy_from(&(a.transpose() * h));
        let e = m.exp();
        let f12: SMatrix<f64, N, N> = e.fixed_view::<N, N>(0, N).into();
        let f22: SMatrix<f64, N, N> = e.fixed_view::<N, N>(N, N).into();
        let q = f22.transpose() * f12;
        let mut out = MatA::zeros();
        out.fixed_view_mut::<N, N>(idx::DR, idx::DR)
            .copy_from(&(0.5 * (q + q.transpose())));
        out
    }

    /// Adds the per-period thrust noise of one step to `q` (item 2) and returns the
    /// calibration states' effect over the step, `G = Σ_j M_j D(ū_j)` (item 1).
    pub fn thrust_parts(&self, responses: &[MatB], inputs: &[InputVector], q: &mut MatA) -> MatB {
        let (sn2, sg2) = (
            self.thrust_noise_sigma.powi(2),
            self.thrust_angle_noise_sigma_rad.powi(2),
        );
        let mut g = MatB::zeros();
        for (m, u) in responses.iter().zip(inputs) {
            if u.iter().all(|&v| v == 0.0) {
                continue;
            }
            // D(ū): column 2i is ∂u/∂b_i = ū_i, column 2i+1 is ∂u/∂g_i = J ū_i.
            let mut d = SMatrix::<f64, NU, N_CAL>::zeros();
            let mut cov = SMatrix::<f64, NU, NU>::zeros();
            for i in 0..NU / 2 {
                let ui = Vector2::new(u[2 * i], u[2 * i + 1]);
                let ji = Vector2::new(ui.y, -ui.x);
                d.fixed_view_mut::<2, 1>(2 * i, 2 * i).copy_from(&ui);
                d.fixed_view_mut::<2, 1>(2 * i, 2 * i + 1).copy_from(&ji);
                let c: Matrix2<f64> = ui * ui.transpose() * sn2 + ji * ji.transpose() * sg2;
                cov.fixed_view_mut::<2, 2>(2 * i, 2 * i).copy_from(&c);
            }
            g += m * d;
            if sn2 > 0.0 || sg2 > 0.0 {
                *q += m * cov * m.transpose();
            }
        }
        g
    }

    /// The empirical acceleration's steady σ (m/s²) when the thrusters' mean commanded
    /// acceleration magnitude is `thrust_accel` (m/s², item 3); `second_order`: the filter
    /// models the central field's second-order term itself.
    pub fn empirical_sigma(&self, thrust_accel: f64, second_order: bool) -> f64 {
        let lin = if second_order {
            0.0
        } else {
            self.linearisation_sigma_m_s2
        };
        (self.accel_sigma_m_s2.powi(2)
            + lin.powi(2)
            + (self.out_of_plane_sigma_rad * thrust_accel).powi(2))
        .sqrt()
    }
}

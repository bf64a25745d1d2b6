//! The attitude filter of the inner loop: a gyro-propagated multiplicative extended Kalman
//! filter (MEKF) fed by a star tracker and a rate-integrating gyro, sampled every
//! [`AttitudeSensors::period_s`]. Its output, an [`AttitudeKnowledge`], is what the inner loop
//! of the truth runs on over the next interval
//! ([`TruthModel::propagate_with_knowledge`](geokeep_model::truth::TruthModel::propagate_with_knowledge)).
//!
//! # Why an MEKF
//!
//! A complementary filter (the gyro at high frequency, the star tracker at low frequency)
//! would give an attitude of similar quality, but no covariance. The rest of the navigation
//! needs one: the outer filter and the outputs take the attitude and rate covariance that the
//! inner loop's knowledge carries ([`AttitudeFilter::attitude_covariance`],
//! [`AttitudeFilter::rate_covariance`]), and the gyro bias, which dominates the rate error,
//! is estimated with a covariance of its own. The MEKF (Lefferts, Markley & Shuster 1982;
//! Markley & Crassidis 2014, ch. 6) keeps the attitude as a unit quaternion and estimates only
//! a three-parameter attitude error and the bias correction, so the covariance stays 6×6 and
//! well conditioned.
//!
//! - E. J. Lefferts, F. L. Markley, M. D. Shuster, "Kalman filtering for spacecraft attitude
//!   estimation", *Journal of Guidance, Control, and Dynamics* 5(5), 417–429 (1982).
//! - F. L. Markley, J. L. Crassidis, *Fundamentals of Spacecraft Attitude Determination and
//!   Control*, Springer (2014), ch. 6.
//!
//! # Conventions
//!
//! Quaternions are those of the truth (`TruthState::q`): `[ε1, ε2, ε3, η]` of the passive DCM
//! `C_pg` ([`dcm_from_quat`]). The product `a ⊗ b` here is the one with
//! `C(a ⊗ b) = C(a) C(b)`, and `δq(θ)` the quaternion of `exp(−θ^×)`, a rotation by `|θ|`
//! about the body axis `θ / |θ|`. A small rotation `θ` of the body axes is applied on the
//! left: `δq(θ) ⊗ q`.
//!
//! - The estimate is `q̂ = δq(e) ⊗ q`, with `e` the [`AttitudeKnowledge::angle_error`]
//!   (`C_p̂g = exp(−e^×) C_pg`; full rotation vector, body axes).
//! - The filter's error state is Markley & Crassidis's `[δθ, Δb]` with `q = δq(δθ) ⊗ q̂`
//!   (so `δθ = −e`) and `Δb = b − b̂`.
//!
//! # Sensor model
//!
//! - **Gyro**, rate-integrating: over a sample interval of length `T` it outputs the angle
//!   increment `Δθ_m = Δθ + b T + σ_v √T z`, where `Δθ` is the rotation vector of the true
//!   attitude's motion over the interval (`q_now = δq(Δθ) ⊗ q_prev`), `σ_v` the angle random
//!   walk (rad/√s), `z` a standard normal per axis and `b` a constant bias per axis, drawn
//!   once per run from `N(0, σ_b²)`.
//! - **Star tracker**: at each sample, the true attitude rotated by a small angle `ν` about
//!   the body axes, `q_m = δq(ν) ⊗ q`, with independent `ν_i ~ N(0, σ_st,i²)`.
//! - **The rate the inner loop uses** over the next interval is the gyro rate minus the
//!   estimated bias, `ω̂ = ω + (b − b̂) + w`. Its white part `w` is held over the interval as
//!   one draw `N(0, σ_v² / period_s)` per axis: the same integrated angle variance over the
//!   interval, `σ_v² period_s`, as the gyro's white noise. The angle error is held at its
//!   value after the update.
//!
//! # Filter model
//!
//! The filter's gyro model is the sensor model with, in addition, a bias random walk of
//! `σ_u = σ_b / √(1 day)` (rad/s^{3/2}; the truth's bias is constant): a bias specified as
//! `σ_b` is allowed to drift by as much again over a day, a pessimistic bound on a real gyro's
//! bias instability. Without it the bias covariance would shrink as `1 / t` and the filter
//! would stop learning the bias, and follow no drift at all. With it the bias's standard
//! deviation settles near `√(σ_u σ_v)` (the continuous filter's steady state is
//! `P_bb = σ_u √(σ_v² + 2 σ_u σ_st √T)`): 2·10⁻⁸ rad/s (0.004°/h) for the default sensors,
//! a seventh of `σ_b` and a fifth of the held white rate noise. It keeps adapting at a small
//! cost: the attitude's process noise over a minute gains `σ_u² T³ / 3`, 10⁻⁷ of the angle
//! random walk's `σ_v² T`, and the bias covariance it leaves, `P_bb T²`, a few per cent of
//! it. Against the constant bias of the truth the filter is therefore slightly conservative:
//! the mean attitude NEES is 2.87 instead of 3 (3.01 with `σ_u = 0`) for the default sensors.
//!
//! With all sigmas zero the filter is exact: it draws nothing and its knowledge is exactly
//! zero, so that a caller may skip it.

use geokeep_model::attitude::dcm_from_quat;
use geokeep_model::constants::DAY_S;
use geokeep_model::rng::SplitMix64;
use geokeep_model::rotation::skew;
use geokeep_model::truth::AttitudeKnowledge;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// The attitude sensors and their sampling.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeSensors {
    /// One-sigma star tracker noise about each body axis p1, p2, p3 (rad).
    pub star_tracker_sigma_rad: [f64; 3],
    /// Interval between samples of the star tracker and the gyro (s).
    pub period_s: f64,
    /// Gyro angle random walk `σ_v` (rad/√s).
    pub gyro_arw_rad_per_sqrt_s: f64,
    /// One-sigma constant gyro bias per axis `σ_b`, drawn once per run (rad/s).
    pub gyro_bias_sigma_rad_per_s: f64,
}

impl AttitudeSensors {
    /// Whether every sigma is zero (exact knowledge).
    pub fn is_exact(&self) -> bool {
        self.star_tracker_sigma_rad.iter().all(|&s| s == 0.0)
            && self.gyro_arw_rad_per_sqrt_s == 0.0
            && self.gyro_bias_sigma_rad_per_s == 0.0
    }

    /// The filter's bias random walk `σ_u = σ_b / √(1 day)` (rad/s^{3/2}).
    pub fn bias_random_walk(&self) -> f64 {
        self.gyro_bias_sigma_rad_per_s / DAY_S.sqrt()
    }

    /// Standard deviation of the white part of the rate held over one period (rad/s),
    /// `σ_v / √period_s` (zero without angle random walk).
    fn held_rate_sigma(&self) -> f64 {
        if self.gyro_arw_rad_per_sqrt_s == 0.0 {
            0.0
        } else {
            self.gyro_arw_rad_per_sqrt_s / self.period_s.sqrt()
        }
    }
}

/// The multiplicative extended Kalman filter of the attitude and the gyro bias, with the
/// simulated sensors it is fed by (see the module documentation).
#[derive(Debug, Clone)]
pub struct AttitudeFilter {
    /// The sensors.
    sensors: AttitudeSensors,
    /// Every sigma zero: the filter is skipped.
    exact: bool,
    /// The run's true gyro bias `b` (rad/s).
    bias: Vector3<f64>,
    /// The attitude estimate `q̂` (quaternion of `C_p̂g`).
    q_hat: [f64; 4],
    /// The bias estimate `b̂` (rad/s).
    bias_hat: Vector3<f64>,
    /// Covariance of `[δθ, Δb]` (rad², rad²/s, (rad/s)²).
    p: Matrix6<f64>,
    /// The knowledge handed to the inner loop at the last sample (or at the start).
    knowledge: AttitudeKnowledge,
}

impl AttitudeFilter {
    /// Starts at the true attitude `q0` (`C_pg`, vector part first) with the star tracker's
    /// σ² as the attitude covariance and `σ_b²` as the bias covariance, the bias estimate at
    /// zero; draws the run's gyro bias from `rng`, and the white part of the rate held until
    /// the first sample (see [`AttitudeFilter::knowledge`]). With every sigma zero nothing is
    /// drawn.
    pub fn new(sensors: &AttitudeSensors, q0: &[f64; 4], rng: &mut SplitMix64) -> Self {
        let exact = sensors.is_exact();
        let sb = sensors.gyro_bias_sigma_rad_per_s;
        let mut p = Matrix6::zeros();
        for i in 0..3 {
            let s = sensors.star_tracker_sigma_rad[i];
            p[(i, i)] = s * s;
            p[(i + 3, i + 3)] = sb * sb;
        }
        let mut filter = Self {
            sensors: *sensors,
            exact,
            bias: Vector3::zeros(),
            q_hat: normalized(q0),
            bias_hat: Vector3::zeros(),
            p,
            knowledge: AttitudeKnowledge::default(),
        };
        if !exact {
            filter.bias = Vector3::from_fn(|_, _| sb * rng.normal());
            filter.knowledge = filter.knowledge_of(q0, rng);
        }
        filter
    }

    /// One sample at the end of an interval of length `dt` (normally
    /// [`AttitudeSensors::period_s`]): `q_prev` and `q_now` are the true attitudes at its
    /// start and end (the gyro's increment comes from them). Draws the gyro's and the star
    /// tracker's noise from `rng`, propagates the estimate with the gyro, updates it with the
    /// star tracker, and returns the knowledge to hold over the next interval. With every
    /// sigma zero it draws nothing and returns exact knowledge.
    pub fn sample(
        &mut self,
        q_prev: &[f64; 4],
        q_now: &[f64; 4],
        dt: f64,
        rng: &mut SplitMix64,
    ) -> AttitudeKnowledge {
        if self.exact {
            self.q_hat = normalized(q_now);
            return self.knowledge;
        }
        let s = self.sensors;
        // The gyro: the true increment, the bias and the angle random walk over dt.
        let increment = rotation_vector(&quat_mul(q_now, &quat_conj(q_prev)));
        let arw = s.gyro_arw_rad_per_sqrt_s * dt.max(0.0).sqrt();
        let measured = increment + self.bias * dt + Vector3::from_fn(|_, _| arw * rng.normal());
        // The star tracker.
        let nu = Vector3::from_fn(|i, _| s.star_tracker_sigma_rad[i] * rng.normal());
        let q_meas = quat_mul(&small_rotation(&nu), q_now);

        self.propagate(&(measured - self.bias_hat * dt), dt);
        self.update(&q_meas);
        self.knowledge = self.knowledge_of(q_now, rng);
        self.knowledge
    }

    /// The estimate's attitude-error covariance (3×3, rad², body axes): that of `δθ`, and
    /// equally of [`AttitudeKnowledge::angle_error`] `= −δθ`.
    pub fn attitude_covariance(&self) -> Matrix3<f64> {
        self.p.fixed_view::<3, 3>(0, 0).into_owned()
    }

    /// Covariance of the rate error the inner loop sees ((rad/s)², body axes): the bias
    /// estimate's covariance plus the held white part, `σ_v² / period_s` per axis.
    pub fn rate_covariance(&self) -> Matrix3<f64> {
        let w = self.sensors.held_rate_sigma();
        self.p.fixed_view::<3, 3>(3, 3).into_owned() + Matrix3::identity() * (w * w)
    }

    /// The actual knowledge error now, for outputs: the angle from the true attitude to the
    /// estimate at the last sample (or the start) and the rate error held since. This is what
    /// [`AttitudeFilter::sample`] last returned; after [`AttitudeFilter::new`], a zero angle
    /// and the uncorrected bias plus the held white part.
    pub fn knowledge(&self) -> AttitudeKnowledge {
        self.knowledge
    }

    /// Propagates the estimate and the covariance over `dt` with the bias-corrected gyro
    /// increment `phi` (Markley & Crassidis, ch. 6; the transition matrix in its exact form
    /// for a constant rate over the interval).
    fn propagate(&mut self, phi: &Vector3<f64>, dt: f64) {
        self.q_hat = normalized(&quat_mul(&small_rotation(phi), &self.q_hat));
        // δθ(T) = exp(−φ^×) δθ(0) − ∫₀ᵀ exp(−φ^× u / T) du Δb + noise.
        let a = phi.norm();
        let (c1, c2) = if a < 1e-3 {
            let a2 = a * a;
            (0.5 - a2 / 24.0, 1.0 / 6.0 - a2 / 120.0)
        } else {
            ((1.0 - a.cos()) / (a * a), (a - a.sin()) / (a * a * a))
        };
        let px = skew(phi);
        let phi11 = dcm_from_quat(&small_rotation(phi));
        let phi12 = -dt * (Matrix3::identity() - px * c1 + px * px * c2);
        let mut f = Matrix6::identity();
        f.fixed_view_mut::<3, 3>(0, 0).copy_from(&phi11);
        f.fixed_view_mut::<3, 3>(0, 3).copy_from(&phi12);
        // Discrete process noise of the angle random walk and the bias random walk (Markley &
        // Crassidis, ch. 6).
        let sv2 = self.sensors.gyro_arw_rad_per_sqrt_s.powi(2);
        let su2 = self.sensors.bias_random_walk().powi(2);
        let mut q = Matrix6::zeros();
        for i in 0..3 {
            q[(i, i)] = sv2 * dt + su2 * dt.powi(3) / 3.0;
            q[(i, i + 3)] = -su2 * dt * dt / 2.0;
            q[(i + 3, i)] = q[(i, i + 3)];
            q[(i + 3, i + 3)] = su2 * dt;
        }
        self.p = symmetric(&(f * self.p * f.transpose() + q));
    }

    /// The star tracker update with the measured attitude `q_meas`: the innovation is the
    /// rotation vector from the estimate to the measurement (`≈ δθ + ν`, so `H = [I 0]`), the
    /// covariance update Joseph's form, and the correction is folded into the quaternion
    /// multiplicatively and into the bias additively.
    fn update(&mut self, q_meas: &[f64; 4]) {
        let y = rotation_vector(&quat_mul(q_meas, &quat_conj(&self.q_hat)));
        let r = Matrix3::from_diagonal(&Vector3::from(
            self.sensors.star_tracker_sigma_rad.map(|s| s * s),
        ));
        let p_xh = self.p.fixed_view::<6, 3>(0, 0).into_owned();
        let s = self.p.fixed_view::<3, 3>(0, 0) + r;
        let k = p_xh * inverse_psd(&s);
        let dx: Vector6<f64> = k * y;
        let dtheta = Vector3::new(dx[0], dx[1], dx[2]);
        self.q_hat = normalized(&quat_mul(&small_rotation(&dtheta), &self.q_hat));
        self.bias_hat += Vector3::new(dx[3], dx[4], dx[5]);
        let mut kh = Matrix6::zeros();
        kh.fixed_view_mut::<6, 3>(0, 0).copy_from(&k);
        let i_kh = Matrix6::identity() - kh;
        self.p = symmetric(&(i_kh * self.p * i_kh.transpose() + k * r * k.transpose()));
    }

    /// The knowledge of the current estimate against the true attitude `q`, with a fresh
    /// draw of the held white part of the rate.
    fn knowledge_of(&self, q: &[f64; 4], rng: &mut SplitMix64) -> AttitudeKnowledge {
        let w = self.sensors.held_rate_sigma();
        AttitudeKnowledge {
            angle_error: rotation_vector(&quat_mul(&self.q_hat, &quat_conj(q))),
            rate_error: self.bias - self.bias_hat + Vector3::from_fn(|_, _| w * rng.normal()),
        }
    }
}

/// `a ⊗ b` with `C(a ⊗ b) = C(a) C(b)` (vector part first).
fn quat_mul(a: &[f64; 4], b: &[f64; 4]) -> [f64; 4] {
    let (ea, na) = (Vector3::new(a[0], a[1], a[2]), a[3]);
    let (eb, nb) = (Vector3::new(b[0], b[1], b[2]), b[3]);
    let e = eb * na + ea * nb - ea.cross(&eb);
    [e.x, e.y, e.z, na * nb - ea.dot(&eb)]
}

/// The inverse rotation.
fn quat_conj(q: &[f64; 4]) -> [f64; 4] {
    [-q[0], -q[1], -q[2], q[3]]
}

/// `q / |q|`.
fn normalized(q: &[f64; 4]) -> [f64; 4] {
    let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.map(|v| v / n)
}

/// `δq(θ)`, the quaternion of `exp(−θ^×)`.
fn small_rotation(theta: &Vector3<f64>) -> [f64; 4] {
    let a = theta.norm();
    if a == 0.0 {
        return [0.0, 0.0, 0.0, 1.0];
    }
    let (s, c) = (0.5 * a).sin_cos();
    let e = theta * (s / a);
    [e.x, e.y, e.z, c]
}

/// The rotation vector `θ` of `q = ±δq(θ)`, `|θ| ≤ π`.
fn rotation_vector(q: &[f64; 4]) -> Vector3<f64> {
    let (mut e, mut n) = (Vector3::new(q[0], q[1], q[2]), q[3]);
    if n < 0.0 {
        e = -e;
        n = -n;
    }
    let s = e.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    e * (2.0 * s.atan2(n) / s)
}

/// `(M + Mᵀ) / 2`.
fn symmetric(m: &Matrix6<f64>) -> Matrix6<f64> {
    (m + m.transpose()) * 0.5
}

/// The inverse of a symmetric positive semi-definite 3×3 matrix, or its pseudo-inverse when it
/// is singular (a zero star tracker sigma on an axis whose attitude the filter already knows
/// exactly): no division by zero.
fn inverse_psd(s: &Matrix3<f64>) -> Matrix3<f64> {
    if let Some(c) = s.cholesky() {
        return c.inverse();
    }
    let eig = s.symmetric_eigen();
    let top = eig.eigenvalues.amax();
    let mut inv = Matrix3::zeros();
    for i in 0..3 {
        let l = eig.eigenvalues[i];
        if l > 1e-12 * top && l > 0.0 {
            let v = eig.eigenvectors.column(i);
            inv += v * v.transpose() / l;
        }
    }
    inv
}

#[cfg(test)]
mod tests {
    use super::*;
    use geokeep_model::attitude::quat_from_dcm;
    use geokeep_model::rotation::{c1, c2, c3};

    /// `exp(−θ^×)`.
    fn expm(theta: &Vector3<f64>) -> Matrix3<f64> {
        nalgebra::Rotation3::from_scaled_axis(-theta).into_inner()
    }

    #[test]
    fn the_quaternion_algebra_is_that_of_the_passive_dcms() {
        let a = quat_from_dcm(&(c1(0.3) * c2(-1.1) * c3(2.5)));
        let b = quat_from_dcm(&(c3(0.7) * c1(0.2)));
        let ab = dcm_from_quat(&quat_mul(&a, &b));
        assert!((ab - dcm_from_quat(&a) * dcm_from_quat(&b)).norm() < 1e-14);
        let id = dcm_from_quat(&quat_mul(&a, &quat_conj(&a)));
        assert!((id - Matrix3::identity()).norm() < 1e-14);
        for theta in [
            Vector3::new(1e-4, -2e-4, 3e-5),
            Vector3::new(0.5, 1.0, -2.0),
            Vector3::new(0.0, 0.0, 3.0),
        ] {
            let dq = small_rotation(&theta);
            assert!((dcm_from_quat(&dq) - expm(&theta)).norm() < 1e-14);
            assert!((rotation_vector(&dq) - theta).norm() < 1e-14 * (1.0 + theta.norm()));
            // The sign of the quaternion does not matter.
            let minus = dq.map(|v| -v);
            assert!((rotation_vector(&minus) - theta).norm() < 1e-14 * (1.0 + theta.norm()));
        }
        assert_eq!(rotation_vector(&[0.0, 0.0, 0.0, 1.0]), Vector3::zeros());
    }

    /// The default sensors of the navigation: 0.001°, 0.001°, 0.003° star tracker sampled
    /// once a minute, 0.003°/√h angle random walk, 0.03°/h bias.
    fn sensors() -> AttitudeSensors {
        AttitudeSensors {
            star_tracker_sigma_rad: [0.001, 0.001, 0.003].map(f64::to_radians),
            period_s: 60.0,
            gyro_arw_rad_per_sqrt_s: 0.003_f64.to_radians() / 60.0,
            gyro_bias_sigma_rad_per_s: 0.03_f64.to_radians() / 3600.0,
        }
    }

    /// The true attitude at `t`: a constant orbit rate about p2 with a small wobble on top,
    /// `C(t) = exp(−w(t)^×) exp(−ω₀ t^×) C₀`, `w(t)` sinusoidal.
    fn truth(t: f64) -> [f64; 4] {
        let n = 7.292e-5;
        let q0 = quat_from_dcm(&(c1(0.4) * c2(-0.3) * c3(1.2)));
        let spin = small_rotation(&Vector3::new(0.0, n * t, 0.0));
        let (s1, s2) = (
            (t * 2.0 * std::f64::consts::PI / 1800.0).sin(),
            (t / 5000.0).cos(),
        );
        let wobble = small_rotation(&Vector3::new(1e-4 * s1, 5e-5 * s2, 2e-4 * s1 * s2));
        quat_mul(&wobble, &quat_mul(&spin, &q0))
    }

    /// The knowledge, attitude covariance and rate covariance after every sample.
    type Trace = Vec<(AttitudeKnowledge, Matrix3<f64>, Matrix3<f64>)>;

    /// Runs the filter over `n` samples of the true attitude of [`truth`], returning it and the
    /// knowledge after every sample.
    fn run(s: &AttitudeSensors, seed: u64, n: usize) -> (AttitudeFilter, Trace) {
        let mut rng = SplitMix64::new(seed);
        let mut f = AttitudeFilter::new(s, &truth(0.0), &mut rng);
        let out = (1..=n)
            .map(|k| {
                let (t0, t1) = ((k - 1) as f64 * s.period_s, k as f64 * s.period_s);
                let kn = f.sample(&truth(t0), &truth(t1), t1 - t0, &mut rng);
                assert_eq!(kn, f.knowledge());
                (kn, f.attitude_covariance(), f.rate_covariance())
            })
            .collect();
        (f, out)
    }

    #[test]
    fn the_filter_is_consistent_converges_on_the_bias_and_beats_the_star_tracker() {
        let s = sensors();
        let n = 2000;
        let (f, out) = run(&s, 2024, n);
        // NEES of the 3-dof attitude error after each update. A consistent filter gives a
        // mean of 3; the errors of successive samples are correlated over a few samples, so
        // that the mean of 2000 spreads by σ ≈ 0.1 between seeds (2.87 ± 0.10 over 300 seeds,
        // the bias random walk of the filter model making it slightly conservative; 3.01 ±
        // 0.12 without it). [2.4, 3.6] is ±6σ around 3: it catches a covariance off by a
        // quarter (a wrong noise model, a sign error in Φ₁₂ or in the reset), not the draw.
        let mut nees = 0.0;
        let mut sumsq = Vector3::zeros();
        let mut rate_nis = 0.0;
        for (k, p, pr) in &out {
            let e = k.angle_error;
            nees += e.dot(&(p.try_inverse().unwrap() * e));
            sumsq += e.component_mul(&e);
            rate_nis += k
                .rate_error
                .dot(&(pr.try_inverse().unwrap() * k.rate_error));
        }
        let nees = nees / n as f64;
        let rms = (sumsq / n as f64).map(f64::sqrt);
        assert!((2.4..=3.6).contains(&nees), "mean NEES {nees}");
        // The rate error is dominated by its independent held white part: consistent too.
        let rate_nis = rate_nis / n as f64;
        assert!((2.7..=3.3).contains(&rate_nis), "mean rate NEES {rate_nis}");
        // Better than one star tracker reading on every axis (the gyro carries the attitude
        // between them).
        for i in 0..3 {
            assert!(
                rms[i] < 0.8 * s.star_tracker_sigma_rad[i],
                "axis {i}: RMS {} rad vs σ_st {}",
                rms[i],
                s.star_tracker_sigma_rad[i]
            );
        }
        // The bias: within 3σ of its estimate, which has settled at √(σ_u σ_v), a seventh of
        // σ_b.
        for i in 0..3 {
            let sigma = f.p[(i + 3, i + 3)].sqrt();
            let err = f.bias[i] - f.bias_hat[i];
            assert!(err.abs() < 3.0 * sigma, "axis {i}: {err} vs σ {sigma}");
            assert!(
                sigma < 0.2 * s.gyro_bias_sigma_rad_per_s,
                "axis {i}: σ {sigma}"
            );
        }
        assert!(f.bias.norm() > 0.0);
    }

    #[test]
    fn the_angle_error_follows_the_truths_knowledge_convention() {
        let s = sensors();
        let mut rng = SplitMix64::new(5);
        let mut f = AttitudeFilter::new(&s, &truth(0.0), &mut rng);
        for k in 1..=50 {
            let (t0, t1) = ((k - 1) as f64 * 60.0, k as f64 * 60.0);
            let kn = f.sample(&truth(t0), &truth(t1), 60.0, &mut rng);
            // C_p̂g = exp(−e^×) C_pg, the rotation the truth applies for the inner loop.
            let c_true = dcm_from_quat(&truth(t1));
            let c_hat = dcm_from_quat(&f.q_hat);
            assert!((c_hat - kn.attitude_rotation() * c_true).norm() < 1e-14);
            assert!((c_hat - expm(&kn.angle_error) * c_true).norm() < 1e-14);
            assert!(kn.angle_error.norm() > 0.0);
        }
    }

    #[test]
    fn zero_sigmas_give_exact_knowledge_and_draw_nothing() {
        let s = AttitudeSensors {
            star_tracker_sigma_rad: [0.0; 3],
            period_s: 60.0,
            gyro_arw_rad_per_sqrt_s: 0.0,
            gyro_bias_sigma_rad_per_s: 0.0,
        };
        let (f, out) = run(&s, 9, 100);
        for (k, p, pr) in &out {
            assert_eq!(*k, AttitudeKnowledge::default());
            assert!(k.is_exact());
            assert_eq!(*p, Matrix3::zeros());
            assert_eq!(*pr, Matrix3::zeros());
        }
        assert_eq!(f.knowledge(), AttitudeKnowledge::default());
        // The stream is untouched.
        let mut rng = SplitMix64::new(9);
        let mut g = AttitudeFilter::new(&s, &truth(0.0), &mut rng);
        g.sample(&truth(0.0), &truth(60.0), 60.0, &mut rng);
        assert_eq!(rng.next_u64(), SplitMix64::new(9).next_u64());
    }

    #[test]
    fn some_zero_sigmas_stay_finite() {
        let full = sensors();
        let cases = [
            // A perfect star tracker about p1 and p2 with a perfect gyro: the attitude about
            // those axes is known exactly, the innovation covariance singular there.
            AttitudeSensors {
                star_tracker_sigma_rad: [0.0, 0.0, 1e-5],
                gyro_arw_rad_per_sqrt_s: 0.0,
                gyro_bias_sigma_rad_per_s: 0.0,
                ..full
            },
            AttitudeSensors {
                star_tracker_sigma_rad: [0.0; 3],
                ..full
            },
            AttitudeSensors {
                gyro_arw_rad_per_sqrt_s: 0.0,
                gyro_bias_sigma_rad_per_s: 0.0,
                ..full
            },
            AttitudeSensors {
                gyro_bias_sigma_rad_per_s: 0.0,
                ..full
            },
        ];
        for s in cases {
            let (f, out) = run(&s, 3, 200);
            for (k, p, pr) in &out {
                assert!(k
                    .angle_error
                    .iter()
                    .chain(&k.rate_error)
                    .all(|v| v.is_finite()));
                assert!(p.iter().chain(pr.iter()).all(|v| v.is_finite()));
                assert!(k.angle_error.norm() < 1e-3, "{s:?}: {k:?}");
            }
            assert!(f.p.iter().all(|v| v.is_finite()), "{s:?}");
        }
    }

    #[test]
    fn the_same_seed_gives_the_same_knowledge() {
        let s = sensors();
        let bits = |seed| {
            run(&s, seed, 300)
                .1
                .iter()
                .flat_map(|(k, _, _)| {
                    k.angle_error
                        .iter()
                        .chain(&k.rate_error)
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>()
                })
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(17), bits(17));
        assert_ne!(bits(17), bits(18));
    }
}

//! Shared helpers of the quantizer tests: a deterministic RNG, the paper's geometry, random
//! commands and the schedule invariants every quantizer must keep.
#![allow(dead_code)]

use geokeep_model::linear::InputVector;
use geokeep_model::spacecraft::{Geometry, SpacecraftConfig, N_THRUSTERS};
use geokeep_quantizers::FiringSchedule;

/// The paper's control period (s).
pub const DT: f64 = 3600.0;

/// The deterministic generator of the controllers' QP test helpers.
pub use geokeep_model::rng::SplitMix64;

/// The paper's spacecraft geometry.
pub fn geometry() -> Geometry {
    Geometry::new(&SpacecraftConfig::default())
}

/// A command in the QP's box `0 ≤ u ≤ scale · f_max`, each thruster off with probability
/// `p_off`.
pub fn random_command(rng: &mut SplitMix64, f_max: f64, scale: f64, p_off: f64) -> InputVector {
    let mut u = InputVector::zeros();
    for i in 0..N_THRUSTERS {
        if rng.uniform() < p_off {
            continue;
        }
        u[2 * i] = rng.uniform() * scale * f_max;
        u[2 * i + 1] = rng.uniform() * scale * f_max;
    }
    u
}

/// `u_i = m [sin γ, cos γ]`.
pub fn set_thruster(u: &mut InputVector, i: usize, m: f64, gamma: f64) {
    u[2 * i] = m * gamma.sin();
    u[2 * i + 1] = m * gamma.cos();
}

/// The command limited to `‖u_i‖ ≤ f_max`.
pub fn limited(u: &InputVector, f_max: f64) -> InputVector {
    let mut out = *u;
    for i in 0..N_THRUSTERS {
        let m = (u[2 * i].powi(2) + u[2 * i + 1].powi(2)).sqrt();
        if m > f_max {
            out[2 * i] *= f_max / m;
            out[2 * i + 1] *= f_max / m;
        }
    }
    out
}

/// Invariants of every schedule: the period, firings inside it, non-negative on-times no
/// longer than the period, ordered switch-on times, finite angles and positive thrust.
pub fn check_schedule(s: &FiringSchedule, t0: f64, dt: f64, f_max: f64) {
    let tol = 1e-9 * (1.0 + t0.abs() + dt);
    assert_eq!(s.t0, t0);
    assert_eq!(s.dt, dt);
    for f in &s.firings {
        assert!(f.thruster < N_THRUSTERS, "{f:?}");
        assert!(
            f.t_on >= t0 - tol && f.t_off <= t0 + dt + tol,
            "{f:?} outside [{t0}, {}]",
            t0 + dt
        );
        assert!(f.t_off >= f.t_on, "{f:?}");
        assert!(f.gamma.is_finite(), "{f:?}");
        assert!(f.thrust > 0.0 && f.thrust <= f_max * (1.0 + 1e-12), "{f:?}");
    }
    for w in s.firings.windows(2) {
        assert!(w[0].t_on <= w[1].t_on, "not ordered: {w:?}");
    }
    for t in s.on_time() {
        assert!((-tol..=dt + tol).contains(&t), "on-time {t}");
    }
}

/// Component-wise maximum absolute difference.
pub fn max_abs_diff(a: &InputVector, b: &InputVector) -> f64 {
    (a - b).amax()
}

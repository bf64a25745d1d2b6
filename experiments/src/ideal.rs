//! The ideal out-of-plane Δv of a run: what north-south keeping would cost if every correction
//! were an impulse that undoes the free inclination drift exactly.
//!
//! The truth is propagated with the thrusters off from the run's initial state and epoch; the
//! change of the inclination vector `(i_x, i_y) = i (cos Ω, sin Ω)` (over the true equator of
//! date with `perturbations.earth_of_date`) over the scored span,
//! `|Δ(i_x, i_y)|`, is the drift that north-south keeping has to undo, and times the orbital
//! speed `n r̄` (3074.7 m/s) it is the least out-of-plane Δv that can do so. Scaled to a Julian
//! year like every Δv figure, its ratio to a run's net out-of-plane Δv is the run's
//! out-of-plane efficiency ([`crate::summary::DeltaVSplit`]).
//!
//! The drift depends on the truth (epoch, perturbations, spacecraft, initial state) and the
//! span, not on the controller or the quantizer: it is computed once per distinct truth and
//! span in a process and kept ([`free_drift`]), so that the cells of a grid or the cases of a
//! reproduction that share an epoch share one thrusters-off propagation.

use crate::config::Config;
use crate::scenario::Scenario;
pub use crate::summary::FreeDrift;
use geokeep_model::constants::DAY_S;
use geokeep_model::truth::TruthState;
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

pub use geokeep_model::constants::geo_speed as orbital_speed;

/// The inclination vector `i (cos Ω, sin Ω)` of the osculating orbit of `x` (rad), in the
/// scenario's inertial frame (mean equator and equinox of the epoch).
pub fn inclination_vector(x: &TruthState) -> [f64; 2] {
    inclination_vector_of(&x.r().cross(&x.v()))
}

/// The inclination vector of `x` at `t` over the equator `sc`'s station is kept in: the
/// scenario frame's, or with `perturbations.earth_of_date` the true equator of date.
pub fn inclination_vector_at(sc: &Scenario, t: f64, x: &TruthState) -> [f64; 2] {
    let h = x.r().cross(&x.v());
    match sc.truth.nominal.of_date_at(t) {
        None => inclination_vector_of(&h),
        Some(e) => inclination_vector_of(&(e * h)),
    }
}

/// The inclination vector of an orbit with angular momentum `h` (any length).
fn inclination_vector_of(h: &nalgebra::Vector3<f64>) -> [f64; 2] {
    let h = h / h.norm();
    // ĥ = (sin i sin Ω, −sin i cos Ω, cos i).
    let sin_i = h.x.hypot(h.y);
    let i = sin_i.atan2(h.z);
    let scale = if sin_i > 0.0 { i / sin_i } else { 1.0 };
    [-h.y * scale, h.x * scale]
}

/// The free drift of `sc`'s truth over `[t_score, t_end]` (s), the thrusters off from the
/// configured initial state at t = 0: the orbit alone, which with the thrusters off is the
/// truth's orbit bit for bit ([`geokeep_model::truth::TruthModel::propagate_orbit_free`]).
/// Not cached; see [`free_drift`].
pub fn propagate_free_drift(sc: &Scenario, t_score: f64, t_end: f64) -> FreeDrift {
    let mut x = sc.initial_state();
    sc.truth.propagate_orbit_free(&mut x, 0.0, t_score);
    let i0 = inclination_vector_at(sc, t_score, &x);
    sc.truth.propagate_orbit_free(&mut x, t_score, t_end);
    let i1 = inclination_vector_at(sc, t_end, &x);
    FreeDrift {
        inclination_change_rad: (i1[0] - i0[0]).hypot(i1[1] - i0[1]),
        scored_days: (t_end - t_score) / DAY_S,
    }
}

/// What the free drift depends on: the configuration without the parts that only act through
/// the thrusters (controller, quantizer, windows, faults, the thrust-torque feed-forward), and
/// the scored span.
fn key(cfg: &Config, t_score: f64, t_end: f64) -> String {
    let mut c = cfg.clone();
    c.controller = Default::default();
    c.quantizer = Default::default();
    c.windows = Default::default();
    c.faults = Default::default();
    c.attitude_loop.thrust_torque_feedforward = false;
    let digest = Sha256::digest(
        format!(
            "{}\n{:?} {:?}",
            c.to_toml(),
            t_score.to_bits(),
            t_end.to_bits()
        )
        .as_bytes(),
    );
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

type Cache = Mutex<HashMap<String, Arc<OnceLock<FreeDrift>>>>;

/// [`propagate_free_drift`], computed once per distinct truth and span in this process: runs
/// that differ only in their controller or quantizer share it. Deterministic: the value does
/// not depend on which run computed it.
pub fn free_drift(sc: &Scenario, t_score: f64, t_end: f64) -> FreeDrift {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let slot = {
        let mut map = CACHE
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        map.entry(key(&sc.config, t_score, t_end))
            .or_default()
            .clone()
    };
    // Runs of the same truth wait for the first one's propagation instead of repeating it.
    *slot.get_or_init(|| propagate_free_drift(sc, t_score, t_end))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_key_ignores_the_controller_and_not_the_epoch() {
        let base = Config::default();
        let mut other = base.clone();
        other.controller.weights.r_thrust = 1.0;
        other.quantizer.kind = geokeep_quantizers::QuantizerKind::Continuous;
        other.attitude_loop.thrust_torque_feedforward = true;
        assert_eq!(key(&base, 1.0, 2.0), key(&other, 1.0, 2.0));
        other.scenario.epoch_utc = "2021-01-01T00:00:00Z".into();
        assert_ne!(key(&base, 1.0, 2.0), key(&other, 1.0, 2.0));
        assert_ne!(key(&base, 1.0, 2.0), key(&base, 1.0, 3.0));
    }

    #[test]
    fn orbital_speed_is_the_geostationary_one() {
        assert!(
            (orbital_speed() - 3074.7).abs() < 0.1,
            "{}",
            orbital_speed()
        );
    }
}

//! Invariants of the truth integrator with perturbations and control off.

use crate::common;
use common::*;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{orbital_angular_momentum, orbital_energy, InitialStateConfig};

#[test]
fn two_body_energy_momentum_and_quaternion_norm_are_conserved() {
    let m = model(
        "2017-01-01T00:00:00Z",
        10.0,
        PerturbationConfig::none(),
        loop_off(),
        5.0,
    );
    let init = InitialStateConfig {
        j2_equilibrium: false,
        // A slightly eccentric, inclined orbit and a tumbling body exercise every term.
        velocity_offset_hill_m_s: [1.0, -2.0, 3.0],
        attitude_error_deg: [5.0, -3.0, 10.0],
        rate_error_rad_s: [1e-3, -2e-3, 5e-4],
        ..Default::default()
    };
    let mut x = m.initial_state(&init);
    let e0 = orbital_energy(&x);
    let h0 = orbital_angular_momentum(&x);
    let mut worst_q: f64 = 0.0;
    m.propagate(&mut x, 0.0, 10.0 * DAY, &[], |_, s| {
        worst_q = worst_q.max((s.quat_norm() - 1.0).abs());
    });
    let de = ((orbital_energy(&x) - e0) / e0).abs();
    let dh = (orbital_angular_momentum(&x) - h0).norm() / h0.norm();
    eprintln!("energy drift {de:e}, momentum drift {dh:e}, |q|-1 {worst_q:e}");
    assert!(de < 1e-9, "energy drift {de:e}");
    assert!(dh < 1e-9, "angular momentum drift {dh:e}");
    assert!(worst_q < 1e-12, "quaternion norm error {worst_q:e}");
}

#[test]
fn rigid_body_angular_momentum_is_conserved_without_torques() {
    // Inertial angular momentum of body + wheels, C_pgᵀ (J ω + J_s γ̇), with the wheels idle.
    // Wheels at 10 rad/s make a fast nutation: a 1 s step resolves it.
    let m = model(
        "2017-01-01T00:00:00Z",
        2.0,
        PerturbationConfig::none(),
        loop_off(),
        1.0,
    );
    let init = InitialStateConfig {
        j2_equilibrium: false,
        rate_error_rad_s: [2e-3, -1e-3, 3e-3],
        wheel_speed_rad_s: [10.0, -5.0, 2.0],
        ..Default::default()
    };
    let mut x = m.initial_state(&init);
    let hg = |s: &geokeep_model::truth::TruthState| {
        s.c_pg().transpose() * (m.inertia * s.omega() + m.js * s.wheels())
    };
    let h0 = hg(&x);
    m.propagate(&mut x, 0.0, 2.0 * DAY, &[], |_, _| {});
    let dh = (hg(&x) - h0).norm() / h0.norm();
    eprintln!("body angular momentum drift {dh:e}");
    assert!(dh < 1e-9, "{dh:e}");
}

#[test]
fn steps_land_on_switch_times() {
    use geokeep_model::truth::Firing;
    let m = model(
        "2017-01-01T00:00:00Z",
        1.0,
        PerturbationConfig::none(),
        loop_off(),
        5.0,
    );
    let mut x = m.initial_state(&InitialStateConfig::default());
    let f = Firing {
        thruster: 0,
        t_on: 12.34,
        t_off: 40.0,
        gamma: m.geometry.gamma_nominal[0],
        thrust: 0.1,
    };
    let mut times = vec![];
    m.propagate(&mut x, 0.0, 60.0, &[f], |t, _| times.push(t));
    assert!(times.iter().any(|&t| (t - 12.34).abs() < 1e-12));
    assert!(times.iter().any(|&t| (t - 40.0).abs() < 1e-12));
    assert!(times.windows(2).all(|w| w[1] - w[0] <= 5.0 + 1e-12));
    // The impulse was delivered: Δv ≈ f Δt / m along the thrust direction.
    let mut y = m.initial_state(&InitialStateConfig::default());
    m.propagate(&mut y, 0.0, 60.0, &[], |_, _| {});
    let dv = (x.v() - y.v()).norm();
    let expect = 0.1 * (40.0 - 12.34) / m.mass;
    assert!((dv - expect).abs() < 1e-3 * expect, "{dv} vs {expect}");
}

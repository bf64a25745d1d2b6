//! Thruster geometry (paper eq. 2–4, §III-D): derived cant and nominal gimbal angles.

use geokeep_model::rotation::{c1, c3};
use geokeep_model::spacecraft::{Geometry, SpacecraftConfig};
use nalgebra::Vector3;

#[test]
fn nominal_angles_match_the_paper() {
    let g = Geometry::new(&SpacecraftConfig::default());
    for i in 0..4 {
        let gamma = g.gamma_nominal[i].to_degrees();
        let delta = g.cant[i].to_degrees();
        assert!((gamma - 40.14).abs() < 0.01, "γ̄_{} = {gamma}", i + 1);
        assert!((delta.abs() - 18.43).abs() < 0.01, "δ_{} = {delta}", i + 1);
        assert!(
            (g.nssk_factor(i) - 1.3789).abs() < 0.001,
            "{}",
            g.nssk_factor(i)
        );
    }
    // Thrusters 1 and 2 (and 3 and 4) are canted in opposite senses.
    assert!(g.cant[0] * g.cant[1] < 0.0 && g.cant[2] * g.cant[3] < 0.0);
}

#[test]
fn nominal_thrust_passes_through_the_centre_of_mass() {
    let g = Geometry::new(&SpacecraftConfig::default());
    for i in 0..4 {
        let f = g.force(i, 0.1, g.gamma_nominal[i]);
        assert!((f.norm() - 0.1).abs() < 1e-15);
        assert!(g.torque(i, 0.1, g.gamma_nominal[i]).norm() < 1e-15);
        // Pointing from the thruster to the CoM: anti-parallel to the thruster position.
        assert!(f.normalize().dot(&(-g.points[i].normalize())) > 1.0 - 1e-14);
    }
    // North thrusters push south, south thrusters push north (NSSK), both toward nadir.
    assert!(g.force(0, 0.1, g.gamma_nominal[0]).z < 0.0);
    assert!(g.force(2, 0.1, g.gamma_nominal[2]).z > 0.0);
    assert!(g.force(0, 0.1, g.gamma_nominal[0]).x > 0.0);
}

#[test]
fn off_nominal_torque_matches_a_hand_computation() {
    // Thruster 1 at γ = 30°: by hand, r_p^{q1 c} = [−2, 0, 0.75] + C3(π)ᵀ [0, 0.75, 1.5]
    // = [−2, −0.75, 2.25]; f_p = C_1pᵀ f_1^1 with C_1p = C1(δ_1) C3(π), δ_1 = −atan(1/3),
    // f_1^1 = −0.1 [sin 30°, 0, cos 30°].
    let g = Geometry::new(&SpacecraftConfig::default());
    let gamma = 30f64.to_radians();
    let d1 = -(1.0f64 / 3.0).atan();
    let c_1p = c1(d1) * c3(std::f64::consts::PI);
    let f_i = -0.1 * Vector3::new(gamma.sin(), 0.0, gamma.cos());
    let f_p = c_1p.transpose() * f_i;
    let r = Vector3::new(-2.0, -0.75, 2.25);
    let tau = r.cross(&f_p);
    // Expand by hand: f_p = 0.1 [sin γ, −sin δ cos γ·(−1)… ] — compare numerically with the
    // explicit closed form below, and both with the library.
    let (sg, cg) = gamma.sin_cos();
    let (sd, cd) = d1.sin_cos();
    let f_closed = 0.1 * Vector3::new(sg, -sd * cg, -cd * cg);
    assert!((f_closed - f_p).norm() < 1e-15);
    assert!((g.points[0] - r).norm() < 1e-15);
    assert!((g.force(0, 0.1, gamma) - f_p).norm() < 1e-15);
    assert!((g.torque(0, 0.1, gamma) - tau).norm() < 1e-15);
    // The torque is non-zero and mostly about p2 (pitch) for a γ change.
    assert!(tau.norm() > 1e-3 && tau.y.abs() > tau.x.abs());
}

#[test]
fn input_matrices_reproduce_the_force_and_torque() {
    let g = Geometry::new(&SpacecraftConfig::default());
    for i in 0..4 {
        let gamma: f64 = 0.5;
        let u = nalgebra::Vector2::new(gamma.sin() * 0.07, gamma.cos() * 0.07);
        assert!((g.b_force[i] * u - g.force(i, 0.07, gamma)).norm() < 1e-15);
        assert!((g.b_torque[i] * u - g.torque(i, 0.07, gamma)).norm() < 1e-15);
    }
}

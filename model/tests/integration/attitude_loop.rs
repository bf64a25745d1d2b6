//! The inner-loop attitude controller and observer (paper §III-A) with the SRP torque on.

use crate::common;
use common::*;
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{Firing, InitialStateConfig, TruthModel, TruthState};
use nalgebra::Vector3;

struct Run {
    t_settle: f64,
    worst_after_1h_deg: f64,
    observer_rel_err: f64,
    momentum_balance_rel_err: f64,
    torque_impulse: f64,
    max_wheel: f64,
}

fn run(att: AttitudeLoopConfig, days: f64) -> Run {
    let m = model(
        "2017-01-01T00:00:00Z",
        days,
        PerturbationConfig::default(),
        att,
        5.0,
    );
    let init = InitialStateConfig {
        j2_equilibrium: false,
        attitude_error_deg: [0.1, -0.1, 0.1],
        ..Default::default()
    };
    let mut x = m.initial_state(&init);
    let h_g = |m: &TruthModel, s: &TruthState| {
        s.c_pg().transpose() * (m.inertia * s.omega() + m.js * s.wheels())
    };
    let h0 = h_g(&m, &x);
    let mut impulse = Vector3::zeros();
    let mut t_prev = 0.0;
    let mut tau_prev = x.c_pg().transpose() * m.srp_torque(0.0, &x);
    let mut r = Run {
        t_settle: f64::NAN,
        worst_after_1h_deg: 0.0,
        observer_rel_err: 0.0,
        momentum_balance_rel_err: 0.0,
        torque_impulse: 0.0,
        max_wheel: 0.0,
    };
    let (mut err2, mut tau2) = (0.0, 0.0);
    m.propagate(&mut x, 0.0, days * DAY, &[], |t, s| {
        let e = m.observables(t, s).att_err.amax().to_degrees();
        if r.t_settle.is_nan() && e < 0.001 {
            r.t_settle = t;
        }
        if t > 3600.0 {
            r.worst_after_1h_deg = r.worst_after_1h_deg.max(e);
        }
        r.max_wheel = r.max_wheel.max(s.wheels().amax());
        let tau_p = m.srp_torque(t, s);
        let tau_g = s.c_pg().transpose() * tau_p;
        impulse += 0.5 * (t - t_prev) * (tau_g + tau_prev);
        (t_prev, tau_prev) = (t, tau_g);
        // Observer tracking after two days (its model has a 1000 s time constant).
        if t > 2.0 * DAY {
            let tau_hat = m.inner.c_d * s.xd();
            err2 += (tau_hat - tau_p).norm_squared();
            tau2 += tau_p.norm_squared();
        }
    });
    r.observer_rel_err = (err2 / tau2).sqrt();
    r.torque_impulse = impulse.norm();
    r.momentum_balance_rel_err = (h_g(&m, &x) - h0 - impulse).norm() / impulse.norm();
    r
}

#[test]
fn paper_loop_converges_from_a_tenth_of_a_degree_and_stores_only_the_srp_impulse() {
    let days = 10.0;
    let r = run(AttitudeLoopConfig::default(), days);
    eprintln!(
        "paper gains: settled below 0.001° after {:.0} s; worst after 1 h {:.2e}°; \
         max wheel speed {:.2} rad/s; SRP torque impulse {:.2} N m s; \
         momentum balance error {:.1e}; observer RMS error / RMS SRP torque {:.3}",
        r.t_settle,
        r.worst_after_1h_deg,
        r.max_wheel,
        r.torque_impulse,
        r.momentum_balance_rel_err,
        r.observer_rel_err
    );
    assert!(r.t_settle < 3600.0, "did not settle within 1 h");
    assert!(r.worst_after_1h_deg < 0.001, "{}°", r.worst_after_1h_deg);
    // With thrusters off nothing unloads the wheels: their momentum is exactly the integrated
    // external torque (bounded by it), no more.
    assert!(
        r.momentum_balance_rel_err < 1e-3,
        "{}",
        r.momentum_balance_rel_err
    );
    let js = geokeep_model::spacecraft::SpacecraftConfig::default().wheel_axial_inertia();
    assert!(r.max_wheel * js < 1.05 * r.torque_impulse + 1.0);
}

#[test]
fn a_faster_observer_tracks_the_srp_torque() {
    // With the paper's Q_d = 1e-3 I, B_d = P_d⁻¹C_dᵀ ≈ [8e-6, −4e-3]ᵀ per axis and the estimate
    // stays near zero; Q_d = 1e-8 I gives B_d ≈ 1 and a tracking observer.
    let att = AttitudeLoopConfig {
        q_d: 1e-8,
        ..AttitudeLoopConfig::default()
    };
    let r = run(att, 6.0);
    eprintln!(
        "q_d = 1e-8: observer RMS error / RMS SRP torque {:.3}; worst attitude error after 1 h {:.2e}°",
        r.observer_rel_err, r.worst_after_1h_deg
    );
    // The disturbance model is one lightly damped 1/day oscillator per axis: it tracks the
    // daily SRP torque but not its constant part (from the Sun's declination, ≈ 7 % of the RMS
    // in January), so the residual cannot fall to zero.
    assert!(r.observer_rel_err < 0.2, "{}", r.observer_rel_err);
    assert!(r.worst_after_1h_deg < 0.001);
}

/// The largest attitude error (deg) and the change of the wheel momentum `J_s γ̇` (N m s)
/// over one hour in which thruster 1 fires, 10° off its nominal gimbal angle (so that its
/// thrust has a torque about the centre of mass), starting from the nominal attitude.
fn thrust_torque_run(att: AttitudeLoopConfig, wheel_max_torque: f64) -> (f64, Vector3<f64>, f64) {
    let mut m = model(
        "2017-01-01T00:00:00Z",
        0.1,
        PerturbationConfig {
            srp_torque: false,
            ..PerturbationConfig::default()
        },
        att,
        5.0,
    );
    m.inner.wheel_max_torque = wheel_max_torque;
    let init = InitialStateConfig {
        j2_equilibrium: false,
        ..Default::default()
    };
    let mut x = m.initial_state(&init);
    let f_max = m.geometry.f_max;
    let gamma = m.geometry.gamma_nominal[0] + 10f64.to_radians();
    let firing = Firing {
        thruster: 0,
        t_on: 600.0,
        t_off: 2400.0,
        gamma,
        thrust: f_max,
    };
    let torque = m.geometry.torque(0, f_max, gamma);
    let w0 = x.wheels();
    let mut worst = 0.0f64;
    m.propagate(&mut x, 0.0, 3600.0, &[firing], |t, s| {
        worst = worst.max(m.observables(t, s).att_err.amax().to_degrees());
    });
    let dh = m.js * (x.wheels() - w0);
    (worst, dh, torque.norm() * 1800.0)
}

#[test]
fn thrust_torque_feedforward_lets_the_wheels_take_a_pulse() {
    let (without, dh_without, impulse) =
        thrust_torque_run(AttitudeLoopConfig::default(), f64::INFINITY);
    let ff = AttitudeLoopConfig {
        thrust_torque_feedforward: true,
        ..AttitudeLoopConfig::default()
    };
    let (with, dh_with, _) = thrust_torque_run(ff.clone(), f64::INFINITY);
    eprintln!(
        "30 min pulse, torque impulse {impulse:.3} N m s: worst attitude error {without:.2e}° \
         without the feed-forward, {with:.2e}° with; wheel momentum change {:.3} / {:.3} N m s",
        dh_without.norm(),
        dh_with.norm()
    );
    // Without it the pulse visibly moves the body; with it the body hardly notices.
    assert!(without > 1e-3, "{without}");
    assert!(with < 1e-2 * without, "{with} vs {without}");
    // Either way the wheels end up holding the impulse (the loop settles within the hour).
    assert!((dh_with.norm() - impulse).abs() < 0.02 * impulse);
    assert!((dh_without.norm() - impulse).abs() < 0.05 * impulse);

    // A wheel torque limit below the thrust torque: the wheels give at most their limit and
    // the body takes the rest.
    let torque = impulse / 1800.0;
    let limit = 0.25 * torque;
    let (limited, dh_limited, _) = thrust_torque_run(ff, limit);
    eprintln!("wheel torque limited to {limit:.2e} N m: worst error {limited:.2e}°");
    assert!(limited > 10.0 * with, "{limited} vs {with}");
    for k in 0..3 {
        assert!(
            dh_limited[k].abs() <= limit * 3600.0 * (1.0 + 1e-9),
            "{dh_limited}"
        );
    }
}

//! The inner-loop attitude controller and observer (paper §III-A) with the SRP torque on.

mod common;
use common::*;
use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{InitialStateConfig, TruthModel, TruthState};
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

//! The exponential integrator of the attitude part (`integrator.attitude_method =
//! "exponential"`) against RK4 with a fine step, over one day of the paper scenario with
//! 0.1 N thrust pulses at nominal and off-nominal gimbal angles, from an initial attitude error.

use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{
    AttitudeKnowledge, AttitudeMethod, Firing, InitialStateConfig, IntegratorConfig, TruthModel,
    TruthState,
};
use nalgebra::Vector3;

const DAY: f64 = 86_400.0;
/// Spacing of the samples every run below observes (s).
const SAMPLE: f64 = 5.0;

fn model(integ: IntegratorConfig) -> TruthModel {
    // An eclipse season: the shadow's SRP torque transients are crossed.
    TruthModel::at_epoch(
        "2017-03-18T00:00:00Z",
        2.0 * DAY,
        &PerturbationConfig::default(),
        &AttitudeLoopConfig::default(),
        &integ,
    )
    .unwrap()
}

fn integrator(method: AttitudeMethod, step_s: f64) -> IntegratorConfig {
    IntegratorConfig {
        step_s,
        attitude_method: method,
        ..IntegratorConfig::default()
    }
}

/// Pulses on all four thrusters, three of them 3° off the nominal gimbal angle (a thrust torque
/// on the body). Switch times are multiples of 120 s, so that every run below takes steps of
/// its nominal length and observes the same 5 s grid.
fn firings(m: &TruthModel) -> Vec<Firing> {
    let off = 3f64.to_radians();
    let g = m.geometry.gamma_nominal;
    let pulse = |thruster: usize, t_on: f64, dur: f64, gamma: f64| Firing {
        thruster,
        t_on,
        t_off: t_on + dur,
        gamma,
        thrust: 0.1,
    };
    vec![
        pulse(0, 3_600.0, 1_800.0, g[0]),
        pulse(1, 30_000.0, 120.0, g[1] + off),
        pulse(2, 0.4 * DAY, 1_200.0, g[2] - off),
        pulse(3, 0.6 * DAY, 240.0, g[3] + off),
        // Two thrusters at once.
        pulse(1, 0.8 * DAY, 1_800.0, g[1]),
        pulse(2, 0.8 * DAY + 600.0, 1_800.0, g[2] + off),
    ]
}

struct Run {
    /// Attitude error at every sample (rad).
    att: Vec<Vector3<f64>>,
    /// Wheel speeds at every sample (rad/s).
    wheels: Vec<Vector3<f64>>,
    /// Final state.
    end: TruthState,
}

fn run(integ: IntegratorConfig) -> Run {
    let m = model(integ);
    let init = InitialStateConfig {
        attitude_error_deg: [0.05, -0.1, 0.2],
        rate_error_rad_s: [1e-5, 0.0, -2e-5],
        ..Default::default()
    };
    let mut x = m.initial_state(&init);
    let f = firings(&m);
    let n = (DAY / SAMPLE).round() as usize;
    let mut att = vec![Vector3::repeat(f64::NAN); n];
    let mut wheels = vec![Vector3::repeat(f64::NAN); n];
    m.propagate(&mut x, 0.0, DAY, &f, |t, s| {
        let k = (t / SAMPLE).round();
        if (k * SAMPLE - t).abs() < 1e-6 {
            let k = k as usize - 1;
            att[k] = m.observables(t, s).att_err;
            wheels[k] = s.wheels();
        }
    });
    // Every sample was observed.
    assert!(att
        .iter()
        .chain(&wheels)
        .all(|v| v.iter().all(|c| c.is_finite())));
    Run {
        att,
        wheels,
        end: x,
    }
}

fn max_norm(v: &[Vector3<f64>]) -> f64 {
    v.iter().map(|e| e.norm()).fold(0.0, f64::max)
}

fn max_diff(a: &[Vector3<f64>], b: &[Vector3<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// Errors of `a` against the reference `b`: attitude history relative to the largest
/// excursion, wheel history relative to the largest wheel speed, final position (m).
fn compare(name: &str, a: &Run, b: &Run) -> [f64; 3] {
    let att = max_diff(&a.att, &b.att) / max_norm(&b.att);
    let wheels = max_diff(&a.wheels, &b.wheels) / max_norm(&b.wheels);
    let pos = (a.end.r() - b.end.r()).norm();
    eprintln!(
        "{name}: attitude history {att:.2e} (of {:.3e} rad), wheels {wheels:.2e} (of {:.3} \
         rad/s), final position {pos:.2e} m",
        max_norm(&b.att),
        max_norm(&b.wheels)
    );
    [att, wheels, pos]
}

#[test]
fn exponential_steps_agree_with_fine_rk4_over_a_day() {
    let reference = run(integrator(AttitudeMethod::Rk4, 1.25));
    let [att_rk4, _, _] = compare(
        "rk4 5 s",
        &run(integrator(AttitudeMethod::Rk4, 5.0)),
        &reference,
    );
    for step in [5.0, 10.0, 20.0, 30.0, 60.0] {
        let [att, wheels, pos] = compare(
            &format!("exponential {step} s"),
            &run(integrator(AttitudeMethod::Exponential, step)),
            &reference,
        );
        // The attitude history closer than RK4 at 5 s at every step; the wheels to 1e-4 of
        // their largest speed; the orbit as the reference's up to 60 s (at 60 s the orbit
        // takes 120 s steps: at least two attitude steps).
        assert!(att < 0.1 * att_rk4 && att < 1e-4, "{step} s: {att:e}");
        assert!(wheels < 1e-4, "{step} s: {wheels:e}");
        assert!(
            pos < if step < 60.0 { 1e-5 } else { 0.1 },
            "{step} s: {pos:e}"
        );
    }
}

/// The attitude error and wheel speeds at the end of each hour of `hours`, with the inner loop
/// on `knowledge` and a wheel torque limit `wheel_max_torque` (N m).
fn hourly(
    integ: IntegratorConfig,
    knowledge: &AttitudeKnowledge,
    wheel_max_torque: f64,
    hours: usize,
) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let mut m = model(integ);
    m.inner.wheel_max_torque = wheel_max_torque;
    // Saturated wheels from a larger initial error.
    let e = if wheel_max_torque.is_finite() {
        5.0
    } else {
        1.0
    };
    let init = InitialStateConfig {
        attitude_error_deg: [0.05 * e, -0.1 * e, 0.1 * e],
        ..Default::default()
    };
    let mut x = m.initial_state(&init);
    let f = firings(&m);
    (0..hours)
        .map(|h| {
            let (t0, t1) = (h as f64 * 3600.0, (h + 1) as f64 * 3600.0);
            m.propagate_with_knowledge(&mut x, (t0, t1), &f, &f, knowledge, |_, _| {});
            (m.observables(t1, &x).att_err, x.wheels())
        })
        .collect()
}

#[test]
fn believed_attitude_and_saturated_wheels_agree_with_rk4() {
    // The navigation path: the loop on a believed attitude and rate. And wheels that saturate
    // on a larger initial error (0.5°), where the exponential steps fall back on RK4.
    let k = AttitudeKnowledge {
        angle_error: Vector3::new(1e-4, -2e-4, 3e-4),
        rate_error: Vector3::new(-1e-6, 2e-6, 5e-7),
    };
    for (knowledge, limit) in [(k, f64::INFINITY), (AttitudeKnowledge::default(), 0.02)] {
        let reference = hourly(integrator(AttitudeMethod::Rk4, 1.25), &knowledge, limit, 6);
        let rk4 = hourly(integrator(AttitudeMethod::Rk4, 5.0), &knowledge, limit, 6);
        let exp = hourly(
            integrator(AttitudeMethod::Exponential, 30.0),
            &knowledge,
            limit,
            6,
        );
        for h in 0..6 {
            let ((a, wa), (c, wc), (b, wb)) = (exp[h], rk4[h], reference[h]);
            let (da, dw) = ((a - b).norm(), (wa - wb).norm());
            let (ra, rw) = ((c - b).norm(), (wc - wb).norm());
            eprintln!(
                "limit {limit}, hour {h}: attitude {da:.2e} (rk4 5 s {ra:.2e}) of {:.2e} rad, \
                 wheels {dw:.2e} (rk4 5 s {rw:.2e}) of {:.2e} rad/s",
                b.norm(),
                wb.norm()
            );
            assert!(da < 1e-10 + 1e-4 * b.norm(), "hour {h}: {a} vs {b}");
            // The wheels integrate the loop's quadratic terms (ε × w) of the initial
            // transient, which the remainder's linear interpolation misses in part: a few
            // 1e-5 rad/s, against wheel speeds of rad/s in operation.
            assert!(dw < 1e-4, "hour {h}: {wa} vs {wb}");
        }
    }
}

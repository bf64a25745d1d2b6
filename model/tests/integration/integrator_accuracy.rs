//! Accuracy of the multi-rate truth integrator: step halving, and the single-rate RK4 with a
//! 1 s step as reference, over three days of the paper scenario with 0.1 N thrust pulses at
//! nominal and off-nominal gimbal angles.

use geokeep_model::attitude::AttitudeLoopConfig;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::{Firing, InitialStateConfig, IntegratorConfig, TruthModel, TruthState};
use nalgebra::Vector3;

const DAY: f64 = 86_400.0;
const DAYS: f64 = 3.0;
/// Spacing of the samples that every run below observes (s).
const SAMPLE: f64 = 5.0;

fn model(integ: IntegratorConfig) -> TruthModel {
    // An eclipse season, so that the shadow (and its SRP torque transients) is crossed daily.
    TruthModel::at_epoch(
        "2017-03-18T00:00:00Z",
        (DAYS + 1.0) * DAY,
        &PerturbationConfig::default(),
        &AttitudeLoopConfig::default(),
        &integ,
    )
    .unwrap()
}

fn multirate(step_s: f64, orbit_step_s: f64) -> IntegratorConfig {
    IntegratorConfig {
        step_s,
        orbit_step_s,
        ..IntegratorConfig::default()
    }
}

fn single_rate(step_s: f64) -> IntegratorConfig {
    IntegratorConfig {
        step_s,
        single_rate: true,
        ..IntegratorConfig::default()
    }
}

/// Pulses on all four thrusters, at the nominal gimbal angle and 3° off it (the latter put a
/// thrust torque on the body). Switch times are multiples of 60 s so that every run observes
/// the same 5 s grid.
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
        pulse(1, 30_000.0, 2_400.0, g[1] + off),
        pulse(2, 0.9 * DAY, 1_200.0, g[2] - off),
        pulse(3, 1.3 * DAY, 3_000.0, g[3]),
        pulse(0, 1.8 * DAY, 900.0, g[0] + off),
        // Two thrusters at once.
        pulse(1, 2.2 * DAY, 1_800.0, g[1]),
        pulse(2, 2.2 * DAY + 600.0, 1_800.0, g[2] + off),
    ]
}

struct Run {
    /// Station-relative position in the Hill frame at every sample (m).
    hill: Vec<Vector3<f64>>,
    /// Attitude error at every sample (rad).
    att: Vec<Vector3<f64>>,
    /// Final state.
    end: TruthState,
}

fn run(integ: IntegratorConfig, thrust: bool) -> Run {
    let m = model(integ);
    // From the nominal attitude: the excursions are the thrust and SRP torque transients.
    let mut x = m.initial_state(&InitialStateConfig::default());
    let f = if thrust { firings(&m) } else { vec![] };
    let n = (DAYS * DAY / SAMPLE).round() as usize;
    let mut hill = vec![Vector3::repeat(f64::NAN); n];
    let mut att = vec![Vector3::repeat(f64::NAN); n];
    m.propagate(&mut x, 0.0, DAYS * DAY, &f, |t, s| {
        let k = (t / SAMPLE).round();
        if (k * SAMPLE - t).abs() < 1e-6 {
            let k = k as usize - 1;
            hill[k] = m.hill_position_error(t, s);
            att[k] = m.observables(t, s).att_err;
        }
    });
    assert!(hill
        .iter()
        .chain(&att)
        .all(|v| v.iter().all(|c| c.is_finite())));
    Run { hill, att, end: x }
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

/// Relative differences of `a` against the reference `b`: (station-relative position over
/// the run, thrust-induced position change at the end, attitude excursion, attitude history).
fn compare(name: &str, a: &Run, b: &Run, a_coast: &Run, b_coast: &Run) -> [f64; 4] {
    let pos = max_diff(&a.hill, &b.hill) / max_norm(&b.hill);
    let dr_a = a.end.r() - a_coast.end.r();
    let dr_b = b.end.r() - b_coast.end.r();
    let change = (dr_a - dr_b).norm() / dr_b.norm();
    let exc_b = max_norm(&b.att);
    let excursion = (max_norm(&a.att) - exc_b).abs() / exc_b;
    let history = max_diff(&a.att, &b.att) / exc_b;
    eprintln!(
        "{name}: station position {pos:.2e} (of {:.0} m), thrust-induced change {change:.2e} \
         (of {:.0} m), attitude excursion {excursion:.2e} (of {:.3e} rad), attitude history \
         {history:.2e}; wheels {:.2e} rad/s apart",
        max_norm(&b.hill),
        dr_b.norm(),
        exc_b,
        (a.end.wheels() - b.end.wheels()).amax(),
    );
    [pos, change, excursion, history]
}

#[test]
fn multirate_converges_and_matches_single_rate_one_second() {
    let coarse = (
        run(multirate(5.0, 60.0), true),
        run(multirate(5.0, 60.0), false),
    );
    let halved = (
        run(multirate(2.5, 30.0), true),
        run(multirate(2.5, 30.0), false),
    );
    let reference = (run(single_rate(1.0), true), run(single_rate(1.0), false));

    let [pos, change, excursion, history] =
        compare("halving", &coarse.0, &halved.0, &coarse.1, &halved.1);
    assert!(pos < 1e-3 && change < 1e-3, "{pos:e} {change:e}");
    assert!(
        excursion < 1e-2 && history < 1e-2,
        "{excursion:e} {history:e}"
    );

    let [pos, change, excursion, history] = compare(
        "vs single-rate 1 s",
        &coarse.0,
        &reference.0,
        &coarse.1,
        &reference.1,
    );
    assert!(pos < 1e-3 && change < 1e-3, "{pos:e} {change:e}");
    assert!(
        excursion < 1e-2 && history < 1e-2,
        "{excursion:e} {history:e}"
    );
}

#[test]
fn single_rate_at_five_seconds_agrees_with_multirate() {
    // The validation switch: the single-rate scheme at the default step is as close to the 1 s
    // reference as the multi-rate one.
    let single = (run(single_rate(5.0), true), run(single_rate(5.0), false));
    let multi = (
        run(multirate(5.0, 60.0), true),
        run(multirate(5.0, 60.0), false),
    );
    let [pos, change, excursion, history] = compare(
        "multi-rate vs single-rate 5 s",
        &multi.0,
        &single.0,
        &multi.1,
        &single.1,
    );
    assert!(pos < 1e-3 && change < 1e-3, "{pos:e} {change:e}");
    assert!(
        excursion < 1e-2 && history < 1e-2,
        "{excursion:e} {history:e}"
    );
}

#[test]
fn observed_times_cover_every_sub_step_and_switch() {
    let m = model(IntegratorConfig::default());
    let mut x = m.initial_state(&InitialStateConfig::default());
    let f = Firing {
        thruster: 1,
        t_on: 1_000.3,
        t_off: 1_077.7,
        gamma: m.geometry.gamma_nominal[1],
        thrust: 0.1,
    };
    let mut times = vec![];
    let mut worst_q: f64 = 0.0;
    m.propagate(&mut x, 0.0, 7_200.0, &[f], |t, s| {
        times.push(t);
        worst_q = worst_q.max((s.quat_norm() - 1.0).abs());
    });
    assert!(times.iter().any(|&t| (t - 1_000.3).abs() < 1e-12));
    assert!(times.iter().any(|&t| (t - 1_077.7).abs() < 1e-12));
    assert_eq!(*times.last().unwrap(), 7_200.0);
    assert!(times
        .windows(2)
        .all(|w| w[1] > w[0] && w[1] - w[0] <= 5.0 + 1e-9));
    assert!(worst_q < 1e-12);
}

//! The closed loop on the truth over short spans (docs/architecture.md §8): windows kept with the
//! paper's weights, integration accuracy under step halving, and the quantizers' invariants on the
//! firings the truth actually received.

use crate::common;

use common::run_days;
use geokeep_controllers::mpc::StateBounds;
use geokeep_controllers::weights::LengthUnit;
use geokeep_experiments::config::Config;
use geokeep_experiments::scenario::Scenario;
use geokeep_model::constants::DAY_S;
use geokeep_model::linear::LinearModel;
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::RunOutput;

/// The paper's scenario with the weights in the paper's units (Q_r per km², see docs/results/reproduction.md).
fn paper_km(q: QuantizerKind) -> Config {
    let mut c = Config::builtin("paper").unwrap();
    c.controller.weights.position_unit = LengthUnit::Kilometre;
    c.quantizer.kind = q;
    c
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn intersample_bounds_allow_for_the_luni_solar_bend() {
    let cfg = paper_km(QuantizerKind::Continuous).check().unwrap();
    let span = 30.0 * DAY_S;
    let sc = Scenario::new(&cfg, span + DAY_S);
    let lin = LinearModel::new(&sc.truth, cfg.controller.dt_s).unwrap();
    let peak = sc.peak_perturbation_hill(&lin, span);
    let b = sc.state_bounds(&lin, span);
    let window = StateBounds::paper(lin.r_bar);
    println!(
        "peak |w_h| over 30 days: {peak:?} m/s²; bounds {:.1} m along, {:.1} m cross \
         (windows {:.1} m)",
        b.along_track_m, b.cross_track_m, window.along_track_m
    );
    // Luni-solar accelerations at GEO are a few 10⁻⁶ m/s² off the radial axis.
    for a in &peak[1..] {
        assert!((1e-7..5e-5).contains(a), "{peak:?}");
    }
    let k = (0.5 * lin.n * lin.dt).cos();
    for (got, w) in [
        (b.along_track_m, window.along_track_m),
        (b.cross_track_m, window.cross_track_m),
    ] {
        assert!(got < w * k && got > w * k - 50.0, "{got} vs {w}");
    }
    assert_eq!(b.attitude_rad, window.attitude_rad);
}

/// z'' + n²z = a over one period Δt between two samples at `b` (RK4, 0.5 s steps): the peak
/// and the end value (which must be `b` again).
fn forced_oscillator(n: f64, dt: f64, b: f64, a: f64) -> (f64, f64) {
    // z = A cos nt + B sin nt + a/n² through z(0) = z(Δt) = b.
    let p = a / (n * n);
    let v0 = n * (b - p) * (1.0 - (n * dt).cos()) / (n * dt).sin();
    let (mut z, mut v, mut peak) = (b, v0, b);
    let h = 0.5;
    let f = |z: f64| a - n * n * z;
    for _ in 0..(dt / h) as usize {
        let (k1z, k1v) = (v, f(z));
        let (k2z, k2v) = (v + 0.5 * h * k1v, f(z + 0.5 * h * k1z));
        let (k3z, k3v) = (v + 0.5 * h * k2v, f(z + 0.5 * h * k2z));
        let (k4z, k4v) = (v + h * k3v, f(z + h * k3z));
        z += h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        peak = peak.max(z);
    }
    (peak, z)
}

#[test]
fn intersample_bounds_keep_the_forced_oscillator_inside_the_window() {
    // z'' + n² z = a between two samples Δt apart, both at the tightened bound, with a
    // pointing inwards (a < 0 for z > 0), which bends the path outwards: the worst case
    // the derivation covers. Integrate it finely and look at the peak.
    use geokeep_experiments::config::intersample_bounds;
    let n = geokeep_model::constants::OMEGA_EARTH;
    let (w, dt, a_max) = (7358.6, 3600.0, 8e-6);
    let (_, b) = intersample_bounds(w, w, dt, [0.0, 0.0, a_max]);
    let k = (0.5 * n * dt).cos();
    let (peak, z) = forced_oscillator(n, dt, b, -a_max);
    assert!((z - b).abs() < 1e-6 * w, "end {z} vs {b}");
    assert!(peak <= w * (1.0 + 1e-12), "peak {peak} > window {w}");
    assert!(
        peak > w * (1.0 - 1e-3),
        "peak {peak}: the bound is not tight"
    );
    // Without the forcing term the same motion would leave the window.
    let (_, b0) = intersample_bounds(w, w, dt, [0.0; 3]);
    assert!((b0 - w * k).abs() < 1e-9 && b0 > b);
}

#[test]
fn intersample_thrust_bounds_allow_for_an_inward_firing_at_the_bound() {
    // The worst case of the forced oscillator with the thrust in it: every thruster that pushes
    // inwards across the latitude (cross-track) bound at f_max for the whole period, on top of
    // the peak perturbation. With `intersample` the path leaves the window between the two
    // samples at the bound; with `intersample-thrust` it stays inside.
    let mut c = paper_km(QuantizerKind::Continuous);
    let span = 30.0 * DAY_S;
    let plain = c.clone().check().unwrap();
    c.controller.bounds = geokeep_experiments::config::BoundsMode::IntersampleThrust;
    let thrust_cfg = c.check().unwrap();
    let sc = Scenario::new(&plain, span + DAY_S);
    let lin = LinearModel::new(&sc.truth, plain.controller.dt_s).unwrap();
    let peak = sc.peak_perturbation_hill(&lin, span);
    let thrust = geokeep_experiments::scenario::peak_thrust_hill(&lin);
    let b_plain = sc.state_bounds(&lin, span);
    let sc_t = Scenario::new(&thrust_cfg, span + DAY_S);
    let b_thrust = sc_t.state_bounds(&lin, span);
    let w = StateBounds::paper(lin.r_bar).cross_track_m;
    let a = peak[2] + thrust[2];
    println!(
        "thrust peak {thrust:?} m/s², perturbation peak {peak:?} m/s²; cross-track bound \
         {:.1} m (intersample) against {:.1} m (intersample-thrust), window {w:.1} m",
        b_plain.cross_track_m, b_thrust.cross_track_m
    );
    // Four thrusters of 0.1 N on a few-tonne spacecraft: ~1e-5 m/s² each way out of plane.
    assert!((1e-6..1e-3).contains(&thrust[2]), "{thrust:?}");
    let (out_plain, _) = forced_oscillator(lin.n, lin.dt, b_plain.cross_track_m, -a);
    let (out_thrust, end) = forced_oscillator(lin.n, lin.dt, b_thrust.cross_track_m, -a);
    assert!((end - b_thrust.cross_track_m).abs() < 1e-6 * w, "end {end}");
    assert!(
        out_plain > w,
        "{out_plain} ≤ {w}: the plain bound already covers thrust"
    );
    assert!(out_thrust <= w * (1.0 + 1e-9), "{out_thrust} > {w}");
    assert!(out_thrust > w * (1.0 - 1e-3), "{out_thrust}: not tight");
}

#[test]
fn continuous_keeps_every_window_on_the_truth() {
    let (s, _) = run_days(&paper_km(QuantizerKind::Continuous), 3.0, 2.5);
    let m = &s.metrics;
    println!(
        "3 days: max |lat| {:.6}°, max |lon| {:.6}°, max att {:?}°, wheels ≤ {:.2} rad/s, \
         {:.2} m/s/yr, prediction error RMS {:?} m",
        m.station_keeping.max_abs_lat_deg,
        m.station_keeping.max_abs_lon_deg,
        m.attitude.max_abs_err_deg,
        m.wheels.max_abs_speed_rad_s,
        m.delta_v_m_s.total_per_year,
        m.prediction_error.rms_dr_h_m,
    );
    assert_eq!(m.station_keeping.time_outside_fraction, 0.0);
    assert_eq!(m.attitude.time_outside_fraction, 0.0);
    assert!(m.station_keeping.max_abs_lon_deg <= 0.01);
    assert!(m.station_keeping.max_abs_lat_deg <= 0.01);
    // The linear model predicts the truth's hour to within a metre (it is ~cm).
    assert!(m.prediction_error.max_dr_h_m.iter().all(|&e| e < 1.0));
    assert!(m.solver.failures == 0 && m.solver.fallbacks == 0);
}

#[test]
fn untightened_bounds_leave_the_window_between_samples() {
    // The window taken as the sampled bound (eq. 10 as printed): the controller rides the
    // bound at its hourly samples and the orbit-rate motion bulges past it in between. This
    // is the failure the inter-sample tightening removes; if it stops happening, the
    // tightening's rationale needs revisiting.
    let mut c = paper_km(QuantizerKind::Continuous);
    c.controller.bounds = geokeep_experiments::config::BoundsMode::Window;
    let (s, _) = run_days(&c, 6.0, 5.0);
    let sk = &s.metrics.station_keeping;
    println!(
        "window bounds: outside {:.3} % of the time, {:.3} % of the samples; max |lat| {:.6}°",
        100.0 * sk.time_outside_fraction,
        100.0 * sk.samples_outside_fraction,
        sk.max_abs_lat_deg
    );
    assert!(sk.time_outside_fraction > 0.0);
    assert!(sk.time_outside_fraction > 2.0 * sk.samples_outside_fraction);
    // …and only by about the predicted 1/cos(nΔt/2) − 1 = 0.87 % (plus the metres of the
    // luni-solar bend).
    assert!(sk.max_abs_lat_deg.max(sk.max_abs_lon_deg) < 0.01 * 1.02);
}

#[test]
fn halving_the_integration_step_changes_the_figures_by_under_one_percent() {
    let base = paper_km(QuantizerKind::Pwm);
    let mut fine = base.clone();
    fine.integrator.step_s /= 2.0;
    fine.integrator.orbit_step_s /= 2.0;
    let (a, _) = run_days(&base, 2.0, 1.5);
    let (b, _) = run_days(&fine, 2.0, 1.5);
    let (ma, mb) = (&a.metrics, &b.metrics);
    let pairs = [
        ("Δv", ma.delta_v_m_s.total, mb.delta_v_m_s.total),
        (
            "max |lat|",
            ma.station_keeping.max_abs_lat_deg,
            mb.station_keeping.max_abs_lat_deg,
        ),
        (
            "max |lon|",
            ma.station_keeping.max_abs_lon_deg,
            mb.station_keeping.max_abs_lon_deg,
        ),
        (
            "max |δθ1|",
            ma.attitude.max_abs_err_deg[0],
            mb.attitude.max_abs_err_deg[0],
        ),
        (
            "max |δθ2|",
            ma.attitude.max_abs_err_deg[1],
            mb.attitude.max_abs_err_deg[1],
        ),
        (
            "max |δθ3|",
            ma.attitude.max_abs_err_deg[2],
            mb.attitude.max_abs_err_deg[2],
        ),
        (
            "max wheel",
            ma.wheels.max_abs_speed_rad_s,
            mb.wheels.max_abs_speed_rad_s,
        ),
    ];
    for (name, x, y) in pairs {
        println!(
            "{name}: {x:.9e} vs {y:.9e} (relative change {:.2e})",
            rel(x, y)
        );
        assert!(rel(x, y) < 0.01, "{name}: {x} vs {y}");
    }
}

/// Firings as (t_on, t_off) intervals of any thruster, sorted.
fn overlaps(out: &RunOutput) -> usize {
    let mut f: Vec<(f64, f64)> = out.firings.iter().map(|f| (f.t_on, f.t_off)).collect();
    f.sort_by(|a, b| a.partial_cmp(b).unwrap());
    f.windows(2).filter(|w| w[1].0 < w[0].1 - 1e-9).count()
}

#[test]
fn quantizer_invariants_hold_on_the_firings_the_truth_received() {
    let dt = Config::default().controller.dt_s;
    for q in [
        QuantizerKind::Pwm,
        QuantizerKind::SigmaDelta,
        QuantizerKind::MilpExact,
    ] {
        let (s, out) = run_days(&paper_km(q), 1.5, 1.0);
        for f in &out.firings {
            let k = (f.t_on / dt).floor();
            assert!(f.t_off > f.t_on, "{q}: empty firing {f:?}");
            assert!(
                f.t_on >= k * dt - 1e-9 && f.t_off <= (k + 1.0) * dt + 1e-9,
                "{q}: firing {f:?} crosses a period boundary"
            );
            assert!(f.thrust > 0.0 && f.thrust <= 0.1 + 1e-12, "{q}: {f:?}");
        }
        let n = overlaps(&out);
        println!(
            "{q}: {} firings, {n} overlapping pairs, {:.2} m/s/yr, fallbacks {}",
            out.firings.len(),
            s.metrics.delta_v_m_s.total_per_year,
            s.metrics.quantizer_stats.fallbacks
        );
        // Sigma-delta and MILP-exact fire one thruster at a time by construction; sequential
        // PWM fires them one after another, and scales on-times that overflow a pulse.
        assert_eq!(n, 0, "{q}: two thrusters on at once");
        assert_eq!(s.metrics.solver.failures, 0);
    }
}

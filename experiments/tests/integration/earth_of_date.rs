//! `perturbations.earth_of_date` in the closed loop over two days: off in `paper`, on in
//! `realistic`; on, the loop keeps the windows measured in the frame of date, at the Δv of the
//! fixed equator to within the few per cent a small frame change can move it.

use crate::common;

use common::run_days;
use geokeep_experiments::config::Config;
use geokeep_quantizers::QuantizerKind;

#[test]
fn off_in_paper_on_in_realistic() {
    assert!(
        !Config::builtin("paper")
            .unwrap()
            .perturbations
            .earth_of_date
    );
    assert!(
        !Config::builtin("efficient")
            .unwrap()
            .perturbations
            .earth_of_date
    );
    assert!(
        Config::builtin("realistic")
            .unwrap()
            .perturbations
            .earth_of_date
    );
    let c = Config::from_toml_str("[perturbations]\nearth_of_date = true\n", "<test>").unwrap();
    assert!(c.perturbations.earth_of_date);
}

#[test]
fn the_loop_keeps_the_windows_of_date() {
    let mut off = Config::builtin("paper").unwrap();
    off.quantizer.kind = QuantizerKind::Continuous;
    let mut on = off.clone();
    on.perturbations.earth_of_date = true;
    let (a, _) = run_days(&off, 2.0, 1.5);
    let (b, _) = run_days(&on, 2.0, 1.5);
    let (ma, mb) = (&a.metrics, &b.metrics);
    println!(
        "2 days, continuous: Δv {:.3} / {:.3} m/s/yr, max |lat| {:.6}° / {:.6}°, max |lon| \
         {:.6}° / {:.6}° (mean equator of the epoch / of date)",
        ma.delta_v_m_s.total_per_year,
        mb.delta_v_m_s.total_per_year,
        ma.station_keeping.max_abs_lat_deg,
        mb.station_keeping.max_abs_lat_deg,
        ma.station_keeping.max_abs_lon_deg,
        mb.station_keeping.max_abs_lon_deg,
    );
    assert_eq!(mb.station_keeping.time_outside_fraction, 0.0);
    assert_eq!(mb.attitude.time_outside_fraction, 0.0);
    assert!(mb.solver.failures == 0 && mb.solver.fallbacks == 0);
    // The option changes the run, and not by much over two days.
    assert_ne!(ma.delta_v_m_s.total_per_year, mb.delta_v_m_s.total_per_year);
    let rel = (mb.delta_v_m_s.total_per_year - ma.delta_v_m_s.total_per_year).abs()
        / ma.delta_v_m_s.total_per_year;
    assert!(rel < 0.05, "Δv moved by {:.1} %", 100.0 * rel);
    // The linear model still predicts the truth's hour to well under a metre. The cross-track
    // miss grows (0.02 → 0.18 m here): the nominal that follows the moving pole needs the
    // acceleration 2 Ėᵀ v̄ (≈ 2e-8 m/s²) that no force provides, and the forecast does not
    // carry it; the feedback absorbs it.
    for j in 0..3 {
        assert!(
            mb.prediction_error.max_dr_h_m[j] < 0.5,
            "{:?} vs {:?}",
            mb.prediction_error.max_dr_h_m,
            ma.prediction_error.max_dr_h_m
        );
    }
}

//! Fault injection (a testing aid): injected solver failures reach the metrics as counted
//! fallbacks, deterministically; injected errors stop a run with an error.

use geokeep_experiments::config::Config;
use geokeep_experiments::run::run;
use geokeep_sim::Protocol;

fn one_day(faults: &str) -> Result<geokeep_experiments::summary::Summary, String> {
    let cfg = Config::from_toml_str(
        &format!("[quantizer]\nkind = \"continuous\"\n{faults}"),
        "<test>",
    )
    .map_err(|e| e.to_string())?
    .check()
    .map_err(|e| e.to_string())?;
    let protocol = Protocol {
        days: 1.0,
        scored_days: 0.75,
    };
    run(&cfg, protocol, |_| {})
        .map(|(s, _)| s)
        .map_err(|e| e.to_string())
}

#[test]
fn injected_failures_are_counted_as_fallbacks() {
    let clean = one_day("").unwrap();
    assert_eq!(clean.metrics.solver.fallbacks, 0);
    // 24 hourly steps, the last 18 scored (steps 7–24 counted from 1); every 4th fails:
    // steps 8, 12, 16, 20, 24.
    let periodic = one_day("[faults]\nsolver_failure_period = 4\n").unwrap();
    let scored: Vec<u64> = (7..=24).collect();
    let expected = scored.iter().filter(|k| *k % 4 == 0).count() as u64;
    assert_eq!(periodic.metrics.solver.fallbacks, expected);
    assert_eq!(periodic.metrics.solver.solves, scored.len() as u64);
    // A held command is not the solved one: the run differs from the clean one.
    assert_ne!(
        periodic.metrics.delta_v_m_s.total,
        clean.metrics.delta_v_m_s.total
    );

    let rate = "[faults]\nsolver_failure_rate = 0.3\nseed = 11\n";
    let a = one_day(rate).unwrap();
    let b = one_day(rate).unwrap();
    let n = a.metrics.solver.fallbacks;
    assert!(n > 0 && n < 18, "{n} of 18 steps failed at a rate of 0.3");
    assert_eq!(n, b.metrics.solver.fallbacks, "deterministic");
    assert_eq!(a.metrics.delta_v_m_s, b.metrics.delta_v_m_s);
}

#[test]
fn an_injected_error_stops_the_run_and_bad_faults_are_rejected() {
    let e = one_day("[faults]\nerror_at_hour = 5.5\n").unwrap_err();
    assert!(e.contains("injected fault at simulated hour 5.5"), "{e}");
    let e = one_day("[faults]\nsolver_failure_rate = 2.0\n").unwrap_err();
    assert!(e.contains("faults.solver_failure_rate = 2"), "{e}");
    let e = one_day("[faults]\nbogus = 1\n").unwrap_err();
    assert!(e.contains("bogus"), "{e}");
}

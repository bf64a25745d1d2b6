//! Natural inclination growth from luni-solar perturbation over one year (docs/architecture.md §9).

use crate::common;
use common::*;
use geokeep_model::forces::PerturbationConfig;
use geokeep_model::truth::InitialStateConfig;

fn inclination_after_a_year(epoch: &str) -> f64 {
    // Orbit only: the attitude loop is off and a 60 s step is ample for the orbit.
    let m = model(
        epoch,
        365.0,
        PerturbationConfig::default(),
        loop_off(),
        60.0,
    );
    let mut x = m.initial_state(&InitialStateConfig::default());
    m.propagate(&mut x, 0.0, 365.0 * DAY, &[], |_, _| {});
    let h = x.r().cross(&x.v());
    (h.z / h.norm()).acos().to_degrees()
}

#[test]
fn inclination_drift_2017() {
    let i = inclination_after_a_year("2017-01-01T00:00:00Z");
    eprintln!("2017: {i:.4}°/yr");
    assert!((i - 0.78).abs() < 0.03 * 0.78, "{i}");
}

#[test]
fn inclination_drift_2027() {
    let i = inclination_after_a_year("2027-01-01T00:00:00Z");
    eprintln!("2027: {i:.4}°/yr");
    assert!((i - 0.94).abs() < 0.03 * 0.94, "{i}");
}

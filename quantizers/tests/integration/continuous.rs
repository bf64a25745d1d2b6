//! The ideal throttle delivers exactly the (magnitude-limited) command.

use crate::common;

use common::*;
use geokeep_model::linear::InputVector;
use geokeep_quantizers::continuous::Continuous;
use geokeep_quantizers::Quantizer;

#[test]
fn delivers_the_command_impulse() {
    let g = geometry();
    let mut q = Continuous::new(&g);
    let mut rng = SplitMix64::new(1);
    for k in 0..1000 {
        let scale = [0.05, 0.5, 1.0, 1.5][k % 4];
        let u = random_command(&mut rng, g.f_max, scale, 0.3);
        let t0 = 1.0e5 + k as f64 * DT;
        let out = q.schedule(&u, t0, DT).unwrap();
        check_schedule(&out.schedule, t0, DT, g.f_max);
        let want = limited(&u, g.f_max) * DT;
        let err = max_abs_diff(&out.schedule.impulse(), &want);
        assert!(err < 1e-9 * g.f_max * DT, "impulse error {err}");
        for f in &out.schedule.firings {
            assert_eq!((f.t_on, f.t_off), (t0, t0 + DT));
        }
        let n_limited = (0..4)
            .filter(|&i| (u[2 * i].powi(2) + u[2 * i + 1].powi(2)).sqrt() > g.f_max)
            .count() as u32;
        assert_eq!(out.stats.magnitude_limited, n_limited);
        assert!(!out.stats.overflowed && !out.stats.fallback);
    }
}

#[test]
fn zero_command_is_all_off_and_simultaneous_firing_is_allowed() {
    let g = geometry();
    let mut q = Continuous::new(&g);
    assert_eq!(q.name(), "continuous");
    let out = q.schedule(&InputVector::zeros(), 0.0, DT).unwrap();
    assert!(out.schedule.firings.is_empty());
    let u = InputVector::from_element(0.5 * g.f_max);
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert_eq!(out.schedule.max_simultaneous(), 4);
    for f in &out.schedule.firings {
        assert!((f.thrust - 0.5 * g.f_max * 2f64.sqrt()).abs() < 1e-15);
        assert!((f.gamma - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    }
}

#[test]
fn rejects_bad_input() {
    let g = geometry();
    let mut q = Continuous::new(&g);
    let mut u = InputVector::zeros();
    assert!(q.schedule(&u, 0.0, 0.0).is_err());
    u[3] = f64::NAN;
    assert!(q.schedule(&u, 0.0, DT).is_err());
}

//! Sequential PWM (paper §IV): exact on-times, exact impulse without overflow, and the
//! overflow and minimum-on-time policies.

use crate::common;

use common::*;
use geokeep_model::error::{Checked, Validate};
use geokeep_model::linear::InputVector;
use geokeep_quantizers::pwm::{Arrangement, Overflow, PwmConfig, SequentialPwm};
use geokeep_quantizers::Quantizer;

fn pwm(cfg: PwmConfig) -> SequentialPwm {
    SequentialPwm::new(Checked::new(cfg, "quantizer.pwm").unwrap(), &geometry())
}

#[test]
fn on_times_match_the_paper_without_overflow() {
    let g = geometry();
    let mut rng = SplitMix64::new(2);
    for n_p in [1, 3, 5, 12] {
        let mut q = pwm(PwmConfig {
            pulses_per_period: n_p,
            ..PwmConfig::default()
        });
        let t_pulse = DT / n_p as f64;
        let mut checked = 0;
        for k in 0..500 {
            let u = random_command(&mut rng, g.f_max, 0.3, 0.25);
            let t0 = 7200.0 * k as f64;
            let out = q.schedule(&u, t0, DT).unwrap();
            check_schedule(&out.schedule, t0, DT, g.f_max);
            assert!(out.schedule.max_simultaneous() <= 1);
            if out.stats.overflowed {
                continue;
            }
            checked += 1;
            // t_c,i = ‖u_i‖ T / f_max, thruster i from Σ_{j<i} t_c,j in every pulse period.
            let tc: Vec<f64> = (0..4)
                .map(|i| (u[2 * i].powi(2) + u[2 * i + 1].powi(2)).sqrt() * t_pulse / g.f_max)
                .collect();
            let mut expected = Vec::new();
            for p in 0..n_p {
                let mut t = t0 + p as f64 * t_pulse;
                for (i, &c) in tc.iter().enumerate() {
                    if c > 0.0 {
                        expected.push((i, t, t + c));
                        t += c;
                    }
                }
            }
            assert_eq!(out.schedule.firings.len(), expected.len());
            for (f, (i, on, off)) in out.schedule.firings.iter().zip(expected) {
                assert_eq!(f.thruster, i);
                assert!((f.t_on - on).abs() < 1e-9 && (f.t_off - off).abs() < 1e-9);
                assert_eq!(f.thrust, g.f_max);
                assert!((f.gamma - u[2 * i].atan2(u[2 * i + 1])).abs() < 1e-15);
            }
            let err = max_abs_diff(&out.schedule.impulse(), &(u * DT));
            assert!(err < 1e-9, "impulse error {err} N s");
        }
        assert!(checked > 100, "only {checked} periods without overflow");
    }
}

#[test]
fn magnitude_is_limited_to_f_max() {
    let g = geometry();
    let mut q = pwm(PwmConfig::default());
    let mut u = InputVector::zeros();
    u[2] = g.f_max;
    u[3] = g.f_max; // ‖u_2‖ = √2 f_max, allowed by the QP's box
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert_eq!(out.stats.magnitude_limited, 1);
    assert!(!out.stats.overflowed);
    let want = limited(&u, g.f_max) * DT;
    assert!(max_abs_diff(&out.schedule.impulse(), &want) < 1e-9);
    assert_eq!(out.schedule.on_time()[1], DT);
}

#[test]
fn overflow_scale_keeps_the_ratios() {
    let g = geometry();
    let mut q = pwm(PwmConfig::default());
    let mut u = InputVector::zeros();
    for (i, m) in [0.5, 0.5, 0.25, 0.75].iter().enumerate() {
        set_thruster(&mut u, i, m * g.f_max, 0.1 * i as f64);
    }
    // Σ t_c = 2 T → every on-time halves, the pulse periods are full.
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert!(out.stats.overflowed);
    let want = u * DT * 0.5;
    assert!(max_abs_diff(&out.schedule.impulse(), &want) < 1e-9);
    assert!((out.schedule.on_time().iter().sum::<f64>() - DT).abs() < 1e-9);
    assert!(out.schedule.max_simultaneous() <= 1);
}

#[test]
fn overflow_clip_cuts_the_last_thrusters() {
    let g = geometry();
    let mut q = pwm(PwmConfig {
        overflow: Overflow::Clip,
        ..PwmConfig::default()
    });
    let mut u = InputVector::zeros();
    for (i, m) in [0.5, 0.25, 0.5, 0.75].iter().enumerate() {
        set_thruster(&mut u, i, m * g.f_max, 0.2);
    }
    let t_pulse = DT / 5.0;
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert!(out.stats.overflowed);
    let per_pulse = out.schedule.on_time().map(|t| t / 5.0);
    let want = [0.5 * t_pulse, 0.25 * t_pulse, 0.25 * t_pulse, 0.0];
    for (a, b) in per_pulse.iter().zip(want) {
        assert!((a - b).abs() < 1e-9, "{per_pulse:?} vs {want:?}");
    }
    assert_eq!(out.schedule.pulses(), [5, 5, 5, 0]);
    assert!(out.schedule.max_simultaneous() <= 1);
}

#[test]
fn short_pulses_are_dropped_and_counted() {
    let g = geometry();
    let mut q = pwm(PwmConfig {
        min_on_time_s: 100.0,
        ..PwmConfig::default()
    });
    let mut u = InputVector::zeros();
    let t_pulse = DT / 5.0;
    set_thruster(&mut u, 0, 50.0 / t_pulse * g.f_max, 0.3); // 50 s per pulse: dropped
    set_thruster(&mut u, 2, 200.0 / t_pulse * g.f_max, 0.3); // 200 s: kept
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert_eq!(out.stats.below_min_on_time, 1);
    assert_eq!(out.schedule.pulses(), [0, 0, 5, 0]);
    // Thruster 3 now starts every pulse period at its start.
    for (k, f) in out.schedule.firings.iter().enumerate() {
        assert!((f.t_on - k as f64 * t_pulse).abs() < 1e-9);
        assert!((f.t_off - f.t_on - 200.0).abs() < 1e-9);
    }
}

#[test]
fn heavy_random_commands_keep_the_invariants() {
    let g = geometry();
    let mut rng = SplitMix64::new(3);
    for overflow in [Overflow::Scale, Overflow::Clip] {
        let mut q = pwm(PwmConfig {
            min_on_time_s: 20.0,
            overflow,
            ..PwmConfig::default()
        });
        for k in 0..2000 {
            let u = random_command(&mut rng, g.f_max, 1.0, 0.2);
            let t0 = 1.0e6 + k as f64 * DT;
            let out = q.schedule(&u, t0, DT).unwrap();
            check_schedule(&out.schedule, t0, DT, g.f_max);
            assert!(out.schedule.max_simultaneous() <= 1);
            for f in &out.schedule.firings {
                assert!(f.t_off - f.t_on >= 20.0 - 1e-9);
            }
        }
    }
}

#[test]
fn config_is_validated_and_strict() {
    let bad = PwmConfig {
        pulses_per_period: 0,
        ..PwmConfig::default()
    };
    let e = bad.validate("quantizer.pwm").unwrap_err().to_string();
    assert!(
        e.contains("quantizer.pwm.pulses_per_period") && e.contains('0'),
        "{e}"
    );
    let bad = PwmConfig {
        min_on_time_s: -1.0,
        ..PwmConfig::default()
    };
    let e = bad.validate("quantizer.pwm").unwrap_err().to_string();
    assert!(
        e.contains("quantizer.pwm.min_on_time_s") && e.contains("-1"),
        "{e}"
    );
    let c: PwmConfig = toml::from_str("overflow = \"clip\"\npulses_per_period = 3").unwrap();
    assert_eq!(c.overflow, Overflow::Clip);
    assert_eq!(c.pulses_per_period, 3);
    assert!(toml::from_str::<PwmConfig>("pulses = 3").is_err());
    assert!(toml::from_str::<PwmConfig>("overflow = \"wrap\"").is_err());
    assert_eq!(PwmConfig::default().pulses_per_period, 5);
}

#[test]
fn every_arrangement_delivers_the_same_pulses_placed_as_documented() {
    let g = geometry();
    let mut rng = SplitMix64::new(9);
    let n_p = 4;
    let t_pulse = DT / n_p as f64;
    for arrangement in [Arrangement::Centred, Arrangement::Alternating] {
        let mut seq = pwm(PwmConfig {
            pulses_per_period: n_p,
            ..PwmConfig::default()
        });
        let mut q = pwm(PwmConfig {
            pulses_per_period: n_p,
            arrangement,
            ..PwmConfig::default()
        });
        for k in 0..300 {
            let u = random_command(&mut rng, g.f_max, 0.3, 0.25);
            let t0 = 7200.0 * k as f64;
            let a = seq.schedule(&u, t0, DT).unwrap();
            let b = q.schedule(&u, t0, DT).unwrap();
            check_schedule(&b.schedule, t0, DT, g.f_max);
            assert!(b.schedule.max_simultaneous() <= 1);
            assert_eq!(a.stats, b.stats);
            // The same impulse per thruster (durations and angles), only moved in time.
            assert!(max_abs_diff(&a.schedule.impulse(), &b.schedule.impulse()) < 1e-9);
            assert_eq!(a.schedule.firings.len(), b.schedule.firings.len());
            for p in 0..n_p {
                let (start, end) = (t0 + p as f64 * t_pulse, t0 + (p + 1) as f64 * t_pulse);
                let inside: Vec<_> = b
                    .schedule
                    .firings
                    .iter()
                    .filter(|f| f.t_on >= start - 1e-9 && f.t_off <= end + 1e-9)
                    .collect();
                let (Some(first), Some(last)) = (inside.first(), inside.last()) else {
                    continue;
                };
                let (lead, trail) = (first.t_on - start, end - last.t_off);
                let order: Vec<usize> = inside.iter().map(|f| f.thruster).collect();
                match arrangement {
                    Arrangement::Centred => {
                        assert!((lead - trail).abs() < 1e-6, "lead {lead} trail {trail}");
                        assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
                    }
                    Arrangement::Alternating if p % 2 == 1 => {
                        assert!(trail.abs() < 1e-6, "trail {trail}");
                        assert!(order.windows(2).all(|w| w[0] > w[1]), "{order:?}");
                    }
                    _ => {
                        assert!(lead.abs() < 1e-6, "lead {lead}");
                        assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
                    }
                }
            }
        }
    }
}

#[test]
fn on_times_are_floored_to_the_step() {
    let g = geometry();
    let step = 5.0;
    let mut q = pwm(PwmConfig {
        pulses_per_period: 1,
        on_time_step_s: step,
        ..PwmConfig::default()
    });
    let mut u = InputVector::zeros();
    set_thruster(&mut u, 0, 0.37 * g.f_max, 0.7);
    set_thruster(&mut u, 2, 0.0011 * g.f_max, 0.7);
    let out = q.schedule(&u, 0.0, DT).unwrap();
    // 0.37 × 3600 s = 1332 s → 1330 s; 0.0011 × 3600 s = 3.96 s → nothing.
    assert_eq!(out.schedule.firings.len(), 1);
    let f = &out.schedule.firings[0];
    assert!((f.t_off - f.t_on - 1330.0).abs() < 1e-9, "{f:?}");
    let bad = PwmConfig {
        on_time_step_s: -1.0,
        ..PwmConfig::default()
    };
    let e = bad.validate("quantizer.pwm").unwrap_err().to_string();
    assert!(e.contains("quantizer.pwm.on_time_step_s"), "{e}");
}

/// Burns of one thruster in a firing log: runs of firings with gaps ≤ 1 ms.
fn burns(firings: &[geokeep_model::truth::Firing], thruster: usize) -> usize {
    let mut n = 0;
    let mut end = f64::NEG_INFINITY;
    for f in firings.iter().filter(|f| f.thruster == thruster) {
        if f.t_on - end > 1e-3 {
            n += 1;
        }
        end = f.t_off;
    }
    n
}

#[test]
fn continuing_burns_cross_the_boundaries_with_the_same_impulse() {
    let g = geometry();
    // One thruster firing every period (the MILP MPC's plans, N_p = 1): the burns pair up
    // across the boundaries, one ignition per two periods.
    let mut q = pwm(PwmConfig {
        pulses_per_period: 1,
        arrangement: Arrangement::Continuing,
        ..PwmConfig::default()
    });
    let mut u = InputVector::zeros();
    set_thruster(&mut u, 1, 0.3 * g.f_max, 0.6);
    let mut log = Vec::new();
    for k in 0..10 {
        let t0 = DT * k as f64;
        let out = q.schedule(&u, t0, DT).unwrap();
        check_schedule(&out.schedule, t0, DT, g.f_max);
        log.extend(out.schedule.firings);
    }
    assert_eq!(burns(&log, 1), 5);
    // Random commands, consecutive periods: the same pulses as the paper's arrangement, at
    // most one thruster on at a time, every pulse inside its period.
    let mut rng = SplitMix64::new(4);
    for n_p in [1, 3] {
        let mut seq = pwm(PwmConfig {
            pulses_per_period: n_p,
            ..PwmConfig::default()
        });
        let mut q = pwm(PwmConfig {
            pulses_per_period: n_p,
            arrangement: Arrangement::Continuing,
            ..PwmConfig::default()
        });
        let (mut log_seq, mut log_q) = (Vec::new(), Vec::new());
        for k in 0..200 {
            let u = random_command(&mut rng, g.f_max, 0.3, 0.25);
            let t0 = DT * k as f64;
            let a = seq.schedule(&u, t0, DT).unwrap();
            let b = q.schedule(&u, t0, DT).unwrap();
            check_schedule(&b.schedule, t0, DT, g.f_max);
            assert!(b.schedule.max_simultaneous() <= 1);
            assert_eq!(a.stats, b.stats);
            assert!(max_abs_diff(&a.schedule.impulse(), &b.schedule.impulse()) < 1e-9);
            log_seq.extend(a.schedule.firings);
            log_q.extend(b.schedule.firings);
        }
        let ignitions =
            |log: &[geokeep_model::truth::Firing]| -> usize { (0..4).map(|i| burns(log, i)).sum() };
        let (n_seq, n_q) = (ignitions(&log_seq), ignitions(&log_q));
        println!("N_p = {n_p}: {n_seq} ignitions sequential, {n_q} continuing");
        assert!(n_q < n_seq, "N_p = {n_p}: {n_q} ≥ {n_seq}");
    }
}

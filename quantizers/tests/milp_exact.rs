//! MILP-exact: one thruster at a time, minimum on-time, exact when realisable, never worse
//! than sequential PWM with one pulse per period, and the fallback path.

mod common;

use common::*;
use geokeep_model::error::{Checked, Validate};
use geokeep_model::linear::InputVector;
use geokeep_quantizers::milp_exact::{l1_mismatch, Formulation, MilpExact, MilpExactConfig};
use geokeep_quantizers::pwm::{PwmConfig, SequentialPwm};
use geokeep_quantizers::{Quantized, Quantizer};
use std::f64::consts::FRAC_PI_2;

fn milp(cfg: MilpExactConfig) -> MilpExact {
    MilpExact::new(
        Checked::new(cfg, "quantizer.milp_exact").unwrap(),
        &geometry(),
    )
    .unwrap()
}

fn pwm1(min_on_time_s: f64) -> SequentialPwm {
    let cfg = PwmConfig {
        pulses_per_period: 1,
        min_on_time_s,
        ..PwmConfig::default()
    };
    SequentialPwm::new(Checked::new(cfg, "quantizer.pwm").unwrap(), &geometry())
}

fn check_milp(out: &Quantized, t0: f64, t_min: f64) {
    let g = geometry();
    check_schedule(&out.schedule, t0, DT, g.f_max);
    assert!(out.schedule.max_simultaneous() <= 1, "{:?}", out.schedule);
    for f in &out.schedule.firings {
        assert!(
            f.t_off - f.t_on >= t_min - 1e-6,
            "{f:?} shorter than {t_min} s"
        );
        assert_eq!(f.thrust, g.f_max);
    }
}

#[test]
fn one_at_a_time_and_minimum_on_time() {
    let g = geometry();
    let mut rng = SplitMix64::new(6);
    let mut q = milp(MilpExactConfig::default());
    for k in 0..30 {
        let scale = [0.02, 0.1, 0.4, 1.0, 1.4][k % 5];
        let u = random_command(&mut rng, g.f_max, scale, 0.3);
        let t0 = 5.0e5 + k as f64 * DT;
        let out = q.schedule(&u, t0, DT).unwrap();
        check_milp(&out, t0, 30.0);
        assert!(!out.stats.fallback);
    }
    assert_eq!(q.fallbacks(), 0);
}

#[test]
fn exactly_realisable_commands_are_matched() {
    let g = geometry();
    let mut rng = SplitMix64::new(7);
    let len = DT / 10.0;
    let mut q = milp(MilpExactConfig {
        sequential_candidate: false,
        ..MilpExactConfig::default()
    });
    let mut worst = 0.0f64;
    for k in 0..20 {
        // Slot counts with Σ n_i ≤ 10 and on-times in [30 n_i, L n_i]: realisable on the grid.
        let mut u = InputVector::zeros();
        let mut left = 10usize;
        for i in 0..4 {
            let n = (rng.next_u64() % (left.min(4) as u64 + 1)) as usize;
            left -= n;
            if n == 0 {
                continue;
            }
            let on = n as f64 * (30.0 + rng.uniform() * (len - 30.0));
            let gamma = rng.uniform() * FRAC_PI_2;
            set_thruster(&mut u, i, on / DT * g.f_max, gamma);
        }
        let out = q.schedule(&u, k as f64 * DT, DT).unwrap();
        check_milp(&out, k as f64 * DT, 30.0);
        let m = q.mismatch(&out.schedule, &u, DT);
        worst = worst.max(m);
        let err = max_abs_diff(&out.schedule.impulse(), &(u * DT));
        assert!(err < 1e-4, "impulse error {err} N s for {u:?}");
    }
    println!("milp-exact, realisable commands: worst L1 mismatch {worst:.2e} N s");
    assert!(worst < 1e-6 * g.f_max * DT, "mismatch {worst}");
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[test]
fn never_worse_than_one_pulse_sequential_pwm() {
    let g = geometry();
    let w = MilpExactConfig::default().torque_weight;
    let mut rng = SplitMix64::new(8);
    let mut q = milp(MilpExactConfig::default());
    let mut grid = milp(MilpExactConfig {
        sequential_candidate: false,
        ..MilpExactConfig::default()
    });
    let mut pwm_same_min = pwm1(30.0);
    let mut pwm_no_min = pwm1(0.0);
    let (mut m_milp, mut m_grid, mut m_pwm, mut m_pwm0) = (vec![], vec![], vec![], vec![]);
    let (mut grid_better, mut grid_worse, mut grid_worse_than_pwm0) = (0, 0, 0);
    for k in 0..50 {
        let scale = [0.03, 0.1, 0.2, 0.35, 0.6, 1.0][k % 6];
        let u = random_command(&mut rng, g.f_max, scale, 0.2);
        let t0 = k as f64 * DT;
        let a = q.schedule(&u, t0, DT).unwrap();
        let b = grid.schedule(&u, t0, DT).unwrap();
        check_milp(&a, t0, 30.0);
        check_milp(&b, t0, 30.0);
        let p = pwm_same_min.schedule(&u, t0, DT).unwrap();
        let p0 = pwm_no_min.schedule(&u, t0, DT).unwrap();
        let mm = |s: &Quantized| l1_mismatch(&g, &s.schedule, &u, DT, w);
        let (ma, mb, mp, mp0) = (mm(&a), mm(&b), mm(&p), mm(&p0));
        assert!(
            ma <= mp + 1e-9 * (1.0 + mp),
            "period {k}: milp {ma} > pwm {mp}"
        );
        assert!(ma <= mb + 1e-9 * (1.0 + mb));
        grid_better += usize::from(mb < mp - 1e-6);
        grid_worse += usize::from(mb > mp + 1e-6);
        grid_worse_than_pwm0 += usize::from(mb > mp0 + 1e-6);
        m_milp.push(ma);
        m_grid.push(mb);
        m_pwm.push(mp);
        m_pwm0.push(mp0);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "milp-exact vs sequential PWM (N_p = 1), 50 random commands, L1 mismatch N s \
         (mean / median / max):\n  milp-exact      {:.4} / {:.4} / {:.4}\n  grid MILP only  \
         {:.4} / {:.4} / {:.4}\n  pwm t_min = 30  {:.4} / {:.4} / {:.4}\n  pwm t_min = 0   \
         {:.4} / {:.4} / {:.4}\n  grid MILP strictly better than pwm(30) in {grid_better}, \
         worse in {grid_worse} (worse than pwm(0) in {grid_worse_than_pwm0}); off-grid \
         candidate kept in {} periods",
        mean(&m_milp),
        median(&mut m_milp.clone()),
        m_milp.iter().cloned().fold(0.0, f64::max),
        mean(&m_grid),
        median(&mut m_grid.clone()),
        m_grid.iter().cloned().fold(0.0, f64::max),
        mean(&m_pwm),
        median(&mut m_pwm.clone()),
        m_pwm.iter().cloned().fold(0.0, f64::max),
        mean(&m_pwm0),
        median(&mut m_pwm0.clone()),
        m_pwm0.iter().cloned().fold(0.0, f64::max),
        q.sequential_chosen()
    );
    assert!(grid_better > 10, "the MILP should usually beat PWM");
}

#[test]
fn aggregated_and_slot_formulations_agree() {
    let g = geometry();
    let mut rng = SplitMix64::new(11);
    let cfg = MilpExactConfig {
        sequential_candidate: false,
        time_limit_s: 60.0,
        ..MilpExactConfig::default()
    };
    let mut agg = milp(cfg.clone());
    let mut slots = milp(MilpExactConfig {
        formulation: Formulation::Slots,
        ..cfg
    });
    for k in 0..6 {
        let scale = [0.02, 0.2, 0.4, 1.0, 0.3, 0.1][k];
        let u = random_command(&mut rng, g.f_max, scale, 0.2);
        let a = agg.schedule(&u, 0.0, DT).unwrap();
        let b = slots.schedule(&u, 0.0, DT).unwrap();
        assert!(!a.stats.fallback && !b.stats.fallback);
        check_milp(&b, 0.0, 30.0);
        let (ma, mb) = (
            agg.mismatch(&a.schedule, &u, DT),
            slots.mismatch(&b.schedule, &u, DT),
        );
        // Both are solved to HiGHS's default relative gap of 1e-4.
        assert!(
            (ma - mb).abs() <= 2e-4 * (1.0 + ma.max(mb)),
            "{k}: {ma} vs {mb}"
        );
    }
}

#[test]
fn time_limit_falls_back_to_one_pulse_pwm() {
    let g = geometry();
    let mut q = milp(MilpExactConfig {
        time_limit_s: 1e-9,
        ..MilpExactConfig::default()
    });
    let mut rng = SplitMix64::new(9);
    let mut reference = pwm1(30.0);
    for k in 0..3 {
        let u = random_command(&mut rng, g.f_max, 0.5, 0.0);
        let out = q.schedule(&u, k as f64 * DT, DT).unwrap();
        assert!(out.stats.fallback, "period {k} did not fall back");
        check_milp(&out, k as f64 * DT, 30.0);
        let want = reference.schedule(&u, k as f64 * DT, DT).unwrap();
        assert_eq!(out.schedule, want.schedule);
    }
    assert_eq!(q.fallbacks(), 3);
}

#[test]
fn deterministic_and_zero_command_is_free() {
    let g = geometry();
    let mut rng = SplitMix64::new(10);
    let mut a = milp(MilpExactConfig::default());
    let mut b = milp(MilpExactConfig::default());
    for k in 0..5 {
        let u = random_command(&mut rng, g.f_max, 0.4, 0.2);
        let x = a.schedule(&u, k as f64 * DT, DT).unwrap();
        let y = b.schedule(&u, k as f64 * DT, DT).unwrap();
        let z = a.schedule(&u, k as f64 * DT, DT).unwrap();
        assert_eq!(x.schedule, y.schedule);
        assert_eq!(x.schedule, z.schedule);
    }
    let out = a.schedule(&InputVector::zeros(), 0.0, DT).unwrap();
    assert!(out.schedule.firings.is_empty());
    assert_eq!(a.name(), "milp-exact");
}

#[test]
fn config_is_validated() {
    let e = MilpExactConfig {
        slots: 0,
        ..MilpExactConfig::default()
    }
    .validate("quantizer.milp_exact")
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("quantizer.milp_exact.slots") && e.contains('0'),
        "{e}"
    );
    let e = MilpExactConfig {
        time_limit_s: 0.0,
        ..MilpExactConfig::default()
    }
    .validate("quantizer.milp_exact")
    .unwrap_err()
    .to_string();
    assert!(e.contains("quantizer.milp_exact.time_limit_s"), "{e}");
    // A minimum on-time longer than a slot is rejected when the period is known.
    let mut q = milp(MilpExactConfig {
        slots: 200, // 18 s slots
        ..MilpExactConfig::default()
    });
    let e = q
        .schedule(&InputVector::from_element(0.01), 0.0, DT)
        .unwrap_err()
        .to_string();
    assert!(e.contains("quantizer.milp_exact.min_on_time_s"), "{e}");
    assert!(toml::from_str::<MilpExactConfig>("slot = 3").is_err());
}

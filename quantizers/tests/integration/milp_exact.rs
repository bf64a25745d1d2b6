//! MILP-exact: one thruster at a time, minimum on-time, exact when realisable, never worse
//! than sequential PWM with one pulse per period, and the fallback path.

use crate::common;

use common::*;
use geokeep_model::error::{Checked, Validate};
use geokeep_model::linear::InputVector;
use geokeep_model::truth::Firing;
use geokeep_quantizers::milp_exact::{
    l1_mismatch, Formulation, MilpExact, MilpExactConfig, MilpExactSolver,
};
use geokeep_quantizers::pwm::{PwmConfig, SequentialPwm};
use geokeep_quantizers::slot_bnb::Outcome;
use geokeep_quantizers::{FiringSchedule, Quantized, Quantizer};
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

/// The grid MILP alone (no off-grid candidate) with `solver`, `slots` and `t_min`.
fn grid_milp(solver: MilpExactSolver, slots: usize, min_on_time_s: f64) -> MilpExact {
    milp(MilpExactConfig {
        slots,
        min_on_time_s,
        solver,
        sequential_candidate: false,
        time_limit_s: 60.0,
        ..MilpExactConfig::default()
    })
}

/// A grid schedule is feasible: one thruster at a time, every firing starts on a slot
/// boundary and is whole slots plus at most one last piece, every piece in `[t_min, L]`.
fn check_grid(out: &Quantized, t0: f64, slots: usize, t_min: f64) {
    let g = geometry();
    let len = DT / slots as f64;
    let tol = 1e-6;
    check_schedule(&out.schedule, t0, DT, g.f_max);
    assert!(out.schedule.max_simultaneous() <= 1, "{:?}", out.schedule);
    assert!(!out.stats.fallback);
    for f in &out.schedule.firings {
        let start = (f.t_on - t0) / len;
        assert!((start - start.round()).abs() < 1e-9, "{f:?} off the grid");
        let pieces = (f.t_off - f.t_on) / len;
        let whole = (pieces + 1e-9).floor();
        let last = (pieces - whole) * len;
        assert!(
            last <= tol || last >= t_min - tol,
            "{f:?}: piece of {last} s below t_min = {t_min} s"
        );
        assert!(
            whole >= 1.0 || last >= t_min - tol,
            "{f:?} shorter than {t_min} s"
        );
        assert_eq!(f.thrust, g.f_max);
    }
}

/// Commands of every kind: random loads from light to saturated (`‖u_i‖` up to 1.5 f_max),
/// one thruster, all four, zero, and exactly realisable on-times on slot boundaries and at
/// `t_min` (ties between count choices).
fn mixed_commands(rng: &mut SplitMix64, n: usize, slots: usize, t_min: f64) -> Vec<InputVector> {
    let g = geometry();
    let len = DT / slots as f64;
    (0..n)
        .map(|k| match k % 8 {
            0 => InputVector::zeros(),
            1 => {
                let mut u = InputVector::zeros();
                let i = (rng.next_u64() % 4) as usize;
                let m = rng.uniform() * 1.2 * g.f_max;
                set_thruster(&mut u, i, m, rng.uniform() * FRAC_PI_2);
                u
            }
            2 => random_command(rng, g.f_max, 1.5, 0.0),
            3 => {
                // On-times on slot boundaries or at t_min: several count choices tie.
                let mut u = InputVector::zeros();
                for i in 0..4 {
                    let whole = (rng.next_u64() % 4) as f64;
                    let on = if rng.uniform() < 0.5 {
                        whole * len
                    } else {
                        t_min + whole * len
                    };
                    let on = on.min(DT / 4.0);
                    set_thruster(&mut u, i, on / DT * g.f_max, rng.uniform() * FRAC_PI_2);
                }
                u
            }
            4 => random_command(rng, g.f_max, 0.03, 0.3),
            5 => random_command(rng, g.f_max, 0.25, 0.0),
            6 => random_command(rng, g.f_max, 0.6, 0.25),
            _ => random_command(rng, g.f_max, 0.1, 0.5),
        })
        .collect()
}

/// The exact solver's objective (L1 mismatch plus the on-time term) against HiGHS's on
/// `per_config` periods of each slot count in `slots` at `t_min` (`None`: one slot length).
fn exact_matches_highs(seed: u64, slots: &[usize], t_min: Option<f64>, per_config: usize) {
    let mut rng = SplitMix64::new(seed);
    let (mut n, mut worst_above, mut worst_below, mut worst_rel) = (0, 0.0f64, 0.0f64, 0.0f64);
    for &s in slots {
        let t_min = t_min.unwrap_or(DT / s as f64);
        let mut exact = grid_milp(MilpExactSolver::Exact, s, t_min);
        let mut highs = grid_milp(MilpExactSolver::Highs, s, t_min);
        for (k, u) in mixed_commands(&mut rng, per_config, s, t_min)
            .iter()
            .enumerate()
        {
            // At t0 = 0 switching times resolve 1e-12 s, far below the compared tolerance.
            let t0 = 0.0;
            let a = exact.schedule(u, t0, DT).unwrap();
            let b = highs.schedule(u, t0, DT).unwrap();
            check_grid(&a, t0, s, t_min);
            check_grid(&b, t0, s, t_min);
            let (oa, ob) = (
                exact.objective(&a.schedule, u, DT),
                highs.objective(&b.schedule, u, DT),
            );
            // Exact never worse than HiGHS beyond rounding; HiGHS within its own
            // feasibility tolerances (its on-times carry residuals of order 1e-12 s).
            let tol = 1e-9 * oa.max(ob);
            assert!(
                oa <= ob + tol + 1e-12 && ob <= oa + tol + 1e-11,
                "S = {s}, t_min = {t_min}, period {k}: exact {oa} vs HiGHS {ob} N s for {u:?}"
            );
            worst_above = worst_above.max(oa - ob);
            worst_below = worst_below.max(ob - oa);
            worst_rel = worst_rel.max((oa - ob).abs() / oa.max(ob).max(1e-300));
            n += 1;
        }
        assert_eq!(exact.fallbacks() + highs.fallbacks(), 0);
    }
    println!(
        "exact vs HiGHS, S = {slots:?}, t_min = {t_min:?}: {n} periods; exact above HiGHS by \
         at most {worst_above:.1e} N s, below by at most {worst_below:.1e} N s; largest \
         relative difference {worst_rel:.1e}"
    );
}

#[test]
fn exact_solver_matches_highs_without_minimum_on_time() {
    exact_matches_highs(21, &[1, 3, 10, 16], Some(0.0), 40);
}

#[test]
fn exact_solver_matches_highs_with_minimum_on_time() {
    exact_matches_highs(22, &[2, 6, 10, 20], Some(30.0), 40);
}

#[test]
fn exact_solver_matches_highs_with_whole_slots_only() {
    // t_min = L: every piece is a full slot.
    exact_matches_highs(23, &[1, 4, 10, 12], None, 40);
}

/// The schedule of fixed counts `n_i` and on-times `T_i`, laid out like the MILP's (thrusters
/// in order, full slots first).
fn grid_schedule(
    u: &InputVector,
    counts: &[usize; 4],
    totals: &[f64; 4],
    slots: usize,
) -> FiringSchedule {
    let g = geometry();
    let len = DT / slots as f64;
    let mut firings = Vec::new();
    let mut s = 0;
    for i in 0..4 {
        if counts[i] == 0 || totals[i] <= 0.0 {
            continue;
        }
        let t_on = s as f64 * len;
        firings.push(Firing {
            thruster: i,
            t_on,
            t_off: t_on + totals[i].min(counts[i] as f64 * len),
            gamma: u[2 * i].atan2(u[2 * i + 1]),
            thrust: g.f_max,
        });
        s += counts[i];
    }
    assert!(s <= slots);
    FiringSchedule {
        t0: 0.0,
        dt: DT,
        firings,
    }
}

#[test]
fn exact_solver_beats_rounded_counts() {
    let g = geometry();
    let len = DT / 10.0;
    let mut exact = grid_milp(MilpExactSolver::Exact, 10, 30.0);
    let mut highs = grid_milp(MilpExactSolver::Highs, 10, 30.0);
    // Four on-times of 0.24 Δt need 12 of 10 slots: rounding every count down to 2 leaves two
    // slots unused, the optimum gives them to two of the thrusters.
    let mut u = InputVector::zeros();
    for (i, gamma) in [0.3, 0.9, 0.5, 1.2].into_iter().enumerate() {
        set_thruster(&mut u, i, 0.24 * g.f_max, gamma);
    }
    let a = exact.schedule(&u, 0.0, DT).unwrap();
    let b = highs.schedule(&u, 0.0, DT).unwrap();
    let (oa, ob) = (
        exact.objective(&a.schedule, &u, DT),
        highs.objective(&b.schedule, &u, DT),
    );
    let down = grid_schedule(&u, &[2; 4], &[2.0 * len; 4], 10);
    let od = exact.objective(&down, &u, DT);
    println!("0.24 Δt each: exact {oa:.6}, HiGHS {ob:.6}, counts rounded down {od:.6} N s");
    assert!((oa - ob).abs() <= 1e-9 * ob + 1e-12, "{oa} vs {ob}");
    assert!(oa < 0.9 * od, "{oa} not below the rounded-down {od}");

    // Whole slots only: rounding each commanded on-time to the nearest count (and trimming
    // the largest counts to fit) is strictly worse than the joint optimum in many periods,
    // never better.
    let mut exact = grid_milp(MilpExactSolver::Exact, 10, len);
    let mut rng = SplitMix64::new(24);
    let (mut strictly_better, mut n) = (0, 0);
    for k in 0..200 {
        let u = random_command(&mut rng, g.f_max, [0.2, 0.4, 0.7][k % 3], 0.2);
        let on: [f64; 4] =
            std::array::from_fn(|i| (u[2 * i].hypot(u[2 * i + 1]).min(g.f_max)) / g.f_max * DT);
        let mut counts = on.map(|t| (t / len).round() as usize);
        while counts.iter().sum::<usize>() > 10 {
            let i = (0..4).max_by_key(|&i| (counts[i], 4 - i)).unwrap();
            counts[i] -= 1;
        }
        let rounded = grid_schedule(&u, &counts, &counts.map(|c| c as f64 * len), 10);
        let a = exact.schedule(&u, 0.0, DT).unwrap();
        let (oa, or) = (
            exact.objective(&a.schedule, &u, DT),
            exact.objective(&rounded, &u, DT),
        );
        assert!(
            oa <= or + 1e-9 * or + 1e-12,
            "period {k}: exact {oa} > rounded {or}"
        );
        strictly_better += usize::from(oa < or * (1.0 - 1e-6));
        n += 1;
    }
    println!("whole slots: exact strictly better than rounded counts in {strictly_better} of {n}");
    assert!(strictly_better > 20, "only {strictly_better} of {n}");
}

#[test]
fn exact_solver_is_deterministic() {
    let mut rng = SplitMix64::new(25);
    let mut a = grid_milp(MilpExactSolver::Exact, 10, 30.0);
    let mut b = grid_milp(MilpExactSolver::Exact, 10, 30.0);
    for (k, u) in mixed_commands(&mut rng, 40, 10, 30.0).iter().enumerate() {
        let t0 = k as f64 * DT;
        let x = a.schedule(u, t0, DT).unwrap();
        let y = b.schedule(u, t0, DT).unwrap();
        let z = a.schedule(u, t0, DT).unwrap();
        assert_eq!(x.schedule, y.schedule);
        assert_eq!(x.schedule, z.schedule);
        let gamma: [f64; 4] = std::array::from_fn(|i| {
            if u[2 * i] == 0.0 && u[2 * i + 1] == 0.0 {
                0.0
            } else {
                u[2 * i].atan2(u[2 * i + 1])
            }
        });
        let p = a.aggregated_problem(u, DT, &gamma);
        let (s1, s2) = (p.solve(None), p.solve(None));
        assert_eq!(s1, s2);
        let Outcome::Optimal(sol) = s1 else {
            panic!("period {k}: {s1:?}")
        };
        assert!(sol.counts.iter().sum::<usize>() <= 10);
    }
}

#[test]
fn both_solvers_fall_back_at_the_time_limit() {
    let g = geometry();
    let mut rng = SplitMix64::new(26);
    let mut reference = pwm1(30.0);
    for solver in MilpExactSolver::ALL {
        let mut q = milp(MilpExactConfig {
            time_limit_s: 1e-9,
            solver,
            ..MilpExactConfig::default()
        });
        let u = random_command(&mut rng, g.f_max, 0.5, 0.0);
        let out = q.schedule(&u, 0.0, DT).unwrap();
        assert!(out.stats.fallback, "{solver}");
        assert_eq!(
            out.schedule,
            reference.schedule(&u, 0.0, DT).unwrap().schedule
        );
        assert_eq!(q.fallbacks(), 1);
    }
}

#[test]
fn solver_is_configured_by_name() {
    assert_eq!(MilpExactConfig::default().solver, MilpExactSolver::Exact);
    let c: MilpExactConfig = toml::from_str("solver = \"highs\"").unwrap();
    assert_eq!(c.solver, MilpExactSolver::Highs);
    let c: MilpExactConfig = toml::from_str("solver = \"exact\"").unwrap();
    assert_eq!(c.solver, MilpExactSolver::Exact);
    let text = toml::to_string(&MilpExactConfig {
        solver: MilpExactSolver::Highs,
        ..MilpExactConfig::default()
    })
    .unwrap();
    assert!(text.contains("solver = \"highs\""), "{text}");
    for bad in ["solver = \"fast\"", "solver = \"HiGHS\"", "solver = 1"] {
        let e = toml::from_str::<MilpExactConfig>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("solver"), "{bad}: {e}");
    }
    let e = toml::from_str::<MilpExactConfig>("solver = \"fast\"")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("quantizer.milp_exact.solver") && e.contains("fast"),
        "{e}"
    );
    let e = MilpExactSolver::parse("gurobi").unwrap_err().to_string();
    assert!(
        e.contains("quantizer.milp_exact.solver") && e.contains("gurobi") && e.contains("highs"),
        "{e}"
    );
    // HiGHS still schedules through the registry's settings table.
    let mut q = milp(toml::from_str("solver = \"highs\"").unwrap());
    let u = InputVector::from_element(0.3 * geometry().f_max);
    let out = q.schedule(&u, 0.0, DT).unwrap();
    check_milp(&out, 0.0, 30.0);
    assert!(!out.stats.fallback);
}

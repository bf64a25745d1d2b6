//! Sigma-delta: bounded residual, cumulative tracking, sub-bit commands eventually fire.

use crate::common;

use common::*;
use geokeep_model::error::{Checked, Validate};
use geokeep_model::linear::InputVector;
use geokeep_quantizers::sigma_delta::{SigmaDelta, SigmaDeltaConfig};
use geokeep_quantizers::Quantizer;
use std::f64::consts::FRAC_PI_2;

fn sd() -> SigmaDelta {
    SigmaDelta::new(
        Checked::new(SigmaDeltaConfig::default(), "quantizer.sigma_delta").unwrap(),
        &geometry(),
    )
}

fn norm2(r: [f64; 2]) -> f64 {
    (r[0] * r[0] + r[1] * r[1]).sqrt()
}

/// Runs `n` random periods; returns (worst ‖r‖ / bound, worst cumulative tracking error
/// ‖Σ u Δt − delivered − discarded‖ − ‖r‖, worst ‖Σ u Δt − delivered‖ / bound).
fn run(q: &mut SigmaDelta, n: usize, seed: u64, mix: &[(f64, f64)]) -> (f64, f64, f64) {
    let g = geometry();
    let q_bit = SigmaDeltaConfig::default().min_on_time_s;
    let mut rng = SplitMix64::new(seed);
    let bound = q.residual_bound(DT);
    let (mut commanded, mut delivered) = (InputVector::zeros(), InputVector::zeros());
    let (mut worst_r, mut worst_identity, mut worst_track) = (0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let (scale, p_off) = mix[k % mix.len()];
        let u = random_command(&mut rng, g.f_max, scale, p_off);
        let t0 = k as f64 * DT;
        let out = q.schedule(&u, t0, DT).unwrap();
        check_schedule(&out.schedule, t0, DT, g.f_max);
        assert!(out.schedule.max_simultaneous() <= 1);
        for f in &out.schedule.firings {
            let bits = (f.t_off - f.t_on) / q_bit;
            assert!(
                (bits - bits.round()).abs() < 1e-6 && bits.round() >= 1.0,
                "{f:?}"
            );
            // The floor keeps the feedback inside the commands' cone.
            assert!((-1e-12..=FRAC_PI_2 + 1e-12).contains(&f.gamma), "{f:?}");
        }
        commanded += limited(&u, g.f_max) * DT;
        delivered += out.schedule.impulse();
        let r = q.residual();
        let x = q.discarded();
        for i in 0..4 {
            worst_r = worst_r.max(norm2(r[i]) / bound);
            let gap = [
                commanded[2 * i] - delivered[2 * i] - x[2 * i],
                commanded[2 * i + 1] - delivered[2 * i + 1] - x[2 * i + 1],
            ];
            let id = [gap[0] - r[i][0], gap[1] - r[i][1]];
            worst_identity = worst_identity.max(norm2(id));
            let track = [
                commanded[2 * i] - delivered[2 * i],
                commanded[2 * i + 1] - delivered[2 * i + 1],
            ];
            worst_track = worst_track.max(norm2(track) / bound);
        }
    }
    (worst_r, worst_identity, worst_track)
}

#[test]
fn residual_stays_bounded_over_random_commands() {
    let mut q = sd();
    // Many commands below the minimum impulse bit (‖u‖ Δt < 60 s · f_max needs
    // ‖u‖ < f_max / 60), ordinary ones, and some above the period's capacity.
    // The overload comes in runs of three periods, long enough to reach the bound.
    let mix = [
        (0.005, 0.3),
        (0.01, 0.0),
        (0.002, 0.5),
        (0.2, 0.3),
        (0.05, 0.0),
        (0.003, 0.0),
        (0.01, 0.5),
        (1.2, 0.0),
        (1.2, 0.0),
        (1.2, 0.0),
    ];
    let (worst_r, worst_identity, worst_track) = run(&mut q, 10_000, 4, &mix);
    println!(
        "sigma-delta, 10^4 periods with overload: worst ‖r‖ = {worst_r:.4} of the bound \
         {:.0} N s, clamps {}, bookkeeping error {worst_identity:.2e} N s, worst \
         ‖Σ(commanded − delivered)‖ = {worst_track:.3} bounds (includes the discarded impulse)",
        q.residual_bound(DT),
        q.residual_clamps()
    );
    assert!(worst_r <= 1.0 + 1e-12, "residual {worst_r} of the bound");
    // Σ u Δt = delivered + r + discarded: the cumulative delivered impulse plus what the clamp
    // threw away tracks the cumulative command within the residual bound.
    assert!(
        worst_identity < 1e-6,
        "bookkeeping error {worst_identity} N s"
    );
    assert!(
        q.residual_clamps() > 0,
        "the overload mix should have hit the bound"
    );
}

#[test]
fn cumulative_impulse_tracks_the_command_within_capacity() {
    let mut q = sd();
    // Σ ‖u_i‖ ≤ 0.6 f_max: never more than the period holds, so nothing is ever discarded.
    let mix = [
        (0.005, 0.3),
        (0.01, 0.0),
        (0.002, 0.5),
        (0.1, 0.3),
        (0.05, 0.0),
    ];
    let (worst_r, _, worst_track) = run(&mut q, 10_000, 5, &mix);
    let bit = geometry().f_max * SigmaDeltaConfig::default().min_on_time_s;
    let bound = q.residual_bound(DT);
    println!(
        "sigma-delta, 10^4 periods within capacity: worst ‖r‖ = {:.3} N s (bit {bit} N s, \
         bound {bound} N s), worst cumulative tracking error {:.3} N s",
        worst_r * bound,
        worst_track * bound
    );
    assert_eq!(q.residual_clamps(), 0);
    assert_eq!(q.discarded(), InputVector::zeros());
    // Floor rounding without overflow leaves less than one bit per thruster.
    assert!(worst_r * bound < bit * (1.0 + 1e-9));
    assert!(worst_track * bound < bit * (1.0 + 1e-9));
}

#[test]
fn tiny_constant_command_eventually_fires() {
    let g = geometry();
    let mut q = sd();
    let mut u = InputVector::zeros();
    let gamma = 0.3;
    // 1 % of f_max: 36 s of on-time per period, below the 60 s bit.
    set_thruster(&mut u, 1, 0.01 * g.f_max, gamma);
    let mut first = None;
    let mut delivered = InputVector::zeros();
    let n = 600;
    for k in 0..n {
        let out = q.schedule(&u, k as f64 * DT, DT).unwrap();
        if !out.schedule.firings.is_empty() && first.is_none() {
            first = Some(k);
        }
        for f in &out.schedule.firings {
            assert_eq!(f.thruster, 1);
            assert!((f.gamma - gamma).abs() < 1e-12);
            assert!((f.t_off - f.t_on - 60.0).abs() < 1e-9);
        }
        delivered += out.schedule.impulse();
    }
    assert_eq!(
        first,
        Some(1),
        "fires in the second period (36 + 36 ≥ 60 s)"
    );
    let err = max_abs_diff(&delivered, &(u * DT * n as f64));
    assert!(err < 60.0 * g.f_max, "cumulative error {err} N s");
    q.reset();
    assert_eq!(q.residual(), [[0.0; 2]; 4]);
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert!(out.schedule.firings.is_empty());
    assert_eq!(out.stats.below_min_on_time, 1);
}

#[test]
fn overflow_is_refitted_to_whole_bits() {
    let g = geometry();
    let mut q = sd();
    let u = InputVector::from_element(g.f_max / 2f64.sqrt()); // ‖u_i‖ = f_max for all four
    let out = q.schedule(&u, 0.0, DT).unwrap();
    assert!(out.stats.overflowed);
    assert_eq!(out.schedule.on_time(), [900.0; 4]);
    assert!((out.schedule.on_time().iter().sum::<f64>() - DT).abs() < 1e-9);
    // 2700 s of each thruster's impulse is carried, clamped to one period of full thrust.
    for r in q.residual() {
        assert!((norm2(r) - 270.0).abs() < 1e-9);
    }
    assert_eq!(q.residual_clamps(), 0);
    // Next period 630 N s are wanted, 90 delivered: 540 > 360 is clamped.
    let out = q.schedule(&u, DT, DT).unwrap();
    assert!(out.stats.overflowed);
    for r in q.residual() {
        assert!((norm2(r) - 360.0).abs() < 1e-9);
    }
    assert_eq!(q.residual_clamps(), 4);
    let discarded = q.discarded();
    for i in 0..4 {
        assert!((norm2([discarded[2 * i], discarded[2 * i + 1]]) - 180.0).abs() < 1e-9);
    }
}

#[test]
fn config_is_validated() {
    let bad = SigmaDeltaConfig {
        residual_limit_periods: 0.0,
        ..SigmaDeltaConfig::default()
    };
    let e = bad
        .validate("quantizer.sigma_delta")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("quantizer.sigma_delta.residual_limit_periods"),
        "{e}"
    );
    let bad = SigmaDeltaConfig {
        min_on_time_s: f64::NAN,
        ..SigmaDeltaConfig::default()
    };
    assert!(Checked::new(bad, "quantizer.sigma_delta").is_err());
    assert!(toml::from_str::<SigmaDeltaConfig>("min_on_time = 1.0").is_err());
    assert_eq!(sd().name(), "sigma-delta");
}

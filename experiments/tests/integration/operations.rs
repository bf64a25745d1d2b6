//! Thruster operations in the closed loop (docs/architecture.md §8) over short spans: no thrust
//! in a forbidden shadow on the truth, nothing from a thruster in outage, the minimum on/off
//! times and the daily limit in every firing log, across period boundaries.

use crate::common;

use common::run_days;
use geokeep_experiments::config::Config;
use geokeep_model::constants::DAY_S;
use geokeep_model::operations::{EclipseRule, Outage};
use geokeep_quantizers::QuantizerKind;
use geokeep_sim::operations::burns_per_thruster;

/// The paper's scenario in the spring eclipse season.
fn in_season() -> Config {
    let mut c = Config::builtin("paper").unwrap();
    c.scenario.epoch_utc = "2017-03-12T12:00:00Z".into();
    c
}

#[test]
fn a_forbidden_eclipse_gets_no_thrust_in_the_shadow_on_the_truth() {
    let allowed = run_days(&in_season(), 2.0, 2.0).0;
    let mut c = in_season();
    c.operations.eclipse = EclipseRule::Forbidden;
    let (forbidden, out) = run_days(&c, 2.0, 2.0);
    let lit: f64 = allowed.operations.shadow_on_time_s.iter().sum();
    let dark: f64 = forbidden.operations.shadow_on_time_s.iter().sum();
    println!(
        "shadow on-time allowed {lit:.1} s, forbidden {dark:.3} s; Δv {:.2} / {:.2} m/s/yr; \
         dropped {:.2e}",
        allowed.metrics.delta_v_m_s.total_per_year,
        forbidden.metrics.delta_v_m_s.total_per_year,
        forbidden.operations.dropped_share
    );
    assert!(lit > 100.0, "the paper's PWM fires in the shadow: {lit} s");
    assert_eq!(dark, 0.0);
    // The planners knew the shadow: the physics had (almost) nothing to cut.
    assert!(forbidden.operations.dropped_share < 1e-3);
    let sk = forbidden.metrics.station_keeping.time_outside_fraction;
    println!("station outside {sk}");
    assert!(sk == 0.0);
    assert!(!out.firings.is_empty());
}

#[test]
fn a_thruster_in_outage_never_fires_and_an_unknown_one_is_dropped_until_detected() {
    let outage = |known: bool| Outage {
        thruster: 1,
        from_day: 1.0,
        to_day: None,
        known_to_controller: known,
        detection_delay_h: 18.0,
    };
    for known in [true, false] {
        let mut c = Config::builtin("paper").unwrap();
        c.operations.outage = vec![outage(known)];
        let (s, out) = run_days(&c, 2.0, 2.0);
        let late = out
            .firings
            .iter()
            .filter(|f| f.thruster == 0 && f.t_off > DAY_S + 1e-9)
            .count();
        assert_eq!(late, 0, "known = {known}: thruster 1 fired in its outage");
        let dropped = s.operations.dropped_impulse_n_s[0];
        println!(
            "known = {known}: dropped {dropped:.3} N s, {:?}",
            s.warnings
        );
        if known {
            assert_eq!(dropped, 0.0);
        } else {
            // Until the detection 18 h later the controller plans with it.
            assert!(dropped > 0.0);
        }
        assert_eq!(s.operations.dropped_impulse_n_s[1..], [0.0; 3]);
    }
}

#[test]
fn minimum_on_and_off_times_and_the_daily_limit_hold_across_period_boundaries() {
    for q in [QuantizerKind::Pwm, QuantizerKind::SigmaDelta] {
        let mut c = Config::builtin("paper").unwrap();
        c.quantizer.kind = q;
        c.operations.min_on_time_s = 600.0;
        c.operations.min_off_time_s = 1800.0;
        c.operations.max_ignitions_per_day = 6;
        let (s, out) = run_days(&c, 2.0, 2.0);
        let burns = burns_per_thruster(&out.firings);
        let t_end = 2.0 * DAY_S;
        let mut across = 0;
        for (i, b) in burns.iter().enumerate() {
            for (k, burn) in b.iter().enumerate() {
                // The last burn may be cut by the end of the run.
                if burn.end < t_end - 1e-3 {
                    let len = burn.end - burn.start;
                    assert!(
                        len >= 600.0 - 1e-6,
                        "{q:?}: thruster {} burn of {len} s",
                        i + 1
                    );
                }
                if k > 0 {
                    let gap = burn.start - b[k - 1].end;
                    assert!(
                        gap >= 1800.0 - 1e-6,
                        "{q:?}: thruster {} gap {gap} s",
                        i + 1
                    );
                }
                let boundary = (burn.start / 3600.0).ceil() * 3600.0;
                across += usize::from(boundary < burn.end - 1e-3);
            }
        }
        println!(
            "{q:?}: ignitions {:?}, per day max {:?}, shortest burn {:?}, {across} burns across \
             a period boundary; Δv {:.2} m/s/yr",
            s.operations.ignitions_per_thruster,
            s.operations.ignitions_per_day_max,
            s.operations.shortest_burn_s,
            s.metrics.delta_v_m_s.total_per_year
        );
        assert!(s.operations.ignitions_per_day_max.iter().all(|&n| n <= 6));
        assert!(across > 0, "{q:?}: no burn crossed a period boundary");
    }
}

#[test]
fn a_price_on_ignitions_alone_reaches_the_milp_mpc_and_saves_ignitions() {
    let ignitions = |cost: f64| {
        let mut c = Config::builtin("operations").unwrap();
        // Eclipses allowed: the price is the only rule.
        c.operations.eclipse = EclipseRule::Allowed;
        c.operations.ignition_cost = cost;
        let (s, _) = run_days(&c, 4.0, 4.0);
        assert_eq!(s.metrics.station_keeping.time_outside_fraction, 0.0);
        s.operations.ignitions_per_thruster.iter().sum::<u64>()
    };
    let (free, priced) = (ignitions(0.0), ignitions(500.0));
    println!("4 days: {free} ignitions free, {priced} at a price of 500");
    assert!(priced < free, "{priced} ≥ {free}");
}

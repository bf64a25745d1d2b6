//! Ground in the loop on short runs (docs/ground.md): tables uploaded at contacts and executed
//! as uploaded, a missed contact flown on the previous plan, the thrusters off past a plan's
//! end, `[ground]` absent or on board leaving the run as it was, and bad values rejected.

use crate::common::config;
use geokeep_experiments::config::Config;
use geokeep_experiments::run::run;
use geokeep_model::constants::DAY_S;
use geokeep_sim::{Protocol, RunOutput};

fn days(toml: &str, days: f64) -> RunOutput {
    let protocol = Protocol {
        days,
        scored_days: days,
    };
    run(&config(toml), protocol, |_| {}).unwrap().1
}

/// Daily contacts on `ground-weekly` with two-day plans.
const DAILY: &str = "[scenario]\nname = \"ground-weekly\"\n\
                     [ground]\nupload_period_h = 24\nplan_days = 2\n";

/// The firings of `out` that start in `[t0, t1)`.
fn firings_in(out: &RunOutput, t0: f64, t1: f64) -> Vec<geokeep_model::truth::Firing> {
    out.firings
        .iter()
        .filter(|f| f.t_on >= t0 && f.t_on < t1)
        .cloned()
        .collect()
}

#[test]
fn the_delivered_firings_are_the_uploaded_tables() {
    let out = days(DAILY, 3.0);
    let g = out.ground.as_ref().unwrap();
    assert_eq!(g.summary.contacts, 3);
    assert_eq!(g.summary.uploads, 3);
    assert_eq!(g.summary.missed_uploads, 0);
    assert!(g.summary.od_solutions >= 2, "{:?}", g.summary);
    for (k, table) in g.uploads.iter().enumerate() {
        let (t0, t1) = (k as f64 * DAY_S, (k + 1) as f64 * DAY_S);
        let uploaded: Vec<_> = table.firings().filter(|f| f.t_on < t1).cloned().collect();
        // No thruster errors and no eclipse in January: delivered exactly as uploaded.
        assert_eq!(firings_in(&out, t0, t1), uploaded, "day {k}");
    }
    assert!(!out.firings.is_empty());
    assert!((g.summary.delivered_over_planned_impulse - 1.0).abs() < 1e-12);
    // Every contact after the first has an arc and a determination.
    for c in &g.contacts[1..] {
        assert_eq!(c.od, 1);
        assert!(c.measurements > 100, "{c:?}");
        assert!(c.error_along_m.abs() < 100.0, "{c:?}");
    }
}

#[test]
fn with_thruster_errors_the_delivered_firings_are_the_table_within_them() {
    let toml = format!("{DAILY}[uncertainty]\nthrust_noise_sigma = 0.02\nseed = 3\n");
    let out = days(&toml, 2.0);
    let g = out.ground.as_ref().unwrap();
    let table = &g.uploads[0];
    let uploaded: Vec<_> = table
        .firings()
        .filter(|f| f.t_on < DAY_S)
        .cloned()
        .collect();
    let delivered = firings_in(&out, 0.0, DAY_S);
    assert_eq!(delivered.len(), uploaded.len());
    for (d, u) in delivered.iter().zip(&uploaded) {
        assert_eq!((d.thruster, d.t_on, d.t_off), (u.thruster, u.t_on, u.t_off));
        let rel = d.thrust / u.thrust - 1.0;
        assert!(rel.abs() < 0.2, "thrust error {rel}");
    }
    let ratio = g.summary.delivered_over_planned_impulse;
    assert!((ratio - 1.0).abs() < 0.1 && ratio != 1.0, "{ratio}");
}

#[test]
fn a_missed_upload_continues_the_previous_plan() {
    let toml = format!("{DAILY}missed_uploads = [1]\n");
    let out = days(&toml, 3.0);
    let g = out.ground.as_ref().unwrap();
    assert_eq!(g.summary.uploads, 2);
    assert_eq!(g.summary.missed_uploads, 1);
    assert_eq!(g.contacts[1].uploaded, 0);
    assert_eq!(g.summary.longest_open_loop_h, 48.0);
    // Day 1 is flown on the table of contact 0, its second day.
    let plan0: Vec<_> = g.uploads[0]
        .firings()
        .filter(|f| f.t_on >= DAY_S && f.t_on < 2.0 * DAY_S)
        .cloned()
        .collect();
    assert!(!plan0.is_empty());
    assert_eq!(firings_in(&out, DAY_S, 2.0 * DAY_S), plan0);
    assert_eq!(g.uploads[1].contact, 2);
    assert!(
        g.warnings.iter().any(|w| w.contains("contact 1")),
        "{:?}",
        g.warnings
    );
}

#[test]
fn past_the_plan_the_thrusters_stay_off_and_a_warning_says_so() {
    let toml = "[scenario]\nname = \"ground-weekly\"\n\
                [ground]\nupload_period_h = 24\nplan_days = 1\nmissed_uploads = [1]\n";
    let out = days(toml, 2.0);
    let g = out.ground.as_ref().unwrap();
    assert!(firings_in(&out, DAY_S, 2.0 * DAY_S).is_empty());
    assert_eq!(g.summary.periods_past_plan_end, 24);
    assert!(
        g.warnings.iter().any(|w| w.contains("thrusters stay off")),
        "{:?}",
        g.warnings
    );
}

#[test]
fn ground_absent_or_on_board_is_the_run_of_before() {
    let base = days("", 1.0);
    assert!(base.ground.is_none());
    let onboard = days(
        "[ground]\nplanning = \"onboard\"\nupload_period_h = 24\n",
        1.0,
    );
    assert!(onboard.ground.is_none());
    let csv = |o: &RunOutput| {
        let mut w = Vec::new();
        geokeep_sim::timeseries::write(&mut w, &o.periods).unwrap();
        w
    };
    assert_eq!(csv(&base), csv(&onboard));
    assert_eq!(base.firings, onboard.firings);
    assert!(!Config::default().to_toml().contains("ground"));
}

#[test]
fn bad_ground_values_are_rejected_naming_the_field_and_the_value() {
    let cases = [
        (
            "[ground]\nupload_period_h = 0\n",
            "ground.upload_period_h",
            "0",
        ),
        (
            "[ground]\nupload_period_h = 168\nplan_days = 3\n",
            "ground.plan_days",
            "3",
        ),
        (
            "[ground]\nupload_period_h = 1.5\n",
            "ground.upload_period_h",
            "1.5",
        ),
        (
            "[ground]\nplanning = \"ground\"\n[ground.tracking]\nrange_sigma_m = -1\n",
            "ground.tracking.range_sigma_m",
            "-1",
        ),
        (
            "[ground]\nplanning = \"ground\"\n[[ground.tracking.stations]]\nname = \"Hawaii\"\n\
             lon_deg = -155.0\nlat_deg = 19.8\nalt_m = 0\n",
            "ground.tracking.stations[0]",
            "Hawaii",
        ),
    ];
    for (toml, field, value) in cases {
        let err = Config::from_toml_str(toml, "<test>")
            .unwrap_err()
            .to_string();
        assert!(err.contains(field), "{toml}: {err}");
        assert!(err.contains(value), "{toml}: {err}");
    }
}

#[test]
fn before_the_first_contact_the_thrusters_are_off_and_nothing_warns() {
    let toml = "[scenario]\nname = \"ground-weekly\"\n\
                [ground]\nupload_period_h = 24\nfirst_upload_h = 24\nplan_days = 1\n";
    let out = days(toml, 2.0);
    let g = out.ground.as_ref().unwrap();
    assert!(firings_in(&out, 0.0, DAY_S).is_empty());
    assert!(!firings_in(&out, DAY_S, 2.0 * DAY_S).is_empty());
    assert_eq!(g.summary.uploads, 1);
    assert_eq!(g.uploads[0].t0, DAY_S);
    assert_eq!(g.summary.periods_past_plan_end, 0);
    assert!(g.warnings.is_empty(), "{:?}", g.warnings);
    // The first contact has a day of tracking behind it.
    assert_eq!(g.contacts[0].od, 1);
}

//! Co-location (`[fleet]`, docs/fleet.md): a fleet of one is the satellite alone, the closest
//! approach is the minimum of `separation.csv`, the same seed gives the same fleet, bad fleets
//! are refused naming the satellite and the field, e/i separation keeps the satellites apart
//! where the centre strategy does not, coordination keeps apart a pair that e/i separation
//! lets come closer than the threshold, and one at a time means no two firings overlap.

use crate::common::config;
use geokeep_experiments::config::{CheckedConfig, Config};
use geokeep_experiments::fleet::{run_fleet, run_fleet_with, write_fleet_outputs, FleetRun};
use geokeep_experiments::run::{run, write_outputs, Summary};
use geokeep_experiments::scenario::Scenario;
use geokeep_experiments::scratch::tempdir;
use geokeep_sim::Protocol;
use std::path::Path;

const SHORT: Protocol = Protocol {
    days: 2.0,
    scored_days: 1.0,
};

fn fleet(cfg: &CheckedConfig, protocol: Protocol) -> (Summary, FleetRun) {
    run_fleet(cfg, protocol, |_| {}).unwrap()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_fleet_of_one_is_the_satellite_alone_bit_for_bit() {
    let one = config("[fleet]\ncount = 1\n");
    let solo = config("[windows]\nlongitude_deg = 0.1\nlatitude_deg = 0.1\n");
    let (fs, frun) = fleet(&one, SHORT);
    let (ss, sout) = run(&solo, SHORT, |_| {}).unwrap();
    let dir = tempdir().unwrap();
    write_fleet_outputs(dir.path(), &one, &fs, &frun).unwrap();
    write_outputs(&dir.path().join("solo"), &solo, &ss, &sout).unwrap();
    let sat = dir.path().join("sat-1");
    for file in ["config.toml", "timeseries.csv", "firings.csv"] {
        assert_eq!(
            read(&sat.join(file)),
            read(&dir.path().join("solo").join(file)),
            "{file}"
        );
    }
    assert_eq!(
        frun.summaries[0].metrics.delta_v_m_s,
        ss.metrics.delta_v_m_s
    );
    let f = fs.fleet.as_ref().unwrap();
    assert!(f.closest_approach_km.is_nan() && f.satellites.len() == 1);
}

#[test]
fn the_closest_approach_is_the_minimum_of_separation_csv_and_the_seed_repeats_the_run() {
    let cfg = config("[fleet]\ncount = 3\n");
    let (s, r) = fleet(&cfg, SHORT);
    let dir = tempdir().unwrap();
    write_fleet_outputs(dir.path(), &cfg, &s, &r).unwrap();
    let text = read(&dir.path().join("separation.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        [
            "t_s",
            "scored",
            "sat-1-sat-2_km",
            "sat-1-sat-3_km",
            "sat-2-sat-3_km"
        ]
    );
    let (mut min, mut rows, mut scored_rows) = (f64::INFINITY, 0, 0);
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        rows += 1;
        if v[1] == 1.0 {
            scored_rows += 1;
            min = v[2..].iter().copied().fold(min, f64::min);
        }
    }
    // Every 600 s over the 2 days and its end, the scored day's half of them.
    assert_eq!(rows, 2 * 144 + 1);
    assert_eq!(scored_rows, 144 + 1);
    let f = s.fleet.as_ref().unwrap();
    // The file rounds to 0.1 m.
    assert!(
        (f.closest_approach_km - min).abs() <= 5e-5,
        "{} {min}",
        f.closest_approach_km
    );
    assert_eq!(f.satellites.len(), 3);

    // The same configuration, the same fleet.
    let (s2, r2) = fleet(&cfg, SHORT);
    let dir2 = tempdir().unwrap();
    write_fleet_outputs(dir2.path(), &cfg, &s2, &r2).unwrap();
    assert_eq!(read(&dir2.path().join("separation.csv")), text);
    for name in ["sat-1", "sat-2", "sat-3"] {
        let file = Path::new(name).join("timeseries.csv");
        assert_eq!(
            read(&dir.path().join(&file)),
            read(&dir2.path().join(&file))
        );
    }
    // On a longer Sun/Moon table of the same epoch, as a grid shares one among its cells, the
    // fleet is the same to the bit.
    let table = std::sync::Arc::new(Scenario::ephemeris(&cfg, 10.0 * 86_400.0));
    let (_, r3) = run_fleet_with(&cfg, SHORT, Some(table), |_| {}).unwrap();
    assert_eq!(
        r3.output.separation.distance_m,
        r.output.separation.distance_m
    );
}

#[test]
fn e_i_separation_keeps_the_designed_distance_and_the_centre_does_not() {
    let protocol = Protocol {
        days: 3.0,
        scored_days: 2.0,
    };
    let (sep, run_sep) = fleet(&config("[fleet]\ncount = 4\n"), protocol);
    let f = sep.fleet.as_ref().unwrap();
    // 4 satellites at 90° on |δe| = tan(0.1°)/4: the adjacent pairs' δe is √2 · 4.36e-4, a
    // radial separation of 26 km; the truth stays within a tenth of the design.
    assert!((f.design_closest_approach_km - 26.0).abs() < 0.5, "{f:?}");
    assert!(
        f.closest_approach_km > 0.9 * f.design_closest_approach_km,
        "{} against {}",
        f.closest_approach_km,
        f.design_closest_approach_km
    );
    assert_eq!(f.time_below_min_separation_s, 0.0);
    for s in &run_sep.summaries {
        assert_eq!(s.metrics.station_keeping.time_outside_fraction, 0.0);
    }
    // Every satellite started on its target, none at the centre.
    let t0: Vec<f64> = run_sep
        .output
        .members
        .iter()
        .map(|o| o.periods[0].dr_h_m[1])
        .collect();
    assert!(t0.iter().any(|d| d.abs() > 1e4), "{t0:?}");

    let (centre, _) = fleet(
        &config("[fleet]\ncount = 4\nstrategy = \"centre\"\n"),
        protocol,
    );
    let c = centre.fleet.as_ref().unwrap();
    assert!(c.closest_approach_km < 1.0, "{c:?}");
    assert!(c.time_below_min_separation_s > 0.0);
    assert!(centre
        .warnings
        .iter()
        .any(|w| w.contains("closer than 5 km")));
}

/// Two satellites whose targets are designed 4.0 km apart, below the 5 km threshold.
fn close_pair(strategy: &str) -> CheckedConfig {
    config(&format!(
        "[fleet]\nstrategy = \"{strategy}\"\n\
         [[fleet.satellite]]\nname = \"a\"\ndelta_e = [1.0e-4, 0.0]\ndelta_i_deg = [0.0057, 0.0]\n\
         [[fleet.satellite]]\nname = \"b\"\ndelta_e = [1.95e-4, 0.0]\ndelta_i_deg = [0.01114, 0.0]\n"
    ))
}

#[test]
fn coordination_keeps_apart_a_pair_that_e_i_separation_lets_come_too_close() {
    let protocol = Protocol {
        days: 3.0,
        scored_days: 2.0,
    };
    let (sep, _) = fleet(&close_pair("ei-separation"), protocol);
    let (co, run_co) = fleet(&close_pair("coordinated"), protocol);
    let (s, c) = (sep.fleet.as_ref().unwrap(), co.fleet.as_ref().unwrap());
    assert!((s.design_closest_approach_km - 4.0).abs() < 0.05, "{s:?}");
    // Decentralised, each tracks its target: the pair comes within the design, below 5 km,
    // for hours of the scored span.
    assert!(s.closest_approach_km < 4.5, "{s:?}");
    assert!(s.time_below_min_separation_s > 6.0 * 3600.0, "{s:?}");
    // Coordinated, the keep-out rows hold the pair at the threshold (soft, linearised, on
    // predictions one period old: within a few per cent of it, and below it for 1.3 h of the
    // 11.5 h), at the cost of leaving the targets.
    assert!(c.closest_approach_km > 4.8, "{c:?}");
    assert!(
        c.time_below_min_separation_s < 0.2 * s.time_below_min_separation_s,
        "{} s below against {} s",
        c.time_below_min_separation_s,
        s.time_below_min_separation_s
    );
    for sat in &run_co.summaries {
        assert_eq!(sat.metrics.station_keeping.time_outside_fraction, 0.0);
    }
    assert_eq!(c.strategy, "coordinated");
    // Both satellites planned with bounded rows (the pair is always within 2 × 5 km: in
    // most of the 48 scored periods); never without coordination.
    let periods = 48;
    for (sat, e) in c.satellites.iter().zip(&s.satellites) {
        assert!(
            (periods / 2..=periods).contains(&sat.keep_out_periods),
            "{}: {}",
            sat.name,
            sat.keep_out_periods
        );
        assert_eq!(e.keep_out_periods, 0);
    }
}

#[test]
fn coordination_needs_a_controller_with_a_horizon_and_keep_out_rows() {
    let cases = [
        ("[controller]\nkind = \"lqr\"\n", "controller.kind"),
        (
            "[controller.qp_mpc]\nbackend = \"riccati\"\n",
            "controller.qp_mpc.backend",
        ),
        (
            "[controller]\nkind = \"milp-mpc\"\n[controller.milp_mpc]\nbackend = \"highs\"\n",
            "controller.milp_mpc.backend",
        ),
    ];
    for (extra, field) in cases {
        let cfg = config(&format!(
            "{extra}[fleet]\ncount = 2\nstrategy = \"coordinated\"\n"
        ));
        let e = run_fleet(&cfg, SHORT, |_| {})
            .err()
            .expect("refused")
            .to_string();
        assert!(
            e.contains(field) && e.contains("coordinated"),
            "{extra}→ {e}"
        );
    }
}

#[test]
fn one_at_a_time_no_two_satellites_fire_at_once() {
    let cfg = config("[fleet]\ncount = 3\none_at_a_time = true\n");
    let (_, r) = fleet(&cfg, SHORT);
    let mut all: Vec<(f64, f64, usize)> = Vec::new();
    for (j, out) in r.output.members.iter().enumerate() {
        assert!(!out.firings.is_empty(), "satellite {j} never fires");
        all.extend(out.firings.iter().map(|f| (f.t_on, f.t_off, j)));
    }
    all.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Firings of one satellite may overlap (two thrusters); of two satellites never.
    for (k, a) in all.iter().enumerate() {
        for b in &all[k + 1..] {
            if b.0 >= a.1 {
                break;
            }
            assert_eq!(a.2, b.2, "{a:?} and {b:?} overlap");
        }
    }
}

#[test]
fn bad_fleets_are_refused_naming_the_satellite_and_the_field() {
    let cases = [
        (
            "[fleet]\n[[fleet.satellite]]\nname = \"a\"\ndelta_e = [1e-4, 0.0]\n\
             [[fleet.satellite]]\nname = \"b\"\ndelta_e = [1e-4, 0.0]\ndelta_i_deg = [0.0, 0.0]\n\
             [[fleet.satellite]]\nname = \"c\"\ndelta_e = [1e-4, 0.0]\ndelta_i_deg = [0.0, 0.0]\n",
            &[
                "fleet.satellite[c].delta_e",
                "satellite b has the same targets",
            ][..],
        ),
        (
            "[fleet]\n[[fleet.satellite]]\nname = \"a\"\n[[fleet.satellite]]\nname = \"b\"\n\
             delta_e = [9e-4, 0.0]\n",
            &["fleet.satellite[b].delta_e", "does not fit"][..],
        ),
        (
            "[fleet]\n[[fleet.satellite]]\nname = \"a\"\n[[fleet.satellite]]\nname = \"b\"\n\
             delta_i_deg = [0.0, 0.095]\n",
            &["fleet.satellite[b].delta_i_deg", "does not fit"][..],
        ),
        (
            "[fleet]\n[[fleet.satellite]]\nname = \"x\"\n[[fleet.satellite]]\nname = \"x\"\n",
            &["fleet.satellite[x].name", "another satellite"][..],
        ),
        (
            "[fleet]\ncount = 2\nmin_separation_km = 0.0\n",
            &["fleet.min_separation_km", "0"][..],
        ),
        (
            "[fleet]\ncount = 2\nmin_separation_km = -1.0\n",
            &["fleet.min_separation_km", "-1"][..],
        ),
        (
            "[fleet]\n[[fleet.satellite]]\nname = \"a/b\"\n",
            &["fleet.satellite[0].name", "a/b"][..],
        ),
        (
            "[fleet]\n[[fleet.satellite]]\nname = \"heavy\"\nmass_kg = -5.0\n",
            &["fleet.satellite[heavy].mass_kg", "-5"][..],
        ),
    ];
    for (text, needles) in cases {
        let e = Config::from_toml_str(text, "<test>")
            .unwrap_err()
            .to_string();
        for n in needles {
            assert!(e.contains(n), "{text}\n→ {e}\n(missing {n})");
        }
    }
}

#[test]
fn a_satellites_overrides_and_seed_reach_its_configuration() {
    let cfg = Config::from_toml_str(
        "[uncertainty]\nseed = 7\n[fleet]\ncount = 3\n[[fleet.satellite]]\nname = \"big\"\n\
         mass_kg = 4100.0\nsrp_area_m2 = 60.0\nsrp_reflectance = 0.3\n\
         thrust_offset = [0.01, 0.0, -0.02, 0.0]\n",
        "<test>",
    )
    .unwrap();
    let sats = geokeep_experiments::fleet::satellite_configs(&cfg).unwrap();
    let names: Vec<&str> = sats.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["big", "sat-2", "sat-3"]);
    let big = &sats[0].1;
    assert_eq!(big.spacecraft.mass_kg, 4100.0);
    assert_eq!(big.spacecraft.srp.facing_area_m2, 60.0);
    assert_eq!(big.spacecraft.srp.reflectance, 0.3);
    assert_eq!(big.uncertainty.thrust_offset, [0.01, 0.0, -0.02, 0.0]);
    assert_eq!(big.windows.longitude_deg, 0.1);
    assert!(big.fleet.is_none() && big.target.is_some());
    let seeds: Vec<u64> = sats.iter().map(|(_, c)| c.uncertainty.seed).collect();
    assert_eq!(seeds, [7, 8, 9]);
    // A satellite's configuration runs alone, on its target.
    let text = big.to_toml();
    assert!(text.contains("[target]"), "{text}");
    Config::from_toml_str(&text, "<test>").unwrap();
}

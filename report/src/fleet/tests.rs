//! Tests of the fleet report: `separation.csv` read on made-up files, and the report of real
//! one-day fleet runs of two satellites and of one.

use super::figures::{self, CLOSEST_PAIR_FILE, DISTANCE_BINS, RELATIVE_MOTION_FILE};
use super::{rewrite_fleet_report, write_fleet_report, Distances};
use crate::run::tables::sig;
use crate::run::{write_run_report, CaseRun};
use crate::ReportError;
use geokeep_experiments::config::Config;
use geokeep_experiments::fleet::{run_fleet, write_fleet_outputs};
use geokeep_experiments::summary::Summary;
use geokeep_sim::Protocol;
use std::path::Path;

fn names(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn pair(a: &str, b: &str) -> [String; 2] {
    [a.into(), b.into()]
}

#[test]
fn separation_columns_are_the_pairs_in_order_even_with_dashes_in_names() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let path = dir.path().join("separation.csv");
    let sats = names(&["a-1", "b", "c"]);
    std::fs::write(
        &path,
        "t_s,scored,a-1-b_km,a-1-c_km,b-c_km\n0,0,1.0000,9.0000,8.0000\n600,1,6.0000,\
         20.0000,4.5000\n1200,1,3.0000,8.0000,7.0000\n",
    )
    .unwrap();
    let d = Distances::read(&path, &sats, &pair("b", "c")).unwrap();
    assert_eq!(d.pairs, 3);
    assert_eq!(d.t_s, vec![0.0, 600.0, 1200.0]);
    assert_eq!(d.scored, vec![false, true, true]);
    assert_eq!(d.closest_pair_m, vec![8000.0, 4500.0, 7000.0]);
    assert_eq!(d.fleet_min_m, vec![1000.0, 4500.0, 3000.0]);
    // A header of other satellites, or in another order, is refused.
    let err = Distances::read(&path, &names(&["a", "1-b", "c"]), &pair("b", "c")).unwrap_err();
    assert!(matches!(err, ReportError::Csv { .. }), "{err}");
    assert!(err.to_string().contains("a-1-b_km"), "{err}");
    std::fs::write(&path, "t_s,scored,a-1-b_km,a-1-c_km,b-c_km\n0,2,1,2,3\n").unwrap();
    let err = Distances::read(&path, &sats, &pair("b", "c")).unwrap_err();
    assert!(err.to_string().contains("line 2, column `scored`"), "{err}");
}

#[test]
fn thinned_distances_keep_every_minimum() {
    let n = 61_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 600.0).collect();
    let mut d: Vec<f64> = (0..n)
        .map(|k| 20e3 + 10e3 * (k as f64 * 0.0727).sin())
        .collect();
    d[12_345] = 1234.0;
    let end_day = t[n - 1] / 86_400.0;
    let points = figures::distance_points(&t, &d, end_day);
    assert!(points.len() <= 4000, "{}", points.len());
    assert!(
        points.iter().any(|p| p.1 == 1.234),
        "the closest sample survives"
    );
    // Every bin of the thinning keeps its own minimum.
    let bins = DISTANCE_BINS;
    let bin_of = |day: f64| ((day / end_day * bins as f64) as usize).min(bins - 1);
    let mut lowest = vec![f64::INFINITY; bins];
    for (t, d) in t.iter().zip(&d) {
        let b = bin_of(t / 86_400.0);
        lowest[b] = lowest[b].min(d / 1e3);
    }
    let kept: Vec<f64> = points.iter().map(|p| p.1).collect();
    assert!(lowest.iter().all(|m| kept.contains(m)));
}

/// A fleet of `count` on the default scenario, run for a day (the last half scored) into
/// `dir` with each satellite's run report, as `geokeep run` writes it.
fn fleet_run(dir: &Path, count: usize) -> Summary {
    let text = format!("[fleet]\ncount = {count}\n");
    let cfg = Config::from_toml_str(&text, "<test>")
        .unwrap()
        .check()
        .unwrap();
    let protocol = Protocol {
        days: 1.0,
        scored_days: 0.5,
    };
    let (summary, run) = run_fleet(&cfg, protocol, |_| {}).unwrap();
    write_fleet_outputs(dir, &cfg, &summary, &run).unwrap();
    for (((name, c), s), out) in run
        .configs
        .iter()
        .zip(&run.summaries)
        .zip(&run.output.members)
    {
        let case = CaseRun::from_output(s.clone(), out, c.clone().into_inner());
        write_run_report(&dir.join(name), case).unwrap();
    }
    summary
}

#[test]
fn the_report_of_a_pair_names_both_and_its_closest_approach() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let summary = fleet_run(dir.path(), 2);
    let path = write_fleet_report(dir.path()).unwrap();
    assert_eq!(path, dir.path().join("report.md"));
    let md = std::fs::read_to_string(&path).unwrap();
    let fleet = summary.fleet.as_ref().unwrap();
    assert!(md.starts_with("# geokeep fleet: 2 satellites, ei-separation\n"));
    for name in ["sat-1", "sat-2"] {
        assert!(md.contains(&format!("| `{name}`")), "{name} has a row");
        assert!(
            md.contains(&format!("({name}/report.md)")),
            "{name}'s report is linked"
        );
        assert!(dir.path().join(name).join("report.md").exists());
    }
    assert!(fleet.closest_approach_km.is_finite());
    let closest = format!(
        "| Closest approach | {} km, `sat-1` and `sat-2`",
        sig(fleet.closest_approach_km, 4)
    );
    assert!(md.contains(&closest), "{closest}\n{md}");
    for file in [RELATIVE_MOTION_FILE, CLOSEST_PAIR_FILE] {
        assert!(md.contains(&format!("(figures/{file})")), "{file} is shown");
        let svg = std::fs::read_to_string(dir.path().join("figures").join(file)).unwrap();
        assert!(
            svg.contains("sat-1"),
            "{file}'s legend names the satellites"
        );
        assert!(svg.len() < 400_000, "{file}: {} bytes", svg.len());
    }
    // The distances read back: the scored samples' smallest is the summary's closest approach
    // (the file keeps 0.1 m).
    let files = super::FleetFiles::read(dir.path()).unwrap();
    let scored_min = files
        .distances
        .fleet_min_m
        .iter()
        .zip(&files.distances.scored)
        .filter(|(_, s)| **s)
        .map(|(d, _)| *d)
        .fold(f64::INFINITY, f64::min);
    assert!((scored_min / 1e3 - fleet.closest_approach_km).abs() < 1e-3);
    assert_eq!(files.distances.closest_pair_m, files.distances.fleet_min_m);
    // The relative motion is drawn over one day of the run holding the closest approach, and
    // its caption says so.
    let (t0, t1) = figures::motion_window_s(&files);
    assert!(t0 >= 0.0 && t1 <= files.simulated_s() && t1 - t0 <= 86_400.0 + 1e-9);
    assert!((t0..=t1).contains(&fleet.closest_approach_t_s));
    assert!(
        md.contains("the day centred on the scored closest approach"),
        "{md}"
    );
    // `geokeep report DIR` writes every report again from the files.
    std::fs::remove_file(dir.path().join("sat-2").join("report.md")).unwrap();
    assert_eq!(rewrite_fleet_report(dir.path()).unwrap(), path);
    assert!(dir.path().join("sat-2").join("report.md").exists());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), md);
}

#[test]
fn a_fleet_of_one_has_a_report_without_a_closest_pair() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    fleet_run(dir.path(), 1);
    let md = std::fs::read_to_string(write_fleet_report(dir.path()).unwrap()).unwrap();
    assert!(md.starts_with("# geokeep fleet: 1 satellite, ei-separation\n"));
    assert!(md.contains("| `sat-1` (lead) | centre | centre | centre |"));
    assert!(md.contains("| Closest approach | — (no pair) |"));
    assert!(md.contains("A fleet of one satellite has no pair"));
    let figs = dir.path().join("figures");
    assert!(figs.join(RELATIVE_MOTION_FILE).exists());
    assert!(!figs.join(CLOSEST_PAIR_FILE).exists());
    assert!(!md.contains(CLOSEST_PAIR_FILE));
}

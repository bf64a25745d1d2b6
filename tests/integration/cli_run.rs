//! `geokeep run` end to end on short spans: outputs, keys, determinism, bad input.

use std::process::Command;

fn run(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .output()
        .unwrap()
}

/// The summary without the fields that measure wall-clock time.
fn deterministic_part(path: &std::path::Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_time_s");
    for k in ["median_solve_us", "p99_solve_us", "max_solve_us"] {
        o.get_mut("solver")
            .unwrap()
            .as_object_mut()
            .unwrap()
            .remove(k);
    }
    o.get_mut("quantizer_stats")
        .unwrap()
        .as_object_mut()
        .unwrap()
        .remove("median_time_us");
    v
}

#[test]
fn short_runs_write_every_output_and_are_deterministic() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let short_run = |q: &str, out: &std::path::Path| {
        run(&[
            "run",
            "--quantizer",
            q,
            "--days",
            "1.5",
            "--scored-days",
            "1",
            "--out",
            out.to_str().unwrap(),
        ])
    };
    for q in ["continuous", "pwm", "sigma-delta", "milp-exact"] {
        let out = dir.path().join(q);
        let o = short_run(q, &out);
        assert!(
            o.status.success(),
            "{q}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for f in [
            "config.toml",
            "summary.json",
            "timeseries.csv",
            "firings.csv",
        ] {
            assert!(out.join(f).exists(), "{q}: {f}");
        }
        let s = deterministic_part(&out.join("summary.json"));
        for key in [
            "controller",
            "quantizer",
            "scenario",
            "days_simulated",
            "days_scored",
            "delta_v_m_s",
            "station_keeping",
            "attitude",
            "wheels",
            "firings",
            "solver",
        ] {
            assert!(s.get(key).is_some(), "{q}: summary lacks {key}");
        }
        assert_eq!(s["quantizer"], q);
        assert_eq!(
            s["delta_v_m_s"]["per_thruster"].as_array().unwrap().len(),
            4
        );
        assert_eq!(s["delta_v_m_s"]["hill_net"].as_array().unwrap().len(), 3);
        let rows = std::fs::read_to_string(out.join("timeseries.csv"))
            .unwrap()
            .lines()
            .count();
        assert_eq!(rows, 1 + 36, "{q}: one row per hour");
        // The same configuration twice gives the same summary apart from timings.
        let again = dir.path().join(format!("{q}-again"));
        let o = short_run(q, &again);
        assert!(o.status.success());
        assert_eq!(
            s,
            deterministic_part(&again.join("summary.json")),
            "{q}: not deterministic"
        );
    }
}

#[test]
fn a_short_run_scores_the_paper_fraction_by_default() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("short");
    let o = run(&["run", "--days", "3", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let scored = s["days_scored"].as_f64().unwrap();
    assert!((scored - 3.0 * 365.0 / 425.0).abs() < 1e-12, "{scored}");
    assert_eq!(s["schema_version"], 7);
    // How well the spacecraft knew its state (version 7): exactly, by default.
    assert_eq!(s["navigation"]["estimator"], "perfect");
    for key in [
        "position_error_rms_m",
        "position_error_max_m",
        "attitude_error_rms_deg",
    ] {
        let v = s["navigation"][key].as_array();
        assert_eq!(v.map(Vec::len), Some(3), "navigation.{key}: {v:?}");
    }
    assert!(s["navigation"]["nees_mean"].is_null());
    assert!(s["navigation"]["nees_interval"].is_null());
    assert_eq!(s["navigation"]["outliers_rejected"], 0);
    // What operators count (version 6): every figure a list of four, one per thruster.
    for key in [
        "ignitions_per_thruster",
        "ignitions_per_day_mean",
        "ignitions_per_day_max",
        "shortest_burn_s",
        "shortest_gap_s",
        "on_time_s",
        "shadow_on_time_s",
        "life_use_per_year",
        "dropped_impulse_n_s",
    ] {
        let v = s["operations"][key].as_array();
        assert_eq!(v.map(Vec::len), Some(4), "operations.{key}: {v:?}");
    }
    // Unrated thrusters have no life-use figure.
    assert!(s["operations"]["life_use_per_year"][0].is_null());
    assert!(
        s["operations"]["ignitions_per_thruster"][0]
            .as_u64()
            .unwrap()
            > 0
    );
    // A numerical failure has its own count (version 5).
    assert_eq!(s["solver"]["numerical_failures"], 0);
    assert!(s["warnings"].is_array());
    // The paper's Δv split: north-south = out-of-plane × 1/(cos δ cos γ̄), the rest beside it.
    let split = &s["delta_v_split"];
    let factor = split["nssk_factor"].as_f64().unwrap();
    assert!((factor - 1.3789).abs() < 1e-3, "{factor}");
    let total = s["delta_v_m_s"]["total_per_year"].as_f64().unwrap();
    let oop = s["delta_v_m_s"]["hill_net"][2].as_f64().unwrap() * 365.25 / scored;
    let ns = split["north_south_m_s_per_yr"].as_f64().unwrap();
    let rest = split["rest_m_s_per_yr"].as_f64().unwrap();
    assert!(
        (ns - oop * factor).abs() < 1e-9 * total,
        "{ns} vs {oop} × {factor}"
    );
    assert!((ns + rest - total).abs() < 1e-9 * total);
    // The ideal out-of-plane Δv and the ratio of the run's to it.
    let ideal = split["out_of_plane_ideal_m_s_per_yr"].as_f64().unwrap();
    let ratio = split["out_of_plane_efficiency_ratio"].as_f64().unwrap();
    assert!(ideal > 0.0 && ideal.is_finite(), "{ideal}");
    assert!(
        (ratio - oop / ideal).abs() < 1e-9 * ratio,
        "{ratio} vs {oop} / {ideal}"
    );
    // Not `ns < total`: with the gimbals off their nominal angles the thrusters can deliver
    // north-south Δv more efficiently than 1/(cos δ cos γ̄) says, and the rest turns negative.
    assert!(ns > 0.0, "{ns} of {total}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("scoring the last"));
    // The defaults are the paper's §IV case: QP MPC, PWM, weights per km².
    assert_eq!(s["controller"], "qp-mpc");
    assert_eq!(s["quantizer"], "pwm");
    let cfg = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(cfg.contains("position_unit = \"km\""), "{cfg}");
    assert!(out.join("report.md").exists());
}

/// The literal SI reading of the weights with PWM overflows its pulses: the run finishes,
/// says so on stderr and in `summary.json`, and fails only when asked to.
#[test]
fn a_sick_run_warns_and_fails_only_on_request() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let cfg = dir.path().join("si.toml");
    std::fs::write(&cfg, "[controller.weights]\nposition_unit = \"m\"\n").unwrap();
    let go = |out: &std::path::Path, extra: &[&str]| {
        let mut a = vec![
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--days",
            "4",
            "--out",
            out.to_str().unwrap(),
        ];
        a.extend_from_slice(extra);
        run(&a)
    };
    let out = dir.path().join("si");
    let o = go(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let warnings: Vec<String> = s["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap().to_string())
        .collect();
    for needle in ["quantizer overflowed", "station window"] {
        assert!(
            warnings.iter().any(|w| w.contains(needle)),
            "summary warnings lack {needle}: {warnings:?}"
        );
        assert!(stderr.contains(needle), "stderr lacks {needle}: {stderr}");
    }
    let o = go(&dir.path().join("si-fail"), &["--fail-on-warning"]);
    assert_eq!(
        o.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(dir.path().join("si-fail/summary.json").exists());
}

#[test]
fn an_output_path_that_is_a_file_is_one_clear_error() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let file = dir.path().join("taken");
    std::fs::write(&file, "keep me").unwrap();
    let o = run(&["run", "--days", "0.5", "--out", file.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("os error").count(), 1, "{err}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
}

#[test]
fn bad_run_options_are_rejected_and_write_nothing() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("never");
    for (args, needle) in [
        (vec!["--controller", "pid"], "pid"),
        (vec!["--quantizer", "dither"], "dither"),
        (vec!["--days", "2", "--scored-days", "3"], "--scored-days"),
        (vec!["--days", "0"], "--days"),
    ] {
        let mut a = vec!["run", "--out", out.to_str().unwrap()];
        a.extend(args.iter().copied());
        let o = run(&a);
        assert!(!o.status.success(), "{a:?} accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{a:?}: {err}");
        assert!(!out.exists());
    }
}

/// The part of a summary line between "Δv " and the time: the same function prints it for
/// `run`, every case of `reproduce` and every cell of `grid run`.
fn summary_of(stderr: &str) -> String {
    let line = stderr
        .lines()
        .find(|l| l.contains("m/s/yr, outside station"))
        .unwrap_or_else(|| panic!("no summary line in {stderr}"));
    let from = line.find("Δv ").unwrap();
    let to = line.rfind("; ").unwrap();
    line[from..to].to_string()
}

#[test]
fn run_and_a_grid_cell_of_the_same_configuration_print_the_same_summary_line() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("one");
    let o = run(&[
        "run",
        "--days",
        "1",
        "--scored-days",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let from_run = summary_of(&String::from_utf8_lossy(&o.stderr));
    assert!(
        from_run.starts_with("Δv ") && from_run.contains(" %, attitude "),
        "{from_run}"
    );
    let spec = dir.path().join("g.toml");
    std::fs::write(
        &spec,
        "name = \"one\"\ndays = 1\nscored_days = 0.5\n[axes]\n\"quantizer.kind\" = [\"pwm\"]\n",
    )
    .unwrap();
    let g = run(&[
        "grid",
        "run",
        spec.to_str().unwrap(),
        "--out",
        dir.path().join("grid").to_str().unwrap(),
        "--jobs",
        "1",
    ]);
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    assert_eq!(summary_of(&String::from_utf8_lossy(&g.stderr)), from_run);
}

//! `geokeep grid` end to end on cells of one or two simulated days: the spec of the design
//! with its columns, bad specs, failing and panicking cells, kill-and-resume, a changed spec,
//! and the same table from one thread, two threads and three shards.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn geokeep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .output()
        .expect("run geokeep")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write_spec(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn grid_run(spec: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "grid",
        "run",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    geokeep(&args)
}

/// `grid.csv` as a header and rows of fields (RFC 4180, quoted fields may hold commas,
/// quotes and line breaks).
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut records = Vec::new();
    let (mut record, mut field, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, text.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                chars.next();
                field.push('"');
            }
            ('"', _) => quoted = !quoted,
            (',', false) => record.push(std::mem::take(&mut field)),
            ('\n', false) => {
                record.push(std::mem::take(&mut field));
                records.push(std::mem::take(&mut record));
            }
            (c, _) => field.push(c),
        }
    }
    let header = records.remove(0);
    for r in &records {
        assert_eq!(r.len(), header.len(), "ragged row {r:?}");
    }
    (header, records)
}

/// `grid.csv` without the columns measured with a clock.
fn deterministic_table(path: &Path) -> Vec<BTreeMap<String, String>> {
    let (header, rows) = read_csv(path);
    rows.into_iter()
        .map(|r| {
            header
                .iter()
                .cloned()
                .zip(r)
                .filter(|(k, _)| {
                    !geokeep_experiments::grid::merge::CLOCKED_COLUMNS.contains(&k.as_str())
                })
                .collect()
        })
        .collect()
}

const PRODUCT_AND_ZIP_SPEC: &str = r#"
name = "quantizers"
base = "paper"
days = 1
scored_days = 1

[axes]
"quantizer.kind" = ["continuous", "pwm", "sigma-delta", "milp-exact"]
"controller.weights.r_torque" = [0.0, 1e4]

[[zip]]
"scenario.epoch_utc" = ["2017-01-01T00:00:00Z", "2026-06-01T00:00:00Z"]
"scenario.station_longitude_deg" = [0.0, 75.0]
"#;

#[test]
fn a_product_with_a_zip_group_runs_every_cell_into_one_row_each_with_axes_metrics_and_report() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let spec = write_spec(dir.path(), "spec.toml", PRODUCT_AND_ZIP_SPEC);
    let out = dir.path().join("out");
    let o = grid_run(&spec, &out, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(
        err.matches("/16] ").count(),
        16,
        "one line per cell:\n{err}"
    );

    let (header, rows) = read_csv(&out.join("grid.csv"));
    let expected = [
        "cell",
        "status",
        "quantizer.kind",
        "controller.weights.r_torque",
        "scenario.epoch_utc",
        "scenario.station_longitude_deg",
        "dv_total_m_s_per_yr",
        "dv_out_of_plane_m_s_per_yr",
        "dv_out_of_plane_ideal_m_s_per_yr",
        "out_of_plane_efficiency_ratio",
        "dv_thruster_1_m_s_per_yr",
        "dv_thruster_2_m_s_per_yr",
        "dv_thruster_3_m_s_per_yr",
        "dv_thruster_4_m_s_per_yr",
        "station_outside_time_fraction",
        "station_outside_samples_fraction",
        "attitude_outside_time_fraction",
        "attitude_outside_samples_fraction",
        "max_abs_lat_deg",
        "max_abs_lon_deg",
        "max_abs_att_err_deg",
        "wheel_max_rad_s",
        "wheel_trend_rad_s_per_day",
        "pulses",
        "solve_median_us",
        "solve_p99_us",
        "solve_max_us",
        "failures",
        "numerical_failures",
        "fallbacks",
        "ignitions_total",
        "ignitions_per_day_mean_1",
        "ignitions_per_day_mean_2",
        "ignitions_per_day_mean_3",
        "ignitions_per_day_mean_4",
        "ignitions_per_day_max",
        "shortest_burn_s",
        "shortest_gap_s",
        "on_time_s",
        "shadow_on_time_s",
        "life_use_per_year_max",
        "dropped_impulse_share",
        "nav_position_error_rms_radial_m",
        "nav_position_error_rms_along_m",
        "nav_position_error_rms_cross_m",
        "nav_position_error_max_m",
        "nav_nees_mean",
        "nav_outliers_rejected",
        "fleet_satellites",
        "fleet_closest_approach_km",
        "fleet_time_below_min_separation_s",
        "fleet_dv_mean_m_s_per_yr",
        "fleet_dv_max_m_s_per_yr",
        "fleet_station_outside_time_fraction_max",
        "fleet_attitude_outside_time_fraction_max",
        "fleet_ignitions_total",
        "warnings",
        "wall_time_s",
        "error",
    ];
    assert_eq!(header, expected);
    assert_eq!(rows.len(), 16);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    // The canonical order: the last factor (the zip group) varies fastest.
    let kinds: Vec<&str> = rows
        .iter()
        .map(|r| r[col("quantizer.kind")].as_str())
        .collect();
    assert_eq!(&kinds[..4], ["continuous"; 4]);
    assert_eq!(&kinds[12..], ["milp-exact"; 4]);
    let epochs: Vec<&str> = rows
        .iter()
        .map(|r| r[col("scenario.epoch_utc")].as_str())
        .collect();
    assert_eq!(epochs[0], "2017-01-01T00:00:00Z");
    assert_eq!(epochs[1], "2026-06-01T00:00:00Z");
    assert_eq!(rows[1][col("scenario.station_longitude_deg")], "75.0");
    assert_eq!(rows[2][col("controller.weights.r_torque")], "10000.0");
    for r in &rows {
        assert_eq!(r[col("status")], "ok", "{r:?}");
        let dv: f64 = r[col("dv_total_m_s_per_yr")].parse().unwrap();
        assert!(dv > 1.0 && dv < 1000.0, "{dv}");
        assert!(r[col("error")].is_empty());
        // A run without [fleet] leaves the fleet's columns empty.
        assert!(r[col("fleet_satellites")].is_empty(), "{r:?}");
        assert!(r[col("fleet_closest_approach_km")].is_empty(), "{r:?}");
        // Each cell holds exactly the outputs of `run`, its configuration that of its row.
        let cell = out.join("cells").join(&r[col("cell")]);
        let mut files: Vec<String> = std::fs::read_dir(&cell)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert_eq!(
            files,
            [
                "config.toml",
                "firings.csv",
                "summary.json",
                "timeseries.csv"
            ]
        );
        let cfg =
            geokeep_experiments::config::Config::from_file(&cell.join("config.toml")).unwrap();
        assert_eq!(cfg.quantizer.kind.as_str(), r[col("quantizer.kind")]);
        assert_eq!(cfg.scenario.epoch_utc, r[col("scenario.epoch_utc")]);
    }
    // Different epochs and stations cost different Δv: the axes reached the runs.
    let dv = |i: usize| -> f64 { rows[i][col("dv_total_m_s_per_yr")].parse().unwrap() };
    assert!((dv(0) - dv(1)).abs() > 1e-3 * dv(0));
    for f in ["grid.toml", "report.md", "figures/pareto.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("Pareto front"), "{report}");
    for a in [
        "controller.weights.r_torque",
        "scenario.epoch_utc",
        "scenario.station_longitude_deg",
    ] {
        assert!(report.contains(&format!("### Against `{a}`")), "{a}");
    }
    let status = geokeep(&["grid", "status", out.to_str().unwrap()]);
    assert!(status.status.success());
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(
        text.contains("16 cells: 16 finished, 0 failed, 0 missing"),
        "{text}"
    );
}

#[test]
fn bad_specs_exit_non_zero_name_the_problem_and_write_nothing() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let head = "name = \"bad\"\ndays = 1\n";
    let cases: &[(&str, &str, &[&str], &[&str])] = &[
        (
            "unknown path",
            "[axes]\n\"quantizer.kinds\" = [\"pwm\"]\n",
            &[],
            &["quantizer.kinds", "unknown field"],
        ),
        (
            "wrong type",
            "[axes]\n\"controller.weights.r_torque\" = [0.0, \"big\"]\n",
            &[],
            &["controller.weights.r_torque", "\"big\"", "invalid type"],
        ),
        (
            "invalid value",
            "[axes]\n\"spacecraft.mass_kg\" = [4000.0, 0.0]\n",
            &[],
            &["spacecraft.mass_kg", "= 0", "must be > 0"],
        ),
        (
            "unknown quantizer",
            "[axes]\n\"quantizer.kind\" = [\"pwm\", \"bang-bang\"]\n",
            &[],
            &["quantizer.kind", "bang-bang"],
        ),
        (
            "empty axis",
            "[axes]\n\"quantizer.kind\" = []\n",
            &[],
            &["quantizer.kind", "empty"],
        ),
        (
            "shard 0/2",
            "[axes]\n\"quantizer.kind\" = [\"pwm\"]\n",
            &["--shard", "0/2"],
            &["--shard", "'0/2'", "between 1 and N"],
        ),
        (
            "shard 3/2",
            "[axes]\n\"quantizer.kind\" = [\"pwm\"]\n",
            &["--shard", "3/2"],
            &["--shard", "'3/2'", "between 1 and N"],
        ),
        (
            "no shard 2/0",
            "[axes]\n\"quantizer.kind\" = [\"pwm\"]\n",
            &["--shard", "2/0"],
            &["--shard", "'2/0'", "N must be at least 1"],
        ),
        (
            "zero jobs",
            "[axes]\n\"quantizer.kind\" = [\"pwm\"]\n",
            &["--jobs", "0"],
            &["--jobs", "'0'", "at least 1"],
        ),
        (
            "slurm outside slurm",
            "[axes]\n\"quantizer.kind\" = [\"pwm\"]\n",
            &["--shard", "slurm"],
            &["SLURM_ARRAY_TASK_ID is not set"],
        ),
    ];
    for (what, body, extra, needles) in cases {
        let spec = write_spec(dir.path(), "bad.toml", &format!("{head}{body}"));
        let out = dir.path().join("out");
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_geokeep"));
        cmd.args([
            "grid",
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(*extra)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT");
        let o = cmd.output().unwrap();
        let err = stderr(&o);
        assert!(!o.status.success(), "{what}: accepted\n{err}");
        for n in *needles {
            assert!(err.contains(n), "{what}: {n:?} not in\n{err}");
        }
        assert!(!out.exists(), "{what}: wrote {}", out.display());
    }
}

/// Three cells: one healthy, one that panics at hour 6, one whose simulation fails at hour 6.
const FAULTY_SPEC: &str = r#"
name = "faults"
days = 1
[axes]
"quantizer.kind" = ["continuous"]
[[zip]]
"faults.panic_at_hour" = [1e6, 6.0, 1e6]
"faults.error_at_hour" = [1e6, 1e6, 6.0]
"#;

#[test]
fn failing_and_panicking_cells_are_recorded_and_the_others_finish() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let spec = write_spec(dir.path(), "faults.toml", FAULTY_SPEC);
    let out = dir.path().join("out");
    let o = grid_run(&spec, &out, &["--jobs", "2"]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(err.contains("2 of 3 cells failed"), "{err}");
    let (header, rows) = read_csv(&out.join("grid.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let status: Vec<&str> = rows.iter().map(|r| r[col("status")].as_str()).collect();
    assert_eq!(status, ["ok", "failed", "failed"]);
    assert!(rows[0][col("error")].is_empty());
    assert!(!rows[0][col("dv_total_m_s_per_yr")].is_empty());
    let panic = &rows[1][col("error")];
    assert!(
        panic.contains("panicked") && panic.contains("injected panic at simulated hour 6"),
        "{panic}"
    );
    let error = &rows[2][col("error")];
    assert!(
        error.contains("injected fault at simulated hour 6"),
        "{error}"
    );
    assert!(rows[1][col("dv_total_m_s_per_yr")].is_empty());
    for r in &rows[1..] {
        let cell = out.join("cells").join(&r[col("cell")]);
        assert!(cell.join("error.txt").is_file());
        assert!(!cell.join("summary.json").exists());
    }
    let status = geokeep(&["grid", "status", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(
        text.contains("3 cells: 1 finished, 2 failed, 0 missing"),
        "{text}"
    );
    let merge = geokeep(&["grid", "merge", out.to_str().unwrap()]);
    assert!(!merge.status.success());
    assert!(
        stderr(&merge).contains("2 of 3 cells failed"),
        "{}",
        stderr(&merge)
    );
}

/// Eight cells of two days each, run one at a time.
const EIGHT_CELLS: &str = r#"
name = "eight"
days = 2
[axes]
"quantizer.kind" = ["continuous", "pwm"]
"controller.weights.r_torque" = [0.0, 1e4]
"scenario.station_longitude_deg" = [0.0, 40.0]
"#;

/// Every file of every finished cell, with its inode and modification time.
fn finished_files(out: &Path) -> BTreeMap<PathBuf, (u64, std::time::SystemTime)> {
    use std::os::unix::fs::MetadataExt;
    let mut files = BTreeMap::new();
    for cell in std::fs::read_dir(out.join("cells")).unwrap() {
        let cell = cell.unwrap().path();
        if !cell.join("summary.json").exists() {
            continue;
        }
        for f in std::fs::read_dir(&cell).unwrap() {
            let f = f.unwrap();
            let m = f.metadata().unwrap();
            files.insert(f.path(), (m.ino(), m.modified().unwrap()));
        }
    }
    files
}

#[test]
fn a_killed_run_resumes_without_rewriting_finished_cells() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let spec = write_spec(dir.path(), "eight.toml", EIGHT_CELLS);
    let out = dir.path().join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args([
            "grid",
            "run",
            spec.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--jobs", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let summaries = || -> usize {
        std::fs::read_dir(out.join("cells"))
            .map(|d| {
                d.filter(|e| e.as_ref().unwrap().path().join("summary.json").exists())
                    .count()
            })
            .unwrap_or(0)
    };
    while summaries() == 0 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it was killed"
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no cell finished"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let finished = summaries();
    assert!(
        (1..8).contains(&finished),
        "{finished} of 8 cells finished when killed"
    );
    let before = finished_files(&out);
    let status = geokeep(&["grid", "status", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(text.contains(&format!("{finished} finished")), "{text}");

    let o = grid_run(&spec, &out, &["--jobs", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o).matches("; finished earlier").count(),
        finished,
        "{}",
        stderr(&o)
    );
    let after = finished_files(&out);
    for (path, stamp) in &before {
        assert_eq!(
            after.get(path),
            Some(stamp),
            "{} was rewritten",
            path.display()
        );
    }
    let leftovers: Vec<_> = walk(&out)
        .into_iter()
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let fresh = dir.path().join("fresh");
    let o = grid_run(&spec, &fresh, &["--jobs", "1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        deterministic_table(&out.join("grid.csv")),
        deterministic_table(&fresh.join("grid.csv"))
    );
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

#[test]
fn one_thread_two_threads_and_three_shards_give_the_same_table() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let spec = write_spec(
        dir.path(),
        "six.toml",
        "name = \"six\"\ndays = 1\n[axes]\n\"quantizer.kind\" = [\"continuous\", \"pwm\", \
         \"sigma-delta\"]\n\"scenario.epoch_utc\" = [\"2017-01-01T00:00:00Z\", \
         \"2027-01-01T00:00:00Z\"]\n",
    );
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    let sharded = dir.path().join("sharded");
    for (out, jobs) in [(&one, "1"), (&two, "2")] {
        let o = grid_run(&spec, out, &["--jobs", jobs]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // Shards 1 and 2 at the same time into one directory; the merge lists what is missing.
    let shard = |k: &str| {
        Command::new(env!("CARGO_BIN_EXE_geokeep"))
            .args([
                "grid",
                "run",
                spec.to_str().unwrap(),
                "--out",
                sharded.to_str().unwrap(),
            ])
            .args(["--jobs", "1", "--shard", k])
            .output()
            .unwrap()
    };
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| shard("1/3"));
        let b = s.spawn(|| shard("2/3"));
        (a.join().unwrap(), b.join().unwrap())
    });
    for o in [&a, &b] {
        assert!(o.status.success(), "{}", stderr(o));
        assert!(stderr(o).contains("2 of 6 cells"), "{}", stderr(o));
    }
    assert!(!sharded.join("grid.csv").exists(), "a shard merged");
    let m = geokeep(&["grid", "merge", sharded.to_str().unwrap()]);
    assert!(!m.status.success());
    let err = stderr(&m);
    assert!(err.contains("2 of 6 cells are not finished"), "{err}");
    assert!(
        err.contains("002-") && err.contains("005-"),
        "shard 3 holds 2 and 5: {err}"
    );
    assert!(!sharded.join("grid.csv").exists());
    let c = shard("3/3");
    assert!(c.status.success(), "{}", stderr(&c));
    let m = geokeep(&["grid", "merge", sharded.to_str().unwrap()]);
    assert!(m.status.success(), "{}", stderr(&m));

    let reference = deterministic_table(&one.join("grid.csv"));
    assert_eq!(reference.len(), 6);
    assert_eq!(reference, deterministic_table(&two.join("grid.csv")));
    assert_eq!(reference, deterministic_table(&sharded.join("grid.csv")));
    assert_eq!(
        std::fs::read_to_string(one.join("grid.toml")).unwrap(),
        std::fs::read_to_string(sharded.join("grid.toml")).unwrap()
    );
}

#[test]
fn a_changed_spec_runs_its_new_cells_and_reports_the_old_ones() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let text = |r: &str| {
        format!(
            "name = \"change\"\ndays = 1\n[axes]\n\"controller.weights.r_torque\" = [0.0, {r}]\n"
        )
    };
    let spec = write_spec(dir.path(), "s.toml", &text("1e4"));
    let out = dir.path().join("out");
    let o = grid_run(&spec, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, old_rows) = read_csv(&out.join("grid.csv"));
    write_spec(dir.path(), "s.toml", &text("2e4"));
    let o = grid_run(&spec, &out, &[]);
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    assert_eq!(err.matches("; finished earlier").count(), 1, "{err}");
    assert!(
        err.contains("left over") && err.contains(&old_rows[1][0]),
        "{err}"
    );
    let (header, rows) = read_csv(&out.join("grid.csv"));
    assert_eq!(rows.len(), 2);
    assert_eq!(
        rows[0][0], old_rows[0][0],
        "the unchanged cell keeps its id"
    );
    assert_ne!(rows[1][0], old_rows[1][0], "the changed cell is a new cell");
    let r = header
        .iter()
        .position(|h| h == "controller.weights.r_torque")
        .unwrap();
    assert_eq!(rows[1][r], "20000.0");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains(&old_rows[1][0]) && report.contains("left over"));
}

#[test]
fn the_built_in_grids_resolve() {
    use geokeep_experiments::grid::Grid;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("grids");
    let q = Grid::load(&root.join("quantizers.toml")).unwrap();
    assert_eq!(q.cells.len(), 8);
    assert_eq!(q.protocol.days, 425.0);
    let kinds: std::collections::BTreeSet<&str> = q
        .cells
        .iter()
        .map(|c| c.config.quantizer.kind.as_str())
        .collect();
    assert_eq!(kinds.len(), geokeep_quantizers::QuantizerKind::ALL.len());
    let e = Grid::load(&root.join("epochs.toml")).unwrap();
    let years: std::collections::BTreeSet<&str> = e
        .cells
        .iter()
        .map(|c| &c.config.scenario.epoch_utc[..4])
        .collect();
    assert!(years.len() >= 8, "{years:?}");
    assert_eq!(years.first(), Some(&"2017"));
    assert_eq!(years.last(), Some(&"2035"));
    let p = Grid::load(&root.join("pwm-pulses.toml")).unwrap();
    let pulses: Vec<usize> = p
        .cells
        .iter()
        .map(|c| c.config.quantizer.pwm.pulses_per_period)
        .collect();
    assert_eq!(pulses, [1, 2, 5, 10, 20]);
    // The Monte Carlo grid: 20 distinct seeds of `realistic` with the QP MPC and PWM, every
    // error on, over the paper's protocol, each with the Kalman filter and with exact
    // knowledge.
    let mc = Grid::load(&root.join("monte-carlo.toml")).unwrap();
    assert_eq!(mc.cells.len(), 40);
    assert_eq!((mc.protocol.days, mc.protocol.scored_days), (425.0, 365.0));
    for estimator in ["kalman", "perfect"] {
        let seeds: std::collections::BTreeSet<u64> = mc
            .cells
            .iter()
            .filter(|c| c.config.navigation.estimator.as_str() == estimator)
            .map(|c| c.config.uncertainty.seed)
            .collect();
        assert_eq!(seeds.len(), 20, "{estimator}");
    }
    for c in &mc.cells {
        assert_eq!(c.config.scenario.name, "realistic");
        assert_eq!(c.config.controller.kind.to_string(), "qp-mpc");
        assert_eq!(c.config.quantizer.kind.to_string(), "pwm");
        let u = &c.config.uncertainty;
        assert!(u.perturbs_firings() && u.perturbs_plant());
        assert_eq!(c.config.navigation.position_sigma_m, [10.0, 30.0, 10.0]);
    }
    // Every spec in grids/ resolves: its paths, values and combinations are valid.
    for entry in std::fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let g = Grid::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert!(!g.cells.is_empty(), "{}", path.display());
        }
    }
}

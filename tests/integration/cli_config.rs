//! The configuration system through the CLI: resolved TOML, user files, and bad input that must
//! fail with a message naming the field and the value, a non-zero exit, and nothing written.

use std::path::Path;
use std::process::{Command, Output};

fn geokeep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .output()
        .expect("run geokeep")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn config_show_prints_the_resolved_scenarios() {
    for name in ["paper", "realistic", "efficient"] {
        let o = geokeep(&["config", "show", "--scenario", name]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8(o.stdout).unwrap();
        let shown = geokeep_experiments::config::Config::from_toml_str(&text, "<stdout>").unwrap();
        assert_eq!(
            shown,
            geokeep_experiments::config::Config::builtin(name).unwrap()
        );
    }
    let o = geokeep(&["config", "show", "--scenario", "realistic"]);
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("epoch_utc = \"2027-01-01T00:00:00Z\""));
    assert!(text.contains("j22 = true"));
}

#[test]
fn a_user_file_overrides_any_field() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let f = dir.path().join("c.toml");
    std::fs::write(
        &f,
        "[scenario]\nname = \"realistic\"\nstation_longitude_deg = -75.0\n[integrator]\nstep_s = 2.0\n",
    )
    .unwrap();
    let o = geokeep(&["config", "show", "--config", f.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.contains("station_longitude_deg = -75.0"));
    assert!(text.contains("step_s = 2.0"));
    assert!(text.contains("j22 = true"), "base scenario kept");
}

/// Each case: a TOML body, and what the error must mention.
const BAD: &[(&str, &str, &[&str])] = &[
    (
        "old-position-noise-key",
        "[uncertainty]\nposition_noise_sigma_m = [10.0, 30.0, 10.0]\n",
        &[
            "uncertainty.position_noise_sigma_m",
            "navigation.position_sigma_m",
        ],
    ),
    (
        "old-attitude-noise-key",
        "[uncertainty]\nattitude_noise_sigma_deg = [0.001, 0.001, 0.003]\n",
        &[
            "uncertainty.attitude_noise_sigma_deg",
            "navigation.attitude_sigma_deg",
        ],
    ),
    (
        "unknown-estimator",
        "[navigation]\nestimator = \"particle\"\n",
        &["particle", "perfect, raw, kalman, ekf"],
    ),
    (
        "negative-fix-sigma",
        "[navigation]\nestimator = \"kalman\"\nposition_sigma_m = [10.0, -1.0, 10.0]\n",
        &["navigation.position_sigma_m[1] = -1"],
    ),
    (
        "fix-period-off-the-grid",
        "[navigation]\nposition_period_s = 1000.0\n",
        &["navigation.position_period_s = 1000", "controller.dt_s"],
    ),
    (
        "gate-too-tight",
        "[navigation]\noutlier_gate = 3.0\n",
        &["navigation.outlier_gate = 3", "7.815"],
    ),
    (
        "kalman-without-noise",
        "[navigation]\nestimator = \"kalman\"\n",
        &["navigation.position_sigma_m[0] = 0", "kalman"],
    ),
    (
        "outage-thruster-0",
        "[[operations.outage]]\nthruster = 0\nfrom_day = 3\n",
        &["operations.outage[0].thruster = 0", "1 to 4"],
    ),
    (
        "outage-thruster-5",
        "[[operations.outage]]\nthruster = 5\nfrom_day = 3\n",
        &["operations.outage[0].thruster = 5"],
    ),
    (
        "outage-backwards",
        "[[operations.outage]]\nthruster = 2\nfrom_day = 30\nto_day = 10\n",
        &["operations.outage[0].to_day = 10", "from_day = 30"],
    ),
    (
        "negative-min-off",
        "[operations]\nmin_off_time_s = -5.0\n",
        &["operations.min_off_time_s = -5"],
    ),
    (
        "obscured-above-one",
        "[operations]\neclipse_max_obscured = 1.2\n",
        &["operations.eclipse_max_obscured = 1.2", "[0, 1]"],
    ),
    (
        "unknown-eclipse-rule",
        "[operations]\neclipse = \"sometimes\"\n",
        &["sometimes", "allowed", "forbidden"],
    ),
    (
        "nan-mass",
        "[spacecraft]\nmass_kg = nan\n",
        &["spacecraft.mass_kg", "NaN"],
    ),
    (
        "inf-inertia",
        "[spacecraft]\ninertia_kg_m2 = [7700.0, inf, 4100.0]\n",
        &["spacecraft.inertia_kg_m2[1]", "inf"],
    ),
    (
        "nan-deep",
        "[spacecraft.srp]\ncentre_of_pressure_m = [0.1, nan, 0.5]\n",
        &["spacecraft.srp.centre_of_pressure_m[1]"],
    ),
    (
        "zero-mass",
        "[spacecraft]\nmass_kg = 0.0\n",
        &["spacecraft.mass_kg", "0"],
    ),
    (
        "negative-mass",
        "[spacecraft]\nmass_kg = -4000.0\n",
        &["spacecraft.mass_kg", "-4000"],
    ),
    (
        "zero-fmax",
        "[spacecraft]\nf_max_n = 0.0\n",
        &["spacecraft.f_max_n"],
    ),
    (
        "negative-fmax",
        "[spacecraft]\nf_max_n = -0.1\n",
        &["spacecraft.f_max_n", "-0.1"],
    ),
    (
        "zero-window",
        "[windows]\nlongitude_deg = 0.0\n",
        &["windows.longitude_deg"],
    ),
    (
        "negative-window",
        "[windows]\nattitude_deg = [0.02, -0.02, 0.02]\n",
        &["windows.attitude_deg[1]", "-0.02"],
    ),
    (
        "zero-step",
        "[integrator]\nstep_s = 0.0\n",
        &["integrator.step_s"],
    ),
    (
        "negative-step",
        "[integrator]\nstep_s = -5.0\n",
        &["integrator.step_s", "-5"],
    ),
    (
        "unknown-key",
        "[spacecraft]\nmass_kgs = 4000.0\n",
        &["mass_kgs"],
    ),
    (
        "unknown-table",
        "[spacecarft]\nmass_kg = 4000.0\n",
        &["spacecarft"],
    ),
    (
        "bad-epoch",
        "[scenario]\nepoch_utc = \"2017-13-45T99:00:00Z\"\n",
        &["scenario.epoch_utc", "2017-13-45"],
    ),
    (
        "bad-epoch-text",
        "[scenario]\nepoch_utc = \"yesterday\"\n",
        &["scenario.epoch_utc", "yesterday"],
    ),
    ("malformed", "[spacecraft\nmass_kg = 4000.0\n", &["line"]),
    (
        "wrong-type",
        "[spacecraft]\nmass_kg = \"heavy\"\n",
        &["mass_kg"],
    ),
    (
        "bad-milp-solver",
        "[quantizer.milp_exact]\nsolver = \"fast\"\n",
        &["quantizer.milp_exact.solver", "fast"],
    ),
    (
        "unknown-scenario",
        "[scenario]\nname = \"mars\"\n",
        &["scenario.name", "mars"],
    ),
];

#[test]
fn every_bad_config_is_rejected_naming_field_and_value_and_writes_nothing() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    for (name, body, needles) in BAD {
        let cfg = dir.path().join(format!("{name}.toml"));
        std::fs::write(&cfg, body).unwrap();
        let out_dir = dir.path().join(format!("out-{name}"));
        let out = out_dir.join("p.csv");
        for args in [
            vec!["config", "show", "--config", cfg.to_str().unwrap()],
            vec![
                "propagate",
                "--config",
                cfg.to_str().unwrap(),
                "--days",
                "0.01",
                "--out",
                out.to_str().unwrap(),
            ],
        ] {
            let o = geokeep(&args);
            let err = stderr(&o);
            assert!(!o.status.success(), "{name}: accepted ({args:?})");
            assert!(o.stdout.is_empty(), "{name}: printed to stdout");
            for n in *needles {
                assert!(
                    err.contains(n),
                    "{name}: error {err:?} does not mention {n:?}"
                );
            }
            assert!(
                !Path::new(&out_dir).exists(),
                "{name}: wrote {}",
                out_dir.display()
            );
        }
    }
}

#[test]
fn bad_command_line_values_are_rejected() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("x/p.csv");
    for (args, needle) in [
        (vec!["--days", "0"], "--days"),
        (vec!["--days", "-1"], "--days"),
        (vec!["--days", "NaN"], "--days"),
        (vec!["--out-step", "0"], "--out-step"),
        (vec!["--epoch", "not-a-date"], "not-a-date"),
        (vec!["--scenario", "mars"], "mars"),
    ] {
        let mut a = vec!["propagate", "--out", out.to_str().unwrap()];
        a.extend(args.iter().copied());
        let o = geokeep(&a);
        assert!(!o.status.success(), "{a:?} accepted");
        assert!(stderr(&o).contains(needle), "{a:?}: {}", stderr(&o));
        assert!(!out.parent().unwrap().exists());
    }
}

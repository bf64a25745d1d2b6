//! The command line's values come from the registries: every registered controller, quantizer,
//! scenario and paper case is listed by `--help` and accepted, and anything else is refused
//! while the arguments are parsed (clap's usage status 2), naming the flag, the value and the
//! accepted names, with nothing written.

use geokeep_experiments::config::{ControllerKind, SCENARIOS};
use geokeep_experiments::reproduce::CASE_NAMES;
use geokeep_quantizers::QuantizerKind;
use std::process::{Command, Output};

fn geokeep(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("SLURM_ARRAY_TASK_COUNT")
        .output()
        .expect("run geokeep")
}

/// clap's exit status for a command line it refuses.
const USAGE: i32 = 2;

#[test]
fn run_help_lists_every_registered_controller_quantizer_and_scenario_with_its_help() {
    let o = geokeep(&["run", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for k in ControllerKind::ALL {
        assert!(
            help.contains(&format!("{}:", k.as_str())) && help.contains(k.help()),
            "`run --help` misses the controller {k}:\n{help}"
        );
    }
    for k in QuantizerKind::ALL {
        assert!(
            help.contains(&format!("{}:", k.as_str())) && help.contains(k.help()),
            "`run --help` misses the quantizer {k}:\n{help}"
        );
    }
    for s in SCENARIOS {
        assert!(
            help.contains(s),
            "`run --help` misses the scenario {s}:\n{help}"
        );
    }
}

#[test]
fn every_registered_name_is_accepted_by_the_parser() {
    // `config show` parses --scenario and exits at once; the run flags are checked by the
    // parser before the configuration is read, so an unreadable config file proves that the
    // value got past it.
    for s in SCENARIOS {
        let o = geokeep(&["config", "show", "--scenario", s]);
        assert!(
            o.status.success(),
            "{s}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let missing = dir.path().join("missing.toml");
    let out = dir.path().join("never");
    let mut kinds: Vec<(&str, &str)> = ControllerKind::ALL
        .iter()
        .map(|k| ("--controller", k.as_str()))
        .collect();
    kinds.extend(
        QuantizerKind::ALL
            .iter()
            .map(|k| ("--quantizer", k.as_str())),
    );
    for (flag, name) in kinds {
        let o = geokeep(&[
            "run",
            "--config",
            missing.to_str().unwrap(),
            flag,
            name,
            "--out",
            out.to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{flag} {name}: {err}");
        assert!(err.contains("missing.toml"), "{flag} {name}: {err}");
    }
    assert!(!out.exists());
}

#[test]
fn values_outside_the_registries_are_refused_naming_flag_value_and_the_known_names() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("never");
    let out = out.to_str().unwrap();
    let controllers: Vec<&str> = ControllerKind::ALL.iter().map(|k| k.as_str()).collect();
    let quantizers: Vec<&str> = QuantizerKind::ALL.iter().map(|k| k.as_str()).collect();
    let cases: &[(Vec<&str>, &str, &str, Vec<&str>)] = &[
        (
            vec!["run", "--controller", "pid"],
            "--controller",
            "'pid'",
            controllers,
        ),
        (
            vec!["run", "--quantizer", "dither"],
            "--quantizer",
            "'dither'",
            quantizers,
        ),
        (
            vec!["run", "--scenario", "mars"],
            "--scenario",
            "'mars'",
            SCENARIOS.to_vec(),
        ),
        (
            vec!["reproduce", "--cases", "pwm,bang-bang"],
            "--cases",
            "'bang-bang'",
            CASE_NAMES.to_vec(),
        ),
        (
            vec!["qp-sample", "--count", "1", "--controller", "lqr"],
            "--controller",
            "'lqr'",
            vec!["qp-mpc", "milp-mpc"],
        ),
        (
            vec!["qp-sample", "--count", "0"],
            "--count",
            "'0'",
            vec!["at least 1"],
        ),
        (
            vec!["reproduce", "--jobs", "0"],
            "--jobs",
            "'0'",
            vec!["at least 1"],
        ),
        (
            vec!["run", "--days", "-2"],
            "--days",
            "'-2'",
            vec!["finite number > 0"],
        ),
        (
            vec!["run", "--scored-days", "NaN"],
            "--scored-days",
            "'NaN'",
            vec!["finite number > 0"],
        ),
        (
            vec!["propagate", "--out-step", "0"],
            "--out-step",
            "'0'",
            vec!["finite number > 0"],
        ),
        (
            vec!["grid", "run", "spec.toml", "--shard", "5/4"],
            "--shard",
            "'5/4'",
            vec!["K must be between 1 and N = 4"],
        ),
        (
            vec!["grid", "run", "spec.toml", "--shard", "1-4"],
            "--shard",
            "'1-4'",
            vec!["K/N"],
        ),
        (
            vec!["ephemeris", "--epoch", "2017-13-01T00:00:00Z"],
            "--epoch",
            "'2017-13-01T00:00:00Z'",
            vec!["invalid UTC epoch"],
        ),
    ];
    for (args, flag, value, names) in cases {
        let mut a = args.clone();
        // Every command but ephemeris writes to --out.
        if a[0] != "ephemeris" {
            a.extend(["--out", out]);
        }
        let o = geokeep(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(USAGE), "{a:?}: {err}");
        assert!(o.stdout.is_empty(), "{a:?} printed to stdout");
        assert!(err.contains(flag) && err.contains(value), "{a:?}: {err}");
        for n in names {
            assert!(err.contains(n), "{a:?}: {n:?} not in {err}");
        }
        assert!(!dir.path().join("never").exists(), "{a:?} wrote {out}");
    }
}

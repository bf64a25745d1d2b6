//! `geokeep reproduce` end to end on a short span: every case directory, the report and its
//! figures, and bad input rejected before anything is written.

use std::process::Command;

fn geokeep(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_geokeep"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn reproduce_writes_every_case_and_the_report() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("rep");
    let o = geokeep(&[
        "reproduce",
        "--days",
        "1",
        "--scored-days",
        "0.5",
        "--cases",
        "continuous,pwm,sk-only",
        "--jobs",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for case in ["continuous", "pwm", "sk-only"] {
        for f in [
            "config.toml",
            "summary.json",
            "timeseries.csv",
            "firings.csv",
        ] {
            assert!(out.join(case).join(f).exists(), "{case}/{f}");
        }
    }
    // The cases not asked for are not run.
    assert!(!out.join("milp-exact").exists());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "Paper vs geokeep",
        "`continuous`",
        "`pwm`",
        "`sk-only`",
        "84.3",
        "79.82",
        "The paper's claims, checked",
    ] {
        assert!(report.contains(needle), "report lacks {needle}");
    }
    // Every figure the report links exists.
    for link in report.split("](").skip(1) {
        let path = link.split(')').next().unwrap();
        if path.ends_with(".svg") {
            let svg = std::fs::read_to_string(out.join(path)).unwrap();
            assert!(svg.starts_with("<svg"), "{path}");
        }
    }
    // The sk-only case holds every gimbal at its nominal angle: no thrust torque.
    let sk = std::fs::read_to_string(out.join("sk-only/config.toml")).unwrap();
    assert!(sk.contains("gimbal_limits_deg = [40.14"), "{sk}");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("reproduce.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["cases"].as_array().unwrap().len(), 3);
    // The PWM claims say what holds at the samples and what on the truth.
    assert!(report.contains("**at the control samples**"));
    assert!(report.contains("**on the truth**"));

    // `geokeep report` writes the same report again from the files alone: remove the report
    // and its figures, and make every run file read-only evidence that nothing ran.
    let figures: Vec<(std::path::PathBuf, String)> = std::fs::read_dir(out.join("figures"))
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            let text = std::fs::read_to_string(&p).unwrap();
            (p, text)
        })
        .collect();
    assert!(figures.len() >= 5, "{}", figures.len());
    let summary_before = std::fs::metadata(out.join("pwm/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    std::fs::remove_file(out.join("report.md")).unwrap();
    std::fs::remove_dir_all(out.join("figures")).unwrap();
    let o = geokeep(&["report", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).unwrap(),
        report,
        "the regenerated report differs"
    );
    for (p, text) in figures {
        assert_eq!(
            std::fs::read_to_string(&p).unwrap(),
            text,
            "{}",
            p.display()
        );
    }
    let summary_after = std::fs::metadata(out.join("pwm/summary.json"))
        .unwrap()
        .modified()
        .unwrap();
    assert_eq!(summary_before, summary_after, "a case was run again");
    // Not a result directory: an error naming it, exit non-zero.
    let o = geokeep(&["report", dir.path().to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a run directory"));
}

#[test]
fn bad_reproduce_options_are_rejected_and_write_nothing() {
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let out = dir.path().join("never");
    for (args, needle) in [
        (vec!["--cases", "continuous,bang-bang"], "bang-bang"),
        (vec!["--days", "-1"], "--days"),
        (vec!["--days", "1", "--scored-days", "2"], "--scored-days"),
        (vec!["--jobs", "0"], "--jobs"),
        (vec!["--scenario", "mars"], "mars"),
    ] {
        let mut a = vec!["reproduce", "--out", out.to_str().unwrap()];
        a.extend(args.iter().copied());
        let o = geokeep(&a);
        assert!(!o.status.success(), "{a:?} accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{a:?}: {err}");
        assert!(!out.exists(), "{a:?} wrote {}", out.display());
    }
}

#[test]
fn the_help_names_every_case() {
    let o = geokeep(&["reproduce", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for name in geokeep_experiments::reproduce::CASE_NAMES {
        assert!(
            help.contains(name),
            "`reproduce --help` misses the case {name}:\n{help}"
        );
    }
}

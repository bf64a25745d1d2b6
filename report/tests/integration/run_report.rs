//! The report generator on real run directories: two one-day closed-loop runs (ideal throttle
//! and sequential PWM) made with the crate's own API, then reports written from copies of them.

use geokeep_controllers::weights::LengthUnit;
use geokeep_experiments::config::Config;
use geokeep_experiments::run;
use geokeep_experiments::summary::SummaryError;
use geokeep_quantizers::QuantizerKind;
use geokeep_report::run::{write_report, PaperFigure, PaperMetric, ReportCase};
use geokeep_report::ReportError;
use geokeep_sim::Protocol;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The two finished runs, made once per test binary.
struct Runs {
    /// Holds `continuous/` and `pwm/`.
    dir: PathBuf,
    /// Total Δv per year of `continuous` and `pwm` (m/s).
    per_year_m_s: [f64; 2],
    /// Net out-of-plane Δv per year of `pwm` (m/s).
    pwm_out_of_plane_m_s: f64,
}

/// A fresh directory under the system's temporary directory.
fn unique_dir(tag: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let dir = std::env::temp_dir().join(format!(
        "geokeep-report-{}-{nanos}-{}-{tag}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn runs() -> &'static Runs {
    static RUNS: OnceLock<Runs> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = unique_dir("runs");
        let protocol = Protocol {
            days: 1.0,
            scored_days: 0.5,
        };
        let mut per_year_m_s = [0.0; 2];
        let mut pwm_out_of_plane_m_s = 0.0;
        for (i, (name, kind)) in [
            ("continuous", QuantizerKind::Continuous),
            ("pwm", QuantizerKind::Pwm),
        ]
        .into_iter()
        .enumerate()
        {
            let mut cfg = Config::builtin("paper").unwrap();
            cfg.controller.weights.position_unit = LengthUnit::Kilometre;
            cfg.initial.position_offset_hill_m = [522.0, 0.0, 0.0];
            cfg.quantizer.kind = kind;
            let (summary, out) = run::run(&cfg.clone().check().unwrap(), protocol, |_| {}).unwrap();
            run::write_outputs(&dir.join(name), &cfg, &summary, &out).unwrap();
            let dv = &summary.metrics.delta_v_m_s;
            per_year_m_s[i] = dv.total_per_year;
            if name == "pwm" {
                pwm_out_of_plane_m_s = dv.hill_net[2] * 365.25 / summary.days_scored;
            }
        }
        Runs {
            dir,
            per_year_m_s,
            pwm_out_of_plane_m_s,
        }
    })
}

/// A report directory holding copies of the two runs.
fn report_dir(tag: &str) -> PathBuf {
    let dir = unique_dir(tag);
    for case in ["continuous", "pwm"] {
        let from = runs().dir.join(case);
        let to = dir.join(case);
        std::fs::create_dir_all(&to).unwrap();
        for entry in std::fs::read_dir(&from).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
    dir
}

fn case(name: &str, description: &str, paper: Option<PaperFigure>) -> ReportCase {
    ReportCase {
        name: name.into(),
        description: description.into(),
        paper,
        failed: None,
        path: None,
    }
}

fn figure(metric: PaperMetric, value: f64, band: f64) -> Option<PaperFigure> {
    Some(PaperFigure {
        label: "annual Δv".into(),
        metric,
        value_m_s_per_year: value,
        band_fraction: Some(band),
    })
}

/// The standard set of cases: both runs with paper figures, and one failed case.
fn cases(paper: [Option<PaperFigure>; 2]) -> Vec<ReportCase> {
    let [c, p] = paper;
    vec![
        case("continuous", "QP MPC, ideal throttle", c),
        case("pwm", "QP MPC, sequential PWM", p),
        ReportCase {
            name: "milp-exact".into(),
            description: "QP MPC, MILP quantizer".into(),
            paper: None,
            failed: Some("HiGHS time limit on period 3".into()),
            path: None,
        },
    ]
}

/// The table row of `case` in the section starting at `heading`.
fn row<'a>(md: &'a str, heading: &str, case: &str) -> &'a str {
    let section = &md[md.find(heading).expect("section present")..];
    section
        .lines()
        .find(|l| l.starts_with(&format!("| `{case}` |")))
        .unwrap_or_else(|| panic!("no row for {case} under {heading}"))
}

#[test]
fn report_lists_every_case_and_links_drawn_svgs() {
    let dir = report_dir("full");
    let path = write_report(
        &dir,
        "Test report",
        "Preamble *as written*.\n",
        &cases([None, None]),
        "## Notes\n\nClosing words.\n",
    )
    .unwrap();
    assert_eq!(path, dir.join("report.md"));
    let md = std::fs::read_to_string(&path).unwrap();
    assert!(md.starts_with("# Test report\n\nPreamble *as written*.\n"));
    assert!(md.trim_end().ends_with("Closing words."));
    for name in ["continuous", "pwm", "milp-exact"] {
        row(&md, "## Paper vs geokeep", name);
        row(&md, "## Constraints and resources", name);
    }
    let failed = row(&md, "## Constraints and resources", "milp-exact");
    assert!(
        failed.contains("failed: HiGHS time limit on period 3"),
        "{failed}"
    );

    let links: Vec<&str> = md
        .match_indices("](figures/")
        .map(|(i, _)| {
            let rest = &md[i + 2..];
            &rest[..rest.find(')').unwrap()]
        })
        .collect();
    // Figs. 2–4 of the first case, Fig. 5 of the PWM case, and the Δv of every case.
    assert_eq!(links.len(), 5, "{links:?}");
    for (fig, name) in [
        ("fig2_", "continuous"),
        ("fig3_", "continuous"),
        ("fig4_", "continuous"),
        ("fig5_", "pwm"),
        ("delta_v_all", ""),
    ] {
        assert!(
            links.iter().any(|l| l.contains(fig) && l.contains(name)),
            "{fig} {name}: {links:?}"
        );
    }
    assert!(!links.iter().any(|l| l.contains("milp")));
    // The headings are numbered as the paper's, in order.
    let order: Vec<usize> = ["### Fig. 2", "### Fig. 3", "### Fig. 4", "### Fig. 5"]
        .iter()
        .map(|h| md.find(h).unwrap_or_else(|| panic!("{h} missing")))
        .collect();
    assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
    // Both window figures of every case, on the truth and at the samples.
    let header = md
        .lines()
        .find(|l| l.starts_with("| Case | Days scored"))
        .unwrap();
    for col in [
        "SK outside, truth",
        "SK outside, samples",
        "Att. outside, truth",
    ] {
        assert!(header.contains(col), "{header}");
    }
    assert!(md.contains("## Warnings"));
    for link in links {
        let svg = std::fs::read_to_string(dir.join(link)).unwrap();
        assert!(svg.starts_with("<svg"), "{link}");
        assert!(svg.contains("<text"), "{link}");
        assert!(svg.contains("time (days"), "{link}: axis label drawn");
        assert!(svg.len() < 1_000_000, "{link}: {} bytes", svg.len());
    }
    // No temporary file is left behind.
    for sub in [dir.clone(), dir.join("figures")] {
        for entry in std::fs::read_dir(sub).unwrap() {
            let name = entry.unwrap().file_name().to_string_lossy().into_owned();
            assert!(!name.contains(".tmp"), "{name}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_table_marks_band_hits_and_misses() {
    let r = runs();
    let dir = report_dir("band");
    // `continuous` is 10 % under its paper figure (inside ±20 %); `pwm`'s out-of-plane Δv is
    // half its paper figure (outside ±20 %).
    let paper = [
        figure(PaperMetric::TotalDeltaV, r.per_year_m_s[0] / 0.9, 0.2),
        figure(
            PaperMetric::OutOfPlaneDeltaV,
            2.0 * r.pwm_out_of_plane_m_s,
            0.2,
        ),
    ];
    let md = std::fs::read_to_string(write_report(&dir, "Bands", "", &cases(paper), "").unwrap())
        .unwrap();
    let hit = row(&md, "## Paper vs geokeep", "continuous");
    assert!(hit.contains("within ±20 %: yes"), "{hit}");
    assert!(hit.contains("| 0.900 |"), "{hit}");
    let miss = row(&md, "## Paper vs geokeep", "pwm");
    assert!(miss.contains("within ±20 %: no"), "{miss}");
    assert!(miss.contains("| 0.500 |"), "{miss}");
    assert!(miss.contains("out-of-plane"), "{miss}");
    let none = row(&md, "## Paper vs geokeep", "milp-exact");
    assert!(none.contains("| — |"), "{none}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Rewrites `file` of the `pwm` run in `dir` with `edit`.
fn edit(dir: &Path, file: &str, edit: impl FnOnce(String) -> String) {
    let path = dir.join("pwm").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, edit(text)).unwrap();
}

#[test]
fn missing_summary_key_names_the_file_and_the_key() {
    let dir = report_dir("key");
    edit(&dir, "summary.json", |text| {
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        v["solver"]
            .as_object_mut()
            .unwrap()
            .remove("p99_solve_us")
            .unwrap();
        v["an_unknown_key"] = serde_json::json!({"is": "ignored"});
        v.to_string()
    });
    let err = write_report(&dir, "t", "", &cases([None, None]), "").unwrap_err();
    assert!(
        matches!(&err, ReportError::Summary(SummaryError::Parse { .. })),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(text.contains("pwm/summary.json"), "{text}");
    assert!(
        text.contains("solver") && text.contains("p99_solve_us"),
        "{text}"
    );
    assert!(!dir.join("report.md").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_csv_column_names_the_file_and_the_column() {
    let dir = report_dir("column");
    edit(&dir, "timeseries.csv", |text| {
        text.replacen("wheel_2_rad_s", "wheel_two", 1)
    });
    let err = write_report(&dir, "t", "", &cases([None, None]), "").unwrap_err();
    let text = err.to_string();
    assert!(text.contains("pwm/timeseries.csv"), "{text}");
    assert!(text.contains("wheel_2_rad_s"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn malformed_csv_value_names_the_line_and_the_column() {
    let dir = report_dir("value");
    edit(&dir, "timeseries.csv", |text| {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let fields: Vec<&str> = lines[3].split(',').collect();
        let mut fields: Vec<String> = fields.into_iter().map(String::from).collect();
        fields[0] = "soon".into();
        lines[3] = fields.join(",");
        lines.join("\n")
    });
    let err = write_report(&dir, "t", "", &cases([None, None]), "").unwrap_err();
    let text = err.to_string();
    assert!(text.contains("pwm/timeseries.csv: line 4"), "{text}");
    assert!(text.contains("`t_s`"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every file of a report: `report.md` and the figures, by name.
fn report_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = vec![(
        "report.md".to_string(),
        std::fs::read(dir.join("report.md")).unwrap(),
    )];
    let mut figures: Vec<_> = std::fs::read_dir(dir.join("figures"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    figures.sort();
    for f in figures {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        files.push((name, std::fs::read(&f).unwrap()));
    }
    files
}

#[test]
fn a_run_report_from_memory_is_the_one_rebuilt_from_its_files() {
    let mut cfg = Config::builtin("paper").unwrap();
    cfg.quantizer.kind = QuantizerKind::Pwm;
    let checked = cfg.clone().check().unwrap();
    let protocol = Protocol {
        days: 1.0,
        scored_days: 0.5,
    };
    let (summary, out) = run::run(&checked, protocol, |_| {}).unwrap();
    let memory = unique_dir("memory");
    run::write_outputs(&memory, &cfg, &summary, &out).unwrap();
    let from_output = geokeep_report::run::CaseRun::from_output(summary, &out, cfg);
    geokeep_report::run::write_run_report(&memory, from_output).unwrap();
    // The same directory's files, copied, and its report rebuilt from them alone.
    let disk = unique_dir("disk");
    for f in [
        "config.toml",
        "summary.json",
        "timeseries.csv",
        "firings.csv",
    ] {
        std::fs::copy(memory.join(f), disk.join(f)).unwrap();
    }
    geokeep_report::run::rewrite_run_report(&disk).unwrap();
    let (a, b) = (report_files(&memory), report_files(&disk));
    assert!(a.len() >= 4, "report.md and the figures: {}", a.len());
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(
            x == y,
            "{name} differs between the report from memory and from the files"
        );
    }
}

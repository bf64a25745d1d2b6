//! The report of runs: `report.md` with SVG figures under `figures/`, from runs kept in
//! memory or read from their directories (`geokeep_experiments::run` writes them).
//!
//! - [`read`]: typed reading of a run directory (`summary.json` through
//!   [`geokeep_experiments::summary::Summary`], `timeseries.csv` through [`geokeep_sim::timeseries::TimeSeries`],
//!   `config.toml` through [`geokeep_experiments::config::Config`]);
//! - [`tables`]: the Markdown tables;
//! - [`figures`]: the figures, numbered as the paper's (Fig. 2–5), then the extra ones;
//! - this module: assembling and writing the report ([`write_report`], [`write_run_report`]).
//!
//! Quantities are SI inside (s, m, rad, N); degrees, days, kilometres and millinewtons appear
//! only in the files read and in the tables and figures written. Every file is written to a
//! temporary name in its directory and renamed into place, `report.md` last.

pub mod figures;
pub mod read;
pub mod tables;

use crate::ReportError;
use figures::FigureEntry;
pub use geokeep_experiments::cases::{PaperFigure, PaperMetric, ReportCase};
use geokeep_model::error::FileError;
pub use read::CaseRun;
use std::path::{Path, PathBuf};

/// Reads the runs of `cases` that did not fail.
pub fn read_runs(dir: &Path, cases: &[ReportCase]) -> Result<Vec<Option<CaseRun>>, ReportError> {
    for case in cases {
        let n = case.name.as_str();
        if n.is_empty() || n == "." || n == ".." || n.contains(['/', '\\']) {
            return Err(ReportError::BadCaseName(case.name.clone()));
        }
    }
    cases
        .iter()
        .map(|c| match c.failed {
            Some(_) => Ok(None),
            None => CaseRun::read(&c.run_dir(dir)).map(Some),
        })
        .collect()
}

/// Draws the figures: Fig. 2–4 of the first finished case, Fig. 5 of the first other finished
/// case with the PWM quantizer, an overview of every other finished case, and the Δv of every
/// case when there are several.
fn draw_figures(
    dir: &Path,
    cases: &[ReportCase],
    runs: &[Option<CaseRun>],
) -> Result<Vec<FigureEntry>, ReportError> {
    let done: Vec<(&ReportCase, &CaseRun)> = cases
        .iter()
        .zip(runs)
        .filter_map(|(c, r)| r.as_ref().map(|r| (c, r)))
        .collect();
    let Some(&(main_case, main_run)) = done.first() else {
        return Ok(Vec::new());
    };
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir)
        .map_err(|source| ReportError::File(FileError::new(fig_dir.clone(), source)))?;
    let mut out = vec![
        figures::overview(&fig_dir, Some(2), main_case, main_run)?,
        figures::thrust_and_gimbal(&fig_dir, main_case, main_run)?,
        figures::delta_v_split(&fig_dir, main_case, main_run)?,
    ];
    let pwm = done
        .iter()
        .skip(1)
        .find(|(_, r)| r.summary.quantizer == "pwm")
        .copied();
    if let Some((c, r)) = pwm {
        out.push(figures::overview(&fig_dir, Some(5), c, r)?);
    }
    for &(c, r) in done.iter().skip(1) {
        if pwm.is_some_and(|(p, _)| p.name == c.name) {
            continue;
        }
        out.push(figures::overview(&fig_dir, None, c, r)?);
    }
    if done.len() > 1 {
        out.push(figures::delta_v_all(&fig_dir, &done)?);
    }
    for &(c, r) in &done {
        out.extend(figures::navigation(&fig_dir, c, r)?);
        out.extend(figures::ground(&fig_dir, c, r)?);
    }
    Ok(out)
}

/// Writes `<dir>/report.md` and its figures under `<dir>/figures/` from the run directories of
/// the cases that did not fail, and returns the path of `report.md`.
///
/// The report holds `# {title}`, `preamble_md` verbatim, a table of the paper's figures
/// against geokeep's, a table of constraints and resources (each window figure on the truth
/// and at the samples), the warnings of every case, the figures with captions and `notes_md`
/// verbatim. Every file is written atomically, `report.md` last.
pub fn write_report(
    dir: &Path,
    title: &str,
    preamble_md: &str,
    cases: &[ReportCase],
    notes_md: &str,
) -> Result<PathBuf, ReportError> {
    let runs = read_runs(dir, cases)?;
    write_report_with_runs(dir, title, preamble_md, cases, &runs, notes_md)
}

/// [`write_report`] with the runs already read ([`read_runs`]).
pub fn write_report_with_runs(
    dir: &Path,
    title: &str,
    preamble_md: &str,
    cases: &[ReportCase],
    runs: &[Option<CaseRun>],
    notes_md: &str,
) -> Result<PathBuf, ReportError> {
    let figures_written = draw_figures(dir, cases, runs)?;
    let mut md = format!("# {title}\n\n");
    md.push_str(preamble_md);
    if !preamble_md.ends_with('\n') {
        md.push('\n');
    }
    if cases.len() > 1 || cases.iter().any(|c| c.paper.is_some()) {
        md.push_str("\n## Paper vs geokeep\n\n");
        md.push_str(
            "Paper figures against geokeep's over the scored window, in m/s per Julian year. \
             The band column says whether geokeep's value lies within the stated relative band \
             around the paper's.\n\n",
        );
        md.push_str(&tables::paper_table(cases, runs));
    }
    md.push_str("\n## The Δv split\n\n");
    md.push_str(
        "The paper's split of the annual Δv (§IV): north-south station keeping is the net \
         out-of-plane Δv times the nominal-geometry factor 1/(cos δ cos γ̄); the rest is \
         east-west keeping and momentum management. The paper: 84.3 = 75.8 (55 × 1.3789) + \
         8.5 m/s/yr, and R_torque = 0 costs 3.05 m/s/yr more in momentum dumping. The last \
         three columns set the out-of-plane Δv against its physical minimum: the free \
         inclination drift over the scored window (the change of the inclination vector on \
         the truth with the thrusters off, from the same initial state and epoch) times the \
         orbital speed, per year; a ratio of 1 would undo the drift with ideal impulses.\n\n",
    );
    md.push_str(&tables::split_table(cases, runs));
    md.push_str("\n## Constraints and resources\n\n");
    md.push_str(
        "Over the scored window of each case. SK: station keeping (latitude or longitude \
         outside its window). \"Truth\": the fraction of time outside, judged on the nonlinear \
         truth at every integration step; \"samples\": the fraction of control samples \
         outside, which is all a discrete-time controller sees. Attitude errors about the body \
         axes p1, p2, p3; wheel trend: least-squares slope of the wheel speed magnitude; \
         solve: wall time of one controller step.\n\n",
    );
    md.push_str(&tables::resources_table(cases, runs));
    md.push_str("\n## Thruster operations\n\n");
    md.push_str(
        "Per thruster 1 / 2 / 3 / 4, over the scored window, on the delivered firings. A burn \
         is a run of one thruster's firings with gaps of at most 1 ms (a burn continued across \
         a period boundary is one ignition); it counts in the window when it starts in it. \
         Shadow on-time: on-time while the truth's shadow hides more than \
         `operations.eclipse_max_obscured` of the Sun. Life use: ignitions a year against \
         `operations.rated_ignitions / operations.mission_years` (— when unrated). Dropped \
         impulse: what the operating rules did not deliver (outages, forbidden shadow).\n\n",
    );
    md.push_str(&tables::operations_table(cases, runs));
    md.push_str("\n## Warnings\n\n");
    md.push_str(
        "Each run checks its own health (the thresholds are in each sentence); a warning \
         marks a configuration whose figures should not be read as a working design.\n\n",
    );
    let warnings = tables::warnings_list(cases, runs);
    md.push_str(if warnings.is_empty() {
        "No finished case.\n"
    } else {
        &warnings
    });
    md.push_str("\n## Figures\n\n");
    if figures_written.is_empty() {
        md.push_str("No finished case to plot.\n");
    } else {
        md.push_str(
            "Numbered as the paper's. A series with more samples than its plot has pixel \
             columns is drawn as the minimum and maximum of each column, so every extreme is \
             kept.\n",
        );
        for f in &figures_written {
            f.write_markdown(&mut md);
        }
    }
    md.push('\n');
    md.push_str(notes_md);
    if !notes_md.ends_with('\n') {
        md.push('\n');
    }
    let path = dir.join("report.md");
    geokeep_experiments::atomic::write_bytes(&path, md.as_bytes())?;
    Ok(path)
}

/// Writes `report.md` of a single run directory (`geokeep report DIR` on a `run`'s output),
/// from its files ([`CaseRun::read`]).
pub fn rewrite_run_report(dir: &Path) -> Result<PathBuf, ReportError> {
    write_run_report(dir, CaseRun::read(dir)?)
}

/// Writes `dir/report.md` of one run, kept in memory ([`CaseRun::from_output`]) or read.
pub fn write_run_report(dir: &Path, run: CaseRun) -> Result<PathBuf, ReportError> {
    let s = &run.summary;
    let case = ReportCase {
        name: format!("{}+{}", s.controller, s.quantizer),
        description: format!(
            "{} + {}, scenario `{}`, epoch {}",
            s.controller, s.quantizer, s.scenario, s.epoch_utc
        ),
        paper: None,
        failed: None,
        path: Some(PathBuf::from(".")),
    };
    let preamble = format!(
        "One run: controller `{}`, quantizer `{}`, scenario `{}`, epoch {}; {} days \
         simulated, the last {} scored. Configuration hash `{}`.\n",
        s.controller,
        s.quantizer,
        s.scenario,
        s.epoch_utc,
        tables::plain(s.days_simulated),
        tables::plain(s.days_scored),
        s.config_hash
    );
    let title = format!("geokeep run: {} + {}", s.controller, s.quantizer);
    write_report_with_runs(dir, &title, &preamble, &[case], &[Some(run)], "")
}

//! The report of a fleet run (`[fleet]`, several satellites in one slot): `report.md` with two
//! SVG figures under `figures/`, from the directory `geokeep_experiments::fleet` writes.
//!
//! - [`read`]: the fleet's `summary.json`, `separation.csv` and each satellite's
//!   `timeseries.csv` ([`FleetFiles`]);
//! - [`figures`]: the relative motion in the box and the closest pair's distance;
//! - this module: the Markdown ([`write_fleet_report`]), and the rewrite of every report of a
//!   fleet directory ([`rewrite_fleet_report`]).
//!
//! Each satellite's folder holds a single run's files and its own run report
//! ([`crate::run::write_run_report`]), linked from the fleet's. Quantities are SI inside;
//! kilometres, degrees and days appear only in the tables and figures. Every file is written
//! to a temporary name in its directory and renamed into place, `report.md` last.

pub mod figures;
pub mod read;

use crate::run::figures::FigureEntry;
use crate::run::tables::{cell, pct, plain, sig};
use crate::ReportError;
use geokeep_experiments::fleet::{FleetSummary, SatelliteFigures};
use geokeep_experiments::summary::Summary;
use geokeep_model::constants::DAY_S;
use geokeep_model::error::FileError;
pub use read::{Distances, FleetFiles};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes `<dir>/report.md` of the fleet run `dir` and its figures under `<dir>/figures/`
/// ([`figures::RELATIVE_MOTION_FILE`], and [`figures::CLOSEST_PAIR_FILE`] when the fleet has a
/// pair), and returns the path of `report.md`.
///
/// The report holds the fleet's figures (strategy, box, minimum separation, closest approach,
/// time below the minimum separation, the targets' design closest approach, wall time), a
/// table of each satellite's target and figures with a link to its own report, the figures
/// with captions and the summary's warnings.
pub fn write_fleet_report(dir: &Path) -> Result<PathBuf, ReportError> {
    let files = FleetFiles::read(dir)?;
    write_fleet_report_with(dir, &files)
}

/// [`write_fleet_report`] with the files already read ([`FleetFiles::read`]).
pub fn write_fleet_report_with(dir: &Path, files: &FleetFiles) -> Result<PathBuf, ReportError> {
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir)
        .map_err(|source| ReportError::File(FileError::new(fig_dir.clone(), source)))?;
    let motion = figures::relative_motion(&fig_dir, files)?;
    let closest = figures::closest_pair(&fig_dir, files)?;
    let md = markdown(files, &motion, closest.as_ref());
    let path = dir.join("report.md");
    geokeep_experiments::atomic::write_bytes(&path, md.as_bytes())?;
    Ok(path)
}

/// Writes every satellite's run report again from its folder
/// ([`crate::run::rewrite_run_report`]), then the fleet's ([`write_fleet_report`]):
/// `geokeep report DIR` on a fleet run. Returns the path of the fleet's `report.md`.
pub fn rewrite_fleet_report(dir: &Path) -> Result<PathBuf, ReportError> {
    let summary = Summary::read(&dir.join("summary.json"))?;
    let fleet = read::fleet_of(dir, &summary)?;
    for sat_dir in read::satellite_dirs(dir, fleet)? {
        crate::run::rewrite_run_report(&sat_dir)?;
    }
    write_fleet_report(dir)
}

/// `n satellite(s)`.
pub(super) fn satellites_text(n: usize) -> String {
    format!("{n} satellite{}", if n == 1 { "" } else { "s" })
}

/// The whole `report.md`.
fn markdown(files: &FleetFiles, motion: &FigureEntry, closest: Option<&FigureEntry>) -> String {
    let s = &files.summary;
    let fleet = files.fleet();
    let n = fleet.satellites.len();
    let mut md = format!(
        "# geokeep fleet: {}, {}\n\n",
        satellites_text(n),
        fleet.strategy
    );
    let _ = writeln!(
        md,
        "A fleet of {} in one slot: controller `{}`, quantizer `{}`, scenario `{}`, epoch {}; \
         {} days simulated, the last {} scored. Configuration hash `{}`. Every satellite is \
         its own closed loop, stepped in lock-step with the others; its run is in its own \
         folder, with its report. The figures of the fleet's `summary.json` outside its \
         `fleet` object are those of the lead satellite, `{}`.",
        satellites_text(n),
        s.controller,
        s.quantizer,
        s.scenario,
        s.epoch_utc,
        plain(s.days_simulated),
        plain(s.days_scored),
        s.config_hash,
        fleet.lead
    );
    md.push_str("\n## The fleet\n\n");
    md.push_str(
        "The closest approach and the time below the minimum separation are taken over the \
         scored span, between the satellites' true positions at common sample times; the \
         design closest approach is that of the targets alone, over one day.\n\n",
    );
    md.push_str(&fleet_table(s, fleet));
    md.push_str("\n## Satellites\n\n");
    md.push_str(
        "Each satellite's target in the slot (relative eccentricity vector δe, relative \
         inclination vector δi and mean longitude offset δλ; \"centre\": the slot's centre) \
         and its figures over the scored span: Δv per Julian year, the time outside the box \
         and outside the attitude window on the truth, and the ignitions of all thrusters.\n\n",
    );
    md.push_str(&satellites_table(fleet));
    md.push_str("\n## Figures\n\n");
    md.push_str(
        "On the truth. A series with more samples than its plot has pixel columns is drawn as \
         the lowest and highest sample of each column, so every extreme is kept.\n",
    );
    for f in std::iter::once(motion).chain(closest) {
        f.write_markdown(&mut md);
    }
    if closest.is_none() {
        md.push_str(
            "\n### Closest pair\n\nA fleet of one satellite has no pair: there is no distance \
             between satellites to draw and no closest approach.\n",
        );
    }
    md.push_str("\n## Warnings\n\n");
    md.push_str(
        "Each satellite's warnings, named, and the fleet's own (a pair below the minimum \
         separation, targets that come closer than it).\n\n",
    );
    if s.warnings.is_empty() {
        md.push_str("None.\n");
    } else {
        for w in &s.warnings {
            let _ = writeln!(md, "- {w}.");
        }
    }
    md
}

/// The fleet's figures, one row each.
fn fleet_table(s: &Summary, fleet: &FleetSummary) -> String {
    let half_km = figures::box_half_width_m(fleet.box_deg) / 1e3;
    let [a, b] = &fleet.closest_approach_pair;
    let closest = if fleet.closest_approach_km.is_finite() {
        format!(
            "{} km, `{}` and `{}`, day {:.3}",
            sig(fleet.closest_approach_km, 4),
            cell(a),
            cell(b),
            fleet.closest_approach_t_s / DAY_S
        )
    } else {
        "— (no pair)".into()
    };
    let design = if fleet.design_closest_approach_km.is_finite() {
        format!("{} km", sig(fleet.design_closest_approach_km, 4))
    } else {
        "— (no pair)".into()
    };
    let scored_s = s.days_scored * DAY_S;
    let below = fleet.time_below_min_separation_s;
    let below_share = if scored_s > 0.0 {
        format!(" ({} % of the scored span)", pct(below / scored_s))
    } else {
        String::new()
    };
    let one_at_a_time = if fleet.one_at_a_time {
        "yes: each control period is cut into one firing slot per satellite"
    } else {
        "no"
    };
    let rows = [
        ("Strategy", format!("`{}`", cell(&fleet.strategy))),
        ("One at a time", one_at_a_time.to_string()),
        (
            "Box (half-width)",
            format!(
                "±{}° in longitude and latitude (±{} km along-track and cross-track)",
                plain(fleet.box_deg),
                sig(half_km, 3)
            ),
        ),
        (
            "Minimum separation",
            format!("{} km", plain(fleet.min_separation_km)),
        ),
        ("Closest approach", closest),
        (
            "Time below the minimum separation",
            format!("{} s{below_share}", plain(below)),
        ),
        ("Design closest approach (the targets alone)", design),
        (
            "Distance samples",
            format!("every {} s", plain(fleet.sample_s)),
        ),
        ("Wall time", format!("{:.1} s", s.wall_time_s)),
    ];
    let mut md = String::from("| Figure | Value |\n|---|---|\n");
    for (name, value) in rows {
        let _ = writeln!(md, "| {name} | {value} |");
    }
    md
}

/// A vector of two components with three significant digits.
fn pair_text(v: [f64; 2]) -> String {
    format!("({}, {})", sig(v[0], 3), sig(v[1], 3))
}

/// The target cells of a satellite: δe, δi (deg), δλ (deg).
fn target_cells(sat: &SatelliteFigures) -> [String; 3] {
    match &sat.target {
        Some(t) => [
            pair_text(t.delta_e),
            pair_text(t.delta_i_deg),
            sig(t.delta_lon_deg, 3),
        ],
        None => ["centre".into(), "centre".into(), "centre".into()],
    }
}

/// Each satellite's target and figures, with a link to its report; a coordinated fleet's also
/// with the scored periods each planned with a keep-out row bounded.
fn satellites_table(fleet: &FleetSummary) -> String {
    let coordinated = fleet.strategy == "coordinated";
    let (extra_head, extra_rule) = if coordinated {
        (" Periods with keep-out bounds |", "---:|")
    } else {
        ("", "")
    };
    let mut md = format!(
        "| Satellite | Target δe | Target δi (deg) | Target δλ (deg) | Δv/yr (m/s) | Outside \
         the box, truth (%) | Outside the attitude window, truth (%) | Ignitions |{extra_head} \
         Report |\n|---|---|---|---:|---:|---:|---:|---:|{extra_rule}---|\n",
    );
    for sat in &fleet.satellites {
        let name = cell(&sat.name);
        let lead = if sat.name == fleet.lead {
            " (lead)"
        } else {
            ""
        };
        let [de, di, dl] = target_cells(sat);
        let extra = if coordinated {
            format!(" {} |", sat.keep_out_periods)
        } else {
            String::new()
        };
        let _ = writeln!(
            md,
            "| `{name}`{lead} | {de} | {di} | {dl} | {} | {} | {} | {} |{extra} \
             [{name}/report.md]({name}/report.md) |",
            sig(sat.delta_v_m_s_per_yr, 4),
            pct(sat.station_outside_time_fraction),
            pct(sat.attitude_outside_time_fraction),
            sat.ignitions
        );
    }
    md
}

#[cfg(test)]
mod tests;

//! The figures of a grid's report, each an SVG file under `DIR/figures/` drawn from the
//! finished rows: the Pareto figure, the trade-off along a numeric axis, the figure of each
//! numeric axis, the wall-time figure of each positive one, and the distribution over the
//! seeds. Lines are named as [`super::axes`] says.

use super::axes::{
    all_paths, alongside, axis_x, column_index, is_seed, level_of, lines_without, short_name, Line,
};
use super::pareto::{front_2d, objectives, DISTRIBUTED};
use crate::plot::{self, Curve, Panel, Style};
use crate::ReportError;
use geokeep_experiments::grid::cell::display_value;
use geokeep_experiments::grid::merge::Row;
use geokeep_experiments::grid::spec::Factor;
use std::path::Path;

/// The dashed curve through the non-dominated points of `pts` (indices into `ok`), its legend
/// listing their numbers in the table.
fn front_curve(pts: &[(f64, f64)], ok: &[&Row], colour: usize) -> Curve {
    let on = front_2d(pts);
    let names: Vec<String> = on.iter().map(|&i| ok[i].index.to_string()).collect();
    Curve::new(
        format!("Pareto front: {}", names.join(", ")),
        colour,
        on.iter().map(|&i| pts[i]).collect(),
    )
    .styled(Style::DashedRings)
}

/// The colour groups of the Pareto figure: the levels of the first factor that is not a seed
/// (named by its columns), each with the indices into `ok` of its rows; all cells in one
/// group when every factor is a seed.
fn colour_groups(factors: &[Factor], ok: &[&Row]) -> Vec<(String, Vec<usize>)> {
    let paths = all_paths(factors);
    let Some(fi) = factors
        .iter()
        .position(|f| !f.paths.iter().all(|p| is_seed(p)))
    else {
        return vec![("cells".into(), (0..ok.len()).collect())];
    };
    let f = &factors[fi];
    f.levels
        .iter()
        .map(|level| {
            let name = f
                .paths
                .iter()
                .zip(level)
                .map(|(p, v)| format!("{} = {}", short_name(p, &paths), display_value(v)))
                .collect::<Vec<_>>()
                .join(", ");
            let members = (0..ok.len())
                .filter(|&i| level_of(ok[i], factors, fi) == *level)
                .collect();
            (name, members)
        })
        .collect()
}

/// `pareto.svg`: Δv against the time outside each window, every finished cell a point
/// coloured by its group, the front of each pair joined. Returns its file name.
pub(super) fn pareto_figure(
    fig_dir: &Path,
    factors: &[Factor],
    ok: &[&Row],
) -> Result<String, ReportError> {
    let file = "pareto.svg";
    let objs: Vec<[f64; 3]> = ok
        .iter()
        .map(|r| objectives(r).unwrap_or([f64::NAN; 3]))
        .collect();
    let groups = colour_groups(factors, ok);
    let mut panels = Vec::new();
    // The busiest thruster's ignitions per year (its mean per day × 365.25).
    let ignitions: Vec<f64> = ok
        .iter()
        .map(|r| {
            (1..=4)
                .filter_map(|i| r.get(&format!("ignitions_per_day_mean_{i}")))
                .fold(f64::NAN, f64::max)
                * 365.25
        })
        .collect();
    for k in 1..=3 {
        let pts: Vec<(f64, f64)> = if k < 3 {
            objs.iter().map(|o| (100.0 * o[k], o[0])).collect()
        } else {
            objs.iter()
                .zip(&ignitions)
                .map(|(o, &n)| (n, o[0]))
                .collect()
        };
        // At least 0–0.1 %, so that a panel of windows kept all the time is not a sliver.
        let x_range = plot::padded_range(pts.iter().map(|p| p.0).chain([0.0, 0.1]));
        let (title, x_label) = match k {
            1 | 2 => {
                let what = if k == 1 { "station" } else { "attitude" };
                (
                    format!("Δv against the time outside the {what} window"),
                    format!("time outside the {what} window, on the truth (% of the scored time)"),
                )
            }
            _ => (
                "Δv against the ignitions".to_string(),
                "ignitions per year of the busiest thruster".to_string(),
            ),
        };
        let mut panel = Panel::new(&title, &x_label, "Δv (m/s per year)", x_range);
        for (g, (name, members)) in groups.iter().enumerate() {
            let points: Vec<(f64, f64)> = members.iter().map(|&i| pts[i]).collect();
            let labels = members.iter().map(|&i| ok[i].index.to_string()).collect();
            if !points.is_empty() {
                panel.curves.push(
                    Curve::new(name.clone(), g, points)
                        .styled(Style::Points)
                        .labelled(labels),
                );
            }
        }
        panel.curves.push(front_curve(&pts, ok, groups.len()));
        panels.push(panel);
    }
    plot::render(
        &fig_dir.join(file),
        "Δv against the violations and the ignitions: every finished cell, the non-dominated \
         ones joined",
        &panels,
        1,
        420,
    )
    .map_err(ReportError::from)?;
    Ok(file.into())
}

/// The trade-off figure along numeric axis `(fi, j)`: Δv against the time outside the
/// attitude window (truth), one path per combination of the other factors through its cells
/// in the order of the axis, and the front of the pair.
pub(super) fn tradeoff_figure(
    path: &Path,
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&Row],
) -> Result<(), ReportError> {
    let col = column_index(factors, fi, j);
    let point = |r: &Row| -> Option<(f64, f64)> {
        Some((
            100.0 * r.get("attitude_outside_time_fraction")?,
            r.get("dv_total_m_s_per_yr")?,
        ))
    };
    let pts: Vec<(f64, f64)> = ok
        .iter()
        .map(|r| point(r).unwrap_or((f64::NAN, f64::NAN)))
        .collect();
    let x_range = plot::padded_range(pts.iter().map(|p| p.0).chain([0.0, 0.1]));
    let axis = &factors[fi].paths[j];
    let mut panel = Panel::new(
        &format!(
            "Δv against the time outside the attitude window, along {}",
            short_name(axis, &all_paths(factors))
        ),
        "time outside the attitude window, on the truth (% of the scored time)",
        "Δv (m/s per year)",
        x_range,
    );
    let lines = lines_without(factors, fi, j, ok);
    for (n, line) in lines.iter().enumerate() {
        let mut along: Vec<(f64, (f64, f64), String)> = line
            .members
            .iter()
            .filter_map(|r| {
                let x = axis_x(&r.values[col])?;
                let label = format!("{} ({})", r.index, display_value(&r.values[col]));
                Some((x, point(r)?, label))
            })
            .collect();
        along.sort_by(|a, b| a.0.total_cmp(&b.0));
        let labels = along.iter().map(|a| a.2.clone()).collect();
        panel.curves.push(
            Curve::new(line.name.clone(), n, along.iter().map(|a| a.1).collect())
                .styled(Style::LineAndPoints)
                .labelled(labels),
        );
    }
    panel.curves.push(front_curve(&pts, ok, lines.len()));
    plot::render(
        path,
        &format!("Fuel against pointing along {axis}"),
        &[panel],
        1,
        480,
    )
    .map_err(ReportError::from)?;
    Ok(())
}

/// `cost-<n>.svg` of positive numeric axis `(fi, j)`: log10 of each cell's wall time against
/// log10 of the axis, one line per combination of the other factors with its least-squares
/// power law drawn dashed. Returns the fitted exponent of every line with two cells or more.
pub(super) fn cost_figure(
    path: &Path,
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&Row],
) -> Result<Vec<(String, f64)>, ReportError> {
    let axis = &factors[fi].paths[j];
    let col = column_index(factors, fi, j);
    let x_of = |r: &Row| axis_x(&r.values[col]);
    let xs: Vec<f64> = ok.iter().filter_map(|r| x_of(r)).map(f64::log10).collect();
    let mut panel = Panel::new(
        "Wall time of a cell",
        &format!("log10 {axis}"),
        "log10 wall time (s)",
        plot::padded_range(xs.into_iter()),
    );
    let short = short_name(axis, &all_paths(factors));
    let mut fits = Vec::new();
    for (n, line) in lines_without(factors, fi, j, ok).into_iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = line
            .members
            .iter()
            .filter_map(|r| Some((x_of(r)?, r.get("wall_time_s")?)))
            .filter(|&(x, w)| x > 0.0 && w > 0.0)
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let logs: Vec<(f64, f64)> = pts.iter().map(|&(x, w)| (x.log10(), w.log10())).collect();
        panel
            .curves
            .push(Curve::new(line.name.clone(), n, logs.clone()).styled(Style::LineAndPoints));
        if let Some(p) = plot::power_law_exponent(&pts) {
            // The fitted line through the mean of the logs.
            let k = logs.len() as f64;
            let mx = logs.iter().map(|q| q.0).sum::<f64>() / k;
            let my = logs.iter().map(|q| q.1).sum::<f64>() / k;
            let fit = logs.iter().map(|&(x, _)| (x, my + p * (x - mx))).collect();
            panel.curves.push(
                Curve::new(format!("{}: ∝ {short}^{p:.2}", line.name), n, fit)
                    .styled(Style::Dashed),
            );
            fits.push((line.name, p));
        }
    }
    plot::render(path, &format!("Wall time against {axis}"), &[panel], 1, 420)
        .map_err(ReportError::from)?;
    Ok(fits)
}

/// The points `(axis value, column)` of `members` that have both, in the order of the axis.
fn series(members: &[&Row], col: usize, column: &str, scale: f64) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = members
        .iter()
        .filter_map(|r| Some((axis_x(&r.values[col])?, scale * r.get(column)?)))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts
}

/// The quantities of an axis figure's first panels: column, title, vertical label, scale.
const AXIS_PANELS: [(&str, &str, &str, f64); 3] = [
    (
        "dv_total_m_s_per_yr",
        "Δv per year",
        "Δv (m/s per year)",
        1.0,
    ),
    (
        "station_outside_time_fraction",
        "Time outside the station window (truth)",
        "% of the scored time",
        100.0,
    ),
    (
        "attitude_outside_time_fraction",
        "Time outside the attitude window (truth)",
        "% of the scored time",
        100.0,
    ),
];

/// The panels an axis figure adds when some cell is a fleet of two or more satellites
/// (column, title, vertical label, scale): the fleet's own figures, which the lead
/// satellite's panels above them do not show.
const FLEET_AXIS_PANELS: [(&str, &str, &str, f64); 4] = [
    (
        "fleet_closest_approach_km",
        "Closest approach of any two satellites (truth, scored span)",
        "distance (km)",
        1.0,
    ),
    (
        "fleet_dv_max_m_s_per_yr",
        "Largest Δv per year of the fleet's satellites",
        "Δv (m/s per year)",
        1.0,
    ),
    (
        "fleet_station_outside_time_fraction_max",
        "Largest time outside the station window of the fleet's satellites (truth)",
        "% of the scored time",
        100.0,
    ),
    (
        "fleet_attitude_outside_time_fraction_max",
        "Largest time outside the attitude window of the fleet's satellites (truth)",
        "% of the scored time",
        100.0,
    ),
];

/// The figure of numeric axis `(fi, j)`: Δv and both violations against it, one line per
/// combination of the other factors, then the out-of-plane Δv beside its ideal, then, when
/// some cell is a fleet, the fleet's closest approach, largest Δv and largest violations
/// ([`FLEET_AXIS_PANELS`]; a fleet's first panels are its lead satellite's).
pub(super) fn axis_figure(
    path: &Path,
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&Row],
) -> Result<(), ReportError> {
    let axis = &factors[fi].paths[j];
    let col = column_index(factors, fi, j);
    let lines = lines_without(factors, fi, j, ok);
    let is_epoch = factors[fi]
        .levels
        .iter()
        .all(|l| matches!(l[j], toml::Value::String(_)));
    let x_label = match (is_epoch, alongside(factors, fi, j)) {
        (true, _) => format!("{axis} (year)"),
        (false, Some(a)) => format!("{axis} (with {} alongside)", a.replace('`', "")),
        (false, None) => axis.clone(),
    };
    let x_range = plot::padded_range(ok.iter().filter_map(|r| axis_x(&r.values[col])));
    // One panel of `column` against the axis, a line per combination of the other factors.
    let against = |(column, title, y_label, scale): (&str, &str, &str, f64)| {
        let mut panel = Panel::new(title, &x_label, y_label, x_range);
        for (n, line) in lines.iter().enumerate() {
            let pts = series(&line.members, col, column, scale);
            panel
                .curves
                .push(Curve::new(line.name.clone(), n, pts).styled(Style::LineAndPoints));
        }
        panel
    };
    let mut panels: Vec<Panel> = AXIS_PANELS.into_iter().map(against).collect();
    let mut panel = Panel::new(
        "Out-of-plane Δv and the ideal (free inclination drift × orbital speed)",
        &x_label,
        "Δv (m/s per year)",
        x_range,
    );
    panel.curves = out_of_plane_curves(&lines, col);
    panels.push(panel);
    if super::tables::has_fleets(ok) {
        panels.extend(FLEET_AXIS_PANELS.into_iter().map(against));
    }
    plot::render(path, &format!("Against {axis}"), &panels, 1, 320).map_err(ReportError::from)?;
    Ok(())
}

/// The out-of-plane Δv of each line beside its physical minimum, the free inclination drift ×
/// the orbital speed: one dashed curve when every line has the same ideal at each value of
/// the axis (the ideal depends on the epoch and the span, not on the controller), one per
/// line otherwise.
fn out_of_plane_curves(lines: &[Line<'_>], col: usize) -> Vec<Curve> {
    let mut curves = Vec::new();
    let mut ideals = Vec::new();
    for (n, line) in lines.iter().enumerate() {
        let pts = series(&line.members, col, "dv_out_of_plane_m_s_per_yr", 1.0);
        curves.push(Curve::new(line.name.clone(), n, pts).styled(Style::LineAndPoints));
        let ideal = series(&line.members, col, "dv_out_of_plane_ideal_m_s_per_yr", 1.0);
        ideals.push((n, &line.name, ideal));
    }
    let shared = ideals.iter().all(|(_, _, pts)| {
        pts.iter().all(|&(x, y)| {
            ideals[0]
                .2
                .iter()
                .all(|&(x0, y0)| x0 != x || (y - y0).abs() <= 1e-9 * y0.abs())
        })
    });
    if shared {
        let mut all: Vec<(f64, f64)> = ideals.iter().flat_map(|(_, _, p)| p.clone()).collect();
        all.sort_by(|a, b| a.0.total_cmp(&b.0));
        all.dedup_by(|a, b| a.0 == b.0);
        curves.push(Curve::new("ideal", lines.len(), all).styled(Style::DashedRings));
    } else {
        for (n, name, pts) in ideals {
            curves.push(Curve::new(format!("{name}: ideal"), n, pts).styled(Style::DashedRings));
        }
    }
    curves
}

/// `seeds.svg` over seed factor `fi`: the empirical distribution function of Δv and of the
/// time outside each window over the seeds, one curve per line of `lines`. Returns its file
/// name.
pub(super) fn seeds_figure(
    fig_dir: &Path,
    factors: &[Factor],
    fi: usize,
    lines: &[Line<'_>],
) -> Result<String, ReportError> {
    let file = "seeds.svg";
    let axis = &factors[fi].paths[0];
    let alone = factors.len() == 1;
    let short = short_name(axis, &all_paths(factors));
    let mut panels = Vec::new();
    for (col, name, unit, scale) in [DISTRIBUTED[0], DISTRIBUTED[2], DISTRIBUTED[3]] {
        let mut curves = Vec::new();
        let mut all = Vec::new();
        for (n, line) in lines.iter().enumerate() {
            let mut xs: Vec<f64> = line
                .members
                .iter()
                .filter_map(|r| r.get(col).map(|v| v * scale))
                .filter(|v| v.is_finite())
                .collect();
            xs.sort_by(f64::total_cmp);
            let k = xs.len() as f64;
            let points: Vec<(f64, f64)> = xs
                .iter()
                .enumerate()
                .map(|(i, &x)| (x, 100.0 * (i as f64 + 1.0) / k))
                .collect();
            all.extend(xs);
            let label = if alone { "cells" } else { line.name.as_str() };
            curves.push(Curve::new(label, n, points).styled(Style::LineAndPoints));
        }
        let mut panel = Panel::new(
            &format!("Distribution of the {name} over {short}"),
            &format!("{name} ({unit})"),
            "cells at or below (%)",
            plot::padded_range(all.into_iter()),
        );
        panel.curves = curves;
        panels.push(panel);
    }
    plot::render(
        &fig_dir.join(file),
        &format!("Empirical distribution over {axis}"),
        &panels,
        1,
        300,
    )
    .map_err(ReportError::from)?;
    Ok(file.into())
}

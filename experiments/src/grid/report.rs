//! `DIR/report.md` of a grid, with SVG figures under `DIR/figures/`:
//!
//! - the table of cells (axes, status, Δv, time outside each window on the truth and at the
//!   samples, attitude peak, wheels, fallbacks, warnings, wall time), the cells on the Pareto
//!   front of (Δv, time outside the station window, time outside the attitude window) marked;
//! - `pareto.svg`: Δv against the time outside the station window and against the time
//!   outside the attitude window, every finished cell a point, the non-dominated cells of each
//!   pair joined by the front line and labelled;
//! - with a numeric axis and at least one other, `tradeoff.svg`: Δv against the time outside
//!   the attitude window, one path per combination of the other axes along the first numeric
//!   axis (e.g. a fuel weight), the non-dominated cells joined;
//! - for each numeric axis (numbers, or epochs as years), `axis-<n>.svg`: Δv and both
//!   violations against that axis, one line per combination of the other factors (the other
//!   columns of a `[[zip]]` group move with the axis when its values tell the levels apart);
//! - for each numeric axis whose values are all positive numbers, `cost-<n>.svg`: each cell's
//!   wall time against it on log–log axes with the least-squares power law of every line, its
//!   exponent stated in the report (how the cost grows with, e.g., 1/Δt or the horizon).
//!
//! - with a seed axis (a path ending in `seed`, e.g. `uncertainty.seed`), the distribution
//!   over the seeds of Δv and of the time outside each window, per combination of the other
//!   axes: median, 5 % and 95 % quantiles, worst; and `seeds.svg`, their empirical
//!   distribution functions. A seed axis is a label, not a quantity: it gets no axis figure.
//!
//! Fractions of time are shown in per cent; the figures draw only finished cells.

use super::merge::{GridStatus, Row};
use super::spec::Factor;
use super::GridError;
use crate::plot::{self, Curve, Panel, Style};
use crate::report::tables::{cell, pct, sig};
use crate::report::ReportError;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The three objectives of a finished row: Δv per year, time outside the station window,
/// time outside the attitude window (fractions).
fn objectives(r: &Row) -> Option<[f64; 3]> {
    Some([
        r.get("dv_total_m_s_per_yr")?,
        r.get("station_outside_time_fraction")?,
        r.get("attitude_outside_time_fraction")?,
    ])
}

/// Whether `a` dominates `b` (no worse in every objective, better in one), all minimised.
fn dominates(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
}

/// For each point, whether no other point dominates it (non-finite points are never on it).
pub fn pareto_front(points: &[Vec<f64>]) -> Vec<bool> {
    points
        .iter()
        .map(|p| {
            p.iter().all(|v| v.is_finite())
                && !points
                    .iter()
                    .any(|q| q.iter().all(|v| v.is_finite()) && dominates(q, p))
        })
        .collect()
}

/// Writes `dir/report.md` and its figures; returns the path of `report.md`.
pub fn write_grid_report(
    dir: &Path,
    status: &GridStatus,
    rows: &[Row],
) -> Result<PathBuf, GridError> {
    let m = &status.manifest;
    let factors = m.factors();
    let paths = m.axis_paths();
    let ok: Vec<&Row> = rows.iter().filter(|r| r.measured.is_ok()).collect();
    let failed: Vec<&Row> = rows.iter().filter(|r| r.measured.is_err()).collect();
    let front3 = pareto_front(
        &ok.iter()
            .map(|r| objectives(r).map_or(vec![f64::NAN; 3], |o| o.to_vec()))
            .collect::<Vec<_>>(),
    );
    let on_front = |r: &Row| {
        ok.iter()
            .position(|o| o.index == r.index)
            .is_some_and(|i| front3[i])
    };

    let mut md = format!("# geokeep grid: {}\n\n", m.name);
    let base = match (&m.base, &m.base_config) {
        (_, Some(f)) => format!("the configuration file `{f}`"),
        (Some(b), None) => format!("the built-in scenario `{b}`"),
        (None, None) => "the built-in scenario `paper`".into(),
    };
    let _ = writeln!(
        md,
        "{} cells on {base}; each simulates {} days and scores the last {}: {} finished, {} \
         failed. \
         Window figures are measured on the nonlinear truth at every integration step \
         (\"truth\") and at the control samples (\"samples\"); Δv is per Julian year over the \
         scored window.\n",
        rows.len(),
        crate::report::tables::plain(m.days),
        crate::report::tables::plain(m.scored_days),
        ok.len(),
        failed.len()
    );
    md.push_str("Axes (the last varies fastest):\n\n");
    for f in &factors {
        if f.zipped {
            let _ = writeln!(
                md,
                "- together ([[zip]]): {}",
                f.paths
                    .iter()
                    .enumerate()
                    .map(|(j, p)| format!("`{p}` ∈ {{{}}}", level_list(f, j)))
                    .collect::<Vec<_>>()
                    .join("; ")
            );
        } else {
            let _ = writeln!(md, "- `{}` ∈ {{{}}}", f.paths[0], level_list(f, 0));
        }
    }
    if !status.leftovers.is_empty() {
        let _ = writeln!(
            md,
            "\n{} director{} under `cells/` belong to no cell of this spec (left over from an \
             earlier one) and are not in the table: {}.",
            status.leftovers.len(),
            if status.leftovers.len() == 1 {
                "y"
            } else {
                "ies"
            },
            status
                .leftovers
                .iter()
                .map(|l| format!("`{l}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }

    md.push_str("\n## Cells\n\n");
    md.push_str(
        "★: on the Pareto front of (Δv, time outside the station window, time outside the \
         attitude window), all minimised: no other cell is as good in all three and better in \
         one.\n\n",
    );
    md.push_str(&cells_table(&paths, rows, &on_front));

    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir).map_err(|e| GridError::io(&fig_dir, e))?;
    md.push_str("\n## Figures\n");
    if ok.is_empty() {
        md.push_str("\nNo finished cell to plot.\n");
    } else {
        let pareto = pareto_figure(&fig_dir, &factors, &ok)?;
        let _ = write!(
            md,
            "\n### Δv against the violations\n\n![Pareto](figures/{pareto})\n\nEvery finished \
             cell is a point labelled by its number (#) in the table, coloured by the first \
             axis; the ringed cells joined by the dashed line are the Pareto front of each pair, \
             the cells that no other cell beats in both (listed in the legend).\n"
        );
        if let Some(fi) = seed_factor(&factors) {
            md.push_str(&distribution_section(&fig_dir, &factors, fi, &ok)?);
        }
        let numeric = numeric_axes(&factors);
        if let (Some(&(fi, j)), true) = (numeric.first(), factors.len() > 1) {
            let file = "tradeoff.svg";
            tradeoff_figure(&fig_dir.join(file), &factors, fi, j, &ok)?;
            let _ = write!(
                md,
                "\n### Δv against pointing along `{}`\n\n![Trade-off](figures/{file})\n\nΔv \
                 against the time outside the attitude window on the truth: one path per \
                 combination of the other axes, its points in the order of `{}` and labelled \
                 by their number (#) in the table; the ringed cells joined by the dashed line \
                 are the non-dominated ones of the pair.\n",
                factors[fi].paths[j], factors[fi].paths[j]
            );
        }
        let mut cost_axes = Vec::new();
        for (n, &(fi, j)) in numeric.iter().enumerate() {
            let file = format!("axis-{}.svg", n + 1);
            axis_figure(&fig_dir.join(&file), &factors, fi, j, &ok)?;
            let _ = write!(
                md,
                "\n### Against `{}`\n\n![{}](figures/{file})\n\nOne line per combination of \
                 the other axes{}.\n",
                factors[fi].paths[j],
                factors[fi].paths[j],
                alongside(&factors, fi, j)
                    .map(|a| format!("; {a} move with it ([[zip]])"))
                    .unwrap_or_default()
            );
            if is_quantity(&factors[fi], j) {
                cost_axes.push((fi, j));
            }
        }
        for (n, (fi, j)) in cost_axes.into_iter().enumerate() {
            let file = format!("cost-{}.svg", n + 1);
            let fits = cost_figure(&fig_dir.join(&file), &factors, fi, j, &ok)?;
            let axis = &factors[fi].paths[j];
            let _ = write!(
                md,
                "\n### Wall time against `{axis}`\n\n![wall time against {axis}](figures/{file})\n\n\
                 Each cell's wall time against `{axis}` on log–log axes, one line per combination \
                 of the other axes, with its least-squares power law: {}. Wall times compare \
                 only between cells that ran under the same load (one cell per core, e.g. \
                 `--jobs 1`, on an otherwise idle machine).\n",
                if fits.is_empty() {
                    "no line has two cells".to_string()
                } else {
                    fits.iter()
                        .map(|(name, p)| format!("{name}: wall time ∝ {}^{p:.2}", short(axis)))
                        .collect::<Vec<_>>()
                        .join("; ")
                }
            );
        }
    }

    if !failed.is_empty() {
        md.push_str("\n## Failed cells\n\n");
        for r in &failed {
            let e = r.measured.as_ref().err().map(String::as_str).unwrap_or("");
            let _ = writeln!(md, "- `{}` ({}): {}", r.id, cell(&r.label), cell(e));
        }
    }
    md.push_str("\n## Warnings\n\n");
    let warned: Vec<&&Row> = ok.iter().filter(|r| !r.warnings.is_empty()).collect();
    if warned.is_empty() {
        md.push_str("No finished cell has a health warning.\n");
    } else {
        for r in warned {
            let _ = writeln!(md, "- `{}`:", r.id);
            for w in &r.warnings {
                let _ = writeln!(md, "  - {w}.");
            }
        }
    }
    let path = dir.join("report.md");
    crate::atomic::write_bytes(&path, md.as_bytes())?;
    Ok(path)
}

/// The levels of column `j` of a factor, for the text.
fn level_list(f: &Factor, j: usize) -> String {
    f.levels
        .iter()
        .map(|l| super::cell::display_value(&l[j]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The Markdown table of the cells.
fn cells_table(paths: &[String], rows: &[Row], on_front: &dyn Fn(&Row) -> bool) -> String {
    let mut header: Vec<String> = vec!["#".into(), "Cell".into()];
    header.extend(paths.iter().map(|p| format!("`{p}`")));
    header.extend(
        [
            "Status",
            "Δv/yr (m/s)",
            "Out-of-plane Δv/yr (m/s)",
            "Ideal out-of-plane Δv/yr (m/s)",
            "Out-of-plane / ideal",
            "SK outside, truth / samples (%)",
            "Att. outside, truth / samples (%)",
            "Max att. error (deg)",
            "Max wheel (rad/s)",
            "Fallbacks",
            "Warnings",
            "Wall (s)",
            "Front",
        ]
        .map(String::from),
    );
    let mut md = format!("| {} |\n|", header.join(" | "));
    for i in 0..header.len() {
        md.push_str(if i < 2 + paths.len() { "---|" } else { "---:|" });
    }
    md.push('\n');
    for r in rows {
        let mut fields: Vec<String> = vec![r.index.to_string(), format!("`{}`", r.id)];
        fields.extend(
            r.values
                .iter()
                .map(|v| cell(&super::cell::display_value(v))),
        );
        match &r.measured {
            Ok(_) => {
                let g = |n: &str| r.get(n).unwrap_or(f64::NAN);
                fields.extend([
                    "ok".into(),
                    sig(g("dv_total_m_s_per_yr"), 4),
                    sig(g("dv_out_of_plane_m_s_per_yr"), 4),
                    sig(g("dv_out_of_plane_ideal_m_s_per_yr"), 4),
                    sig(g("out_of_plane_efficiency_ratio"), 4),
                    format!(
                        "{} / {}",
                        pct(g("station_outside_time_fraction")),
                        pct(g("station_outside_samples_fraction"))
                    ),
                    format!(
                        "{} / {}",
                        pct(g("attitude_outside_time_fraction")),
                        pct(g("attitude_outside_samples_fraction"))
                    ),
                    sig(g("max_abs_att_err_deg"), 3),
                    sig(g("wheel_max_rad_s"), 3),
                    format!("{}", g("fallbacks")),
                    format!("{}", g("warnings")),
                    format!("{:.1}", g("wall_time_s")),
                    if on_front(r) { "★" } else { "" }.into(),
                ]);
            }
            Err(_) => {
                fields.push("**failed**".into());
                fields.extend((0..12).map(|_| "—".to_string()));
            }
        }
        let _ = writeln!(md, "| {} |", fields.join(" | "));
    }
    md
}

/// The axes that get a figure of their own: `(factor, column)` whose values are all numbers,
/// or all epochs, with at least two distinct values.
fn numeric_axes(factors: &[Factor]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for (fi, f) in factors.iter().enumerate() {
        for j in 0..f.paths.len() {
            if is_seed(&f.paths[j]) {
                continue;
            }
            let xs: Option<Vec<f64>> = f.levels.iter().map(|l| axis_x(&l[j])).collect();
            if let Some(mut xs) = xs {
                xs.sort_by(f64::total_cmp);
                xs.dedup();
                if xs.len() >= 2 {
                    out.push((fi, j));
                }
            }
        }
    }
    out
}

/// A value's position on a numeric axis: the number, or an epoch in Julian years (TT).
fn axis_x(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) if f.is_finite() => Some(*f),
        toml::Value::String(s) => geokeep_model::time::parse_utc(s)
            .ok()
            .map(|e| 2000.0 + 100.0 * geokeep_model::time::tt_centuries_j2000(&e)),
        _ => None,
    }
}

/// The level of factor `fi` of a row (its values at the factor's columns).
fn level_of(row: &Row, factors: &[Factor], fi: usize) -> Vec<toml::Value> {
    let start: usize = factors[..fi].iter().map(|f| f.paths.len()).sum();
    row.values[start..start + factors[fi].paths.len()].to_vec()
}

/// A short name for an axis path: its last segment.
fn short(path: &str) -> &str {
    path.rsplit('.').next().unwrap_or(path)
}

/// `pareto.svg`; returns its file name.
fn pareto_figure(fig_dir: &Path, factors: &[Factor], ok: &[&Row]) -> Result<String, GridError> {
    let file = "pareto.svg";
    let objs: Vec<[f64; 3]> = ok
        .iter()
        .map(|r| objectives(r).unwrap_or([f64::NAN; 3]))
        .collect();
    // Colour by the level of the first factor that is not a seed (its first column names it).
    let colour_by = factors
        .iter()
        .position(|f| !f.paths.iter().all(|p| is_seed(p)));
    let groups: Vec<(String, Vec<usize>)> = match colour_by.map(|fi| (fi, &factors[fi])) {
        Some((fi, f)) => f
            .levels
            .iter()
            .enumerate()
            .map(|(l, level)| {
                let name = f
                    .paths
                    .iter()
                    .zip(level)
                    .map(|(p, v)| format!("{} = {}", short(p), super::cell::display_value(v)))
                    .collect::<Vec<_>>()
                    .join(", ");
                let members = ok
                    .iter()
                    .enumerate()
                    .filter(|(_, r)| level_of(r, factors, fi) == f.levels[l])
                    .map(|(i, _)| i)
                    .collect();
                (name, members)
            })
            .collect(),
        None => vec![("cells".into(), (0..ok.len()).collect())],
    };
    let mut panels = Vec::new();
    for (k, what) in [(1, "station"), (2, "attitude")] {
        let pts: Vec<(f64, f64)> = objs.iter().map(|o| (100.0 * o[k], o[0])).collect();
        let front = pareto_front(&pts.iter().map(|p| vec![p.0, p.1]).collect::<Vec<_>>());
        // At least 0–0.1 %, so that a panel of windows kept all the time is not a sliver.
        let x_range = plot::padded_range(pts.iter().map(|p| p.0).chain([0.0, 0.1]));
        let mut panel = Panel::new(
            &format!("Δv against the time outside the {what} window"),
            &format!("time outside the {what} window, on the truth (% of the scored time)"),
            "Δv (m/s per year)",
            x_range,
        );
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
        let mut on: Vec<usize> = (0..pts.len()).filter(|&i| front[i]).collect();
        on.sort_by(|&a, &b| {
            pts[a]
                .0
                .total_cmp(&pts[b].0)
                .then(pts[b].1.total_cmp(&pts[a].1))
        });
        let names: Vec<String> = on.iter().map(|&i| ok[i].index.to_string()).collect();
        panel.curves.push(
            Curve::new(
                format!("Pareto front: {}", names.join(", ")),
                groups.len(),
                on.iter().map(|&i| pts[i]).collect(),
            )
            .styled(Style::DashedRings),
        );
        panels.push(panel);
    }
    plot::render(
        &fig_dir.join(file),
        "Δv against the violations: every finished cell, the non-dominated ones joined",
        &panels,
        1,
        420,
    )
    .map_err(ReportError::from)?;
    Ok(file.into())
}

/// The key of a figure's line: `(path, value)` of every axis column but the plotted one.
type LineKey = Vec<(String, toml::Value)>;

/// Whether column `j` of factor `fi` tells its levels apart (every level has its own value), so
/// that in a `[[zip]]` group the other columns move with it along its axis.
fn leads_its_group(factors: &[Factor], fi: usize, j: usize) -> bool {
    let f = &factors[fi];
    f.levels
        .iter()
        .enumerate()
        .all(|(a, la)| f.levels[..a].iter().all(|lb| lb[j] != la[j]))
}

/// The rows grouped by their values of every axis column but column `j` of factor `fi`, in
/// first-seen order. In a `[[zip]]` group whose levels column `j` tells apart, the group's
/// other columns move with it and are left out of the key too (a line along `controller.dt_s`
/// zipped with the horizon runs through all its levels); otherwise they are part of the key,
/// so that a line never joins levels which differ in another column of the group.
fn lines_without<'a>(
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&'a Row],
) -> Vec<(LineKey, Vec<&'a Row>)> {
    let paths: Vec<&String> = factors.iter().flat_map(|f| &f.paths).collect();
    let start: usize = factors[..fi].iter().map(|f| f.paths.len()).sum();
    let skipped = if leads_its_group(factors, fi, j) {
        start..start + factors[fi].paths.len()
    } else {
        start + j..start + j + 1
    };
    // A column with one value in every level tells the lines nothing: left out of the names.
    let constant: Vec<bool> = factors
        .iter()
        .flat_map(|f| {
            (0..f.paths.len()).map(move |c| f.levels.iter().all(|l| l[c] == f.levels[0][c]))
        })
        .collect();
    let mut lines: Vec<(LineKey, Vec<&Row>)> = Vec::new();
    for r in ok {
        let key: LineKey = paths
            .iter()
            .zip(&r.values)
            .enumerate()
            .filter(|&(c, _)| !skipped.contains(&c) && !constant[c])
            .map(|(_, (p, v))| ((*p).clone(), v.clone()))
            .collect();
        match lines.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(r),
            None => lines.push((key, vec![r])),
        }
    }
    lines
}

/// The trade-off figure along numeric axis `(fi, j)`: Δv against the time outside the
/// attitude window (truth), one path per combination of the other factors through its cells
/// in the order of the axis, and the front of the pair.
fn tradeoff_figure(
    path: &Path,
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&Row],
) -> Result<(), GridError> {
    let start: usize = factors[..fi].iter().map(|f| f.paths.len()).sum();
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
            short(axis)
        ),
        "time outside the attitude window, on the truth (% of the scored time)",
        "Δv (m/s per year)",
        x_range,
    );
    let lines = lines_without(factors, fi, j, ok);
    for (n, (key, members)) in lines.iter().enumerate() {
        let mut along: Vec<(f64, (f64, f64), String)> = members
            .iter()
            .filter_map(|r| {
                let p = point(r)?;
                let x = axis_x(&r.values[start + j])?;
                let label = format!(
                    "{} ({})",
                    r.index,
                    super::cell::display_value(&r.values[start + j])
                );
                Some((x, p, label))
            })
            .collect();
        along.sort_by(|a, b| a.0.total_cmp(&b.0));
        let name = line_name(key);
        let labels = along.iter().map(|a| a.2.clone()).collect();
        panel.curves.push(
            Curve::new(name, n, along.iter().map(|a| a.1).collect())
                .styled(Style::LineAndPoints)
                .labelled(labels),
        );
    }
    let front = pareto_front(&pts.iter().map(|p| vec![p.0, p.1]).collect::<Vec<_>>());
    let mut on: Vec<usize> = (0..pts.len()).filter(|&i| front[i]).collect();
    on.sort_by(|&a, &b| pts[a].0.total_cmp(&pts[b].0));
    let names: Vec<String> = on.iter().map(|&i| ok[i].index.to_string()).collect();
    panel.curves.push(
        Curve::new(
            format!("Pareto front: {}", names.join(", ")),
            lines.len(),
            on.iter().map(|&i| pts[i]).collect(),
        )
        .styled(Style::DashedRings),
    );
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

/// The legend name of one line of a figure: the values of the axis columns it holds fixed,
/// or "all cells" when there are none.
fn line_name(key: &LineKey) -> String {
    if key.is_empty() {
        return "all cells".into();
    }
    key.iter()
        .map(|(p, v)| format!("{}={}", short(p), super::cell::display_value(v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The other columns of a `[[zip]]` group that move with column `j` along its axis (see
/// [`lines_without`]), as text; `None` when there are none.
fn alongside(factors: &[Factor], fi: usize, j: usize) -> Option<String> {
    let f = &factors[fi];
    let others: Vec<String> = (0..f.paths.len())
        .filter(|&c| c != j && f.levels.iter().any(|l| l[c] != f.levels[0][c]))
        .map(|c| format!("`{}`", f.paths[c]))
        .collect();
    (f.zipped && !others.is_empty() && leads_its_group(factors, fi, j)).then(|| others.join(", "))
}

/// Whether column `j` of a factor is a positive quantity (numbers, all > 0; not epochs), so
/// that a power law in it means something.
fn is_quantity(f: &Factor, j: usize) -> bool {
    f.levels.iter().all(|l| match &l[j] {
        toml::Value::Integer(i) => *i > 0,
        toml::Value::Float(x) => x.is_finite() && *x > 0.0,
        _ => false,
    })
}

/// `cost-<n>.svg` of positive numeric axis `(fi, j)`: log10 of each cell's wall time against
/// log10 of the axis, one line per combination of the other factors with its least-squares
/// power law drawn dashed. Returns the fitted exponent of every line with two cells or more.
fn cost_figure(
    path: &Path,
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&Row],
) -> Result<Vec<(String, f64)>, GridError> {
    let axis = &factors[fi].paths[j];
    let start: usize = factors[..fi].iter().map(|f| f.paths.len()).sum();
    let x_of = |r: &Row| axis_x(&r.values[start + j]);
    let lines = lines_without(factors, fi, j, ok);
    let xs: Vec<f64> = ok.iter().filter_map(|r| x_of(r)).map(f64::log10).collect();
    let mut panel = Panel::new(
        "Wall time of a cell",
        &format!("log10 {axis}"),
        "log10 wall time (s)",
        plot::padded_range(xs.into_iter()),
    );
    let mut fits = Vec::new();
    for (n, (key, members)) in lines.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = members
            .iter()
            .filter_map(|r| Some((x_of(r)?, r.get("wall_time_s")?)))
            .filter(|&(x, w)| x > 0.0 && w > 0.0)
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let logs: Vec<(f64, f64)> = pts.iter().map(|&(x, w)| (x.log10(), w.log10())).collect();
        let name = line_name(key);
        panel
            .curves
            .push(Curve::new(name.clone(), n, logs.clone()).styled(Style::LineAndPoints));
        if let Some(p) = plot::power_law_exponent(&pts) {
            // The fitted line through the mean of the logs.
            let k = logs.len() as f64;
            let mx = logs.iter().map(|q| q.0).sum::<f64>() / k;
            let my = logs.iter().map(|q| q.1).sum::<f64>() / k;
            let fit = logs.iter().map(|&(x, _)| (x, my + p * (x - mx))).collect();
            panel.curves.push(
                Curve::new(format!("{name}: ∝ {}^{p:.2}", short(axis)), n, fit)
                    .styled(Style::Dashed),
            );
            fits.push((name, p));
        }
    }
    plot::render(path, &format!("Wall time against {axis}"), &[panel], 1, 420)
        .map_err(ReportError::from)?;
    Ok(fits)
}

/// The figure of numeric axis `(fi, j)`: Δv and both violations against it, one line per
/// combination of the other factors.
fn axis_figure(
    path: &Path,
    factors: &[Factor],
    fi: usize,
    j: usize,
    ok: &[&Row],
) -> Result<(), GridError> {
    let axis = &factors[fi].paths[j];
    let start: usize = factors[..fi].iter().map(|f| f.paths.len()).sum();
    let x_of = |r: &Row| axis_x(&r.values[start + j]);
    // Lines: the rows grouped by their values of every other factor, in first-seen order.
    let lines = lines_without(factors, fi, j, ok);
    let name_of = line_name;
    let is_epoch = factors[fi]
        .levels
        .iter()
        .all(|l| matches!(l[j], toml::Value::String(_)));
    let x_label = match (is_epoch, alongside(factors, fi, j)) {
        (true, _) => format!("{axis} (year)"),
        (false, Some(a)) => format!("{axis} (with {} alongside)", a.replace('`', "")),
        (false, None) => axis.clone(),
    };
    let xs: Vec<f64> = ok.iter().filter_map(|r| x_of(r)).collect();
    let x_range = plot::padded_range(xs.into_iter());
    let specs: [(&str, &str, &str, f64); 3] = [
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
    let mut panels = Vec::new();
    for (column, title, y_label, scale) in specs {
        let mut panel = Panel::new(title, &x_label, y_label, x_range);
        for (n, (key, members)) in lines.iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = members
                .iter()
                .filter_map(|r| Some((x_of(r)?, scale * r.get(column)?)))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            panel
                .curves
                .push(Curve::new(name_of(key), n, pts).styled(Style::LineAndPoints));
        }
        panels.push(panel);
    }
    // The out-of-plane Δv beside its physical minimum, the free inclination drift × the
    // orbital speed (DESIGN §7): one dashed curve when every line has the same ideal at each
    // value of the axis (the ideal depends on the epoch and the span, not on the controller),
    // one per line otherwise.
    let mut panel = Panel::new(
        "Out-of-plane Δv and the ideal (free inclination drift × orbital speed)",
        &x_label,
        "Δv (m/s per year)",
        x_range,
    );
    let series = |members: &[&Row], column: &str| {
        let mut pts: Vec<(f64, f64)> = members
            .iter()
            .filter_map(|r| Some((x_of(r)?, r.get(column)?)))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        pts
    };
    let mut ideals = Vec::new();
    for (n, (key, members)) in lines.iter().enumerate() {
        panel.curves.push(
            Curve::new(
                name_of(key),
                n,
                series(members, "dv_out_of_plane_m_s_per_yr"),
            )
            .styled(Style::LineAndPoints),
        );
        ideals.push((
            n,
            name_of(key),
            series(members, "dv_out_of_plane_ideal_m_s_per_yr"),
        ));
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
        panel
            .curves
            .push(Curve::new("ideal", lines.len(), all).styled(Style::DashedRings));
    } else {
        for (n, name, pts) in ideals {
            panel
                .curves
                .push(Curve::new(format!("{name}: ideal"), n, pts).styled(Style::DashedRings));
        }
    }
    panels.push(panel);
    plot::render(path, &format!("Against {axis}"), &panels, 1, 320).map_err(ReportError::from)?;
    Ok(())
}

/// Whether an axis path is a seed (its last segment is `seed`).
fn is_seed(path: &str) -> bool {
    short(path) == "seed"
}

/// The first factor that is a seed axis alone (one path, ending in `seed`, two values or
/// more).
fn seed_factor(factors: &[Factor]) -> Option<usize> {
    factors
        .iter()
        .position(|f| f.paths.len() == 1 && is_seed(&f.paths[0]) && f.levels.len() >= 2)
}

/// Order statistics of a sample: what the distribution section reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Distribution {
    /// Sample size (finite values).
    pub n: usize,
    /// Median.
    pub median: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// 95 % quantile.
    pub p95: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value (the worst, for quantities that are minimised).
    pub max: f64,
}

/// The quantile `p` ∈ [0, 1] of the sorted sample `xs`, linear between order statistics
/// (Hyndman & Fan's type 7, the default of NumPy and pandas, so that `grid.csv` read there
/// gives the same figures).
pub fn quantile(xs: &[f64], p: f64) -> f64 {
    let h = p * (xs.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    xs[lo] + (h - lo as f64) * (xs[hi] - xs[lo])
}

impl Distribution {
    /// The distribution of the finite values of `values` (none: `None`).
    pub fn of(values: &[f64]) -> Option<Self> {
        let mut xs: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if xs.is_empty() {
            return None;
        }
        xs.sort_by(f64::total_cmp);
        Some(Self {
            n: xs.len(),
            median: quantile(&xs, 0.5),
            p5: quantile(&xs, 0.05),
            p95: quantile(&xs, 0.95),
            min: xs[0],
            max: xs[xs.len() - 1],
        })
    }
}

/// The quantities of the distribution section: column, name, unit, scale to display.
const DISTRIBUTED: [(&str, &str, &str, f64); 5] = [
    ("dv_total_m_s_per_yr", "Δv", "m/s per year", 1.0),
    (
        "out_of_plane_efficiency_ratio",
        "out-of-plane Δv / ideal",
        "",
        1.0,
    ),
    (
        "station_outside_time_fraction",
        "time outside the station window (truth)",
        "%",
        100.0,
    ),
    (
        "attitude_outside_time_fraction",
        "time outside the attitude window (truth)",
        "%",
        100.0,
    ),
    ("max_abs_att_err_deg", "largest attitude error", "deg", 1.0),
];

/// The distribution section over seed factor `fi` and its figure `seeds.svg`.
fn distribution_section(
    fig_dir: &Path,
    factors: &[Factor],
    fi: usize,
    ok: &[&Row],
) -> Result<String, GridError> {
    let axis = &factors[fi].paths[0];
    let others: Vec<usize> = (0..factors.len()).filter(|&k| k != fi).collect();
    let lines = lines_without(factors, fi, 0, ok);
    let mut md = format!(
        "\n### Distribution over `{axis}`\n\nOver the {} values of `{axis}`{}: the median, \
         the 5 % and 95 % quantiles (linear between order statistics, as NumPy and pandas \
         compute them) and the worst (largest) value of each figure among the finished cells.\n",
        factors[fi].levels.len(),
        if others.is_empty() {
            String::new()
        } else {
            ", for each combination of the other axes".into()
        }
    );
    for (key, members) in &lines {
        if !others.is_empty() {
            let _ = write!(md, "\n{}:\n", line_name(key));
        }
        md.push_str(
            "\n| figure | seeds | median | 5 % | 95 % | worst |\n|---|---:|---:|---:|---:|---:|\n",
        );
        for (col, name, unit, scale) in DISTRIBUTED {
            let values: Vec<f64> = members
                .iter()
                .map(|r| r.get(col).map_or(f64::NAN, |v| v * scale))
                .collect();
            let Some(d) = Distribution::of(&values) else {
                continue;
            };
            let label = if unit.is_empty() {
                name.to_string()
            } else {
                format!("{name} ({unit})")
            };
            let _ = writeln!(
                md,
                "| {label} | {} | {} | {} | {} | {} |",
                d.n,
                sig(d.median, 4),
                sig(d.p5, 4),
                sig(d.p95, 4),
                sig(d.max, 4)
            );
        }
    }
    let file = "seeds.svg";
    let mut panels = Vec::new();
    for (col, name, unit, scale) in [DISTRIBUTED[0], DISTRIBUTED[2], DISTRIBUTED[3]] {
        let mut curves = Vec::new();
        let mut all = Vec::new();
        for (n, (key, members)) in lines.iter().enumerate() {
            let mut xs: Vec<f64> = members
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
            let label = if others.is_empty() {
                "cells".to_string()
            } else {
                line_name(key)
            };
            curves.push(Curve::new(label, n, points).styled(Style::LineAndPoints));
        }
        let mut panel = Panel::new(
            &format!("Distribution of the {name} over {}", short(axis)),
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
    let _ = write!(
        md,
        "\n![Distribution over {axis}](figures/{file})\n\nThe empirical distribution \
         function of Δv and of the time outside each window over the seeds: each point a cell, \
         at the fraction of cells with that value or less.\n"
    );
    Ok(md)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_the_non_dominated_points() {
        let p = |a: f64, b: f64| vec![a, b];
        let pts = vec![
            p(1.0, 5.0),
            p(2.0, 2.0),
            p(3.0, 2.0), // dominated by (2, 2)
            p(5.0, 1.0),
            p(2.0, 2.0), // equal to a front point: both stay
            p(f64::NAN, 0.0),
            p(6.0, 6.0),
        ];
        assert_eq!(
            pareto_front(&pts),
            [true, true, false, true, true, false, false]
        );
    }

    #[test]
    fn quantiles_are_linear_between_order_statistics() {
        // 1, 2, …, 21 shuffled, one NaN: the NaN is ignored; positions 0.05·20 = 1 and
        // 0.95·20 = 19.
        let mut xs: Vec<f64> = (1..=21).map(f64::from).rev().collect();
        xs.swap(3, 17);
        xs.push(f64::NAN);
        let d = Distribution::of(&xs).unwrap();
        assert_eq!(
            (d.n, d.median, d.p5, d.p95, d.min, d.max),
            (21, 11.0, 2.0, 20.0, 1.0, 21.0)
        );
        // Between order statistics: [0, 10] at 0.25 is 2.5, as numpy.quantile gives.
        assert_eq!(quantile(&[0.0, 10.0], 0.25), 2.5);
        assert_eq!(Distribution::of(&[f64::NAN]), None);
        assert!(is_seed("uncertainty.seed") && !is_seed("quantizer.kind"));
    }

    /// A finished row with every measured column 1 except the wall time.
    fn row(index: usize, values: Vec<toml::Value>, wall_s: f64) -> Row {
        use super::super::merge::{Measure, MEASURED};
        let measured = MEASURED
            .iter()
            .map(|(n, _)| Measure::Real(if *n == "wall_time_s" { wall_s } else { 1.0 }))
            .collect();
        Row {
            index,
            id: format!("{index:03}"),
            values,
            label: String::new(),
            measured: Ok(measured),
            warnings: Vec::new(),
        }
    }

    fn zip(levels: &[(f64, i64)]) -> Factor {
        Factor {
            paths: vec!["controller.dt_s".into(), "controller.qp_mpc.horizon".into()],
            levels: levels
                .iter()
                .map(|&(d, n)| vec![toml::Value::Float(d), toml::Value::Integer(n)])
                .collect(),
            zipped: true,
        }
    }

    /// The cells of `kind` × `periods`, the wall time `w0 (3600 / Δt)^p` for kind `a` and
    /// twice that for `b`.
    fn cells(periods: &Factor, p: f64) -> (Vec<Factor>, Vec<Row>) {
        let kind = Factor {
            paths: vec!["quantizer.kind".into()],
            levels: vec![vec!["a".into()], vec!["b".into()]],
            zipped: false,
        };
        let mut rows = Vec::new();
        for (k, kl) in kind.levels.iter().enumerate() {
            for pl in &periods.levels {
                let dt = pl[0].as_float().unwrap();
                let wall = (1.0 + k as f64) * 20.0 * (3600.0 / dt).powf(p);
                let values = kl.iter().chain(pl).cloned().collect();
                rows.push(row(rows.len(), values, wall));
            }
        }
        (vec![kind, periods.clone()], rows)
    }

    #[test]
    fn a_zipped_axis_carries_its_partners_along_its_lines() {
        let (factors, rows) = cells(&zip(&[(3600.0, 15), (1800.0, 30), (900.0, 60)]), 1.4);
        let ok: Vec<&Row> = rows.iter().collect();
        // Along Δt: one line per kind through all three periods (the horizon moves with it).
        let lines = lines_without(&factors, 1, 0, &ok);
        assert_eq!(lines.len(), 2);
        assert!(lines.iter().all(|(_, m)| m.len() == 3));
        assert_eq!(line_name(&lines[0].0), "kind=a");
        assert_eq!(
            alongside(&factors, 1, 0).as_deref(),
            Some("`controller.qp_mpc.horizon`")
        );
        // A zip whose Δt repeats cannot be followed along Δt: the horizon stays in the key.
        let (factors, rows) = cells(&zip(&[(3600.0, 15), (3600.0, 20), (1800.0, 30)]), 1.0);
        let ok: Vec<&Row> = rows.iter().collect();
        assert_eq!(lines_without(&factors, 1, 0, &ok).len(), 6);
        assert_eq!(alongside(&factors, 1, 0), None);
    }

    #[test]
    fn the_cost_figure_states_the_power_law_of_each_line() {
        let (factors, rows) = cells(&zip(&[(3600.0, 15), (1800.0, 30), (900.0, 60)]), 1.4);
        let ok: Vec<&Row> = rows.iter().collect();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cost.svg");
        let fits = cost_figure(&path, &factors, 1, 0, &ok).unwrap();
        assert_eq!(fits.len(), 2);
        for (name, p) in &fits {
            // Wall time ∝ (1/Δt)^1.4 is Δt^-1.4 for either kind.
            assert!((p + 1.4).abs() < 1e-9, "{name}: {p}");
        }
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("dt_s^-1.40"), "the legend states the exponent");
        assert!(is_quantity(&factors[1], 0) && !is_quantity(&factors[0], 0));
    }

    #[test]
    fn epochs_and_numbers_are_numeric_axes() {
        assert_eq!(axis_x(&toml::Value::Float(2.5)), Some(2.5));
        assert_eq!(axis_x(&toml::Value::Integer(3)), Some(3.0));
        let y = axis_x(&toml::Value::String("2017-01-01T00:00:00Z".into())).unwrap();
        assert!((y - 2017.0).abs() < 0.01, "{y}");
        assert_eq!(axis_x(&toml::Value::String("pwm".into())), None);
    }
}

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
//! - a line of a figure is named by the values it holds fixed, each axis by the shortest
//!   suffix of its dotted path that no other axis shares (`controller.kind=qp-mpc,
//!   quantizer.kind=pwm`, `horizon=15`).
//!
//! Fractions of time are shown in per cent; the figures draw only finished cells.
//!
//! - [`axes`]: which axes are numeric or seeds, the lines of a figure and their names;
//! - [`pareto`]: the Pareto front and the order statistics over the seeds;
//! - [`tables`]: the Markdown;
//! - [`figures`]: the figures;
//! - this module: assembling and writing the report ([`write_grid_report`]).

mod axes;
mod figures;
mod pareto;
mod tables;

pub use pareto::{pareto_front, quantile, Distribution};

use crate::ReportError;
use geokeep_experiments::grid::merge::{GridStatus, Row};
use geokeep_experiments::grid::spec::Factor;
use geokeep_model::error::FileError;
use std::path::{Path, PathBuf};

/// Writes `dir/report.md` and its figures; returns the path of `report.md`.
pub fn write_grid_report(
    dir: &Path,
    status: &GridStatus,
    rows: &[Row],
) -> Result<PathBuf, ReportError> {
    let factors = status.manifest.factors();
    let ok: Vec<&Row> = rows.iter().filter(|r| r.measured.is_ok()).collect();
    let failed: Vec<&Row> = rows.iter().filter(|r| r.measured.is_err()).collect();
    let front = pareto_front(
        &ok.iter()
            .map(|r| pareto::objectives(r).map_or(vec![f64::NAN; 3], |o| o.to_vec()))
            .collect::<Vec<_>>(),
    );
    let on_front = |r: &Row| {
        ok.iter()
            .position(|o| o.index == r.index)
            .is_some_and(|i| front[i])
    };
    let mut md = tables::opening(status, &factors, rows.len(), ok.len());
    md.push_str(&tables::cells_section(
        &status.manifest.axis_paths(),
        rows,
        &on_front,
    ));
    if tables::has_fleets(&ok) {
        md.push_str(&tables::fleets_section(&status.manifest.axis_paths(), &ok));
    }
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir)
        .map_err(|e| ReportError::File(FileError::new(fig_dir.clone(), e)))?;
    md.push_str("\n## Figures\n");
    if ok.is_empty() {
        md.push_str("\nNo finished cell to plot.\n");
    } else {
        md.push_str(&figures_section(&fig_dir, &factors, &ok)?);
    }
    md.push_str(&tables::failed_section(&failed));
    md.push_str(&tables::warnings_section(&ok));
    let path = dir.join("report.md");
    geokeep_experiments::atomic::write_bytes(&path, md.as_bytes())?;
    Ok(path)
}

/// Draws every figure of the finished rows `ok` into `fig_dir`; returns their sections.
fn figures_section(fig_dir: &Path, factors: &[Factor], ok: &[&Row]) -> Result<String, ReportError> {
    let pareto = figures::pareto_figure(fig_dir, factors, ok)?;
    let mut md = tables::pareto_text(&pareto);
    if let Some(fi) = axes::seed_factor(factors) {
        let lines = axes::lines_without(factors, fi, 0, ok);
        let file = figures::seeds_figure(fig_dir, factors, fi, &lines)?;
        md.push_str(&tables::distribution_text(
            &factors[fi].paths[0],
            factors[fi].levels.len(),
            &lines,
            factors.len() > 1,
            &file,
        ));
    }
    let numeric = axes::numeric_axes(factors);
    if let (Some(&(fi, j)), true) = (numeric.first(), factors.len() > 1) {
        let file = "tradeoff.svg";
        figures::tradeoff_figure(&fig_dir.join(file), factors, fi, j, ok)?;
        md.push_str(&tables::tradeoff_text(&factors[fi].paths[j], file));
    }
    for (n, &(fi, j)) in numeric.iter().enumerate() {
        let file = format!("axis-{}.svg", n + 1);
        figures::axis_figure(&fig_dir.join(&file), factors, fi, j, ok)?;
        let alongside = axes::alongside(factors, fi, j);
        md.push_str(&tables::axis_text(&factors[fi].paths[j], &file, alongside));
    }
    let positive = numeric
        .iter()
        .filter(|&&(fi, j)| axes::is_quantity(&factors[fi], j));
    for (n, &(fi, j)) in positive.enumerate() {
        let file = format!("cost-{}.svg", n + 1);
        let fits = figures::cost_figure(&fig_dir.join(&file), factors, fi, j, ok)?;
        let axis = &factors[fi].paths[j];
        let short = axes::short_name(axis, &axes::all_paths(factors));
        md.push_str(&tables::cost_text(axis, short, &file, &fits));
    }
    Ok(md)
}

#[cfg(test)]
mod tests;

//! The Markdown of a grid's report: its opening (the base, the protocol, the axes), the table
//! of cells, the text under each figure, the distribution over the seeds, the failed cells and
//! the warnings. Axes are named by their full dotted path here.

use super::axes::Line;
use super::pareto::{Distribution, DISTRIBUTED};
use crate::run::tables::{cell, pct, plain, sig};
use geokeep_experiments::grid::cell::display_value;
use geokeep_experiments::grid::merge::{GridStatus, Row};
use geokeep_experiments::grid::spec::Factor;
use std::fmt::Write as _;

/// The title, what the cells are, the axes and the directories left over from another spec.
pub(super) fn opening(status: &GridStatus, factors: &[Factor], rows: usize, ok: usize) -> String {
    let m = &status.manifest;
    let mut md = format!("# geokeep grid: {}\n\n", m.name);
    let base = match (&m.base, &m.base_config) {
        (_, Some(f)) => format!("the configuration file `{f}`"),
        (Some(b), None) => format!("the built-in scenario `{b}`"),
        (None, None) => "the built-in scenario `paper`".into(),
    };
    let _ = writeln!(
        md,
        "{rows} cells on {base}; each simulates {} days and scores the last {}: {ok} finished, \
         {} failed. \
         Window figures are measured on the nonlinear truth at every integration step \
         (\"truth\") and at the control samples (\"samples\"); Δv is per Julian year over the \
         scored window.\n",
        plain(m.days),
        plain(m.scored_days),
        rows - ok
    );
    md.push_str("Axes (the last varies fastest):\n\n");
    for f in factors {
        if f.zipped {
            let columns: Vec<String> = f
                .paths
                .iter()
                .enumerate()
                .map(|(j, p)| format!("`{p}` ∈ {{{}}}", level_list(f, j)))
                .collect();
            let _ = writeln!(md, "- together ([[zip]]): {}", columns.join("; "));
        } else {
            let _ = writeln!(md, "- `{}` ∈ {{{}}}", f.paths[0], level_list(f, 0));
        }
    }
    if !status.leftovers.is_empty() {
        let n = status.leftovers.len();
        let list: Vec<String> = status.leftovers.iter().map(|l| format!("`{l}`")).collect();
        let _ = writeln!(
            md,
            "\n{n} director{} under `cells/` belong to no cell of this spec (left over from an \
             earlier one) and are not in the table: {}.",
            if n == 1 { "y" } else { "ies" },
            list.join(", ")
        );
    }
    md
}

/// The levels of column `j` of a factor, for the text.
fn level_list(f: &Factor, j: usize) -> String {
    f.levels
        .iter()
        .map(|l| display_value(&l[j]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The section of the table of cells, the Pareto front marked.
pub(super) fn cells_section(
    paths: &[String],
    rows: &[Row],
    on_front: &dyn Fn(&Row) -> bool,
) -> String {
    let mut md = String::from("\n## Cells\n\n");
    md.push_str(
        "★: on the Pareto front of (Δv, time outside the station window, time outside the \
         attitude window), all minimised: no other cell is as good in all three and better in \
         one.\n\n",
    );
    md.push_str(&cells_table(paths, rows, on_front));
    md
}

/// The headers of the measured columns of the table of cells.
const MEASURED_HEADERS: [&str; 16] = [
    "Status",
    "Δv/yr (m/s)",
    "Out-of-plane Δv/yr (m/s)",
    "Ideal out-of-plane Δv/yr (m/s)",
    "Out-of-plane / ideal",
    "SK outside, truth / samples (%)",
    "Att. outside, truth / samples (%)",
    "Max att. error (deg)",
    "Max wheel (rad/s)",
    "Ignitions/day (busiest)",
    "Shadow on-time (s)",
    "Life use/yr (busiest)",
    "Fallbacks",
    "Warnings",
    "Wall (s)",
    "Front",
];

/// The Markdown table of the cells.
fn cells_table(paths: &[String], rows: &[Row], on_front: &dyn Fn(&Row) -> bool) -> String {
    let mut header: Vec<String> = vec!["#".into(), "Cell".into()];
    header.extend(paths.iter().map(|p| format!("`{p}`")));
    header.extend(MEASURED_HEADERS.map(String::from));
    let mut md = format!("| {} |\n|", header.join(" | "));
    for i in 0..header.len() {
        md.push_str(if i < 2 + paths.len() { "---|" } else { "---:|" });
    }
    md.push('\n');
    for r in rows {
        let mut fields: Vec<String> = vec![r.index.to_string(), format!("`{}`", r.id)];
        fields.extend(r.values.iter().map(|v| cell(&display_value(v))));
        match &r.measured {
            Ok(_) => fields.extend(measured_fields(r, on_front(r))),
            Err(_) => {
                fields.push("**failed**".into());
                fields.extend((1..MEASURED_HEADERS.len()).map(|_| "—".to_string()));
            }
        }
        let _ = writeln!(md, "| {} |", fields.join(" | "));
    }
    md
}

/// The measured fields of a finished row, in the order of [`MEASURED_HEADERS`].
fn measured_fields(r: &Row, on_front: bool) -> [String; 16] {
    let g = |n: &str| r.get(n).unwrap_or(f64::NAN);
    let pair = |truth: &str, samples: &str| format!("{} / {}", pct(g(truth)), pct(g(samples)));
    [
        "ok".into(),
        sig(g("dv_total_m_s_per_yr"), 4),
        sig(g("dv_out_of_plane_m_s_per_yr"), 4),
        sig(g("dv_out_of_plane_ideal_m_s_per_yr"), 4),
        sig(g("out_of_plane_efficiency_ratio"), 4),
        pair(
            "station_outside_time_fraction",
            "station_outside_samples_fraction",
        ),
        pair(
            "attitude_outside_time_fraction",
            "attitude_outside_samples_fraction",
        ),
        sig(g("max_abs_att_err_deg"), 3),
        sig(g("wheel_max_rad_s"), 3),
        sig(
            (1..=4)
                .map(|i| g(&format!("ignitions_per_day_mean_{i}")))
                .fold(f64::NAN, f64::max),
            3,
        ),
        format!("{:.0}", g("shadow_on_time_s")),
        match g("life_use_per_year_max") {
            l if l.is_finite() => sig(l, 3),
            _ => "—".into(),
        },
        format!("{}", g("fallbacks")),
        format!("{}", g("warnings")),
        format!("{:.1}", g("wall_time_s")),
        if on_front { "★" } else { "" }.into(),
    ]
}

/// Whether any finished row is a fleet of two or more satellites (its fleet columns filled).
pub(super) fn has_fleets(ok: &[&Row]) -> bool {
    ok.iter().any(|r| {
        r.get("fleet_closest_approach_km")
            .is_some_and(f64::is_finite)
    })
}

/// The section of the fleets' figures (only when some cell is a fleet of two or more): the
/// table of cells and the Pareto figure give a fleet's lead satellite, this table the fleet.
pub(super) fn fleets_section(paths: &[String], ok: &[&Row]) -> String {
    let mut md = String::from("\n## Fleets\n\n");
    md.push_str(
        "For a fleet, the table of cells and the Pareto figure give its lead (first) \
         satellite; here are the fleet's own figures: the closest approach of any two \
         satellites on the truth over the scored span, the time some pair spent below \
         `fleet.min_separation_km`, and the mean and the largest of the satellites' Δv, time \
         outside each window and ignitions. The figure of each numeric axis ends with the \
         closest approach, the largest Δv and the largest times outside of each fleet.\n\n",
    );
    let mut header: Vec<String> = vec!["#".into(), "Cell".into()];
    header.extend(paths.iter().map(|p| format!("`{p}`")));
    header.extend(
        [
            "Satellites",
            "Closest approach (km)",
            "Below min. separation (days)",
            "Δv/yr mean (m/s)",
            "Δv/yr max (m/s)",
            "SK outside, max (%)",
            "Att. outside, max (%)",
            "Ignitions (all)",
        ]
        .map(String::from),
    );
    let _ = write!(md, "| {} |\n|", header.join(" | "));
    for i in 0..header.len() {
        md.push_str(if i < 2 + paths.len() { "---|" } else { "---:|" });
    }
    md.push('\n');
    for r in ok
        .iter()
        .filter(|r| r.get("fleet_satellites").is_some_and(f64::is_finite))
    {
        let g = |n: &str| r.get(n).unwrap_or(f64::NAN);
        let mut fields: Vec<String> = vec![r.index.to_string(), format!("`{}`", r.id)];
        fields.extend(r.values.iter().map(|v| cell(&display_value(v))));
        fields.extend([
            format!("{:.0}", g("fleet_satellites")),
            sig(g("fleet_closest_approach_km"), 4),
            sig(g("fleet_time_below_min_separation_s") / 86_400.0, 4),
            sig(g("fleet_dv_mean_m_s_per_yr"), 4),
            sig(g("fleet_dv_max_m_s_per_yr"), 4),
            pct(g("fleet_station_outside_time_fraction_max")),
            pct(g("fleet_attitude_outside_time_fraction_max")),
            format!("{:.0}", g("fleet_ignitions_total")),
        ]);
        let _ = writeln!(md, "| {} |", fields.join(" | "));
    }
    md
}

/// The text of the Pareto figure `file`.
pub(super) fn pareto_text(file: &str) -> String {
    format!(
        "\n### Δv against the violations\n\n![Pareto](figures/{file})\n\nEvery finished \
         cell is a point labelled by its number (#) in the table, coloured by the first \
         axis; the ringed cells joined by the dashed line are the Pareto front of each pair, \
         the cells that no other cell beats in both (listed in the legend).\n"
    )
}

/// The text of the trade-off figure `file` along `axis`.
pub(super) fn tradeoff_text(axis: &str, file: &str) -> String {
    format!(
        "\n### Δv against pointing along `{axis}`\n\n![Trade-off](figures/{file})\n\nΔv \
         against the time outside the attitude window on the truth: one path per \
         combination of the other axes, its points in the order of `{axis}` and labelled \
         by their number (#) in the table; the ringed cells joined by the dashed line \
         are the non-dominated ones of the pair.\n"
    )
}

/// The text of the figure `file` of `axis`, with the `[[zip]]` columns that move with it.
pub(super) fn axis_text(axis: &str, file: &str, alongside: Option<String>) -> String {
    format!(
        "\n### Against `{axis}`\n\n![{axis}](figures/{file})\n\nOne line per combination of \
         the other axes{}.\n",
        alongside
            .map(|a| format!("; {a} move with it ([[zip]])"))
            .unwrap_or_default()
    )
}

/// The text of the wall-time figure `file` of `axis` (named `short` in the power laws), with
/// the fitted exponent of each line.
pub(super) fn cost_text(axis: &str, short: &str, file: &str, fits: &[(String, f64)]) -> String {
    let laws = if fits.is_empty() {
        "no line has two cells".to_string()
    } else {
        fits.iter()
            .map(|(name, p)| format!("{name}: wall time ∝ {short}^{p:.2}"))
            .collect::<Vec<_>>()
            .join("; ")
    };
    format!(
        "\n### Wall time against `{axis}`\n\n![wall time against {axis}](figures/{file})\n\n\
         Each cell's wall time against `{axis}` on log–log axes, one line per combination \
         of the other axes, with its least-squares power law: {laws}. Wall times compare \
         only between cells that ran under the same load (one cell per core, e.g. \
         `--jobs 1`, on an otherwise idle machine).\n"
    )
}

/// The tables of the distribution over seed axis `axis` (of `levels` values), one per line
/// of `lines` (named when there are other axes), and the text of its figure `file`.
pub(super) fn distribution_text(
    axis: &str,
    levels: usize,
    lines: &[Line<'_>],
    others: bool,
    file: &str,
) -> String {
    let mut md = format!(
        "\n### Distribution over `{axis}`\n\nOver the {levels} values of `{axis}`{}: the \
         median, the 5 % and 95 % quantiles (linear between order statistics, as NumPy and \
         pandas compute them) and the worst (largest) value of each figure among the finished \
         cells.\n",
        if others {
            ", for each combination of the other axes"
        } else {
            ""
        }
    );
    for line in lines {
        if others {
            let _ = write!(md, "\n{}:\n", line.name);
        }
        md.push_str(
            "\n| figure | seeds | median | 5 % | 95 % | worst |\n|---|---:|---:|---:|---:|---:|\n",
        );
        for (col, name, unit, scale) in DISTRIBUTED {
            let values: Vec<f64> = line
                .members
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
            let stats = [d.median, d.p5, d.p95, d.max].map(|v| sig(v, 4));
            let _ = writeln!(md, "| {label} | {} | {} |", d.n, stats.join(" | "));
        }
    }
    let _ = write!(
        md,
        "\n![Distribution over {axis}](figures/{file})\n\nThe empirical distribution \
         function of Δv and of the time outside each window over the seeds: each point a cell, \
         at the fraction of cells with that value or less.\n"
    );
    md
}

/// The failed cells with their errors (nothing when none failed).
pub(super) fn failed_section(failed: &[&Row]) -> String {
    let mut md = String::new();
    if !failed.is_empty() {
        md.push_str("\n## Failed cells\n\n");
        for r in failed {
            let e = r.measured.as_ref().err().map(String::as_str).unwrap_or("");
            let _ = writeln!(md, "- `{}` ({}): {}", r.id, cell(&r.label), cell(e));
        }
    }
    md
}

/// The health warnings of the finished cells.
pub(super) fn warnings_section(ok: &[&Row]) -> String {
    let mut md = String::from("\n## Warnings\n\n");
    let warned: Vec<&&Row> = ok.iter().filter(|r| !r.warnings.is_empty()).collect();
    if warned.is_empty() {
        md.push_str("No finished cell has a health warning.\n");
    }
    for r in warned {
        let _ = writeln!(md, "- `{}`:", r.id);
        for w in &r.warnings {
            let _ = writeln!(md, "  - {w}.");
        }
    }
    md
}

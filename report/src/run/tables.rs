//! The report's Markdown tables and number formatting.

use super::read::CaseRun;
use super::{PaperMetric, ReportCase};
use std::fmt::Write as _;

/// `x` with about `digits` significant digits; "—" when not finite.
pub fn sig(x: f64, digits: usize) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        return format!("{:.*e}", digits.saturating_sub(1), x);
    }
    let decimals = (digits as i32 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

/// A count; "—" when not finite.
pub fn count(x: f64) -> String {
    if x.is_finite() {
        format!("{}", x.round() as i64)
    } else {
        "—".into()
    }
}

/// A number as short as it is exact to six decimals (e.g. 20, 12.5).
pub fn plain(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e6)
}

/// A fraction as a percentage with three decimals.
pub fn pct(f: f64) -> String {
    if f.is_finite() {
        format!("{:.3}", 100.0 * f)
    } else {
        "—".into()
    }
}

/// Text safe inside a Markdown table cell.
pub fn cell(text: &str) -> String {
    text.replace('|', "\\|")
        .replace(['\n', '\r'], " ")
        .trim()
        .to_string()
}

/// `value / reference`, when both are finite and the reference is not zero.
pub use geokeep_experiments::cases::ratio;

/// The number of a run compared with a paper figure (m/s per year).
pub fn metric(run: &CaseRun, metric: PaperMetric) -> f64 {
    match metric {
        PaperMetric::TotalDeltaV => run.summary.metrics.delta_v_m_s.total_per_year,
        PaperMetric::OutOfPlaneDeltaV => run.summary.out_of_plane_per_year_m_s(),
    }
}

/// The table of the paper's figures against geokeep's.
pub fn paper_table(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    let mut md = String::from(
        "| Case | Description | Paper figure | geokeep (m/s/yr) | Ratio geokeep/paper | Band |\n\
         |---|---|---|---:|---:|---|\n",
    );
    for (case, run) in cases.iter().zip(runs) {
        let name = format!("`{}`", cell(&case.name));
        let description = cell(&case.description);
        let Some(paper) = &case.paper else {
            let value = if run.is_some() { "—" } else { "failed" };
            let _ = writeln!(md, "| {name} | {description} | — | {value} | — | — |");
            continue;
        };
        let figure = format!(
            "{}: {} m/s/yr ({})",
            cell(&paper.label),
            plain(paper.value_m_s_per_year),
            paper.metric.description()
        );
        let band_text = |hit: Option<bool>| match (paper.band_fraction, hit) {
            (Some(b), Some(h)) => format!(
                "within ±{} %: {}",
                plain(100.0 * b),
                if h { "yes" } else { "no" }
            ),
            (Some(b), None) => format!("within ±{} %: —", plain(100.0 * b)),
            (None, _) => "—".into(),
        };
        match run {
            Some(r) => {
                let value = metric(r, paper.metric);
                let ratio =
                    ratio(value, paper.value_m_s_per_year).map_or("—".into(), |q| sig(q, 3));
                let band = band_text(paper.within_band(value));
                let _ = writeln!(
                    md,
                    "| {name} | {description} | {figure} | {} | {ratio} | {band} |",
                    sig(value, 4)
                );
            }
            None => {
                let _ = writeln!(
                    md,
                    "| {name} | {description} | {figure} | failed | — | {} |",
                    band_text(None)
                );
            }
        }
    }
    md
}

/// The paper's Δv split (north-south station keeping against the rest) per case, beside the
/// paper's figures ([`geokeep_experiments::summary::DeltaVSplit`]).
pub fn split_table(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    let mut md = String::from(
        "| Case | Δv (m/s/yr) | out-of-plane Δv | × factor | north-south | east-west + momentum | share of the rest | free inclination drift (deg) | ideal out-of-plane Δv | out-of-plane / ideal |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n\
         | paper (§IV) | 84.3 | 55 | 1.3789 | 75.8 | 8.5 | 10.1 % | — | — | — |\n",
    );
    for (case, run) in cases.iter().zip(runs) {
        let name = format!("`{}`", cell(&case.name));
        let Some(r) = run else {
            let _ = writeln!(md, "| {name} | failed | — | — | — | — | — | — | — | — |");
            continue;
        };
        let s = &r.summary;
        let d = &s.delta_v_split;
        let total = s.metrics.delta_v_m_s.total_per_year;
        let share =
            ratio(d.rest_m_s_per_yr, total).map_or("—".into(), |q| format!("{:.1} %", 100.0 * q));
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {} | {share} | {} | {} | {} |",
            sig(total, 4),
            sig(s.out_of_plane_per_year_m_s(), 4),
            sig(d.nssk_factor, 5),
            sig(d.north_south_m_s_per_yr, 4),
            sig(d.rest_m_s_per_yr, 3),
            sig(d.free_inclination_drift_deg, 3),
            sig(d.out_of_plane_ideal_m_s_per_yr, 4),
            d.out_of_plane_efficiency_ratio
                .map_or("—".into(), |q| format!("{q:.3}")),
        );
    }
    md
}

/// The table of constraints and resources per case: each window figure on the truth (every
/// integration step) and at the control samples side by side.
pub fn resources_table(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    const HEADER: [&str; 16] = [
        "Case",
        "Days scored / simulated",
        "Δv/yr total (m/s)",
        "Out-of-plane Δv/yr (m/s)",
        "Max \\|lat\\| / \\|lon\\| (deg)",
        "SK outside, truth (%)",
        "SK outside, samples (%)",
        "Max att. error p1 / p2 / p3 (deg)",
        "Att. outside, truth (%)",
        "Att. outside, samples (%)",
        "Wheel speed max / final (rad/s)",
        "Wheel trend (rad/s/day)",
        "Pulses",
        "Solve median / p99 / max (µs)",
        "Solver failures + fallbacks",
        "Warnings",
    ];
    let mut md = format!("| {} |\n|", HEADER.join(" | "));
    for i in 0..HEADER.len() {
        md.push_str(if i == 0 { "---|" } else { "---:|" });
    }
    md.push('\n');
    for (case, run) in cases.iter().zip(runs) {
        let name = format!("`{}`", cell(&case.name));
        let Some(r) = run else {
            let reason = case.failed.as_deref().unwrap_or("not run");
            let _ = write!(md, "| {name} | failed: {} |", cell(reason));
            for _ in 2..HEADER.len() {
                md.push_str(" — |");
            }
            md.push('\n');
            continue;
        };
        let s = &r.summary;
        let m = &s.metrics;
        let sk = &m.station_keeping;
        let att = &m.attitude;
        let sv = &m.solver;
        let _ = writeln!(
            md,
            "| {name} | {} / {} | {} | {} | {} / {} | {} | {} | {} / {} / {} | {} | {} | {} / {} \
             | {} | {} | {} / {} / {} | {} + {} | {} |",
            plain(s.days_scored),
            plain(s.days_simulated),
            sig(m.delta_v_m_s.total_per_year, 4),
            sig(s.out_of_plane_per_year_m_s(), 4),
            sig(sk.max_abs_lat_deg, 3),
            sig(sk.max_abs_lon_deg, 3),
            pct(sk.time_outside_fraction),
            pct(sk.samples_outside_fraction),
            sig(att.max_abs_err_deg[0], 3),
            sig(att.max_abs_err_deg[1], 3),
            sig(att.max_abs_err_deg[2], 3),
            pct(att.time_outside_fraction),
            pct(att.samples_outside_fraction),
            sig(m.wheels.max_abs_speed_rad_s, 3),
            sig(m.wheels.final_abs_speed_rad_s, 3),
            sig(m.wheels.trend_rad_s_per_day, 3),
            m.firings.pulses_per_thruster.iter().sum::<u64>(),
            sig(sv.median_solve_us, 3),
            sig(sv.p99_solve_us, 3),
            sig(sv.max_solve_us, 3),
            sv.failures,
            sv.fallbacks,
            s.warnings.len(),
        );
    }
    md
}

/// The table of thruster operations per case ([`geokeep_sim::operations::OperationsSummary`]), each
/// figure per thruster 1 / 2 / 3 / 4 over the scored window.
pub fn operations_table(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    const HEADER: [&str; 9] = [
        "Case",
        "Ignitions",
        "Ignitions/day mean",
        "Ignitions/day max",
        "Shortest burn (s)",
        "Shortest gap (s)",
        "Shadow on-time (s)",
        "Life use/yr",
        "Dropped impulse (N s)",
    ];
    let mut md = format!("| {} |\n|", HEADER.join(" | "));
    for i in 0..HEADER.len() {
        md.push_str(if i == 0 { "---|" } else { "---:|" });
    }
    md.push('\n');
    let four = |v: [String; 4]| v.join(" / ");
    let opt = |v: Option<f64>| v.map_or("—".to_string(), |x| sig(x, 3));
    for (case, run) in cases.iter().zip(runs) {
        let name = format!("`{}`", cell(&case.name));
        let Some(r) = run else {
            let _ = write!(md, "| {name} |");
            for _ in 1..HEADER.len() {
                md.push_str(" — |");
            }
            md.push('\n');
            continue;
        };
        let o = &r.summary.operations;
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {} | {} | {} | {} |",
            four(o.ignitions_per_thruster.map(|n| n.to_string())),
            four(o.ignitions_per_day_mean.map(|x| sig(x, 3))),
            four(o.ignitions_per_day_max.map(|n| n.to_string())),
            four(o.shortest_burn_s.map(opt)),
            four(o.shortest_gap_s.map(opt)),
            four(o.shadow_on_time_s.map(|x| format!("{x:.0}"))),
            four(o.life_use_per_year.map(opt)),
            four(o.dropped_impulse_n_s.map(|x| sig(x, 3))),
        );
    }
    md
}

/// The health warnings of every finished case, as a Markdown list ("none" when healthy).
pub fn warnings_list(cases: &[ReportCase], runs: &[Option<CaseRun>]) -> String {
    let mut md = String::new();
    for (case, run) in cases.iter().zip(runs) {
        let Some(r) = run else { continue };
        if r.summary.warnings.is_empty() {
            let _ = writeln!(md, "- `{}`: none.", case.name);
        } else {
            let _ = writeln!(md, "- `{}`:", case.name);
            for w in &r.summary.warnings {
                let _ = writeln!(md, "  - {w}.");
            }
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_format_to_significant_digits() {
        assert_eq!(sig(35.676, 4), "35.68");
        assert_eq!(sig(0.0095237, 3), "0.00952");
        assert_eq!(sig(f64::NAN, 3), "—");
        assert_eq!(sig(1.5e-7, 3), "1.50e-7");
        assert_eq!(plain(20.000000001), "20");
        assert_eq!(cell("a|b\nc"), "a\\|b c");
        assert_eq!(pct(0.019031), "1.903");
        assert_eq!(count(f64::NAN), "—");
    }
}

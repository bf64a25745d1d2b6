//! `reproduce`'s report: `DIR/report.md` with the figures of the paper's Fig. 2–5, the
//! paper-vs-geokeep table and the paper's claims checked on the summaries, written from the
//! reproduction in memory ([`write_reproduction_report`]) or from its directory alone
//! ([`rewrite_reproduction_report`], `geokeep report DIR`), through the same code.

use crate::run::{read_runs, write_report_with_runs, CaseRun};
use crate::ReportError;
use geokeep_experiments::config::Config;
use geokeep_experiments::reproduce::{Manifest, Reproduction};
use geokeep_experiments::run::Summary;
use std::path::{Path, PathBuf};

/// Writes `dir/report.md` of the reproduction just run, from its outputs in memory.
pub fn write_reproduction_report(
    dir: &Path,
    reproduction: &Reproduction,
) -> Result<PathBuf, ReportError> {
    let manifest = &reproduction.manifest;
    // Each case's outputs were written into dir/<case>/: its time series is read from there.
    let runs: Vec<Option<CaseRun>> = reproduction
        .outputs
        .iter()
        .zip(&reproduction.configs)
        .zip(&manifest.cases)
        .map(|((out, config), case)| {
            out.as_ref()
                .map(|(summary, out)| {
                    let case_dir = dir.join(&case.name);
                    CaseRun::from_written(summary.clone(), out, config.clone(), &case_dir)
                })
                .transpose()
        })
        .collect::<Result<_, _>>()?;
    write_with_runs(dir, manifest, &runs)
}

/// Writes `dir/report.md` of a finished reproduction from `dir/reproduce.json` and the case
/// directories alone, without running anything (`geokeep report DIR`).
pub fn rewrite_reproduction_report(dir: &Path) -> Result<PathBuf, ReportError> {
    let manifest = Manifest::read(dir)?;
    let runs = read_runs(dir, &manifest.cases)?;
    write_with_runs(dir, &manifest, &runs)
}

/// The report of `manifest`'s cases, their runs given (`None` for a failed case).
fn write_with_runs(
    dir: &Path,
    manifest: &Manifest,
    runs: &[Option<CaseRun>],
) -> Result<PathBuf, ReportError> {
    let finished: Vec<Finished> = manifest
        .cases
        .iter()
        .zip(runs)
        .filter_map(|(c, r)| {
            r.as_ref().map(|r| Finished {
                name: &c.name,
                run: r,
            })
        })
        .collect();

    let preamble = preamble(manifest, &finished);
    let notes = checks(manifest, &finished);
    write_report_with_runs(
        dir,
        "geokeep: reproduction of Zlotnik, Di Cairano & Weiss (CCTA 2017)",
        &preamble,
        &manifest.cases,
        runs,
        &notes,
    )
}

/// A finished case of a reproduction, as read back from its directory.
struct Finished<'a> {
    name: &'a str,
    run: &'a CaseRun,
}

impl Finished<'_> {
    fn summary(&self) -> &Summary {
        &self.run.summary
    }
    fn config(&self) -> &Config {
        &self.run.config
    }
}

fn preamble(manifest: &Manifest, finished: &[Finished]) -> String {
    let mut s = String::new();
    if let Some(c) = finished.first().map(Finished::config) {
        s.push_str(&format!(
            "Scenario `{}`, epoch {} (an assumption: the paper gives none), station at {}° E. \
             {} days simulated, the last {} scored. Control period {} s, horizon {}. \
             Every window figure is measured on the nonlinear truth at every integration step \
             ({} s attitude, {} s orbit), not only at the control samples.\n\n",
            c.scenario.name,
            c.scenario.epoch_utc,
            c.scenario.station_longitude_deg,
            manifest.days,
            manifest.scored_days,
            c.controller.dt_s,
            c.controller.qp_mpc.horizon,
            c.integrator.step_s,
            c.integrator.orbit_step_s,
        ));
        s.push_str(&format!(
            "The controller's position bounds are `{}`: with `intersample` they are the \
             windows scaled by cos(nΔt/2) = {:.5}, less ā(1 − cos(nΔt/2))/n² for the largest \
             luni-solar acceleration ā over the run (≈ 11–14 m), so that the motion between \
             two hourly samples inside them stays inside the window; `window` uses the \
             windows as printed in eq. 10.\n\n",
            c.controller.bounds.as_str(),
            (0.5 * geokeep_model::constants::OMEGA_EARTH * c.controller.dt_s).cos(),
        ));
    }
    s.push_str(
        "The paper does not give the units behind Q. Its cases are run with Q_r per km² \
         (`position_unit = \"km\"`, geokeep's default), which reproduces its Δv; \
         `continuous-si` is the literal SI reading (Q_r per m²) of the same case.\n\n",
    );
    s.push_str(&format!(
        "The {} cases ran in parallel in {:.1} s of wall time.\n",
        manifest.cases.len(),
        manifest.wall_time_s
    ));
    s
}

/// The finished case called `name`.
fn get<'a>(finished: &'a [Finished<'a>], name: &str) -> Option<&'a Finished<'a>> {
    finished.iter().find(|f| f.name == name)
}

/// The paper's claims, evaluated on the summaries.
fn checks(manifest: &Manifest, finished: &[Finished]) -> String {
    let sum = |name: &str| get(finished, name).map(Finished::summary);
    let yes = |b: bool| if b { "yes" } else { "**no**" };
    let pct = |f: f64| format!("{:.3} %", 100.0 * f);
    let mut rows: Vec<[String; 3]> = Vec::new();
    if let Some(c) = sum("continuous") {
        let m = &c.metrics;
        rows.push([
            "continuous: zero time outside ±0.01° lat/lon on the truth".into(),
            pct(m.station_keeping.time_outside_fraction),
            yes(m.station_keeping.time_outside_fraction == 0.0).into(),
        ]);
        rows.push([
            "continuous: zero time outside ±0.02° attitude on the truth".into(),
            pct(m.attitude.time_outside_fraction),
            yes(m.attitude.time_outside_fraction == 0.0).into(),
        ]);
        let d = m.delta_v_m_s.total_per_year;
        rows.push([
            "continuous: annual Δv within 84.3 m/s ± 20 %".into(),
            format!("{d:.2} m/s ({:+.1} %)", 100.0 * (d / 84.3 - 1.0)),
            yes((d / 84.3 - 1.0).abs() <= 0.2).into(),
        ]);
        let w = &m.wheels;
        let growth = w.trend_rad_s_per_day.abs() * 365.25;
        rows.push([
            "continuous: wheel speeds bounded, no secular growth (|trend| × 1 yr < 10 % of max)"
                .into(),
            format!(
                "max {:.2} rad/s, trend {:+.4} rad/s/day",
                w.max_abs_speed_rad_s, w.trend_rad_s_per_day
            ),
            yes(growth < 0.1 * w.max_abs_speed_rad_s).into(),
        ]);
        let split = &c.delta_v_split;
        rows.push([
            "continuous: Δv split as the paper's, 75.8 north-south + 8.5 east-west and momentum \
             (each within ±20 %)"
                .into(),
            format!(
                "{:.2} + {:.2} m/s",
                split.north_south_m_s_per_yr, split.rest_m_s_per_yr
            ),
            yes((split.north_south_m_s_per_yr / 75.8 - 1.0).abs() <= 0.2
                && (split.rest_m_s_per_yr / 8.5 - 1.0).abs() <= 0.2)
            .into(),
        ]);
        if let Some(n) = sum("no-torque-penalty") {
            let dn = n.metrics.delta_v_m_s.total_per_year;
            rows.push([
                "no-torque-penalty: momentum dumping costs 3.05 m/s more than continuous (the \
                 rest of the split, within ±50 %)"
                    .into(),
                format!(
                    "{:+.2} m/s",
                    n.delta_v_split.rest_m_s_per_yr - split.rest_m_s_per_yr
                ),
                yes(
                    ((n.delta_v_split.rest_m_s_per_yr - split.rest_m_s_per_yr) / 3.05 - 1.0).abs()
                        <= 0.5,
                )
                .into(),
            ]);
            rows.push([
                "no-torque-penalty: Δv higher than continuous (paper 87.35 vs 84.3)".into(),
                format!("{dn:.2} vs {d:.2} m/s ({:+.1} %)", 100.0 * (dn / d - 1.0)),
                yes(dn > d).into(),
            ]);
        }
        if let Some(p) = sum("pwm") {
            let dp = p.metrics.delta_v_m_s.total_per_year;
            rows.push([
                "pwm: annual Δv within ±15 % of continuous".into(),
                format!("{dp:.2} vs {d:.2} m/s ({:+.1} %)", 100.0 * (dp / d - 1.0)),
                yes((dp / d - 1.0).abs() <= 0.15).into(),
            ]);
            let sk = &p.metrics.station_keeping;
            rows.push([
                "pwm: station window \"mostly\" kept (time outside on the truth / at the samples)"
                    .into(),
                format!(
                    "{} / {}",
                    pct(sk.time_outside_fraction),
                    pct(sk.samples_outside_fraction)
                ),
                yes(sk.time_outside_fraction <= 0.01).into(),
            ]);
            let att = &p.metrics.attitude;
            rows.push([
                "pwm: attitude kept within its limit, **at the control samples**".into(),
                format!(
                    "{} of the samples outside",
                    pct(att.samples_outside_fraction)
                ),
                yes(att.samples_outside_fraction == 0.0).into(),
            ]);
            rows.push([
                "pwm: attitude kept within its limit, **on the truth** (every integration step)"
                    .into(),
                format!(
                    "{} of the time outside, peak {:.4}°",
                    pct(att.time_outside_fraction),
                    att.max_abs_err_deg.iter().fold(0.0_f64, |a, &b| a.max(b))
                ),
                yes(att.time_outside_fraction == 0.0).into(),
            ]);
        }
    }
    if let Some(s) = sum("sk-only") {
        let oop = s.out_of_plane_per_year_m_s();
        rows.push([
            "sk-only: out-of-plane Δv ≈ 55 m/s".into(),
            format!("{oop:.2} m/s/yr"),
            yes((oop / 55.0 - 1.0).abs() <= 0.2).into(),
        ]);
    }
    let mut s = String::from(
        "## The paper's claims, checked\n\n| claim | geokeep | met |\n|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&format!("| {} | {} | {} |\n", r[0], r[1], r[2]));
    }
    s.push_str(&findings(finished));
    s.push_str(&one_at_a_time(finished));
    let failed: Vec<_> = manifest
        .cases
        .iter()
        .filter(|c| c.failed.is_some())
        .collect();
    if !failed.is_empty() {
        s.push_str("\n### Cases that did not finish\n\n");
        for c in failed {
            s.push_str(&format!(
                "- `{}`: {}\n",
                c.name,
                c.failed.as_deref().unwrap_or("")
            ));
        }
    }
    s
}

/// What the figures say beyond hit or miss: where a window was left and why, and how the
/// cases compare with each other and with the paper.
fn findings(finished: &[Finished]) -> String {
    let mut notes: Vec<String> = Vec::new();
    for f in finished {
        let s = f.summary();
        let sk = &s.metrics.station_keeping;
        if sk.time_outside_fraction == 0.0 {
            continue;
        }
        let w = &f.config().windows;
        let r_bar = geokeep_model::constants::geo_radius();
        let excess_m = |max_deg: f64, w_deg: f64| (max_deg - w_deg).max(0.0).to_radians() * r_bar;
        let excess = excess_m(sk.max_abs_lat_deg, w.latitude_deg)
            .max(excess_m(sk.max_abs_lon_deg, w.longitude_deg));
        let hours = sk.time_outside_fraction * s.days_scored * 24.0;
        let pe = &s.metrics.prediction_error.max_dr_h_m;
        let where_ = if sk.samples_outside_fraction == 0.0 {
            "all of it between control samples (none at the samples)".to_string()
        } else {
            format!(
                "{:.3} % of the control samples are outside too, and the one-period \
                 prediction missed the truth by up to {:.1} m along-track and {:.1} m \
                 cross-track",
                100.0 * sk.samples_outside_fraction,
                pe[1],
                pe[2]
            )
        };
        notes.push(format!(
            "`{}` leaves the station window {:.3} % of the time ({:.1} h over {} days), by at \
             most {:.1} m ({:.6}° latitude, {:.6}° longitude); {}.",
            f.name,
            100.0 * sk.time_outside_fraction,
            hours,
            s.days_scored,
            excess,
            sk.max_abs_lat_deg,
            sk.max_abs_lon_deg,
            where_
        ));
    }
    if !notes.is_empty() {
        notes.push(
            "Between samples the tightened bounds allow for the free orbit-rate motion and for \
             the largest luni-solar acceleration, not for thrust: an inward thrust at a bound \
             bends the path outwards by up to a Δt²/8 (≈ 40 m at full thrust). Where the \
             samples are outside too, the cause is upstream of the bounds: a quantizer that \
             delivers a different impulse than the plan (its prediction error is tens of \
             metres), or thrust directions that cannot hold the bound (`sk-only`'s fixed \
             gimbals)."
                .into(),
        );
    }
    if let (Some(c), Some(p)) = (get(finished, "continuous"), get(finished, "pwm")) {
        let (dc, dp) = (
            c.summary().metrics.delta_v_m_s.total_per_year,
            p.summary().metrics.delta_v_m_s.total_per_year,
        );
        let att = &p.summary().metrics.attitude;
        let window = p
            .config()
            .windows
            .attitude_deg
            .iter()
            .fold(0.0_f64, |a, &b| a.max(b));
        notes.push(format!(
            "PWM costs {:+.1} % against the continuous case (the paper: 79.82 against 84.3, \
             −5.3 %). The PWM pulses put the gimbal at each thruster's commanded angle only while \
             it fires, so the torque arrives as impulses: at the control samples the attitude is \
             outside its ±{window:.2}° window {:.3} % of the time, but between them, on the \
             truth, the error reaches {:.3}° and is outside {:.2} % of the time (the shaded \
             bands of Fig. 5).",
            100.0 * (dp / dc - 1.0),
            100.0 * att.samples_outside_fraction,
            att.max_abs_err_deg.iter().fold(0.0_f64, |a, &b| a.max(b)),
            100.0 * att.time_outside_fraction,
        ));
    }
    if let (Some(c), Some(si)) = (get(finished, "continuous"), get(finished, "continuous-si")) {
        let sk = &si.summary().metrics.station_keeping;
        notes.push(format!(
            "With every weight in SI the MPC holds the station to {:.5}° and spends {:.1} m/s/yr, \
             {:.1}× the km case: the paper's Δv is only reached with Q_r per km².",
            sk.max_abs_lat_deg.max(sk.max_abs_lon_deg),
            si.summary().metrics.delta_v_m_s.total_per_year,
            si.summary().metrics.delta_v_m_s.total_per_year
                / c.summary().metrics.delta_v_m_s.total_per_year
        ));
    }
    if let Some(s) = get(finished, "sk-only") {
        notes.push(format!(
            "`sk-only` has no momentum management: its wheels integrate the SRP torque and reach \
             {:.1} rad/s (the managed cases stay below {:.1} rad/s).",
            s.summary().metrics.wheels.max_abs_speed_rad_s,
            finished
                .iter()
                .filter(|f| f.name != "sk-only")
                .map(|f| f.summary().metrics.wheels.max_abs_speed_rad_s)
                .fold(0.0_f64, f64::max)
        ));
    }
    if notes.is_empty() {
        return String::new();
    }
    let mut s = String::from("\n### Findings\n\n");
    for n in notes {
        s.push_str(&format!("- {n}\n"));
    }
    s
}

/// The one-thruster-at-a-time approaches side by side: the QP MPC's plan serialised by a
/// quantizer (sigma-delta, MILP-exact) against the MILP MPC's plan, with the continuous case
/// (simultaneous firings, not realisable on shared gimbals) as the reference.
fn one_at_a_time(finished: &[Finished]) -> String {
    let names = ["continuous", "sigma-delta", "milp-exact", "milp-mpc"];
    let rows: Vec<_> = names.iter().filter_map(|n| get(finished, n)).collect();
    if !rows.iter().any(|f| f.name == "milp-mpc") {
        return String::new();
    }
    let pct = |f: f64| format!("{:.3} %", 100.0 * f);
    let ms = |us: f64| format!("{:.2}", us / 1e3);
    let mut s = String::from(
        "\n### One thruster at a time, side by side\n\n\
         `continuous` fires simultaneously (the reference, not realisable on shared gimbals); \
         `sigma-delta` and `milp-exact` serialise the QP MPC's plan afterwards; `milp-mpc` \
         plans one thruster per period itself (PWM then only times it). Windows on the truth \
         (every integration step) / at the control samples.\n\n\
         | case | Δv (m/s/yr) | out-of-plane Δv | station outside | attitude outside | pulses \
         | solve median / p99 / max (ms) | nodes median / p99 | limit hits |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let base = get(finished, "continuous").map(|c| c.summary().metrics.delta_v_m_s.total_per_year);
    for f in &rows {
        let sm = f.summary();
        let m = &sm.metrics;
        let d = m.delta_v_m_s.total_per_year;
        let rel = base.map_or(String::new(), |b| {
            format!(" ({:+.1} %)", 100.0 * (d / b - 1.0))
        });
        s.push_str(&format!(
            "| `{}` | {d:.2}{rel} | {:.2} | {} / {} | {} / {} | {} | {} / {} / {} | {:.0} / {:.0} | {} |\n",
            f.name,
            sm.out_of_plane_per_year_m_s(),
            pct(m.station_keeping.time_outside_fraction),
            pct(m.station_keeping.samples_outside_fraction),
            pct(m.attitude.time_outside_fraction),
            pct(m.attitude.samples_outside_fraction),
            m.firings.pulses_per_thruster.iter().sum::<u64>(),
            ms(m.solver.median_solve_us),
            ms(m.solver.p99_solve_us),
            ms(m.solver.max_solve_us),
            m.solver.nodes_median,
            m.solver.nodes_p99,
            m.solver.time_limit_hits,
        ));
    }
    s
}

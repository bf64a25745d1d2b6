//! The report's figures, numbered as the paper's: Fig. 2 a year of station keeping, attitude
//! and wheel speeds; Fig. 3 thrust magnitudes and gimbal angles over the last 5 days; Fig. 4 the
//! Δv accumulation per thruster and per Hill axis; Fig. 5 the PWM case. Extra figures (the
//! same overview for every other case, the Δv of every case) follow them.
//!
//! Every quantity judged against a window is drawn twice: its value at the control samples (a
//! line) and its range over every integration step of each period (a shaded band), so that a
//! figure never looks compliant while its table says otherwise.

use super::read::CaseRun;
use super::tables::plain;
use super::{ReportCase, ReportError};
use crate::plot::{self, Curve, Panel};
use geokeep_model::constants::DAY_S;
use std::path::Path;

/// Days shown in the thrust and gimbal figure (the paper's Fig. 3: the last 5 days).
const LAST_DAYS: f64 = 5.0;

/// A figure written, for the Markdown.
#[derive(Debug, Clone)]
pub struct FigureEntry {
    /// Section heading.
    pub heading: String,
    /// File name under `figures/`.
    pub file: String,
    /// Caption.
    pub caption: String,
}

impl FigureEntry {
    /// The figure's Markdown: its heading, the image under `figures/` and the caption.
    pub fn write_markdown(&self, md: &mut String) {
        use std::fmt::Write as _;
        let _ = write!(
            md,
            "\n### {}\n\n![{}](figures/{})\n\n{}\n",
            self.heading,
            self.heading.replace('`', ""),
            self.file,
            self.caption
        );
    }
}

/// A case name as a file-name fragment.
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Samples `(t in days, v · scale)` of the periods starting inside `range_s`.
fn samples(t_s: &[f64], v: &[f64], scale: f64, range_s: (f64, f64)) -> Vec<(f64, f64)> {
    t_s.iter()
        .zip(v)
        .filter(|(t, _)| **t >= range_s.0 && **t <= range_s.1)
        .map(|(t, v)| (t / DAY_S, v * scale))
        .collect()
}

/// The band of per-period extremes `[lo, hi]`, each held over its period.
fn period_band(
    run: &CaseRun,
    env: &[Vec<f64>; 2],
    scale: f64,
    range_s: (f64, f64),
) -> Vec<(f64, f64, f64)> {
    let dt = run.series.period_s();
    let mut out = Vec::with_capacity(2 * run.series.len());
    for (k, t) in run.series.t_s.iter().enumerate() {
        if *t < range_s.0 || *t > range_s.1 {
            continue;
        }
        let (lo, hi) = (env[0][k] * scale, env[1][k] * scale);
        out.push((t / DAY_S, lo, hi));
        out.push(((t + dt).min(range_s.1) / DAY_S, lo, hi));
    }
    out
}

/// A curve of the samples with the band of its per-period extremes.
fn banded(
    label: &str,
    colour: usize,
    run: &CaseRun,
    v: &[f64],
    env: &[Vec<f64>; 2],
    scale: f64,
    range_s: (f64, f64),
) -> Curve {
    let mut c = Curve::new(
        format!("{label}, samples"),
        colour,
        samples(&run.series.t_s, v, scale, range_s),
    );
    c.band = period_band(run, env, scale, range_s);
    c.band_label = format!("{label}, range in period");
    c
}

/// A per-period command held over its period, for the periods starting in `range_s`.
fn held(
    label: &str,
    colour: usize,
    run: &CaseRun,
    v: &[f64],
    scale: f64,
    range_s: (f64, f64),
) -> Curve {
    let pts = samples(&run.series.t_s, v, scale, (range_s.0, range_s.1 - 1e-9));
    Curve::new(
        label,
        colour,
        plot::step_points(&pts, run.series.period_s() / DAY_S),
    )
}

/// A panel over `range_s` (days on the axis).
fn panel(title: &str, y_label: &str, range_s: (f64, f64)) -> Panel {
    Panel::new(
        title,
        "time (days from the start of the run)",
        y_label,
        (range_s.0 / DAY_S, range_s.1 / DAY_S),
    )
}

/// `±level`, for window lines.
fn both_signs(level: f64) -> Vec<f64> {
    vec![level, -level]
}

/// The scored window of a run (s), or the whole run when nothing is scored.
fn scored_range(run: &CaseRun) -> (f64, f64) {
    if run.scored_s() > 0.0 {
        (run.scored_start_s(), run.simulated_s())
    } else {
        (0.0, run.simulated_s())
    }
}

/// The panels of an overview over `range_s`: latitude and longitude with the station window,
/// the Hill offset, the three attitude errors with their windows, the wheel speeds.
fn overview_panels(run: &CaseRun, range_s: (f64, f64)) -> Vec<Panel> {
    let ts = &run.series;
    let w = &run.config.windows;
    let deg = 1.0_f64.to_degrees();
    let mut lat = panel("(a) Latitude", "latitude (deg)", range_s);
    lat.curves.push(banded(
        "latitude",
        0,
        run,
        &ts.lat_rad,
        &ts.lat_env_rad,
        deg,
        range_s,
    ));
    lat.limits = both_signs(w.latitude_deg);
    lat.limit_label = format!("±{}° window", plain(w.latitude_deg));
    let mut lon = panel(
        "(a) Longitude relative to the station",
        "longitude (deg)",
        range_s,
    );
    lon.curves.push(banded(
        "longitude",
        0,
        run,
        &ts.lon_rad,
        &ts.lon_env_rad,
        deg,
        range_s,
    ));
    lon.limits = both_signs(w.longitude_deg);
    lon.limit_label = format!("±{}° window", plain(w.longitude_deg));
    let mut hill = panel(
        "(a) Position offset in the Hill frame",
        "δr_h (km)",
        range_s,
    );
    for (i, axis) in ["h1 radial", "h2 along-track", "h3 cross-track"]
        .iter()
        .enumerate()
    {
        hill.curves.push(Curve::new(
            *axis,
            i,
            samples(&ts.t_s, &ts.dr_h_m[i], 1e-3, range_s),
        ));
    }
    let mut out = vec![lat, lon, hill];
    for i in 0..3 {
        let mut p = panel(
            &format!("(b) Attitude error about p{}", i + 1),
            &format!("error p{} (deg)", i + 1),
            range_s,
        );
        p.curves.push(banded(
            &format!("p{}", i + 1),
            i,
            run,
            &ts.att_err_rad[i],
            &ts.att_env_rad[i],
            deg,
            range_s,
        ));
        p.limits = both_signs(w.attitude_deg[i]);
        p.limit_label = format!("±{}° window", plain(w.attitude_deg[i]));
        out.push(p);
    }
    let mut wheels = panel("(c) Reaction-wheel speeds", "wheel speed (rad/s)", range_s);
    for i in 0..3 {
        wheels.curves.push(Curve::new(
            format!("wheel {}", i + 1),
            i,
            samples(&ts.t_s, &ts.wheel_rad_s[i], 1.0, range_s),
        ));
    }
    out.push(wheels);
    out
}

/// The caption sentence shared by the overview figures.
fn overview_caption(run: &CaseRun, range_s: (f64, f64)) -> String {
    let sk = &run.summary.metrics.station_keeping;
    let att = &run.summary.metrics.attitude;
    let peak = att.max_abs_err_deg.iter().fold(0.0_f64, |a, &b| a.max(b));
    format!(
        "Days {} to {} (the scored window). (a) latitude and station-relative longitude (deg) \
         and the Hill offset δr_h (km); (b) attitude error about p1, p2, p3 (deg); (c) wheel \
         speeds (rad/s). Lines: the value at the start of each control period; shaded: its \
         range over every integration step of the period. Dashed red: the windows. On the \
         truth, {} % of the scored time is outside the station window ({} % of the samples) \
         and {} % outside the attitude window ({} % of the samples); the peak attitude error \
         is {:.4}°.",
        plain(range_s.0 / DAY_S),
        plain(range_s.1 / DAY_S),
        super::tables::pct(sk.time_outside_fraction),
        super::tables::pct(sk.samples_outside_fraction),
        super::tables::pct(att.time_outside_fraction),
        super::tables::pct(att.samples_outside_fraction),
        peak
    )
}

/// An overview figure (station, attitude, wheels over the scored window) of one case.
pub fn overview(
    fig_dir: &Path,
    number: Option<u32>,
    case: &ReportCase,
    run: &CaseRun,
) -> Result<FigureEntry, ReportError> {
    let range = scored_range(run);
    let panels = overview_panels(run, range);
    let stem = file_stem(&case.name);
    let (heading, file) = match number {
        Some(n) => (
            format!(
                "Fig. {n}: the scored {} days of `{}`",
                plain((run.summary.days_scored * 100.0).round() / 100.0),
                case.name
            ),
            format!("fig{n}_{stem}.svg"),
        ),
        None => (
            format!("Overview of `{}`", case.name),
            format!("overview_{stem}.svg"),
        ),
    };
    plot::render(
        &fig_dir.join(&file),
        &heading.replace('`', ""),
        &panels,
        1,
        plot::PANEL_HEIGHT_PX,
    )?;
    let paper = match number {
        Some(2) => "The paper's Fig. 2 (continuous thrust): all constraints met, wheels bounded. ",
        Some(5) => {
            "The paper's Fig. 5 (PWM, N_p = 5): the station window \"mostly\" kept, the \
                    attitude within its limit, wheels bounded. "
        }
        _ => "",
    };
    Ok(FigureEntry {
        heading,
        file,
        caption: format!(
            "{paper}Case `{}` ({}). {}",
            case.name,
            case.description,
            overview_caption(run, range)
        ),
    })
}

/// Fig. 3: commanded thrust magnitudes and gimbal angles over the last 5 days.
pub fn thrust_and_gimbal(
    fig_dir: &Path,
    case: &ReportCase,
    run: &CaseRun,
) -> Result<FigureEntry, ReportError> {
    let end = run.simulated_s();
    let range = ((end - LAST_DAYS * DAY_S).max(0.0), end);
    let ts = &run.series;
    let deg = 1.0_f64.to_degrees();
    let mut thrust = panel("(a) Commanded thrust magnitude ‖u_i‖", "thrust (mN)", range);
    let mut gamma = panel(
        "(b) Commanded gimbal angle γ_i",
        "gimbal angle (deg)",
        range,
    );
    for i in 0..4 {
        let label = format!("thruster {}", i + 1);
        thrust
            .curves
            .push(held(&label, i, run, &ts.thrust_n[i], 1e3, range));
        gamma
            .curves
            .push(held(&label, i, run, &ts.gamma_rad[i], deg, range));
    }
    let file = format!("fig3_{}.svg", file_stem(&case.name));
    plot::render(
        &fig_dir.join(&file),
        &format!(
            "Fig. 3: thrust and gimbal angles over the last 5 days, {}",
            case.name
        ),
        &[thrust, gamma],
        1,
        plot::PANEL_HEIGHT_PX + 60,
    )?;
    Ok(FigureEntry {
        heading: format!(
            "Fig. 3: thrust and gimbal angles, last 5 days of `{}`",
            case.name
        ),
        file,
        caption: format!(
            "The paper's Fig. 3. Case `{}` ({}): the commanded thrust magnitude ‖u_i‖ (mN) and \
             gimbal angle γ_i (deg; the nominal angle while idle) of the four thrusters, held \
             over each control period, days {} to {}. The on-off firings that deliver them are \
             in `firings.csv`.",
            case.name,
            case.description,
            plain(range.0 / DAY_S),
            plain(range.1 / DAY_S)
        ),
    })
}

/// Fig. 4: Δv accumulated over the scored window, per thruster and per Hill axis.
pub fn delta_v_split(
    fig_dir: &Path,
    case: &ReportCase,
    run: &CaseRun,
) -> Result<FigureEntry, ReportError> {
    let range = scored_range(run);
    let ts = &run.series;
    let cumulative = |v: &[f64]| -> Vec<(f64, f64)> {
        let mut acc = 0.0;
        let mut out = vec![(range.0 / DAY_S, 0.0)];
        for (t, d) in ts.t_s.iter().zip(v) {
            if *t < range.0 || *t >= range.1 {
                continue;
            }
            acc += d;
            out.push(((t + ts.period_s()).min(range.1) / DAY_S, acc));
        }
        out
    };
    let mut per_thruster = panel("(a) Δv of each thruster", "Δv (m/s)", range);
    for i in 0..4 {
        per_thruster.curves.push(Curve::new(
            format!("thruster {}", i + 1),
            i,
            cumulative(&ts.dv_thruster_m_s[i]),
        ));
    }
    let mut hill = panel(
        "(b) Δv of the net thrust along each Hill axis",
        "Δv (m/s)",
        range,
    );
    for (i, axis) in ["h1 radial", "h2 along-track", "h3 cross-track"]
        .iter()
        .enumerate()
    {
        hill.curves
            .push(Curve::new(*axis, i, cumulative(&ts.dv_hill_m_s[i])));
    }
    let dv = &run.summary.metrics.delta_v_m_s;
    let file = format!("fig4_{}.svg", file_stem(&case.name));
    plot::render(
        &fig_dir.join(&file),
        &format!("Fig. 4: accumulation of Δv, {}", case.name),
        &[per_thruster, hill],
        1,
        plot::PANEL_HEIGHT_PX + 60,
    )?;
    Ok(FigureEntry {
        heading: format!("Fig. 4: accumulation of Δv, `{}`", case.name),
        file,
        caption: format!(
            "The paper's Fig. 4. Case `{}` ({}): Δv accumulated over the scored window, (a) by \
             each thruster, Σ f (t_off − t_on)/m, and (b) by the net thrust resolved in the \
             Hill frame at the nominal attitude, ∫ |f_net,h_j|/m dt. Over the {} scored days: \
             {:.2} m/s in all ({:.2} m/s per year), {:.2} / {:.2} / {:.2} m/s along h1 / h2 / \
             h3.",
            case.name,
            case.description,
            plain(run.summary.days_scored),
            dv.total,
            dv.total_per_year,
            dv.hill_net[0],
            dv.hill_net[1],
            dv.hill_net[2]
        ),
    })
}

/// The Δv accumulation of every finished case on one figure.
pub fn delta_v_all(
    fig_dir: &Path,
    done: &[(&ReportCase, &CaseRun)],
) -> Result<FigureEntry, ReportError> {
    let end_s = done
        .iter()
        .map(|(_, r)| r.simulated_s())
        .fold(0.0, f64::max);
    let mut p = panel(
        "Cumulative Δv since the start of the run",
        "Δv (m/s)",
        (0.0, end_s),
    );
    let windows: Vec<(f64, f64)> = done
        .iter()
        .map(|(_, r)| (r.scored_start_s(), r.simulated_s()))
        .collect();
    let shared = windows.windows(2).all(|w| w[0] == w[1]);
    let scored_text = if shared && windows[0].1 > windows[0].0 {
        p.shade = Some((
            (windows[0].0 / DAY_S, windows[0].1 / DAY_S),
            "scored window".into(),
        ));
        "Shaded: the scored window."
    } else {
        p.marks = windows.iter().map(|w| w.0 / DAY_S).collect();
        p.mark_label = "scored-window start".into();
        "Dashed grey: the start of each case's scored window."
    };
    for (i, (case, run)) in done.iter().enumerate() {
        p.curves.push(Curve::new(
            case.name.clone(),
            i,
            samples(&run.series.t_s, &run.series.dv_cum_m_s, 1.0, (0.0, end_s)),
        ));
    }
    let file = "delta_v_all.svg".to_string();
    plot::render(
        &fig_dir.join(&file),
        "Δv accumulation, all finished cases",
        &[p],
        1,
        (60 + 22 * done.len() as u32).max(plot::PANEL_HEIGHT_PX + 100),
    )?;
    Ok(FigureEntry {
        heading: "Δv accumulation of every case".into(),
        file,
        caption: format!(
            "Δv delivered by all thrusters since the start of the run (m/s), at the start of \
             each control period, for every finished case; the rise over the scored window, \
             scaled to a year, is the total Δv per year of the tables. {scored_text}"
        ),
    })
}

/// The navigation figure of a run with an estimator: the estimate's error on the truth per
/// Hill axis with its ±3σ band, and per body axis of the attitude, over the scored window
/// (`None` for exact knowledge).
pub fn navigation(
    fig_dir: &Path,
    case: &ReportCase,
    run: &CaseRun,
) -> Result<Option<FigureEntry>, ReportError> {
    let nav = &run.summary.navigation;
    if nav.estimator == "perfect" {
        return Ok(None);
    }
    let range = scored_range(run);
    let ts = &run.series;
    let band = |err: &[f64], sigma: &[f64], scale: f64| -> Vec<(f64, f64, f64)> {
        ts.t_s
            .iter()
            .zip(err.iter().zip(sigma))
            .filter(|(t, _)| **t >= range.0 && **t <= range.1)
            .map(|(t, (_, s))| (t / DAY_S, -3.0 * s * scale, 3.0 * s * scale))
            .collect()
    };
    let axes = ["radial", "along-track", "cross-track"];
    let mut panels = Vec::new();
    for (j, axis) in axes.iter().enumerate() {
        let mut p = panel(
            &format!(
                "({}) {axis} position error of the estimate",
                ["a", "b", "c"][j]
            ),
            "estimate − truth (m)",
            range,
        );
        let mut c = Curve::new(
            "error",
            j,
            samples(&ts.t_s, &ts.est_err_dr_h_m[j], 1.0, range),
        );
        c.band = band(&ts.est_err_dr_h_m[j], &ts.est_sigma_dr_h_m[j], 1.0);
        c.band_label = "±3σ of the estimator".into();
        p.curves.push(c);
        panels.push(p);
    }
    let deg = 1.0_f64.to_degrees();
    let mut att = panel(
        "(d) attitude error of the estimate",
        "estimate − truth (deg)",
        range,
    );
    for j in 0..3 {
        let mut c = Curve::new(
            format!("p{}", j + 1),
            j,
            samples(&ts.t_s, &ts.est_err_att_rad[j], deg, range),
        );
        if j == 2 {
            c.band = band(&ts.est_err_att_rad[j], &ts.est_sigma_att_rad[j], deg);
            c.band_label = "±3σ about p3".into();
        }
        att.curves.push(c);
    }
    panels.push(att);
    let file = format!("navigation_{}.svg", file_stem(&case.name));
    plot::render(
        &fig_dir.join(&file),
        &format!("Navigation: the estimate against the truth, {}", case.name),
        &panels,
        2,
        plot::PANEL_HEIGHT_PX,
    )?;
    let nees = match (nav.nees_mean, nav.nees_interval) {
        (Some(m), Some([lo, hi])) => format!(
            " Mean NEES of the orbit block {m:.2} (a consistent filter: {lo:.2} to {hi:.2})."
        ),
        _ => String::new(),
    };
    Ok(Some(FigureEntry {
        heading: format!("Navigation of `{}`", case.name),
        file,
        caption: format!(
            "Case `{}`, estimator `{}`: the error of the state the controller planned from \
             against the truth at each control step of the scored window, per Hill axis with \
             the estimator's ±3σ band, and the attitude error per body axis. RMS position \
             error {:.1} / {:.1} / {:.1} m (radial / along / cross), {} of {} fixes rejected \
             by the gate.{nees}",
            case.name,
            nav.estimator,
            nav.position_error_rms_m[0],
            nav.position_error_rms_m[1],
            nav.position_error_rms_m[2],
            nav.outliers_rejected,
            nav.fixes
        ),
    }))
}

/// The figures of a run flown from the ground (none when the satellite planned on board):
/// longitude and latitude against the window over the whole run with the upload instants
/// marked, and the orbit determination's error at each contact with its ±3σ.
pub fn ground(
    fig_dir: &Path,
    case: &ReportCase,
    run: &CaseRun,
) -> Result<Vec<FigureEntry>, ReportError> {
    let (Some(contacts), Some(g)) = (&run.contacts, &run.summary.ground) else {
        return Ok(Vec::new());
    };
    let stem = file_stem(&case.name);
    let range = (0.0, run.simulated_s());
    let mut panels = overview_panels(run, range);
    panels.truncate(2);
    let uploads: Vec<f64> = contacts
        .iter()
        .filter(|c| c.uploaded == 1)
        .map(|c| c.day)
        .collect();
    let missed: Vec<f64> = contacts
        .iter()
        .filter(|c| c.uploaded == 0)
        .map(|c| c.day)
        .collect();
    for (p, title) in panels
        .iter_mut()
        .zip(["(a) Latitude", "(b) Longitude relative to the station"])
    {
        p.title = title.into();
        p.marks = uploads.clone();
        p.mark_label = "upload".into();
        if !missed.is_empty() {
            let level = p.limits.first().copied().unwrap_or(0.0);
            p.curves.push(
                Curve::new(
                    "missed contact",
                    3,
                    missed.iter().map(|d| (*d, level)).collect(),
                )
                .styled(plot::Style::Points),
            );
        }
        p.shade = (run.scored_s() > 0.0).then(|| {
            (
                (run.scored_start_s() / DAY_S, run.simulated_s() / DAY_S),
                "scored window".to_string(),
            )
        });
    }
    let windows_file = format!("ground_windows_{stem}.svg");
    plot::render(
        &fig_dir.join(&windows_file),
        &format!(
            "Flown from the ground: the station window and the uploads, {}",
            case.name
        ),
        &panels,
        1,
        plot::PANEL_HEIGHT_PX,
    )?;
    let solved: Vec<_> = contacts.iter().filter(|c| c.od == 1).collect();
    let mut od_panels = Vec::new();
    let axes = ["radial", "along-track", "cross-track"];
    for (j, axis) in axes.iter().enumerate() {
        let mut p = panel(
            &format!("({}) {axis}", ["a", "b", "c"][j]),
            "determined − true position (m)",
            range,
        );
        let pick = |c: &&geokeep_sim::ground::ContactRecord| -> (f64, f64) {
            match j {
                0 => (c.error_radial_m, c.sigma_radial_m),
                1 => (c.error_along_m, c.sigma_along_m),
                _ => (c.error_cross_m, c.sigma_cross_m),
            }
        };
        let mut curve = Curve::new(
            "error at the contact",
            j,
            solved.iter().map(|c| (c.day, pick(c).0)).collect(),
        )
        .styled(plot::Style::Points);
        curve.band = solved
            .iter()
            .map(|c| (c.day, -3.0 * pick(c).1, 3.0 * pick(c).1))
            .collect();
        curve.band_label = "±3σ of the determination".into();
        p.curves.push(curve);
        od_panels.push(p);
    }
    let od_file = format!("ground_od_{stem}.svg");
    plot::render(
        &fig_dir.join(&od_file),
        &format!("Orbit determination at each contact, {}", case.name),
        &od_panels,
        1,
        plot::PANEL_HEIGHT_PX,
    )?;
    let nees = match (g.od_nees_mean, g.od_nees_interval) {
        (Some(m), Some([lo, hi])) => {
            format!(" Mean NEES {m:.2} (a consistent determination: {lo:.2} to {hi:.2}).")
        }
        _ => String::new(),
    };
    Ok(vec![
        FigureEntry {
            heading: format!("Flown from the ground: `{}`", case.name),
            file: windows_file,
            caption: format!(
                "Case `{}`: latitude and station-relative longitude (deg) on the truth over the \
                 whole run, samples with the range in each period, against the window; dashed \
                 vertical lines at the {} uploads ({} contacts missed), longest open-loop span \
                 {:.0} h. First day outside the station window: {}; outside {:.3} % of the \
                 scored time.",
                case.name,
                g.uploads,
                g.missed_uploads,
                g.longest_open_loop_h,
                g.first_day_outside_window
                    .map_or("never".to_string(), |d| format!("{d:.2}")),
                100.0 * run.summary.metrics.station_keeping.time_outside_fraction
            ),
        },
        FigureEntry {
            heading: format!("Orbit determination of `{}`", case.name),
            file: od_file,
            caption: format!(
                "Case `{}`, `ground.od = \"{}\"`: the determined position minus the truth at each \
                 of the {} contacts with an arc, per axis of the true orbit, with the \
                 determination's own ±3σ. RMS {:.2} / {:.2} / {:.2} m, largest {:.2} / {:.2} / \
                 {:.2} m (radial / along / cross).{nees}",
                case.name,
                g.od,
                g.od_solutions,
                g.od_position_error_rms_m[0],
                g.od_position_error_rms_m[1],
                g.od_position_error_rms_m[2],
                g.od_position_error_max_m[0],
                g.od_position_error_max_m[1],
                g.od_position_error_max_m[2],
            ),
        },
    ])
}

//! The fleet report's figures: the relative motion of every satellite in the box over the
//! scored span, and the closest pair's distance over the run against the minimum separation.

use super::read::FleetFiles;
use crate::plot::{self, Curve, Panel, Style};
use crate::run::figures::FigureEntry;
use crate::run::tables::{plain, sig};
use crate::ReportError;
use geokeep_experiments::fleet::Strategy;
use geokeep_model::constants::{geo_radius, DAY_S};
use std::path::Path;

/// File of the relative-motion figure under `figures/`.
pub const RELATIVE_MOTION_FILE: &str = "fleet-relative-motion.svg";
/// File of the closest-pair figure under `figures/`.
pub const CLOSEST_PAIR_FILE: &str = "fleet-closest-pair.svg";
/// Bins over the run that the distances are thinned to before drawing: each bin keeps its
/// lowest and its highest sample ([`plot::envelope`]), so no minimum is lost.
pub(super) const DISTANCE_BINS: usize = 2000;
/// Height of a relative-motion panel (px).
const MOTION_PANEL_PX: u32 = 420;

/// A time (s) as days, to three decimals.
pub(super) fn day(t_s: f64) -> String {
    plain((t_s / DAY_S * 1e3).round() / 1e3)
}

/// The half-width of the box in the along-track and cross-track directions (m): `r̄ tan(box)`.
pub fn box_half_width_m(box_deg: f64) -> f64 {
    geo_radius() * box_deg.to_radians().tan()
}

/// The relative motion of every satellite over the scored span: (a) along-track and (b)
/// cross-track against radial offset from the slot's centre (km), one colour per satellite,
/// with the box's half-width as dashed window lines.
pub fn relative_motion(fig_dir: &Path, files: &FleetFiles) -> Result<FigureEntry, ReportError> {
    let fleet = files.fleet();
    let range = files.scored_range_s();
    let half_km = box_half_width_m(fleet.box_deg) / 1e3;
    // Each satellite's offsets (km) at the control samples of the scored span.
    let tracks: Vec<(&str, [Vec<f64>; 3])> = files
        .satellites
        .iter()
        .map(|(name, ts)| {
            let axis = |i: usize| -> Vec<f64> {
                ts.t_s
                    .iter()
                    .zip(&ts.dr_h_m[i])
                    .filter(|(t, _)| **t >= range.0 && **t <= range.1)
                    .map(|(_, v)| v / 1e3)
                    .collect()
            };
            (name.as_str(), [axis(0), axis(1), axis(2)])
        })
        .collect();
    let radial = plot::padded_range(
        tracks
            .iter()
            .flat_map(|(_, t)| t[0].iter().copied())
            .chain([0.0]),
    );
    let mut panels = Vec::new();
    for (letter, axis, name) in [("a", 1, "along-track"), ("b", 2, "cross-track")] {
        let mut p = Panel::new(
            &format!("({letter}) {name} against radial offset from the slot's centre"),
            "radial offset δr_h1 (km)",
            &format!("{name} offset δr_h{} (km)", axis + 1),
            radial,
        );
        for (j, (sat, t)) in tracks.iter().enumerate() {
            let points = t[0].iter().copied().zip(t[axis].iter().copied()).collect();
            p.curves.push(Curve::new(*sat, j, points));
        }
        p.limits = vec![half_km, -half_km];
        p.limit_label = format!("±{}° box (±{} km)", plain(fleet.box_deg), sig(half_km, 3));
        panels.push(p);
    }
    let heading = "Relative motion in the slot".to_string();
    let ei = if fleet.strategy == Strategy::EiSeparation.as_str() && files.satellites.len() > 1 {
        " With `ei-separation`, each satellite follows its own relative orbit about the slot's \
         centre (parallel relative eccentricity and inclination vectors: an ellipse in the \
         radial/cross-track plane), so that the satellites stay apart radially and across \
         the track where their along-track positions meet."
    } else {
        ""
    };
    plot::render(
        &fig_dir.join(RELATIVE_MOTION_FILE),
        &format!(
            "Relative motion of {} in the box, scored span",
            super::satellites_text(files.satellites.len())
        ),
        &panels,
        1,
        MOTION_PANEL_PX,
    )?;
    Ok(FigureEntry {
        heading,
        file: RELATIVE_MOTION_FILE.into(),
        caption: format!(
            "Each satellite's offset from the slot's centre in the Hill frame (radial δr_h1, \
             along-track δr_h2, cross-track δr_h3; km), at the start of each control period of \
             the scored span, days {} to {}: (a) along-track and (b) cross-track against \
             radial, one colour per satellite. Dashed red: the shared box, ±{}° in longitude \
             and latitude, ±{} km at the geostationary radius (r̄ tan {}°).{ei}",
            day(range.0),
            day(range.1),
            plain(fleet.box_deg),
            sig(half_km, 3),
            plain(fleet.box_deg)
        ),
    })
}

/// `(day, km)` of a distance series (m) over the run, thinned to [`DISTANCE_BINS`] bins that
/// each keep their lowest and highest sample.
pub(super) fn distance_points(t_s: &[f64], d_m: &[f64], end_day: f64) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = t_s
        .iter()
        .zip(d_m)
        .map(|(t, d)| (t / DAY_S, d / 1e3))
        .collect();
    plot::envelope(&points, (0.0, end_day), DISTANCE_BINS)
}

/// The closest pair's distance over the run against the minimum separation, with the
/// smallest distance over all pairs when there are several (`None` for a fleet of one).
pub fn closest_pair(
    fig_dir: &Path,
    files: &FleetFiles,
) -> Result<Option<FigureEntry>, ReportError> {
    let fleet = files.fleet();
    let d = &files.distances;
    if d.pairs == 0 {
        return Ok(None);
    }
    let end_day = files.simulated_s() / DAY_S;
    let [a, b] = &fleet.closest_approach_pair;
    // The closest pair is known when the scored span has a sample.
    let known = !d.closest_pair_m.is_empty();
    let pair = format!("{a} – {b}");
    let mut p = Panel::new(
        "Distance between satellites on the truth",
        "time (days from the start of the run)",
        "distance (km)",
        (0.0, end_day),
    );
    if known {
        p.curves.push(Curve::new(
            pair.clone(),
            0,
            distance_points(&d.t_s, &d.closest_pair_m, end_day),
        ));
    }
    // Over the pair, so that another pair's approach is never hidden behind it.
    if d.pairs > 1 || !known {
        p.curves.push(Curve::new(
            "closest of all pairs",
            1,
            distance_points(&d.t_s, &d.fleet_min_m, end_day),
        ));
    }
    if fleet.closest_approach_km.is_finite() {
        let t_day = fleet.closest_approach_t_s / DAY_S;
        p.curves.push(
            Curve::new(
                "closest approach (scored)",
                3,
                vec![(t_day, fleet.closest_approach_km)],
            )
            .styled(Style::Points)
            .labelled(vec![format!("{} km", sig(fleet.closest_approach_km, 4))]),
        );
    }
    p.limits = vec![fleet.min_separation_km];
    p.limit_label = format!("minimum separation {} km", plain(fleet.min_separation_km));
    let (s0, s1) = files.scored_range_s();
    let scored_text = if files.summary.days_scored > 0.0 {
        p.shade = Some(((s0 / DAY_S, s1 / DAY_S), "scored span".into()));
        format!(" Shaded: the scored span, from day {}.", day(s0))
    } else {
        String::new()
    };
    let (heading, title, first) = if known {
        (
            format!("Closest pair: `{a}` and `{b}`"),
            format!("Closest pair {pair}: distance over the run"),
            format!(
                "The distance between `{a}` and `{b}` (km), the pair of the scored span's \
                 closest approach,"
            ),
        )
    } else {
        (
            "Distances between the satellites".to_string(),
            "Distances between the satellites over the run".to_string(),
            "The smallest distance between the satellites (km; no scored sample, so no \
             closest approach),"
                .to_string(),
        )
    };
    plot::render(
        &fig_dir.join(CLOSEST_PAIR_FILE),
        &title,
        &[p],
        1,
        plot::PANEL_HEIGHT_PX + 100,
    )?;
    let others = match (known, d.pairs) {
        (true, 1) => " With one pair, its distance is the fleet's smallest.".to_string(),
        (true, n) => format!(
            " Over it, the smallest distance over all {n} pairs at each sample, so that no \
             other pair's approach is hidden."
        ),
        (false, _) => String::new(),
    };
    let closest = if fleet.closest_approach_km.is_finite() {
        format!(
            " Closest approach {} km on day {:.3};",
            sig(fleet.closest_approach_km, 4),
            fleet.closest_approach_t_s / DAY_S
        )
    } else {
        String::new()
    };
    Ok(Some(FigureEntry {
        heading,
        file: CLOSEST_PAIR_FILE.into(),
        caption: format!(
            "{first} on the truth every {} s over the whole run; drawn as the lowest and \
             highest distance of each of {DISTANCE_BINS} equal bins, so every minimum is kept.\
             {others} Dashed red: the minimum separation, {} km.{scored_text}{closest} {} s of \
             the scored span with a pair below the minimum separation.",
            plain(fleet.sample_s),
            plain(fleet.min_separation_km),
            plain(fleet.time_below_min_separation_s)
        ),
    }))
}

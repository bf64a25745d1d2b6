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

/// The day the relative-motion figure draws (s): one day centred on the scored closest
/// approach, kept inside the run, or the last day of the scored span when there is none. A
/// day is the period of the relative motion; a year of daily loops drawn over each other
/// hides every satellite but the last drawn (each satellite's own report has its year).
pub(super) fn motion_window_s(files: &FleetFiles) -> (f64, f64) {
    let fleet = files.fleet();
    let end = files.simulated_s();
    let (t0, t1) = if fleet.closest_approach_km.is_finite() {
        let t = fleet.closest_approach_t_s;
        (t - DAY_S / 2.0, t + DAY_S / 2.0)
    } else {
        (files.scored_range_s().1 - DAY_S, files.scored_range_s().1)
    };
    // Slide the day inside [0, end] (a run shorter than a day is drawn whole).
    let shift = (-t0).max(0.0) - (t1 - end).max(0.0);
    ((t0 + shift).max(0.0), (t1 + shift).min(end))
}

/// The relative motion of every satellite over one day ([`motion_window_s`]): (a)
/// along-track and (b) cross-track against radial offset from the slot's centre (km), one
/// colour per satellite, the closest pair marked at the control sample nearest the closest
/// approach, with the box's half-width as dashed window lines.
pub fn relative_motion(fig_dir: &Path, files: &FleetFiles) -> Result<FigureEntry, ReportError> {
    let fleet = files.fleet();
    let range = motion_window_s(files);
    let half_km = box_half_width_m(fleet.box_deg) / 1e3;
    let closest = fleet.closest_approach_km.is_finite();
    // Each satellite's offsets (km) at the control samples of the day, and the one nearest
    // the closest approach.
    let tracks: Vec<Track<'_>> = files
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
            let marked = (closest && fleet.closest_approach_pair.iter().any(|p| p == name))
                .then(|| {
                    let k = nearest_index(&ts.t_s, fleet.closest_approach_t_s)?;
                    Some([0, 1, 2].map(|i| ts.dr_h_m[i][k] / 1e3))
                })
                .flatten();
            (name.as_str(), [axis(0), axis(1), axis(2)], marked)
        })
        .collect();
    let radial = plot::padded_range(
        tracks
            .iter()
            .flat_map(|(_, t, _)| t[0].iter().copied())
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
        for (j, (sat, t, _)) in tracks.iter().enumerate() {
            let points = t[0].iter().copied().zip(t[axis].iter().copied()).collect();
            p.curves.push(Curve::new(*sat, j, points));
        }
        let (names, points): (Vec<String>, Vec<(f64, f64)>) = tracks
            .iter()
            .filter_map(|(sat, _, m)| m.map(|m| (sat.to_string(), (m[0], m[axis]))))
            .unzip();
        if !points.is_empty() {
            p.curves.push(
                Curve::new("closest pair (nearest sample)", tracks.len(), points)
                    .styled(Style::Points)
                    .labelled(names),
            );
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
         the track where their along-track positions meet; the whole fleet drifts together \
         inside the box as one satellite alone does."
    } else {
        ""
    };
    let which = if closest {
        format!(
            "the day centred on the scored closest approach ({} km between `{}` and `{}` on \
             day {}; the pair is marked at the control sample nearest it)",
            sig(fleet.closest_approach_km, 4),
            fleet.closest_approach_pair[0],
            fleet.closest_approach_pair[1],
            day(fleet.closest_approach_t_s)
        )
    } else {
        "the last day of the scored span".to_string()
    };
    plot::render(
        &fig_dir.join(RELATIVE_MOTION_FILE),
        &format!(
            "Relative motion of {} in the box, days {} to {}",
            super::satellites_text(files.satellites.len()),
            day(range.0),
            day(range.1)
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
             along-track δr_h2, cross-track δr_h3; km) at the start of each control period \
             over one day, {which}, days {} to {}: (a) along-track and (b) cross-track \
             against radial, one colour per satellite. A day is the period of the relative \
             motion; each satellite's report draws its whole run. Dashed red: the shared box, \
             ±{}° in longitude and latitude, ±{} km at the geostationary radius (r̄ tan {}°).\
             {ei}",
            day(range.0),
            day(range.1),
            plain(fleet.box_deg),
            sig(half_km, 3),
            plain(fleet.box_deg)
        ),
    })
}

/// A satellite's name, its offsets (km) over the drawn day on each Hill axis, and its offset
/// at the sample nearest the closest approach when it is one of the closest pair.
type Track<'a> = (&'a str, [Vec<f64>; 3], Option<[f64; 3]>);

/// The index of the sample of `t_s` (sorted) nearest `t`.
fn nearest_index(t_s: &[f64], t: f64) -> Option<usize> {
    (0..t_s.len()).min_by(|&a, &b| (t_s[a] - t).abs().total_cmp(&(t_s[b] - t).abs()))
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

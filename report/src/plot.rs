//! SVG plotting primitives: stacked panels of curves, bands and scatter points drawn with
//! `plotters`' SVG backend. The report assembles its figures from these; this module knows
//! nothing of runs or reports.
//!
//! This module is the display edge: panel data are already in display units (days, degrees,
//! kilometres, millinewtons). Text is written as SVG `<text>` elements and laid out with
//! `plotters`' built-in size estimate, so no font files or C libraries are needed.
//!
//! Series with more samples than the plot has pixel columns are reduced to a min/max envelope
//! per column ([`envelope`]): every extreme survives, and a year of hourly data stays a small
//! file. Legends wrap long names rather than cut them ([`legend`]).

mod legend;

use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// A figure could not be drawn or written.
#[derive(Debug, Error)]
pub enum PlotError {
    /// Drawing failed.
    #[error("{}: drawing failed: {message}", .path.display())]
    Draw {
        /// The figure's file.
        path: PathBuf,
        /// The drawing error.
        message: String,
    },
    /// Writing the file failed.
    #[error(transparent)]
    Write(#[from] geokeep_experiments::atomic::WriteError),
}

/// Width of one panel, its legend column included (px).
pub const PANEL_WIDTH_PX: u32 = 1200;
/// Usual height of one panel (px); a panel whose legend needs more is drawn taller.
pub const PANEL_HEIGHT_PX: u32 = 300;
/// Height of the figure title band (px).
const TITLE_HEIGHT_PX: u32 = 44;

/// Series colours (colour-blind-safe order), and the colours of window lines and shading.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(23, 190, 207),
];
const LIMIT_COLOUR: RGBColor = RGBColor(214, 39, 40);
const SHADE_COLOUR: RGBColor = RGBColor(120, 160, 220);
const SHADE_ALPHA: f64 = 0.15;
const BAND_ALPHA: f64 = 0.3;
const MARK_COLOUR: RGBColor = RGBColor(90, 90, 90);
const FONT: &str = "sans-serif";

/// How a curve's samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Style {
    /// A solid line through the samples.
    #[default]
    Line,
    /// A marker at each sample (a scatter), no line.
    Points,
    /// A solid line with a marker at each sample.
    LineAndPoints,
    /// A dashed line with a ring around each sample (e.g. a front through points that
    /// another curve draws).
    DashedRings,
    /// A dashed line alone (e.g. a fit through the samples of another curve).
    Dashed,
}

/// One curve of a panel, in display units.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Legend text.
    pub label: String,
    /// Index into [`PALETTE`] (taken modulo its length).
    pub colour: usize,
    /// The samples `(x, y)`, sorted by `x`; non-finite samples are skipped. A path in another
    /// order (a trajectory, `y` against a position `x`) is drawn in its order, each run of
    /// consecutive samples in one pixel column reduced to its lowest and highest ([`envelope`]).
    pub points: Vec<(f64, f64)>,
    /// An optional band `(x, low, high)` drawn shaded behind the curve in its colour: the
    /// range the quantity covered around each sample (e.g. its extremes within each control
    /// period), so that excursions between samples are seen. Sorted by `x`.
    pub band: Vec<(f64, f64, f64)>,
    /// Legend text of the band (empty: no legend entry).
    pub band_label: String,
    /// How the samples are drawn.
    pub style: Style,
    /// Text written beside each sample, by index into `points` (missing or empty: none).
    pub point_labels: Vec<String>,
}

impl Curve {
    /// A curve without a band.
    pub fn new(label: impl Into<String>, colour: usize, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            colour,
            points,
            band: Vec::new(),
            band_label: String::new(),
            style: Style::Line,
            point_labels: Vec::new(),
        }
    }

    /// The same curve drawn in `style`.
    pub fn styled(mut self, style: Style) -> Self {
        self.style = style;
        self
    }

    /// The same curve with a text beside each sample.
    pub fn labelled(mut self, labels: Vec<String>) -> Self {
        self.point_labels = labels;
        self
    }
}

/// One panel: axes, curves and the marks drawn behind them.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// Label of the horizontal axis, with its unit.
    pub x_label: String,
    /// Label of the vertical axis, with its unit.
    pub y_label: String,
    /// The horizontal range shown; samples outside it are not drawn.
    pub x_range: (f64, f64),
    /// The curves.
    pub curves: Vec<Curve>,
    /// Levels of horizontal dashed window lines (all in the legend as `limit_label`).
    pub limits: Vec<f64>,
    /// Legend text of the window lines.
    pub limit_label: String,
    /// A shaded horizontal span (the scored window), with its legend text.
    pub shade: Option<((f64, f64), String)>,
    /// Positions of vertical dashed marks (e.g. scored-window starts that differ by case).
    pub marks: Vec<f64>,
    /// Legend text of the vertical marks.
    pub mark_label: String,
}

impl Panel {
    /// An empty panel over `x_range`.
    pub fn new(title: &str, x_label: &str, y_label: &str, x_range: (f64, f64)) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range,
            curves: Vec::new(),
            limits: Vec::new(),
            limit_label: String::new(),
            shade: None,
            marks: Vec::new(),
            mark_label: String::new(),
        }
    }
}

/// Holds the value of each sample until the next one (a zero-order hold): samples
/// `(x_k, y_k)` become `(x_k, y_k), (x_k + width, y_k)`, with `width` the hold length.
pub fn step_points(points: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * points.len());
    for (k, &(x, y)) in points.iter().enumerate() {
        let end = points.get(k + 1).map_or(x + width, |p| p.0.min(x + width));
        out.push((x, y));
        out.push((end, y));
    }
    out
}

/// The exponent `p` of the power law `y ∝ x^p` fitted by least squares to `ln y` against
/// `ln x`; `None` unless at least two points with positive, finite coordinates and distinct
/// `x` remain (the others are left out).
pub fn power_law_exponent(points: &[(f64, f64)]) -> Option<f64> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|&&(x, y)| x > 0.0 && y > 0.0 && x.is_finite() && y.is_finite())
        .map(|&(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = logs.len() as f64;
    let mx = logs.iter().map(|q| q.0).sum::<f64>() / n;
    let my = logs.iter().map(|q| q.1).sum::<f64>() / n;
    let sxx: f64 = logs.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    let sxy: f64 = logs.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    (logs.len() >= 2 && sxx > 0.0).then(|| sxy / sxx)
}

/// The samples of `points` inside `[x0, x1]` with finite values, reduced to at most two per
/// bin when there are more than `2 * bins`: `bins` equal bins over `[x0, x1]` each keep their
/// lowest and highest sample, in the order they occur.
pub fn envelope(points: &[(f64, f64)], (x0, x1): (f64, f64), bins: usize) -> Vec<(f64, f64)> {
    let inside: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|&(x, y)| x.is_finite() && y.is_finite() && x >= x0 && x <= x1)
        .collect();
    let bins = bins.max(1);
    if inside.len() <= 2 * bins || x1 <= x0 {
        return inside;
    }
    let bin_of = |x: f64| (((x - x0) / (x1 - x0) * bins as f64) as usize).min(bins - 1);
    let mut out = Vec::with_capacity(2 * bins);
    let mut start = 0;
    while start < inside.len() {
        let bin = bin_of(inside[start].0);
        let mut end = start + 1;
        while end < inside.len() && bin_of(inside[end].0) == bin {
            end += 1;
        }
        let chunk = &inside[start..end];
        let (mut lo, mut hi) = (0, 0);
        for (i, p) in chunk.iter().enumerate() {
            if p.1 < chunk[lo].1 {
                lo = i;
            }
            if p.1 > chunk[hi].1 {
                hi = i;
            }
        }
        let (a, b) = (lo.min(hi), lo.max(hi));
        out.push(chunk[a]);
        if b != a {
            out.push(chunk[b]);
        }
        start = end;
    }
    out
}

/// The outline of a band `(x, low, high)` inside `[x0, x1]` as a polygon: the upper edge left
/// to right, then the lower edge back. With more samples than `bins` pixel columns, each
/// column keeps the lowest low and the highest high of its samples, so no extreme is lost.
pub fn band_polygon(
    band: &[(f64, f64, f64)],
    (x0, x1): (f64, f64),
    bins: usize,
) -> Vec<(f64, f64)> {
    let inside: Vec<(f64, f64, f64)> = band
        .iter()
        .copied()
        .filter(|&(x, lo, hi)| {
            x.is_finite() && lo.is_finite() && hi.is_finite() && x >= x0 && x <= x1
        })
        .collect();
    let bins = bins.max(1);
    let reduced: Vec<(f64, f64, f64)> = if inside.len() <= bins || x1 <= x0 {
        inside
    } else {
        let bin_of = |x: f64| (((x - x0) / (x1 - x0) * bins as f64) as usize).min(bins - 1);
        let mut out: Vec<(f64, f64, f64)> = Vec::with_capacity(bins);
        let mut last_bin = usize::MAX;
        for (x, lo, hi) in inside {
            let b = bin_of(x);
            match out.last_mut() {
                Some(o) if b == last_bin => {
                    o.1 = o.1.min(lo);
                    o.2 = o.2.max(hi);
                }
                _ => out.push((x, lo, hi)),
            }
            last_bin = b;
        }
        out
    };
    let mut polygon: Vec<(f64, f64)> = reduced.iter().map(|b| (b.0, b.2)).collect();
    polygon.extend(reduced.iter().rev().map(|b| (b.0, b.1)));
    polygon
}

/// A range covering the finite `values` with a 5 % margin on each side, never empty: the
/// horizontal range of a scatter.
pub fn padded_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    y_range(values)
}

/// A vertical range covering `values` with a 5 % margin, never empty.
fn y_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        (0.05 * lo.abs()).max(1e-6)
    };
    (lo - pad, hi + pad)
}

/// Tick-label text: at most the decimals that ticks `span / 6` apart need, trailing zeros
/// dropped (so 0, 0.005, 0.01 rather than 0.0000, 0.0050, 0.0100).
fn tick_label(value: f64, span: f64) -> String {
    let step = span / 6.0;
    if !(1e-6..1e6).contains(&step) {
        return format!("{value:.2e}");
    }
    let decimals = (1.0 - step.log10().floor()).clamp(0.0, 7.0) as usize;
    let mut s = format!("{value:.decimals$}");
    if s.contains('.') {
        s.truncate(s.trim_end_matches('0').trim_end_matches('.').len());
    }
    // No "-0" at zero.
    if s == "-0" {
        s.remove(0);
    }
    s
}

/// Draws `panels` (filled row by row into `columns` columns, each `panel_height_px` high, or
/// as high as the longest legend needs when that is more) under `title` into the SVG file
/// `path`, written atomically. Returns the file's size in bytes.
pub fn render(
    path: &Path,
    title: &str,
    panels: &[Panel],
    columns: usize,
    panel_height_px: u32,
) -> Result<usize, PlotError> {
    let columns = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(columns).max(1);
    let legend_px = panels
        .iter()
        .map(|p| legend::height_px(&legend::entries(p, x_bounds(p))))
        .max()
        .unwrap_or(0);
    let panel_height_px = panel_height_px.max(legend_px);
    let size = (
        PANEL_WIDTH_PX * columns as u32,
        TITLE_HEIGHT_PX + panel_height_px * rows as u32,
    );
    let plot_err = |e: &dyn std::fmt::Display| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&e))?;
        let body = root
            .titled(title, (FONT, 26).into_font().style(FontStyle::Bold))
            .map_err(|e| plot_err(&e))?;
        for (area, panel) in body.split_evenly((rows, columns)).iter().zip(panels) {
            draw_panel(area, panel).map_err(|e| plot_err(&e))?;
        }
        root.present().map_err(|e| plot_err(&e))?;
    }
    geokeep_experiments::atomic::write_bytes(path, svg.as_bytes())?;
    Ok(svg.len())
}

/// Radius of a sample marker (px).
const POINT_RADIUS: i32 = 4;
/// Radius of a ring around a sample (px).
const RING_RADIUS: i32 = 8;

/// The chart of one panel: `f64` data coordinates on both axes.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A drawing result on backend `DB`.
type Drawn<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

/// What is drawn of a panel: its data ranges and the pixel columns of its plot.
#[derive(Debug, Clone, Copy)]
struct Frame {
    x: (f64, f64),
    y: (f64, f64),
    bins: usize,
}

impl Frame {
    fn in_x(&self, p: &(f64, f64)) -> bool {
        p.0 >= self.x.0 && p.0 <= self.x.1
    }
}

/// The horizontal range drawn: the panel's, or one unit from its start when it is empty.
fn x_bounds(panel: &Panel) -> (f64, f64) {
    if panel.x_range.1 > panel.x_range.0 {
        panel.x_range
    } else {
        (panel.x_range.0, panel.x_range.0 + 1.0)
    }
}

/// The vertical range drawn: every sample, band and window line inside `(x0, x1)`.
fn y_bounds(panel: &Panel, (x0, x1): (f64, f64)) -> (f64, f64) {
    let inside = |x: f64| x >= x0 && x <= x1;
    y_range(
        panel
            .curves
            .iter()
            .flat_map(|c| c.points.iter().filter(|p| inside(p.0)).map(|p| p.1))
            .chain(panel.curves.iter().flat_map(|c| {
                c.band
                    .iter()
                    .filter(|b| inside(b.0))
                    .flat_map(|b| [b.1, b.2])
            }))
            .chain(panel.limits.iter().copied()),
    )
}

/// Draws one panel into `area`: the plot on the left, its legend in a column on the right
/// (so it never hides data). Behind the curves, from the back: the shaded span, the vertical
/// marks, the window lines and the bands.
fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &Panel) -> Drawn<DB> {
    let width = area.dim_in_pixel().0;
    let (plot_area, legend_area) = area.split_horizontally(width.saturating_sub(legend::WIDTH_PX));
    let x = x_bounds(panel);
    let y = y_bounds(panel, x);
    let mut chart = chart_with_mesh(&plot_area, panel, x, y)?;
    let frame = Frame {
        x,
        y,
        bins: chart.plotting_area().dim_in_pixel().0 as usize,
    };
    draw_shade_and_lines(&mut chart, panel, frame)?;
    draw_bands(&mut chart, panel, frame)?;
    for curve in &panel.curves {
        draw_curve(&mut chart, curve, frame)?;
    }
    legend::draw(&legend_area, &legend::entries(panel, x))
}

/// The panel's chart over `x` × `y`, its title, axes, grid and tick labels drawn.
fn chart_with_mesh<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    panel: &Panel,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 19))
        .margin(8)
        .margin_right(16)
        .x_label_area_size(44)
        .y_label_area_size(84)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let x_span = x1 - x0;
    let y_span = y1 - y0;
    let x_fmt = move |v: &f64| tick_label(*v, x_span);
    let y_fmt = move |v: &f64| tick_label(*v, y_span);
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .x_labels(12)
        .y_labels(7)
        .max_light_lines(1)
        .light_line_style(RGBColor(245, 245, 245))
        .bold_line_style(RGBColor(225, 225, 225))
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .draw()?;
    Ok(chart)
}

/// The shaded span, the vertical marks inside the range and the horizontal window lines.
fn draw_shade_and_lines<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    frame: Frame,
) -> Drawn<DB> {
    let ((x0, x1), (y0, y1)) = (frame.x, frame.y);
    if let Some(((s0, s1), _)) = &panel.shade {
        let (s0, s1) = (s0.max(x0), s1.min(x1));
        if s1 > s0 {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(s0, y0), (s1, y1)],
                SHADE_COLOUR.mix(SHADE_ALPHA).filled(),
            )))?;
        }
    }
    for &m in panel.marks.iter().filter(|m| **m >= x0 && **m <= x1) {
        chart.draw_series(DashedLineSeries::new(
            vec![(m, y0), (m, y1)],
            5,
            5,
            MARK_COLOUR.stroke_width(1),
        ))?;
    }
    for &level in &panel.limits {
        chart.draw_series(DashedLineSeries::new(
            vec![(x0, level), (x1, level)],
            10,
            6,
            LIMIT_COLOUR.stroke_width(1),
        ))?;
    }
    Ok(())
}

/// The bands of the curves that have one, each shaded in its curve's colour.
fn draw_bands<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    panel: &Panel,
    frame: Frame,
) -> Drawn<DB> {
    for curve in panel.curves.iter().filter(|c| !c.band.is_empty()) {
        let colour = PALETTE[curve.colour % PALETTE.len()];
        let polygon = band_polygon(&curve.band, frame.x, frame.bins);
        if polygon.len() >= 3 {
            chart.draw_series(std::iter::once(Polygon::new(
                polygon,
                colour.mix(BAND_ALPHA).filled(),
            )))?;
        }
    }
    Ok(())
}

/// One curve in its style, then its sample markers and the texts beside its samples.
fn draw_curve<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    curve: &Curve,
    frame: Frame,
) -> Drawn<DB> {
    let colour = PALETTE[curve.colour % PALETTE.len()];
    let inside = || curve.points.iter().copied().filter(|p| frame.in_x(p));
    match curve.style {
        Style::Line | Style::LineAndPoints => {
            let points = envelope(&curve.points, frame.x, frame.bins);
            let width = if curve.style == Style::Line { 1 } else { 2 };
            chart.draw_series(LineSeries::new(points, colour.stroke_width(width)))?;
        }
        Style::DashedRings => {
            let points: Vec<(f64, f64)> = inside().collect();
            chart.draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, RING_RADIUS, colour.stroke_width(2))),
            )?;
            chart.draw_series(DashedLineSeries::new(points, 8, 5, colour.stroke_width(2)))?;
        }
        Style::Dashed => {
            let points: Vec<(f64, f64)> = inside().collect();
            chart.draw_series(DashedLineSeries::new(points, 8, 5, colour.stroke_width(2)))?;
        }
        Style::Points => {}
    }
    if matches!(curve.style, Style::Points | Style::LineAndPoints) {
        chart.draw_series(
            inside()
                .filter(|p| p.1.is_finite())
                .map(|p| Circle::new(p, POINT_RADIUS, colour.filled())),
        )?;
    }
    draw_point_labels(chart, curve, frame)
}

/// The texts beside the samples of a curve that are drawn (inside both ranges).
fn draw_point_labels<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    curve: &Curve,
    frame: Frame,
) -> Drawn<DB> {
    let style = TextStyle::from((FONT, 13).into_font()).pos(Pos::new(HPos::Left, VPos::Bottom));
    let (y0, y1) = frame.y;
    for (p, text) in curve.points.iter().zip(&curve.point_labels) {
        if text.is_empty() || !frame.in_x(p) || !p.1.is_finite() || p.1 < y0 || p.1 > y1 {
            continue;
        }
        chart.draw_series(std::iter::once(
            EmptyElement::at(*p) + Text::new(text.clone(), (POINT_RADIUS + 2, -2), style.clone()),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_power_law_exponent_is_the_log_log_slope() {
        // y = 3 x^-1.5 exactly, and one point that cannot be on log axes.
        let pts: Vec<(f64, f64)> = [900.0, 1800.0, 3600.0, 0.0]
            .iter()
            .map(|&x: &f64| (x, 3.0 * x.powf(-1.5)))
            .collect();
        let p = power_law_exponent(&pts).unwrap();
        assert!((p + 1.5).abs() < 1e-12, "{p}");
        // Noisy points: the least-squares slope of the logs, (ln 4 − ln 1) / (ln 2 − ln 1) = 2
        // for the two end points, pulled by the middle one.
        let q = power_law_exponent(&[(1.0, 1.0), (1.5, 4.0), (2.0, 4.0)]).unwrap();
        assert!(q > 2.0 && q < 4.0, "{q}");
        assert_eq!(power_law_exponent(&[(1.0, 2.0)]), None);
        assert_eq!(power_law_exponent(&[(1.0, 2.0), (1.0, 3.0)]), None);
    }

    #[test]
    fn envelope_keeps_extremes_and_bounds_the_count() {
        let n = 10_000;
        let mut points: Vec<(f64, f64)> = (0..n)
            .map(|i| (i as f64, (i as f64 * 0.01).sin()))
            .collect();
        points[1234].1 = 7.0;
        points[8765].1 = -9.0;
        let out = envelope(&points, (0.0, (n - 1) as f64), 500);
        assert!(out.len() <= 1000);
        assert!(out.iter().any(|p| p == &(1234.0, 7.0)));
        assert!(out.iter().any(|p| p == &(8765.0, -9.0)));
        assert!(out.windows(2).all(|w| w[0].0 <= w[1].0));
    }

    #[test]
    fn envelope_passes_short_series_and_clips_to_the_range() {
        let points = vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 4.0)];
        assert_eq!(
            envelope(&points, (0.5, 3.0), 100),
            vec![(2.0, 3.0), (3.0, 4.0)]
        );
    }

    #[test]
    fn band_polygon_keeps_the_extremes_of_each_column() {
        let band: Vec<(f64, f64, f64)> = (0..1000)
            .map(|i| (i as f64, -1.0, if i == 517 { 5.0 } else { 1.0 }))
            .collect();
        let p = band_polygon(&band, (0.0, 999.0), 100);
        assert!(p.len() <= 200);
        assert!(p.iter().any(|q| q.1 == 5.0), "the spike survives");
        assert_eq!(p.first().unwrap().0, 0.0);
        assert_eq!(p.last().unwrap().0, 0.0);
        assert!(band_polygon(&[], (0.0, 1.0), 10).is_empty());
    }

    #[test]
    fn step_points_hold_each_value_to_the_next_sample() {
        let s = step_points(&[(0.0, 1.0), (1.0, 2.0)], 1.0);
        assert_eq!(s, vec![(0.0, 1.0), (1.0, 1.0), (1.0, 2.0), (2.0, 2.0)]);
    }

    #[test]
    fn tick_labels_fit_the_span() {
        assert_eq!(tick_label(0.005, 0.024), "0.005");
        assert_eq!(tick_label(-0.01, 0.024), "-0.01");
        assert_eq!(tick_label(-1e-12, 0.024), "0");
        assert_eq!(tick_label(12.5, 40.0), "12.5");
        assert_eq!(tick_label(150.0, 400.0), "150");
        assert_eq!(tick_label(1.0e-9, 1.0e-8), "1.00e-9");
    }
}

//! The legend column on the right of each panel: its entries, their marks and texts.

use super::{
    Panel, Style, BAND_ALPHA, FONT, LIMIT_COLOUR, MARK_COLOUR, PALETTE, POINT_RADIUS, RING_RADIUS,
    SHADE_ALPHA, SHADE_COLOUR,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Width of the legend column on the right of each panel (px).
pub(super) const WIDTH_PX: u32 = 220;
/// Font size of the legend text as given to `plotters` (the SVG writes it ÷ 1.24: 12.1 px).
const FONT_SIZE: u32 = 15;
/// Where the text of an entry starts, right of its mark (px).
const TEXT_X: i32 = 36;
/// Height of the first entry's line, level with the top of the plot (px).
const TOP_PX: i32 = 44;
/// From one entry to the next (px).
const ENTRY_PX: i32 = 22;

/// How a legend entry is marked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Mark {
    Line(RGBColor),
    Dashed(RGBColor),
    Shade,
    Band(RGBColor),
    Point(RGBColor),
    LinePoint(RGBColor),
    DashedRing(RGBColor),
}

/// The legend entries of a panel drawn over `(x0, x1)`, in the order drawn: the shaded span,
/// the vertical marks, the window lines, the bands, the curves. Entries without a text, and
/// the span and marks when none of them is in the range, are left out.
pub(super) fn entries(panel: &Panel, (x0, x1): (f64, f64)) -> Vec<(&str, Mark)> {
    let mut legend: Vec<(&str, Mark)> = Vec::new();
    if let Some(((s0, s1), label)) = &panel.shade {
        if s1.min(x1) > s0.max(x0) {
            legend.push((label, Mark::Shade));
        }
    }
    let marked = panel.marks.iter().any(|m| *m >= x0 && *m <= x1);
    if marked && !panel.mark_label.is_empty() {
        legend.push((&panel.mark_label, Mark::Dashed(MARK_COLOUR)));
    }
    if !panel.limits.is_empty() && !panel.limit_label.is_empty() {
        legend.push((&panel.limit_label, Mark::Dashed(LIMIT_COLOUR)));
    }
    for curve in panel.curves.iter().filter(|c| !c.band.is_empty()) {
        if !curve.band_label.is_empty() {
            let colour = PALETTE[curve.colour % PALETTE.len()];
            legend.push((&curve.band_label, Mark::Band(colour)));
        }
    }
    for curve in panel.curves.iter().filter(|c| !c.label.is_empty()) {
        let colour = PALETTE[curve.colour % PALETTE.len()];
        let mark = match curve.style {
            Style::Line => Mark::Line(colour),
            Style::LineAndPoints => Mark::LinePoint(colour),
            Style::DashedRings => Mark::DashedRing(colour),
            Style::Dashed => Mark::Dashed(colour),
            Style::Points => Mark::Point(colour),
        };
        legend.push((&curve.label, mark));
    }
    legend
}

/// Draws `entries` down the legend column `area`, the first level with the top of the plot.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&str, Mark)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text =
        TextStyle::from((FONT, FONT_SIZE).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, &(label, mark)) in entries.iter().enumerate() {
        let y = TOP_PX + ENTRY_PX * i as i32;
        draw_mark(area, mark, y)?;
        area.draw(&Text::new(label.to_string(), (TEXT_X, y), text.clone()))?;
    }
    Ok(())
}

/// The mark of an entry, centred on height `y` left of its text.
fn draw_mark<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    mark: Mark,
    y: i32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    match mark {
        Mark::Line(c) => area.draw(&PathElement::new(vec![(4, y), (28, y)], c.stroke_width(2))),
        Mark::Dashed(c) => {
            for x in [4, 17] {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 8, y)],
                    c.stroke_width(1),
                ))?;
            }
            Ok(())
        }
        Mark::Shade => area.draw(&Rectangle::new(
            [(4, y - 7), (28, y + 7)],
            SHADE_COLOUR.mix(2.0 * SHADE_ALPHA).filled(),
        )),
        Mark::Band(c) => area.draw(&Rectangle::new(
            [(4, y - 7), (28, y + 7)],
            c.mix(2.0 * BAND_ALPHA).filled(),
        )),
        Mark::Point(c) => area.draw(&Circle::new((16, y), POINT_RADIUS, c.filled())),
        Mark::DashedRing(c) => {
            for x in [4, 22] {
                area.draw(&PathElement::new(
                    vec![(x, y), (x + 6, y)],
                    c.stroke_width(2),
                ))?;
            }
            area.draw(&Circle::new((16, y), RING_RADIUS - 2, c.stroke_width(2)))
        }
        Mark::LinePoint(c) => {
            area.draw(&PathElement::new(vec![(4, y), (28, y)], c.stroke_width(2)))?;
            area.draw(&Circle::new((16, y), POINT_RADIUS, c.filled()))
        }
    }
}

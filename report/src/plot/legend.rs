//! The legend column on the right of each panel.
//!
//! A legend never cuts a name: a name wider than the column is wrapped onto as many lines as
//! it needs, at spaces, or inside a word too long for a line after its punctuation (`.`,
//! `,`, `=`, `_`, …), and only as a last resort between two characters. Every character of
//! the name is drawn. [`render`](super::render) makes the panels tall enough for their
//! legends.
//!
//! Widths are estimated, not measured (an SVG carries no font): a character is taken as
//! [`CHAR_PX`] wide, the width of an average character of DejaVu Sans, a wide sans-serif,
//! at the size the SVG writes, so that the usual fonts fit in the column.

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
/// Estimated width of one character of the legend text (px): 0.62 em of 12.1 px.
const CHAR_PX: f64 = 7.5;
/// Where the text of an entry starts, right of its mark (px).
const TEXT_X: i32 = 36;
/// Room kept free right of the longest line (px).
const RIGHT_MARGIN_PX: i32 = 4;
/// Characters on one line of legend text.
pub(super) const LINE_CHARS: usize =
    ((WIDTH_PX as i32 - TEXT_X - RIGHT_MARGIN_PX) as f64 / CHAR_PX) as usize;
/// Height of the first entry's line, level with the top of the plot (px).
const TOP_PX: i32 = 44;
/// From one entry to the next (px).
const ENTRY_PX: i32 = 22;
/// From one line of an entry to its next (px).
const LINE_PX: i32 = 16;
/// Room kept free under the last line (px).
const BOTTOM_PX: i32 = 12;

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

/// One entry laid out: its mark, the height of its first line, its lines.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Placed {
    pub mark: Mark,
    pub y: i32,
    pub lines: Vec<String>,
}

/// The entries laid out down the column, each name wrapped to [`LINE_CHARS`].
pub(super) fn layout(entries: &[(&str, Mark)]) -> Vec<Placed> {
    let mut y = TOP_PX;
    entries
        .iter()
        .map(|&(label, mark)| {
            let lines = wrap(label, LINE_CHARS);
            let placed = Placed { mark, y, lines };
            y += ENTRY_PX + LINE_PX * (placed.lines.len() as i32 - 1);
            placed
        })
        .collect()
}

/// The height the column needs for `entries` (px): down to its last line and a margin.
pub(super) fn height_px(entries: &[(&str, Mark)]) -> u32 {
    layout(entries).last().map_or(0, |p| {
        (p.y + LINE_PX * (p.lines.len() as i32 - 1) + BOTTOM_PX) as u32
    })
}

/// Draws the laid-out `entries` into the legend column `area`.
pub(super) fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(&str, Mark)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let text =
        TextStyle::from((FONT, FONT_SIZE).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for placed in layout(entries) {
        draw_mark(area, placed.mark, placed.y)?;
        for (k, line) in placed.lines.into_iter().enumerate() {
            let y = placed.y + LINE_PX * k as i32;
            area.draw(&Text::new(line, (TEXT_X, y), text.clone()))?;
        }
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

/// Whether a line may break after `c` inside a word.
fn breaks_after(c: char) -> bool {
    matches!(c, '.' | ',' | '=' | '_' | '-' | '/' | ':' | ';' | '+' | ')')
}

/// `text` on lines of at most `max` characters (see the module docs). Spaces at a break are
/// dropped; nothing else is.
pub(super) fn wrap(text: &str, max: usize) -> Vec<String> {
    let max = max.max(1);
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split(' ').filter(|w| !w.is_empty()) {
        let (n, w) = (line.chars().count(), word.chars().count());
        if n > 0 && n + 1 + w <= max {
            line.push(' ');
            line.push_str(word);
            continue;
        }
        if n > 0 {
            lines.push(std::mem::take(&mut line));
        }
        let mut rest: Vec<char> = word.chars().collect();
        while rest.len() > max {
            // After the last punctuation that leaves a full first piece, else at `max`.
            let cut = (1..max)
                .rev()
                .find(|&k| breaks_after(rest[k - 1]))
                .unwrap_or(max);
            lines.push(rest.drain(..cut).collect());
        }
        line = rest.into_iter().collect();
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_names_stay_on_one_line() {
        assert_eq!(wrap("kind=pwm", 24), ["kind=pwm"]);
        assert_eq!(wrap("", 24), [""]);
        assert_eq!(LINE_CHARS, 24);
    }

    #[test]
    fn long_names_wrap_at_spaces_then_punctuation_and_lose_nothing() {
        let name = "controller.kind=qp-mpc, quantizer.kind=continuous: ∝ horizon^1.05";
        let lines = wrap(name, 24);
        assert_eq!(
            lines,
            [
                "controller.kind=qp-mpc,",
                "quantizer.kind=",
                "continuous: ∝",
                "horizon^1.05"
            ]
        );
        assert!(lines.iter().all(|l| l.chars().count() <= 24));
        // No character is lost: only the spaces at the breaks go.
        let squeeze = |s: &str| s.replace(' ', "");
        assert_eq!(squeeze(&lines.concat()), squeeze(name));
        // A word without punctuation is cut between characters, all of them kept.
        let long = "x".repeat(30);
        assert_eq!(wrap(&long, 24).concat(), long);
        assert_eq!(wrap(&long, 24)[0].len(), 24);
    }

    #[test]
    fn wrapped_entries_push_the_next_ones_down_and_need_room() {
        let long = "one two three four five six seven eight nine ten eleven twelve";
        let entries = [(long, Mark::Shade), ("b", Mark::Shade)];
        let placed = layout(&entries);
        assert_eq!(placed[0].y, TOP_PX);
        assert_eq!(placed[0].lines.len(), 3);
        assert_eq!(placed[1].y, TOP_PX + ENTRY_PX + 2 * LINE_PX);
        assert_eq!(height_px(&entries), (placed[1].y + BOTTOM_PX) as u32);
        assert_eq!(height_px(&[]), 0);
    }
}

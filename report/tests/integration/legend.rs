//! Figure legends: a long name is wrapped, never cut, and a long legend makes its panel taller.

use geokeep_report::plot::{self, Curve, Panel, PANEL_HEIGHT_PX, PANEL_WIDTH_PX};

/// A text element of an SVG: its position and its text.
struct SvgText {
    x: f64,
    y: f64,
    text: String,
}

/// The `<text>` elements of an SVG as `plotters` writes them (attributes, then the text on
/// its own line).
fn texts(svg: &str) -> Vec<SvgText> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|chunk| {
            let (attrs, rest) = chunk.split_once('>')?;
            let (body, _) = rest.split_once("</text>")?;
            let attr = |name: &str| -> Option<f64> {
                let start = attrs.find(&format!("{name}=\""))? + name.len() + 2;
                attrs[start..].split('"').next()?.parse().ok()
            };
            Some(SvgText {
                x: attr("x")?,
                y: attr("y")?,
                text: body.trim().to_string(),
            })
        })
        .collect()
}

/// The SVG of one panel whose curves carry `labels`.
fn figure(labels: &[&str]) -> String {
    let mut panel = Panel::new("t", "x", "y", (0.0, 1.0));
    for (n, label) in labels.iter().enumerate() {
        panel
            .curves
            .push(Curve::new(*label, n, vec![(0.0, n as f64), (1.0, 1.0)]));
    }
    let dir = geokeep_experiments::scratch::tempdir().unwrap();
    let path = dir.path().join("f.svg");
    plot::render(&path, "legend", &[panel], 1, PANEL_HEIGHT_PX).unwrap();
    std::fs::read_to_string(&path).unwrap()
}

/// The legend texts (right of the plot), top to bottom.
fn legend_texts(svg: &str) -> Vec<SvgText> {
    let mut legend: Vec<SvgText> = texts(svg)
        .into_iter()
        .filter(|t| t.x > f64::from(PANEL_WIDTH_PX) - 220.0)
        .collect();
    legend.sort_by(|a, b| a.y.total_cmp(&b.y));
    legend
}

#[test]
fn a_long_legend_name_is_wrapped_not_cut() {
    let long = "controller.kind=qp-mpc, quantizer.kind=sigma-delta, \
                controller.weights.r_torque=10000.0, scenario.epoch_utc=2026-06-01T00:00:00Z";
    let svg = figure(&["short", long]);
    let legend = legend_texts(&svg);
    assert_eq!(legend[0].text, "short");
    let lines: Vec<&str> = legend[1..].iter().map(|t| t.text.as_str()).collect();
    assert!(lines.len() >= 4, "{lines:?}");
    // Every word that fits a line is drawn whole; every character of the name is drawn.
    for word in long.split(' ').filter(|w| w.chars().count() <= 24) {
        assert!(lines.iter().any(|l| l.contains(word)), "{word}: {lines:?}");
    }
    assert_eq!(lines.concat().replace(' ', ""), long.replace(' ', ""));
    // Each line fits the column at a generous character width.
    for t in &legend {
        let right = t.x + 7.5 * t.text.chars().count() as f64;
        assert!(
            right <= f64::from(PANEL_WIDTH_PX),
            "{}: ends at {right}",
            t.text
        );
    }
    // The lines of one entry are closer together than the entries.
    assert!(legend[2].y - legend[1].y < legend[1].y - legend[0].y);
}

#[test]
fn a_long_legend_makes_its_panel_taller() {
    let names: Vec<String> = (0..30).map(|i| format!("line number {i}")).collect();
    let labels: Vec<&str> = names.iter().map(String::as_str).collect();
    let svg = figure(&labels);
    let height: f64 = svg
        .split("height=\"")
        .nth(1)
        .and_then(|h| h.split('"').next())
        .and_then(|h| h.parse().ok())
        .unwrap();
    assert!(height > f64::from(PANEL_HEIGHT_PX) + 44.0, "{height}");
    let legend = legend_texts(&svg);
    assert_eq!(legend.len(), 30);
    assert_eq!(legend.last().unwrap().text, "line number 29");
    assert!(legend.last().unwrap().y + 8.0 <= height);
    // A short legend keeps the usual height.
    let svg = figure(&["a", "b"]);
    assert!(svg.contains(&format!("height=\"{}\"", PANEL_HEIGHT_PX + 44)));
}

//! The charts' shared look: font sizes and label areas per layout, the text style, the curve
//! palette and marker shapes (distinct in greyscale), the colours and dash patterns of reference
//! lines, and drawing one marker.
//!
//! Every panel, legend and label takes its sizes and colours from here, so the look is set in one
//! place, apart from the layout and drawing code (`draw.rs`, `panel.rs`, `labels.rs`) that uses
//! it.

use super::{ChartError, FAMILY, LineKind};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Font sizes and areas of a layout, px.
pub(super) struct Sizes {
    pub(super) tick: f64,
    pub(super) desc: f64,
    pub(super) legend: f64,
    pub(super) label: f64,
    pub(super) x_label_area: u32,
    pub(super) y_label_area: u32,
    pub(super) marker: i32,
}

/// Sizes of the quadrant and row layouts.
pub(super) const BIG: Sizes = Sizes {
    tick: 20.0,
    desc: 23.0,
    legend: 19.0,
    label: 19.0,
    x_label_area: 72,
    y_label_area: 86,
    marker: 6,
};

/// Sizes of the grid layout's small panels.
pub(super) const SMALL: Sizes = Sizes {
    tick: 16.0,
    desc: 18.0,
    legend: 19.0,
    label: 16.0,
    x_label_area: 56,
    y_label_area: 70,
    marker: 5,
};

/// Black text of `size` px in the chart font.
pub(super) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FAMILY, size).into_font()).color(&BLACK)
}

/// Curve colours, in decreasing darkness (greyscale luminance ≈ 0, 47, 75, 96, 123, 135, 163).
const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 0, 0),
    RGBColor(122, 10, 40),
    RGBColor(11, 87, 184),
    RGBColor(184, 68, 10),
    RGBColor(40, 170, 100),
    RGBColor(192, 96, 192),
    RGBColor(232, 160, 0),
];

/// A marker shape drawn along a curve (and in its legend entry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
    Cross,
    Ring,
    InvTriangle,
}

const MARKERS: [Marker; 7] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Diamond,
    Marker::Cross,
    Marker::Ring,
    Marker::InvTriangle,
];

/// The colour of palette index `i`.
pub(super) fn series_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// The marker of palette index `i`.
pub(super) fn series_marker(i: usize) -> Marker {
    // Past the palette, shift the markers so colour + marker pairs stay unique.
    MARKERS[(i + i / PALETTE.len()) % MARKERS.len()]
}

/// Colour of requirement lines and their labels.
pub(super) const REQUIREMENT: RGBColor = RGBColor(190, 0, 0);
const REFERENCE: RGBColor = RGBColor(110, 110, 110);
const CANDIDATE: RGBColor = RGBColor(0, 0, 0);

/// Colour and dash pattern (on/off lengths, px) of a straight line.
pub(super) fn line_style(kind: LineKind) -> (RGBColor, &'static [i32]) {
    match kind {
        LineKind::Requirement => (REQUIREMENT, &[16, 8]),
        LineKind::Candidate => (CANDIDATE, &[20, 5, 4, 5]),
        LineKind::Reference => (REFERENCE, &[3, 5]),
    }
}

/// Draw `marker` of radius about `r` px centred at `(x, y)`.
pub(super) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (x, y): (i32, i32),
    marker: Marker,
    color: RGBColor,
    r: i32,
) -> Result<(), ChartError> {
    let fill = color.filled();
    let stroke = color.stroke_width(2);
    match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), r, fill))?,
        Marker::Square => area.draw(&Rectangle::new([(x - r, y - r), (x + r, y + r)], fill))?,
        Marker::Triangle => area.draw(&Polygon::new(
            vec![(x, y - r - 2), (x + r + 1, y + r), (x - r - 1, y + r)],
            fill,
        ))?,
        Marker::InvTriangle => area.draw(&Polygon::new(
            vec![(x, y + r + 2), (x + r + 1, y - r), (x - r - 1, y - r)],
            fill,
        ))?,
        Marker::Diamond => area.draw(&Polygon::new(
            vec![
                (x, y - r - 2),
                (x + r + 2, y),
                (x, y + r + 2),
                (x - r - 2, y),
            ],
            fill,
        ))?,
        Marker::Cross => {
            let r = r + 1;
            area.draw(&PathElement::new(
                vec![(x - r, y - r), (x + r, y + r)],
                stroke,
            ))?;
            area.draw(&PathElement::new(
                vec![(x - r, y + r), (x + r, y - r)],
                stroke,
            ))?;
        }
        Marker::Ring => area.draw(&Circle::new((x, y), r + 1, stroke))?,
    }
    Ok(())
}

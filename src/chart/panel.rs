//! Drawing one panel of a figure: its axes and mesh, shaded bands, curves (one polyline each,
//! with markers), dashed reference lines and candidate marks, and the pixel geometry it was drawn
//! with ([`Geom`]).
//!
//! The layouts in `draw.rs` decide where each panel goes and draw the legends; this file draws
//! what lies inside a panel's cell, and queues its line and band labels for `labels.rs`, which
//! places them once every panel is drawn.

use super::figure::{Band, Figure, Layout, Line, LineKind, Panel};
use super::labels::{LabelJob, NO_OWNER, Obstacles, Rect};
use super::style::{
    REQUIREMENT, Sizes, draw_marker, font, line_style, series_color, series_marker,
};
use super::{ChartError, SERIES_WIDTH, trim};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;

/// Pixel geometry of a built plotters chart.
#[derive(Clone, Debug)]
pub(super) struct Geom {
    pub(super) plot: Rect,
    pub(super) x: Range<f64>,
    pub(super) y: Range<f64>,
}

impl Geom {
    fn map(&self, (x, y): (f64, f64)) -> (i32, i32) {
        let fx = (x - self.x.start) / (self.x.end - self.x.start);
        let fy = (y - self.y.start) / (self.y.end - self.y.start);
        (
            self.plot.x0 + (fx * f64::from(self.plot.x1 - self.plot.x0)).round() as i32,
            self.plot.y1 - (fy * f64::from(self.plot.y1 - self.plot.y0)).round() as i32,
        )
    }
}

/// A panel's plotters chart: f64 data coordinates on both axes.
type PanelChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Where a panel draws a data x (at −x when its axis grows to the left).
fn flip(p: &Panel, x: f64) -> f64 {
    if p.x_reversed { -x } else { x }
}

/// The x range a panel is drawn with (negated when its axis grows to the left).
fn drawn_x(p: &Panel) -> Range<f64> {
    if p.x_reversed {
        -p.x.end..-p.x.start
    } else {
        p.x.clone()
    }
}

/// An absolute backend pixel as a pixel of `cell`.
fn rel<DB: DrawingBackend>(cell: &DrawingArea<DB, Shift>, (x, y): (i32, i32)) -> (i32, i32) {
    let base = cell.get_base_pixel();
    (x - base.0, y - base.1)
}

impl Figure {
    /// Draw one panel into `cell`; returns its pixel geometry. Line labels are queued in `jobs`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn draw_panel<DB: DrawingBackend>(
        &self,
        cell: &DrawingArea<DB, Shift>,
        p: &Panel,
        s: &Sizes,
        left: u32,
        right: u32,
        with_y: bool,
        obstacles: &mut Obstacles,
        jobs: &mut Vec<LabelJob>,
    ) -> Result<Geom, ChartError> {
        let mut chart = self.draw_axes(cell, p, s, left, right, with_y)?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        let geom = Geom {
            plot: Rect {
                x0: px.start,
                y0: py.start,
                x1: px.end - 1,
                y1: py.end - 1,
            },
            x: drawn_x(p),
            y: p.y.clone(),
        };
        if let Some(c) = &p.caption {
            cell.draw(&Text::new(
                c.clone(),
                rel(cell, (geom.plot.x0, geom.plot.y0 - 8)),
                font(s.label + 1.0).pos(Pos::new(HPos::Left, VPos::Bottom)),
            ))?;
        }
        // Bands first, under everything; then the curves, the straight lines, and the candidate
        // marks on top.
        draw_bands(cell, p, s, &geom, jobs)?;
        draw_curves(&mut chart, cell, p, s, &geom, obstacles)?;
        draw_lines(cell, p, &geom, obstacles, jobs)?;
        draw_marks(cell, p, s, &geom, obstacles)?;
        Ok(geom)
    }

    /// Build a panel's plotters chart in `cell` and draw its mesh: grid lines, ticks and axis
    /// titles (the y axis only `with_y`).
    fn draw_axes<'a, DB: DrawingBackend>(
        &self,
        cell: &'a DrawingArea<DB, Shift>,
        p: &Panel,
        s: &Sizes,
        left: u32,
        right: u32,
        with_y: bool,
    ) -> Result<PanelChart<'a, DB>, ChartError> {
        let caption_h = if p.caption.is_some() { 30 } else { 0 };
        let mut builder = ChartBuilder::on(cell);
        builder
            .margin_top(12 + caption_h)
            .margin_bottom(4)
            .margin_left(left)
            .margin_right(right)
            .x_label_area_size(s.x_label_area)
            .y_label_area_size(if with_y { s.y_label_area } else { 0 });
        let mut chart = builder.build_cartesian_2d(drawn_x(p), p.y.clone())?;
        let xfmt = |v: &f64| tick(v.abs());
        let yfmt = |v: &f64| tick(*v);
        {
            let mut mesh = chart.configure_mesh();
            mesh.x_desc(p.x_desc.as_str())
                .label_style(font(s.tick))
                .axis_desc_style(font(s.desc))
                .x_label_formatter(&xfmt)
                .y_label_formatter(&yfmt)
                .x_labels(9)
                // The shared axis of two quadrants is read across both: finer ticks.
                .y_labels(if self.layout == Layout::Quadrants {
                    12
                } else {
                    9
                })
                .max_light_lines(1)
                .bold_line_style(RGBColor(205, 205, 205).stroke_width(1))
                .light_line_style(RGBColor(236, 236, 236).stroke_width(1))
                .axis_style(RGBColor(40, 40, 40).stroke_width(1));
            if with_y && let Some(y) = &p.y_desc {
                mesh.y_desc(y.as_str());
            }
            mesh.draw()?;
        }
        Ok(chart)
    }
}

/// Draw a panel's shaded bands, and queue their labels (at fixed places: the top, bottom or
/// middle of a vertical band, either end of a horizontal one).
fn draw_bands<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    p: &Panel,
    s: &Sizes,
    geom: &Geom,
    jobs: &mut Vec<LabelJob>,
) -> Result<(), ChartError> {
    for b in &p.bands {
        let (a, z) = if b.vertical {
            (
                geom.map((flip(p, b.from), p.y.start)),
                geom.map((flip(p, b.to), p.y.end)),
            )
        } else {
            (
                geom.map((geom.x.start, b.from)),
                geom.map((geom.x.end, b.to)),
            )
        };
        let r = [
            rel(cell, (a.0.min(z.0), a.1.min(z.1))),
            rel(cell, (a.0.max(z.0), a.1.max(z.1))),
        ];
        cell.draw(&Rectangle::new(
            r,
            RGBColor(120, 160, 230).mix(0.18).filled(),
        ))?;
        if let Some(text) = &b.label {
            jobs.push(band_label(cell, s, b, text, (a, z), geom)?);
        }
    }
    Ok(())
}

/// The label job of a band drawn between pixel corners `a` and `z`.
fn band_label<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    s: &Sizes,
    b: &Band,
    text: &str,
    (a, z): ((i32, i32), (i32, i32)),
    geom: &Geom,
) -> Result<LabelJob, ChartError> {
    let (tw, th) = cell.estimate_text_size(text, &font(s.label))?;
    let (tw, th) = (tw as i32 + 8, th as i32 + 6);
    let mut anchors = Vec::new();
    let (bx0, bx1) = (a.0.min(z.0), a.0.max(z.0));
    let (by0, by1) = (a.1.min(z.1), a.1.max(z.1));
    if b.vertical {
        let cx = (bx0 + bx1) / 2 - tw / 2;
        for y in [geom.plot.y0 + 6, geom.plot.y1 - th - 6, (by0 + by1) / 2] {
            anchors.push(((cx, y), geom.plot));
        }
    } else {
        let cy = (by0 + by1) / 2 - th / 2;
        for x in [geom.plot.x0 + 8, geom.plot.x1 - tw - 8] {
            anchors.push(((x, cy), geom.plot));
        }
    }
    Ok(LabelJob {
        text: text.to_string(),
        color: RGBColor(40, 70, 140),
        lines: Vec::new(),
        fixed: anchors,
        owner: NO_OWNER,
    })
}

/// Draw a panel's curves: one polyline each, markers every ~70 px.
fn draw_curves<DB: DrawingBackend>(
    chart: &mut PanelChart<'_, DB>,
    cell: &DrawingArea<DB, Shift>,
    p: &Panel,
    s: &Sizes,
    geom: &Geom,
    obstacles: &mut Obstacles,
) -> Result<(), ChartError> {
    for (k, ser) in p.series.iter().enumerate() {
        let pts: Vec<(f64, f64)> = ser.points.iter().map(|&(x, y)| (flip(p, x), y)).collect();
        if pts.is_empty() {
            continue;
        }
        let color = series_color(ser.style);
        chart.draw_series(std::iter::once(PathElement::new(
            pts.clone(),
            color.stroke_width(SERIES_WIDTH),
        )))?;
        let pix: Vec<(i32, i32)> = pts.iter().map(|&q| geom.map(q)).collect();
        obstacles.polyline(&pix, NO_OWNER);
        let offset = 12.0 + ((ser.style * 23 + k * 7) % 60) as f64;
        for m in along(&pix, offset, 70.0) {
            draw_marker(
                cell,
                rel(cell, m),
                series_marker(ser.style),
                color,
                s.marker,
            )?;
        }
    }
    Ok(())
}

/// Draw a panel's straight lines (dashed by kind), and queue their labels.
fn draw_lines<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    p: &Panel,
    geom: &Geom,
    obstacles: &mut Obstacles,
    jobs: &mut Vec<LabelJob>,
) -> Result<(), ChartError> {
    for line in &p.lines {
        let (a, z) = if line.vertical {
            let x = flip(p, line.at);
            ((x, p.y.start), (x, p.y.end))
        } else {
            ((geom.x.start, line.at), (geom.x.end, line.at))
        };
        let (pa, pz) = (geom.map(a), geom.map(z));
        let (color, pattern) = line_style(line.kind);
        let width = 2;
        for seg in dashes(pa, pz, pattern) {
            cell.draw(&PathElement::new(
                vec![rel(cell, seg.0), rel(cell, seg.1)],
                color.stroke_width(width),
            ))?;
        }
        let owner = line_label_owner(line, jobs);
        obstacles.polyline(&[pa, pz], owner);
        if owner != NO_OWNER {
            let at = if line.vertical { pa.0 } else { pa.1 };
            jobs[owner].lines.push((line.vertical, at, geom.plot));
        }
    }
    Ok(())
}

/// The label job of a line (queued when new), or [`NO_OWNER`] for an unlabelled line.
fn line_label_owner(line: &Line, jobs: &mut Vec<LabelJob>) -> usize {
    let Some(text) = &line.label else {
        return NO_OWNER;
    };
    // Candidate lines cross both quadrants and get one label; others one per panel.
    match jobs
        .iter()
        .position(|j| line.kind == LineKind::Candidate && &j.text == text)
    {
        Some(i) => i,
        None => {
            jobs.push(LabelJob {
                text: text.clone(),
                color: if line.kind == LineKind::Requirement {
                    REQUIREMENT
                } else {
                    RGBColor(20, 20, 20)
                },
                lines: Vec::new(),
                fixed: Vec::new(),
                owner: jobs.len(),
            });
            jobs.len() - 1
        }
    }
}

/// Draw a panel's candidate marks: large rings on top.
fn draw_marks<DB: DrawingBackend>(
    cell: &DrawingArea<DB, Shift>,
    p: &Panel,
    s: &Sizes,
    geom: &Geom,
    obstacles: &mut Obstacles,
) -> Result<(), ChartError> {
    for &(x, y) in &p.marks {
        let c = geom.map((flip(p, x), y));
        cell.draw(&Circle::new(
            rel(cell, c),
            s.marker + 5,
            WHITE.stroke_width(5),
        ))?;
        cell.draw(&Circle::new(
            rel(cell, c),
            s.marker + 5,
            BLACK.stroke_width(2),
        ))?;
        obstacles.points.push((c, NO_OWNER));
    }
    Ok(())
}

/// Points every `step` px along a pixel polyline, starting `offset` px in.
fn along(px: &[(i32, i32)], offset: f64, step: f64) -> Vec<(i32, i32)> {
    let mut out = Vec::new();
    let mut next = offset;
    let mut walked = 0.0;
    for w in px.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = f64::from((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)).sqrt();
        while len > 0.0 && next <= walked + len {
            let t = (next - walked) / len;
            out.push((
                a.0 + (t * f64::from(b.0 - a.0)).round() as i32,
                a.1 + (t * f64::from(b.1 - a.1)).round() as i32,
            ));
            next += step;
        }
        walked += len;
    }
    out
}

/// The "on" segments of a dash `pattern` (alternating on/off lengths, px) from `a` to `b`.
fn dashes(a: (i32, i32), b: (i32, i32), pattern: &[i32]) -> Vec<((i32, i32), (i32, i32))> {
    let len = f64::from((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)).sqrt();
    let at = |d: f64| {
        let t = (d / len).clamp(0.0, 1.0);
        (
            a.0 + (t * f64::from(b.0 - a.0)).round() as i32,
            a.1 + (t * f64::from(b.1 - a.1)).round() as i32,
        )
    };
    let mut out = Vec::new();
    if len <= 0.0 {
        return out;
    }
    let mut d = 0.0;
    let mut i = 0;
    while d < len {
        let l = f64::from(pattern[i % pattern.len()]);
        if i % 2 == 0 {
            out.push((at(d), at((d + l).min(len))));
        }
        d += l;
        i += 1;
    }
    out
}

/// A tick label: the value rounded to 4 decimals, trailing zeros dropped.
fn tick(v: f64) -> String {
    trim((v * 1e4).round() / 1e4, 4)
}

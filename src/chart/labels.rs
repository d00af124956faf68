//! Line and band labels: where each goes, and drawing it.
//!
//! A panel queues a [`LabelJob`] per labelled line or band while it draws, and records what a
//! label must not cover ([`Obstacles`]: sampled curve points, and the boxes of labels already
//! placed). Once every panel is drawn, [`place_labels`] tries positions along each line (and one
//! or two row layouts of the text) and takes the cheapest: fewest covered curve points, no
//! overlap with another label, inside its plot. It runs after all panels because a candidate
//! line crossing two quadrants gets one label, placed on either; so it is kept apart from the
//! panel drawing (`draw.rs`).

use super::ChartError;
use super::style::{Sizes, font};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Pixel rectangle (x0, y0, x1, y1), absolute backend coordinates.
#[derive(Clone, Copy, Debug)]
pub(super) struct Rect {
    pub(super) x0: i32,
    pub(super) y0: i32,
    pub(super) x1: i32,
    pub(super) y1: i32,
}

impl Rect {
    fn contains(&self, (x, y): (i32, i32), pad: i32) -> bool {
        x >= self.x0 - pad && x <= self.x1 + pad && y >= self.y0 - pad && y <= self.y1 + pad
    }
    fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
    fn inside(&self, o: &Rect) -> bool {
        self.x0 >= o.x0 && self.x1 <= o.x1 && self.y0 >= o.y0 && self.y1 <= o.y1
    }
}

/// A label waiting for a place: its text and colour, the lines it labels (vertical?, pixel
/// position, plot rectangle) and fixed positions (top-left corners, for band labels).
pub(super) struct LabelJob {
    pub(super) text: String,
    pub(super) color: RGBColor,
    pub(super) lines: Vec<(bool, i32, Rect)>,
    pub(super) fixed: Vec<((i32, i32), Rect)>,
    pub(super) owner: usize,
}

/// Top-left corners a box of `(tw, th)` may take beside a line, best first: for a horizontal
/// line the ends, then every 20 px along it, above and then below; for a vertical line the top
/// and bottom, then every 20 px, right and then left.
fn line_anchors((vertical, at, pl): (bool, i32, Rect), (tw, th): (i32, i32)) -> Vec<(i32, i32)> {
    if vertical {
        let x = at;
        let mut ys = vec![pl.y0 + 6, pl.y1 - th - 6];
        ys.extend((pl.y0 + 26..pl.y1 - th - 6).step_by(20));
        let mut v: Vec<(i32, i32)> = Vec::new();
        for y in ys {
            v.push((x + 6, y));
            v.push((x - tw - 6, y));
        }
        v
    } else {
        let y = at;
        let mut xs = vec![pl.x0 + 6, pl.x1 - tw - 6];
        xs.extend((pl.x0 + 26..pl.x1 - tw - 6).step_by(20));
        let mut v: Vec<(i32, i32)> = xs.iter().map(|&x| (x, y - th - 3)).collect();
        v.extend(xs.iter().map(|&x| (x, y + 4)));
        v
    }
}

/// The text as one row, and (when it has a ", " near the middle) as two rows.
fn label_variants(text: &str) -> Vec<Vec<String>> {
    let mut out = vec![vec![text.to_string()]];
    let mid = text.len() / 2;
    if let Some((i, _)) = text
        .match_indices(", ")
        .min_by_key(|(i, _)| i.abs_diff(mid))
    {
        out.push(vec![text[..=i].to_string(), text[i + 2..].to_string()]);
    }
    out
}

/// What labels must not cover: curve points (with the label job that owns them, if any) and
/// placed labels.
#[derive(Default)]
pub(super) struct Obstacles {
    pub(super) points: Vec<((i32, i32), usize)>,
    boxes: Vec<Rect>,
}

pub(super) const NO_OWNER: usize = usize::MAX;

impl Obstacles {
    /// Add a pixel polyline, sampled every 4 px.
    pub(super) fn polyline(&mut self, px: &[(i32, i32)], owner: usize) {
        for w in px.windows(2) {
            let (a, b) = (w[0], w[1]);
            let len = f64::from((b.0 - a.0).pow(2) + (b.1 - a.1).pow(2)).sqrt();
            let n = (len / 4.0).ceil().max(1.0) as i32;
            for k in 0..n {
                let t = f64::from(k) / f64::from(n);
                self.points.push((
                    (
                        a.0 + (t * f64::from(b.0 - a.0)).round() as i32,
                        a.1 + (t * f64::from(b.1 - a.1)).round() as i32,
                    ),
                    owner,
                ));
            }
        }
        if let Some(&p) = px.last() {
            self.points.push((p, owner));
        }
    }

    fn cost(&self, r: &Rect, owner: usize) -> usize {
        let pts = self
            .points
            .iter()
            .filter(|(p, o)| *o != owner && r.contains(*p, 3))
            .count();
        let boxes = self.boxes.iter().filter(|b| b.overlaps(r)).count();
        pts + 1000 * boxes
    }
}

/// Place every queued label at its cheapest position (fewest covered curve points, no overlap
/// with other labels, inside its plot; two rows cost a little more than one), in order, and draw
/// it on a white box.
pub(super) fn place_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &Sizes,
    jobs: Vec<LabelJob>,
    obstacles: &mut Obstacles,
) -> Result<(), ChartError> {
    let f = font(s.label);
    for (i, job) in jobs.iter().enumerate() {
        let owner = if job.owner == NO_OWNER { i } else { job.owner };
        let Some(placed) = best_place(area, &f, job, owner, obstacles)? else {
            continue;
        };
        draw_label(area, &f, job, &placed)?;
        obstacles.boxes.push(placed.rect);
    }
    Ok(())
}

/// Where a label was placed: its box (absolute pixels), its rows of text and the row height.
struct Placed {
    rect: Rect,
    rows: Vec<String>,
    row_h: i32,
}

/// The cheapest place for `job`'s label over every row layout of its text and every anchor
/// (`None` when it has no anchor at all). `owner` is the job whose own line points are free to
/// cover.
fn best_place<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &TextStyle,
    job: &LabelJob,
    owner: usize,
    obstacles: &Obstacles,
) -> Result<Option<Placed>, ChartError> {
    let mut best: Option<(usize, Placed)> = None;
    let variants = if job.fixed.is_empty() {
        label_variants(&job.text)
    } else {
        vec![vec![job.text.clone()]]
    };
    for (v, rows) in variants.into_iter().enumerate() {
        let mut tw = 0;
        let mut row_h = 0;
        for r in &rows {
            let (w, h) = area.estimate_text_size(r, f)?;
            tw = tw.max(w as i32 + 8);
            row_h = row_h.max(h as i32 + 2);
        }
        let th = row_h * rows.len() as i32 + 4;
        let mut anchors = job.fixed.clone();
        for &l in &job.lines {
            anchors.extend(line_anchors(l, (tw, th)).into_iter().map(|a| (a, l.2)));
        }
        for ((x, y), plot) in anchors {
            let r = slide_inside(
                Rect {
                    x0: x,
                    y0: y,
                    x1: x + tw,
                    y1: y + th,
                },
                &plot,
                tw,
            );
            let outside = if r.inside(&plot) { 0 } else { 500 };
            let cost = obstacles.cost(&r, owner) + outside + 3 * v;
            if best.as_ref().is_none_or(|b| cost < b.0) {
                best = Some((
                    cost,
                    Placed {
                        rect: r,
                        rows: rows.clone(),
                        row_h,
                    },
                ));
            }
        }
    }
    Ok(best.map(|(_, placed)| placed))
}

/// Slide a box of width `tw` back inside the plot horizontally where it fits.
fn slide_inside(mut r: Rect, plot: &Rect, tw: i32) -> Rect {
    if r.x0 < plot.x0 + 2 {
        r = Rect {
            x0: plot.x0 + 2,
            x1: plot.x0 + 2 + tw,
            ..r
        };
    }
    if r.x1 > plot.x1 - 2 {
        r = Rect {
            x0: plot.x1 - 2 - tw,
            x1: plot.x1 - 2,
            ..r
        };
    }
    r
}

/// Draw a placed label: a white box, then its rows in the job's colour.
fn draw_label<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &TextStyle,
    job: &LabelJob,
    placed: &Placed,
) -> Result<(), ChartError> {
    let base = area.get_base_pixel();
    let Placed {
        rect: r,
        rows,
        row_h,
    } = placed;
    area.draw(&Rectangle::new(
        [
            (r.x0 - base.0, r.y0 - base.1),
            (r.x1 - base.0, r.y1 - base.1),
        ],
        WHITE.mix(0.85).filled(),
    ))?;
    for (k, row) in rows.iter().enumerate() {
        area.draw(&Text::new(
            row.clone(),
            (
                r.x0 + 4 - base.0,
                r.y0 + 2 + k as i32 * row_h + row_h / 2 - base.1,
            ),
            f.clone()
                .color(&job.color)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        ))?;
    }
    Ok(())
}

//! Drawing a [`Figure`] with plotters, on any backend: the header, the panel layouts (two
//! quadrants sharing a vertical axis, a row, a grid) and the legend strips below the panels.
//!
//! This is the one drawing path every chart kind goes through, so every chart shares one look;
//! the kind files only compute data (`figure.rs`). Each panel is drawn by `panel.rs`; the line
//! and band labels are placed once all panels are drawn (`labels.rs`); sizes, colours and
//! markers are in `style.rs`.

use super::ChartError;
use super::figure::{Figure, Layout, Panel};
use super::labels::{LabelJob, Obstacles, place_labels};
use super::panel::Geom;
use super::style::{BIG, SMALL, Sizes, draw_marker, font, series_color, series_marker};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

fn legend_entries(p: &Panel) -> Vec<(String, usize)> {
    p.series
        .iter()
        .map(|s| (s.label.clone(), s.style))
        .collect()
}

/// Where legend entries go: (row, x) of each entry, and the number of rows.
type LegendRows = (Vec<(usize, i32)>, usize);

/// Lay out legend entries in rows within `width`.
fn legend_layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[(String, usize)],
    width: i32,
    size: f64,
) -> Result<LegendRows, ChartError> {
    let f = font(size);
    let title_w = if title.is_empty() {
        0
    } else {
        area.estimate_text_size(title, &f)?.0 as i32 + 14
    };
    let mut pos = Vec::new();
    let (mut row, mut x) = (0usize, title_w);
    for (label, _) in entries {
        let w = 44 + area.estimate_text_size(label, &f)?.0 as i32 + 22;
        if x + w > width && x > title_w {
            row += 1;
            x = title_w;
        }
        pos.push((row, x));
        x += w;
    }
    Ok((pos, row + 1))
}

const LEGEND_ROW: i32 = 28;

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    entries: &[(String, usize)],
    x0: i32,
    width: i32,
    size: f64,
    marker: i32,
) -> Result<(), ChartError> {
    let (pos, _) = legend_layout(area, title, entries, width, size)?;
    let f = font(size).pos(Pos::new(HPos::Left, VPos::Center));
    let cy = |row: usize| 6 + LEGEND_ROW / 2 + row as i32 * LEGEND_ROW;
    if !title.is_empty() {
        area.draw(&Text::new(
            title.to_string(),
            (x0, cy(0)),
            f.clone().color(&RGBColor(70, 70, 70)),
        ))?;
    }
    for ((label, style), (row, x)) in entries.iter().zip(pos) {
        let (x, y) = (x0 + x, cy(row));
        let c = series_color(*style);
        area.draw(&Rectangle::new([(x, y - 1), (x + 36, y + 2)], c.filled()))?;
        draw_marker(area, (x + 18, y), series_marker(*style), c, marker)?;
        area.draw(&Text::new(label.clone(), (x + 44, y), f.clone()))?;
    }
    Ok(())
}

/// Side-by-side panels: left margin of the first, gap between panels and right margin of the
/// last, px.
const ROW_MARGINS: (i32, i32, i32) = (18, 34, 34);

/// The widths of panels side by side (two quadrants or a row), px.
struct RowPlan {
    /// Two quadrants sharing the vertical axis (else a row of panels with their own axes).
    quad: bool,
    /// Width of a y label area.
    ylab: i32,
    /// Width of every plot area (all equal).
    plot_w: i32,
    /// The quadrants draw one legend across both.
    shared: bool,
    /// Width of a shared legend: both plots and the gap.
    full_w: i32,
    /// Height of the legend strip below the panels.
    legend_h: i32,
}

impl Figure {
    fn sizes(&self) -> &'static Sizes {
        match self.layout {
            Layout::Grid(_) => &SMALL,
            _ => &BIG,
        }
    }

    /// Draw the figure; returns the pixel geometry of each panel, in panel order.
    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<Geom>, ChartError> {
        let s = self.sizes();
        let header = self.draw_header(area)?;
        let body = area.margin(header as u32, 0, 0, 0);
        let mut obstacles = Obstacles::default();
        let mut jobs: Vec<LabelJob> = Vec::new();
        let geoms = match self.layout {
            Layout::Quadrants | Layout::Row => {
                self.draw_side_by_side(area, &body, header, &mut obstacles, &mut jobs)?
            }
            Layout::Grid(cols) => {
                self.draw_grid(area, &body, header, cols, &mut obstacles, &mut jobs)?
            }
        };
        place_labels(area, s, jobs, &mut obstacles)?;
        Ok(geoms)
    }

    /// Draw the title and the subtitle paragraphs (wrapped); returns the header height, px.
    fn draw_header<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<i32, ChartError> {
        let w = area.dim_in_pixel().0 as i32;
        area.draw(&Text::new(self.title.clone(), (24, 14), font(30.0)))?;
        let mut y = 54;
        let sub = font(18.0).color(&RGBColor(60, 60, 60));
        for para in &self.subtitle {
            for line in wrap(area, para, &sub, w - 48)? {
                area.draw(&Text::new(line, (24, y), sub.clone()))?;
                y += 24;
            }
        }
        Ok(y + 6)
    }

    /// The widths of the panels side by side in a chart `w` px wide, and the height of their
    /// legend strip.
    fn row_plan<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        w: i32,
    ) -> Result<RowPlan, ChartError> {
        let s = self.sizes();
        let (ml, gap, mr) = ROW_MARGINS;
        let n = self.panels.len() as i32;
        let quad = self.layout == Layout::Quadrants;
        // Equal plot widths: the left panel carries the y label area.
        let ylab = s.y_label_area as i32;
        let per_panel_extra = if quad { 0 } else { ylab };
        let plot_w = if quad {
            (w - ml - ylab - gap - mr) / 2
        } else {
            (w - ml - mr - (n - 1) * gap - n * ylab) / n
        };
        // Quadrants with the same curves share one legend across the full width.
        let shared = quad
            && self.panels.windows(2).all(|w| {
                legend_entries(&w[0]) == legend_entries(&w[1])
                    && w[0].legend_title == w[1].legend_title
            });
        let full_w = 2 * plot_w + gap;
        // Legend strip height: the most rows any panel's legend needs.
        let mut rows = 1usize;
        for p in &self.panels {
            let width = if shared {
                full_w
            } else {
                plot_w + per_panel_extra
            };
            let (_, r) = legend_layout(area, &p.legend_title, &legend_entries(p), width, s.legend)?;
            rows = rows.max(r);
        }
        Ok(RowPlan {
            quad,
            ylab,
            plot_w,
            shared,
            full_w,
            legend_h: rows as i32 * LEGEND_ROW + 14,
        })
    }

    /// Draw the panels side by side (two quadrants or a row) below a header `header` px high,
    /// each with its legend below it (or one legend for both quadrants).
    fn draw_side_by_side<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        body: &DrawingArea<DB, Shift>,
        header: i32,
        obstacles: &mut Obstacles,
        jobs: &mut Vec<LabelJob>,
    ) -> Result<Vec<Geom>, ChartError> {
        let s = self.sizes();
        let mut geoms = Vec::with_capacity(self.panels.len());
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (w as i32, h as i32);
        let (ml, gap, mr) = ROW_MARGINS;
        let RowPlan {
            quad,
            ylab,
            plot_w,
            shared,
            full_w,
            legend_h,
        } = self.row_plan(area, w)?;
        let body_h = h - header;
        let (charts, legends) = body.split_vertically(body_h - legend_h);
        let mut x = 0;
        for (i, p) in self.panels.iter().enumerate() {
            let first = i == 0;
            let left_margin = if first { ml } else { gap };
            let with_y = first || !quad;
            let pw = left_margin + if with_y { ylab } else { 0 } + plot_w;
            let last = i + 1 == self.panels.len();
            let width = if last { w - x } else { pw };
            let cell = charts.clone().shrink((x, 0), (width, body_h - legend_h));
            let lcell = legends.clone().shrink((x, 0), (width, legend_h));
            let right = if last { mr } else { 0 };
            let g = self.draw_panel(
                &cell,
                p,
                s,
                left_margin as u32,
                right as u32,
                with_y,
                obstacles,
                jobs,
            )?;
            geoms.push(g.clone());
            // A row's panels each carry their own y labels, which their legend spans too.
            let own_ylab = if with_y && !quad { ylab } else { 0 };
            let lx = g.plot.x0 - lcell.get_base_pixel().0 - own_ylab;
            if shared {
                if first {
                    draw_legend(
                        &legends,
                        &p.legend_title,
                        &legend_entries(p),
                        g.plot.x0 - legends.get_base_pixel().0,
                        full_w,
                        s.legend,
                        s.marker,
                    )?;
                }
                x += width;
                continue;
            }
            draw_legend(
                &lcell,
                &p.legend_title,
                &legend_entries(p),
                lx.max(0),
                g.plot.x1 - g.plot.x0 + own_ylab,
                s.legend,
                s.marker,
            )?;
            x += width;
        }
        Ok(geoms)
    }

    /// Draw the panels as a grid of `cols` columns below a header `header` px high, with one
    /// legend for all of them below the grid.
    fn draw_grid<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        body: &DrawingArea<DB, Shift>,
        header: i32,
        cols: usize,
        obstacles: &mut Obstacles,
        jobs: &mut Vec<LabelJob>,
    ) -> Result<Vec<Geom>, ChartError> {
        let s = self.sizes();
        let mut geoms = Vec::with_capacity(self.panels.len());
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (w as i32, h as i32);
        let n = self.panels.len();
        let rows_n = n.div_ceil(cols.max(1)).max(1);
        let Some(first) = self.panels.first() else {
            return Ok(geoms);
        };
        // One legend for all panels: every curve label once, in palette order.
        let mut entries: Vec<(String, usize)> = Vec::new();
        for p in &self.panels {
            for e in legend_entries(p) {
                if !entries.iter().any(|x| x.0 == e.0) {
                    entries.push(e);
                }
            }
        }
        entries.sort_by_key(|e| e.1);
        let (_, rows) = legend_layout(area, &first.legend_title, &entries, w - 60, s.legend)?;
        let legend_h = rows as i32 * LEGEND_ROW + 14;
        let body_h = h - header;
        let (charts, legends) = body.split_vertically(body_h - legend_h);
        let cell_w = w / cols as i32;
        let cell_h = (body_h - legend_h) / rows_n as i32;
        for (i, p) in self.panels.iter().enumerate() {
            let (r, c) = ((i / cols) as i32, (i % cols) as i32);
            let cell = charts
                .clone()
                .shrink((c * cell_w, r * cell_h), (cell_w, cell_h));
            geoms.push(self.draw_panel(&cell, p, s, 10, 26, true, obstacles, jobs)?);
        }
        draw_legend(
            &legends,
            &first.legend_title,
            &entries,
            30,
            w - 60,
            s.legend,
            s.marker,
        )?;
        Ok(geoms)
    }
}

/// Break `text` into lines no wider than `width` px at spaces.
fn wrap<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    style: &TextStyle,
    width: i32,
) -> Result<Vec<String>, ChartError> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        let next = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if !cur.is_empty() && area.estimate_text_size(&next, style)?.0 as i32 > width {
            lines.push(std::mem::replace(&mut cur, word.to_string()));
        } else {
            cur = next;
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    Ok(lines)
}

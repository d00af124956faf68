//! Design charts: the thesis's way of choosing a muscle (chapter 6, Figs. 6-1…6-5), drawn from
//! the models for any spec, with the requirement and the chosen candidates on them.
//!
//! A sweep ranks candidates, but a designer also wants to *see* the design space: how much stroke
//! one more fibre turn buys, how far the requirement lies from the next pressure curve, whether the
//! chosen diameter sits on a flat or a steep part of a curve. The charts answer that at a glance,
//! and they are the thesis's own design method, so its worked examples can be checked on them.
//!
//! ## Structure
//! Each chart kind lives in its own file and only computes data from the models: a
//! [`Figure`] of panels, each with curves ([`Series`]), straight reference lines ([`Line`]),
//! shaded bands and candidate marks, in display units (cm, N, kN/m, °). This file draws any figure
//! with plotters on any backend (SVG, bitmap), so every chart shares one look:
//!
//! - text in the bundled DejaVu Sans subset (registered once as "sans-serif"), so rendering needs
//!   no system fonts; SVG keeps `<text>` elements, and the font only lays them out;
//! - curves distinct in greyscale: a palette of decreasing darkness *and* a different marker shape
//!   per curve, every ~70 px; reference lines differ by dash pattern (plotters 0.3.7 has no dashed
//!   line, so dashes are drawn as short segments): requirement dashed, candidate dash-dot,
//!   criterion angles dotted;
//! - every curve is exactly one `<polyline>` of stroke width [`SERIES_WIDTH`] in SVG (nothing else
//!   uses that width), which the tests count;
//! - legends sit outside the plot areas, in a strip below each panel (or one strip for a grid of
//!   panels), so they never cover data; line labels are placed by trying positions along the line
//!   and taking the one that covers the fewest curve points;
//! - two quadrants sharing a vertical axis (Figs. 6-1, 6-5) are two plotters charts with the same
//!   y range, margins and label areas, the left one carrying the y labels; the left quadrant grows
//!   to the left by plotting −x and labelling the ticks with |x|.
//!
//! PNG bytes are the pixels of [`Chart::rgb`] (plotters' bitmap backend, in memory), encoded by
//! the `png` crate (fixed Sub row filter, fast deflate).

mod braid_angle;
mod candidate;
mod concentric;
pub mod control;
mod end_fixture;
mod isometric;
pub mod marks;
pub mod residuals;
pub mod timeseries;

pub use braid_angle::BraidAngleParams;
pub use candidate::CandidateParams;
pub use concentric::ConcentricParams;
pub use end_fixture::EndFixtureParams;
pub use isometric::IsometricParams;

use crate::model::ModelError;
use crate::model::force::{ForceBased, Motion};
use crate::model::geometry::{self, Shape};
use crate::model::{ATMOSPHERE_PA, Muscle};
use crate::spec::{DesignSpec, SpecError};
use crate::sweep::{Candidate, SweepState};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::ops::Range;
use std::sync::OnceLock;
use thiserror::Error;

/// The bundled font (DejaVu Sans subset: Latin-1, Greek, arrows, math).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf");

/// The only font family the charts use.
pub const FAMILY: &str = "sans-serif";

/// Pixel size of every chart (SVG user units and PNG pixels).
pub const SIZE: (u32, u32) = (1600, 1000);

/// Stroke width of a data curve; no other element is drawn with it (the tests count curves by it).
pub const SERIES_WIDTH: u32 = 3;

/// Why a chart could not be drawn.
#[derive(Debug, Error)]
pub enum ChartError {
    /// The bundled font could not be registered.
    #[error("chart font: {0}")]
    Font(String),
    /// The drawing backend failed.
    #[error("drawing the chart: {0}")]
    Drawing(String),
    /// A model could not be evaluated for the chart's parameters.
    #[error("chart model: {0}")]
    Model(#[from] ModelError),
    /// The chart does not apply to this spec or sweep result.
    #[error("the {kind} chart {why}")]
    NotApplicable {
        /// Chart kind.
        kind: &'static str,
        /// Why not.
        why: String,
    },
    /// The chart has nothing to draw (every point of every curve failed).
    #[error("the {0} chart has no data to draw: {1}")]
    NoData(&'static str, String),
    /// Reading or writing a chart file.
    #[error("PNG output: {0}")]
    Io(#[from] std::io::Error),
    /// Encoding the PNG.
    #[error("PNG encoding: {0}")]
    Png(String),
    /// A built-in thesis spec failed to parse (an internal error).
    #[error("built-in thesis spec: {0}")]
    Spec(#[from] SpecError),
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for ChartError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        ChartError::Drawing(e.to_string())
    }
}

/// Register the bundled font as "sans-serif" (once per process; later calls return the first
/// result).
pub fn register_font() -> Result<(), ChartError> {
    static ONCE: OnceLock<Result<(), String>> = OnceLock::new();
    ONCE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_BYTES)
            .map_err(|_| "the bundled DejaVu Sans subset is not a valid font".to_string())
    })
    .clone()
    .map_err(ChartError::Font)
}

/// Which files to render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputFormat {
    /// SVG only.
    Svg,
    /// PNG only.
    Png,
    /// SVG and PNG.
    Both,
}

impl OutputFormat {
    /// SVG files are written.
    pub fn svg(self) -> bool {
        matches!(self, OutputFormat::Svg | OutputFormat::Both)
    }
    /// PNG files are written.
    pub fn png(self) -> bool {
        matches!(self, OutputFormat::Png | OutputFormat::Both)
    }
}

/// The chart kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ChartKind {
    /// Stroke and force against D_o (Fig. 6-1); concentric specs.
    Concentric,
    /// Stiffness and force against length of a sealed muscle (Fig. 6-5); isometric specs.
    Isometric,
    /// Force and length against braid angle for the chosen candidate (Figs. 6-2, 6-3).
    BraidAngle,
    /// Force at 40° against D_40°/d (Fig. 6-4).
    EndFixture,
    /// Force against length for each of the top candidates.
    Candidate,
    /// Contraction and pressure against time of a simulation (`bpm simulate`; not a spec chart).
    Simulation,
    /// Measured and fitted force of a calibration (`bpm calibrate`; not a spec chart).
    Residuals,
}

impl ChartKind {
    /// Every kind.
    pub const ALL: [ChartKind; 5] = [
        ChartKind::Concentric,
        ChartKind::Isometric,
        ChartKind::BraidAngle,
        ChartKind::EndFixture,
        ChartKind::Candidate,
    ];

    /// The kind's name, also the file stem of its chart (`charts/<name>.svg`).
    pub fn name(self) -> &'static str {
        match self {
            ChartKind::Concentric => "concentric",
            ChartKind::Isometric => "isometric",
            ChartKind::BraidAngle => "braid-angle",
            ChartKind::EndFixture => "end-fixture",
            ChartKind::Candidate => "candidate",
            ChartKind::Simulation => "simulation",
            ChartKind::Residuals => "residuals",
        }
    }

    /// Parse a kind name; the error lists the valid ones.
    pub fn parse(s: &str) -> Result<ChartKind, String> {
        ChartKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = ChartKind::ALL.iter().map(|k| k.name()).collect();
                format!("unknown chart \"{s}\"; valid charts: {}", names.join(", "))
            })
    }

    /// The kinds that apply to a spec and its sweep result: the mode's design chart, and the
    /// candidate charts when there is a candidate (ranked, or else the nearest miss).
    pub fn for_spec(spec: &DesignSpec, state: &SweepState) -> Vec<ChartKind> {
        let mut kinds = vec![match spec.mode {
            crate::spec::Mode::Concentric { .. } => ChartKind::Concentric,
            crate::spec::Mode::Isometric { .. } => ChartKind::Isometric,
        }];
        if chosen(state).is_some() {
            kinds.extend([
                ChartKind::BraidAngle,
                ChartKind::EndFixture,
                ChartKind::Candidate,
            ]);
        }
        kinds
    }
}

impl std::fmt::Display for ChartKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A chart ready to draw: its data is computed once, then drawn on any backend.
#[derive(Clone, Debug)]
pub struct Chart {
    kind: ChartKind,
    name: String,
    figure: Figure,
}

impl Chart {
    fn new(kind: ChartKind, figure: Figure) -> Chart {
        Chart {
            kind,
            name: kind.name().to_string(),
            figure,
        }
    }

    /// The same chart under another file stem.
    pub fn named(mut self, name: &str) -> Chart {
        self.name = name.to_string();
        self
    }

    /// Build the chart of `kind` for a spec and its sweep result.
    pub fn for_spec(
        kind: ChartKind,
        spec: &DesignSpec,
        state: &SweepState,
    ) -> Result<Chart, ChartError> {
        match kind {
            ChartKind::Concentric => ConcentricParams::from_spec(spec, state)?.chart(),
            ChartKind::Isometric => IsometricParams::from_spec(spec, state)?.chart(),
            ChartKind::BraidAngle => BraidAngleParams::from_spec(spec, state)?.chart(),
            ChartKind::EndFixture => EndFixtureParams::from_spec(spec, state)?.chart(),
            ChartKind::Candidate => CandidateParams::from_spec(spec, state)?.chart(),
            ChartKind::Simulation | ChartKind::Residuals => Err(ChartError::NotApplicable {
                kind: kind.name(),
                why: "is drawn by `bpm simulate` or `bpm calibrate`, not from a spec".into(),
            }),
        }
    }

    /// The kind.
    pub fn kind(&self) -> ChartKind {
        self.kind
    }

    /// File stem.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Size in pixels.
    pub fn size(&self) -> (u32, u32) {
        SIZE
    }

    /// The title.
    pub fn title(&self) -> &str {
        &self.figure.title
    }

    /// The label of every curve, panel by panel (one `<polyline>` each in SVG).
    pub fn series_labels(&self) -> Vec<String> {
        self.figure
            .panels
            .iter()
            .flat_map(|p| p.series.iter().map(|s| s.label.clone()))
            .collect()
    }

    /// Number of curves.
    pub fn series_count(&self) -> usize {
        self.figure.panels.iter().map(|p| p.series.len()).sum()
    }

    /// The axis titles of every panel (x, then y where the panel shows one).
    pub fn axis_titles(&self) -> Vec<String> {
        let mut out = Vec::new();
        for p in &self.figure.panels {
            out.push(p.x_desc.clone());
            if let Some(y) = &p.y_desc {
                out.push(y.clone());
            }
        }
        out
    }

    /// Draw on a drawing area of any backend.
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), ChartError> {
        register_font()?;
        self.figure.draw(area).map(|_| ())
    }

    /// The chart as SVG text.
    pub fn svg(&self) -> Result<String, ChartError> {
        Ok(self.svg_framed()?.0)
    }

    /// The chart as SVG text, with where each panel's plot area lies in it (for pages that mark
    /// points on the drawn chart, see [`PanelFrame`]).
    pub fn svg_framed(&self) -> Result<(String, Vec<PanelFrame>), ChartError> {
        register_font()?;
        let mut out = String::new();
        let geoms = {
            let root = SVGBackend::with_string(&mut out, SIZE).into_drawing_area();
            root.fill(&WHITE)?;
            let g = self.figure.draw(&root)?;
            root.present()?;
            g
        };
        let frames = geoms
            .into_iter()
            .zip(&self.figure.panels)
            .map(|(g, p)| PanelFrame {
                plot_px: [g.plot.x0, g.plot.y0, g.plot.x1, g.plot.y1],
                x: [g.x.start, g.x.end],
                y: [g.y.start, g.y.end],
                x_reversed: p.x_reversed,
                x_desc: p.x_desc.clone(),
                y_desc: p
                    .y_desc
                    .clone()
                    .or_else(|| self.figure.panels.first().and_then(|f| f.y_desc.clone())),
            })
            .collect();
        Ok((out, frames))
    }

    /// The chart as an RGB pixel buffer (`SIZE.0 × SIZE.1 × 3` bytes, row-major).
    pub fn rgb(&self) -> Result<Vec<u8>, ChartError> {
        let mut buf = Vec::new();
        self.draw_rgb(&mut buf)?;
        Ok(buf)
    }

    /// [`Chart::rgb`] into `buf` (resized to `SIZE.0 × SIZE.1 × 3` bytes, set white first).
    fn draw_rgb(&self, buf: &mut Vec<u8>) -> Result<(), ChartError> {
        register_font()?;
        // Starts white (255 in every channel), which is what filling the area with white gives.
        buf.clear();
        buf.resize((SIZE.0 * SIZE.1 * 3) as usize, 255);
        let root = BitMapBackend::with_buffer(buf, SIZE).into_drawing_area();
        self.draw(&root)?;
        root.present()?;
        Ok(())
    }

    /// The chart as PNG bytes: the pixels of [`Chart::rgb`], encoded in memory with the fixed
    /// `Sub` row filter and fast deflate. (plotters' own encoder, reached only through a file,
    /// deflates at the default level: the same pixels in about five times the time, in files about
    /// 2.3 times smaller. The adaptive filter tries all five filters on every row: on the four
    /// charts of `benches/specs/full-stroke-6.6m.toml` it took about 6 ms more of the whole run's
    /// 0.1 s for files 1.3 times smaller, 1.3 MB against 1.7 MB.)
    ///
    /// The 4.8 MB pixel buffer is kept per thread and reused by the next chart (a design run draws
    /// four, and each fresh buffer costs some 1200 page faults). (The encoder's stream writer,
    /// which would filter one row at a time, deflates with another compressor: files half the
    /// size in 10 % more time for the whole run.)
    pub fn png(&self) -> Result<Vec<u8>, ChartError> {
        thread_local! {
            static PIXELS: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        PIXELS.with_borrow_mut(|rgb| {
            self.draw_rgb(rgb)?;
            let mut out = Vec::with_capacity(rgb.len() / 8);
            let png_error = |e: png::EncodingError| ChartError::Png(e.to_string());
            {
                let mut enc = png::Encoder::new(&mut out, SIZE.0, SIZE.1);
                enc.set_color(png::ColorType::Rgb);
                enc.set_depth(png::BitDepth::Eight);
                enc.set_compression(png::Compression::Fast);
                enc.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
                enc.set_filter(png::FilterType::Sub);
                let mut w = enc.write_header().map_err(png_error)?;
                w.write_image_data(rgb).map_err(png_error)?;
                w.finish().map_err(png_error)?;
            }
            Ok(out)
        })
    }

    /// The files of this chart: (`<dir>/<name>.svg` and/or `.png`, contents).
    pub fn render(&self, dir: &str, format: OutputFormat) -> Result<Files, ChartError> {
        Ok(self.render_framed(dir, format)?.0)
    }

    /// [`Chart::render`], and the chart drawn for a page: its SVG text (the same string as the
    /// `.svg` file, drawn once) and panel frames. The SVG is drawn even when `format` asks for
    /// PNG only.
    pub fn render_framed(
        &self,
        dir: &str,
        format: OutputFormat,
    ) -> Result<(Files, InlineChart), ChartError> {
        let mut files = Vec::new();
        let stem = if dir.is_empty() {
            self.name.clone()
        } else {
            format!("{dir}/{}", self.name)
        };
        let (svg, panels) = self.svg_framed()?;
        if format.svg() {
            files.push((format!("{stem}.svg"), svg.clone().into_bytes()));
        }
        if format.png() {
            files.push((format!("{stem}.png"), self.png()?));
        }
        let inline = InlineChart {
            chart: self.clone(),
            svg,
            panels,
        };
        Ok((files, inline))
    }
}

/// Where a panel's plot area lies in a chart's SVG, and its axis ranges: the transform from data
/// to SVG pixels, so that a page can draw a marker over the chart at any data point.
///
/// A point (x, y) in display units lies at
/// `px = x0 + (x' − x[0]) / (x[1] − x[0]) · (x1 − x0)`, `py = y1 − (y − y[0]) / (y[1] − y[0]) ·
/// (y1 − y0)`, where `x' = −x` on a panel whose axis grows to the left (`x_reversed`; `x` then
/// holds the drawn, negated range) and `x' = x` otherwise. This is the mapping plotters used when
/// drawing (`Geom::map`).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PanelFrame {
    /// Plot area in SVG pixels: left, top, right, bottom.
    pub plot_px: [i32; 4],
    /// Drawn x range (display units; negated when `x_reversed`).
    pub x: [f64; 2],
    /// y range (display units).
    pub y: [f64; 2],
    /// The x axis grows to the left.
    pub x_reversed: bool,
    /// x axis title (with its unit).
    pub x_desc: String,
    /// y axis title (with its unit); a right quadrant shares its left neighbour's.
    pub y_desc: Option<String>,
}

/// A chart as drawn for a page: the chart, its SVG text and the frames of its panels.
#[derive(Clone, Debug)]
pub struct InlineChart {
    /// The chart (its kind, name, title, panels).
    pub chart: Chart,
    /// The SVG text (the bytes of `charts/<name>.svg`).
    pub svg: String,
    /// One frame per panel, in panel order.
    pub panels: Vec<PanelFrame>,
}

/// Rendered files: (relative path, contents).
pub type Files = Vec<(String, Vec<u8>)>;

/// The folder (relative to a run's output folder) the charts are written to.
pub const CHART_DIR: &str = "charts";

/// Every chart that applies to a spec and its sweep result (see [`ChartKind::for_spec`]).
pub fn charts_for_spec(spec: &DesignSpec, state: &SweepState) -> Result<Vec<Chart>, ChartError> {
    ChartKind::for_spec(spec, state)
        .into_iter()
        .map(|k| Chart::for_spec(k, spec, state))
        .collect()
}

/// Render every chart of a spec: `charts/<kind>.svg` / `.png`, in memory. Charts that cannot be
/// drawn for this spec are left out (see [`render_spec_reporting`]).
pub fn render_spec(
    spec: &DesignSpec,
    state: &SweepState,
    format: OutputFormat,
) -> Result<Files, ChartError> {
    Ok(render_spec_reporting(spec, state, format)?.0)
}

/// Render every chart of a spec, and name the ones left out with the reason. A chart that has
/// nothing to draw for the spec (a sweep range where no muscle is valid, a model that cannot be
/// evaluated there) does not make the design fail: the report says which chart is missing and
/// why. Only a failure of the drawing itself (font, backend) is an error.
pub fn render_spec_reporting(
    spec: &DesignSpec,
    state: &SweepState,
    format: OutputFormat,
) -> Result<(Files, Vec<String>), ChartError> {
    let (files, skipped, _) = render_spec_inline(spec, state, format)?;
    Ok((files, skipped))
}

/// [`render_spec_reporting`], with each drawn chart for a page as well (its SVG drawn once, for
/// the file and the page).
///
/// The charts are independent of each other, so they are drawn side by side on the thread pool
/// the sweep used (idle by now), each on one thread, and collected in their fixed order: the
/// files are the same bytes on any thread count. Drawing is the largest fixed cost of a design
/// run (the four charts of `benches/specs/full-stroke-6.6m.toml`, SVG and PNG, take about 40 ms
/// on one thread, next to a sweep of about 55 ms on two); the drawing of each chart stays
/// sequential.
pub fn render_spec_inline(
    spec: &DesignSpec,
    state: &SweepState,
    format: OutputFormat,
) -> Result<(Files, Vec<String>, Vec<InlineChart>), ChartError> {
    use rayon::prelude::*;
    let mut files = Vec::new();
    let mut skipped = Vec::new();
    let mut inline = Vec::new();
    // The charts' data first (a millisecond or two; the sweep state is not `Sync`), then the
    // drawing.
    let charts: Vec<_> = ChartKind::for_spec(spec, state)
        .into_iter()
        .map(|kind| Chart::for_spec(kind, spec, state))
        .collect();
    let drawn: Vec<_> = charts
        .into_par_iter()
        .with_max_len(1)
        .map(|chart| chart.and_then(|c| c.render_framed(CHART_DIR, format)))
        .collect();
    for result in drawn {
        match result {
            Ok((f, i)) => {
                files.extend(f);
                inline.push(i);
            }
            Err(
                e @ (ChartError::NoData(..)
                | ChartError::NotApplicable { .. }
                | ChartError::Model(_)),
            ) => skipped.push(e.to_string()),
            Err(e) => return Err(e),
        }
    }
    Ok((files, skipped, inline))
}

/// The PNG files (`charts/<name>.png`) of charts drawn for a page, drawn side by side as in
/// [`render_spec_inline`], in the charts' order.
pub fn render_pngs(charts: &[InlineChart]) -> Result<Files, ChartError> {
    use rayon::prelude::*;
    charts
        .par_iter()
        .with_max_len(1)
        .map(|c| Ok((format!("{CHART_DIR}/{}.png", c.chart.name), c.chart.png()?)))
        .collect()
}

/// Render one chart kind of a spec (an error when the kind does not apply to the spec's mode, or
/// needs a candidate and the sweep has none).
pub fn render_one(
    kind: ChartKind,
    spec: &DesignSpec,
    state: &SweepState,
    format: OutputFormat,
) -> Result<Files, ChartError> {
    Chart::for_spec(kind, spec, state)?.render(CHART_DIR, format)
}

/// The thesis's Figs. 6-1…6-5 redrawn from the models with the thesis's parameters (see each
/// chart file), as `charts/fig-6-K-<kind>.svg` / `.png`.
pub fn thesis_figures(format: OutputFormat) -> Result<Files, ChartError> {
    let mut files = Vec::new();
    for c in thesis_charts()? {
        files.extend(c.render(CHART_DIR, format)?);
    }
    Ok(files)
}

/// The charts of [`thesis_figures`], before rendering.
pub fn thesis_charts() -> Result<Vec<Chart>, ChartError> {
    let base = std::path::Path::new(".");
    let conc = crate::spec::parse(
        "specs/thesis-concentric.toml",
        include_str!("../../specs/thesis-concentric.toml"),
        base,
    )?;
    let iso = crate::spec::parse(
        "specs/thesis-isometric.toml",
        include_str!("../../specs/thesis-isometric.toml"),
        base,
    )?;
    let conc_state = crate::sweep::run(&conc, crate::sweep::Shard::ALL, &|_| {});
    let iso_state = crate::sweep::run(&iso, crate::sweep::Shard::ALL, &|_| {});
    // Figs. 6-2 and 6-3 use the fixture ratio of the design read off Fig. 6-1.
    let ratio = chosen(&conc_state).map_or(1.0, |(c, _)| c.fixture_ratio);
    Ok(vec![
        ConcentricParams::thesis_fig_6_1(&conc, &conc_state)?
            .chart()?
            .named("fig-6-1-concentric"),
        BraidAngleParams::thesis(&conc, 0.0144, ratio, "Fig. 6-2")
            .chart()?
            .named("fig-6-2-braid-angle-d1.44"),
        BraidAngleParams::thesis(&conc, 0.0191, ratio, "Fig. 6-3")
            .chart()?
            .named("fig-6-3-braid-angle-d1.91"),
        EndFixtureParams::thesis_fig_6_4(&conc)
            .chart()?
            .named("fig-6-4-end-fixture"),
        IsometricParams::thesis_fig_6_5(&iso, &iso_state)?
            .chart()?
            .named("fig-6-5-isometric"),
    ])
}

// ---------------------------------------------------------------------------------------------
// Shared physics and choices.

/// The candidate the single-candidate charts are drawn for: the best ranked, else the nearest
/// miss. The flag is true for a miss.
pub(crate) fn chosen(state: &SweepState) -> Option<(&Candidate, bool)> {
    state
        .top
        .items
        .first()
        .map(|c| (c, false))
        .or_else(|| state.misses.items.first().map(|c| (c, true)))
}

/// Up to `k` of the best candidates with distinct (n, pressure) and D_o at least `spacing` m
/// apart (so their lines on a chart stay apart), with their 1-based rank; the nearest miss
/// (rank 0) when nothing is feasible.
pub(crate) fn marked_candidates(
    state: &SweepState,
    k: usize,
    spacing: f64,
) -> Vec<(usize, Candidate)> {
    let mut out: Vec<(usize, Candidate)> = Vec::new();
    for (i, c) in state.top.items.iter().enumerate() {
        if out.len() == k {
            break;
        }
        let dup = out.iter().any(|(_, o)| {
            (o.turns == c.turns && (o.pressure_pa - c.pressure_pa).abs() < 1e-6 * c.pressure_pa)
                || (o.d_o_m - c.d_o_m).abs() < spacing
        });
        if !dup {
            out.push((i + 1, c.clone()));
        }
    }
    if out.is_empty()
        && let Some(c) = state.misses.items.first()
    {
        out.push((0, c.clone()));
    }
    out
}

/// "#1" or "nearest miss".
pub(crate) fn rank_name(rank: usize) -> String {
    if rank == 0 {
        "nearest miss".into()
    } else {
        format!("#{rank}")
    }
}

/// Up to about `max` values of a sorted axis, evenly strided, always with the first and last.
pub(crate) fn pick_values(values: &[f64], max: usize) -> Vec<f64> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-300));
    if v.len() <= max || max < 2 {
        return v;
    }
    let stride = (v.len() - 1).div_ceil(max - 1);
    let mut out: Vec<f64> = v.iter().copied().step_by(stride).collect();
    let last = *v.last().expect("non-empty");
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// Insert `x` into sorted `v` unless a value within 1e-9 relative is already there.
pub(crate) fn with_value(mut v: Vec<f64>, x: f64) -> Vec<f64> {
    if !v.iter().any(|y| (y - x).abs() <= 1e-9 * x.abs().max(1e-12)) {
        v.push(x);
        v.sort_by(f64::total_cmp);
    }
    v
}

/// The grid value nearest `target`.
pub(crate) fn nearest(values: &[f64], target: f64) -> f64 {
    values
        .iter()
        .copied()
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(target)
}

/// Force-based force at braid angle `theta`, N (None where the geometry cannot take the angle).
pub(crate) fn force_at(m: &Muscle, theta: f64, p_pa: f64, motion: Motion) -> Option<f64> {
    let s = geometry::frustum_shape(m, theta).ok()?;
    let f = ForceBased::prepare(m, s).force(p_pa, motion);
    f.is_finite().then_some(f)
}

/// Gauge pressure of a muscle charged to `p_charge_pa` at `charge` and sealed, at shape `s`:
/// P_abs V^n_g = const (as `sweep::eval` computes it).
pub(crate) fn sealed_pressure(charge: &Shape, s: &Shape, p_charge_pa: f64, n_g: f64) -> f64 {
    let p_abs = (p_charge_pa + ATMOSPHERE_PA) * (charge.gas_volume_m3 / s.gas_volume_m3).powf(n_g);
    (p_abs - ATMOSPHERE_PA).max(0.0)
}

/// `n` evenly spaced values from `a` to `b`.
pub(crate) fn linspace(a: f64, b: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| {
        if n < 2 {
            a
        } else {
            a + (b - a) * i as f64 / (n - 1) as f64
        }
    })
}

/// The longest run of consecutive `Some` points (a curve is drawn as one polyline).
pub(crate) fn longest_run(points: impl IntoIterator<Item = Option<(f64, f64)>>) -> Vec<(f64, f64)> {
    let mut best = Vec::new();
    let mut cur = Vec::new();
    for p in points {
        match p {
            Some(p) if p.0.is_finite() && p.1.is_finite() => cur.push(p),
            _ => {
                if cur.len() > best.len() {
                    best = std::mem::take(&mut cur);
                } else {
                    cur.clear();
                }
            }
        }
    }
    if cur.len() > best.len() { cur } else { best }
}

/// Cut a curve where `f(point)` first drops below zero (the crossing interpolated); points after
/// it are dropped. Used to end force curves where the muscle stops pulling.
pub(crate) fn until_negative(
    points: Vec<(f64, f64)>,
    value: impl Fn(&(f64, f64)) -> f64,
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for p in points {
        let v = value(&p);
        if v < 0.0 {
            if let Some(&q) = out.last() {
                let vq = value(&q);
                let t = vq / (vq - v);
                out.push((q.0 + t * (p.0 - q.0), q.1 + t * (p.1 - q.1)));
            }
            break;
        }
        out.push(p);
    }
    out
}

/// The longest stretch of a curve with y ≤ `max`, entering and leaving at y = `max`
/// (interpolated), so a curve that shoots up does not set the axis range.
pub(crate) fn clip_y(points: &[(f64, f64)], max: f64) -> Vec<(f64, f64)> {
    let cross = |p: (f64, f64), q: (f64, f64)| {
        let t = (max - p.1) / (q.1 - p.1);
        (p.0 + t * (q.0 - p.0), max)
    };
    let mut best: Vec<(f64, f64)> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        if p.1 <= max {
            if cur.is_empty() && i > 0 {
                cur.push(cross(points[i - 1], p));
            }
            cur.push(p);
        } else if !cur.is_empty() {
            cur.push(cross(points[i - 1], p));
            if cur.len() > best.len() {
                best = std::mem::take(&mut cur);
            }
            cur.clear();
        }
    }
    if cur.len() > best.len() { cur } else { best }
}

/// A round upper axis limit above `v` (with ~4 % headroom).
pub(crate) fn nice_max(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let v = v * 1.04;
    let step = nice_step(v / 8.0);
    (v / step).ceil() * step
}

/// A round axis range around [lo, hi] with a little headroom (for axes that do not start at 0).
pub(crate) fn nice_range(lo: f64, hi: f64) -> Range<f64> {
    let span = (hi - lo).abs().max(1e-9 * hi.abs()).max(1e-12);
    let step = nice_step(span / 10.0);
    let a = ((lo - 0.02 * span) / step).floor() * step;
    let b = ((hi + 0.03 * span) / step).ceil() * step;
    a..b
}

fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let n = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 2.5 {
        2.5
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    n * p
}

/// A value in cm with two decimals, e.g. "1.45".
pub(crate) fn cm(x_m: f64) -> String {
    format!("{:.2}", x_m * 100.0)
}

/// A pressure in kPa without needless decimals, e.g. "200" or "212.5".
pub(crate) fn kpa(p_pa: f64) -> String {
    trim(p_pa / 1e3, 1)
}

/// `x` with at most `decimals` decimals, trailing zeros dropped.
pub(crate) fn trim(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// "n = 3" with fractional turns shown.
pub(crate) fn turns(n: f64) -> String {
    format!("n = {}", trim(n, 2))
}

// ---------------------------------------------------------------------------------------------
// Figures: what a chart kind computes, drawn the same way for every kind.

/// A curve in display units.
#[derive(Clone, Debug)]
pub(crate) struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Palette index.
    pub style: usize,
}

/// What a straight line means (sets its colour and dash pattern).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LineKind {
    /// A requirement: dashed, dark red.
    Requirement,
    /// A chosen candidate: dash-dot, black.
    Candidate,
    /// A criterion angle or other reference: dotted, grey.
    Reference,
}

/// A straight line across a panel.
#[derive(Clone, Debug)]
pub(crate) struct Line {
    /// x for a vertical line, y for a horizontal one.
    pub at: f64,
    pub vertical: bool,
    pub kind: LineKind,
    /// Lines with the same label in several panels get one label, placed on any of them.
    pub label: Option<String>,
}

/// A shaded band.
#[derive(Clone, Debug)]
pub(crate) struct Band {
    pub from: f64,
    pub to: f64,
    pub vertical: bool,
    pub label: Option<String>,
}

/// A chart panel.
#[derive(Clone, Debug)]
pub(crate) struct Panel {
    pub x_desc: String,
    pub y_desc: Option<String>,
    pub x: Range<f64>,
    pub y: Range<f64>,
    /// The x axis grows to the left (data x are drawn at −x).
    pub x_reversed: bool,
    pub series: Vec<Series>,
    pub lines: Vec<Line>,
    pub bands: Vec<Band>,
    /// Candidate points (drawn as large rings).
    pub marks: Vec<(f64, f64)>,
    pub legend_title: String,
    /// A small caption above the panel (grid layouts).
    pub caption: Option<String>,
    /// The one candidate the panel is drawn for, when it is (the candidate chart's panels).
    pub subject: Option<Candidate>,
}

impl Panel {
    pub fn new(x_desc: &str, y_desc: &str, x: Range<f64>, y: Range<f64>) -> Panel {
        Panel {
            x_desc: x_desc.into(),
            y_desc: Some(y_desc.into()),
            x,
            y,
            x_reversed: false,
            series: Vec::new(),
            lines: Vec::new(),
            bands: Vec::new(),
            marks: Vec::new(),
            legend_title: String::new(),
            caption: None,
            subject: None,
        }
    }

    pub fn line(&mut self, at: f64, vertical: bool, kind: LineKind, label: Option<String>) {
        self.lines.push(Line {
            at,
            vertical,
            kind,
            label,
        });
    }
}

/// How the panels are laid out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Layout {
    /// Two panels sharing the vertical axis; the left one carries it.
    Quadrants,
    /// Panels side by side, each with its own axes and legend.
    Row,
    /// A grid of small panels with `cols` columns and one legend for all.
    Grid(usize),
}

/// A whole chart.
#[derive(Clone, Debug)]
pub(crate) struct Figure {
    pub title: String,
    pub subtitle: Vec<String>,
    pub layout: Layout,
    pub panels: Vec<Panel>,
}

/// Font sizes and areas of a layout, px.
struct Sizes {
    tick: f64,
    desc: f64,
    legend: f64,
    label: f64,
    x_label_area: u32,
    y_label_area: u32,
    marker: i32,
}

const BIG: Sizes = Sizes {
    tick: 20.0,
    desc: 23.0,
    legend: 19.0,
    label: 19.0,
    x_label_area: 72,
    y_label_area: 86,
    marker: 6,
};

const SMALL: Sizes = Sizes {
    tick: 16.0,
    desc: 18.0,
    legend: 19.0,
    label: 16.0,
    x_label_area: 56,
    y_label_area: 70,
    marker: 5,
};

fn font(size: f64) -> TextStyle<'static> {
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

#[derive(Clone, Copy, Debug, PartialEq)]
enum Marker {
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

fn series_color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

fn series_marker(i: usize) -> Marker {
    // Past the palette, shift the markers so colour + marker pairs stay unique.
    MARKERS[(i + i / PALETTE.len()) % MARKERS.len()]
}

const REQUIREMENT: RGBColor = RGBColor(190, 0, 0);
const REFERENCE: RGBColor = RGBColor(110, 110, 110);
const CANDIDATE: RGBColor = RGBColor(0, 0, 0);

fn line_style(kind: LineKind) -> (RGBColor, &'static [i32]) {
    match kind {
        LineKind::Requirement => (REQUIREMENT, &[16, 8]),
        LineKind::Candidate => (CANDIDATE, &[20, 5, 4, 5]),
        LineKind::Reference => (REFERENCE, &[3, 5]),
    }
}

fn draw_marker<DB: DrawingBackend>(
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

/// Pixel rectangle (x0, y0, x1, y1), absolute backend coordinates.
#[derive(Clone, Copy, Debug)]
struct Rect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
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
struct LabelJob {
    text: String,
    color: RGBColor,
    lines: Vec<(bool, i32, Rect)>,
    fixed: Vec<((i32, i32), Rect)>,
    owner: usize,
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
struct Obstacles {
    points: Vec<((i32, i32), usize)>,
    boxes: Vec<Rect>,
}

const NO_OWNER: usize = usize::MAX;

impl Obstacles {
    /// Add a pixel polyline, sampled every 4 px.
    fn polyline(&mut self, px: &[(i32, i32)], owner: usize) {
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

/// Pixel geometry of a built plotters chart.
#[derive(Clone, Debug)]
struct Geom {
    plot: Rect,
    x: Range<f64>,
    y: Range<f64>,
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

fn tick(v: f64) -> String {
    trim((v * 1e4).round() / 1e4, 4)
}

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

impl Figure {
    fn sizes(&self) -> &'static Sizes {
        match self.layout {
            Layout::Grid(_) => &SMALL,
            _ => &BIG,
        }
    }

    /// Draw the figure; returns the pixel geometry of each panel, in panel order.
    fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<Geom>, ChartError> {
        let s = self.sizes();
        let mut geoms = Vec::with_capacity(self.panels.len());
        let (w, h) = area.dim_in_pixel();
        let (w, h) = (w as i32, h as i32);
        // Header: title and subtitle lines.
        area.draw(&Text::new(self.title.clone(), (24, 14), font(30.0)))?;
        let mut y = 54;
        let sub = font(18.0).color(&RGBColor(60, 60, 60));
        for para in &self.subtitle {
            for line in wrap(area, para, &sub, w - 48)? {
                area.draw(&Text::new(line, (24, y), sub.clone()))?;
                y += 24;
            }
        }
        let header = y + 6;
        let body = area.margin(header as u32, 0, 0, 0);
        let (ml, mr, gap) = (18, 34, 34);
        let bw = w;
        let mut obstacles = Obstacles::default();
        let mut jobs: Vec<LabelJob> = Vec::new();
        match self.layout {
            Layout::Quadrants | Layout::Row => {
                let n = self.panels.len() as i32;
                let quad = self.layout == Layout::Quadrants;
                // Equal plot widths: the left panel carries the y label area.
                let ylab = s.y_label_area as i32;
                let per_panel_extra = if quad { 0 } else { ylab };
                let plot_w = if quad {
                    (bw - ml - ylab - gap - mr) / 2
                } else {
                    (bw - ml - mr - (n - 1) * gap - n * ylab) / n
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
                    let (_, r) =
                        legend_layout(area, &p.legend_title, &legend_entries(p), width, s.legend)?;
                    rows = rows.max(r);
                }
                let legend_h = rows as i32 * LEGEND_ROW + 14;
                let body_h = h - header;
                let (charts, legends) = body.split_vertically(body_h - legend_h);
                let mut x = 0;
                for (i, p) in self.panels.iter().enumerate() {
                    let first = i == 0;
                    let left_margin = if first { ml } else { gap };
                    let with_y = first || !quad;
                    let pw = left_margin + if with_y { ylab } else { 0 } + plot_w;
                    let last = i + 1 == self.panels.len();
                    let width = if last { bw - x } else { pw };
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
                        &mut obstacles,
                        &mut jobs,
                    )?;
                    geoms.push(g.clone());
                    let lx = g.plot.x0
                        - lcell.get_base_pixel().0
                        - if with_y && !quad { ylab } else { 0 };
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
                        g.plot.x1 - g.plot.x0 + if with_y && !quad { ylab } else { 0 },
                        s.legend,
                        s.marker,
                    )?;
                    x += width;
                }
            }
            Layout::Grid(cols) => {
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
                let (_, rows) =
                    legend_layout(area, &first.legend_title, &entries, w - 60, s.legend)?;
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
                    geoms.push(self.draw_panel(
                        &cell,
                        p,
                        s,
                        10,
                        26,
                        true,
                        &mut obstacles,
                        &mut jobs,
                    )?);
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
            }
        }
        place_labels(area, s, jobs, &mut obstacles)?;
        Ok(geoms)
    }

    /// Draw one panel into `cell`; returns its pixel geometry. Line labels are queued in `jobs`.
    #[allow(clippy::too_many_arguments)]
    fn draw_panel<DB: DrawingBackend>(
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
        let rev = p.x_reversed;
        let flip = |x: f64| if rev { -x } else { x };
        let xr = if rev {
            -p.x.end..-p.x.start
        } else {
            p.x.clone()
        };
        let caption_h = if p.caption.is_some() { 30 } else { 0 };
        let mut builder = ChartBuilder::on(cell);
        builder
            .margin_top(12 + caption_h)
            .margin_bottom(4)
            .margin_left(left)
            .margin_right(right)
            .x_label_area_size(s.x_label_area)
            .y_label_area_size(if with_y { s.y_label_area } else { 0 });
        let mut chart = builder.build_cartesian_2d(xr.clone(), p.y.clone())?;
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
        let (px, py) = chart.plotting_area().get_pixel_range();
        let geom = Geom {
            plot: Rect {
                x0: px.start,
                y0: py.start,
                x1: px.end - 1,
                y1: py.end - 1,
            },
            x: xr.clone(),
            y: p.y.clone(),
        };
        let base = cell.get_base_pixel();
        let rel = |(x, y): (i32, i32)| (x - base.0, y - base.1);
        if let Some(c) = &p.caption {
            cell.draw(&Text::new(
                c.clone(),
                rel((geom.plot.x0, geom.plot.y0 - 8)),
                font(s.label + 1.0).pos(Pos::new(HPos::Left, VPos::Bottom)),
            ))?;
        }
        // Bands first, under everything.
        for b in &p.bands {
            let (a, z) = if b.vertical {
                (
                    geom.map((flip(b.from), p.y.start)),
                    geom.map((flip(b.to), p.y.end)),
                )
            } else {
                (geom.map((xr.start, b.from)), geom.map((xr.end, b.to)))
            };
            let r = [
                rel((a.0.min(z.0), a.1.min(z.1))),
                rel((a.0.max(z.0), a.1.max(z.1))),
            ];
            cell.draw(&Rectangle::new(
                r,
                RGBColor(120, 160, 230).mix(0.18).filled(),
            ))?;
            if let Some(text) = &b.label {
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
                jobs.push(LabelJob {
                    text: text.clone(),
                    color: RGBColor(40, 70, 140),
                    lines: Vec::new(),
                    fixed: anchors,
                    owner: NO_OWNER,
                });
            }
        }
        // Curves: one polyline each, markers every ~70 px.
        for (k, ser) in p.series.iter().enumerate() {
            let pts: Vec<(f64, f64)> = ser.points.iter().map(|&(x, y)| (flip(x), y)).collect();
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
                draw_marker(cell, rel(m), series_marker(ser.style), color, s.marker)?;
            }
        }
        // Straight lines.
        for line in &p.lines {
            let (a, z) = if line.vertical {
                let x = flip(line.at);
                ((x, p.y.start), (x, p.y.end))
            } else {
                ((xr.start, line.at), (xr.end, line.at))
            };
            let (pa, pz) = (geom.map(a), geom.map(z));
            let (color, pattern) = line_style(line.kind);
            let width = 2;
            for seg in dashes(pa, pz, pattern) {
                cell.draw(&PathElement::new(
                    vec![rel(seg.0), rel(seg.1)],
                    color.stroke_width(width),
                ))?;
            }
            let owner = match &line.label {
                // Candidate lines cross both quadrants and get one label; others one per panel.
                Some(text) => match jobs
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
                },
                None => NO_OWNER,
            };
            obstacles.polyline(&[pa, pz], owner);
            if owner != NO_OWNER {
                let at = if line.vertical { pa.0 } else { pa.1 };
                jobs[owner].lines.push((line.vertical, at, geom.plot));
            }
        }
        // Candidate marks: large rings on top.
        for &(x, y) in &p.marks {
            let c = geom.map((flip(x), y));
            cell.draw(&Circle::new(rel(c), s.marker + 5, WHITE.stroke_width(5)))?;
            cell.draw(&Circle::new(rel(c), s.marker + 5, BLACK.stroke_width(2)))?;
            obstacles.points.push((c, NO_OWNER));
        }
        Ok(geom)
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

/// Place every queued label at its cheapest position (fewest covered curve points, no overlap
/// with other labels, inside its plot; two rows cost a little more than one), in order, and draw
/// it on a white box.
fn place_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &Sizes,
    jobs: Vec<LabelJob>,
    obstacles: &mut Obstacles,
) -> Result<(), ChartError> {
    let base = area.get_base_pixel();
    let f = font(s.label);
    for (i, job) in jobs.iter().enumerate() {
        let owner = if job.owner == NO_OWNER { i } else { job.owner };
        let mut best: Option<(usize, Rect, Vec<String>, i32)> = None;
        let variants = if job.fixed.is_empty() {
            label_variants(&job.text)
        } else {
            vec![vec![job.text.clone()]]
        };
        for (v, rows) in variants.into_iter().enumerate() {
            let mut tw = 0;
            let mut row_h = 0;
            for r in &rows {
                let (w, h) = area.estimate_text_size(r, &f)?;
                tw = tw.max(w as i32 + 8);
                row_h = row_h.max(h as i32 + 2);
            }
            let th = row_h * rows.len() as i32 + 4;
            let mut anchors = job.fixed.clone();
            for &l in &job.lines {
                anchors.extend(line_anchors(l, (tw, th)).into_iter().map(|a| (a, l.2)));
            }
            for ((x, y), plot) in anchors {
                let mut r = Rect {
                    x0: x,
                    y0: y,
                    x1: x + tw,
                    y1: y + th,
                };
                // Slide back inside the plot where it fits.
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
                let outside = if r.inside(&plot) { 0 } else { 500 };
                let cost = obstacles.cost(&r, owner) + outside + 3 * v;
                if best.as_ref().is_none_or(|b| cost < b.0) {
                    best = Some((cost, r, rows.clone(), row_h));
                }
            }
        }
        let Some((_, r, rows, row_h)) = best else {
            continue;
        };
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
        obstacles.boxes.push(r);
    }
    Ok(())
}

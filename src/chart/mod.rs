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
//! [`Figure`] of panels, each with curves ([`Series`]), straight reference lines
//! ([`Line`](figure::Line)), shaded bands and candidate marks, in display units (cm, N, kN/m, °).
//! One drawing path draws any figure with plotters on any backend (SVG, bitmap), so every chart
//! shares one look:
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
//!
//! ## Files
//! This file holds the public types and entry points (chart kinds, [`Chart`], the render
//! functions, the thesis figures, the font). The rest is split by responsibility:
//!
//! - `figure.rs`: the data model a chart kind fills in (`Figure`, `Panel`, `Series`, …);
//! - `shared.rs`: what the kinds compute alike (chosen candidates, axis values, curve clean-up,
//!   round ranges, number formatting);
//! - `draw.rs`: the figure layouts and legends; `panel.rs`: drawing one panel;
//! - `style.rs`: sizes, fonts, palette, markers and dash patterns;
//! - `labels.rs`: placing the line and band labels where they cover the fewest curve points;
//! - `output.rs`: SVG text with panel frames, RGB pixels and PNG encoding.

mod braid_angle;
mod candidate;
mod concentric;
pub mod control;
mod draw;
mod end_fixture;
mod figure;
mod isometric;
mod labels;
pub mod marks;
mod output;
mod panel;
pub mod residuals;
mod shared;
mod style;
pub mod timeseries;

pub use braid_angle::BraidAngleParams;
pub use candidate::CandidateParams;
pub use concentric::ConcentricParams;
pub use end_fixture::EndFixtureParams;
pub use isometric::IsometricParams;

pub(crate) use figure::{Band, Figure, Layout, LineKind, Panel, Series};
pub(crate) use shared::{
    Sealed, chosen, clip_y, cm, force_at, force_of, kpa, linspace, longest_run, marked_candidates,
    model_name, nearest, nice_max, nice_range, pick_values, rank_name, trim, turns, until_negative,
    with_value,
};

use crate::model::ModelError;
use crate::spec::{DesignSpec, SpecError};
use crate::sweep::SweepState;
use plotters::coord::Shift;
use plotters::prelude::*;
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
        let (svg_file, inline) = self.svg_inline(dir, format)?;
        let mut files: Files = svg_file.into_iter().collect();
        if format.png() {
            files.push((self.file(dir, "png"), self.png()?));
        }
        Ok((files, inline))
    }

    /// The chart's file with extension `ext` under `dir` (`<dir>/<name>.<ext>`, or
    /// `<name>.<ext>` when `dir` is empty).
    fn file(&self, dir: &str, ext: &str) -> String {
        if dir.is_empty() {
            format!("{}.{ext}", self.name)
        } else {
            format!("{dir}/{}.{ext}", self.name)
        }
    }

    /// The SVG, drawn once: its file under `dir` when `format` has SVG, and the chart for a page.
    fn svg_inline(
        &self,
        dir: &str,
        format: OutputFormat,
    ) -> Result<(Option<File>, InlineChart), ChartError> {
        let (svg, panels) = self.svg_framed()?;
        let file = format
            .svg()
            .then(|| (self.file(dir, "svg"), svg.clone().into_bytes()));
        let inline = InlineChart {
            chart: self.clone(),
            svg,
            panels,
        };
        Ok((file, inline))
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

/// A rendered file: (relative path, contents).
pub type File = (String, Vec<u8>);

/// Rendered files.
pub type Files = Vec<File>;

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
pub fn render_spec_inline(
    spec: &DesignSpec,
    state: &SweepState,
    format: OutputFormat,
) -> Result<(Files, Vec<String>, Vec<InlineChart>), ChartError> {
    let (files, skipped, inline, ()) = render_spec_alongside(spec, state, format, |_, _| ())?;
    Ok((files, skipped, inline))
}

/// The charts left out of a run rather than failing it: nothing to draw for this spec, or a
/// model that cannot be evaluated there (a failure of the drawing itself is an error).
fn skippable(e: &ChartError) -> bool {
    matches!(
        e,
        ChartError::NoData(..) | ChartError::NotApplicable { .. } | ChartError::Model(_)
    )
}

/// [`render_spec_inline`], and `alongside` run on the calling thread with the page's charts and
/// the skipped ones as soon as the SVGs are drawn (a design run renders its page and reports
/// there).
///
/// Drawing is the largest fixed cost of a design run: the four charts of
/// `benches/specs/full-stroke-6.6m.toml` take about 40 ms on one thread as SVG and PNG, next to
/// a sweep of about 55 ms on two. The PNGs need no SVG and the page needs no PNG, so the PNGs are
/// drawn on the thread pool the sweep used (idle by now), one chart per task, while this thread
/// draws the SVGs and runs `alongside`. The charts' data is computed first, in order (a
/// millisecond or two; the sweep state is not `Sync`), and every result is collected in the
/// charts' fixed order, so the files are the same bytes on any thread count. The drawing of each
/// chart stays sequential. Files: the SVGs, then the PNGs, each in chart order.
pub fn render_spec_alongside<T>(
    spec: &DesignSpec,
    state: &SweepState,
    format: OutputFormat,
    alongside: impl FnOnce(&[InlineChart], &[String]) -> T,
) -> Result<(Files, Vec<String>, Vec<InlineChart>, T), ChartError> {
    use rayon::prelude::*;
    // Each chart, or why it is left out.
    let mut charts: Vec<Result<Chart, String>> = Vec::new();
    for kind in ChartKind::for_spec(spec, state) {
        match Chart::for_spec(kind, spec, state) {
            Ok(c) => charts.push(Ok(c)),
            Err(e) if skippable(&e) => charts.push(Err(e.to_string())),
            Err(e) => return Err(e),
        }
    }
    let drawable: Vec<&Chart> = charts.iter().filter_map(|c| c.as_ref().ok()).collect();
    let mut pngs: Vec<Result<Vec<u8>, ChartError>> = Vec::new();
    let mut files = Vec::new();
    let mut skipped = Vec::new();
    let mut inline = Vec::new();
    // Per drawable chart: whether its SVG was drawn (and its PNG is kept).
    let mut svg_drawn = Vec::with_capacity(drawable.len());
    let done = rayon::in_place_scope(|scope| {
        if format.png() {
            let (drawable, pngs) = (&drawable, &mut pngs);
            scope.spawn(move |_| {
                *pngs = drawable
                    .par_iter()
                    .with_max_len(1)
                    .map(|c| c.png())
                    .collect();
            });
        }
        for chart in &charts {
            let drawn = match chart {
                Ok(c) => c.svg_inline(CHART_DIR, format),
                Err(why) => {
                    skipped.push(why.clone());
                    continue;
                }
            };
            svg_drawn.push(drawn.is_ok());
            match drawn {
                Ok((file, i)) => {
                    files.extend(file);
                    inline.push(i);
                }
                Err(e) if skippable(&e) => skipped.push(e.to_string()),
                Err(e) => return Err(e),
            }
        }
        Ok(alongside(&inline, &skipped))
    });
    let out = done?;
    // A chart whose SVG was drawn has its PNG (the same drawing on another backend); one whose SVG
    // was skipped has none.
    for ((c, png), svg_ok) in drawable.iter().zip(pngs).zip(svg_drawn) {
        if svg_ok {
            files.push((c.file(CHART_DIR, "png"), png?));
        }
    }
    Ok((files, skipped, inline, out))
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

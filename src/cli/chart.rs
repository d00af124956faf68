//! `bpm chart`: arguments and the drawing of one chart kind or the thesis figures.

use super::*;
use crate::sweep::Shard;
use clap::ValueEnum;

/// `bpm chart` arguments.
#[derive(Debug, clap::Args)]
pub struct ChartArgs {
    /// concentric, isometric, braid-angle, end-fixture, candidate, or thesis.
    #[arg(value_name = "KIND")]
    pub kind: String,
    /// The requirement spec (not needed for `thesis`).
    #[arg(long, value_name = "FILE")]
    pub spec: Option<PathBuf>,
    /// Output folder (default ./charts for `thesis`, ./bpm-out/<spec name>-chart-<kind>
    /// otherwise).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// svg, png or both.
    #[arg(long, value_enum, default_value_t = ChartFormatArg::Both)]
    pub format: ChartFormatArg,
}

/// `--format` of `bpm chart`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ChartFormatArg {
    /// SVG only.
    Svg,
    /// PNG only.
    Png,
    /// Both.
    Both,
}

pub(super) fn chart(args: ChartArgs, ctx: Ctx) -> Result<(), CliError> {
    use crate::chart::OutputFormat;
    let format = match args.format {
        ChartFormatArg::Svg => OutputFormat::Svg,
        ChartFormatArg::Png => OutputFormat::Png,
        ChartFormatArg::Both => OutputFormat::Both,
    };
    let drawn = if args.kind == "thesis" {
        thesis_figures(format)?
    } else {
        spec_chart(&args, format)?
    };
    let out = args.out.clone().unwrap_or(drawn.default_out);
    // The library names files `charts/<name>.<ext>`; here the folder is the user's.
    let files: Vec<(String, Vec<u8>)> = drawn
        .files
        .into_iter()
        .map(|(p, b)| {
            (
                p.strip_prefix("charts/").map_or(p.clone(), str::to_string),
                b,
            )
        })
        .collect();
    let inputs: Vec<crate::output::Input> = drawn
        .inputs
        .iter()
        .map(|p| crate::output::Input {
            path: p,
            flag: "--spec",
        })
        .collect();
    write_result(ctx, &out, &drawn.owner, &files, &inputs)
}

/// What `bpm chart` writes: its files (named `charts/…`), the folder they go to without
/// `--out`, who owns that folder, and the input files it must not overwrite.
struct Drawn {
    files: Vec<(String, Vec<u8>)>,
    default_out: PathBuf,
    owner: crate::output::Owner,
    inputs: Vec<PathBuf>,
}

fn chart_internal(e: crate::chart::ChartError) -> CliError {
    CliError::Internal(e.into())
}

/// `bpm chart thesis`: Figs. 6-1 to 6-5 with the thesis's parameters, and their page.
fn thesis_figures(format: crate::chart::OutputFormat) -> Result<Drawn, CliError> {
    use crate::chart;
    let mut files = Vec::new();
    let mut inline = Vec::new();
    for c in chart::thesis_charts().map_err(chart_internal)? {
        let (f, i) = c
            .render_framed(chart::CHART_DIR, format)
            .map_err(chart_internal)?;
        files.extend(f);
        inline.push(i);
    }
    let page = crate::report::html::design::FiguresPage {
        charts: &inline,
        svg_files: format.svg(),
    };
    files.push((
        format!("{}/{}", chart::CHART_DIR, crate::report::html::FILE),
        crate::report::html::render(&page).into_bytes(),
    ));
    Ok(Drawn {
        files,
        default_out: PathBuf::from("charts"),
        owner: crate::output::Owner::new("chart", "thesis figures 6-1 to 6-5"),
        inputs: Vec::new(),
    })
}

/// `bpm chart KIND --spec FILE`: the spec swept, one chart of it and its page.
fn spec_chart(args: &ChartArgs, format: crate::chart::OutputFormat) -> Result<Drawn, CliError> {
    use crate::chart::{self, ChartKind};
    let kind = ChartKind::parse(&args.kind).map_err(|e| input(anyhow::anyhow!("{e}, thesis")))?;
    let Some(path) = &args.spec else {
        return Err(input(anyhow::anyhow!(
            "the {} chart needs --spec FILE (a requirement spec, e.g. specs/thesis-concentric.toml)",
            args.kind
        )));
    };
    let spec = crate::spec::load(path).map_err(input)?;
    let t0 = std::time::Instant::now();
    let st = crate::sweep::run(&spec, Shard::ALL, &|_| {});
    let info = crate::design::RunInfo {
        elapsed_s: t0.elapsed().as_secs_f64(),
        threads: rayon::current_num_threads(),
    };
    let (mut files, inline) = chart::Chart::for_spec(kind, &spec, &st)
        .and_then(|c| c.render_framed(chart::CHART_DIR, format))
        .map_err(|e| match e {
            chart::ChartError::NotApplicable { .. }
            | chart::ChartError::NoData(..)
            | chart::ChartError::Model(_) => input(e),
            other => chart_internal(other),
        })?;
    let page = crate::report::html::design::ChartPage {
        spec: &spec,
        state: &st,
        chart: &inline,
        file: format.svg().then(|| format!("{}.svg", inline.chart.name())),
        info,
    };
    files.push((
        format!("{}/{}", chart::CHART_DIR, crate::report::html::FILE),
        crate::report::html::render(&page).into_bytes(),
    ));
    let name = [slug(&spec.name), "design".into()]
        .into_iter()
        .find(|s| !s.is_empty())
        .unwrap_or_default();
    Ok(Drawn {
        files,
        default_out: PathBuf::from("bpm-out").join(format!("{name}-chart-{}", kind.name())),
        owner: crate::output::Owner::new(
            "chart",
            format!(
                "{} chart of spec {}",
                kind.name(),
                crate::output::canonical(path).display()
            ),
        ),
        inputs: vec![path.clone()],
    })
}

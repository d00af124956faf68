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
    /// Output folder (default ./charts for `thesis`, ./bpm-out/<spec name>/charts otherwise).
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

pub(super) fn chart(args: ChartArgs) -> Result<(), CliError> {
    use crate::chart::{self, ChartKind, OutputFormat};
    let format = match args.format {
        ChartFormatArg::Svg => OutputFormat::Svg,
        ChartFormatArg::Png => OutputFormat::Png,
        ChartFormatArg::Both => OutputFormat::Both,
    };
    let internal = |e: chart::ChartError| CliError::Internal(e.into());
    let (files, default_out) = if args.kind == "thesis" {
        (
            chart::thesis_figures(format).map_err(internal)?,
            PathBuf::from("charts"),
        )
    } else {
        let name = if args.kind == "candidate" {
            "candidates"
        } else {
            args.kind.as_str()
        };
        let kind = ChartKind::parse(name).map_err(|e| input(anyhow::anyhow!("{e}, thesis")))?;
        let Some(path) = &args.spec else {
            return Err(input(anyhow::anyhow!(
                "the {} chart needs --spec FILE (a requirement spec, e.g. specs/thesis-concentric.toml)",
                args.kind
            )));
        };
        let spec = crate::spec::load(path).map_err(input)?;
        let st = crate::sweep::run(&spec, Shard::ALL, &|_| {});
        let files = chart::render_one(kind, &spec, &st, format).map_err(|e| match e {
            chart::ChartError::NotApplicable { .. } => input(e),
            other => internal(other),
        })?;
        (
            files,
            PathBuf::from("bpm-out")
                .join(slug(&spec.name))
                .join("charts"),
        )
    };
    let out = args.out.unwrap_or(default_out);
    // The library names files `charts/<name>.<ext>`; here the folder is the user's.
    let files: Vec<(String, Vec<u8>)> = files
        .into_iter()
        .map(|(p, b)| {
            (
                p.strip_prefix("charts/").map_or(p.clone(), str::to_string),
                b,
            )
        })
        .collect();
    crate::design::write_all(&out, &files).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", out.display())))
    })?;
    eprintln!("wrote {} chart file(s) to {}", files.len(), out.display());
    Ok(())
}

//! `bpm calibrate` and `bpm predict`: arguments and their validation into library requests.

use super::*;
use crate::model::ModelId;
use clap::ValueEnum;

/// `bpm calibrate` arguments.
#[derive(Debug, clap::Args)]
pub struct CalibrateArgs {
    /// Measurements: length_cm|length_m, pressure_kpa (gauge), force_n [, n, d_o_cm, end_cm,
    /// bladder_cm | nominal_length_m, inner_diameter_mm].
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Starting muscle TOML (default: the rows' prototype columns).
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
    /// Parameters to fit, e.g. friction,bladder_stiffness (friction, cone, bladder_thickness,
    /// bladder_stiffness, bladder_diameter, wall, fibre_length, turns, and for a muscle with a
    /// [wall] section wall_c10, wall_c01).
    #[arg(long, value_name = "PARAMS")]
    pub fit: Option<String>,
    /// Construction of a commercial muscle (rows with nominal_length_m, inner_diameter_mm):
    /// braid (a braid over a thin bladder) or tube (fibres embedded in a thick elastomer wall,
    /// e.g. Festo DMSP; the muscle TOML gets a [wall] section).
    #[arg(long, value_name = "FAMILY", default_value = "braid")]
    pub family: String,
    /// Where to write the fitted muscle TOML (a residual chart is written beside it).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Also write the residuals as CSV.
    #[arg(long, value_name = "FILE")]
    pub residuals: Option<PathBuf>,
    /// Report on stdout as text or JSON.
    #[arg(long, value_enum, default_value_t = ReportFormatArg::Text)]
    pub format: ReportFormatArg,
}

/// `--format` of `bpm calibrate` and `bpm identify`.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ReportFormatArg {
    /// Human-readable report.
    Text,
    /// JSON.
    Json,
}

/// `bpm predict` arguments.
#[derive(Debug, clap::Args)]
pub struct PredictArgs {
    /// Muscle TOML (optional when the rows carry prototype columns).
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
    /// Points: length_cm|length_m, pressure_kpa [, force_n] [, prototype columns].
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Force model.
    #[arg(long, value_name = "ID", default_value = "force-based")]
    pub model: String,
    /// Construction of the rows' commercial muscles when no --muscle is given: braid or tube
    /// (as in `bpm calibrate --family`).
    #[arg(long, value_name = "FAMILY", default_value = "braid")]
    pub family: String,
    /// Output CSV (default: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Add the prediction band at this level (e.g. "90 %"): columns force_lo_n, force_hi_n,
    /// from the model's discrepancy on the built-in thesis tables at each row's L/L_y.
    #[arg(long, value_name = "LEVEL")]
    pub band: Option<String>,
}

/// One warning line on stderr when rows lie outside the validity envelope (the CSV's `envelope`
/// column says which and how far).
pub(super) fn warn_outside(source: &str, outside: &[(usize, String)]) {
    if let Some((row, what)) = outside.first() {
        eprintln!(
            "warning: {source}: {} row(s) outside the envelope the model was validated on (the \
             `envelope` column says which); first, row {row}: {what}",
            outside.len()
        );
    }
}

fn family(s: &str) -> Result<crate::calibrate::Family, CliError> {
    crate::calibrate::Family::parse(s).map_err(|e| input(anyhow::anyhow!("--family: {e}")))
}

fn calibrate_error(e: crate::calibrate::CalibrateError) -> CliError {
    match e {
        crate::calibrate::CalibrateError::Numerical { .. } => CliError::Internal(e.into()),
        other => input(other),
    }
}

pub(super) fn calibrate(args: CalibrateArgs, ctx: Ctx) -> Result<(), CliError> {
    use crate::calibrate::{self as cal, CalibrationData, CalibrationRequest, Param};
    let family = family(&args.family)?;
    let data = CalibrationData::read(&args.data)
        .map_err(calibrate_error)?
        .in_family(family);
    let start = args
        .muscle
        .as_deref()
        .map(crate::muscle_file::load)
        .transpose()
        .map_err(input)?;
    let fit = match &args.fit {
        Some(list) => Param::parse_list(list).map_err(|e| input(anyhow::anyhow!("--fit: {e}")))?,
        None => data.default_fit(),
    };
    let c = cal::calibrate(&data, &CalibrationRequest { start, fit }).map_err(calibrate_error)?;
    // Everything is rendered before anything is written.
    let toml = crate::muscle_file::to_toml(&c.muscle, &c.toml_header());
    let stem = args
        .out
        .file_stem()
        .map_or("calibration".into(), |s| s.to_string_lossy().to_string());
    let chart_stem = format!("{stem}-residuals");
    let (charts, inline) = crate::chart::residuals::render_framed(&c, &chart_stem)
        .map_err(|e| CliError::Internal(e.into()))?;
    let html = crate::report::html::render(&crate::report::html::calibrate::CalibratePage {
        cal: &c,
        report: &c.report(),
        chart: Some((&inline, format!("{chart_stem}.svg"))),
    });
    let dir = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."))
        .to_path_buf();
    let mut files: Vec<(PathBuf, Vec<u8>)> = vec![(args.out.clone(), toml.into_bytes())];
    let mut roles = vec!["--out (the fitted muscle)".to_string()];
    for (name, b) in charts {
        roles.push(format!("the residual chart {name} beside --out"));
        files.push((dir.join(name), b));
    }
    // The page beside the muscle: <stem>.html.
    files.push((dir.join(format!("{stem}.html")), html.into_bytes()));
    roles.push(format!("the page {stem}.html beside --out"));
    if let Some(r) = &args.residuals {
        files.push((r.clone(), c.residuals_csv().into_bytes()));
        roles.push("--residuals".into());
    }
    // Two of them on one path would leave one and lose the other: refused before writing.
    let named: Vec<(&std::path::Path, &str)> = files
        .iter()
        .zip(&roles)
        .map(|((p, _), r)| (p.as_path(), r.as_str()))
        .collect();
    crate::output::check_distinct(&named).map_err(super::output_error)?;
    let inputs = data_and_muscle(&args.data, args.muscle.as_deref());
    write_files(ctx, &files, &inputs)?;
    let text = match args.format {
        ReportFormatArg::Text => c.report(),
        ReportFormatArg::Json => {
            serde_json::to_string_pretty(&c).map_err(|e| CliError::Internal(e.into()))? + "\n"
        }
    };
    write_stdout(&text)
}

/// The inputs no output may replace: the data and the starting muscle.
fn data_and_muscle<'a>(
    data: &'a std::path::Path,
    muscle: Option<&'a std::path::Path>,
) -> Vec<crate::output::Input<'a>> {
    let mut inputs = vec![crate::output::Input {
        path: data,
        flag: "--data",
    }];
    if let Some(m) = muscle {
        inputs.push(crate::output::Input {
            path: m,
            flag: "--muscle",
        });
    }
    inputs
}

pub(super) fn predict(args: PredictArgs, ctx: Ctx) -> Result<(), CliError> {
    let model = ModelId::parse(&args.model).map_err(|e| input(anyhow::anyhow!("--model: {e}")))?;
    let muscle = args
        .muscle
        .as_deref()
        .map(crate::muscle_file::load)
        .transpose()
        .map_err(input)?;
    let family = family(&args.family)?;
    let band = match args.band.as_deref() {
        None => None,
        Some(text) => {
            let level = super::validate::parse_band_level(text)?;
            let law = crate::validate::band::builtin_force_law(model)
                .map_err(|e| CliError::Internal(e.into()))?;
            Some((level, law))
        }
    };
    let text = read_text(&args.data, crate::input::Kind::Csv)?;
    let predicted = crate::calibrate::predict_csv_banded(
        muscle.as_ref(),
        model,
        family,
        &args.data.display().to_string(),
        &text,
        band.as_ref().map(|(l, d)| (*l, d)),
        Some(
            crate::validate::envelope::builtin()
                .map_err(|e| CliError::Internal(anyhow::anyhow!(e)))?,
        ),
    )
    .map_err(calibrate_error)?;
    warn_outside(&args.data.display().to_string(), &predicted.outside);
    let out = predicted.csv;
    let inputs = data_and_muscle(&args.data, args.muscle.as_deref());
    match &args.out {
        Some(path) => write_files(ctx, &[(path.clone(), out.into_bytes())], &inputs),
        None => write_stdout(&out),
    }
}

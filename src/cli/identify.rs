//! `bpm identify`: arguments and their validation into an identification request.

use super::*;

/// `bpm identify` arguments.
#[derive(Debug, clap::Args)]
pub struct IdentifyArgs {
    /// Time series CSV (e.g. the timeseries.csv of `bpm simulate`).
    #[arg(long, value_name = "FILE")]
    pub data: PathBuf,
    /// Input column (e.g. pressure_kpa).
    #[arg(long, value_name = "COL")]
    pub input: String,
    /// Output column (e.g. contraction_cm).
    #[arg(long, value_name = "COL")]
    pub output: String,
    /// ARX order.
    #[arg(long, value_name = "K", default_value_t = 2)]
    pub order: usize,
    /// Fraction of the series held out at its end for validation.
    #[arg(long, value_name = "FRACTION", default_value_t = 0.3)]
    pub validate: f64,
    /// Sample time (default: from the t_s column), e.g. "0.01 s".
    #[arg(long, value_name = "TIME")]
    pub dt: Option<String>,
    /// Keep every K-th sample (a 10 ms simulation is best identified at 0.1 s: --decimate 10).
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub decimate: usize,
    /// Report on stdout as text or JSON (coefficients, transfer function, discretisation,
    /// poles, stability, condition number, warnings). Warnings also go to stderr.
    #[arg(long, value_enum, default_value_t = ReportFormatArg::Text)]
    pub format: ReportFormatArg,
}

pub(super) fn identify(args: IdentifyArgs, _ctx: Ctx) -> Result<(), CliError> {
    use crate::calibrate::identify as id;
    let dt = args
        .dt
        .as_deref()
        .map(|t| quantity("dt", t, crate::units::Dimension::Time))
        .transpose()?;
    if args.decimate == 0 {
        return Err(input(anyhow::anyhow!(
            "--decimate: must be at least 1, e.g. --decimate 10"
        )));
    }
    let text = read_text(&args.data, crate::input::Kind::Csv)?;
    let series = id::parse_series(
        &args.data.display().to_string(),
        &text,
        &args.input,
        &args.output,
        dt,
    )
    .map_err(input)?;
    let series = series.decimate(args.decimate);
    let result = id::identify(&series, args.order, Some(args.validate)).map_err(input)?;
    // Loud, whatever the format: an unstable or ill-conditioned model must not pass unnoticed.
    for w in &result.warnings {
        eprintln!("warning: {w}");
    }
    let text = match args.format {
        ReportFormatArg::Text => result.report(),
        ReportFormatArg::Json => result.to_json().map_err(|e| CliError::Internal(e.into()))?,
    };
    write_stdout(&text)
}

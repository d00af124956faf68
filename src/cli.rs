//! The command line: clap parses raw arguments here, and they are validated into the library's
//! typed requests before anything runs. Library modules never see clap types.
//!
//! Errors are split by who must act: [`CliError::Input`] (the user's file, flag or value is
//! wrong: exit code 2) and [`CliError::Internal`] (a bug or an environment failure: exit code 1).

use crate::data::{self, CONCENTRIC_CSV, ISOMETRIC_CSV};
use crate::model::ModelId;
use crate::report::Format;
use crate::validate::{self, CONCENTRIC_COLUMNS, ISOMETRIC_COLUMNS};
use clap::{Parser, Subcommand, ValueEnum};
use std::io::Write;
use std::path::PathBuf;

/// Design braided pneumatic (McKibben) muscles from requirements, with physics checked against
/// measurements.
#[derive(Debug, Parser)]
#[command(name = "bpm", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Put every static model next to measured data (the thesis tables by default).
    Validate(ValidateArgs),
}

/// `bpm validate` arguments, as typed by the user.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Isometric CSV: n,d_o_cm,end_cm,pressure_kpa,length_cm[,max_force_n][,bladder_cm].
    #[arg(long, value_name = "FILE")]
    pub isometric: Option<PathBuf>,
    /// Concentric CSV: n,d_o_cm,end_cm,supply_kpa,mass_kg,bladder_cm,deflated_length_cm[,contraction_cm].
    #[arg(long, value_name = "FILE")]
    pub concentric: Option<PathBuf>,
    /// Model id (repeatable): chou-hannaford, tsagarakis-caldwell, tondu-lopez, force-based.
    /// Default: all of them.
    #[arg(long = "model", value_name = "ID")]
    pub models: Vec<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = FormatArg::Table)]
    pub format: FormatArg,
}

/// `--format` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FormatArg {
    /// Aligned text table.
    Table,
    /// CSV, one line per row and model.
    Csv,
    /// One JSON object.
    Json,
}

impl From<FormatArg> for Format {
    fn from(f: FormatArg) -> Format {
        match f {
            FormatArg::Table => Format::Table,
            FormatArg::Csv => Format::Csv,
            FormatArg::Json => Format::Json,
        }
    }
}

/// A failure, classified by exit code.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: exit code 2.
    Input(anyhow::Error),
    /// Internal failure: exit code 1.
    Internal(anyhow::Error),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
        }
    }
    /// The underlying error with its causes.
    pub fn error(&self) -> &anyhow::Error {
        match self {
            CliError::Input(e) | CliError::Internal(e) => e,
        }
    }
}

fn input<E: Into<anyhow::Error>>(e: E) -> CliError {
    CliError::Input(e.into())
}

/// A validated `bpm validate` request.
struct ValidateRequest {
    isometric: Option<data::Table>,
    concentric: Option<data::Table>,
    models: Vec<ModelId>,
    format: Format,
}

fn parse_models(raw: &[String]) -> Result<Vec<ModelId>, CliError> {
    if raw.is_empty() {
        return Ok(ModelId::ALL.to_vec());
    }
    let mut out = Vec::new();
    for r in raw {
        for id in r.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let id = ModelId::parse(id).map_err(|e| input(anyhow::anyhow!("--model: {e}")))?;
            if !out.contains(&id) {
                out.push(id);
            }
        }
    }
    // Chou–Hannaford is the reference of the comparison column; keep the user's order otherwise.
    Ok(out)
}

impl ValidateArgs {
    fn into_request(self) -> Result<ValidateRequest, CliError> {
        let models = parse_models(&self.models)?;
        let (isometric, concentric) = match (&self.isometric, &self.concentric) {
            (None, None) => (
                Some(
                    data::parse_table("built-in Tables A-5/A-6", ISOMETRIC_CSV, &ISOMETRIC_COLUMNS)
                        .map_err(|e| CliError::Internal(e.into()))?,
                ),
                Some(
                    data::parse_table(
                        "built-in Tables A-1/A-2",
                        CONCENTRIC_CSV,
                        &CONCENTRIC_COLUMNS,
                    )
                    .map_err(|e| CliError::Internal(e.into()))?,
                ),
            ),
            (iso, con) => (
                iso.as_deref()
                    .map(|p| data::read_table(p, &ISOMETRIC_COLUMNS))
                    .transpose()
                    .map_err(input)?,
                con.as_deref()
                    .map(|p| data::read_table(p, &CONCENTRIC_COLUMNS))
                    .transpose()
                    .map_err(input)?,
            ),
        };
        Ok(ValidateRequest {
            isometric,
            concentric,
            models,
            format: self.format.into(),
        })
    }
}

fn write_stdout(text: &str) -> Result<(), CliError> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        // A closed pipe (`bpm validate | head`) is not a failure.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError::Internal(
            anyhow::Error::new(e).context("writing to stdout"),
        )),
    }
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Validate(args) => {
            let req = args.into_request()?;
            let v =
                validate::validate(req.isometric.as_ref(), req.concentric.as_ref(), &req.models);
            write_stdout(&req.format.renderer().render(&v))
        }
    }
}

//! The command line: clap parses raw arguments here, and they are validated into the library's
//! typed requests before anything runs. Library modules never see clap types.
//!
//! Errors are split by who must act: [`CliError::Input`] (the user's file, flag or value is
//! wrong: exit code 2) and [`CliError::Internal`] (a bug or an environment failure: exit code 1).

use clap::{Parser, Subcommand};
use std::io::Write;
use std::path::PathBuf;

mod calibrate;
mod chart;
mod design;
mod identify;
mod simulate;
mod validate;

pub use calibrate::{CalibrateArgs, PredictArgs, ReportFormatArg};
pub use chart::{ChartArgs, ChartFormatArg};
pub use design::{BUILTIN_SPEC, DesignArgs, MergeArgs, slug};
pub use identify::IdentifyArgs;
pub use simulate::{AreaBasisArg, SimulateArgs};
pub use validate::{FormatArg, ValidateArgs};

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
    /// Sweep the design space of one or more requirement specs and rank candidate muscles.
    Design(DesignArgs),
    /// Combine the output folders of `bpm design --shard K/N` into one unsharded result.
    Merge(MergeArgs),
    /// Simulate a muscle lifting a hanging mass on its valves (or the constant-volume tank test).
    Simulate(Box<SimulateArgs>),
    /// Draw one design chart for a spec, or `thesis` to redraw Figs. 6-1 to 6-5.
    Chart(ChartArgs),
    /// Fit physical parameters of the force-based model to measured isometric forces.
    Calibrate(CalibrateArgs),
    /// Predict the force of each row of a CSV with a muscle (adds predicted_force_n, error_pct).
    Predict(PredictArgs),
    /// Identify an ARX model (and its transfer function) from a time series.
    Identify(IdentifyArgs),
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

fn quantity(flag: &str, text: &str, dim: crate::units::Dimension) -> Result<f64, CliError> {
    crate::units::parse_quantity(text, dim).map_err(|e| input(anyhow::anyhow!("--{flag}: {e}")))
}

fn read_text(path: &std::path::Path) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|e| input(anyhow::anyhow!("{}: cannot read: {e}", path.display())))
}

fn write_one(path: &std::path::Path, bytes: Vec<u8>) -> Result<(), CliError> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .ok_or_else(|| input(anyhow::anyhow!("{}: not a file name", path.display())))?;
    crate::design::write_all(dir, &[(name, bytes)]).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", path.display())))
    })
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Validate(args) => validate::validate(args),
        Command::Design(args) => design::design(args),
        Command::Merge(args) => design::merge(args),
        Command::Simulate(args) => simulate::simulate(*args),
        Command::Chart(args) => chart::chart(args),
        Command::Calibrate(args) => calibrate::calibrate(args),
        Command::Predict(args) => calibrate::predict(args),
        Command::Identify(args) => identify::identify(args),
    }
}

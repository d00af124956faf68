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
mod control;
mod design;
mod export;
mod identify;
mod simulate;
mod validate;

pub use calibrate::{CalibrateArgs, PredictArgs, ReportFormatArg};
pub use chart::{ChartArgs, ChartFormatArg};
pub use control::{ControlArgs, ControlCommand};
pub use design::{BUILTIN_SPEC, DesignArgs, MergeArgs, slug};
pub use export::{ExportArgs, ExportFormatArg, FrictionArg};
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
    /// Flags every subcommand takes.
    #[command(flatten)]
    pub common: CommonArgs,
}

/// Flags that every subcommand takes, before or after its name.
#[derive(Debug, clap::Args)]
pub struct CommonArgs {
    /// Print only results and errors: no progress, no `wrote …` lines.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Worker threads for the sweep, the speed search and the model evaluations (default: one
    /// per core). Results do not depend on it.
    #[arg(long, value_name = "N", global = true)]
    pub threads: Option<usize>,
    /// Replace a result folder that another command or another spec wrote, or write into a
    /// non-empty folder that bpm did not write (its other files are left alone).
    #[arg(long, global = true)]
    pub force: bool,
}

/// The validated common flags, passed to every command.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ctx {
    /// `--quiet`.
    pub quiet: bool,
    /// `--force`.
    pub force: bool,
}

impl Ctx {
    /// A note for the user on stderr (silenced by `--quiet`).
    pub fn note(&self, text: &str) {
        if !self.quiet {
            eprintln!("{text}");
        }
    }
}

/// Largest `--threads`.
pub const MAX_THREADS: usize = 1024;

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
    /// Export a muscle to OpenSim, MuJoCo or a force map, with the fit error of each form.
    Export(ExportArgs),
    /// Closed-loop control of the contraction (thesis chapter 9): design, analyze, simulate.
    Control(ControlArgs),
}

/// A failure, classified by exit code: 1 internal or I/O, 2 bad input, 3 no feasible design.
#[derive(Debug)]
pub enum CliError {
    /// Bad input: exit code 2.
    Input(anyhow::Error),
    /// The run succeeded but a spec has no feasible design: exit code 3. Its results were
    /// written and its verdict printed.
    NoFeasible(anyhow::Error),
    /// Internal failure: exit code 1.
    Internal(anyhow::Error),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Input(_) => 2,
            CliError::NoFeasible(_) => 3,
            CliError::Internal(_) => 1,
        }
    }
    /// The underlying error with its causes.
    pub fn error(&self) -> &anyhow::Error {
        match self {
            CliError::Input(e) | CliError::Internal(e) | CliError::NoFeasible(e) => e,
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

fn read_text(path: &std::path::Path, kind: crate::input::Kind) -> Result<String, CliError> {
    crate::input::read_text(path, kind)
        .map_err(|e| input(anyhow::anyhow!("{}: cannot read: {e}", path.display())))
}

fn output_error(e: crate::output::OutputError) -> CliError {
    if e.is_input() {
        CliError::Input(e.into())
    } else {
        CliError::Internal(e.into())
    }
}

/// Write a result folder under the rules of [`crate::output`] and say so.
fn write_result(
    ctx: Ctx,
    dir: &std::path::Path,
    owner: &crate::output::Owner,
    files: &[(String, Vec<u8>)],
    inputs: &[crate::output::Input],
) -> Result<(), CliError> {
    crate::output::write_result(dir, owner, files, inputs, ctx.force).map_err(output_error)?;
    ctx.note(&format!("wrote {}", dir.display()));
    Ok(())
}

/// Write single output files, none of which may be an input, and say so.
fn write_files(
    ctx: Ctx,
    files: &[(PathBuf, Vec<u8>)],
    inputs: &[crate::output::Input],
) -> Result<(), CliError> {
    crate::output::write_files(files, inputs).map_err(output_error)?;
    for (p, _) in files {
        ctx.note(&format!("wrote {}", p.display()));
    }
    Ok(())
}

fn set_threads(n: Option<usize>) -> Result<(), CliError> {
    let Some(n) = n else { return Ok(()) };
    if n == 0 || n > MAX_THREADS {
        return Err(input(anyhow::anyhow!(
            "--threads: must be a whole number from 1 to {MAX_THREADS}, got {n}; e.g. --threads 2"
        )));
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build_global()
        .map_err(|e| CliError::Internal(anyhow::Error::new(e).context("starting the thread pool")))
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    set_threads(cli.common.threads)?;
    let ctx = Ctx {
        quiet: cli.common.quiet,
        force: cli.common.force,
    };
    match cli.command {
        Command::Validate(args) => validate::validate(args),
        Command::Design(args) => design::design(args, ctx),
        Command::Merge(args) => design::merge(args, ctx),
        Command::Simulate(args) => simulate::simulate(*args, ctx),
        Command::Chart(args) => chart::chart(args, ctx),
        Command::Calibrate(args) => calibrate::calibrate(args, ctx),
        Command::Predict(args) => calibrate::predict(args, ctx),
        Command::Identify(args) => identify::identify(args, ctx),
        Command::Export(args) => export::export(args, ctx),
        Command::Control(args) => control::control(args, ctx),
    }
}

//! The command line: clap parses raw arguments here, and they are validated into the library's
//! typed requests before anything runs. Library modules never see clap types.
//!
//! Errors are split by who must act: [`CliError::Input`] (the user's file, flag or value is
//! wrong: exit code 2) and [`CliError::Internal`] (a bug or an environment failure: exit code 1).

use crate::data::{self, CONCENTRIC_CSV, ISOMETRIC_CSV};
use crate::model::ModelId;
use crate::report::Format;
use crate::sweep::Shard;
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
    /// bladder_stiffness, bladder_diameter, wall, fibre_length, turns).
    #[arg(long, value_name = "PARAMS")]
    pub fit: Option<String>,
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

/// `--format` of `bpm calibrate`.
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
    /// Output CSV (default: stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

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
}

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

/// `bpm simulate` arguments, as typed.
#[derive(Debug, clap::Args)]
pub struct SimulateArgs {
    /// A thesis prototype code with the doumit-pet braid, e.g. n2_D1.9_E1.3_B2.0.
    #[arg(long, value_name = "CODE", conflicts_with = "muscle", required_unless_present_any = ["muscle", "tank"])]
    pub prototype: Option<String>,
    /// A muscle TOML (as `bpm design` exports for a candidate).
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
    /// Supply pressure, gauge (e.g. 207kPa).
    #[arg(long, allow_hyphen_values = true, value_name = "PRESSURE")]
    pub supply: String,
    /// Hanging mass (e.g. 4.6kg).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "MASS",
        default_value = "4.6 kg"
    )]
    pub mass: String,
    /// Inlet valve effective area, fully open (e.g. 0.00258cm2).
    #[arg(long, allow_hyphen_values = true, value_name = "AREA")]
    pub inlet_area: String,
    /// Exhaust valve effective area, fully open (default: the inlet area).
    #[arg(long, allow_hyphen_values = true, value_name = "AREA")]
    pub exhaust_area: Option<String>,
    /// How the areas were identified: `absolute` (physical orifice areas) or `gauge` (with the
    /// gauge supply pressure in the choked-flow law, as the thesis's 0.00258 cm² was).
    #[arg(long, value_enum, default_value_t = AreaBasisArg::Absolute)]
    pub area_basis: AreaBasisArg,
    /// Valve schedule, e.g. "inflate:5s,hold:2s,exhaust:3s" (default: inflate for --duration).
    #[arg(long, value_name = "PHASES")]
    pub schedule: Option<String>,
    /// Duration when no schedule is given.
    #[arg(long, value_name = "TIME", default_value = "10 s")]
    pub duration: String,
    /// Polytropic index of the gas, 1 (isothermal) to 1.4 (adiabatic).
    #[arg(long, value_name = "N", default_value_t = 1.3)]
    pub ng: f64,
    /// Deflated length with the mass hung (default: the frustum length at 20°).
    #[arg(long, value_name = "LENGTH")]
    pub deflated_length: Option<String>,
    /// Use the thesis's smoothed friction μ_d tanh(K_f v) with this K_f (e.g. "3 s/cm") instead
    /// of Coulomb friction with stick–slip events.
    #[arg(long, value_name = "K_F")]
    pub friction_sharpness: Option<String>,
    /// Run the constant-volume tank test of thesis 7.3 with this volume (e.g. 0.35L) instead.
    #[arg(long, value_name = "VOLUME")]
    pub tank: Option<String>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

/// `--area-basis` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum AreaBasisArg {
    /// Physical effective area.
    Absolute,
    /// Identified with gauge supply pressure (thesis convention).
    Gauge,
}

/// `bpm design` arguments.
#[derive(Debug, clap::Args)]
pub struct DesignArgs {
    /// Spec files (TOML). Without any, the built-in arm-prosthesis example runs.
    #[arg(value_name = "SPEC")]
    pub specs: Vec<PathBuf>,
    /// Output folder (default ./bpm-out/<spec name>; with several specs, one folder per spec inside).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Evaluate only slice K of N of the grid (e.g. 2/8), for a job array; combine with `bpm merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
    /// A muscle TOML to build the candidates from, instead of the spec's `design.muscle`.
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
}

/// `bpm merge` arguments.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output folders of the shards.
    #[arg(value_name = "DIR", required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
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
    /// A muscle TOML whose materials (friction, bladder, walls, braid coverage) replace the
    /// doumit-pet preset's for every row, e.g. one written by `bpm calibrate`.
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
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
    family: Option<crate::spec::MuscleFamily>,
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
            family: self
                .muscle
                .as_deref()
                .map(|p| {
                    crate::muscle_file::load(p)
                        .map(|m| crate::spec::MuscleFamily::from_muscle(p.display().to_string(), m))
                })
                .transpose()
                .map_err(input)?,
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

/// The built-in example spec (thesis chapter 1 arm prosthesis).
pub const BUILTIN_SPEC: (&str, &str) = (
    "built-in specs/arm-prosthesis.toml",
    include_str!("../specs/arm-prosthesis.toml"),
);

fn parse_shard(s: &str) -> Result<Shard, CliError> {
    let bad = || {
        input(anyhow::anyhow!(
            "--shard: \"{s}\" is not K/N with 1 ≤ K ≤ N, e.g. --shard 2/8"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (index, count): (u64, u64) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if index == 0 || count == 0 || index > count {
        return Err(bad());
    }
    Ok(Shard { index, count })
}

/// A folder name from a spec name: lower case, letters, digits and dashes.
pub fn slug(name: &str) -> String {
    let mut out = String::new();
    for ch in name.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    let out = out.trim_end_matches('-').to_string();
    if out.is_empty() { "design".into() } else { out }
}

fn progress_bar(total: u64, quiet: bool) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let bar = indicatif::ProgressBar::with_draw_target(
        Some(total),
        indicatif::ProgressDrawTarget::hidden(),
    );
    if !quiet && std::io::stderr().is_terminal() {
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {msg} [{bar:40}] {percent}% of {human_len} candidates, ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
    }
    bar
}

/// Where a design run writes.
enum OutDir {
    /// Exactly this folder.
    Exact(PathBuf),
    /// A folder named after the spec inside this one.
    PerSpec(PathBuf),
}

impl OutDir {
    /// `--out` as given for one spec, or `./bpm-out/<spec name>`.
    fn single(out: &Option<PathBuf>) -> OutDir {
        out.clone()
            .map_or_else(|| OutDir::PerSpec("bpm-out".into()), OutDir::Exact)
    }
}

fn design_one(
    text: &str,
    file: &str,
    base: &std::path::Path,
    out: &OutDir,
    shard: Shard,
    quiet: bool,
    muscle: Option<&std::path::Path>,
) -> Result<PathBuf, CliError> {
    let mut spec = crate::spec::parse(file, text, base).map_err(input)?;
    if let Some(path) = muscle {
        let m = crate::muscle_file::load(path).map_err(input)?;
        spec.family = crate::spec::MuscleFamily::from_muscle(path.display().to_string(), m);
    }
    let out = match out {
        OutDir::Exact(dir) => dir.clone(),
        OutDir::PerSpec(root) => root.join(slug(&spec.name)),
    };
    let total = spec.grid.candidates() / shard.count;
    let bar = progress_bar(total, quiet);
    let t0 = std::time::Instant::now();
    let visible = std::sync::atomic::AtomicBool::new(false);
    let tick = |n: u64| {
        bar.inc(n);
        // Only runs longer than about a second get a bar.
        if !quiet
            && t0.elapsed().as_secs_f64() > 1.0
            && !visible.swap(true, std::sync::atomic::Ordering::Relaxed)
        {
            use std::io::IsTerminal;
            if std::io::stderr().is_terminal() {
                bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            }
        }
    };
    bar.set_message(spec.name.clone());
    let files = crate::design::run(&spec, file, base, shard, &tick);
    bar.finish_and_clear();
    let files = files.map_err(|e| CliError::Internal(e.into()))?;
    crate::design::write_all(&out, &files).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", out.display())))
    })?;
    Ok(out)
}

fn design(args: DesignArgs) -> Result<(), CliError> {
    let shard = args
        .shard
        .as_deref()
        .map(parse_shard)
        .transpose()?
        .unwrap_or(Shard::ALL);
    let cwd = PathBuf::from(".");
    if args.specs.is_empty() {
        let dir = design_one(
            BUILTIN_SPEC.1,
            BUILTIN_SPEC.0,
            &cwd,
            &OutDir::single(&args.out),
            shard,
            args.quiet,
            args.muscle.as_deref(),
        )?;
        eprintln!("wrote {}", dir.display());
        return Ok(());
    }
    let several = args.specs.len() > 1;
    let mut failed = 0;
    for path in &args.specs {
        let file = path.display().to_string();
        let result = std::fs::read_to_string(path)
            .map_err(|e| input(anyhow::anyhow!("{file}: cannot read the spec: {e}")))
            .and_then(|text| {
                let base = path.parent().map_or(cwd.clone(), |p| {
                    if p.as_os_str().is_empty() {
                        cwd.clone()
                    } else {
                        p.to_path_buf()
                    }
                });
                let out = if several {
                    OutDir::PerSpec(args.out.clone().unwrap_or_else(|| "bpm-out".into()))
                } else {
                    OutDir::single(&args.out)
                };
                design_one(
                    &text,
                    &file,
                    &base,
                    &out,
                    shard,
                    args.quiet,
                    args.muscle.as_deref(),
                )
            });
        match result {
            Ok(dir) => eprintln!("wrote {}", dir.display()),
            Err(e) if several => {
                failed += 1;
                eprintln!("error: {}", e.error());
                if e.exit_code() == 1 {
                    return Err(e);
                }
            }
            Err(e) => return Err(e),
        }
    }
    if failed > 0 {
        return Err(input(anyhow::anyhow!(
            "{failed} of {} specs failed; the others were written",
            args.specs.len()
        )));
    }
    Ok(())
}

fn merge(args: MergeArgs) -> Result<(), CliError> {
    let files = crate::design::merge(&args.dirs).map_err(input)?;
    crate::design::write_all(&args.out, &files).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", args.out.display())))
    })?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

fn quantity(flag: &str, text: &str, dim: crate::units::Dimension) -> Result<f64, CliError> {
    crate::units::parse_quantity(text, dim).map_err(|e| input(anyhow::anyhow!("--{flag}: {e}")))
}

fn simulate(args: SimulateArgs) -> Result<(), CliError> {
    use crate::simulate::{self as sim, AreaBasis};
    use crate::units::Dimension;
    let supply = quantity("supply", &args.supply, Dimension::Pressure)?;
    let mass = quantity("mass", &args.mass, Dimension::Mass)?;
    let inlet = quantity("inlet-area", &args.inlet_area, Dimension::Area)?;
    let exhaust = args
        .exhaust_area
        .as_deref()
        .map(|a| quantity("exhaust-area", a, Dimension::Area))
        .transpose()?
        .unwrap_or(inlet);
    let schedule = match &args.schedule {
        Some(s) => sim::parse_schedule(s).map_err(|e| input(anyhow::anyhow!("--schedule: {e}")))?,
        None => vec![crate::model::dynamics::Phase {
            kind: crate::model::dynamics::PhaseKind::Inflate,
            duration_s: quantity("duration", &args.duration, Dimension::Time)?,
            opening: 1.0,
        }],
    };
    let sharpness = match &args.friction_sharpness {
        Some(k) => {
            // K_f multiplies a velocity: "3 s/cm" is 300 s/m.
            let (num, unit) = k.trim().split_once(' ').unwrap_or((k.trim(), ""));
            let x: f64 = num.trim().parse().map_err(|_| {
                input(anyhow::anyhow!(
                    "--friction-sharpness: \"{k}\" is not a number with a unit, e.g. \"3 s/cm\""
                ))
            })?;
            let factor = match unit.trim() {
                "s/m" => 1.0,
                "s/cm" => 100.0,
                "s/mm" => 1000.0,
                _ => {
                    return Err(input(anyhow::anyhow!(
                        "--friction-sharpness: unit of \"{k}\" must be s/m, s/cm or s/mm, e.g. \"3 s/cm\""
                    )));
                }
            };
            Some(x * factor)
        }
        None => None,
    };
    let (muscle, source) = match (&args.prototype, &args.muscle) {
        (Some(code), _) => {
            let (n, d_o, e, b) = sim::parse_prototype(code)
                .map_err(|e| input(anyhow::anyhow!("--prototype: {e}")))?;
            (
                crate::model::Muscle::doumit_pet(n, d_o, e, b)
                    .map_err(|e| input(anyhow::anyhow!("--prototype {code}: {e}")))?,
                code.clone(),
            )
        }
        (None, Some(path)) => (
            crate::muscle_file::load(path).map_err(input)?,
            path.display().to_string(),
        ),
        // The tank test needs no muscle; a thesis prototype stands in for the unused geometry.
        (None, None) => (
            crate::model::Muscle::doumit_pet(2.0, 0.019, 0.013, 0.02).expect("preset"),
            "tank".into(),
        ),
    };
    let deflated = match &args.deflated_length {
        Some(l) => quantity("deflated-length", l, Dimension::Length)?,
        None => sim::default_deflated_length(&muscle).map_err(|e| CliError::Internal(e.into()))?,
    };
    let basis = match args.area_basis {
        AreaBasisArg::Absolute => AreaBasis::Absolute,
        AreaBasisArg::Gauge => AreaBasis::Gauge,
    };
    let req = sim::SimRequest {
        config: sim::config(
            supply, mass, inlet, exhaust, basis, schedule, args.ng, deflated, sharpness,
        ),
        muscle,
        source,
        given_inlet_area_m2: inlet,
        area_basis: basis,
        tank_m3: args
            .tank
            .as_deref()
            .map(|v| quantity("tank", v, Dimension::Volume))
            .transpose()?,
    };
    let files = sim::run(&req).map_err(|e| match e {
        crate::model::dynamics::SimError::Model(m) => CliError::Internal(m.into()),
        other => input(other),
    })?;
    let files: Vec<(String, Vec<u8>)> = files;
    crate::design::write_all(&args.out, &files).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", args.out.display())))
    })?;
    eprintln!("wrote {}", args.out.display());
    Ok(())
}

fn chart(args: ChartArgs) -> Result<(), CliError> {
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

fn calibrate_error(e: crate::calibrate::CalibrateError) -> CliError {
    match e {
        crate::calibrate::CalibrateError::Numerical { .. } => CliError::Internal(e.into()),
        other => input(other),
    }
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

fn calibrate(args: CalibrateArgs) -> Result<(), CliError> {
    use crate::calibrate::{self as cal, CalibrationData, CalibrationRequest, Param};
    let data = CalibrationData::read(&args.data).map_err(calibrate_error)?;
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
    let charts = crate::chart::residuals::render(&c, &format!("{stem}-residuals"))
        .map_err(|e| CliError::Internal(e.into()))?;
    write_one(&args.out, toml.into_bytes())?;
    let dir = args
        .out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."))
        .to_path_buf();
    crate::design::write_all(&dir, &charts).map_err(|e| {
        CliError::Internal(anyhow::Error::new(e).context(format!("writing {}", dir.display())))
    })?;
    if let Some(r) = &args.residuals {
        write_one(r, c.residuals_csv().into_bytes())?;
    }
    let text = match args.format {
        ReportFormatArg::Text => c.report(),
        ReportFormatArg::Json => {
            serde_json::to_string_pretty(&c).map_err(|e| CliError::Internal(e.into()))? + "\n"
        }
    };
    write_stdout(&text)?;
    eprintln!(
        "wrote {} and {}/{stem}-residuals.{{svg,png}}",
        args.out.display(),
        dir.display()
    );
    Ok(())
}

fn predict(args: PredictArgs) -> Result<(), CliError> {
    let model = ModelId::parse(&args.model).map_err(|e| input(anyhow::anyhow!("--model: {e}")))?;
    let muscle = args
        .muscle
        .as_deref()
        .map(crate::muscle_file::load)
        .transpose()
        .map_err(input)?;
    let text = read_text(&args.data)?;
    let out = crate::calibrate::predict_csv(
        muscle.as_ref(),
        model,
        &args.data.display().to_string(),
        &text,
    )
    .map_err(calibrate_error)?;
    match &args.out {
        Some(path) => write_one(path, out.into_bytes()),
        None => write_stdout(&out),
    }
}

fn identify(args: IdentifyArgs) -> Result<(), CliError> {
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
    let text = read_text(&args.data)?;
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
    write_stdout(&result.report())
}

/// Run a parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Validate(args) => {
            let req = args.into_request()?;
            let v = validate::validate(
                req.isometric.as_ref(),
                req.concentric.as_ref(),
                &req.models,
                req.family.as_ref(),
            );
            write_stdout(&req.format.renderer().render(&v))
        }
        Command::Design(args) => design(args),
        Command::Merge(args) => merge(args),
        Command::Simulate(args) => simulate(*args),
        Command::Chart(args) => chart(args),
        Command::Calibrate(args) => calibrate(args),
        Command::Predict(args) => predict(args),
        Command::Identify(args) => identify(args),
    }
}

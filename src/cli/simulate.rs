//! `bpm simulate`: arguments (quantities with units) validated into a simulation request.

use super::*;
use clap::ValueEnum;

/// `bpm simulate` arguments, as typed. One of --prototype, --muscle or --tank says what is
/// simulated.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("what").required(true).multiple(true).args(["prototype", "muscle", "tank"])))]
pub struct SimulateArgs {
    /// A thesis prototype code with the doumit-pet braid, e.g. n2_D1.9_E1.3_B2.0.
    #[arg(long, value_name = "CODE", conflicts_with = "muscle")]
    pub prototype: Option<String>,
    /// A muscle TOML (as `bpm design` exports for a candidate).
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
    /// Supply, load and valves.
    #[command(flatten)]
    pub valves: ValveArgs,
    /// Valve schedule, e.g. "inflate:5s,hold:2s,exhaust:3s" (default: inflate for --duration).
    #[arg(long, value_name = "PHASES")]
    pub schedule: Option<String>,
    /// Duration when no schedule is given (at most 1e6 s in all).
    #[arg(long, value_name = "TIME", default_value = "10 s")]
    pub duration: String,
    /// Interval between the rows of the time series (default: 0.01 s, or the finest of
    /// 0.02, 0.05, 0.1, 0.2, 0.5, 1 … s that keeps the run within 20000 rows). Peak velocity and
    /// rise time are read on a 0.01 s grid whatever the interval.
    #[arg(long, value_name = "TIME")]
    pub sample_interval: Option<String>,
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
    /// Output folder (default ./bpm-out/simulate-<prototype or muscle file name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// The supply, load and valve flags of `bpm simulate` and `bpm control simulate`, as typed.
#[derive(Debug, clap::Args)]
pub struct ValveArgs {
    /// Supply pressure, gauge (e.g. 207kPa).
    #[arg(long, allow_hyphen_values = true, value_name = "PRESSURE")]
    pub supply: String,
    /// Hanging mass (at the start of a controlled run; e.g. 4.6kg).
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
}

/// [`ValveArgs`] in SI: gauge supply pressure (Pa), mass (kg), inlet and exhaust areas (m², the
/// exhaust defaulting to the inlet) and their basis.
pub(super) struct Valves {
    pub supply_pa: f64,
    pub mass_kg: f64,
    pub inlet_m2: f64,
    pub exhaust_m2: f64,
    pub basis: crate::simulate::AreaBasis,
}

impl ValveArgs {
    /// The flags in SI; a bad quantity is an input error naming its flag.
    pub(super) fn resolve(&self) -> Result<Valves, CliError> {
        use crate::units::Dimension;
        let inlet_m2 = quantity("inlet-area", &self.inlet_area, Dimension::Area)?;
        let supply_pa = quantity("supply", &self.supply, Dimension::Pressure)?;
        if supply_pa > crate::model::MAX_GAUGE_PRESSURE_PA {
            return Err(input(anyhow::anyhow!(
                "--supply {}: above 10 MPa, the highest gauge pressure bpm accepts (pneumatic \
                 muscles work below 1 MPa), e.g. --supply 207kPa",
                self.supply
            )));
        }
        Ok(Valves {
            supply_pa,
            mass_kg: quantity("mass", &self.mass, Dimension::Mass)?,
            inlet_m2,
            exhaust_m2: self
                .exhaust_area
                .as_deref()
                .map(|a| quantity("exhaust-area", a, Dimension::Area))
                .transpose()?
                .unwrap_or(inlet_m2),
            basis: match self.area_basis {
                AreaBasisArg::Absolute => crate::simulate::AreaBasis::Absolute,
                AreaBasisArg::Gauge => crate::simulate::AreaBasis::Gauge,
            },
        })
    }
}

/// The muscle of `--prototype CODE` or `--muscle FILE` and its name for reports (`None` when
/// neither is given).
pub(super) fn named_muscle(
    prototype: Option<&str>,
    muscle: Option<&std::path::Path>,
) -> Result<Option<(crate::model::Muscle, String)>, CliError> {
    Ok(match (prototype, muscle) {
        (Some(code), _) => Some((
            crate::simulate::prototype_muscle(code)
                .map_err(|e| input(anyhow::anyhow!("--prototype: {e}")))?,
            code.to_string(),
        )),
        (None, Some(path)) => Some((
            crate::muscle_file::load(path).map_err(input)?,
            path.display().to_string(),
        )),
        (None, None) => None,
    })
}

/// `--area-basis` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum AreaBasisArg {
    /// Physical effective area.
    Absolute,
    /// Identified with gauge supply pressure (thesis convention).
    Gauge,
}

pub(super) fn simulate(args: SimulateArgs, ctx: Ctx) -> Result<(), CliError> {
    use crate::simulate as sim;
    use crate::units::Dimension;
    let v = args.valves.resolve()?;
    let schedule = schedule(&args)?;
    let sharpness = args
        .friction_sharpness
        .as_deref()
        .map(friction_sharpness)
        .transpose()?;
    let (muscle, source) = match named_muscle(args.prototype.as_deref(), args.muscle.as_deref())? {
        Some(named) => named,
        // The tank test needs no muscle; a thesis prototype stands in for the unused geometry.
        None => (
            crate::model::Muscle::doumit_pet(2.0, 0.019, 0.013, 0.02).expect("preset"),
            "tank".into(),
        ),
    };
    let deflated = match &args.deflated_length {
        Some(l) => quantity("deflated-length", l, Dimension::Length)?,
        None if args.tank.is_some() => sim::default_deflated_length(&muscle).unwrap_or(0.0),
        None => sim::default_deflated_length(&muscle).map_err(|e| sim_error(e, &args))?,
    };
    let mut config = sim::config(
        v.supply_pa,
        v.mass_kg,
        v.inlet_m2,
        v.exhaust_m2,
        v.basis,
        schedule,
        args.ng,
        deflated,
        sharpness,
    );
    if let Some(dt) = &args.sample_interval {
        config.sample_interval_s = quantity("sample-interval", dt, Dimension::Time)?;
    }
    let req = sim::SimRequest {
        config,
        muscle,
        source,
        given_inlet_area_m2: v.inlet_m2,
        area_basis: v.basis,
        tank_m3: args
            .tank
            .as_deref()
            .map(|v| quantity("tank", v, Dimension::Volume))
            .transpose()?,
    };
    let files = sim::run(&req).map_err(|e| sim_error(e, &args))?;
    let files: Vec<(String, Vec<u8>)> = files;
    let mut inputs = Vec::new();
    if let Some(m) = &args.muscle {
        inputs.push(crate::output::Input {
            path: m,
            flag: "--muscle",
        });
    }
    let owner = sim_owner("simulate", args.muscle.as_deref(), &req.source);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| default_out("simulate", args.muscle.as_deref(), &req.source));
    write_result(ctx, &out, &owner, &files, &inputs)
}

/// The phases of `--schedule`, or one inflation of `--duration` at full opening.
fn schedule(args: &SimulateArgs) -> Result<Vec<crate::model::dynamics::Phase>, CliError> {
    use crate::units::Dimension;
    Ok(match &args.schedule {
        Some(s) => crate::simulate::parse_schedule(s)
            .map_err(|e| input(anyhow::anyhow!("--schedule: {e}")))?,
        None => vec![crate::model::dynamics::Phase {
            kind: crate::model::dynamics::PhaseKind::Inflate,
            duration_s: quantity("duration", &args.duration, Dimension::Time)?,
            opening: 1.0,
        }],
    })
}

/// `--friction-sharpness` K_f in s/m: it multiplies a velocity, so "3 s/cm" is 300 s/m.
fn friction_sharpness(k: &str) -> Result<f64, CliError> {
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
    Ok(x * factor)
}

/// The owner of a simulation's result folder: the command and its input, the muscle file by its
/// canonical path or the prototype by its code. Two runs of one input replace each other's
/// result; a run of another input (`specB/muscles/rank-1.toml` after `specA/muscles/rank-1.toml`,
/// which share the default folder `bpm-out/simulate-rank-1`) is refused without `--force`.
pub(super) fn sim_owner(
    command: &str,
    muscle: Option<&std::path::Path>,
    source: &str,
) -> crate::output::Owner {
    let what = if command == "simulate" {
        "a simulation"
    } else {
        "a closed-loop simulation"
    };
    let result = match muscle {
        Some(m) => format!(
            "{what} of the muscle file {}",
            crate::output::canonical(m).display()
        ),
        None => format!("{what} of the prototype {source}"),
    };
    crate::output::Owner::new(command, result)
}

/// `bpm-out/COMMAND-NAME`, NAME the slug of the muscle file's stem or, with no `--muscle`, of
/// `source` (the prototype code); the folder `simulate` and `control simulate` write by default.
pub(super) fn default_out(
    command: &str,
    muscle: Option<&std::path::Path>,
    source: &str,
) -> PathBuf {
    let name = match muscle {
        Some(m) => m
            .file_stem()
            .map_or(String::new(), |s| slug(&s.to_string_lossy())),
        None => slug(source),
    };
    PathBuf::from("bpm-out").join(format!("{command}-{name}").trim_end_matches('-'))
}

/// A simulation error as a CLI error: internal failures exit 1; input errors exit 2, prefixed
/// with the flag that set what is out of range.
fn sim_error(e: crate::model::dynamics::SimError, args: &SimulateArgs) -> CliError {
    use crate::model::dynamics::{SimError as E, StiffCause};
    let given = |flag: &str, value: &Option<String>| match value {
        Some(v) => format!("--{flag} {v}"),
        None => format!("--{flag} (default)"),
    };
    let schedule = || match &args.schedule {
        Some(s) => format!("--schedule {s}"),
        None => format!("--duration {}", args.duration),
    };
    let flag = match &e {
        // A failure of the integrator: name what was simulated, so the message says which
        // inputs to look at.
        E::Model(crate::model::ModelError::Numerical(_)) => format!(
            "the simulation of {} at --supply {}, --mass {}, --inlet-area {}",
            match (&args.prototype, &args.muscle) {
                (Some(code), _) => format!("--prototype {code}"),
                (None, Some(path)) => format!("--muscle {}", path.display()),
                (None, None) => "the muscle".into(),
            },
            args.valves.supply,
            args.valves.mass,
            args.valves.inlet_area
        ),
        // A model error here comes from the muscle the user gave (a file or a code): bad input.
        E::Model(_) | E::Input(_) | E::CannotLift { .. } => return input(e),
        E::TooManySamples { .. } => given("sample-interval", &args.sample_interval),
        E::TooLong { .. } => schedule(),
        E::DeflatedLength { .. } => match &args.deflated_length {
            Some(l) => format!("--deflated-length {l}"),
            None => {
                "the default --deflated-length (the frustum length at the braid angle as made, 20°)"
                    .into()
            }
        },
        E::Muscle { .. } => match (&args.prototype, &args.muscle) {
            (Some(code), _) => format!("--prototype {code}"),
            (None, Some(path)) => format!("--muscle {}", path.display()),
            (None, None) => "the muscle".into(),
        },
        E::StepBudget { cause, .. } => match cause {
            StiffCause::InletValve => format!("--inlet-area {}", args.valves.inlet_area),
            StiffCause::ExhaustValve => match &args.valves.exhaust_area {
                Some(a) => format!("--exhaust-area {a}"),
                None => format!(
                    "--exhaust-area (default: --inlet-area {})",
                    args.valves.inlet_area
                ),
            },
            StiffCause::FrictionSharpness => given("friction-sharpness", &args.friction_sharpness),
            StiffCause::Duration => schedule(),
        },
    };
    input(anyhow::anyhow!("{flag}: {e}"))
}

//! `bpm export`: a muscle to a force map, an OpenSim model or a MuJoCo model.

use super::*;
use crate::export::{self, Format, OperatingRange, RangeFlags};
use crate::model::Motion;
use crate::units::Dimension;
use clap::ValueEnum;

/// `bpm export` arguments. One of --muscle or --prototype says what is exported.
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("what").required(true).args(["muscle", "prototype"])))]
pub struct ExportArgs {
    /// A muscle TOML (as `bpm design` writes for a candidate or `bpm calibrate` fits).
    #[arg(long, value_name = "FILE")]
    pub muscle: Option<PathBuf>,
    /// A thesis prototype code with the doumit-pet braid, e.g. n2_D1.9_E2.5_B2.0.
    #[arg(long, value_name = "CODE", conflicts_with = "muscle")]
    pub prototype: Option<String>,
    /// What to write: opensim (.osim with a McKibbenActuator, and .map.osim with the full map),
    /// mujoco (.xml, a general actuator), force-map (.csv and .json).
    #[arg(long, value_enum)]
    pub to: ExportFormatArg,
    /// Gauge pressures to fit over, e.g. "0..250 kPa" (default: 0 to --max-pressure).
    #[arg(long, value_name = "P1..P2", allow_hyphen_values = true)]
    pub pressure_range: Option<String>,
    /// Overall lengths to fit over, e.g. "26 cm..31 cm" (default: from the free contraction at
    /// the highest pressure, where the force falls to zero, to the length at 20°, the braid
    /// angle as made).
    #[arg(long, value_name = "L1..L2", allow_hyphen_values = true)]
    pub length_range: Option<String>,
    /// The muscle's pressure limit, gauge; higher pressures are refused (default: the thesis's
    /// design limit).
    #[arg(long, value_name = "PRESSURE", default_value = "250 kPa")]
    pub max_pressure: String,
    /// Mass of the load body in the OpenSim and MuJoCo models.
    #[arg(long, value_name = "MASS", default_value = "1 kg")]
    pub mass: String,
    /// Which friction the map includes: contracting (the force while contracting or held while
    /// inflated, as bpm design uses), stretching, or none.
    #[arg(long, value_enum, default_value_t = FrictionArg::Contracting)]
    pub friction: FrictionArg,
    /// The main output file (.osim, .xml or .csv); the other files go beside it with the same
    /// stem (.map.osim, .fit.json, .json).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
}

/// `--to` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ExportFormatArg {
    /// OpenSim 4.6 .osim.
    Opensim,
    /// MuJoCo MJCF .xml.
    Mujoco,
    /// CSV and JSON grid of the force-based model.
    ForceMap,
}

/// `--friction` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FrictionArg {
    /// Friction lowers the force (contracting, or held while inflated).
    Contracting,
    /// Friction raises the force (being stretched).
    Stretching,
    /// No friction.
    None,
}

/// Parse `"A..B"` with units (the unit may be given once, after B: `"0..250 kPa"`), SI.
fn parse_range(flag: &str, text: &str, dim: Dimension) -> Result<(f64, f64), CliError> {
    let example = match dim {
        Dimension::Pressure => "0..250 kPa",
        _ => "25 cm..32 cm",
    };
    let bad = |why: String| {
        input(anyhow::anyhow!(
            "--{flag}: \"{text}\": {why}; write two values with units, the lower first, e.g. --{flag} \"{example}\""
        ))
    };
    let (a, b) = text
        .split_once("..")
        .ok_or_else(|| bad("is not a range A..B".into()))?;
    let hi = crate::units::parse_quantity(b, dim).map_err(|e| bad(e.to_string()))?;
    let unit_start = b.trim().find(|c: char| c.is_alphabetic() || c == '%');
    let lo = match crate::units::parse_quantity(a, dim) {
        Ok(v) => v,
        Err(_) if !a.chars().any(char::is_alphabetic) && unit_start.is_some() => {
            let unit = &b.trim()[unit_start.unwrap_or(0)..];
            crate::units::parse_quantity(&format!("{} {unit}", a.trim()), dim)
                .map_err(|e| bad(e.to_string()))?
        }
        Err(e) => return Err(bad(e.to_string())),
    };
    Ok((lo, hi))
}

/// `--FLAG`'s quantity, which must be above zero (`example` shows a valid value).
fn positive(flag: &str, text: &str, dim: Dimension, example: &str) -> Result<f64, CliError> {
    let v = quantity(flag, text, dim)?;
    if v.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(input(anyhow::anyhow!(
            "--{flag}: must be above zero, e.g. --{flag} \"{example}\""
        )));
    }
    Ok(v)
}

/// An export error as a CLI error: bad input exits 2, anything else 1.
fn export_error(e: export::ExportError) -> CliError {
    if e.is_input() {
        input(e)
    } else {
        CliError::Internal(e.into())
    }
}

/// The operating range of the fit (the model's default, narrowed by `--length-range` and
/// `--pressure-range`) and the flags that set it, for the range check's messages.
fn operating_range(
    args: &ExportArgs,
    muscle: &crate::model::Muscle,
    limit: f64,
    motion: Motion,
) -> Result<(OperatingRange, RangeFlags), CliError> {
    let mut range = export::default_range(muscle, limit, motion)
        .map_err(|e| export_error(export::ExportError::Model(e)))?;
    if let Some(t) = &args.length_range {
        (range.length_min_m, range.length_max_m) =
            parse_range("length-range", t, Dimension::Length)?;
    }
    if let Some(t) = &args.pressure_range {
        (range.pressure_min_pa, range.pressure_max_pa) =
            parse_range("pressure-range", t, Dimension::Pressure)?;
    }
    let flags = RangeFlags {
        length: "--length-range".into(),
        length_given: match &args.length_range {
            Some(t) => format!(" {t}"),
            None => " (default: free contraction to the length at 20°)".into(),
        },
        pressure: "--pressure-range".into(),
        pressure_given: match &args.pressure_range {
            Some(t) => format!(" {t}"),
            None => " (default: 0 to --max-pressure)".into(),
        },
        limit_source: format!(" (--max-pressure {})", args.max_pressure),
    };
    Ok((range, flags))
}

pub(super) fn export(args: ExportArgs, ctx: Ctx) -> Result<(), CliError> {
    let format = match args.to {
        ExportFormatArg::Opensim => Format::OpenSim,
        ExportFormatArg::Mujoco => Format::MuJoCo,
        ExportFormatArg::ForceMap => Format::ForceMap,
    };
    let exporter = format.exporter();
    let out_text = args.out.to_string_lossy().to_string();
    let Some(stem) = out_text.strip_suffix(exporter.suffix()) else {
        return Err(input(anyhow::anyhow!(
            "--out {out_text}: the {} export's main file ends with {}, e.g. --out muscle{}",
            exporter.name(),
            exporter.suffix(),
            exporter.suffix()
        )));
    };
    let limit = positive(
        "max-pressure",
        &args.max_pressure,
        Dimension::Pressure,
        "250 kPa",
    )?;
    if limit > crate::model::MAX_GAUGE_PRESSURE_PA {
        return Err(input(anyhow::anyhow!(
            "--max-pressure {}: above 10 MPa, the highest gauge pressure bpm accepts (pneumatic \
             muscles work below 1 MPa; the thesis's limit is 250 kPa), e.g. --max-pressure \
             \"250 kPa\"",
            args.max_pressure
        )));
    }
    let mass = positive("mass", &args.mass, Dimension::Mass, "4.6 kg")?;
    let (muscle, source) =
        super::simulate::named_muscle(args.prototype.as_deref(), args.muscle.as_deref())?
            .expect("clap requires --muscle or --prototype");
    let motion = match args.friction {
        FrictionArg::Contracting => Motion::Contracting,
        FrictionArg::Stretching => Motion::Stretching,
        FrictionArg::None => Motion::Frictionless,
    };
    let (range, flags) = operating_range(&args, &muscle, limit, motion)?;
    export::check_range(&muscle, &range, limit, &flags).map_err(export_error)?;
    let job = export::Job::new(muscle, source, range, motion, mass).map_err(export_error)?;
    let rendered = export::render(format, &job).map_err(export_error)?;
    let files: Vec<(PathBuf, Vec<u8>)> = rendered
        .files
        .iter()
        .map(|(suffix, b)| (PathBuf::from(format!("{stem}{suffix}")), b.clone()))
        .collect();
    let inputs: Vec<crate::output::Input> = args
        .muscle
        .iter()
        .map(|p| crate::output::Input {
            path: p,
            flag: "--muscle",
        })
        .collect();
    if !ctx.force {
        fit_file_is_ours(&files, exporter)?;
    }
    write_files(ctx, &files, &inputs)?;
    write_stdout(&report(&job.range, &rendered))
}

/// Refuse to replace the `.fit.json` that another format's export wrote beside the same stem
/// (`--to mujoco --out m.xml` then `--to opensim --out m.osim` both write `m.fit.json`): the
/// first export's fit would be lost while its model stays.
fn fit_file_is_ours(
    files: &[(PathBuf, Vec<u8>)],
    exporter: &dyn export::Exporter,
) -> Result<(), CliError> {
    for (p, _) in files {
        let Some(stem) = p.to_str().and_then(|t| t.strip_suffix(".fit.json")) else {
            continue;
        };
        let Ok(text) = crate::input::read_text(p, crate::input::Kind::Json) else {
            continue;
        };
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
            continue;
        };
        let Some(main) = v["files"].get(0).and_then(|f| f.as_str()) else {
            continue;
        };
        if main != exporter.suffix() {
            return Err(input(anyhow::anyhow!(
                "{}: holds the fit of the export {stem}{main} beside it; this {} export would \
                 replace it. Choose another --out, e.g. --out {stem}-{}{}, or give --force to \
                 replace it",
                p.display(),
                exporter.name(),
                exporter.name(),
                exporter.suffix()
            )));
        }
    }
    Ok(())
}

fn report(r: &OperatingRange, rendered: &export::Rendered) -> String {
    let mut s = format!(
        "operating range: lengths {} to {}, gauge pressures {} to {}\n",
        crate::units::format_si(r.length_min_m, Dimension::Length),
        crate::units::format_si(r.length_max_m, Dimension::Length),
        crate::units::format_si(r.pressure_min_pa, Dimension::Pressure),
        crate::units::format_si(r.pressure_max_pa, Dimension::Pressure)
    );
    for f in &rendered.fits {
        s += &format!("{}: {}\n", f.form, compact(&f.parameters));
    }
    s + &rendered.report()
}

/// The scalar parameters of a fit on one line (knot lists are summarised by their length).
fn compact(v: &serde_json::Value) -> String {
    let Some(obj) = v.as_object() else {
        return v.to_string();
    };
    obj.iter()
        .filter(|(k, _)| *k != "formula")
        .map(|(k, v)| match v {
            serde_json::Value::Array(a) if a.len() > 3 => format!("{k} = [{} knots]", a.len()),
            other => format!("{k} = {other}"),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

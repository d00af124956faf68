//! `bpm validate`: which tables and models to compare, validated into a request.

use super::*;
use crate::data;
use crate::model::ModelId;
use crate::report::Format;
use crate::validate::{CONCENTRIC_COLUMNS, ISOMETRIC_COLUMNS};
use clap::ValueEnum;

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
    /// Cross-validation: `prototype` refits the shared constants of `--fit` without each
    /// prototype in turn and predicts the held-out one (needs the isometric table).
    #[arg(long, value_name = "KIND")]
    pub cv: Option<String>,
    /// Shared constants the cross-validation refits, comma-separated
    /// (friction, bladder_stiffness, bladder_thickness, wall). Default: friction,bladder_stiffness.
    #[arg(long, value_name = "LIST", requires = "cv")]
    pub fit: Option<String>,
    /// Also report the floor: the error no model of the muscle's state can go below on these
    /// rows (rows of one braid, fixture, bladder and pressure at the same L/L_y, or under the
    /// same load, that measured differently), and what the rows ask of an end effect (the
    /// intercept b of L = a·n + b over prototypes that differ only in n).
    #[arg(long)]
    pub floor: bool,
    /// Also draw each row's prediction band at this level (e.g. "90 %"), from each model's
    /// discrepancy law fitted to its residuals (in sample); with --cv prototype also the
    /// coverage of bands fitted without each prototype (held out).
    #[arg(long, value_name = "LEVEL")]
    pub band: Option<String>,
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

/// A validated `bpm validate` request.
struct ValidateRequest {
    isometric: Option<data::Table>,
    concentric: Option<data::Table>,
    models: Vec<ModelId>,
    format: Format,
    family: Option<crate::spec::MuscleFamily>,
    cv_fit: Option<Vec<crate::calibrate::Param>>,
    floor: bool,
    band: Option<f64>,
}

/// A `--band` level: a percentage strictly between 0 and 100 (`"90 %"`, `"90%"`).
pub(super) fn parse_band_level(text: &str) -> Result<f64, CliError> {
    let level = crate::units::parse_quantity(text, crate::units::Dimension::Ratio)
        .map_err(|e| input(anyhow::anyhow!("--band: {e}")))?;
    crate::model::band::check_level(level).map_err(|e| input(anyhow::anyhow!("--band: {e}")))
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
            (None, None) => {
                let (iso, con) =
                    crate::validate::builtin_tables().map_err(|e| CliError::Internal(e.into()))?;
                (Some(iso), Some(con))
            }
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
        let cv_fit = match self.cv.as_deref() {
            None => None,
            Some("prototype") => Some(match self.fit.as_deref() {
                None => crate::validate::cv::DEFAULT_CV_FIT.to_vec(),
                Some(list) => crate::calibrate::Param::parse_list(list)
                    .map_err(|e| input(anyhow::anyhow!("--fit: {e}")))?,
            }),
            Some(other) => {
                return Err(input(anyhow::anyhow!(
                    "--cv: \"{other}\" is not a cross-validation; use --cv prototype"
                )));
            }
        };
        if cv_fit.is_some() && (isometric.is_none() || self.muscle.is_some()) {
            return Err(input(anyhow::anyhow!(
                "--cv prototype fits on the isometric table and starts from the preset: give \
                 --isometric (or no table, for the built-in ones) and no --muscle"
            )));
        }
        let band = self.band.as_deref().map(parse_band_level).transpose()?;
        Ok(ValidateRequest {
            cv_fit,
            band,
            floor: self.floor,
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

pub(super) fn validate(args: ValidateArgs) -> Result<(), CliError> {
    let req = args.into_request()?;
    let mut v = crate::validate::validate(
        req.isometric.as_ref(),
        req.concentric.as_ref(),
        &req.models,
        req.family.as_ref(),
    );
    // A table of which no model evaluates a single row is bad input (wrong units or another
    // muscle's table), not a validation: say so instead of a report of blanks with exit 0.
    let rows = v.isometric.iter().chain(&v.concentric);
    if rows.clone().next().is_some()
        && rows
            .clone()
            .all(|r| r.predictions.iter().all(|(_, p)| p.is_err()))
    {
        let (table, first) = v
            .isometric
            .first()
            .map(|r| (v.isometric_source.clone(), r))
            .or_else(|| {
                v.concentric
                    .first()
                    .map(|r| (v.concentric_source.clone(), r))
            })
            .expect("a row");
        let why = first
            .predictions
            .iter()
            .find_map(|(id, p)| p.as_ref().err().map(|e| format!("{id}: {e}")))
            .unwrap_or_else(|| "no model was asked for".into());
        return Err(input(anyhow::anyhow!(
            "{}: no model could evaluate any of its {} rows; the first says {why}. Check the \
             units of the columns: length_cm in cm and pressure_kpa in gauge kPa, e.g. 15.5 \
             and 207 in the thesis's first isometric row",
            table.unwrap_or_else(|| "the tables".into()),
            v.isometric.len() + v.concentric.len()
        )));
    }
    if let (Some(fit), Some(iso)) = (&req.cv_fit, &req.isometric) {
        let cv = crate::validate::cv::cross_validate(iso, req.concentric.as_ref(), fit)
            .map_err(|e| input(anyhow::anyhow!("--cv prototype: {e}")))?;
        v.cross_validation = Some(cv);
    }
    if req.floor {
        v.add_floor(req.isometric.as_ref(), req.concentric.as_ref());
    }
    if let Some(level) = req.band {
        v.add_band(level, req.cv_fit.is_some());
    }
    let env =
        crate::validate::envelope::builtin().map_err(|e| CliError::Internal(anyhow::anyhow!(e)))?;
    v.add_envelope(env);
    let outside: Vec<(usize, String)> = v
        .isometric
        .iter()
        .chain(&v.concentric)
        .filter_map(|r| Some((r.row.row, r.envelope.clone()?)))
        .collect();
    if let Some((row, what)) = outside.first() {
        eprintln!(
            "warning: {} row(s) outside the envelope the models were validated on (JSON \
             `envelope`); first, row {row}: {what}",
            outside.len()
        );
    }
    write_stdout(&req.format.renderer().render(&v))
}

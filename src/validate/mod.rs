//! `bpm validate`: every model next to measured data.
//!
//! Isometric rows (a muscle held at a length and inflated, Tables) are predicted as the
//! force at that length and pressure with friction opposing the inflation
//! ([`Motion::Contracting`]); concentric rows (a hanging mass, Tables) as the contraction
//! from the measured deflated length to the static equilibrium
//! ([`hanging_equilibrium`](crate::model::equilibrium::hanging_equilibrium)). Each row builds
//! its muscle from the `doumit-pet` preset and the row's n, D_o, d and B: one parameter set for
//! every row, nothing fitted.
//!
//! The summary gives, per model, the mean absolute percentage error of the isometric force, the
//! mean absolute error normalised by the largest measured force of the same prototype (the
//! normalisation of the thesis's NRMS), and the mean absolute contraction error in cm.

use crate::calibrate::Calibration;
use crate::data::{Column, Row, Table};
use crate::model::as_built::as_built_turns;
use crate::model::equilibrium::hanging_equilibrium;
use crate::model::muscle::fibre_length;
use crate::model::{GaugePressure, ModelError, ModelId, Motion, Muscle};
use crate::spec::MuscleFamily;
use std::collections::BTreeMap;

pub mod band;
pub mod cv;
pub mod ends;
pub mod envelope;
pub mod floor;

/// The isometric table columns (`n,d_o_cm,end_cm,pressure_kpa,length_cm[,max_force_n]
/// [,bladder_cm][,thesis_force_model_rms_n][,thesis_chou_hannaford_rms_n]`); the last two are the
/// thesis's own model error and its Chou–Hannaford error for the row's test, each an RMS over
/// its 0–207 kPa pressure ramp (Tables ).
pub const ISOMETRIC_COLUMNS: [Column; 9] = [
    Column {
        name: "n",
        example: "2",
        required: true,
    },
    Column {
        name: "d_o_cm",
        example: "1.9",
        required: true,
    },
    Column {
        name: "end_cm",
        example: "1.3",
        required: true,
    },
    Column {
        name: "pressure_kpa",
        example: "207",
        required: true,
    },
    Column {
        name: "length_cm",
        example: "31.0",
        required: true,
    },
    Column {
        name: "max_force_n",
        example: "561",
        required: false,
    },
    Column {
        name: "bladder_cm",
        example: "2.0",
        required: false,
    },
    Column {
        name: "thesis_force_model_rms_n",
        example: "14.2",
        required: false,
    },
    Column {
        name: "thesis_chou_hannaford_rms_n",
        example: "114.6",
        required: false,
    },
];

/// The concentric table columns
/// (`n,d_o_cm,end_cm,supply_kpa,mass_kg,bladder_cm,deflated_length_cm[,contraction_cm]`).
pub const CONCENTRIC_COLUMNS: [Column; 8] = [
    Column {
        name: "n",
        example: "2",
        required: true,
    },
    Column {
        name: "d_o_cm",
        example: "1.9",
        required: true,
    },
    Column {
        name: "end_cm",
        example: "1.3",
        required: true,
    },
    Column {
        name: "supply_kpa",
        example: "207",
        required: true,
    },
    Column {
        name: "mass_kg",
        example: "4.6",
        required: true,
    },
    Column {
        name: "bladder_cm",
        example: "2.0",
        required: true,
    },
    Column {
        name: "deflated_length_cm",
        example: "32.3",
        required: true,
    },
    Column {
        name: "contraction_cm",
        example: "9.4",
        required: false,
    },
];

/// Bladder diameter of the thesis isometric prototypes, m: the isometric tables do not code it;
/// every prototype of Tables built with the same braids used B2.0.
pub const DEFAULT_BLADDER_M: f64 = 0.020;

/// An isometric row's bladder diameter (`bladder_cm`, else [`DEFAULT_BLADDER_M`]), m.
pub(crate) fn isometric_bladder_m(row: &Row) -> f64 {
    row.values[6].map_or(DEFAULT_BLADDER_M, |b| b / 100.0)
}

/// One model's prediction for one row: a value, or the reason it could not be evaluated.
pub type Prediction = Result<f64, String>;

/// One input row with its predictions.
#[derive(Clone, Debug)]
pub struct RowResult {
    /// The parsed input row.
    pub row: Row,
    /// Prototype key (n, D_o, d, B) used for the per-prototype normalisation.
    pub prototype: String,
    /// Measured value (force in N, or contraction in cm), if given.
    pub measured: Option<f64>,
    /// Predictions by model, in the order asked for.
    pub predictions: Vec<(ModelId, Prediction)>,
    /// The build's turns as built, from its deflated length ([`DeflatedGroups`]); `None` where
    /// the nominal n of the prototype code was used (isometric rows, which carry no deflated
    /// length, and a concentric build alone in its group).
    pub as_built_turns: Option<f64>,
    /// What of the row's state lies outside the validity envelope, when checked
    /// ([`Validation::add_envelope`]); `None` inside or unchecked.
    pub envelope: Option<String>,
}

impl RowResult {
    /// The fibre length L_y of the row's muscle, cm: of its turns as built where known
    /// ([`RowResult::as_built_turns`]), of the code's n otherwise.
    pub fn fibre_length_cm(&self) -> f64 {
        fibre_length(
            self.as_built_turns.unwrap_or(v(&self.row, 0)),
            v(&self.row, 1),
        )
    }
}

/// Per-model error figures. `None` where no row could be compared.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Isometric rows compared (measured and predicted).
    pub isometric_rows: usize,
    /// Mean absolute percentage error of the isometric force, %.
    pub isometric_mape_pct: Option<f64>,
    /// Mean absolute error as % of the largest measured force of the same prototype.
    pub isometric_range_pct: Option<f64>,
    /// Share of compared rows on which this model's error is smaller than Chou–Hannaford's, %.
    pub isometric_better_than_chou_hannaford_pct: Option<f64>,
    /// Concentric rows compared.
    pub concentric_rows: usize,
    /// Mean absolute contraction error, cm.
    pub concentric_mae_cm: Option<f64>,
    /// Rows the model could not evaluate.
    pub failed_rows: usize,
}

/// Factor from the thesis's ramp RMS to an end-point RMS, √3, dimensionless.
///
/// The thesis quotes its model's error as the RMS over a pressure ramp from 0 to 207 kPa; the
/// rows here are the end points (207 kPa). For an error that grows in proportion to the pressure,
/// e(P) = e_end P / P_end, the RMS over a uniform ramp is e_end / √3, so the thesis's end-point
/// error is its ramp RMS × √3. An error constant over the ramp has an end-point error equal to
/// its ramp RMS (factor 1), so for it × √3 overstates the thesis's end-point error: when the
/// thesis's error is not proportional to pressure the conversion favours bpm, not the thesis.
pub const RAMP_TO_END_POINT: f64 = 1.732_050_807_568_877_2;

/// One prototype's error figures for one model. `None` where the table has no such rows.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct PrototypeSummary {
    /// Prototype key, e.g. `n2_D1.9_E2.5_B2`.
    pub prototype: String,
    /// Isometric rows compared.
    pub isometric_rows: usize,
    /// RMS isometric force error, N.
    pub force_rms_n: Option<f64>,
    /// That RMS as % of the prototype's largest measured force.
    pub force_rms_pct_of_max: Option<f64>,
    /// The thesis's own model, RMS over the rows of its per-test ramp RMS, N
    /// (`thesis_force_model_rms_n`).
    pub thesis_ramp_rms_n: Option<f64>,
    /// The thesis's figure converted to the end point, × [`RAMP_TO_END_POINT`], N.
    pub thesis_end_point_rms_n: Option<f64>,
    /// True when this model's RMS is below the thesis's end-point figure.
    pub better_than_thesis: Option<bool>,
    /// Concentric rows compared.
    pub concentric_rows: usize,
    /// Mean signed contraction error (predicted − measured), cm.
    pub contraction_bias_cm: Option<f64>,
    /// Mean absolute contraction error, cm.
    pub contraction_mae_cm: Option<f64>,
}

/// The whole validation.
#[derive(Clone, Debug, Default)]
pub struct Validation {
    /// Source of the isometric rows.
    pub isometric_source: Option<String>,
    /// Isometric rows.
    pub isometric: Vec<RowResult>,
    /// Source of the concentric rows.
    pub concentric_source: Option<String>,
    /// Concentric rows.
    pub concentric: Vec<RowResult>,
    /// Summary per model, in the order asked for.
    pub summary: Vec<(ModelId, Summary)>,
    /// Per model, per prototype (isometric prototypes first, in table order, then the
    /// concentric-only ones).
    pub per_prototype: Vec<(ModelId, Vec<PrototypeSummary>)>,
    /// Leave-one-prototype-out figures (`--cv prototype`), if asked for.
    pub cross_validation: Option<cv::CrossValidation>,
    /// The error the rows leave to any model of the state (`--floor`), if asked for.
    pub floor: Option<floor::Floor>,
    /// Every row's prediction band and the bands' coverage (`--band`), if asked for.
    pub band: Option<band::BandReport>,
}

impl Validation {
    /// Adds the `--floor` section for the tables these rows came from: the error they leave to
    /// any model of the state ([`floor::floor`]) and what they ask of an end effect, measured and
    /// as the force-based model predicted them ([`ends::end_offsets`]).
    pub fn add_floor(&mut self, isometric: Option<&Table>, concentric: Option<&Table>) {
        let mut f = floor::floor(isometric, concentric);
        f.ends = ends::end_offsets(&self.isometric, &self.concentric);
        self.floor = Some(f);
    }
}

fn rms(xs: &[f64]) -> Option<f64> {
    mean(&xs.iter().map(|x| x * x).collect::<Vec<_>>()).map(f64::sqrt)
}

/// Per-prototype figures of model `id`.
fn per_prototype(iso: &[RowResult], con: &[RowResult], id: ModelId) -> Vec<PrototypeSummary> {
    let mut keys: Vec<&str> = Vec::new();
    for r in iso.iter().chain(con) {
        if !keys.contains(&r.prototype.as_str()) {
            keys.push(&r.prototype);
        }
    }
    keys.into_iter()
        .map(|key| {
            let rows: Vec<&RowResult> = iso.iter().filter(|r| r.prototype == key).collect();
            let errs: Vec<f64> = rows
                .iter()
                .filter_map(|r| Some(prediction(r, id)? - r.measured?))
                .collect();
            let max = rows
                .iter()
                .filter_map(|r| r.measured)
                .fold(0.0f64, f64::max);
            let force_rms_n = rms(&errs);
            let thesis: Vec<f64> = rows.iter().filter_map(|r| r.row.values[7]).collect();
            let thesis_ramp_rms_n = rms(&thesis);
            let thesis_end_point_rms_n = thesis_ramp_rms_n.map(|t| t * RAMP_TO_END_POINT);
            let con_err: Vec<f64> = con
                .iter()
                .filter(|r| r.prototype == key)
                .filter_map(|r| Some(prediction(r, id)? - r.measured?))
                .collect();
            PrototypeSummary {
                prototype: key.to_string(),
                isometric_rows: errs.len(),
                force_rms_n,
                force_rms_pct_of_max: force_rms_n.filter(|_| max > 0.0).map(|e| e / max * 100.0),
                thesis_ramp_rms_n,
                thesis_end_point_rms_n,
                better_than_thesis: force_rms_n.zip(thesis_end_point_rms_n).map(|(a, b)| a < b),
                concentric_rows: con_err.len(),
                contraction_bias_cm: mean(&con_err),
                contraction_mae_cm: mean(&con_err.iter().map(|e| e.abs()).collect::<Vec<_>>()),
            }
        })
        .collect()
}

fn v(row: &Row, i: usize) -> f64 {
    row.values[i].expect("required column checked by the parser")
}

fn prototype_key(n: f64, d_o_cm: f64, end_cm: f64, bladder_cm: f64) -> String {
    format!("n{n}_D{d_o_cm}_E{end_cm}_B{bladder_cm}")
}

/// Where each row's materials come from; its geometry is always the row's own (n, D_o, d, B).
#[derive(Clone, Copy)]
pub enum Materials<'a> {
    /// The `doumit-pet` preset.
    Preset,
    /// A family's materials and braid coverage (`--muscle`, e.g. a calibrated muscle).
    Family(&'a MuscleFamily),
    /// The preset with a calibration's fitted shared constants (`--cv prototype`).
    Calibrated(&'a Calibration),
}

fn muscle(
    materials: Materials,
    n: f64,
    d_o_cm: f64,
    end_cm: f64,
    bladder_m: f64,
) -> Result<Muscle, ModelError> {
    match materials {
        Materials::Preset => Muscle::doumit_pet(n, d_o_cm / 100.0, end_cm / 100.0, bladder_m),
        // A given muscle lends its materials and braid coverage to each row's geometry.
        Materials::Family(f) => {
            let mut m = f.build(n, d_o_cm / 100.0, end_cm / 100.0)?;
            m.bladder.diameter_m = bladder_m;
            m.validate()?;
            Ok(m)
        }
        Materials::Calibrated(c) => c.with_shared_constants(&Muscle::doumit_pet(
            n,
            d_o_cm / 100.0,
            end_cm / 100.0,
            bladder_m,
        )?),
    }
}

fn isometric_row(row: &Row, models: &[ModelId], materials: Materials) -> RowResult {
    let (n, d_o, end, p_kpa, l_cm) = (v(row, 0), v(row, 1), v(row, 2), v(row, 3), v(row, 4));
    let bladder = isometric_bladder_m(row);
    let m = muscle(materials, n, d_o, end, bladder);
    let predictions = models
        .iter()
        .map(|&id| {
            let pred = m.as_ref().map_err(|e| e.to_string()).and_then(|m| {
                id.model()
                    .force_at_length(
                        m,
                        l_cm / 100.0,
                        GaugePressure(p_kpa * 1e3),
                        Motion::Contracting,
                    )
                    .map_err(|e| e.to_string())
            });
            (id, pred)
        })
        .collect();
    RowResult {
        row: row.clone(),
        prototype: prototype_key(n, d_o, end, bladder * 100.0),
        measured: row.values[5],
        predictions,
        as_built_turns: None,
        envelope: None,
    }
}

fn concentric_row(
    row: &Row,
    models: &[ModelId],
    materials: Materials,
    groups: &DeflatedGroups,
) -> RowResult {
    let (n, d_o, end, p_kpa, mass, b_cm, l0_cm) = (
        v(row, 0),
        v(row, 1),
        v(row, 2),
        v(row, 3),
        v(row, 4),
        v(row, 5),
        v(row, 6),
    );
    let turns = groups.turns(row);
    let m = muscle(materials, turns.unwrap_or(n), d_o, end, b_cm / 100.0);
    let predictions = models
        .iter()
        .map(|&id| {
            let pred = m.as_ref().map_err(|e| e.to_string()).and_then(|m| {
                hanging_equilibrium(
                    id.model(),
                    m,
                    GaugePressure(p_kpa * 1e3),
                    mass,
                    l0_cm / 100.0,
                )
                .map(|e| e.contraction_m * 100.0)
                .map_err(|e| e.to_string())
            });
            (id, pred)
        })
        .collect();
    RowResult {
        row: row.clone(),
        prototype: prototype_key(n, d_o, end, b_cm),
        measured: row.values[7],
        predictions,
        as_built_turns: turns,
        envelope: None,
    }
}

fn mean(xs: &[f64]) -> Option<f64> {
    (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
}

fn prediction(r: &RowResult, id: ModelId) -> Option<f64> {
    r.predictions
        .iter()
        .find(|(m, _)| *m == id)
        .and_then(|(_, p)| p.as_ref().ok().copied())
}

fn summarise(iso: &[RowResult], con: &[RowResult], id: ModelId) -> Summary {
    let mut ape = Vec::new();
    let mut range = Vec::new();
    let mut better = Vec::new();
    for r in iso {
        let (Some(meas), Some(pred)) = (r.measured, prediction(r, id)) else {
            continue;
        };
        let max = iso
            .iter()
            .filter(|o| o.prototype == r.prototype)
            .filter_map(|o| o.measured)
            .fold(0.0f64, f64::max);
        let err = (pred - meas).abs();
        if meas != 0.0 {
            ape.push(err / meas.abs() * 100.0);
        }
        if max > 0.0 {
            range.push(err / max * 100.0);
        }
        if let Some(ch) = prediction(r, ModelId::ChouHannaford) {
            better.push(if err < (ch - meas).abs() { 100.0 } else { 0.0 });
        }
    }
    let con_err: Vec<f64> = con
        .iter()
        .filter_map(|r| Some((prediction(r, id)? - r.measured?).abs()))
        .collect();
    let failed = iso
        .iter()
        .chain(con)
        .filter(|r| r.predictions.iter().any(|(m, p)| *m == id && p.is_err()))
        .count();
    Summary {
        isometric_rows: range.len(),
        isometric_mape_pct: mean(&ape),
        isometric_range_pct: mean(&range),
        isometric_better_than_chou_hannaford_pct: if id == ModelId::ChouHannaford {
            None
        } else {
            mean(&better)
        },
        concentric_rows: con_err.len(),
        concentric_mae_cm: mean(&con_err),
        failed_rows: failed,
    }
}

/// The thesis tables `bpm validate` compares with when given none: the isometric forces of
/// Tables and the concentric contractions of Tables A-1/A-2 (shipped in the binary).
pub fn builtin_tables() -> Result<(Table, Table), crate::data::DataError> {
    Ok((
        crate::data::parse_table(
            "built-in Tables A-5/A-6",
            crate::data::ISOMETRIC_CSV,
            &ISOMETRIC_COLUMNS,
        )?,
        crate::data::parse_table(
            "built-in Tables A-1/A-2",
            crate::data::CONCENTRIC_CSV,
            &CONCENTRIC_COLUMNS,
        )?,
    ))
}

/// Run `models` on the given tables (either may be absent).
/// With `family`, each row's muscle takes that family's materials (e.g. a calibrated muscle);
/// without, the `doumit-pet` preset.
pub fn validate(
    isometric: Option<&Table>,
    concentric: Option<&Table>,
    models: &[ModelId],
    family: Option<&MuscleFamily>,
) -> Validation {
    let materials = family.map_or(Materials::Preset, Materials::Family);
    validate_with(isometric, concentric, models, materials)
}

/// [`validate`] with the rows' materials from `materials`.
pub fn validate_with(
    isometric: Option<&Table>,
    concentric: Option<&Table>,
    models: &[ModelId],
    materials: Materials,
) -> Validation {
    let groups = concentric.map(DeflatedGroups::new).unwrap_or_default();
    validate_grouped(isometric, concentric, models, materials, &groups)
}

/// [`validate_with`] with the concentric builds' deflated groups given (cross-validation keeps
/// the groups of the whole table when it predicts one prototype's rows).
pub(crate) fn validate_grouped(
    isometric: Option<&Table>,
    concentric: Option<&Table>,
    models: &[ModelId],
    materials: Materials,
    groups: &DeflatedGroups,
) -> Validation {
    let iso: Vec<RowResult> = isometric
        .map(|t| {
            t.rows
                .iter()
                .map(|r| isometric_row(r, models, materials))
                .collect()
        })
        .unwrap_or_default();
    let con: Vec<RowResult> = concentric
        .map(|t| {
            t.rows
                .iter()
                .map(|r| concentric_row(r, models, materials, groups))
                .collect()
        })
        .unwrap_or_default();
    let summary = models
        .iter()
        .map(|&id| (id, summarise(&iso, &con, id)))
        .collect();
    let per_prototype = models
        .iter()
        .map(|&id| (id, per_prototype(&iso, &con, id)))
        .collect();
    Validation {
        isometric_source: isometric.map(|t| t.source.clone()),
        isometric: iso,
        concentric_source: concentric.map(|t| t.source.clone()),
        concentric: con,
        summary,
        per_prototype,
        cross_validation: None,
        floor: None,
        band: None,
    }
}

/// The deflated groups of a concentric table: builds of one braid, fixture and bladder under one
/// hanging mass, and the mean of their deflated ratios L₀ / L_y,nominal
/// ([`as_built`](crate::model::as_built)). Keys are the row's D_o, d, B (cm) and mass (kg) as
/// written.
#[derive(Clone, Debug, Default)]
pub(crate) struct DeflatedGroups {
    /// (mean ratio, distinct builds) by group key.
    groups: BTreeMap<String, (f64, usize)>,
}

impl DeflatedGroups {
    fn key(row: &Row) -> String {
        format!("{}/{}/{}/{}", v(row, 1), v(row, 2), v(row, 5), v(row, 4))
    }

    fn ratio(row: &Row) -> f64 {
        v(row, 6) / fibre_length(v(row, 0), v(row, 1))
    }

    /// The groups of `t`'s rows. A build is a prototype (its n) in the group; rows of one build
    /// at several supply pressures count once, with their mean ratio.
    pub(crate) fn new(t: &Table) -> DeflatedGroups {
        let mut builds: BTreeMap<String, BTreeMap<String, (f64, usize)>> = BTreeMap::new();
        for row in &t.rows {
            let b = builds
                .entry(Self::key(row))
                .or_default()
                .entry(format!("{}", v(row, 0)))
                .or_default();
            b.0 += Self::ratio(row);
            b.1 += 1;
        }
        let groups = builds
            .into_iter()
            .map(|(k, b)| {
                let sum: f64 = b.values().map(|(s, c)| s / *c as f64).sum();
                (k, (sum / b.len() as f64, b.len()))
            })
            .collect();
        DeflatedGroups { groups }
    }

    /// The as-built turns of `row`'s build, or `None` where its group has one build.
    fn turns(&self, row: &Row) -> Option<f64> {
        let &(mean, builds) = self.groups.get(&Self::key(row))?;
        (builds > 1).then(|| as_built_turns(v(row, 0), Self::ratio(row), mean))
    }
}

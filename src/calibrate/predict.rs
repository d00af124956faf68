//! `bpm predict`: a muscle's force at the rows of a table, written back next to the input.
//!
//! The output keeps every input column in its order and adds `predicted_force_n` (the model's
//! isometric force, friction opposing the inflation, clipped at zero as in the calibration: a slack
//! muscle cannot push) and, when the table has a measured force (`force_n` or `max_force_n`),
//! `error_pct` = 100 (predicted − measured) / measured, left empty where the measured force is
//! empty or zero (a percentage of zero is not a number). With `--band LEVEL`, `force_lo_n` and
//! `force_hi_n` follow the prediction: the band of the model's discrepancy law fitted to the
//! built-in tables ([`crate::validate::band`]) at the row's contraction ratio. Shortcut, named:
//! the band is the model's discrepancy on the thesis prototypes only; a calibration's parameter
//! covariance is not carried in a muscle file, so a calibrated muscle's band does not add it.

use super::table::{InputRow, parse_rows};
use super::{CalibrateError, Family};
use crate::model::band::Discrepancy;
use crate::model::envelope::{Envelope, State};
use crate::model::{GaugePressure, ModelId, Motion, Muscle};

/// Name of the added prediction column.
pub const PREDICTED_COLUMN: &str = "predicted_force_n";
/// Name of the band's lower column (`--band`).
pub const LOW_COLUMN: &str = "force_lo_n";
/// Name of the band's upper column (`--band`).
pub const HIGH_COLUMN: &str = "force_hi_n";
/// Name of the column that says what of a row lies outside the validity envelope.
pub const ENVELOPE_COLUMN: &str = "envelope";
/// Name of the added error column.
pub const ERROR_COLUMN: &str = "error_pct";

/// Predict the force of every row of the CSV `text` (from `source`) with `model`.
///
/// Each row's muscle is `muscle` when given, otherwise the row's prototype columns
/// (`n,d_o_cm,end_cm[,bladder_cm]` → `doumit-pet`, or `nominal_length_m,inner_diameter_mm` →
/// [`commercial_start`](super::commercial_start)). Returns the CSV text of the input with the
/// added columns. A row the model cannot evaluate (a length the braid cannot reach) is an error
/// naming the row.
pub fn predict_csv(
    muscle: Option<&Muscle>,
    model: ModelId,
    source: &str,
    text: &str,
) -> Result<String, CalibrateError> {
    predict_csv_in(muscle, model, Family::Braid, source, text)
}

/// [`predict_csv`] with the rows' commercial prototype columns built as muscles of `family`
/// (`bpm predict --family tube`; no effect on rows when `muscle` is given).
pub fn predict_csv_in(
    muscle: Option<&Muscle>,
    model: ModelId,
    family: Family,
    source: &str,
    text: &str,
) -> Result<String, CalibrateError> {
    predict_csv_banded(muscle, model, family, source, text, None, None).map(|p| p.csv)
}

/// What [`predict_csv_banded`] returns: the CSV text, and the rows (1-based, as the file counts
/// them) whose state lies outside the validity envelope, with what is outside.
#[derive(Clone, Debug, PartialEq)]
pub struct Predicted {
    /// The output CSV.
    pub csv: String,
    /// (row, what is outside) of every row outside the envelope, in file order.
    pub outside: Vec<(usize, String)>,
}

/// [`predict_csv_in`] with, when `band` is given, the prediction band of every row at its
/// level from its discrepancy law ([`Discrepancy`]): the columns `force_lo_n,force_hi_n` after
/// the prediction, at the row's state c = L / L_y of its muscle. A muscle with a deflated
/// length of its own is not known here, so L_y is the muscle's own fibre length. With
/// `envelope`, every row's state is checked against it ([`Envelope::check`]); when any row is
/// outside, an `envelope` column (last) names what is outside, empty for the rows inside.
pub fn predict_csv_banded(
    muscle: Option<&Muscle>,
    model: ModelId,
    family: Family,
    source: &str,
    text: &str,
    band: Option<(f64, &Discrepancy)>,
    envelope: Option<&Envelope>,
) -> Result<Predicted, CalibrateError> {
    let (table, mut rows, has_force) = parse_rows(source, text, false)?;
    for r in &mut rows {
        if let Some(p) = &r.prototype {
            r.prototype = Some(p.in_family(family));
        }
    }
    let mut cache: Vec<(String, Muscle)> = Vec::new();
    let mut predicted = Vec::with_capacity(rows.len());
    let mut bands = Vec::with_capacity(rows.len());
    let mut outside: Vec<Option<String>> = Vec::with_capacity(rows.len());
    for r in &rows {
        let m = row_muscle(muscle, r, &rows, source, &mut cache)?;
        let f = model
            .model()
            .force_at_length(
                &m,
                r.length_m,
                GaugePressure(r.pressure_pa),
                Motion::Contracting,
            )
            .map_err(|e| CalibrateError::Predict {
                file: source.to_string(),
                row: r.row,
                model: model.as_str().to_string(),
                length_cm: r.length_m * 100.0,
                source: e,
            })?;
        let f = f.max(0.0);
        predicted.push(f);
        if let Some(e) = envelope {
            let state = State {
                muscle: &m,
                length_m: r.length_m,
                pressure_pa: r.pressure_pa,
            };
            outside.push(e.check(state));
        }
        if let Some((level, law)) = band {
            let hw = law.half_width(r.length_m / m.braid.fibre_length_m, level, 0.0);
            bands.push((f * (-hw).exp(), f * hw.exp()));
        }
    }
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let write_err = |e: csv::Error| CalibrateError::Numerical {
        file: source.to_string(),
        message: format!("cannot write the CSV: {e}"),
    };
    let mut header: Vec<&str> = table.rows[0]
        .cells
        .iter()
        .map(|(h, _)| h.as_str())
        .collect();
    header.push(PREDICTED_COLUMN);
    if band.is_some() {
        header.extend([LOW_COLUMN, HIGH_COLUMN]);
    }
    if has_force {
        header.push(ERROR_COLUMN);
    }
    let any_outside = outside.iter().any(Option::is_some);
    if any_outside {
        header.push(ENVELOPE_COLUMN);
    }
    w.write_record(&header).map_err(write_err)?;
    for (i, ((t, r), f)) in table.rows.iter().zip(&rows).zip(&predicted).enumerate() {
        let mut rec: Vec<String> = t.cells.iter().map(|(_, v)| v.clone()).collect();
        rec.push(format!("{f:.3}"));
        if let Some((lo, hi)) = bands.get(i) {
            rec.push(format!("{lo:.3}"));
            rec.push(format!("{hi:.3}"));
        }
        if has_force {
            rec.push(match r.force_n {
                Some(y) if y != 0.0 => format!("{:.3}", 100.0 * (f - y) / y),
                _ => String::new(),
            });
        }
        if any_outside {
            rec.push(outside[i].clone().unwrap_or_default());
        }
        w.write_record(&rec).map_err(write_err)?;
    }
    let bytes = w.into_inner().map_err(|e| CalibrateError::Numerical {
        file: source.to_string(),
        message: format!("cannot write the CSV: {e}"),
    })?;
    Ok(Predicted {
        csv: String::from_utf8(bytes).expect("CSV of UTF-8 cells is UTF-8"),
        outside: rows
            .iter()
            .zip(outside)
            .filter_map(|(r, o)| Some((r.row, o?)))
            .collect(),
    })
}

/// The muscle of row `r`: `muscle`, or the starting muscle of its prototype columns, built (as
/// `bpm calibrate` does) to reach the longest of the `rows` of that prototype.
fn row_muscle(
    muscle: Option<&Muscle>,
    r: &InputRow,
    rows: &[InputRow],
    source: &str,
    cache: &mut Vec<(String, Muscle)>,
) -> Result<Muscle, CalibrateError> {
    if let Some(m) = muscle {
        return Ok(m.clone());
    }
    let Some(p) = &r.prototype else {
        return Err(CalibrateError::NoStart {
            file: source.to_string(),
        });
    };
    let key = p.key();
    if let Some((_, m)) = cache.iter().find(|(k, _)| *k == key) {
        return Ok(m.clone());
    }
    let longest = rows
        .iter()
        .filter(|q| q.prototype.as_ref().is_some_and(|q| q.key() == key))
        .fold(0.0f64, |l, q| l.max(q.length_m));
    let m = p
        .muscle_reaching(longest)
        .map_err(|e| CalibrateError::Prototype {
            file: source.to_string(),
            row: r.row,
            prototype: key.clone(),
            source: e,
        })?;
    cache.push((key, m.clone()));
    Ok(m)
}

//! `bpm validate --cv prototype`: leave-one-prototype-out cross-validation.
//!
//! ## Why, and what is refitted
//! The default force-based model fits nothing to the thesis's isometric and concentric tables:
//! every constant comes from the thesis's material tests or the literature (μ_s = 0.2 of 5.1.2,
//! the bladder law (5-1), the 1 mm wall, the braid coverage of Table 4-2), so its figures on
//! those tables are already out of sample. What a designer does next is calibrate on their own
//! muscles and predict one they have not built; this command measures how well that carries.
//! For each prototype P in turn, the shared constants in `fit` (default `friction` and
//! `bladder_stiffness`: [`Param::is_shared`] only, since a prototype's geometry cannot carry to
//! another) are fitted by `bpm calibrate` on the isometric rows of every *other* prototype, and
//! P's isometric and concentric rows are predicted with them ([`Materials::Calibrated`]). Nothing
//! of P is seen by its fold. A prototype that has only concentric rows is predicted from a fit
//! on all isometric rows (none of them are its own).
//!
//! The figures are the force-based model's, per prototype and over every held-out row, next to
//! the default (uncalibrated) model's.

use super::{
    DeflatedGroups, Materials, PrototypeSummary, RowResult, Summary, isometric_bladder_m,
    per_prototype, prototype_key, summarise, v, validate_grouped, validate_with,
};
use crate::calibrate::{
    CalibrateError, CalibrationData, CalibrationRequest, FittedParam, Param, Point, Prototype,
    calibrate,
};
use crate::data::Table;
use crate::model::ModelId;

/// What is refitted when `--fit` is not given: the two shared constants the thesis did not
/// measure on the prototypes themselves.
pub const DEFAULT_CV_FIT: [Param; 2] = [Param::Friction, Param::BladderStiffness];

/// One fold: the prototype held out, the constants fitted without it, and its figures.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Fold {
    /// The prototype held out, e.g. `n2_D1.9_E2.5_B2`.
    pub prototype: String,
    /// Isometric rows the fold was fitted on.
    pub training_rows: usize,
    /// RMS of the fit on its training rows, N.
    pub training_rms_n: f64,
    /// The fitted constants (SI; `bladder_stiffness` a multiplier of the preset's law).
    pub values: Vec<FittedParam>,
    /// The held-out prototype predicted with them (force-based model).
    pub held_out: PrototypeSummary,
    /// The same prototype with the default, uncalibrated model.
    pub default: PrototypeSummary,
}

/// The whole cross-validation.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CrossValidation {
    /// The constants refitted in every fold.
    pub fitted: Vec<Param>,
    /// One fold per prototype, isometric prototypes first in table order.
    pub folds: Vec<Fold>,
    /// The force-based model over every held-out row (each predicted by its own fold).
    pub held_out: Summary,
    /// The default model over the same rows.
    pub default: Summary,
}

/// The isometric rows of `iso` as calibration points with their prototype keys (rows without a
/// measured force are left out: nothing to fit).
fn points(iso: &Table) -> Vec<(String, Point)> {
    iso.rows
        .iter()
        .filter_map(|r| {
            let (n, d_o, end, p_kpa, l_cm) = (v(r, 0), v(r, 1), v(r, 2), v(r, 3), v(r, 4));
            let bladder_m = isometric_bladder_m(r);
            let point = Point {
                row: r.row,
                length_m: l_cm / 100.0,
                pressure_pa: p_kpa * 1e3,
                force_n: r.values[5]?,
                prototype: Some(Prototype::Thesis {
                    turns: n,
                    d_o_m: d_o / 100.0,
                    end_m: end / 100.0,
                    bladder_m,
                }),
            };
            Some((prototype_key(n, d_o, end, bladder_m * 100.0), point))
        })
        .collect()
}

fn only(t: &Table, rows: &[RowResult], key: &str) -> Table {
    Table {
        source: t.source.clone(),
        rows: rows
            .iter()
            .filter(|r| r.prototype == key)
            .map(|r| r.row.clone())
            .collect(),
    }
}

/// Leave-one-prototype-out cross-validation of the shared constants `fit` (see the module
/// documentation). An error if `fit` holds a prototype's own geometry, or a fold cannot be
/// fitted (fewer training rows than parameters, a failed fit); the message names the fold.
pub fn cross_validate(
    iso: &Table,
    con: Option<&Table>,
    fit: &[Param],
) -> Result<CrossValidation, CalibrateError> {
    if let Some(p) = fit.iter().find(|p| !p.is_shared()) {
        return Err(CalibrateError::Param(format!(
            "--cv prototype refits shared constants only; \"{p}\" is one prototype's geometry \
             (use friction, bladder_stiffness, bladder_thickness, wall)"
        )));
    }
    let force = [ModelId::ForceBased];
    let default = validate_with(Some(iso), con, &force, Materials::Preset);
    let default_protos =
        per_prototype(&default.isometric, &default.concentric, ModelId::ForceBased);
    let pts = points(iso);
    let groups = con.map(DeflatedGroups::new).unwrap_or_default();
    let (mut all_iso, mut all_con, mut folds) = (Vec::new(), Vec::new(), Vec::new());
    for default_p in default_protos {
        let key = default_p.prototype.clone();
        let training = CalibrationData {
            source: format!("{} without {key}", iso.source),
            points: pts
                .iter()
                .filter(|(k, _)| *k != key)
                .map(|(_, p)| p.clone())
                .collect(),
        };
        let req = CalibrationRequest {
            start: None,
            fit: fit.to_vec(),
        };
        let cal = calibrate(&training, &req)?;
        let iso_p = only(iso, &default.isometric, &key);
        let con_p = con.map(|c| only(c, &default.concentric, &key));
        let held = validate_grouped(
            Some(&iso_p),
            con_p.as_ref(),
            &force,
            Materials::Calibrated(&cal),
            &groups,
        );
        let mut summary = per_prototype(&held.isometric, &held.concentric, ModelId::ForceBased);
        all_iso.extend(held.isometric);
        all_con.extend(held.concentric);
        folds.push(Fold {
            prototype: key,
            training_rows: training.points.len(),
            training_rms_n: cal.rms_n,
            values: cal.values,
            held_out: summary.remove(0),
            default: default_p,
        });
    }
    Ok(CrossValidation {
        fitted: fit.to_vec(),
        folds,
        held_out: summarise(&all_iso, &all_con, ModelId::ForceBased),
        default: summarise(&default.isometric, &default.concentric, ModelId::ForceBased),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::data::{CONCENTRIC_CSV, ISOMETRIC_CSV, parse_table};
    use crate::validate::{CONCENTRIC_COLUMNS, ISOMETRIC_COLUMNS};

    #[test]
    fn every_fold_leaves_its_prototype_out() {
        let iso = parse_table("iso", ISOMETRIC_CSV, &ISOMETRIC_COLUMNS).unwrap();
        let con = parse_table("con", CONCENTRIC_CSV, &CONCENTRIC_COLUMNS).unwrap();
        let cv = cross_validate(&iso, Some(&con), &[Param::Friction]).unwrap();
        let all = points(&iso).len();
        for f in &cv.folds {
            let own = points(&iso)
                .iter()
                .filter(|(k, _)| *k == f.prototype)
                .count();
            assert_eq!(f.training_rows, all - own, "{}", f.prototype);
            // A fold's prediction uses its own fitted friction, not the preset's.
            assert_ne!(f.values[0].value, f.values[0].start, "{}", f.prototype);
        }
        // Every prototype of either table is held out once.
        assert_eq!(cv.folds.len(), 10);
        assert_eq!(cv.held_out.isometric_rows, cv.default.isometric_rows);
        assert_eq!(cv.held_out.concentric_rows, cv.default.concentric_rows);
    }

    #[test]
    fn geometry_cannot_be_cross_validated() {
        let iso = parse_table("iso", ISOMETRIC_CSV, &ISOMETRIC_COLUMNS).unwrap();
        let e = cross_validate(&iso, None, &[Param::Turns]).unwrap_err();
        assert!(e.to_string().contains("shared constants only"), "{e}");
    }
}

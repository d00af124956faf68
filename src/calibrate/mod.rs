//! `bpm calibrate`, `bpm predict` and `bpm identify`: fitting the physics to measurements.
//!
//! ## What is fitted, and to what
//! A calibration table holds isometric rows: a muscle held at a length L and inflated to a gauge
//! pressure P, and the force F it pulls with (columns `length_cm` or `length_m`, `pressure_kpa`,
//! `force_n` — or `max_force_n`, the column of the thesis's Tables ). The prediction of a
//! row is the force-based model (thesis 5-2…5-27, [`ForceBased`]) at that length and pressure with
//! friction opposing the inflation ([`Motion::Contracting`]), **clipped at zero**:
//!
//! F̂ = max(F_model(L, P), 0).
//!
//! Below the bladder's threshold pressure the model's force is negative (the gas cannot yet
//! stretch the bladder and the braid would have to push), but a muscle cannot push on its load
//! cell: it goes slack and the cell reads zero. Rows measured at zero force below the threshold
//! are therefore real data that the clipped model reproduces, and they locate the threshold.
//!
//! The fit is nonlinear least squares, min Σ (F̂_i − F_i)² (N², unweighted), over a chosen set of
//! physical parameters ([`Param`]). Nothing in the model is replaced by a curve, so a calibration
//! made at a few lengths extrapolates to the others through the braid geometry. The solver is
//! Levenberg–Marquardt with central-difference Jacobians (step 10⁻⁵ of each parameter's scale),
//! its linear steps solved by QR on faer, and bounds enforced by projection with an active set (a
//! parameter that its bound holds drops out of the step, see `lm`): the problems have a
//! handful of parameters, the max(F, 0) kink and regions where the model cannot be evaluated (a
//! length the braid no longer reaches) are handled by LM's own step control (a trial that fails
//! counts as a trial that raised the cost), and projection, unlike a log/logit transform, leaves
//! the standard errors in SI.
//!
//! ## More freedom never fits worse, and the order of `--fit` does not matter
//! A fit of more parameters contains every fit of fewer (hold the extra ones at their start
//! values), so its cost must never end above theirs; yet one local LM run from the start can
//! (issue 9 #3: friction alone 16.15 N RMS, friction with the bladder stiffness 19.12 N, because
//! projecting the step onto friction's bound stalled the run; `lm` now freezes such bounds). Two
//! choices make the property hold by construction rather than by luck:
//!
//! - **a canonical order**: the parameters are sorted into the order of [`Param::ALL`] before
//!   anything is computed, so `--fit bladder_stiffness,friction` runs exactly the arithmetic of
//!   `--fit friction,bladder_stiffness` and gives the same values, cost and report, which lists
//!   them in that order (a repeated name is refused, [`Param::parse_list`]);
//! - **nested starts over every subset**: each subset of the parameters, smallest first, is
//!   fitted from the plain start and from the best fit of its subsets one parameter smaller (that
//!   parameter back at its start value, which leaves the muscle bit for bit unchanged), keeping
//!   the better run. LM never accepts a step that raises the cost, so by induction the fit of a
//!   set is no worse than the fit of *any* subset of it, not only of the prefixes of one chosen
//!   order; and since a subset's fit depends on nothing but the subset, a separate calibration of
//!   that subset gives exactly the fit it was compared with. A plain multi-start would give no
//!   such guarantee. The price is 2·(2^k − 1) − k LM runs for k parameters (4 for two, 26 for
//!   four, 502 for the eight of a braid muscle), most of them started close to their optimum: on
//!   20 rows, two to four parameters take a few hundredths of a second, all eight about 3 s.
//!
//! [`Calibration::started_from`] says which nested fit the winning run started from and
//! [`Calibration::runs`] how many runs were made.
//!
//! Files: `table` (the CSV), `start` (starting muscles), `params` (what a parameter changes in the
//! muscle, its bounds), `lm` and `linalg` (the solver on faer), `nested` (the nested starts),
//! `stats` (standard errors, correlations, the residuals per length), `report` (the TOML header,
//! residuals CSV and text report), `predict` (`bpm predict`), [`identify`] (`bpm identify`).
//!
//! ## Where each row's muscle comes from
//! - a given starting muscle ([`CalibrationRequest::start`], `--muscle`): every row;
//! - otherwise per-row columns `n, d_o_cm, end_cm[, bladder_cm]` (bladder default 2.0 cm, the
//!   thesis's B2.0): [`Muscle::doumit_pet`] of that prototype. Rows of several prototypes share
//!   the fitted *material* constants ([`Param::is_shared`]: friction, bladder stiffness and
//!   thickness, braid wall) while each keeps its own geometry;
//! - or `nominal_length_m, inner_diameter_mm[, end_cm]` for a commercial muscle whose braid is
//!   unknown: [`commercial_start`] builds a PET-preset braid of that size, and `fibre_length`,
//!   `turns`, `friction`, … are fitted; with [`Family::Tube`] (`--family tube`, fibres embedded
//!   in a thick elastomer wall such as the Festo DMSP's) [`commercial_tube_start`] builds a muscle
//!   with a `[wall]` ([`crate::model::wall`]) and `fibre_length`, `turns`, `wall_rest_length`
//!   (and on request `wall_c10`, `wall_c01`) are fitted.
//!
//! ## What is reported
//! Fitted values with standard errors and correlations from the Jacobian at the solution,
//! cov = s² (JᵀJ)⁻¹ with s² = RSS / (m − p) (the usual linearised estimate; it assumes independent
//! errors of equal variance and a parameter away from its bounds), the residual RMS and NRMS
//! (RMS / (max − min measured force)) overall and per length, every row's residual for a chart,
//! and warnings when a parameter is not identifiable (|correlation| > 0.99, condition number of
//! the normalised JᵀJ above 10⁸, a standard error larger than the value, or a parameter that
//! stopped on a bound).
//!
//! `identify` fits the linear ARX model of thesis chapter 8 (8-6, 8-15…8-17) to a time series.

pub mod identify;
pub(crate) mod linalg;
mod lm;
mod nested;
mod params;
mod predict;
mod report;
mod start;
mod stats;
mod table;

use nested::{canonical, fit_nested};
pub use params::Param;
use params::{apply, apply_shared};
pub use predict::{
    ENVELOPE_COLUMN, ERROR_COLUMN, HIGH_COLUMN, LOW_COLUMN, PREDICTED_COLUMN, Predicted,
    predict_csv, predict_csv_banded, predict_csv_in,
};
pub use start::{
    COMMERCIAL_BLADDER_THICKNESS_M, DEFAULT_BLADDER_M, Family, Prototype, TUBE_COVER_M,
    TUBE_INNER_LAYER_M, commercial_start, commercial_tube_start, commercial_tube_start_reaching,
};
use stats::{Statistics, per_length, statistics};
pub use table::{CalibrationData, Point};

use crate::data::DataError;
use crate::model::force::{ForceBased, Prepared};
use crate::model::{ForceModel, GaugePressure, ModelError, Motion, Muscle, geometry};
use thiserror::Error;

/// Largest |correlation| between two fitted parameters before a warning, dimensionless.
pub const CORRELATION_LIMIT: f64 = 0.99;

/// Largest condition number of the normalised JᵀJ before a warning, dimensionless.
pub const CONDITION_LIMIT: f64 = 1e8;

/// Iteration limit of the Levenberg–Marquardt loop.
pub const MAX_ITERATIONS: usize = 200;

/// Why a calibration or prediction could not be made. Messages name the file, and the row and
/// column where there is one.
#[derive(Debug, Error)]
pub enum CalibrateError {
    /// Unreadable file, missing column, empty table or a cell that is not a number.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A number outside its physical range.
    #[error("{file}: row {row}, column \"{column}\": {value} is out of range: {expected}")]
    OutOfRange {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// Column name.
        column: String,
        /// The value found (as written, in the column's unit).
        value: f64,
        /// What would be valid.
        expected: String,
    },
    /// A row that lacks a value it needs.
    #[error("{file}: row {row}: {message}")]
    Row {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// What is missing.
        message: String,
    },
    /// Neither a starting muscle nor per-row prototype columns.
    #[error(
        "{file}: no starting muscle: give a muscle file (--muscle), or per-row columns \
         n,d_o_cm,end_cm[,bladder_cm] (a thesis prototype), or nominal_length_m,inner_diameter_mm \
         (a commercial muscle)"
    )]
    NoStart {
        /// File name.
        file: String,
    },
    /// A row's prototype columns do not describe a buildable muscle.
    #[error("{file}: row {row} ({prototype}): cannot build the starting muscle: {source}")]
    Prototype {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// Prototype key.
        prototype: String,
        /// The model's complaint.
        source: ModelError,
    },
    /// The starting muscle cannot be evaluated at a row.
    #[error(
        "{file}: row {row}: the starting muscle cannot be evaluated at {length_cm:.2} cm: {source}"
    )]
    Unreachable {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// The row's length, cm.
        length_cm: f64,
        /// The model's complaint.
        source: ModelError,
    },
    /// Not more rows than parameters.
    #[error(
        "{file}: {rows} rows cannot determine {params} parameters with an error estimate; \
         give at least {} rows or fit fewer parameters",
        params + 1
    )]
    TooFewRows {
        /// File name.
        file: String,
        /// Rows in the table.
        rows: usize,
        /// Parameters to fit.
        params: usize,
    },
    /// Every measured force is zero.
    #[error(
        "{file}: every measured force is zero: a muscle that never pulls tells nothing about its \
         parameters; include rows above the threshold pressure"
    )]
    AllForcesZero {
        /// File name.
        file: String,
    },
    /// Every row is at the same operating point (or at zero pressure).
    #[error("{file}: {message}")]
    NoVariation {
        /// File name.
        file: String,
        /// Which variation is missing.
        message: String,
    },
    /// A bad `--fit` list or a parameter that cannot be fitted on this data.
    #[error("{0}")]
    Param(String),
    /// A model cannot be evaluated at a row of a prediction.
    #[error(
        "{file}: row {row}: the {model} model cannot be evaluated at {length_cm:.2} cm: {source}"
    )]
    Predict {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// Model id.
        model: String,
        /// The row's length, cm.
        length_cm: f64,
        /// The model's complaint.
        source: ModelError,
    },
    /// The fit itself failed (an internal error, not bad input).
    #[error("{file}: the fit failed: {message}")]
    Numerical {
        /// File name.
        file: String,
        /// What went wrong.
        message: String,
    },
}
/// What to fit.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationRequest {
    /// Starting muscle for every row (`--muscle`); `None`: each row's prototype columns.
    pub start: Option<Muscle>,
    /// Parameters to fit (`--fit`), at least one.
    pub fit: Vec<Param>,
}

/// One fitted parameter. Values in SI ([`Param::unit`]); `bladder_stiffness` a multiplier.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FittedParam {
    /// Which parameter.
    pub param: Param,
    /// Starting value (SI).
    pub start: f64,
    /// Fitted value (SI).
    pub value: f64,
    /// Standard error (SI); `None` where JᵀJ gives none (the parameter does not move the fit).
    pub std_error: Option<f64>,
    /// Lower bound used (SI).
    pub lower: f64,
    /// Upper bound used (SI).
    pub upper: f64,
}

/// The fit at one (prototype, length).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LengthFit {
    /// Prototype key ("" when every row uses the given muscle).
    pub prototype: String,
    /// Muscle length, m.
    pub length_m: f64,
    /// Rows at this length.
    pub rows: usize,
    /// Residual RMS, N.
    pub rms_n: f64,
    /// RMS / (max − min measured force at this length), %; `None` when the forces do not vary
    /// (one row per length, as in the thesis tables).
    pub nrms_pct: Option<f64>,
}

/// One row's measured and predicted force, for a residual chart.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Residual {
    /// 1-based data row.
    pub row: usize,
    /// Prototype key ("" when every row uses the given muscle).
    pub prototype: String,
    /// Length, m.
    pub length_m: f64,
    /// Gauge pressure, Pa.
    pub pressure_pa: f64,
    /// Measured force, N.
    pub measured_n: f64,
    /// Prediction of the starting muscle, N.
    pub start_n: f64,
    /// Prediction of the fitted muscle, N.
    pub predicted_n: f64,
}

/// The result of [`calibrate`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Calibration {
    /// Source of the data.
    pub source: String,
    /// The fitted muscle (of the first prototype when there are several; see `prototypes`).
    pub muscle: Muscle,
    /// Every prototype's fitted muscle, by key, in order of first appearance.
    pub prototypes: Vec<(String, Muscle)>,
    /// Fitted parameters in the canonical order of [`Param::ALL`], whatever the order asked for.
    pub values: Vec<FittedParam>,
    /// Correlation matrix of the fitted parameters (same order; a parameter without a standard
    /// error has zero correlations).
    pub correlation: Vec<Vec<f64>>,
    /// Condition number of JᵀJ with its columns normalised; `None` when singular.
    pub condition_number: Option<f64>,
    /// Residual RMS over all rows, N.
    pub rms_n: f64,
    /// Residual RMS of the starting muscle, N.
    pub start_rms_n: f64,
    /// RMS / (max − min measured force), %; `None` if the measured forces do not vary.
    pub nrms_pct: Option<f64>,
    /// Per (prototype, length).
    pub per_length: Vec<LengthFit>,
    /// Every row, in file order.
    pub residuals: Vec<Residual>,
    /// Identifiability and convergence warnings.
    pub warnings: Vec<String>,
    /// Levenberg–Marquardt iterations of the run that gave the result.
    pub iterations: usize,
    /// The nested fit that run started from: the parameters it had fitted, the others at their
    /// start values; empty when it started from the plain start (see the module documentation).
    pub started_from: Vec<Param>,
    /// Levenberg–Marquardt runs made over the nested subsets, dimensionless count.
    pub runs: usize,
}

/// The isometric force of a muscle held at `length_m` while inflated to `pressure`, as the
/// calibration predicts it: the force-based model with friction opposing the inflation, clipped
/// at zero (a slack muscle cannot push), N.
pub fn isometric_force(
    m: &Muscle,
    length_m: f64,
    pressure: GaugePressure,
) -> Result<f64, ModelError> {
    Ok(ForceBased
        .force_at_length(m, length_m, pressure, Motion::Contracting)?
        .max(0.0))
}

/// Clipped forces of one muscle at (length, pressure) points; the error carries the point index.
fn forces(m: &Muscle, pts: &[(f64, f64)]) -> Result<Vec<f64>, (usize, ModelError)> {
    let range = geometry::frustum_angle_range(m).map_err(|e| (0, e))?;
    let mut cache: Vec<(f64, Prepared)> = Vec::new();
    let mut out = Vec::with_capacity(pts.len());
    for (k, &(l, p)) in pts.iter().enumerate() {
        let prep = match cache.iter().find(|(cl, _)| *cl == l) {
            Some((_, pr)) => *pr,
            None => {
                let t =
                    geometry::frustum_angle_at_length_within(m, l, range).map_err(|e| (k, e))?;
                let shape = geometry::frustum_shape(m, t).map_err(|e| (k, e))?;
                let pr = ForceBased::prepare(m, shape);
                cache.push((l, pr));
                pr
            }
        };
        let f = prep.force(p, Motion::Contracting);
        if !f.is_finite() {
            return Err((
                k,
                ModelError::Numerical(format!("non-finite force at {:.2} cm", l * 100.0)),
            ));
        }
        out.push(f.max(0.0));
    }
    Ok(out)
}

struct Group {
    key: String,
    base: Muscle,
    /// Indices into the data points.
    idx: Vec<usize>,
    /// (length, pressure) of those points.
    pts: Vec<(f64, f64)>,
}

fn groups(data: &CalibrationData, req: &CalibrationRequest) -> Result<Vec<Group>, CalibrateError> {
    let file = &data.source;
    if let Some(m) = &req.start {
        return Ok(vec![Group {
            key: String::new(),
            base: m.clone(),
            idx: (0..data.points.len()).collect(),
            pts: data
                .points
                .iter()
                .map(|p| (p.length_m, p.pressure_pa))
                .collect(),
        }]);
    }
    let mut out: Vec<Group> = Vec::new();
    for (i, p) in data.points.iter().enumerate() {
        let Some(proto) = &p.prototype else {
            return Err(CalibrateError::NoStart { file: file.clone() });
        };
        let key = proto.key();
        let g = match out.iter_mut().position(|g| g.key == key) {
            Some(j) => &mut out[j],
            None => {
                // The starting muscle reaches every row of its prototype (a pre-stretched tube).
                let base = proto
                    .muscle_reaching(longest_row_m(data, &key))
                    .map_err(|source| CalibrateError::Prototype {
                        file: file.clone(),
                        row: p.row,
                        prototype: key.clone(),
                        source,
                    })?;
                out.push(Group {
                    key,
                    base,
                    idx: Vec::new(),
                    pts: Vec::new(),
                });
                out.last_mut().expect("just pushed")
            }
        };
        g.idx.push(i);
        g.pts.push((p.length_m, p.pressure_pa));
    }
    Ok(out)
}

/// The longest row of the prototype with key `key`, m (0 if it has none).
fn longest_row_m(data: &CalibrationData, key: &str) -> f64 {
    data.points
        .iter()
        .filter(|p| p.prototype.as_ref().is_some_and(|q| q.key() == key))
        .fold(0.0f64, |l, p| l.max(p.length_m))
}

/// Predictions of every point with parameter values `x`, in data order.
fn predict_all(
    groups: &[Group],
    params: &[Param],
    x: &[f64],
    n: usize,
) -> Result<Vec<f64>, (usize, ModelError)> {
    let mut out = vec![0.0; n];
    for g in groups {
        let m = apply(&g.base, params, x).map_err(|e| (g.idx[0], e))?;
        let f = forces(&m, &g.pts).map_err(|(k, e)| (g.idx[k], e))?;
        for (&i, v) in g.idx.iter().zip(f) {
            out[i] = v;
        }
    }
    Ok(out)
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 { 0.0 } else { (s / n as f64).sqrt() }
}

/// RMS / (max − min of `vals`), %; `None` if the values do not vary.
fn nrms(rms: f64, vals: &[f64]) -> Option<f64> {
    let lo = vals.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    (hi > lo).then(|| 100.0 * rms / (hi - lo))
}

/// The checks of data and request that need no model.
fn check(data: &CalibrationData, params: &[Param]) -> Result<(), CalibrateError> {
    let file = data.source.clone();
    if params.is_empty() {
        return Err(CalibrateError::Param(
            "no parameters to fit; e.g. --fit friction,bladder_stiffness".into(),
        ));
    }
    for (i, p) in params.iter().enumerate() {
        if params[..i].contains(p) {
            return Err(CalibrateError::Param(format!(
                "parameter \"{p}\" is listed twice"
            )));
        }
    }
    let m = data.points.len();
    if m == 0 {
        return Err(DataError::Empty { file }.into());
    }
    if m <= params.len() {
        return Err(CalibrateError::TooFewRows {
            file,
            rows: m,
            params: params.len(),
        });
    }
    if data.points.iter().all(|p| p.force_n == 0.0) {
        return Err(CalibrateError::AllForcesZero { file });
    }
    if data.points.iter().all(|p| p.pressure_pa == 0.0) {
        return Err(CalibrateError::NoVariation {
            file,
            message: "every row is at zero pressure: a deflated muscle exerts no force to fit"
                .into(),
        });
    }
    let p0 = &data.points[0];
    if data
        .points
        .iter()
        .all(|p| p.length_m == p0.length_m && p.pressure_pa == p0.pressure_pa)
    {
        return Err(CalibrateError::NoVariation {
            file,
            message: format!(
                "every row is at the same length ({:.2} cm) and pressure ({:.1} kPa): \
                 vary the length or the pressure",
                p0.length_m * 100.0,
                p0.pressure_pa / 1e3
            ),
        });
    }
    Ok(())
}

/// (lower, upper, scale) per parameter: the bounds every prototype allows, the scale of the
/// first.
fn bounds(params: &[Param], groups: &[Group]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut lower = Vec::new();
    let mut upper = Vec::new();
    let mut scale = Vec::new();
    for p in params {
        let (mut lo, mut hi, s) = p.bounds(&groups[0].base);
        for g in &groups[1..] {
            let (l, h, _) = p.bounds(&g.base);
            lo = lo.max(l);
            hi = hi.min(h);
        }
        lower.push(lo);
        upper.push(hi.max(lo));
        scale.push(s);
    }
    (lower, upper, scale)
}

impl Calibration {
    /// Muscle `m` with this calibration's fitted *shared* constants ([`Param::is_shared`]:
    /// friction, bladder stiffness and thickness, braid wall) in place of its own, its geometry
    /// untouched: how a calibration made on some prototypes carries to one it did not see
    /// (`bpm validate --cv prototype`). `bladder_stiffness` multiplies `m`'s own law.
    pub fn with_shared_constants(&self, m: &Muscle) -> Result<Muscle, ModelError> {
        let shared: Vec<&FittedParam> =
            self.values.iter().filter(|v| v.param.is_shared()).collect();
        let params: Vec<Param> = shared.iter().map(|v| v.param).collect();
        let x: Vec<f64> = shared.iter().map(|v| v.value).collect();
        let mut out = m.clone();
        apply_shared(&mut out, m, &params, &x);
        out.validate()?;
        Ok(out)
    }
}

/// Fit `req.fit` to `data`. See the module documentation for the model and the statistics.
pub fn calibrate(
    data: &CalibrationData,
    req: &CalibrationRequest,
) -> Result<Calibration, CalibrateError> {
    check(data, &req.fit)?;
    let params = &canonical(&req.fit);
    let file = data.source.clone();
    let m = data.points.len();
    let mut warnings = Vec::new();
    if req.start.is_some() && data.points.iter().any(|p| p.prototype.is_some()) {
        warnings.push(
            "the rows' prototype columns are ignored: every row uses the given muscle".to_string(),
        );
    }
    let groups = groups(data, req)?;
    check_params_fit_groups(&file, params, &groups)?;
    // Start values: the first prototype's (shared constants are equal on every preset).
    let x0: Vec<f64> = params.iter().map(|p| p.value_on(&groups[0].base)).collect();
    let (lower, upper, scale) = bounds(params, &groups);
    let measured: Vec<f64> = data.points.iter().map(|p| p.force_n).collect();
    let start_pred = start_prediction(data, &groups, params, &x0)?;
    let nested =
        fit_nested(&groups, params, &measured, &x0, (&lower, &upper, &scale)).ok_or_else(|| {
            CalibrateError::Numerical {
                file: file.clone(),
                message: "the starting point cannot be evaluated".into(),
            }
        })?;
    let sol = nested.sol;
    if !sol.converged {
        warnings.push(format!(
            "the fit stopped after {} iterations without meeting its convergence tests",
            sol.iterations
        ));
    }
    let stats = statistics(&sol, params, &mut warnings);
    let values = fitted_values(
        params,
        &x0,
        &sol.x,
        (&lower, &upper, &scale),
        &stats,
        &mut warnings,
    );
    let (prototypes, key_of) = fitted_prototypes(&file, &groups, params, &sol.x, m)?;
    let residuals = residuals_of(data, &key_of, &start_pred, &sol.r);
    let rms_n = rms(sol.r.iter().cloned());
    Ok(Calibration {
        source: file,
        muscle: prototypes[0].1.clone(),
        prototypes,
        values,
        correlation: stats.correlation,
        condition_number: stats.condition_number,
        rms_n,
        start_rms_n: rms(start_pred.iter().zip(&measured).map(|(f, y)| f - y)),
        nrms_pct: nrms(rms_n, &measured),
        per_length: per_length(&residuals),
        residuals,
        warnings,
        iterations: sol.iterations,
        started_from: nested.started_from,
        runs: nested.runs,
    })
}

/// The force of every row at the start values `x0`; a row the starting muscle cannot reach is
/// refused with its row number.
fn start_prediction(
    data: &CalibrationData,
    groups: &[Group],
    params: &[Param],
    x0: &[f64],
) -> Result<Vec<f64>, CalibrateError> {
    predict_all(groups, params, x0, data.points.len()).map_err(|(i, source)| {
        let p = &data.points[i];
        CalibrateError::Unreachable {
            file: data.source.clone(),
            row: p.row,
            length_cm: p.length_m * 100.0,
            source,
        }
    })
}

/// Every row's residual: its prototype key, the start and fitted forces (the fit's residual
/// `r` is fitted − measured).
fn residuals_of(
    data: &CalibrationData,
    key_of: &[String],
    start_pred: &[f64],
    r: &[f64],
) -> Vec<Residual> {
    data.points
        .iter()
        .enumerate()
        .map(|(i, p)| Residual {
            row: p.row,
            prototype: key_of[i].clone(),
            length_m: p.length_m,
            pressure_pa: p.pressure_pa,
            measured_n: p.force_n,
            start_n: start_pred[i],
            predicted_n: r[i] + p.force_n,
        })
        .collect()
}

/// Refuse a fit the rows cannot carry: one prototype's geometry over several prototypes, or a
/// wall constant on a muscle without a wall.
fn check_params_fit_groups(
    file: &str,
    params: &[Param],
    groups: &[Group],
) -> Result<(), CalibrateError> {
    if let Some(p) = params.iter().find(|p| !p.is_shared())
        && groups.len() > 1
    {
        let keys: Vec<_> = groups.iter().map(|g| g.key.as_str()).collect();
        return Err(CalibrateError::Param(format!(
            "{file}: \"{p}\" is one prototype's geometry, but the rows belong to {} prototypes \
             ({}); fit it on the rows of one prototype, or fit only shared constants \
             (friction, bladder_stiffness, bladder_thickness, wall)",
            groups.len(),
            keys.join(", ")
        )));
    }
    if let Some(p) = params.iter().find(|p| p.needs_wall())
        && let Some(g) = groups.iter().find(|g| g.base.wall.is_none())
    {
        return Err(CalibrateError::Param(format!(
            "{file}: \"{p}\" is a constant of a thick elastomer wall, but the muscle of {} has \
             no [wall] section; calibrate a commercial muscle with --family tube, or give a \
             --muscle whose TOML has a [wall] section",
            if g.key.is_empty() {
                "--muscle"
            } else {
                g.key.as_str()
            }
        )));
    }
    Ok(())
}

/// Each fitted parameter with its start, standard error and bounds, warning of the ones that
/// are not identifiable or stopped at a bound.
fn fitted_values(
    params: &[Param],
    x0: &[f64],
    x: &[f64],
    (lower, upper, scale): (&[f64], &[f64], &[f64]),
    stats: &Statistics,
    warnings: &mut Vec<String>,
) -> Vec<FittedParam> {
    let mut values = Vec::new();
    for (i, &p) in params.iter().enumerate() {
        if let Some(se) = stats.std_error[i]
            && se > x[i].abs()
        {
            warnings.push(format!(
                "{p} is not identifiable: its standard error {} is larger than its value {}",
                p.display(se),
                p.display(x[i])
            ));
        }
        let at_bound = (x[i] - lower[i]).abs() <= 1e-9 * scale[i]
            || (x[i] - upper[i]).abs() <= 1e-9 * scale[i];
        if at_bound {
            warnings.push(format!(
                "{p} stopped at its bound {} (allowed {} … {}); its standard error assumes it \
                 were free",
                p.display(x[i]),
                p.display(lower[i]),
                p.display(upper[i])
            ));
        }
        values.push(FittedParam {
            param: p,
            start: x0[i],
            value: x[i],
            std_error: stats.std_error[i],
            lower: lower[i],
            upper: upper[i],
        });
    }
    values
}

/// Every group's muscle with the fitted values, and the prototype key of each of the `m` rows.
type FittedPrototypes = (Vec<(String, Muscle)>, Vec<String>);

fn fitted_prototypes(
    file: &str,
    groups: &[Group],
    params: &[Param],
    x: &[f64],
    m: usize,
) -> Result<FittedPrototypes, CalibrateError> {
    let mut prototypes = Vec::new();
    let mut key_of = vec![String::new(); m];
    for g in groups {
        let fitted = apply(&g.base, params, x).map_err(|e| CalibrateError::Numerical {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        prototypes.push((g.key.clone(), fitted));
        for &i in &g.idx {
            key_of[i].clone_from(&g.key);
        }
    }
    Ok((prototypes, key_of))
}

impl Calibration {
    /// The fitted value of `p`, SI, if it was fitted.
    pub fn value(&self, p: Param) -> Option<f64> {
        self.values.iter().find(|v| v.param == p).map(|v| v.value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn param_names_round_trip_and_errors_list_them() {
        for p in Param::ALL {
            assert_eq!(Param::parse(p.name()).unwrap(), p);
        }
        let e = Param::parse("stiffness").unwrap_err().to_string();
        assert!(
            e.contains("bladder_stiffness") && e.contains("turns"),
            "{e}"
        );
        assert!(Param::parse_list("friction,friction").is_err());
        assert!(Param::parse_list("").is_err());
        assert_eq!(
            Param::parse_list("friction, wall").unwrap(),
            vec![Param::Friction, Param::Wall]
        );
    }

    #[test]
    fn turns_keep_the_coverage_and_the_jamming_angles() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        let (js0, _) = geometry::jamming_angles(&m.braid).unwrap();
        let f = apply(&m, &[Param::Turns, Param::FibreLength], &[2.5, 0.30]).unwrap();
        let (js, _) = geometry::jamming_angles(&f.braid).unwrap();
        assert!((js - js0).abs() < 1e-12);
        // The default cone stays the default of the new braid.
        let c = crate::model::muscle::default_cone_generator(&f.braid, f.end_diameter_m).unwrap();
        assert!((f.cone_generator_m - c).abs() < 1e-12);
    }

    #[test]
    fn stiffness_multiplies_the_law() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        let f = apply(&m, &[Param::BladderStiffness], &[2.0]).unwrap();
        assert_eq!(
            f.bladder.law.stress_pa(0.5),
            2.0 * m.bladder.law.stress_pa(0.5)
        );
    }

    #[test]
    fn a_tube_start_reaches_its_longest_row() {
        // Rows to 1.05 × the nominal length (a pre-stretched muscle): the start reaches them,
        // the wall stays unstressed at the nominal length with its fibre layer at ID + 2 t_i,
        // and without longer rows the start is the nominal one, bit for bit.
        let (ln, id) = (0.25, 0.010);
        let nominal = commercial_tube_start(ln, id, None).unwrap();
        assert_eq!(
            commercial_tube_start_reaching(ln, id, None, ln).unwrap(),
            nominal
        );
        assert!(
            crate::model::geometry::frustum_length_range(&nominal)
                .unwrap()
                .1
                < 1.05 * ln
        );
        let m = commercial_tube_start_reaching(ln, id, None, 1.05 * ln).unwrap();
        let (_, hi) = crate::model::geometry::frustum_length_range(&m).unwrap();
        assert!(hi > 1.05 * ln, "reaches {hi} m");
        let w = m.wall.as_ref().unwrap();
        assert_eq!(w.rest_length_m, ln);
        let d_rest = id + 2.0 * TUBE_INNER_LAYER_M;
        assert!((w.rest_diameter_m(&m.braid) - d_rest).abs() < 1e-12);
    }

    #[test]
    fn commercial_start_has_the_nominal_size() {
        let m = commercial_start(0.20, 0.008, None).unwrap();
        assert!((m.braid.original_length_m() - 0.20).abs() < 1e-12);
        assert!((m.bladder.diameter_m - 0.010).abs() < 1e-12);
        assert!((m.braid.original_diameter_m() - 0.010_508).abs() < 1e-12);
        assert_eq!(m.bladder.length_m, 0.20);
    }
}

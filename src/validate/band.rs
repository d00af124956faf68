//! `bpm validate --band LEVEL`: the prediction band of every row, and how often it holds.
//!
//! Each model's discrepancy law ([`Discrepancy`], `model::band`) is fitted to its own residuals:
//! on isometric rows r = ln(F_measured / F_model) at the held length's state c = L / L_y; on
//! concentric rows r = s_measured − s_model in cm at the predicted final state
//! c = (L₀ − s_model) / L_y, with L_y the fibre length the row's muscle had (as built where its
//! deflated length gave it, [`as_built`](crate::model::as_built)). Nothing measured enters a
//! row's state, so the band can be drawn before the measurement.
//!
//! The contraction residual is in cm, not per unit of fibre length: the contraction errors of the
//! shipped rows do not grow with the muscle's length (n1 +0.66 cm, n3 −0.23 cm for one braid),
//! and the strain form gave the same held-out coverage of the 90 % band (85.4 %) with wider
//! bands (median ±1.05 cm against ±0.64 cm). That choice was made on the shipped rows.
//!
//! Two figures per table:
//! - **in sample**: the law fitted to every row of the table, the band of each row from it (the
//!   band `bpm predict` and `bpm design` use, fitted to the built-in tables);
//! - **held out** (with `--cv prototype`): for each prototype in turn, the law fitted to the
//!   other prototypes' rows only, and the prototype's rows judged by it. This is the honest
//!   figure: how often the band holds on a muscle it has not seen.
//!
//! Coverage is the share of rows whose measurement lies inside its band; the median half-width
//! is in N and % of the prediction (isometric) or in cm (concentric).

use super::{RowResult, Validation, prediction, v};
use crate::model::ModelId;
use crate::model::band::Discrepancy;

/// Which table a row is from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Test {
    /// Held at a length and inflated (force, N).
    Isometric,
    /// Contracting under a hanging mass (contraction, cm).
    Concentric,
}

/// The state c of row `r` under model `id`'s prediction (no measurement needed).
pub fn state(r: &RowResult, id: ModelId, test: Test) -> Option<f64> {
    let ly = r.fibre_length_cm();
    match test {
        Test::Isometric => Some(v(&r.row, 4) / ly),
        Test::Concentric => Some((v(&r.row, 6) - prediction(r, id)?) / ly),
    }
}

/// The residual of row `r` under model `id` in the law's unit, with its state.
pub fn residual(r: &RowResult, id: ModelId, test: Test) -> Option<(f64, f64)> {
    let (m, p) = (r.measured?, prediction(r, id)?);
    let res = match test {
        Test::Isometric if m > 0.0 && p > 0.0 => (m / p).ln(),
        Test::Isometric => return None,
        Test::Concentric => m - p,
    };
    Some((state(r, id, test)?, res))
}

/// The band [lo, hi] of row `r` under model `id` from law `d` at `level`: N for an isometric
/// row, cm of contraction (not below zero) for a concentric one.
pub fn row_band(
    r: &RowResult,
    id: ModelId,
    test: Test,
    d: &Discrepancy,
    level: f64,
) -> Option<(f64, f64)> {
    let p = prediction(r, id)?;
    let hw = d.half_width(state(r, id, test)?, level, 0.0);
    Some(match test {
        Test::Isometric => (p * (-hw).exp(), p * hw.exp()),
        Test::Concentric => ((p - hw).max(0.0), p + hw),
    })
}

/// How often the bands of one table held.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Coverage {
    /// Rows with a measurement and a band.
    pub rows: usize,
    /// Of them, rows whose measurement lies inside the band.
    pub inside: usize,
    /// inside / rows, %.
    pub coverage_pct: f64,
    /// Median half-width of the bands: N (isometric) or cm (concentric).
    pub median_half_width: f64,
    /// Median half-width as % of the prediction (isometric only).
    pub median_half_width_pct: Option<f64>,
}

/// One model's bands on one table.
#[derive(Clone, Debug, PartialEq)]
pub struct TableBands {
    /// The law fitted to every row (in sample); `None` with too few residuals.
    pub law: Option<Discrepancy>,
    /// Each row's band (in the table's row order), in sample.
    pub rows: Vec<Option<(f64, f64)>>,
    /// In-sample coverage.
    pub coverage: Option<Coverage>,
    /// Leave-one-prototype-out coverage, when asked for.
    pub held_out: Option<Coverage>,
}

/// The `--band` section: every model's bands on both tables.
#[derive(Clone, Debug, PartialEq)]
pub struct BandReport {
    /// The level, a fraction (0.9 for 90 %).
    pub level: f64,
    /// Per model: (isometric, concentric).
    pub models: Vec<(ModelId, TableBands, TableBands)>,
}

fn median(mut xs: Vec<f64>) -> Option<f64> {
    if xs.is_empty() {
        return None;
    }
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    Some(if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    })
}

/// Coverage of `bands` on `rows`.
fn coverage(rows: &[RowResult], bands: &[Option<(f64, f64)>], test: Test) -> Option<Coverage> {
    let mut inside = 0;
    let (mut hw, mut hw_pct) = (Vec::new(), Vec::new());
    for (r, b) in rows.iter().zip(bands) {
        let (Some(m), Some((lo, hi))) = (r.measured, *b) else {
            continue;
        };
        inside += usize::from(lo <= m && m <= hi);
        hw.push(0.5 * (hi - lo));
        if test == Test::Isometric {
            hw_pct.push(50.0 * (hi - lo) / (lo * hi).sqrt());
        }
    }
    let n = hw.len();
    (n > 0).then(|| Coverage {
        rows: n,
        inside,
        coverage_pct: 100.0 * inside as f64 / n as f64,
        median_half_width: median(hw).expect("n > 0"),
        median_half_width_pct: median(hw_pct),
    })
}

/// The law of model `id` fitted to `rows` (those `keep` admits).
fn law(
    rows: &[RowResult],
    id: ModelId,
    test: Test,
    keep: impl Fn(&RowResult) -> bool,
) -> Option<Discrepancy> {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| keep(r))
        .filter_map(|r| residual(r, id, test))
        .collect();
    Discrepancy::fit(&pts).ok()
}

/// One model's bands on one table, with the held-out coverage when `held_out`.
fn table_bands(
    rows: &[RowResult],
    id: ModelId,
    test: Test,
    level: f64,
    held_out: bool,
) -> TableBands {
    let all = law(rows, id, test, |_| true);
    let bands: Vec<Option<(f64, f64)>> = rows
        .iter()
        .map(|r| row_band(r, id, test, all.as_ref()?, level))
        .collect();
    let held = held_out.then(|| {
        let out: Vec<Option<(f64, f64)>> = rows
            .iter()
            .map(|r| {
                let d = law(rows, id, test, |o| o.prototype != r.prototype)?;
                row_band(r, id, test, &d, level)
            })
            .collect();
        coverage(rows, &out, test)
    });
    TableBands {
        coverage: coverage(rows, &bands, test),
        law: all,
        rows: bands,
        held_out: held.flatten(),
    }
}

impl Validation {
    /// Adds the `--band` section at `level` (a fraction), with the leave-one-prototype-out
    /// coverage when `held_out`.
    pub fn add_band(&mut self, level: f64, held_out: bool) {
        let models = self
            .summary
            .iter()
            .map(|(id, _)| {
                (
                    *id,
                    table_bands(&self.isometric, *id, Test::Isometric, level, held_out),
                    table_bands(&self.concentric, *id, Test::Concentric, level, held_out),
                )
            })
            .collect();
        self.band = Some(BandReport { level, models });
    }
}

/// Model `id`'s isometric discrepancy law on the built-in tables (Tables ): the band
/// `bpm predict`, `bpm design` and the Python package put round a force.
pub fn builtin_force_law(id: ModelId) -> Result<Discrepancy, crate::model::ModelError> {
    let (iso, _) =
        super::builtin_tables().map_err(|e| crate::model::ModelError::InvalidParameter {
            name: "built-in tables",
            value: f64::NAN,
            expected: e.to_string(),
        })?;
    let val = super::validate(Some(&iso), None, &[id], None);
    law(&val.isometric, id, Test::Isometric, |_| true).ok_or_else(|| {
        crate::model::ModelError::InvalidParameter {
            name: "built-in tables",
            value: val.isometric.len() as f64,
            expected: format!("rows on which {id} can be evaluated"),
        }
    })
}

/// The laws a design with `[requirement] confidence` is judged by: the force-based model's
/// isometric law (force) and concentric law (contraction, cm), both fitted to the built-in
/// tables. Fitted once per process (the same numbers every time: deterministic).
pub fn design_laws() -> Result<&'static (Discrepancy, Discrepancy), String> {
    static LAWS: std::sync::OnceLock<Result<(Discrepancy, Discrepancy), String>> =
        std::sync::OnceLock::new();
    LAWS.get_or_init(|| {
        let (iso, con) = super::builtin_tables().map_err(|e| e.to_string())?;
        let id = ModelId::ForceBased;
        let val = super::validate(Some(&iso), Some(&con), &[id], None);
        let force = law(&val.isometric, id, Test::Isometric, |_| true);
        let stroke = law(&val.concentric, id, Test::Concentric, |_| true);
        force
            .zip(stroke)
            .ok_or_else(|| "the built-in tables gave no discrepancy law".to_string())
    })
    .as_ref()
    .map_err(Clone::clone)
}

//! `bpm identify`: a linear ARX model of a muscle's dynamics from a time series (thesis 8.2, 8.5.1).
//!
//! ## Model (8-2, 8-15)
//! y(k) = Σ_{i=1..K} a_i y(k−i) + Σ_{i=1..K} b_i u(k−i) + c + e(k),
//!
//! with u the input (e.g. the muscle pressure) and y the output (e.g. the contraction), sampled at
//! a fixed interval dt. The indices run the usual way (a_1 multiplies y(k−1)); thesis (8-15)
//! numbers them the other way round, and its identified model (8-16) reads, in this notation,
//! a = (1.8716, −0.8775), b = (0.1286, −0.1225). The constant c is an addition: a muscle's static
//! map from pressure to contraction does not pass through the origin (the bladder's threshold),
//! and without c that offset would bias every coefficient. For data that has none, c comes out
//! zero.
//!
//! ## Estimate (8-6) and its standard errors
//! θ̂ = [Σ φ φᵀ]⁻¹ Σ φ y with φ(k) = (y(k−1) … y(k−K), u(k−1) … u(k−K), 1) — solved here by QR of
//! the regressor matrix Φ (on faer), which gives the same θ̂ without squaring Φ's condition number.
//! cov θ̂ = s² (ΦᵀΦ)⁻¹ with s² = RSS / (N − p): exact when the noise is the equation error e(k)
//! of (8-2) and white. (Noise on the measured output alone is not ARX noise: then θ̂ is biased,
//! the known weakness of ARX that the thesis mentions.)
//!
//! ## Validation
//! The model is fitted on the first part of the series and *simulated* (not predicted one step
//! ahead) over the held-out tail from the measured outputs just before it: ŷ(k) uses ŷ, not y, for
//! its past outputs. Reported: NRMS = RMS(y − ŷ) / (max y − min y) and
//! fit % = 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖) (the figure MATLAB's `compare` prints).
//!
//! ## Continuous transfer function (8-17)
//! The discrete model is turned into Y(s)/U(s) by inverting the zero-order-hold discretisation:
//! - order 1 exactly: a = e^{−α dt}, b = β (1 − a) / α, so G(s) = β / (s + α) with α = −ln a / dt;
//! - order 2 exactly, through the matrix logarithm of the companion form: Φ = [[a₁, a₂], [1, 0]],
//!   Γ = (1, 0)ᵀ, C = (b₁, b₂); A = ln(Φ) / dt (closed form for a 2 × 2 matrix from its eigenvalues),
//!   B = (Φ − I)⁻¹ A Γ, G(s) = C (sI − A)⁻¹ B;
//! - higher orders, or a model with no real logarithm (order 1 with a₁ ≤ 0, order 2 with a real
//!   pole at z ≤ 0, a pole at z = 1): the bilinear (Tustin) map z = (1 + s dt/2) / (1 − s dt/2),
//!   an approximation. [`TransferFunction::method`] says which was used and
//!   [`Identification::discretisation_reason`] why the exact inverse was impossible. A pole at
//!   z ≤ 0 is typically what a least-squares fit produces when the data does not determine the
//!   second pole (an input that steps once and then stays constant): it alternates sign every
//!   sample, which no sampled continuous system does, and Tustin maps it to a huge real pole.
//!
//! ## What makes a model untrustworthy, said loudly
//! [`Identification::warnings`] (printed as `warning: …` on stderr by `bpm identify`, and in its
//! JSON) names: an unstable model (a discrete pole with |z| ≥ 1 or a continuous one with
//! Re s ≥ 0; [`Identification::stable`]), a badly conditioned least-squares problem (condition
//! number of the normalised ΦᵀΦ above [`CONDITION_WARNING`]; at [`SINGULAR_CONDITION`] the fit is
//! refused), a fallback to Tustin at order ≤ 2, a held-out fit below [`POOR_FIT_PCT`], a
//! diverging simulation, and a held-out tail whose output does not move (its fit % would be a
//! ratio of rounding errors). The poles are the eigenvalues of the companion matrices of the
//! discrete characteristic polynomial and of the continuous denominator (on faer).
//!
//! ## Where the pieces are
//! [`series`] reads the CSV time series, [`arx`] fits and simulates the difference equation,
//! [`tf`] turns it into a continuous transfer function and finds the poles, and `report` prints
//! an [`Identification`] as text or JSON; this file holds what they share (the limits, the
//! errors, the number format) and [`identify`], which runs them in order.

mod arx;
mod report;
mod series;
mod tf;

pub use arx::{Arx, Fit, fit_arx, validate};
pub use series::{Series, parse_series};
pub use tf::{Conversion, Pole, TransferFunction, continuous_tf, continuous_tf_explained};

use arx::{check_order, fit_arx_conditioned};
use tf::poly_roots;

use crate::data::DataError;
use thiserror::Error;

/// Largest ARX order accepted.
pub const MAX_ORDER: usize = 10;

/// Condition number of the column-normalised ΦᵀΦ at or above which the regressors count as
/// linearly dependent and the identification is refused ([`IdentifyError::NotRich`]),
/// dimensionless.
pub const SINGULAR_CONDITION: f64 = 1e12;

/// Condition number of the column-normalised ΦᵀΦ above which an identification is reported as
/// badly conditioned (a warning), dimensionless. The matrix has a unit diagonal, so this
/// measures how nearly the regressors y(k−i), u(k−i), 1 repeat one another, not their units; at
/// 10⁸ a coefficient's standard error can be inflated up to some 10⁴-fold over independent
/// regressors (the same limit as `calibrate`'s [`CONDITION_LIMIT`](super::CONDITION_LIMIT)).
/// Typical causes: a sample time far below the dynamics (use `--decimate`) or an input that is
/// constant most of the time (inflate and exhaust repeatedly).
pub const CONDITION_WARNING: f64 = 1e8;

/// Fit of the simulated output on the held-out tail, 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖), below which
/// the identification is reported as poor (a warning), %. Below 50 % the model's error is more
/// than half the output's own variation.
pub const POOR_FIT_PCT: f64 = 50.0;

/// Why a series could not be identified.
#[derive(Debug, Error)]
pub enum IdentifyError {
    /// Unreadable file, missing column, a cell that is not a number, no rows.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The time column does not advance by a constant step.
    #[error(
        "{file}: row {row}, column \"t_s\": the time step {step_s} s differs from the series' \
         {dt_s} s; resample the series or give the sample time (--dt)"
    )]
    NonUniform {
        /// File name.
        file: String,
        /// 1-based data row.
        row: usize,
        /// The step found there, s.
        step_s: f64,
        /// The mean step, s.
        dt_s: f64,
    },
    /// A bad sample time.
    #[error("{file}: the sample time {dt_s} s must be finite and > 0")]
    BadSampleTime {
        /// File name.
        file: String,
        /// The sample time, s.
        dt_s: f64,
    },
    /// A signal that does not vary.
    #[error("{file}: the {role} \"{column}\" is constant ({value}): {why}")]
    Constant {
        /// File name.
        file: String,
        /// "input" or "output".
        role: &'static str,
        /// Column name.
        column: String,
        /// Its value.
        value: f64,
        /// Why that cannot be identified.
        why: &'static str,
    },
    /// Too few samples for the order.
    #[error(
        "{file}: {samples} samples cannot identify an order-{order} ARX model \
         ({params} coefficients); give at least {needed} samples (or a lower order)"
    )]
    TooShort {
        /// File name.
        file: String,
        /// Samples available.
        samples: usize,
        /// Order asked for.
        order: usize,
        /// Coefficients to fit.
        params: usize,
        /// Samples needed.
        needed: usize,
    },
    /// The input does not excite the system enough.
    #[error(
        "{file}: the regressors are linearly dependent (condition number {condition:.3e}): the \
         input is not rich enough to identify an order-{order} model; use a richer input (steps \
         of several sizes, a PRBS, a multi-sine) or a lower order"
    )]
    NotRich {
        /// File name.
        file: String,
        /// Order.
        order: usize,
        /// Condition number of the normalised ΦᵀΦ.
        condition: f64,
    },
    /// A bad `--order` or `--validate`.
    #[error("{0}")]
    Argument(String),
}

/// Five significant digits, scientific outside 10⁻³…10⁵.
fn sig(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.4e}");
    }
    let digits = (4 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The result of [`identify`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Identification {
    /// The series' source and columns.
    pub source: String,
    /// Input column.
    pub input: String,
    /// Output column.
    pub output: String,
    /// The model (fitted on the training part).
    pub arx: Arx,
    /// Its continuous transfer function.
    pub tf: TransferFunction,
    /// Samples used for the fit.
    pub train_samples: usize,
    /// Simulated fit on the training part.
    pub train: Fit,
    /// Simulated fit on the held-out tail, if one was asked for.
    pub validation: Option<Fit>,
    /// Why the transfer function is the Tustin approximation (`None`: the exact ZOH inverse).
    pub discretisation_reason: Option<String>,
    /// Poles of the discrete model, roots of z^K − a₁ z^(K−1) − … − a_K (largest |z| first).
    pub discrete_poles: Vec<Pole>,
    /// Poles of the continuous transfer function, roots of its denominator, 1/s.
    pub continuous_poles: Vec<Pole>,
    /// Every discrete pole inside the unit circle (|z| < 1) and every continuous pole in the
    /// left half-plane (Re s < 0).
    pub stable: bool,
    /// Condition number of the column-normalised ΦᵀΦ of the fit, dimensionless (warned about
    /// above [`CONDITION_WARNING`]).
    pub condition_number: f64,
    /// What makes this model untrustworthy: instability, bad conditioning, a fallback to
    /// Tustin at order ≤ 2, a poor or meaningless held-out fit. Empty for a model to use.
    pub warnings: Vec<String>,
}

/// The warnings of an identification (see [`Identification::warnings`]).
fn warnings_of(id: &Identification, poles_ok: bool) -> Vec<String> {
    let mut w = Vec::new();
    if !poles_ok {
        w.push(
            "the poles of the model could not be computed: its stability is unknown".to_string(),
        );
    } else if !id.stable {
        let outside: Vec<String> = id
            .discrete_poles
            .iter()
            .filter(|p| p.abs() >= 1.0)
            .map(|p| format!("z = {p} (|z| = {})", sig(p.abs())))
            .collect();
        let right: Vec<String> = id
            .continuous_poles
            .iter()
            .filter(|p| p.re >= 0.0)
            .map(|p| format!("s = {p} /s"))
            .collect();
        let mut where_ = outside;
        where_.extend(right);
        w.push(format!(
            "the identified model is UNSTABLE: {} (|z| ≥ 1, Re s ≥ 0); its simulation grows \
             without bound and its transfer function describes no muscle. Use a richer input \
             (repeated inflate/exhaust phases), another --decimate or a lower --order",
            where_.join(", ")
        ));
    }
    if id.condition_number > CONDITION_WARNING {
        w.push(format!(
            "the least-squares problem is badly conditioned: condition number of the normalised \
             ΦᵀΦ {:.3e} > {CONDITION_WARNING:.0e}; the coefficients are poorly determined (see \
             their standard errors). Sample more slowly (--decimate) or excite the system more",
            id.condition_number
        ));
    }
    if let Some(why) = &id.discretisation_reason
        && id.arx.order <= 2
    {
        w.push(format!(
            "the exact zero-order-hold inverse is impossible, so the continuous model is the \
             bilinear (Tustin) approximation: {why}"
        ));
    }
    if let Some(v) = &id.validation {
        if v.rms.is_none() {
            w.push("the simulation diverged on the held-out tail".to_string());
        } else {
            match v.fit_pct {
                None => w.push(format!(
                    "the output does not vary over the held-out tail ({} samples): its fit is \
                     undefined and validates nothing; record a series that keeps moving (e.g. \
                     repeated inflate/exhaust phases) or hold out less (--validate)",
                    v.samples
                )),
                Some(f) if f < POOR_FIT_PCT => w.push(format!(
                    "the held-out fit is poor: {f:.1} % < {POOR_FIT_PCT:.0} %: the model does \
                     not predict data it was not fitted to"
                )),
                Some(_) => {}
            }
        }
    }
    w
}

/// Fit an order-`order` ARX model to `series` on its first (1 − `validate_fraction`) and simulate
/// it over the held-out tail. `validate_fraction` in [0, 1); 0 or `None` holds nothing out.
pub fn identify(
    series: &Series,
    order: usize,
    validate_fraction: Option<f64>,
) -> Result<Identification, IdentifyError> {
    check_order(order)?;
    let n = series.y.len().min(series.u.len());
    let f = validate_fraction.unwrap_or(0.0);
    if !(0.0..1.0).contains(&f) {
        return Err(IdentifyError::Argument(format!(
            "the validation fraction {f} is not in [0, 1) (e.g. 0.3 holds out the last 30 %)"
        )));
    }
    let tail = (f * n as f64).round() as usize;
    let train_n = n - tail;
    if tail > 0 && tail <= order {
        return Err(IdentifyError::Argument(format!(
            "the held-out tail of {tail} samples is too short for an order-{order} model; \
             hold out more (--validate) or use a longer series"
        )));
    }
    let (y, u) = (&series.y[..n], &series.u[..n]);
    let (arx, condition_number) = fit_arx_conditioned(
        &series.source,
        &y[..train_n],
        &u[..train_n],
        order,
        series.dt_s,
    )
    .map_err(|e| match e {
        IdentifyError::Constant {
            file,
            role,
            value,
            why,
            ..
        } => IdentifyError::Constant {
            file,
            role,
            column: if role == "input" {
                series.input.clone()
            } else {
                series.output.clone()
            },
            value,
            why,
        },
        other => other,
    })?;
    let train = validate(&arx, &y[..train_n], &u[..train_n], order);
    let validation = (tail > 0).then(|| validate(&arx, y, u, train_n));
    let (tf, discretisation_reason) = continuous_tf_explained(&arx);
    let mut characteristic = vec![1.0];
    characteristic.extend(arx.a.iter().map(|a| -a));
    let discrete = poly_roots(&characteristic);
    let continuous = poly_roots(&tf.denominator);
    let poles_ok = discrete.is_some() && continuous.is_some();
    let discrete_poles = discrete.unwrap_or_default();
    let continuous_poles = continuous.unwrap_or_default();
    let stable = poles_ok
        && discrete_poles.iter().all(|p| p.abs() < 1.0)
        && continuous_poles.iter().all(|p| p.re < 0.0);
    let mut id = Identification {
        source: series.source.clone(),
        input: series.input.clone(),
        output: series.output.clone(),
        tf,
        arx,
        train_samples: train_n,
        train,
        validation,
        discretisation_reason,
        discrete_poles,
        continuous_poles,
        stable,
        condition_number,
        warnings: Vec::new(),
    };
    id.warnings = warnings_of(&id, poles_ok);
    Ok(id)
}

#[cfg(test)]
mod tests;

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

use super::linalg;
use crate::data::DataError;
use std::fmt::Write;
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

/// A uniformly sampled input/output series.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Series {
    /// Source name.
    pub source: String,
    /// Input column name.
    pub input: String,
    /// Output column name.
    pub output: String,
    /// Sample time, s.
    pub dt_s: f64,
    /// Input samples (in the column's unit).
    pub u: Vec<f64>,
    /// Output samples (in the column's unit).
    pub y: Vec<f64>,
}

impl Series {
    /// Every `k`-th sample (k ≥ 1), sample time k·dt. No anti-alias filter: meant for smooth
    /// signals sampled much faster than their dynamics, such as `bpm simulate`'s 10 ms output.
    pub fn decimate(&self, k: usize) -> Series {
        let k = k.max(1);
        Series {
            dt_s: self.dt_s * k as f64,
            u: self.u.iter().step_by(k).copied().collect(),
            y: self.y.iter().step_by(k).copied().collect(),
            ..self.clone()
        }
    }
}

/// Read the columns `input` and `output` of a CSV time series. The sample time is `dt_s` when
/// given, otherwise the step of the `t_s` column, which must then be uniform (to 1 % + 0.1 ms,
/// the rounding of `bpm simulate`'s four decimals).
pub fn parse_series(
    source: &str,
    text: &str,
    input: &str,
    output: &str,
    dt_s: Option<f64>,
) -> Result<Series, IdentifyError> {
    let file = source.to_string();
    let mut wanted = vec![input.to_string(), output.to_string()];
    if dt_s.is_none() {
        wanted.push("t_s".to_string());
    }
    let mut cols = read_columns(&file, text, &wanted)?;
    if cols[0].is_empty() {
        return Err(DataError::Empty { file }.into());
    }
    let dt = match dt_s {
        Some(dt) => dt,
        None => uniform_step(&file, &cols[2])?,
    };
    if !(dt.is_finite() && dt > 0.0) {
        return Err(IdentifyError::BadSampleTime { file, dt_s: dt });
    }
    let y = cols.swap_remove(1);
    let u = cols.swap_remove(0);
    Ok(Series {
        source: file,
        input: input.to_string(),
        output: output.to_string(),
        dt_s: dt,
        u,
        y,
    })
}

/// The `wanted` columns of CSV `text`, every cell a finite number (the error names the file,
/// row, line and column).
fn read_columns(file: &str, text: &str, wanted: &[String]) -> Result<Vec<Vec<f64>>, IdentifyError> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let unreadable = |e: csv::Error| DataError::Unreadable {
        file: file.to_string(),
        reason: e.to_string(),
    };
    let names: Vec<String> = rdr
        .headers()
        .map_err(unreadable)?
        .iter()
        .map(str::to_string)
        .collect();
    let mut idx = Vec::new();
    for w in wanted {
        match names.iter().position(|n| n == w) {
            Some(i) => idx.push(i),
            None => {
                return Err(DataError::MissingColumn {
                    file: file.to_string(),
                    column: w.clone(),
                    required: wanted.join(","),
                    found: names.join(","),
                }
                .into());
            }
        }
    }
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); wanted.len()];
    for (r, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(unreadable)?;
        let line = rec.position().map_or(r as u64 + 2, |p| p.line());
        for (c, &i) in idx.iter().enumerate() {
            let cell = rec.get(i).unwrap_or("");
            match cell.parse::<f64>() {
                Ok(v) if v.is_finite() => cols[c].push(v),
                _ => {
                    return Err(DataError::NotANumber {
                        file: file.to_string(),
                        row: r + 1,
                        line,
                        column: wanted[c].clone(),
                        value: cell.to_string(),
                        example: "12.5",
                    }
                    .into());
                }
            }
        }
    }
    Ok(cols)
}

/// The sample time of a `t_s` column, s: its mean step, refused when the column is too short,
/// not increasing, or any step differs from the mean by more than 1 % (+ 0.1 ms).
fn uniform_step(file: &str, t: &[f64]) -> Result<f64, IdentifyError> {
    let file = file.to_string();
    if t.len() < 2 {
        return Err(IdentifyError::TooShort {
            file,
            samples: t.len(),
            order: 1,
            params: 3,
            needed: 5,
        });
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(IdentifyError::BadSampleTime { file, dt_s: dt });
    }
    for (k, w) in t.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - dt).abs() > 0.01 * dt + 1e-4 {
            return Err(IdentifyError::NonUniform {
                file,
                row: k + 2,
                step_s: step,
                dt_s: dt,
            });
        }
    }
    Ok(dt)
}

/// An identified ARX model (coefficients in the units of the series' columns).
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Arx {
    /// Order K.
    pub order: usize,
    /// a_1 … a_K (coefficients of y(k−1) … y(k−K)).
    pub a: Vec<f64>,
    /// b_1 … b_K (coefficients of u(k−1) … u(k−K)).
    pub b: Vec<f64>,
    /// Constant c (output unit).
    pub offset: f64,
    /// Standard errors of a.
    pub a_std: Vec<f64>,
    /// Standard errors of b.
    pub b_std: Vec<f64>,
    /// Standard error of c.
    pub offset_std: f64,
    /// Sample time, s.
    pub dt_s: f64,
    /// RMS of the one-step (equation) residuals on the fitted data, output unit.
    pub residual_rms: f64,
    /// Equations in the fit (samples − K).
    pub equations: usize,
}

fn check_order(order: usize) -> Result<(), IdentifyError> {
    if (1..=MAX_ORDER).contains(&order) {
        Ok(())
    } else {
        Err(IdentifyError::Argument(format!(
            "ARX order {order} is not in 1…{MAX_ORDER}"
        )))
    }
}

fn samples_needed(order: usize) -> usize {
    // K initial samples, then at least twice as many equations as coefficients.
    order + 2 * (2 * order + 1)
}

fn constant(v: &[f64]) -> Option<f64> {
    let first = v[0];
    v.iter().all(|x| *x == first).then_some(first)
}

/// Fit an order-`order` ARX model to output `y` and input `u` sampled every `dt_s` s (thesis 8-6).
/// `source` names the data in errors.
pub fn fit_arx(
    source: &str,
    y: &[f64],
    u: &[f64],
    order: usize,
    dt_s: f64,
) -> Result<Arx, IdentifyError> {
    fit_arx_conditioned(source, y, u, order, dt_s).map(|(arx, _)| arx)
}

/// [`fit_arx`] and the condition number of the column-normalised ΦᵀΦ, dimensionless.
fn fit_arx_conditioned(
    source: &str,
    y: &[f64],
    u: &[f64],
    order: usize,
    dt_s: f64,
) -> Result<(Arx, f64), IdentifyError> {
    check_order(order)?;
    let file = source.to_string();
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(IdentifyError::BadSampleTime { file, dt_s });
    }
    let n = y.len().min(u.len());
    let p = 2 * order + 1;
    let needed = samples_needed(order);
    if n < needed {
        return Err(IdentifyError::TooShort {
            file,
            samples: n,
            order,
            params: p,
            needed,
        });
    }
    if let Some(v) = constant(&u[..n]) {
        return Err(IdentifyError::Constant {
            file,
            role: "input",
            column: "u".into(),
            value: v,
            why: "a constant input excites nothing, so its effect cannot be told from the offset",
        });
    }
    if let Some(v) = constant(&y[..n]) {
        return Err(IdentifyError::Constant {
            file,
            role: "output",
            column: "y".into(),
            value: v,
            why: "an output that never moves has no dynamics to identify",
        });
    }
    let rows: Vec<Vec<f64>> = (order..n)
        .map(|k| {
            let mut r = Vec::with_capacity(p);
            r.extend((1..=order).map(|i| y[k - i]));
            r.extend((1..=order).map(|i| u[k - i]));
            r.push(1.0);
            r
        })
        .collect();
    let rhs: Vec<f64> = (order..n).map(|k| y[k]).collect();
    let m = rows.len();
    // Normalise the columns (pressures in kPa next to a column of ones) before the QR.
    let norms: Vec<f64> = (0..p)
        .map(|j| rows.iter().map(|r| r[j] * r[j]).sum::<f64>().sqrt())
        .collect();
    if norms.contains(&0.0) {
        return Err(IdentifyError::NotRich {
            file,
            order,
            condition: f64::INFINITY,
        });
    }
    let scaled: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.iter().zip(&norms).map(|(v, s)| v / s).collect())
        .collect();
    let gram = linalg::gram(&scaled, p);
    let condition = linalg::condition_number(&gram);
    if condition.is_nan() || condition >= SINGULAR_CONDITION {
        return Err(IdentifyError::NotRich {
            file,
            order,
            condition,
        });
    }
    let theta_s = linalg::lstsq(&scaled, p, &rhs).ok_or_else(|| IdentifyError::NotRich {
        file: file.clone(),
        order,
        condition,
    })?;
    let theta: Vec<f64> = theta_s.iter().zip(&norms).map(|(t, s)| t / s).collect();
    let resid: Vec<f64> = rows
        .iter()
        .zip(&rhs)
        .map(|(r, y)| y - r.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>())
        .collect();
    let rss: f64 = resid.iter().map(|v| v * v).sum();
    let s2 = rss / (m - p) as f64;
    let inv = linalg::spd_inverse(&gram).ok_or(IdentifyError::NotRich {
        file,
        order,
        condition,
    })?;
    let se: Vec<f64> = (0..p)
        .map(|j| (s2 * inv[j][j]).max(0.0).sqrt() / norms[j])
        .collect();
    let arx = Arx {
        order,
        a: theta[..order].to_vec(),
        b: theta[order..2 * order].to_vec(),
        offset: theta[2 * order],
        a_std: se[..order].to_vec(),
        b_std: se[order..2 * order].to_vec(),
        offset_std: se[2 * order],
        dt_s,
        residual_rms: (rss / m as f64).sqrt(),
        equations: m,
    };
    Ok((arx, condition))
}

impl Arx {
    /// Simulate the model over `start..y.len()`: outputs before `start` (at least K of them) are
    /// the measured ones, later ones the model's own. Returns ŷ(start..).
    pub fn simulate(&self, y: &[f64], u: &[f64], start: usize) -> Vec<f64> {
        let k0 = start.max(self.order);
        let n = y.len().min(u.len());
        let mut yh: Vec<f64> = y[..k0.min(n)].to_vec();
        for k in k0..n {
            let mut v = self.offset;
            for i in 1..=self.order {
                v += self.a[i - 1] * yh[k - i] + self.b[i - 1] * u[k - i];
            }
            yh.push(v);
        }
        yh.split_off(start.min(yh.len()))
    }

    /// The difference equation as text, e.g.
    /// `y(k) = 1.8716 y(k−1) − 0.8775 y(k−2) + 0.1286 u(k−1) − 0.1225 u(k−2) + 0`.
    pub fn equation(&self) -> String {
        let mut s = String::from("y(k) =");
        let mut first = true;
        let mut term = |s: &mut String, c: f64, what: String| {
            let sign = if c < 0.0 { "−" } else { "+" };
            if first {
                let _ = write!(
                    s,
                    " {}{} {what}",
                    if c < 0.0 { "−" } else { "" },
                    sig(c.abs())
                );
                first = false;
            } else {
                let _ = write!(s, " {sign} {} {what}", sig(c.abs()));
            }
        };
        for (i, a) in self.a.iter().enumerate() {
            term(&mut s, *a, format!("y(k−{})", i + 1));
        }
        for (i, b) in self.b.iter().enumerate() {
            term(&mut s, *b, format!("u(k−{})", i + 1));
        }
        term(&mut s, self.offset, String::new());
        s.trim_end().to_string()
    }
}

/// Simulation fit of a model to a stretch of data.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Fit {
    /// Samples compared.
    pub samples: usize,
    /// RMS(y − ŷ), output unit; `None` if the simulation diverged.
    pub rms: Option<f64>,
    /// RMS / (max y − min y), %; `None` if y does not vary (to rounding) or the simulation
    /// diverged.
    pub nrms_pct: Option<f64>,
    /// 100 (1 − ‖y − ŷ‖ / ‖y − ȳ‖), %; `None` if y is constant (to rounding) or the
    /// simulation diverged.
    pub fit_pct: Option<f64>,
}

/// Simulate `arx` on `y`, `u` from sample `start` (measured outputs before it as initial
/// conditions) and compare with the measured y.
pub fn validate(arx: &Arx, y: &[f64], u: &[f64], start: usize) -> Fit {
    let yh = arx.simulate(y, u, start);
    let ym = &y[start.min(y.len())..start.min(y.len()) + yh.len()];
    let samples = yh.len();
    if samples == 0 || yh.iter().any(|v| !v.is_finite()) {
        return Fit {
            samples,
            rms: None,
            nrms_pct: None,
            fit_pct: None,
        };
    }
    let err: f64 = ym.iter().zip(&yh).map(|(a, b)| (a - b) * (a - b)).sum();
    let mean = ym.iter().sum::<f64>() / samples as f64;
    let dev: f64 = ym.iter().map(|a| (a - mean) * (a - mean)).sum();
    let rms = (err / samples as f64).sqrt();
    let lo = ym.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = ym.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let ok = |v: f64| v.is_finite().then_some(v);
    // A stretch whose output does not move (to rounding) has no variation to explain: ‖y − ȳ‖
    // is then rounding noise and the fit % a meaningless huge number.
    let varies = hi - lo > 1e-12 * hi.abs().max(lo.abs());
    Fit {
        samples,
        rms: ok(rms),
        nrms_pct: varies.then(|| 100.0 * rms / (hi - lo)).and_then(ok),
        fit_pct: (varies && dev > 0.0)
            .then(|| 100.0 * (1.0 - (err / dev).sqrt()))
            .and_then(ok),
    }
}

/// How a discrete model was turned into a continuous one (JSON: `"zoh"`, `"tustin"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Conversion {
    /// Exact inverse of the zero-order-hold discretisation (orders 1 and 2).
    #[serde(rename = "zoh")]
    ZeroOrderHold,
    /// Bilinear (Tustin) approximation.
    #[serde(rename = "tustin")]
    Tustin,
}

/// A continuous transfer function Y(s)/U(s) = N(s) / D(s); coefficients in descending powers of
/// s, D monic. Time unit: s.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct TransferFunction {
    /// Numerator coefficients, highest power first.
    pub numerator: Vec<f64>,
    /// Denominator coefficients, highest power first (leading 1).
    pub denominator: Vec<f64>,
    /// How it was obtained.
    pub method: Conversion,
}

impl TransferFunction {
    /// Static gain N(0)/D(0) (output unit per input unit); `None` for a pole at s = 0.
    pub fn dc_gain(&self) -> Option<f64> {
        let n0 = *self.numerator.last()?;
        let d0 = *self.denominator.last()?;
        (d0 != 0.0).then(|| n0 / d0)
    }
}

fn poly_text(c: &[f64]) -> String {
    let deg = c.len() - 1;
    let mut s = String::new();
    for (i, &v) in c.iter().enumerate() {
        let pow = deg - i;
        if v == 0.0 && c.len() > 1 {
            continue;
        }
        let var = match pow {
            0 => String::new(),
            1 => "s".to_string(),
            k => format!("s^{k}"),
        };
        let mag = if (v.abs() - 1.0).abs() < 1e-12 && pow > 0 {
            String::new()
        } else {
            format!("{} ", sig(v.abs()))
        };
        let sign = if v < 0.0 { "−" } else { "+" };
        if s.is_empty() {
            let _ = write!(s, "{}{mag}{var}", if v < 0.0 { "−" } else { "" });
        } else {
            let _ = write!(s, " {sign} {mag}{var}");
        }
    }
    if s.is_empty() {
        s.push('0');
    }
    s.trim_end().to_string()
}

impl std::fmt::Display for TransferFunction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Y(s)/U(s) = ({}) / ({})",
            poly_text(&self.numerator),
            poly_text(&self.denominator)
        )
    }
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

/// The continuous-time transfer function of `arx` (see the module documentation for the method).
pub fn continuous_tf(arx: &Arx) -> TransferFunction {
    continuous_tf_explained(arx).0
}

/// [`continuous_tf`] and, when it is the Tustin approximation, why: the order, or the discrete
/// pole that has no zero-order-hold preimage.
pub fn continuous_tf_explained(arx: &Arx) -> (TransferFunction, Option<String>) {
    let dt = arx.dt_s;
    let reason = match arx.order {
        1 => {
            let (a, b) = (arx.a[0], arx.b[0]);
            if a > 0.0 {
                let alpha = -a.ln() / dt;
                let beta = if (1.0 - a).abs() < 1e-12 {
                    b / dt
                } else {
                    b * alpha / (1.0 - a)
                };
                return (
                    TransferFunction {
                        numerator: vec![beta],
                        denominator: vec![1.0, alpha],
                        method: Conversion::ZeroOrderHold,
                    },
                    None,
                );
            }
            format!(
                "the discrete pole z = {} is not positive, and e^(−α dt) is positive for every \
                 real α: no continuous first-order model discretises to it",
                sig(a)
            )
        }
        2 => match zoh_order2(arx) {
            Ok(tf) => return (tf, None),
            Err(why) => why,
        },
        k => {
            format!("the exact zero-order-hold inverse is implemented for orders 1 and 2, not {k}")
        }
    };
    (tustin(arx), Some(reason))
}

type M2 = [[f64; 2]; 2];

/// The exact ZOH inverse of an order-2 model, or why there is none.
fn zoh_order2(arx: &Arx) -> Result<TransferFunction, String> {
    let dt = arx.dt_s;
    let phi: M2 = [[arx.a[0], arx.a[1]], [1.0, 0.0]];
    let tr = phi[0][0] + phi[1][1];
    let det = phi[0][0] * phi[1][1] - phi[0][1] * phi[1][0];
    let disc = tr * tr / 4.0 - det;
    let id: M2 = [[1.0, 0.0], [0.0, 1.0]];
    let lin = |alpha: f64, beta: f64, shift: f64| -> M2 {
        // alpha I + beta (Φ − shift I)
        let mut m = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                m[i][j] = alpha * id[i][j] + beta * (phi[i][j] - shift * id[i][j]);
            }
        }
        m
    };
    let log_phi = if disc < 0.0 {
        let mu = tr / 2.0;
        let nu = (-disc).sqrt();
        let modulus = det.sqrt();
        lin(modulus.ln(), nu.atan2(mu) / nu, mu)
    } else {
        let r = disc.sqrt();
        let (l1, l2) = (tr / 2.0 + r, tr / 2.0 - r);
        if l2 <= 0.0 {
            // A pole on the negative real axis (or at 0) has no real logarithm.
            return Err(format!(
                "the discrete pole z = {} lies on the negative real axis (or at 0): it has no \
                 real logarithm (a sampled continuous pole gives z = e^(s dt), never ≤ 0; this \
                 one alternates sign every sample), so no continuous second-order model \
                 discretises to it",
                sig(l2)
            ));
        }
        let h = l1 - l2;
        let dd = if h == 0.0 {
            1.0 / l2
        } else {
            (h / l2).ln_1p() / h
        };
        lin(l2.ln(), dd, l2)
    };
    let a: M2 = [
        [log_phi[0][0] / dt, log_phi[0][1] / dt],
        [log_phi[1][0] / dt, log_phi[1][1] / dt],
    ];
    // B = (Φ − I)⁻¹ A Γ, Γ = (1, 0).
    let pm: M2 = [[phi[0][0] - 1.0, phi[0][1]], [phi[1][0], phi[1][1] - 1.0]];
    let dpm = pm[0][0] * pm[1][1] - pm[0][1] * pm[1][0];
    if dpm.abs() < 1e-14 {
        return Err(
            "a discrete pole at z = 1 (an integrator): B = (Φ − I)⁻¹ A Γ is undefined".into(),
        );
    }
    let ag = [a[0][0], a[1][0]];
    let b = [
        (pm[1][1] * ag[0] - pm[0][1] * ag[1]) / dpm,
        (-pm[1][0] * ag[0] + pm[0][0] * ag[1]) / dpm,
    ];
    let c = [arx.b[0], arx.b[1]];
    // (sI − A)⁻¹ = adj / (s² − tr A s + det A), adj = [[s − A22, A12], [A21, s − A11]].
    let cb = c[0] * b[0] + c[1] * b[1];
    let k = [[-a[1][1], a[0][1]], [a[1][0], -a[0][0]]];
    let ckb = c[0] * (k[0][0] * b[0] + k[0][1] * b[1]) + c[1] * (k[1][0] * b[0] + k[1][1] * b[1]);
    let tra = a[0][0] + a[1][1];
    let deta = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let out = TransferFunction {
        numerator: vec![cb, ckb],
        denominator: vec![1.0, -tra, deta],
        method: Conversion::ZeroOrderHold,
    };
    if out
        .numerator
        .iter()
        .chain(&out.denominator)
        .all(|v| v.is_finite())
    {
        Ok(out)
    } else {
        Err("the matrix logarithm of the companion form is not finite".into())
    }
}

/// Polynomials in ascending powers.
fn poly_mul(p: &[f64], q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; p.len() + q.len() - 1];
    for (i, a) in p.iter().enumerate() {
        for (j, b) in q.iter().enumerate() {
            out[i + j] += a * b;
        }
    }
    out
}

fn tustin(arx: &Arx) -> TransferFunction {
    let k = arx.order;
    let dt = arx.dt_s;
    // z^K A(z⁻¹) = Σ α_j z^{K−j}; z → (2 + s dt)/(2 − s dt), times (2 − s dt)^K.
    let plus = [2.0, dt];
    let minus = [2.0, -dt];
    let map = |coef: &[f64]| -> Vec<f64> {
        let mut acc = vec![0.0; k + 1];
        for (j, &cj) in coef.iter().enumerate() {
            let mut t = vec![cj];
            for _ in 0..(k - j) {
                t = poly_mul(&t, &plus);
            }
            for _ in 0..j {
                t = poly_mul(&t, &minus);
            }
            for (i, v) in t.iter().enumerate() {
                acc[i] += v;
            }
        }
        acc
    };
    let mut alpha = vec![1.0];
    alpha.extend(arx.a.iter().map(|a| -a));
    let mut beta = vec![0.0];
    beta.extend(arx.b.iter().copied());
    let den = map(&alpha);
    let num = map(&beta);
    let lead = den[k];
    let lead = if lead == 0.0 { 1.0 } else { lead };
    let mut numerator: Vec<f64> = num.iter().rev().map(|v| v / lead).collect();
    let denominator: Vec<f64> = den.iter().rev().map(|v| v / lead).collect();
    // Drop leading zeros of the numerator (keep at least one coefficient).
    while numerator.len() > 1 && numerator[0].abs() < 1e-15 {
        numerator.remove(0);
    }
    TransferFunction {
        numerator,
        denominator,
        method: Conversion::Tustin,
    }
}

/// A pole, a root of a denominator: z in the discrete model (dimensionless), s in the
/// continuous one (1/s).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Pole {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Pole {
    /// |pole|.
    pub fn abs(&self) -> f64 {
        self.re.hypot(self.im)
    }
}

impl std::fmt::Display for Pole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.im.abs() <= 1e-12 * self.re.abs().max(1e-300) {
            f.write_str(&sig(self.re))
        } else {
            let sign = if self.im < 0.0 { "−" } else { "+" };
            write!(f, "{} {sign} {}i", sig(self.re), sig(self.im.abs()))
        }
    }
}

/// Roots of a polynomial in descending powers (leading zeros dropped), largest modulus first;
/// `None` if they cannot be computed.
fn poly_roots(desc: &[f64]) -> Option<Vec<Pole>> {
    let start = desc.iter().position(|c| *c != 0.0)?;
    let lead = desc[start];
    let c: Vec<f64> = desc[start + 1..].iter().map(|v| v / lead).collect();
    let mut out: Vec<Pole> = super::linalg::monic_roots(&c)?
        .into_iter()
        .map(|(re, im)| Pole { re, im })
        .collect();
    out.sort_by(|a, b| b.abs().total_cmp(&a.abs()).then(b.im.total_cmp(&a.im)));
    Some(out)
}

fn poles_text(p: &[Pole]) -> String {
    let v: Vec<String> = p.iter().map(Pole::to_string).collect();
    v.join(", ")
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

/// The JSON of `bpm identify --format json` (see [`Identification::to_json`]).
#[derive(serde::Serialize)]
struct IdentificationJson<'a> {
    source: &'a str,
    input: &'a str,
    output: &'a str,
    order: usize,
    dt_s: f64,
    equation: String,
    coefficients: Coefficients<'a>,
    transfer_function: TfJson<'a>,
    discretisation: Conversion,
    discretisation_reason: Option<&'a str>,
    discrete_poles: &'a [Pole],
    continuous_poles: &'a [Pole],
    stable: bool,
    condition_number: f64,
    condition_warning: f64,
    residual_rms: f64,
    equations: usize,
    train_samples: usize,
    train: &'a Fit,
    validation: Option<&'a Fit>,
    poor_fit_pct: f64,
    warnings: &'a [String],
}

#[derive(serde::Serialize)]
struct Coefficients<'a> {
    a: &'a [f64],
    b: &'a [f64],
    c: f64,
    a_std: &'a [f64],
    b_std: &'a [f64],
    c_std: f64,
}

#[derive(serde::Serialize)]
struct TfJson<'a> {
    text: String,
    numerator: &'a [f64],
    denominator: &'a [f64],
    static_gain: Option<f64>,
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

fn fit_text(f: &Fit) -> String {
    let o = |v: Option<f64>, unit: &str| v.map_or("–".to_string(), |v| format!("{v:.3}{unit}"));
    if f.rms.is_none() {
        return format!(
            "{} samples: the simulation diverged (unstable model)",
            f.samples
        );
    }
    format!(
        "{} samples: RMS {}, NRMS {}, fit {}",
        f.samples,
        o(f.rms, ""),
        o(f.nrms_pct, " %"),
        o(f.fit_pct, " %")
    )
}

impl Identification {
    /// A plain-text report: the equation, coefficients ± standard errors, the transfer function
    /// and the fits.
    pub fn report(&self) -> String {
        let a = &self.arx;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "ARX order {} of {} (output y) on {} (input u) from {}, dt = {} s",
            a.order,
            self.output,
            self.input,
            self.source,
            sig(a.dt_s)
        );
        let _ = writeln!(s, "{}", a.equation());
        let _ = writeln!(s, "\n{:<8} {:>14} {:>14}", "coef", "value", "std error");
        for (i, (v, e)) in a.a.iter().zip(&a.a_std).enumerate() {
            let _ = writeln!(
                s,
                "{:<8} {:>14} {:>14}",
                format!("a{}", i + 1),
                sig(*v),
                sig(*e)
            );
        }
        for (i, (v, e)) in a.b.iter().zip(&a.b_std).enumerate() {
            let _ = writeln!(
                s,
                "{:<8} {:>14} {:>14}",
                format!("b{}", i + 1),
                sig(*v),
                sig(*e)
            );
        }
        let _ = writeln!(
            s,
            "{:<8} {:>14} {:>14}",
            "c",
            sig(a.offset),
            sig(a.offset_std)
        );
        let _ = writeln!(
            s,
            "\ncontinuous ({}): {}",
            match self.tf.method {
                Conversion::ZeroOrderHold => "exact zero-order-hold inverse",
                Conversion::Tustin => "bilinear (Tustin) approximation",
            },
            self.tf
        );
        if let Some(why) = &self.discretisation_reason {
            let _ = writeln!(s, "  (Tustin because {why})");
        }
        if let Some(g) = self.tf.dc_gain() {
            let _ = writeln!(s, "static gain {}", sig(g));
        }
        let _ = writeln!(
            s,
            "discrete poles z: {}; continuous poles s: {} /s; {}",
            poles_text(&self.discrete_poles),
            poles_text(&self.continuous_poles),
            if self.stable { "stable" } else { "UNSTABLE" }
        );
        let _ = writeln!(
            s,
            "condition number of the normalised ΦᵀΦ: {:.3e} (warning above {CONDITION_WARNING:.0e})",
            self.condition_number
        );
        let _ = writeln!(
            s,
            "\none-step residual RMS {} on {} equations",
            sig(a.residual_rms),
            a.equations
        );
        let _ = writeln!(s, "simulated, training part: {}", fit_text(&self.train));
        if let Some(v) = &self.validation {
            let _ = writeln!(s, "simulated, held-out tail: {}", fit_text(v));
        }
        if !self.warnings.is_empty() {
            let _ = writeln!(s, "\nwarnings:");
            for w in &self.warnings {
                let _ = writeln!(s, "  - {w}");
            }
        }
        s
    }

    /// The JSON report of `bpm identify --format json`: `coefficients` (a, b, c and their
    /// standard errors, in the columns' units), `transfer_function` (text, numerator and
    /// denominator in descending powers of s, static gain), `discretisation` (`"zoh"` or
    /// `"tustin"`) with `discretisation_reason`, `discrete_poles` and `continuous_poles`
    /// (`re`, `im`), `stable`, `condition_number` with its warning limit `condition_warning`,
    /// the simulated fits `train` and `validation`, and `warnings`.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        let a = &self.arx;
        let view = IdentificationJson {
            source: &self.source,
            input: &self.input,
            output: &self.output,
            order: a.order,
            dt_s: a.dt_s,
            equation: a.equation(),
            coefficients: Coefficients {
                a: &a.a,
                b: &a.b,
                c: a.offset,
                a_std: &a.a_std,
                b_std: &a.b_std,
                c_std: a.offset_std,
            },
            transfer_function: TfJson {
                text: self.tf.to_string(),
                numerator: &self.tf.numerator,
                denominator: &self.tf.denominator,
                static_gain: self.tf.dc_gain().filter(|g| g.is_finite()),
            },
            discretisation: self.tf.method,
            discretisation_reason: self.discretisation_reason.as_deref(),
            discrete_poles: &self.discrete_poles,
            continuous_poles: &self.continuous_poles,
            stable: self.stable,
            condition_number: self.condition_number,
            condition_warning: CONDITION_WARNING,
            residual_rms: a.residual_rms,
            equations: a.equations,
            train_samples: self.train_samples,
            train: &self.train,
            validation: self.validation.as_ref(),
            poor_fit_pct: POOR_FIT_PCT,
            warnings: &self.warnings,
        };
        serde_json::to_string_pretty(&view).map(|s| s + "\n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis_8_16(dt: f64) -> Arx {
        Arx {
            order: 2,
            a: vec![1.8716, -0.8775],
            b: vec![0.1286, -0.1225],
            offset: 0.0,
            a_std: vec![0.0; 2],
            b_std: vec![0.0; 2],
            offset_std: 0.0,
            dt_s: dt,
            residual_rms: 0.0,
            equations: 0,
        }
    }

    #[test]
    fn first_order_zoh_round_trip() {
        // G = 3/(s + 2), dt = 0.1: a = e^{−0.2}, b = 1.5 (1 − a).
        let a = (-0.2f64).exp();
        let arx = Arx {
            order: 1,
            a: vec![a],
            b: vec![1.5 * (1.0 - a)],
            ..thesis_8_16(0.1)
        };
        let tf = continuous_tf(&arx);
        assert_eq!(tf.method, Conversion::ZeroOrderHold);
        assert!((tf.denominator[1] - 2.0).abs() < 1e-12, "{tf}");
        assert!((tf.numerator[0] - 3.0).abs() < 1e-12, "{tf}");
    }

    #[test]
    fn second_order_zoh_matches_a_known_discretisation() {
        // G = 1/((s + 1)(s + 2)) = 1/(s² + 3s + 2), ZOH at dt: poles e^{−dt}, e^{−2dt};
        // H(z) = (b1 z + b2)/((z − p1)(z − p2)) with the standard partial-fraction result.
        let dt = 0.1f64;
        let (p1, p2) = ((-dt).exp(), (-2.0 * dt).exp());
        // G = 1/(s+1) − 1/(s+2): ZOH gives (1 − p1)/(z − p1) − (1 − p2)/(2 (z − p2)).
        let (r1, r2) = (1.0 - p1, -(1.0 - p2) / 2.0);
        let b1 = r1 + r2;
        let b2 = -(r1 * p2 + r2 * p1);
        let arx = Arx {
            a: vec![p1 + p2, -p1 * p2],
            b: vec![b1, b2],
            ..thesis_8_16(dt)
        };
        let tf = continuous_tf(&arx);
        assert_eq!(tf.method, Conversion::ZeroOrderHold);
        assert!((tf.denominator[1] - 3.0).abs() < 1e-9, "{tf}");
        assert!((tf.denominator[2] - 2.0).abs() < 1e-9, "{tf}");
        assert!(tf.numerator[0].abs() < 1e-9, "{tf}");
        assert!((tf.numerator[1] - 1.0).abs() < 1e-9, "{tf}");
    }

    #[test]
    fn tustin_keeps_the_static_gain() {
        let arx = thesis_8_16(0.2);
        let zoh = continuous_tf(&arx);
        let tus = tustin(&arx);
        let g = (0.1286 - 0.1225) / (1.0 - 1.8716 + 0.8775);
        assert!((zoh.dc_gain().unwrap() - g).abs() < 1e-9);
        assert!((tus.dc_gain().unwrap() - g).abs() < 1e-9);
    }

    #[test]
    fn the_fallback_to_tustin_says_why() {
        // The README example's model before issue 9: poles 1.0286 and −0.99785.
        let arx = Arx {
            a: vec![0.030769, 1.0264],
            b: vec![-0.023953, 0.017106],
            ..thesis_8_16(0.1)
        };
        let (tf, why) = continuous_tf_explained(&arx);
        assert_eq!(tf.method, Conversion::Tustin);
        let why = why.unwrap();
        assert!(
            why.contains("z = -0.99785") && why.contains("negative real axis"),
            "{why}"
        );
        assert!(continuous_tf_explained(&thesis_8_16(0.2)).1.is_none());
        let first = Arx {
            order: 1,
            a: vec![-0.5],
            b: vec![1.0],
            ..thesis_8_16(0.1)
        };
        let (tf, why) = continuous_tf_explained(&first);
        assert_eq!(tf.method, Conversion::Tustin);
        assert!(why.unwrap().contains("z = -0.5"));
        let third = Arx {
            order: 3,
            a: vec![0.5, 0.1, 0.05],
            b: vec![1.0, 0.0, 0.0],
            ..thesis_8_16(0.1)
        };
        assert!(
            continuous_tf_explained(&third)
                .1
                .unwrap()
                .contains("orders 1 and 2")
        );
    }

    #[test]
    fn poles_come_largest_first() {
        // z² − 0.5 z − 0.5 = (z − 1)(z + 0.5).
        let p = poly_roots(&[1.0, -0.5, -0.5]).unwrap();
        assert!(
            (p[0].re - 1.0).abs() < 1e-12 && (p[1].re + 0.5).abs() < 1e-12,
            "{p:?}"
        );
        let p = poly_roots(&[0.0, 2.0, 2.0, 1.0]).unwrap();
        assert!(
            p.iter().all(|p| (p.abs() - 0.5f64.sqrt()).abs() < 1e-12),
            "{p:?}"
        );
        assert_eq!(p[0].to_string(), "-0.5 + 0.5i");
    }

    #[test]
    fn a_tail_that_does_not_move_has_no_fit() {
        let arx = Arx {
            order: 1,
            a: vec![0.5],
            b: vec![0.1],
            ..thesis_8_16(0.1)
        };
        // A constant output of 9.64881 (its mean is not exactly 9.64881 in floating point).
        let y = vec![9.64881; 40];
        let u = vec![207.0; 40];
        let f = validate(&arx, &y, &u, 10);
        assert!(
            f.rms.is_some() && f.fit_pct.is_none() && f.nrms_pct.is_none(),
            "{f:?}"
        );
    }

    #[test]
    fn formats_polynomials() {
        assert_eq!(poly_text(&[1.0, 0.6534, 0.158]), "s^2 + 0.6534 s + 0.158");
        assert_eq!(poly_text(&[-0.67, 0.1628]), "−0.67 s + 0.1628");
        assert_eq!(sig(1234567.0), "1.2346e6");
    }
}

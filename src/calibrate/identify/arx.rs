//! The ARX difference equation: its least-squares fit (8-6) with standard errors, and its
//! simulation over a stretch of data, which is how a model is judged (a one-step prediction
//! would flatter it).

use super::{IdentifyError, MAX_ORDER, SINGULAR_CONDITION, sig};
use crate::calibrate::linalg;
use std::fmt::Write;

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

pub(super) fn check_order(order: usize) -> Result<(), IdentifyError> {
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
pub(super) fn fit_arx_conditioned(
    source: &str,
    y: &[f64],
    u: &[f64],
    order: usize,
    dt_s: f64,
) -> Result<(Arx, f64), IdentifyError> {
    let n = check_series(source, y, u, order, dt_s)?;
    let (rows, rhs) = regressors(y, u, order, n);
    let not_rich = |condition| IdentifyError::NotRich {
        file: source.to_string(),
        order,
        condition,
    };
    let p = 2 * order + 1;
    let m = rows.len();
    // Normalise the columns (pressures in kPa next to a column of ones) before the QR.
    let norms: Vec<f64> = (0..p)
        .map(|j| rows.iter().map(|r| r[j] * r[j]).sum::<f64>().sqrt())
        .collect();
    if norms.contains(&0.0) {
        return Err(not_rich(f64::INFINITY));
    }
    let scaled: Vec<Vec<f64>> = rows
        .iter()
        .map(|r| r.iter().zip(&norms).map(|(v, s)| v / s).collect())
        .collect();
    let gram = linalg::gram(&scaled, p);
    let condition = linalg::condition_number(&gram);
    if condition.is_nan() || condition >= SINGULAR_CONDITION {
        return Err(not_rich(condition));
    }
    let theta_s = linalg::lstsq(&scaled, p, &rhs).ok_or_else(|| not_rich(condition))?;
    let theta: Vec<f64> = theta_s.iter().zip(&norms).map(|(t, s)| t / s).collect();
    let rss: f64 = rows
        .iter()
        .zip(&rhs)
        .map(|(r, y)| y - r.iter().zip(&theta).map(|(a, b)| a * b).sum::<f64>())
        .map(|e| e * e)
        .sum();
    let s2 = rss / (m - p) as f64;
    let inv = linalg::spd_inverse(&gram).ok_or_else(|| not_rich(condition))?;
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

/// Check what a fit of order `order` needs of the series before building any matrix: a valid
/// order and sample time, enough samples, and an input and output that move. Returns the number
/// of samples used, the shorter of `y` and `u`.
fn check_series(
    source: &str,
    y: &[f64],
    u: &[f64],
    order: usize,
    dt_s: f64,
) -> Result<usize, IdentifyError> {
    check_order(order)?;
    let file = source.to_string();
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(IdentifyError::BadSampleTime { file, dt_s });
    }
    let n = y.len().min(u.len());
    let needed = samples_needed(order);
    if n < needed {
        return Err(IdentifyError::TooShort {
            file,
            samples: n,
            order,
            params: 2 * order + 1,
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
    Ok(n)
}

/// The regressor rows φ(k) = (y(k−1) … y(k−K), u(k−1) … u(k−K), 1) and the outputs y(k) for
/// k = K … n − 1 (8-6).
fn regressors(y: &[f64], u: &[f64], order: usize, n: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
    let rows = (order..n)
        .map(|k| {
            let mut r = Vec::with_capacity(2 * order + 1);
            r.extend((1..=order).map(|i| y[k - i]));
            r.extend((1..=order).map(|i| u[k - i]));
            r.push(1.0);
            r
        })
        .collect();
    (rows, (order..n).map(|k| y[k]).collect())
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

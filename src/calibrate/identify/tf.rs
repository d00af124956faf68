//! From the discrete model to a continuous one (8-17): the exact inverse of the zero-order hold
//! where it exists, the Tustin map where it does not, and the poles of both, which is where an
//! untrustworthy model shows first.

use super::{Arx, sig};
use std::fmt::Write;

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

pub(super) fn poly_text(c: &[f64]) -> String {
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

pub(super) fn tustin(arx: &Arx) -> TransferFunction {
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
pub(super) fn poly_roots(desc: &[f64]) -> Option<Vec<Pole>> {
    let start = desc.iter().position(|c| *c != 0.0)?;
    let lead = desc[start];
    let c: Vec<f64> = desc[start + 1..].iter().map(|v| v / lead).collect();
    let mut out: Vec<Pole> = crate::calibrate::linalg::monic_roots(&c)?
        .into_iter()
        .map(|(re, im)| Pole { re, im })
        .collect();
    out.sort_by(|a, b| b.abs().total_cmp(&a.abs()).then(b.im.total_cmp(&a.im)));
    Some(out)
}

pub(super) fn poles_text(p: &[Pole]) -> String {
    let v: Vec<String> = p.iter().map(Pole::to_string).collect();
    v.join(", ")
}

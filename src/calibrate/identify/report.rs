//! The text and JSON reports of an [`Identification`]: what `bpm identify` prints and writes.

use super::tf::poles_text;
use super::{CONDITION_WARNING, Conversion, Fit, Identification, POOR_FIT_PCT, Pole, sig};
use std::fmt::Write;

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
        self.write_coefficients(&mut s);
        self.write_continuous(&mut s);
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

    /// The coefficients a, b and c with their standard errors.
    fn write_coefficients(&self, s: &mut String) {
        let a = &self.arx;
        let _ = writeln!(s, "\n{:<8} {:>14} {:>14}", "coef", "value", "std error");
        for (name, values, errors) in [("a", &a.a, &a.a_std), ("b", &a.b, &a.b_std)] {
            for (i, (v, e)) in values.iter().zip(errors).enumerate() {
                let _ = writeln!(
                    s,
                    "{:<8} {:>14} {:>14}",
                    format!("{name}{}", i + 1),
                    sig(*v),
                    sig(*e)
                );
            }
        }
        let _ = writeln!(
            s,
            "{:<8} {:>14} {:>14}",
            "c",
            sig(a.offset),
            sig(a.offset_std)
        );
    }

    /// The continuous transfer function, how it was obtained, its static gain, the poles and the
    /// conditioning of the fit.
    fn write_continuous(&self, s: &mut String) {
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

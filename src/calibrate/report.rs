//! A calibration as the files and the text `bpm calibrate` writes: the muscle TOML's header, the
//! residuals CSV and the report.

use super::Calibration;
use std::fmt::Write;

impl Calibration {
    /// A comment header for the calibrated muscle's TOML
    /// (`muscle_file::to_toml(&cal.muscle, &cal.toml_header())`): source, fitted values with
    /// standard errors, residual RMS.
    pub fn toml_header(&self) -> String {
        let mut s = format!(
            "calibrated by bpm calibrate on {} ({} rows, force-based model)\n",
            self.source,
            self.residuals.len()
        );
        for v in &self.values {
            let _ = writeln!(
                s,
                "{} = {} ± {} (start {})",
                v.param.name(),
                v.param.display(v.value),
                v.std_error.map_or("–".to_string(), |e| v.param.display(e)),
                v.param.display(v.start)
            );
        }
        let _ = write!(
            s,
            "residual RMS {:.3} N (start {:.3} N)",
            self.rms_n, self.start_rms_n
        );
        if !self.warnings.is_empty() {
            let _ = write!(s, "; {} warning(s), see the report", self.warnings.len());
        }
        s
    }

    /// The residual chart data as CSV:
    /// `row,prototype,length_cm,pressure_kpa,measured_n,start_n,predicted_n,residual_n`.
    pub fn residuals_csv(&self) -> String {
        let mut out = String::from(
            "row,prototype,length_cm,pressure_kpa,measured_n,start_n,predicted_n,residual_n\n",
        );
        for r in &self.residuals {
            let _ = writeln!(
                out,
                "{},{},{:.4},{:.3},{:.3},{:.3},{:.3},{:.3}",
                r.row,
                r.prototype,
                r.length_m * 100.0,
                r.pressure_pa / 1e3,
                r.measured_n,
                r.start_n,
                r.predicted_n,
                r.predicted_n - r.measured_n
            );
        }
        out
    }

    /// A plain-text report: values ± standard errors, correlations, fit figures, warnings.
    pub fn report(&self) -> String {
        let mut s = String::new();
        self.write_header(&mut s);
        self.write_parameters(&mut s);
        self.write_correlations(&mut s);
        self.write_residuals(&mut s);
        if !self.warnings.is_empty() {
            let _ = writeln!(s, "\nwarnings:");
            for w in &self.warnings {
                let _ = writeln!(s, "  - {w}");
            }
        }
        s
    }

    /// What was fitted, from which rows, and which nested run won.
    fn write_header(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "calibration of {} rows from {} (force-based model, prediction max(F, 0); {} iterations)",
            self.residuals.len(),
            self.source,
            self.iterations
        );
        if self.values.len() > 1 {
            let _ = writeln!(
                s,
                "best of {} runs over the nested subsets of the parameters; this one started from {}",
                self.runs,
                if self.started_from.is_empty() {
                    "the starting muscle".to_string()
                } else {
                    let names: Vec<_> = self.started_from.iter().map(|p| p.name()).collect();
                    format!("the fit of {}", names.join(","))
                }
            );
        }
    }

    /// The fitted parameters: start, value, standard error and bounds.
    fn write_parameters(&self, s: &mut String) {
        let _ = writeln!(
            s,
            "\n{:<18} {:>14} {:>14} {:>14}   bounds",
            "parameter", "start", "fitted", "std error"
        );
        for v in &self.values {
            let _ = writeln!(
                s,
                "{:<18} {:>14} {:>14} {:>14}   {} … {}",
                v.param.name(),
                v.param.display(v.start),
                v.param.display(v.value),
                v.std_error.map_or("–".to_string(), |e| v.param.display(e)),
                v.param.display(v.lower),
                v.param.display(v.upper)
            );
        }
    }

    /// The correlation matrix (more than one parameter) and the condition number.
    fn write_correlations(&self, s: &mut String) {
        if self.values.len() > 1 {
            let _ = writeln!(s, "\ncorrelations:");
            let _ = write!(s, "{:<18}", "");
            for v in &self.values {
                let _ = write!(s, " {:>18}", v.param.name());
            }
            s.push('\n');
            for (v, row) in self.values.iter().zip(&self.correlation) {
                let _ = write!(s, "{:<18}", v.param.name());
                for c in row {
                    let _ = write!(s, " {c:>18.4}");
                }
                s.push('\n');
            }
        }
    }

    /// The residual RMS and NRMS, overall and per length.
    fn write_residuals(&self, s: &mut String) {
        if let Some(c) = self.condition_number {
            let _ = writeln!(s, "condition number of the normalised JᵀJ: {c:.3e}");
        }
        let _ = writeln!(
            s,
            "\nresidual RMS {:.3} N (start {:.3} N), NRMS {}",
            self.rms_n,
            self.start_rms_n,
            self.nrms_pct
                .map_or("–".to_string(), |v| format!("{v:.2} %"))
        );
        let _ = writeln!(s, "\nper length:");
        for l in &self.per_length {
            let _ = writeln!(
                s,
                "  {:<20} {:>8.2} cm {:>4} rows  RMS {:>8.3} N  NRMS {}",
                if l.prototype.is_empty() {
                    "muscle"
                } else {
                    &l.prototype
                },
                l.length_m * 100.0,
                l.rows,
                l.rms_n,
                l.nrms_pct.map_or("–".to_string(), |v| format!("{v:.2} %"))
            );
        }
    }
}

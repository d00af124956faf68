//! `--format csv`: one line per (row, model), so a spreadsheet can pivot it.
//!
//! Columns: `table,row,prototype,measured,model,predicted,error_pct,reason`; forces in N for the
//! isometric table, contractions in cm for the concentric one. After a blank line, a second
//! table of per-prototype figures (RMS force error in N and % of the largest force, the thesis's
//! own figure as published and converted to the end point, contraction bias and MAE in cm).

use super::{ValidationFormat, error_pct};
use crate::validate::{RowResult, Validation};
use std::fmt::Write;

/// CSV renderer.
pub struct CsvFormat;

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn lines(out: &mut String, table: &str, rows: &[RowResult]) {
    for r in rows {
        for (id, p) in &r.predictions {
            let meas = r.measured.map(|m| format!("{m}")).unwrap_or_default();
            let (pred, err, reason) = match p {
                Ok(x) => (
                    format!("{x:.3}"),
                    r.measured
                        .and_then(|m| error_pct(*x, m))
                        .map(|e| format!("{e:.2}"))
                        .unwrap_or_default(),
                    String::new(),
                ),
                Err(e) => (String::new(), String::new(), quote(e)),
            };
            let _ = writeln!(
                out,
                "{table},{},{},{meas},{id},{pred},{err},{reason}",
                r.row.row, r.prototype
            );
        }
    }
}

impl ValidationFormat for CsvFormat {
    fn render(&self, v: &Validation) -> String {
        let mut out =
            String::from("table,row,prototype,measured,model,predicted,error_pct,reason\n");
        lines(&mut out, "isometric", &v.isometric);
        lines(&mut out, "concentric", &v.concentric);
        per_prototype(v, &mut out);
        if let Some(cv) = &v.cross_validation {
            cross_validation(cv, &mut out);
        }
        if let Some(fl) = &v.floor {
            floor(fl, &mut out);
            end_offsets(&fl.ends, &mut out);
        }
        out
    }
}

/// Three decimals, or empty for a figure that does not exist.
fn three_places(x: Option<f64>) -> String {
    x.map(|x| format!("{x:.3}")).unwrap_or_default()
}

/// The per-prototype figures as a second table, after one blank line.
fn per_prototype(v: &Validation, out: &mut String) {
    out.push_str(
        "\nprototype,model,isometric_rows,force_rms_n,force_rms_pct_of_max,thesis_ramp_rms_n,thesis_end_point_rms_n,better_than_thesis,concentric_rows,contraction_bias_cm,contraction_mae_cm\n",
    );
    for (id, list) in &v.per_prototype {
        for p in list {
            let _ = writeln!(
                out,
                "{},{id},{},{},{},{},{},{},{},{},{}",
                p.prototype,
                p.isometric_rows,
                three_places(p.force_rms_n),
                three_places(p.force_rms_pct_of_max),
                three_places(p.thesis_ramp_rms_n),
                three_places(p.thesis_end_point_rms_n),
                p.better_than_thesis
                    .map(|b| b.to_string())
                    .unwrap_or_default(),
                p.concentric_rows,
                three_places(p.contraction_bias_cm),
                three_places(p.contraction_mae_cm)
            );
        }
    }
}

/// The leave-one-prototype-out figures as a third table, after one blank line.
fn cross_validation(cv: &crate::validate::cv::CrossValidation, out: &mut String) {
    out.push_str(
        "\nheld_out,fitted,training_rows,training_rms_n,force_rms_n,force_rms_pct_of_max,contraction_bias_cm,contraction_mae_cm,default_force_rms_n,default_force_rms_pct_of_max,default_contraction_bias_cm,default_contraction_mae_cm\n",
    );
    for fold in &cv.folds {
        let fitted: Vec<String> = fold
            .values
            .iter()
            .map(|p| format!("{}={:.6e}", p.param, p.value))
            .collect();
        let (h, d) = (&fold.held_out, &fold.default);
        let _ = writeln!(
            out,
            "{},{},{},{:.3},{},{},{},{},{},{},{},{}",
            fold.prototype,
            fitted.join(";"),
            fold.training_rows,
            fold.training_rms_n,
            three_places(h.force_rms_n),
            three_places(h.force_rms_pct_of_max),
            three_places(h.contraction_bias_cm),
            three_places(h.contraction_mae_cm),
            three_places(d.force_rms_n),
            three_places(d.force_rms_pct_of_max),
            three_places(d.contraction_bias_cm),
            three_places(d.contraction_mae_cm)
        );
    }
}

/// The floor per prototype as a fourth table, after one blank line.
fn floor(fl: &crate::validate::floor::Floor, out: &mut String) {
    out.push_str(
        "\nfloor_prototype,table,rows,replicate_rows,force_rms_n,force_rms_pct_of_max,contraction_bias_cm,contraction_mae_cm\n",
    );
    for p in fl.isometric.iter().flat_map(|i| &i.per_prototype) {
        let _ = writeln!(
            out,
            "{},isometric,{},{},{:.3},{:.3},,",
            p.prototype, p.rows, p.replicate_rows, p.rms_n, p.rms_pct_of_max
        );
    }
    for p in fl.concentric.iter().flat_map(|c| &c.per_prototype) {
        let _ = writeln!(
            out,
            "{},concentric,{},{},,,{:.3},{:.3}",
            p.prototype, p.rows, p.replicate_rows, p.bias_cm, p.mae_cm
        );
    }
}

/// What the rows ask of an end effect ([`crate::validate::ends`]) as a fifth table, after one
/// blank line; turns separated by `;`.
fn end_offsets(lines: &[crate::validate::ends::EndOffset], out: &mut String) {
    if lines.is_empty() {
        return;
    }
    out.push_str(
        "\nends_test,muscle,pressure_kpa,force_n,mass_kg,turns,measured_b_cm,force_based_b_cm\n",
    );
    for l in lines {
        let turns: Vec<String> = l.turns.iter().map(|n| n.to_string()).collect();
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{:.3},{}",
            l.test,
            l.muscle,
            l.pressure_kpa,
            three_places(l.force_n),
            l.mass_kg.map(|m| m.to_string()).unwrap_or_default(),
            turns.join(";"),
            l.measured_b_cm,
            three_places(l.force_based_b_cm)
        );
    }
}

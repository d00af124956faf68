//! `--format csv`: one line per (row, model), so a spreadsheet can pivot it.
//!
//! Columns: `table,row,prototype,measured,model,predicted,error_pct,reason`; forces in N for the
//! isometric table, contractions in cm for the concentric one.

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
        out
    }
}

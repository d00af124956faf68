//! `--format json`: one object with the rows of each table and a per-model summary.
//!
//! `{"isometric": [{<input columns>, "predicted": {"<model>": N | null}, "errors": {...}}],
//!   "concentric": [...], "summary": {"<model>": {...}},
//!   "per_prototype": {"<model>": [{"prototype", "force_rms_n", "force_rms_pct_of_max",
//!   "thesis_ramp_rms_n", "thesis_end_point_rms_n", "better_than_thesis", "contraction_bias_cm",
//!   …}]}}`. Input cells that are numbers are
//! written as numbers, empty cells as null; a model that cannot evaluate a row gets null and its
//! reason under `errors`.

use super::ValidationFormat;
use super::round_to as round;
use crate::model::ModelId;
use crate::validate::{RowResult, Validation};
use serde_json::{Map, Value, json};

/// JSON renderer.
pub struct JsonFormat;

/// Every non-integer number in `v`, at any depth, rounded to 3 decimals (6 significant digits
/// for numbers below 1, so that small SI values such as a wall in m keep their figures).
fn round_all(v: &mut Value) {
    match v {
        Value::Array(a) => a.iter_mut().for_each(round_all),
        Value::Object(o) => o.values_mut().for_each(round_all),
        Value::Number(n) if !n.is_u64() && !n.is_i64() => {
            if let Some(x) = n.as_f64() {
                let r = if x.abs() >= 1.0 {
                    round(x, 3)
                } else {
                    format!("{x:.6e}").parse().unwrap_or(x)
                };
                *v = json!(r);
            }
        }
        _ => {}
    }
}

fn cell(text: &str) -> Value {
    if text.is_empty() {
        return Value::Null;
    }
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() => json!(x),
        _ => Value::String(text.to_string()),
    }
}

/// Each row's band by model (`band_of(model, row index)`), or none.
type BandOf<'a> = &'a dyn Fn(ModelId, usize) -> Option<(f64, f64)>;

fn rows(rows: &[RowResult], digits: i32, band_of: BandOf) -> Value {
    Value::Array(
        rows.iter()
            .enumerate()
            .map(|(i, r)| {
                let mut o = Map::new();
                for (k, t) in &r.row.cells {
                    o.insert(k.clone(), cell(t));
                }
                let mut pred = Map::new();
                let mut errs = Map::new();
                for (id, p) in &r.predictions {
                    match p {
                        Ok(x) => pred.insert(id.to_string(), json!(round(*x, digits))),
                        Err(e) => {
                            errs.insert(id.to_string(), json!(e));
                            pred.insert(id.to_string(), Value::Null)
                        }
                    };
                }
                if let Some(n) = r.as_built_turns {
                    o.insert("as_built_turns".into(), json!(n));
                }
                if let Some(e) = &r.envelope {
                    o.insert("envelope".into(), json!(e));
                }
                o.insert("predicted".into(), Value::Object(pred));
                let bands: Map<String, Value> = r
                    .predictions
                    .iter()
                    .filter_map(|(id, _)| {
                        let (lo, hi) = band_of(*id, i)?;
                        Some((
                            id.to_string(),
                            json!([round(lo, digits), round(hi, digits)]),
                        ))
                    })
                    .collect();
                if !bands.is_empty() {
                    o.insert("band".into(), Value::Object(bands));
                }
                if !errs.is_empty() {
                    o.insert("errors".into(), Value::Object(errs));
                }
                Value::Object(o)
            })
            .collect(),
    )
}

impl ValidationFormat for JsonFormat {
    fn render(&self, v: &Validation) -> String {
        let mut summary = Map::new();
        for (id, s) in &v.summary {
            let mut o = serde_json::to_value(s).expect("summary serialises");
            if let Value::Object(m) = &mut o {
                for val in m.values_mut() {
                    if let Some(x) = val.as_f64().filter(|_| !val.is_u64()) {
                        *val = json!(round(x, 3));
                    }
                }
            }
            summary.insert(id.to_string(), o);
        }
        let mut per = Map::new();
        for (id, list) in &v.per_prototype {
            let mut o = serde_json::to_value(list).expect("per-prototype figures serialise");
            if let Value::Array(items) = &mut o {
                for item in items.iter_mut().filter_map(Value::as_object_mut) {
                    for val in item.values_mut() {
                        if let Some(x) = val.as_f64().filter(|_| !val.is_u64()) {
                            *val = json!(round(x, 3));
                        }
                    }
                }
            }
            per.insert(id.to_string(), o);
        }
        let band_of = |test: usize| {
            move |id: ModelId, i: usize| {
                let (_, iso, con) = v.band.as_ref()?.models.iter().find(|m| m.0 == id)?;
                [iso, con][test].rows.get(i).copied().flatten()
            }
        };
        let mut out = json!({
            "isometric": rows(&v.isometric, 2, &band_of(0)),
            "concentric": rows(&v.concentric, 3, &band_of(1)),
            "summary": Value::Object(summary),
            "per_prototype": Value::Object(per),
            "thesis_conversion": "thesis_end_point_rms_n = thesis_ramp_rms_n × √3: the thesis quotes the RMS over a 0–207 kPa ramp; for an error proportional to pressure that is the end-point error / √3",
        });
        if let Some(cv) = &v.cross_validation {
            let mut o = serde_json::to_value(cv).expect("cross-validation serialises");
            round_all(&mut o);
            out["cross_validation"] = o;
        }
        if let Some(f) = &v.floor {
            let mut o = serde_json::to_value(f).expect("floor serialises");
            round_all(&mut o);
            out["floor"] = o;
        }
        if let Some(b) = &v.band {
            for (id, iso, con) in &b.models {
                let mut o = json!({
                    "level_pct": 100.0 * b.level,
                    "isometric": iso.coverage,
                    "concentric": con.coverage,
                    "isometric_held_out": iso.held_out,
                    "concentric_held_out": con.held_out,
                    "isometric_law": iso.law,
                    "concentric_law": con.law,
                });
                round_all(&mut o);
                out["summary"][id.as_str()]["band"] = o;
            }
        }
        let mut s = serde_json::to_string_pretty(&out).expect("json serialises");
        s.push('\n');
        s
    }
}

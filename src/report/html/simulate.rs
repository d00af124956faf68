//! The page of `bpm simulate`: its summary figures and the time-series chart.

use super::{HtmlReport, Page, PageChart, facts_section, json_rows};
use crate::chart::InlineChart;
use serde_json::{Value, json};

/// What the simulation page shows.
pub struct SimulatePage<'a> {
    /// What was simulated (the muscle file, a prototype code or `tank`).
    pub source: &'a str,
    /// The contents of `summary.json` (display units in each key's name).
    pub summary: &'a Value,
    /// The contraction and pressure chart (none for the tank test).
    pub chart: Option<&'a InlineChart>,
}

impl HtmlReport for SimulatePage<'_> {
    fn page(&self) -> Page<'_> {
        let (headline, figures) = self.verdict();
        let mut sections = vec![json!({
            "type": "verdict",
            "ok": true,
            "headline": headline,
            "figures": figures,
            "notes": [],
        })];
        if self.chart.is_some() {
            sections.push(json!({
                "type": "charts",
                "title": "Time series",
                "note": "The samples are in timeseries.csv beside this page.",
                "skipped": [],
            }));
        }
        sections.push(facts_section(
            "summary",
            "Summary (summary.json)",
            vec![("", json_rows(self.summary))],
        ));
        sections.push(json!({
            "type": "run",
            "title": "Run",
            "rows": [["bpm-design version", env!("CARGO_PKG_VERSION")]],
        }));
        Page {
            kind: "simulate",
            title: format!("Simulation: {}", self.source),
            subtitle: "bpm simulate: the muscle on its valves, lifting a hanging mass (or the constant-volume tank test)".into(),
            sections,
            charts: self
                .chart
                .map(|c| PageChart {
                    inline: c,
                    points: json!({}),
                    file: Some(format!("{}.svg", c.chart.name())),
                })
                .into_iter()
                .collect(),
            run_rows: Vec::new(),
        }
    }
}

impl SimulatePage<'_> {
    /// The verdict's headline and figures: the tank's final pressure, or the lift's contraction,
    /// velocity, rise time and air.
    fn verdict(&self) -> (String, Vec<Value>) {
        let s = self.summary;
        if s["mode"] == "tank" {
            (
                format!(
                    "Tank test: {} L filled from {} kPa",
                    pick(s, "tank_l"),
                    pick(s, "supply_kpa")
                ),
                vec![
                    json!([
                        "final pressure",
                        format!("{} kPa", pick(s, "final_pressure_kpa"))
                    ]),
                    json!(["air used", format!("{} g", pick(s, "air_used_g"))]),
                ],
            )
        } else {
            (
                format!(
                    "{} lifting {} kg from {} kPa (gauge)",
                    self.source,
                    pick(s, "mass_kg"),
                    pick(s, "supply_kpa")
                ),
                vec![
                    json!([
                        "steady contraction",
                        format!("{} cm", pick(s, "steady_contraction_cm"))
                    ]),
                    json!([
                        "static equilibrium",
                        format!("{} cm", pick(s, "static_equilibrium_contraction_cm"))
                    ]),
                    json!([
                        "peak velocity",
                        format!("{} cm/s", pick(s, "peak_velocity_cm_per_s"))
                    ]),
                    json!(["rise time", format!("{} s", pick(s, "rise_time_s"))]),
                    json!(["air used", format!("{} g", pick(s, "air_used_g"))]),
                ],
            )
        }
    }
}

/// Summary field `k` as text: a string as it is, a missing or null field as "—".
fn pick(s: &Value, k: &str) -> String {
    s.get(k).map_or("—".to_string(), |v| match v {
        Value::String(t) => t.clone(),
        Value::Null => "—".into(),
        x => x.to_string(),
    })
}

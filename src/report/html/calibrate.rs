//! The page of `bpm calibrate`: the fitted parameters, the residuals as a table marked on the
//! residual chart, the warnings and the text report.

use super::{Column, HtmlReport, Page, PageChart, RowSet, Table, facts_section, num};
use crate::calibrate::Calibration;
use crate::chart::InlineChart;
use serde_json::{Value, json};

const COLUMNS: [Column; 8] = [
    Column {
        key: "row",
        label: "row",
        unit: "",
        digits: Some(0),
        csv: Some(0),
        title: "1-based data row",
    },
    Column {
        key: "prototype",
        label: "prototype",
        unit: "",
        digits: None,
        csv: None,
        title: "prototype key",
    },
    Column {
        key: "length_cm",
        label: "length",
        unit: "cm",
        digits: Some(2),
        csv: Some(4),
        title: "muscle length",
    },
    Column {
        key: "pressure_kpa",
        label: "p",
        unit: "kPa",
        digits: Some(1),
        csv: Some(3),
        title: "gauge pressure",
    },
    Column {
        key: "measured_n",
        label: "measured",
        unit: "N",
        digits: Some(1),
        csv: Some(3),
        title: "measured force",
    },
    Column {
        key: "start_n",
        label: "start",
        unit: "N",
        digits: Some(1),
        csv: Some(3),
        title: "prediction of the starting muscle",
    },
    Column {
        key: "predicted_n",
        label: "fitted",
        unit: "N",
        digits: Some(1),
        csv: Some(3),
        title: "prediction of the fitted muscle",
    },
    Column {
        key: "residual_n",
        label: "fitted − measured",
        unit: "N",
        digits: Some(1),
        csv: Some(3),
        title: "residual",
    },
];

/// What the calibration page shows.
pub struct CalibratePage<'a> {
    /// The calibration.
    pub cal: &'a Calibration,
    /// The text report (`bpm calibrate`'s stdout).
    pub report: &'a str,
    /// The residual chart, and its file name beside the page.
    pub chart: Option<(&'a InlineChart, String)>,
}

impl HtmlReport for CalibratePage<'_> {
    fn page(&self) -> Page<'_> {
        let c = self.cal;
        let mut sections = vec![
            json!({
                "type": "verdict",
                "ok": c.warnings.is_empty(),
                "headline": format!(
                    "Fitted {} parameter(s): residual RMS {:.3} N (start {:.3} N)",
                    c.values.len(), c.rms_n, c.start_rms_n
                ),
                "figures": [],
                "notes": c.warnings,
            }),
            facts_section(
                "fit",
                "Fit",
                vec![
                    ("Figures", fit_figures(c)),
                    ("Parameters", parameter_rows(c)),
                ],
            ),
        ];
        if self.chart.is_some() {
            sections.push(json!({
                "type": "charts",
                "title": "Residuals",
                "note": "A selected row of the table is marked in magenta on both panels.",
                "skipped": [],
            }));
        }
        sections.push(residual_table(c));
        sections.push(json!({
            "type": "code",
            "title": "The text report",
            "text": self.report,
            "open": false,
        }));
        sections.push(json!({
            "type": "run",
            "title": "Run",
            "rows": [["bpm-design version", env!("CARGO_PKG_VERSION")]],
        }));
        // Each row's two chart points: (pressure, measured) and (pressure, residual).
        let points: Vec<Value> = c
            .residuals
            .iter()
            .map(|r| {
                let p = r.pressure_pa / 1e3;
                json!([[p, r.measured_n], [p, r.predicted_n - r.measured_n]])
            })
            .collect();
        Page {
            kind: "calibrate",
            title: format!("Calibration: {}", c.source),
            subtitle: "bpm calibrate: physical parameters of the force-based model fitted to measured isometric forces".into(),
            sections,
            charts: self
                .chart
                .as_ref()
                .map(|(ch, file)| PageChart {
                    inline: ch,
                    points: json!({"residuals": {"rows": points}}),
                    file: Some(file.clone()),
                })
                .into_iter()
                .collect(),
            run_rows: Vec::new(),
        }
    }
}

/// The fit's figures: data, residual and start RMS, normalised RMS, conditioning, iterations.
fn fit_figures(c: &Calibration) -> Vec<(String, String)> {
    vec![
        ("data".to_string(), c.source.clone()),
        ("residual RMS".into(), format!("{:.3} N", c.rms_n)),
        ("RMS of the start".into(), format!("{:.3} N", c.start_rms_n)),
        (
            "normalised RMS".into(),
            c.nrms_pct.map_or("—".into(), |x| format!("{x:.2} %")),
        ),
        (
            "condition number".into(),
            c.condition_number
                .map_or("singular".into(), |x| format!("{x:.3e}")),
        ),
        ("iterations".into(), c.iterations.to_string()),
        ("runs".into(), c.runs.to_string()),
    ]
}

/// Each fitted parameter with its start, standard error and bounds (SI).
fn parameter_rows(c: &Calibration) -> Vec<(String, String)> {
    c.values
        .iter()
        .map(|v| {
            (
                v.param.name().to_string(),
                format!(
                    "{:.6e} (start {:.6e}, std. error {}, bounds {:.3e}…{:.3e}; SI)",
                    v.value,
                    v.start,
                    v.std_error.map_or("—".into(), |e| format!("{e:.3e}")),
                    v.lower,
                    v.upper
                ),
            )
        })
        .collect()
}

/// The table of every data row with its measured, starting and fitted force.
fn residual_table(c: &Calibration) -> Value {
    let rows: Vec<Vec<Value>> = c
        .residuals
        .iter()
        .map(|r| {
            vec![
                json!(r.row),
                json!(r.prototype),
                num(r.length_m * 100.0),
                num(r.pressure_pa / 1e3),
                num(r.measured_n),
                num(r.start_n),
                num(r.predicted_n),
                num(r.predicted_n - r.measured_n),
            ]
        })
        .collect();
    Table {
        id: "residuals",
        title: "Rows",
        note: "Every data row with its measured and predicted force. Click a row to mark it on the chart.",
        columns: &COLUMNS,
        sets: vec![RowSet {
            name: "rows",
            label: "rows".into(),
            rows,
        }],
        filters: &[("length_cm", "range"), ("pressure_kpa", "range")],
        csv_name: "residuals.csv",
        describe: &[
            "row",
            "length_cm",
            "pressure_kpa",
            "measured_n",
            "predicted_n",
            "residual_n",
        ],
    }
    .json()
}

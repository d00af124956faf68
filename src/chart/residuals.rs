//! The calibration residual chart: measured and fitted force against pressure, one curve pair
//! per (prototype, length), and the residuals against pressure, so a designer sees where the fit
//! misses (typically near the bladder's threshold pressure and at the shortest lengths).

use super::{
    Chart, ChartError, ChartKind, Figure, Files, Layout, OutputFormat, Panel, Series, nice_max,
    nice_range,
};
use crate::calibrate::{Calibration, Residual};

/// The chart of a calibration.
pub fn chart(cal: &Calibration) -> Result<Chart, ChartError> {
    if cal.residuals.is_empty() {
        return Err(ChartError::NoData("residuals", "no rows".into()));
    }
    let kpa = |r: &Residual| r.pressure_pa / 1e3;
    let p_max = cal.residuals.iter().map(kpa).fold(0.0, f64::max);
    let f_max = cal
        .residuals
        .iter()
        .map(|r| r.measured_n.max(r.predicted_n))
        .fold(0.0, f64::max);
    let (lo, hi) = cal
        .residuals
        .iter()
        .map(|r| r.predicted_n - r.measured_n)
        .fold((0.0f64, 0.0f64), |(a, b), e| (a.min(e), b.max(e)));
    let x = 0.0..nice_max(p_max.max(1.0) * 1.05);
    let mut forces = Panel::new(
        "pressure, gauge [kPa]",
        "force [N]",
        x.clone(),
        0.0..nice_max(f_max.max(1.0) * 1.1),
    );
    let mut errors = Panel::new(
        "pressure, gauge [kPa]",
        "fitted − measured [N]",
        x,
        nice_range(lo.min(-1.0) * 1.1, hi.max(1.0) * 1.1),
    );
    let groups = groups(cal);
    for (i, (key, rows)) in groups.iter().take(12).enumerate() {
        let mut rows = rows.clone();
        rows.sort_by(|a, b| a.pressure_pa.total_cmp(&b.pressure_pa));
        forces.series.push(Series {
            label: format!("{key} measured"),
            points: rows.iter().map(|r| (kpa(r), r.measured_n)).collect(),
            style: 2 * i,
        });
        forces.series.push(Series {
            label: format!("{key} fitted"),
            points: rows.iter().map(|r| (kpa(r), r.predicted_n)).collect(),
            style: 2 * i + 1,
        });
        errors.series.push(Series {
            label: key.clone(),
            points: rows
                .iter()
                .map(|r| (kpa(r), r.predicted_n - r.measured_n))
                .collect(),
            style: 2 * i,
        });
    }
    forces.legend_title = "length:".into();
    errors.legend_title = "length:".into();
    let figure = Figure {
        title: format!("Calibration residuals: {}", cal.source),
        subtitle: vec![format!(
            "RMS {:.2} N (start {:.2} N){}; {} rows, {} iterations",
            cal.rms_n,
            cal.start_rms_n,
            cal.nrms_pct
                .map_or(String::new(), |n| format!(", NRMS {n:.1} %")),
            cal.residuals.len(),
            cal.iterations
        )],
        layout: Layout::Row,
        panels: vec![forces, errors],
    };
    Ok(Chart::new(ChartKind::Residuals, figure))
}

/// The rows grouped by (prototype, length), each keyed by its legend label, in file order.
fn groups(cal: &Calibration) -> Vec<(String, Vec<&Residual>)> {
    let mut groups: Vec<(String, Vec<&Residual>)> = Vec::new();
    for r in &cal.residuals {
        let key = format!(
            "{}{:.1} cm",
            if r.prototype.is_empty() {
                String::new()
            } else {
                format!("{}, ", r.prototype)
            },
            r.length_m * 100.0
        );
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(r),
            None => groups.push((key, vec![r])),
        }
    }
    groups
}

/// `<stem>.svg` and `<stem>.png` of a calibration.
pub fn render(cal: &Calibration, stem: &str) -> Result<Files, ChartError> {
    Ok(render_framed(cal, stem)?.0)
}

/// [`render`], and the chart as drawn for a page (the same SVG string).
pub fn render_framed(
    cal: &Calibration,
    stem: &str,
) -> Result<(Files, super::InlineChart), ChartError> {
    chart(cal)?
        .named(stem)
        .render_framed("", OutputFormat::Both)
}

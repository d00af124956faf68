//! The closed-loop chart of `bpm control simulate`: setpoint and contraction against time above,
//! the two valve openings below (one column of panels, the style of thesis Figs. 9-3, 9-4, 9-6
//! with the controller outputs added). Mass changes are drawn as dotted reference lines.

use super::{
    Chart, ChartError, ChartKind, Figure, Files, Layout, LineKind, OutputFormat, Panel, Series,
};
use crate::model::dynamics::SimResult;

/// The chart of a closed-loop run: `setpoint` (t s, m), `openings` (t s, inlet, exhaust 0…1).
pub fn chart(
    r: &SimResult,
    setpoint: &[(f64, f64)],
    openings: &[(f64, f64, f64)],
    masses: &[f64],
    source: &str,
) -> Result<Chart, ChartError> {
    let Some(last) = r.samples.last() else {
        return Err(ChartError::NoData("control", "no samples".into()));
    };
    let t_max = last.t_s.max(1e-3);
    let setpoint_max = setpoint.iter().map(|p| p.1 * 100.0).fold(0.0, f64::max);
    let mut top = super::timeseries::contraction_panel(r, t_max, setpoint_max);
    top.series.insert(
        0,
        Series {
            label: "setpoint".into(),
            points: setpoint.iter().map(|(t, x)| (*t, x * 100.0)).collect(),
            style: 2,
        },
    );
    top.legend_title = "".into();
    let mut bottom = Panel::new("time [s]", "valve opening [-]", 0.0..t_max, 0.0..1.05);
    bottom.series.push(Series {
        label: "inlet (contraction PID)".into(),
        points: openings.iter().map(|o| (o.0, o.1)).collect(),
        style: 1,
    });
    bottom.series.push(Series {
        label: "exhaust (relaxation PID)".into(),
        points: openings.iter().map(|o| (o.0, o.2)).collect(),
        style: 3,
    });
    for (w, s) in masses.windows(2).zip(r.samples.windows(2)) {
        if w[1] != w[0] {
            for p in [&mut top, &mut bottom] {
                p.line(s[1].t_s, true, LineKind::Reference, None);
            }
        }
    }
    let figure = Figure {
        title: format!("Closed loop: {source}"),
        subtitle: vec![
            "two PIDs, one valve at a time (thesis Fig. 9-5); dotted: mass changes".into(),
        ],
        layout: Layout::Grid(1),
        panels: vec![top, bottom],
    };
    Ok(Chart::new(ChartKind::Simulation, figure))
}

/// `chart.svg` and `chart.png` of a closed-loop run.
pub fn render(
    r: &SimResult,
    setpoint: &[(f64, f64)],
    openings: &[(f64, f64, f64)],
    masses: &[f64],
    source: &str,
) -> Result<Files, ChartError> {
    let c = chart(r, setpoint, openings, masses, source)?.named("chart");
    c.render("", OutputFormat::Both)
}

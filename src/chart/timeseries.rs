//! The simulation chart: contraction and muscle pressure against time (`bpm simulate`), in the
//! style of the thesis's Figs. 3-8, 7-15…7-20. The schedule's phase changes are drawn as dotted
//! reference lines.

use super::{
    Chart, ChartError, ChartKind, Figure, Files, Layout, LineKind, OutputFormat, Panel, Series,
    nice_max,
};
use crate::model::dynamics::SimResult;

/// The chart of a simulation result.
pub fn chart(r: &SimResult, source: &str) -> Result<Chart, ChartError> {
    let Some(last) = r.samples.last() else {
        return Err(ChartError::NoData("simulation", "no samples".into()));
    };
    let t_max = last.t_s.max(1e-3);
    let p_max = r
        .samples
        .iter()
        .map(|s| s.pressure_pa / 1e3)
        .fold(0.0, f64::max);
    let mut contraction = contraction_panel(r, t_max, 0.0);
    contraction.line(
        r.steady_contraction_m * 100.0,
        false,
        LineKind::Reference,
        Some(format!(
            "end of inflation {:.2} cm",
            r.steady_contraction_m * 100.0
        )),
    );
    contraction.legend_title = "muscle:".into();
    let mut pressure = Panel::new(
        "time [s]",
        "pressure, gauge [kPa]",
        0.0..t_max,
        0.0..nice_max(p_max.max(1.0) * 1.1),
    );
    pressure.series.push(Series {
        label: "muscle pressure".into(),
        points: r
            .samples
            .iter()
            .map(|s| (s.t_s, s.pressure_pa / 1e3))
            .collect(),
        style: 1,
    });
    pressure.legend_title = "gas:".into();
    for w in r.samples.windows(2) {
        if w[1].phase != w[0].phase {
            for p in [&mut contraction, &mut pressure] {
                p.line(w[1].t_s, true, LineKind::Reference, None);
            }
        }
    }
    let figure = Figure {
        title: format!("Simulation: {source}"),
        subtitle: vec![format!(
            "peak contraction velocity {:.2} cm/s (slope over 0.1 s), rise time {}, air used {:.3} g",
            r.peak_velocity_m_s * 100.0,
            r.rise_time_s.map_or("-".into(), |t| format!("{t:.2} s")),
            r.air_used_kg * 1e3
        )],
        layout: Layout::Row,
        panels: vec![contraction, pressure],
    };
    Ok(Chart::new(ChartKind::Simulation, figure))
}

/// The contraction of a run's samples against time (cm over s), its axis reaching `x_max_cm` at
/// least (a closed loop's setpoints); the upper panel of this chart and of the closed-loop chart
/// ([`control`](super::control)).
pub(super) fn contraction_panel(r: &SimResult, t_max: f64, x_max_cm: f64) -> Panel {
    let x_max = r
        .samples
        .iter()
        .map(|s| s.contraction_m * 100.0)
        .fold(x_max_cm, f64::max);
    let mut p = Panel::new(
        "time [s]",
        "contraction [cm]",
        0.0..t_max,
        0.0..nice_max(x_max.max(0.1) * 1.1),
    );
    p.series.push(Series {
        label: "contraction".into(),
        points: r
            .samples
            .iter()
            .map(|s| (s.t_s, s.contraction_m * 100.0))
            .collect(),
        style: 0,
    });
    p
}

/// `chart.svg` and `chart.png` of a simulation.
pub fn render(r: &SimResult, source: &str) -> Result<Files, ChartError> {
    Ok(render_framed(r, source)?.0)
}

/// [`render`], and the chart as drawn for a page (the same SVG string).
pub fn render_framed(
    r: &SimResult,
    source: &str,
) -> Result<(Files, super::InlineChart), ChartError> {
    chart(r, source)?
        .named("chart")
        .render_framed("", OutputFormat::Both)
}

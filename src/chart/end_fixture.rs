//! The end-fixture chart (thesis Fig. 6-4): the force at a braid angle of 40° against the ratio
//! D_40°/d of the braid diameter at 40° to the end-fixture diameter, for several pressures, and
//! next to it the stroke L(20°) − L(40°) against the same ratio.
//!
//! The thesis draws the force for the D_o = 1.91 cm braid over D_40°/d = 2…3.5 and finds it
//! falling from about 200 N to 160 N: its (5-16) multiplies the middle-section fibre tension by
//! cos θ_e cos β of the fibres arriving at the fixture. The force-based model here does not (see
//! `model::force`: cutting through the middle section, the fixture, its cone and the gas in it
//! are one free body), so at a fixed middle-section angle its force does not depend on d; the
//! chart shows that, flat, rather than hide it. What the fixture does change in this model is
//! the geometry — a smaller fixture makes longer cones and a slightly longer stroke between the
//! same angles — which the right panel shows. D_40° = D_o sin 40° / sin 20°; every point is a
//! muscle built with d = D_40° / ratio (its cone generator follows d, as in the sweep).

use super::{
    Chart, ChartError, ChartKind, Figure, Layout, LineKind, Panel, Series, braid_angle, chosen, cm,
    force_at, kpa, linspace, longest_run, model_name, nice_range, rank_name, trim, turns,
    with_value,
};
use crate::model::force::Motion;
use crate::model::geometry;
use crate::model::muscle::THETA_O;
use crate::spec::{DesignSpec, MuscleFamily, Physics, THESIS_ANGLES};
use crate::sweep::SweepState;

/// Everything the end-fixture chart is drawn from. Lengths m, pressures gauge Pa.
#[derive(Clone, Debug)]
pub struct EndFixtureParams {
    /// Chart title.
    pub title: String,
    /// The muscles.
    pub family: MuscleFamily,
    /// D_o, m.
    pub d_o_m: f64,
    /// Fibre turns.
    pub turns: f64,
    /// One curve per pressure, Pa.
    pub pressures_pa: Vec<f64>,
    /// Friction sign.
    pub motion: Motion,
    /// The physics the curves are drawn in: the spec's, as its candidates are judged.
    pub physics: Physics,
    /// Range of D_40°/d.
    pub ratio: (f64, f64),
    /// The chosen design's D_40°/d, drawn as a line, with its label.
    pub chosen: Option<(f64, String)>,
}

const SAMPLES: usize = 61;

/// D_40° / D_o for the preset's θ_o.
pub(crate) fn d40_over_d_o() -> f64 {
    THESIS_ANGLES.2.sin() / THETA_O.sin()
}

impl EndFixtureParams {
    /// The chart for the chosen candidate of a sweep: the grid's fixture ratios (and the thesis's
    /// 2…3.5) in D_40°/d, the spec's pressures.
    pub fn from_spec(spec: &DesignSpec, state: &SweepState) -> Result<Self, ChartError> {
        let Some((c, miss)) = chosen(state) else {
            return Err(ChartError::NotApplicable {
                kind: "end-fixture",
                why: "needs a candidate, and the sweep has none".into(),
            });
        };
        let k = d40_over_d_o();
        let rs = &spec.grid.fixture_ratio;
        let lo = rs.iter().map(|r| k / r).fold(2.0, f64::min);
        let hi = rs.iter().map(|r| k / r).fold(3.5, f64::max);
        let who = if miss { rank_name(0) } else { rank_name(1) };
        Ok(EndFixtureParams {
            title: format!(
                "End-fixture chart, {who}: D_o = {} cm, {} — {}",
                cm(c.d_o_m),
                turns(c.turns),
                spec.name
            ),
            family: spec.family.clone(),
            d_o_m: c.d_o_m,
            turns: c.turns,
            pressures_pa: with_value(braid_angle::spec_pressures(spec, 6), c.pressure_pa),
            motion: spec.force_motion,
            physics: spec.physics,
            ratio: (lo, hi),
            chosen: Some((
                k / c.fixture_ratio,
                format!("{who}: d/D_o = {}", trim(c.fixture_ratio, 3)),
            )),
        })
    }

    /// Fig. 6-4: D_o = 1.91 cm, n = 3, D_40°/d = 2…3.5, 100…300 kPa.
    pub fn thesis_fig_6_4(spec: &DesignSpec) -> Self {
        EndFixtureParams {
            title: "Fig. 6-4  Force at 40° against D_40°/d, D_o = 1.91 cm, n = 3".into(),
            family: spec.family.clone(),
            d_o_m: 0.0191,
            turns: 3.0,
            pressures_pa: (0..5).map(|i| 100e3 + 50e3 * f64::from(i)).collect(),
            motion: spec.force_motion,
            physics: spec.physics,
            ratio: (2.0, 3.5),
            chosen: None,
        }
    }

    /// The force at 40° for D_40°/d = `ratio` and gauge pressure `p_pa`, N.
    pub fn force(&self, ratio: f64, p_pa: f64) -> Option<f64> {
        let d = self.d_o_m * d40_over_d_o() / ratio;
        let m = self.family.build(self.turns, self.d_o_m, d).ok()?;
        // Inflated at 20°, contracted to 40° under pressure (thesis criterion).
        force_at(
            &m,
            THESIS_ANGLES.2,
            p_pa,
            self.motion,
            Some(THESIS_ANGLES.0),
            self.physics,
        )
    }

    /// The stroke L(20°) − L(40°) for D_40°/d = `ratio`, m.
    pub fn stroke(&self, ratio: f64) -> Option<f64> {
        let d = self.d_o_m * d40_over_d_o() / ratio;
        let m = self.family.build(self.turns, self.d_o_m, d).ok()?;
        let a = geometry::frustum_shape(&m, THESIS_ANGLES.0).ok()?;
        let b = geometry::frustum_shape(&m, THESIS_ANGLES.2).ok()?;
        Some(a.length_m - b.length_m)
    }

    /// Compute the curves.
    pub fn chart(&self) -> Result<Chart, ChartError> {
        let (a, b) = self.ratio;
        let xs: Vec<f64> = linspace(a, b, SAMPLES).collect();
        let mut series = Vec::new();
        for (i, &p) in self.pressures_pa.iter().enumerate() {
            series.push(Series {
                label: format!("{} kPa", kpa(p)),
                points: longest_run(xs.iter().map(|&x| self.force(x, p).map(|f| (x, f)))),
                style: i,
            });
        }
        let ys = || series.iter().flat_map(|s| s.points.iter().map(|p| p.1));
        if ys().next().is_none() {
            return Err(ChartError::NoData(
                "end-fixture",
                format!(
                    "no fixture in D_40°/d = {}–{} gives a valid muscle",
                    trim(a, 2),
                    trim(b, 2)
                ),
            ));
        }
        let f_lo = ys().fold(f64::INFINITY, f64::min);
        let f_hi = ys().fold(f64::NEG_INFINITY, f64::max);
        let r = nice_range(f_lo, f_hi);
        let y = if f_lo >= 0.0 {
            r.start.max(0.0)
        } else {
            r.start
        }..r.end;
        let x_desc = "D_40°/d (braid diameter at 40° / fixture diameter)";
        let mut panel = Panel::new(x_desc, "force at 40° [N]", a..b, y);
        panel.legend_title = "pressure:".into();
        panel.series = series;
        let stroke = longest_run(xs.iter().map(|&x| self.stroke(x).map(|l| (x, l * 100.0))));
        let s_lo = stroke.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let s_hi = stroke.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let s_span = (s_hi - s_lo).max(0.05 * s_hi.abs()).max(1e-3);
        let mut sp = Panel::new(x_desc, "stroke L(20°) − L(40°) [cm]", a..b, {
            let r = nice_range(s_lo - 0.3 * s_span, s_hi + 0.3 * s_span);
            r.start.max(0.0)..r.end
        });
        sp.legend_title = "fibre turns:".into();
        sp.series = vec![Series {
            label: turns(self.turns),
            points: stroke,
            style: 0,
        }];
        if let Some((x, label)) = &self.chosen
            && *x >= a
            && *x <= b
        {
            panel.line(*x, true, LineKind::Candidate, Some(label.clone()));
            sp.line(*x, true, LineKind::Candidate, Some(label.clone()));
        }
        let d40 = self.d_o_m * d40_over_d_o();
        Ok(Chart::new(
            ChartKind::EndFixture,
            Figure {
                title: self.title.clone(),
                subtitle: vec![
                    format!(
                        "{} at a middle-section braid angle of 40° (D_40° = {} cm); each point is a muscle with fixture d = D_40° / ratio ({}–{} cm).",
                        model_name(self.physics),
                        cm(d40),
                        cm(d40 / b),
                        cm(d40 / a)
                    ),
                    "At a fixed middle-section angle this model's force does not depend on d (the thesis's (5-16), as printed, gives ≈ 200 → 160 N); a smaller fixture lengthens the cones and the stroke (right).".into(),
                ],
                layout: Layout::Row,
                panels: vec![panel, sp],
            },
        ))
    }
}

//! The concentric design chart (thesis Fig. 6-1): one vertical axis, the original braid diameter
//! D_o, shared by two quadrants.
//!
//! - Left quadrant (its axis grows to the left, as in the thesis): the contraction (stroke)
//!   against D_o for each number of fibre turns n.
//! - Right quadrant: the force against D_o for a set of pressures (at the n of the best
//!   candidate: the force at a braid angle hardly depends on n, since D = D_o sin θ / sin θ_o).
//! - The requirement as a vertical line in each quadrant; each chosen candidate as a horizontal
//!   line through both, labelled with its D_o, n and pressure, and ringed where it reads.
//!
//! Which braid angles define stroke and force follows the spec's criterion. Thesis: stroke
//! L(20°) − L(40°), force at 30° (the thesis chart). Full-stroke: a muscle passes when it still
//! pulls the required force at the end of the required stroke from its rest angle, so the chart
//! draws what decides that. Left, the *usable stroke*: the longest contraction from L(rest) over
//! which the force stays at or above the required force (capped at the braid's shortest
//! length), at one pressure, the best candidate's, since it depends on the pressure. Right, the
//! force at the end of the required stroke (where it is smallest). A muscle at that pressure
//! passes exactly where its stroke curve reaches the required-stroke line, which is where its
//! force curve reaches the required-force line; the subtitle says so.
//!
//! Curves use the force-based model on the frustum geometry with the fixture ratio d/D_o of the
//! best candidate, the same functions the sweep evaluates.

use super::{
    Chart, ChartError, ChartKind, Figure, Layout, LineKind, Panel, Series, chosen, cm, force_at,
    kpa, linspace, longest_run, marked_candidates, model_name, nearest, nice_max, pick_values,
    rank_name, trim, turns, with_value,
};
use crate::model::Muscle;
use crate::model::equilibrium;
use crate::model::force::Motion;
use crate::model::geometry;
use crate::spec::{Criterion, DesignSpec, Mode, MuscleFamily, Physics, THESIS_ANGLES};
use crate::sweep::{Candidate, SweepState};

/// Everything the concentric chart is drawn from. Lengths m, pressures gauge Pa.
#[derive(Clone, Debug)]
pub struct ConcentricParams {
    /// Chart title.
    pub title: String,
    /// The muscles.
    pub family: MuscleFamily,
    /// Which angles define stroke and force.
    pub criterion: Criterion,
    /// Required force, N.
    pub force_n: f64,
    /// Required stroke, m.
    pub stroke_m: f64,
    /// Friction sign of the force.
    pub motion: Motion,
    /// The physics the curves are drawn in: the spec's, as its candidates are judged.
    pub physics: Physics,
    /// D_o range, m.
    pub d_o_m: (f64, f64),
    /// One stroke curve per n.
    pub turns: Vec<f64>,
    /// One force curve per pressure, Pa.
    pub pressures_pa: Vec<f64>,
    /// Fixture ratio d/D_o of every curve.
    pub fixture_ratio: f64,
    /// n of the force curves.
    pub force_turns: f64,
    /// Gauge pressure of the full-stroke criterion's usable-stroke curves, Pa (the best
    /// candidate's; unused by the thesis criterion, whose stroke does not depend on it).
    pub stroke_pressure_pa: f64,
    /// Candidates to draw, with their rank (0 = nearest miss).
    pub candidates: Vec<(usize, Candidate)>,
    /// Extra subtitle lines.
    pub notes: Vec<String>,
}

const SAMPLES: usize = 101;

impl ConcentricParams {
    /// The chart of a concentric spec and its sweep: every n of the grid (up to 8), about six of
    /// its pressures plus the best candidate's, the best candidate's d/D_o and n for the force.
    pub fn from_spec(spec: &DesignSpec, state: &SweepState) -> Result<Self, ChartError> {
        let Mode::Concentric { force_n, stroke_m } = spec.mode else {
            return Err(ChartError::NotApplicable {
                kind: "concentric",
                why: format!("needs a concentric spec; \"{}\" is isometric", spec.name),
            });
        };
        let g = &spec.grid;
        let best = chosen(state).map(|(c, _)| c);
        let mut ns = pick_values(&g.turns, 8);
        let mut ps = pick_values(&g.pressure_pa, 6);
        if let Some(b) = best {
            ns = with_value(ns, b.turns);
            ps = with_value(ps, b.pressure_pa);
        }
        let lo = g.d_o_m.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = g.d_o_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if hi > lo {
            (lo, hi)
        } else {
            (0.8 * lo, 1.2 * hi)
        };
        Ok(ConcentricParams {
            title: format!("Concentric design chart — {}", spec.name),
            family: spec.family.clone(),
            criterion: spec.criterion,
            force_n,
            stroke_m,
            motion: spec.force_motion,
            physics: spec.physics,
            d_o_m: (lo, hi),
            turns: ns,
            pressures_pa: ps,
            fixture_ratio: best.map_or_else(|| nearest(&g.fixture_ratio, 1.0), |b| b.fixture_ratio),
            force_turns: best.map_or_else(|| g.turns[g.turns.len() / 2], |b| b.turns),
            stroke_pressure_pa: best
                .map_or_else(|| g.pressure_pa[g.pressure_pa.len() / 2], |b| b.pressure_pa),
            candidates: marked_candidates(state, 3, 0.03 * (hi - lo)),
            notes: Vec::new(),
        })
    }

    /// Fig. 6-1 with the thesis's parameters: D_o 0.5–2.5 cm, n = 1…6, 80…280 kPa every 40 kPa,
    /// thesis criterion, 7 cm / 225 N, and the best n = 3 / 200 kPa candidate of the sweep.
    pub fn thesis_fig_6_1(spec: &DesignSpec, state: &SweepState) -> Result<Self, ChartError> {
        let mut p = Self::from_spec(spec, state)?;
        p.title = "Fig. 6-1  Concentric design chart (thesis example: 7 cm, 225 N)".into();
        p.d_o_m = (0.005, 0.025);
        p.turns = (1..=6).map(f64::from).collect();
        p.pressures_pa = (0..6).map(|i| 80e3 + 40e3 * f64::from(i)).collect();
        let pick = state
            .top
            .items
            .iter()
            .position(|c| c.turns == 3.0 && (c.pressure_pa - 200e3).abs() < 1.0);
        if let Some(i) = pick {
            let c = state.top.items[i].clone();
            p.fixture_ratio = c.fixture_ratio;
            p.force_turns = 3.0;
            p.stroke_pressure_pa = c.pressure_pa;
            p.candidates = vec![(i + 1, c)];
        }
        p.notes
            .push("The thesis reads D_o ≈ 1.42 cm off its chart for n = 3 at 200 kPa.".into());
        Ok(p)
    }

    /// Compute the curves.
    pub fn chart(&self) -> Result<Chart, ChartError> {
        let (lo, hi) = self.d_o_m;
        let ds: Vec<f64> = linspace(lo, hi, SAMPLES).collect();
        let left = self.stroke_series(&ds);
        let right = self.force_series(&ds);
        if left.iter().chain(&right).all(|s| s.points.is_empty()) {
            return Err(ChartError::NoData(
                "concentric",
                format!("no D_o in {}–{} cm gives a valid muscle", cm(lo), cm(hi)),
            ));
        }
        let mut lp = self.stroke_panel(left);
        let mut rp = self.force_panel(right);
        self.mark_candidates(&mut lp, &mut rp);
        Ok(Chart::new(
            ChartKind::Concentric,
            Figure {
                title: self.title.clone(),
                subtitle: self.subtitle(),
                layout: Layout::Quadrants,
                panels: vec![lp, rp],
            },
        ))
    }

    /// The drawn stroke of muscle `m` at gauge pressure `p_pa`, m ([`drawn_stroke`]).
    fn drawn_stroke(&self, m: &Muscle, p_pa: f64) -> Option<f64> {
        drawn_stroke(self.criterion, self.force_n, self.motion, m, p_pa)
    }

    /// The left quadrant's curves: the stroke (cm) against D_o (cm), one per n.
    fn stroke_series(&self, ds: &[f64]) -> Vec<Series> {
        let r = self.fixture_ratio;
        let mut left = Vec::new();
        for (i, &n) in self.turns.iter().enumerate() {
            let pts = longest_run(ds.iter().map(|&d| {
                let m = self.family.build(n, d, r * d).ok()?;
                let s = self.drawn_stroke(&m, self.stroke_pressure_pa)?;
                Some((s * 100.0, d * 100.0))
            }));
            let best = self.candidates.first().is_some_and(|(_, c)| c.turns == n);
            left.push(Series {
                label: format!("{}{}", turns(n), if best { " (best)" } else { "" }),
                points: pts,
                style: i,
            });
        }
        left
    }

    /// The braid angle the stroke starts from and the muscle is inflated at: 20° (thesis) or the
    /// full-stroke criterion's rest angle, rad.
    fn rest_angle(&self) -> f64 {
        match self.criterion {
            Criterion::Thesis => THESIS_ANGLES.0,
            Criterion::FullStroke { rest_angle } => rest_angle,
        }
    }

    /// The force curves' muscle and judged angle at each D_o, shared by every pressure curve.
    fn judged_muscles(&self, ds: &[f64]) -> Vec<Option<(Muscle, f64)>> {
        // Force: at 30° (thesis) or at the end of the required stroke (full-stroke), an
        // inverse-geometry solve that does not depend on the pressure.
        let r = self.fixture_ratio;
        ds.iter()
            .map(|&d| {
                let m = self.family.build(self.force_turns, d, r * d).ok()?;
                let t = match self.criterion {
                    Criterion::Thesis => THESIS_ANGLES.1,
                    Criterion::FullStroke { rest_angle } => {
                        let l0 = geometry::frustum_shape(&m, rest_angle).ok()?.length_m;
                        geometry::frustum_angle_at_length(&m, l0 - self.stroke_m).ok()?
                    }
                };
                Some((m, t))
            })
            .collect()
    }

    /// The right quadrant's curves: the judged force (N) against D_o (cm), one per pressure.
    fn force_series(&self, ds: &[f64]) -> Vec<Series> {
        let judged = self.judged_muscles(ds);
        let mut right = Vec::new();
        for (i, &p) in self.pressures_pa.iter().enumerate() {
            let pts = longest_run(ds.iter().zip(&judged).map(|(&d, mt)| {
                let (m, t) = mt.as_ref()?;
                let rest = Some(self.rest_angle());
                let f = force_at(m, *t, p, self.motion, rest, self.physics)?;
                (f >= 0.0).then_some((f, d * 100.0))
            }));
            let best = self
                .candidates
                .first()
                .is_some_and(|(_, c)| (c.pressure_pa - p).abs() < 1e-6 * p);
            right.push(Series {
                label: format!("{} kPa{}", kpa(p), if best { " (best)" } else { "" }),
                points: pts,
                style: i,
            });
        }
        right
    }

    /// The shared D_o axis of both quadrants, cm.
    fn d_o_axis(&self) -> std::ops::Range<f64> {
        self.d_o_m.0 * 100.0..self.d_o_m.1 * 100.0
    }

    /// The left quadrant (growing to the left): the stroke curves and the required stroke.
    fn stroke_panel(&self, left: Vec<Series>) -> Panel {
        let extra = self
            .candidates
            .iter()
            .filter_map(|(_, c)| c.stroke_m)
            .fold(self.stroke_m * 1.25, f64::max)
            * 100.0;
        let stroke_max = max_x(&left, extra);
        let mut lp = Panel::new(
            "contraction (stroke) [cm]",
            "D_o [cm]",
            0.0..nice_max(stroke_max),
            self.d_o_axis(),
        );
        lp.x_reversed = true;
        lp.legend_title = "fibre turns:".into();
        lp.series = left;
        lp.line(
            self.stroke_m * 100.0,
            true,
            LineKind::Requirement,
            Some(format!(
                "required stroke {} cm",
                trim(self.stroke_m * 100.0, 2)
            )),
        );
        lp
    }

    /// The right quadrant: the force curves and the required force.
    fn force_panel(&self, right: Vec<Series>) -> Panel {
        let extra = self
            .candidates
            .iter()
            .map(|(_, c)| c.force_n)
            .fold(self.force_n * 1.25, f64::max);
        let force_max = max_x(&right, extra);
        let mut rp = Panel::new(
            "force [N]",
            "D_o [cm]",
            0.0..nice_max(force_max),
            self.d_o_axis(),
        );
        rp.y_desc = None;
        rp.legend_title = format!("pressure ({}):", turns(self.force_turns));
        rp.series = right;
        rp.line(
            self.force_n,
            true,
            LineKind::Requirement,
            Some(format!("required force {} N", trim(self.force_n, 1))),
        );
        rp
    }

    /// Each candidate as a horizontal line through both quadrants, ringed where it reads.
    fn mark_candidates(&self, lp: &mut Panel, rp: &mut Panel) {
        for (rank, c) in &self.candidates {
            let label = format!(
                "{}: D_o = {} cm, {}, {} kPa",
                rank_name(*rank),
                cm(c.d_o_m),
                turns(c.turns),
                kpa(c.pressure_pa)
            );
            let yd = c.d_o_m * 100.0;
            lp.line(yd, false, LineKind::Candidate, Some(label.clone()));
            rp.line(yd, false, LineKind::Candidate, Some(label));
            // Ring the candidate where it reads on the drawn quantities, with its own d/D_o and
            // pressure: the drawn stroke and the judged force (at 30°, or at the stroke's end).
            let drawn = self
                .family
                .build(c.turns, c.d_o_m, c.end_diameter_m)
                .ok()
                .and_then(|m| self.drawn_stroke(&m, c.pressure_pa));
            if let Some(s) = drawn {
                lp.marks.push((s * 100.0, yd));
            }
            rp.marks.push((c.force_n, yd));
        }
    }

    /// The subtitle: the model, fixture ratio, friction and criterion, then the notes.
    fn subtitle(&self) -> Vec<String> {
        let criterion = match self.criterion {
            Criterion::Thesis => {
                "thesis criterion: stroke = L(20°) − L(40°), force at 30°".to_string()
            }
            Criterion::FullStroke { rest_angle } => format!(
                "full-stroke criterion: stroke drawn = the longest contraction from L({}°) that still pulls {} N, at {} kPa; force drawn at the end of the required {} cm stroke (its smallest value)",
                trim(rest_angle.to_degrees(), 1),
                trim(self.force_n, 1),
                kpa(self.stroke_pressure_pa),
                trim(self.stroke_m * 100.0, 2)
            ),
        };
        let friction = match self.motion {
            Motion::Contracting => "friction of a contracting muscle",
            Motion::Stretching => "friction of a stretched muscle",
            Motion::Frictionless => "no friction",
        };
        vec![
            format!(
                "{}, frustum ends, d/D_o = {}, {friction}; {criterion}.",
                model_name(self.physics),
                trim(self.fixture_ratio, 3)
            ),
            "Read across: a horizontal line at one D_o meets the stroke of each n on the left and the force at each pressure on the right.".into(),
        ]
        .into_iter()
        .chain(self.notes.iter().cloned())
        .collect()
    }
}

/// The largest x of any point of `series`, and at least `extra`.
fn max_x(series: &[Series], extra: f64) -> f64 {
    series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(extra, f64::max)
}

/// The stroke the concentric chart draws for muscle `m` at gauge pressure `p_pa`, m (also where
/// a report page marks a candidate, [`marks`](super::marks)). Thesis: L(20°) − L(40°).
/// Full-stroke: the usable stroke at the required `force_n` ([`equilibrium::usable_stroke`]).
pub(crate) fn drawn_stroke(
    criterion: Criterion,
    force_n: f64,
    motion: Motion,
    m: &Muscle,
    p_pa: f64,
) -> Option<f64> {
    match criterion {
        Criterion::Thesis => {
            let a = geometry::frustum_shape(m, THESIS_ANGLES.0).ok()?;
            let b = geometry::frustum_shape(m, THESIS_ANGLES.2).ok()?;
            Some(a.length_m - b.length_m)
        }
        Criterion::FullStroke { rest_angle } => {
            equilibrium::usable_stroke(m, rest_angle, p_pa, force_n, motion)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sweep::{self, Shard};

    /// A full-stroke spec whose feasibility boundary crosses the drawn D_o range.
    const SPEC: &str = r#"
name = "full-stroke chart check"
mode = "concentric"
[requirement]
force = "300 N"
stroke = "5 cm"
[design]
criterion = "full-stroke"
[sweep]
d_o = { from = "1 cm", to = "3 cm", steps = 21 }
n = { from = 2, to = 4 }
pressure = { from = "150 kPa", to = "250 kPa", steps = 3 }
fixture_ratio = { from = 1.0, to = 1.0, steps = 1 }
"#;

    #[test]
    fn full_stroke_quadrants_agree_on_which_muscles_pass() {
        let spec = crate::spec::parse("check.toml", SPEC, std::path::Path::new(".")).unwrap();
        let state = sweep::run(&spec, Shard::ALL, &|_| {});
        let p = ConcentricParams::from_spec(&spec, &state).unwrap();
        let Criterion::FullStroke { rest_angle } = p.criterion else {
            panic!("full-stroke spec");
        };
        let (mut pass, mut fail) = (0, 0);
        for i in 0..=40 {
            let d = 0.01 + 0.0005 * f64::from(i);
            let m = p
                .family
                .build(p.force_turns, d, p.fixture_ratio * d)
                .unwrap();
            let Some(usable) = p.drawn_stroke(&m, p.stroke_pressure_pa) else {
                continue;
            };
            // The right quadrant's judgement: the force at the end of the required stroke.
            let l0 = geometry::frustum_shape(&m, rest_angle).unwrap().length_m;
            let Ok(t) = geometry::frustum_angle_at_length(&m, l0 - p.stroke_m) else {
                continue;
            };
            let rest = Some(rest_angle);
            let f = force_at(&m, t, p.stroke_pressure_pa, p.motion, rest, p.physics).unwrap();
            assert_eq!(
                usable >= p.stroke_m,
                f >= p.force_n,
                "D_o {d}: {usable} m, {f} N"
            );
            if f >= p.force_n { pass += 1 } else { fail += 1 }
        }
        assert!(
            pass > 0 && fail > 0,
            "the boundary lies in the range: {pass}/{fail}"
        );
        // The best candidate passes: its usable stroke reaches the requirement.
        let (_, best) = &p.candidates[0];
        let m = p
            .family
            .build(best.turns, best.d_o_m, best.end_diameter_m)
            .unwrap();
        assert!(p.drawn_stroke(&m, best.pressure_pa).unwrap() >= p.stroke_m - 1e-9);
    }

    /// With `physics = "thesis"` the charts draw the printed equations the candidates are judged
    /// by, so the best candidate's judged force at 30° lies on its pressure's curve (it used to
    /// be ringed off the validated model's curve).
    #[test]
    fn the_judged_force_lies_on_the_drawn_curve() {
        let text = include_str!("../../specs/thesis-printed-concentric.toml");
        let spec = crate::spec::parse("printed.toml", text, std::path::Path::new(".")).unwrap();
        assert_eq!(spec.physics, Physics::Thesis);
        let state = sweep::run(&spec, Shard::ALL, &|_| {});
        let c = &state.top.items[0];
        let p = ConcentricParams::from_spec(&spec, &state).unwrap();
        let m = p.family.build(c.turns, c.d_o_m, c.end_diameter_m).unwrap();
        let (r, f) = (THESIS_ANGLES.0, THESIS_ANGLES.1);
        let drawn = force_at(&m, f, c.pressure_pa, p.motion, Some(r), p.physics).unwrap();
        assert_eq!(drawn, c.force_n);
        let validated = force_at(&m, f, c.pressure_pa, p.motion, Some(r), Physics::Validated);
        assert!((validated.unwrap() - c.force_n).abs() > 1.0);
    }
}

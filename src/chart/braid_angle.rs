//! The braid-angle chart of a chosen candidate (thesis Figs. 6-2, 6-3): two panels side by side.
//!
//! - Left: the force against the middle-section braid angle for several pressures, at the
//!   candidate's n, D_o and d (each curve ends where the muscle stops pulling). For an isometric
//!   spec the sealed muscle (charged at 35°, constant gas mass) is drawn too.
//! - Right: the length against the braid angle for several n at the same D_o and d/D_o: how many
//!   turns give which length and stroke.
//! - The criterion's angles as dotted lines (thesis: 20°, 30°, 40°; full-stroke: the rest angle and
//!   where the required stroke ends; isometric: the operating range shaded and the 35° charge).
//!
//! The thesis draws these for the muscle read off Fig. 6-1 (D_o = 1.44 cm, Fig. 6-2) and for the
//! D_o = 1.91 cm prototype (Fig. 6-3), both with n = 3.

use super::{
    Band, Chart, ChartError, ChartKind, Figure, Layout, LineKind, Panel, Sealed, Series, chosen,
    clip_y, cm, force_at, kpa, linspace, longest_run, model_name, nice_max, pick_values, rank_name,
    trim, turns, until_negative, with_value,
};
use crate::model::Muscle;
use crate::model::force::Motion;
use crate::model::geometry;
use crate::spec::{
    CHARGE_ANGLE, Criterion, DesignSpec, Mode, MuscleFamily, Physics, THESIS_ANGLES,
};
use crate::sweep::Candidate;
use std::ops::Range;

/// Everything the braid-angle chart is drawn from. Lengths m, pressures gauge Pa, angles rad.
#[derive(Clone, Debug)]
pub struct BraidAngleParams {
    /// Chart title.
    pub title: String,
    /// The muscles.
    pub family: MuscleFamily,
    /// D_o of every curve, m.
    pub d_o_m: f64,
    /// n of the force curves.
    pub turns: f64,
    /// Fixture ratio d/D_o.
    pub fixture_ratio: f64,
    /// One force curve per pressure, Pa.
    pub pressures_pa: Vec<f64>,
    /// One length curve per n.
    pub length_turns: Vec<f64>,
    /// Friction sign of the force.
    pub motion: Motion,
    /// The physics the curves are drawn in: the spec's, as its candidates are judged.
    pub physics: Physics,
    /// Braid angle range drawn, rad.
    pub angles: (f64, f64),
    /// Reference angles (rad) with their labels.
    pub references: Vec<(f64, String)>,
    /// A shaded operating range of angles, rad.
    pub band: Option<(f64, f64)>,
    /// A sealed muscle to draw too: charge pressure (Pa, at 35°) and polytropic index.
    pub sealed: Option<(f64, f64)>,
    /// The braid angle (rad) at which the muscle of the force curves was inflated, a concentric
    /// stroke's rest (its bladder compressed from there, `model::bladder::Inflation`); `None`:
    /// inflated at each angle where it is held.
    pub inflated_at: Option<f64>,
    /// Points to ring on the force panel: (angle rad, force N).
    pub force_marks: Vec<(f64, f64)>,
    /// Points to ring on the length panel: (angle rad, length m).
    pub length_marks: Vec<(f64, f64)>,
    /// Extra subtitle line.
    pub note: String,
}

const SAMPLES: usize = 71;

/// The pressures to draw for a spec: about six of the grid, or steps of 50 kPa up to the limit
/// when the grid has fewer than three.
pub(crate) fn spec_pressures(spec: &DesignSpec, max: usize) -> Vec<f64> {
    let g = &spec.grid.pressure_pa;
    if g.len() >= 3 {
        return pick_values(g, max);
    }
    let p = g.iter().copied().fold(0.0, f64::max);
    let top = if spec.limits.max_pressure_pa.is_finite() {
        spec.limits.max_pressure_pa
    } else {
        2.0 * p
    };
    // Round steps of 50 kPa, or 100 kPa when that gives too many.
    let steps = |step: f64| -> Vec<f64> {
        (1..)
            .map(|i| step * f64::from(i))
            .take_while(|&x| x <= top + 1.0)
            .collect()
    };
    let fine = steps(50e3);
    let mut v = if fine.len() <= max {
        fine
    } else {
        pick_values(&steps(100e3), max)
    };
    for &x in g {
        v = with_value(v, x);
    }
    v
}

impl BraidAngleParams {
    /// The chart for the best candidate of a sweep (or the nearest miss).
    pub fn from_spec(
        spec: &DesignSpec,
        state: &crate::sweep::SweepState,
    ) -> Result<Self, ChartError> {
        let Some((c, miss)) = chosen(state) else {
            return Err(ChartError::NotApplicable {
                kind: "braid-angle",
                why: "needs a candidate, and the sweep has none".into(),
            });
        };
        let mut p = Self::for_candidate(spec, c, miss);
        let m = spec.family.build(c.turns, c.d_o_m, c.end_diameter_m)?;
        match (&spec.mode, spec.criterion) {
            (Mode::Concentric { .. }, Criterion::Thesis) => p.thesis_criterion(c),
            (Mode::Concentric { stroke_m, .. }, Criterion::FullStroke { rest_angle }) => {
                p.full_stroke_criterion(&m, c, *stroke_m, rest_angle);
            }
            (Mode::Isometric { .. }, _) => p.isometric_criterion(spec, &m, c),
        }
        p.mark_lengths(&m, c);
        Ok(p)
    }

    /// The chart of candidate `c` before its criterion's angles, marks and note are added.
    fn for_candidate(spec: &DesignSpec, c: &Candidate, miss: bool) -> Self {
        let g = &spec.grid;
        let mut ns = if g.turns.len() >= 3 {
            pick_values(&g.turns, 8)
        } else {
            (1..=6).map(f64::from).collect()
        };
        ns = with_value(ns, c.turns);
        let pressures = with_value(spec_pressures(spec, 6), c.pressure_pa);
        let who = if miss { rank_name(0) } else { rank_name(1) };
        BraidAngleParams {
            title: format!(
                "Braid-angle chart, {who}: D_o = {} cm, {}, d/D_o = {} — {}",
                cm(c.d_o_m),
                turns(c.turns),
                trim(c.fixture_ratio, 3),
                spec.name
            ),
            family: spec.family.clone(),
            d_o_m: c.d_o_m,
            turns: c.turns,
            fixture_ratio: c.fixture_ratio,
            pressures_pa: pressures,
            length_turns: ns,
            motion: spec.force_motion,
            physics: spec.physics,
            angles: (15f64.to_radians(), 50f64.to_radians()),
            references: Vec::new(),
            band: None,
            sealed: None,
            inflated_at: None,
            force_marks: Vec::new(),
            length_marks: Vec::new(),
            note: String::new(),
        }
    }

    /// Concentric, thesis criterion: the 20°, 30° and 40° lines, the force ringed at 30°.
    fn thesis_criterion(&mut self, c: &Candidate) {
        self.references = thesis_references();
        self.inflated_at = Some(THESIS_ANGLES.0);
        self.force_marks.push((THESIS_ANGLES.1, c.force_n));
        self.note = format!(
            "Thesis criterion: stroke from 20° to 40°, force at 30° ({} N at {} kPa, ringed).",
            trim(c.force_n, 0),
            kpa(c.pressure_pa)
        );
    }

    /// Concentric, full-stroke criterion: the rest angle and the end of the stroke, ringed there.
    fn full_stroke_criterion(&mut self, m: &Muscle, c: &Candidate, stroke_m: f64, rest_angle: f64) {
        self.references.push((
            rest_angle,
            format!("rest {}°", trim(rest_angle.to_degrees(), 1)),
        ));
        self.inflated_at = Some(rest_angle);
        if let Some(t) = c.contracted_length_m.and_then(|l| angle_at(m, l)) {
            self.references
                .push((t, format!("end of stroke {}°", trim(t.to_degrees(), 1))));
            self.force_marks.push((t, c.force_n));
        }
        self.note = format!(
            "Full-stroke criterion: the {} cm stroke starts at {}°; the force is judged at its end ({} N at {} kPa, ringed).",
            trim(stroke_m * 100.0, 2),
            trim(rest_angle.to_degrees(), 1),
            trim(c.force_n, 0),
            kpa(c.pressure_pa)
        );
    }

    /// Isometric: the operating range shaded, the 35° charge, the sealed muscle drawn too.
    fn isometric_criterion(&mut self, spec: &DesignSpec, m: &Muscle, c: &Candidate) {
        let a = &spec.grid.operating_angle;
        let lo = a.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = a.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        self.band = Some((lo, hi));
        self.references.push((CHARGE_ANGLE, "charge 35°".into()));
        self.sealed = Some((c.pressure_pa, spec.polytropic_index));
        if let Some(t) = c.operating_length_m.and_then(|l| angle_at(m, l)) {
            self.force_marks.push((t, c.force_n));
        }
        self.note = format!(
            "Isometric: charged to {} kPa at 35° and sealed, operated over {}°–{}° (shaded); the sealed curve follows the constant gas mass.",
            kpa(c.pressure_pa),
            trim(lo.to_degrees(), 1),
            trim(hi.to_degrees(), 1)
        );
    }

    /// Rings on the length panel: at the first reference angle and at the judged length.
    fn mark_lengths(&mut self, m: &Muscle, c: &Candidate) {
        if let Ok(s) =
            geometry::frustum_shape(m, self.references.first().map_or(THESIS_ANGLES.0, |r| r.0))
        {
            self.length_marks.push((s.theta, s.length_m));
        }
        if let Some(l) = c.contracted_length_m.or(c.operating_length_m)
            && let Some(t) = angle_at(m, l)
        {
            self.length_marks.push((t, l));
        }
    }

    /// Figs. 6-2 / 6-3: D_o = `d_o_m`, n = 3, 100…300 kPa, lengths for n = 1…6, thesis angles,
    /// with the fixture ratio `ratio` (d/D_o).
    pub fn thesis(spec: &DesignSpec, d_o_m: f64, ratio: f64, fig: &str) -> Self {
        BraidAngleParams {
            title: format!(
                "{fig}  Force and length against braid angle, D_o = {} cm, n = 3",
                cm(d_o_m)
            ),
            family: spec.family.clone(),
            d_o_m,
            turns: 3.0,
            fixture_ratio: ratio,
            pressures_pa: (0..5).map(|i| 100e3 + 50e3 * f64::from(i)).collect(),
            length_turns: (1..=6).map(f64::from).collect(),
            motion: spec.force_motion,
            physics: spec.physics,
            angles: (15f64.to_radians(), 50f64.to_radians()),
            references: thesis_references(),
            band: None,
            sealed: None,
            inflated_at: Some(THESIS_ANGLES.0),
            force_marks: Vec::new(),
            length_marks: Vec::new(),
            note: format!(
                "Thesis criterion angles dotted: the stroke runs from 20° to 40°, the force is read at 30°.{}",
                if (d_o_m - 0.0144).abs() < 1e-6 {
                    " The thesis reads this muscle (n = 3, 200 kPa) as contracting 38 → 30 cm with 125–360 N."
                } else {
                    ""
                }
            ),
        }
    }

    /// Compute the curves.
    pub fn chart(&self) -> Result<Chart, ChartError> {
        let d = self.d_o_m;
        let m = self.family.build(self.turns, d, self.fixture_ratio * d)?;
        let (t0, t1) = self.angles;
        let ts: Vec<f64> = linspace(t0, t1, SAMPLES).collect();
        let mut force = self.force_series(&m, &ts);
        // The constant-pressure curves set the force axis; a sealed muscle's force shoots up as
        // it is stretched, so its curve is clipped at the top of the axis.
        let f_top = nice_max(max_y(&force));
        force.extend(self.sealed_series(&m, &ts, f_top));
        let length = self.length_series(&ts);
        if force.iter().all(|s| s.points.is_empty()) {
            return Err(ChartError::NoData(
                "braid-angle",
                format!(
                    "the muscle cannot take any angle in {}°–{}°",
                    trim(t0.to_degrees(), 1),
                    trim(t1.to_degrees(), 1)
                ),
            ));
        }
        Ok(Chart::new(
            ChartKind::BraidAngle,
            Figure {
                title: self.title.clone(),
                subtitle: self.subtitle(),
                layout: Layout::Row,
                panels: vec![self.force_panel(force, f_top), self.length_panel(length)],
            },
        ))
    }

    /// The force (N) against the braid angle (°) of muscle `m`, one curve per pressure.
    fn force_series(&self, m: &Muscle, ts: &[f64]) -> Vec<Series> {
        let mut force = Vec::new();
        for (i, &p) in self.pressures_pa.iter().enumerate() {
            let pts = longest_run(ts.iter().map(|&t| {
                force_at(m, t, p, self.motion, self.inflated_at, self.physics)
                    .map(|f| (t.to_degrees(), f))
            }));
            force.push(Series {
                label: format!("{} kPa", kpa(p)),
                points: until_negative(pts, |q| q.1),
                style: i,
            });
        }
        force
    }

    /// The sealed muscle's force (N) against the braid angle (°), clipped at `f_top`, if drawn.
    fn sealed_series(&self, m: &Muscle, ts: &[f64], f_top: f64) -> Option<Series> {
        let (pc, n_g) = self.sealed?;
        let sealed = Sealed::new(m, pc, n_g, self.motion, self.physics).ok()?;
        let pts = longest_run(ts.iter().map(|&t| {
            let s = geometry::frustum_shape(m, t).ok()?;
            Some((t.to_degrees(), sealed.at(s).1))
        }));
        Some(Series {
            label: format!("sealed ({} kPa at 35°)", kpa(pc)),
            points: clip_y(&until_negative(pts, |q| q.1), f_top),
            style: self.pressures_pa.len(),
        })
    }

    /// The length (cm) against the braid angle (°) at this D_o and d/D_o, one curve per n.
    fn length_series(&self, ts: &[f64]) -> Vec<Series> {
        let d = self.d_o_m;
        let mut length = Vec::new();
        for (i, &n) in self.length_turns.iter().enumerate() {
            let Ok(mn) = self.family.build(n, d, self.fixture_ratio * d) else {
                continue;
            };
            let pts = longest_run(ts.iter().map(|&t| {
                geometry::frustum_shape(&mn, t)
                    .ok()
                    .map(|s| (t.to_degrees(), s.length_m * 100.0))
            }));
            let own = if n == self.turns {
                " (this muscle)"
            } else {
                ""
            };
            length.push(Series {
                label: format!("{}{own}", turns(n)),
                points: pts,
                style: i,
            });
        }
        length
    }

    /// The braid angle axis of both panels, degrees.
    fn angle_axis(&self) -> Range<f64> {
        self.angles.0.to_degrees()..self.angles.1.to_degrees()
    }

    /// The left panel: the force curves, the criterion's angles and the force marks.
    fn force_panel(&self, force: Vec<Series>, f_top: f64) -> Panel {
        let mut fp = Panel::new(
            "braid angle [°]",
            "force [N]",
            self.angle_axis(),
            0.0..f_top,
        );
        fp.legend_title = "pressure:".into();
        fp.series = force;
        self.add_references(&mut fp);
        fp.marks = self
            .force_marks
            .iter()
            .map(|&(t, f)| (t.to_degrees(), f))
            .collect();
        fp
    }

    /// The right panel: the length curves, the criterion's angles and the length marks.
    fn length_panel(&self, length: Vec<Series>) -> Panel {
        let l_top = nice_max(max_y(&length));
        let mut lp = Panel::new(
            "braid angle [°]",
            "length [cm]",
            self.angle_axis(),
            0.0..l_top,
        );
        lp.legend_title = "fibre turns:".into();
        lp.series = length;
        self.add_references(&mut lp);
        lp.marks = self
            .length_marks
            .iter()
            .map(|&(t, l)| (t.to_degrees(), l * 100.0))
            .collect();
        lp
    }

    /// The reference angles as dotted lines and the operating range as a band, on `panel`.
    fn add_references(&self, panel: &mut Panel) {
        for (t, label) in &self.references {
            panel.line(
                t.to_degrees(),
                true,
                LineKind::Reference,
                Some(label.clone()),
            );
        }
        if let Some((a, b)) = self.band {
            panel.bands.push(Band {
                from: a.to_degrees(),
                to: b.to_degrees(),
                vertical: true,
                label: Some("operating".into()),
            });
        }
    }

    /// The subtitle: the model and this muscle, then the note.
    fn subtitle(&self) -> Vec<String> {
        let mut subtitle = vec![format!(
            "{} on the frustum geometry; left: {}, d/D_o = {}; right: length of braids with the same D_o and d/D_o for each n.",
            model_name(self.physics),
            turns(self.turns),
            trim(self.fixture_ratio, 3)
        )];
        if !self.note.is_empty() {
            subtitle.push(self.note.clone());
        }
        subtitle
    }
}

/// The thesis criterion's angles with their labels: rest 20°, force 30°, contracted 40°.
fn thesis_references() -> Vec<(f64, String)> {
    let (a, f, e) = THESIS_ANGLES;
    vec![
        (a, "rest 20°".into()),
        (f, "force 30°".into()),
        (e, "contracted 40°".into()),
    ]
}

/// The braid angle of muscle `m` at length `l` (m), when it can take that length.
fn angle_at(m: &Muscle, l: f64) -> Option<f64> {
    geometry::frustum_angle_at_length(m, l).ok()
}

/// The largest y of any point of `series`, and at least 1.
fn max_y(series: &[Series]) -> f64 {
    series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(1.0, f64::max)
}

//! Candidate detail: the force against the length of each top candidate at several pressures, one
//! small panel per candidate (up to six), with the operating stroke shaded and the required force
//! as a dashed line. The chart has no thesis figure; it shows what the thesis reads off Figs. 6-2
//! and 6-3 for one muscle (the force over its stroke) for every ranked candidate at once.
//!
//! Concentric: the shaded band runs from the contracted to the rest length of the candidate, and
//! its two ends at its pressure are ringed. Isometric: the band is the operating range of lengths
//! and the sealed muscle (charged at 35°, constant gas mass) is drawn as well, ringed at its
//! operating length.

use super::{
    Band, Chart, ChartError, ChartKind, Figure, Layout, LineKind, Panel, Sealed, Series,
    braid_angle, clip_y, cm, force_of, kpa, linspace, longest_run, marked_candidates, model_name,
    nice_max, nice_range, rank_name, trim, turns, until_negative,
};
use crate::model::Muscle;
use crate::model::bladder::Inflation;
use crate::model::force::Motion;
use crate::model::geometry::{self, Shape};
use crate::spec::{DesignSpec, Mode, MuscleFamily, Physics};
use crate::sweep::{Candidate, SweepState};
use std::ops::Range;

/// Everything the candidate chart is drawn from. Lengths m, pressures gauge Pa, angles rad.
#[derive(Clone, Debug)]
pub struct CandidateParams {
    /// Chart title.
    pub title: String,
    /// The muscles.
    pub family: MuscleFamily,
    /// The candidates, with their rank (0 = nearest miss); up to six are drawn.
    pub candidates: Vec<(usize, Candidate)>,
    /// One curve per pressure in every panel, Pa, besides the curve at the candidate's own
    /// pressure.
    pub pressures_pa: Vec<f64>,
    /// Friction sign.
    pub motion: Motion,
    /// The physics the curves are drawn in: the spec's, as its candidates are judged.
    pub physics: Physics,
    /// Required force, N.
    pub force_n: f64,
    /// Isometric: polytropic index and operating angles (low, high) of the sealed muscle.
    pub sealed: Option<(f64, (f64, f64))>,
}

const SAMPLES: usize = 61;

/// Legend of the curve at each candidate's own pressure.
const OWN_PRESSURE: &str = "its pressure (panel title)";

impl CandidateParams {
    /// The top six candidates of a sweep (or the nearest miss).
    pub fn from_spec(spec: &DesignSpec, state: &SweepState) -> Result<Self, ChartError> {
        let mut cands: Vec<(usize, Candidate)> = state
            .top
            .items
            .iter()
            .take(6)
            .enumerate()
            .map(|(i, c)| (i + 1, c.clone()))
            .collect();
        if cands.is_empty() {
            cands = marked_candidates(state, 1, 0.0);
        }
        if cands.is_empty() {
            return Err(ChartError::NotApplicable {
                kind: "candidate",
                why: "needs a candidate, and the sweep has none".into(),
            });
        }
        let ps = braid_angle::spec_pressures(spec, 4);
        let sealed = match spec.mode {
            Mode::Isometric { .. } => {
                let a = &spec.grid.operating_angle;
                Some((
                    spec.polytropic_index,
                    (
                        a.iter().copied().fold(f64::INFINITY, f64::min),
                        a.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    ),
                ))
            }
            Mode::Concentric { .. } => None,
        };
        Ok(CandidateParams {
            title: format!("Top candidates — {}", spec.name),
            family: spec.family.clone(),
            candidates: cands,
            pressures_pa: ps,
            motion: spec.force_motion,
            physics: spec.physics,
            force_n: spec.mode.force_n(),
            sealed,
        })
    }

    /// The panel of candidate `c`, ranked `rank`.
    fn panel(&self, rank: usize, c: &Candidate) -> Result<Panel, ChartError> {
        let m = self.family.build(c.turns, c.d_o_m, c.end_diameter_m)?;
        let shapes = shapes(&m)?;
        let mut series = self.pressure_series(&m, &shapes, c);
        let f_top = nice_max(
            series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1))
                .fold(self.force_n * 1.2, f64::max),
        );
        let (band, marks) = match self.sealed {
            Some((n_g, angles)) => {
                series.push(self.sealed_series(&m, &shapes, c, n_g, f_top)?);
                operating_band(&m, angles, c)?
            }
            None => stroke_band(c),
        };
        let Some(x) = length_axis(&series) else {
            return Err(ChartError::NoData(
                "candidate",
                format!("{}: no force curve", rank_name(rank)),
            ));
        };
        let mut panel = Panel::new("length [cm]", "force [N]", x, 0.0..f_top);
        panel.series = series;
        panel.bands = vec![band];
        panel.marks = marks;
        panel.subject = Some(c.clone());
        panel.legend_title = "pressure:".into();
        self.label(&mut panel, rank, c);
        Ok(panel)
    }

    /// The force (N) against the length (cm) at each pressure, the candidate's own pressure last.
    fn pressure_series(&self, m: &Muscle, shapes: &[Option<Shape>], c: &Candidate) -> Vec<Series> {
        let mut series = Vec::new();
        let own = self.pressures_pa.len();
        // A concentric candidate contracts from its rest length under pressure, its bladder
        // compressed from there (`Inflation`); an isometric one is inflated where it is held.
        let inflation = self
            .sealed
            .is_none()
            .then(|| Inflation::new(m, c.rest_length_m));
        let force =
            |s: Shape, p: f64| force_of(m, s, p, self.motion, self.physics, inflation.as_ref());
        for (i, &p) in self.pressures_pa.iter().chain([&c.pressure_pa]).enumerate() {
            if i < own && (p - c.pressure_pa).abs() < 1e-6 * p {
                continue;
            }
            let pts = longest_run(
                shapes
                    .iter()
                    .map(|s| s.map(|s| (s.length_m * 100.0, force(s, p)))),
            );
            series.push(Series {
                label: if i == own {
                    OWN_PRESSURE.into()
                } else {
                    format!("{} kPa", kpa(p))
                },
                points: until_negative(pts, |q| q.1),
                style: i,
            });
        }
        series
    }

    /// The sealed muscle's force (N) against the length (cm), charged at 35° to `c`'s pressure.
    fn sealed_series(
        &self,
        m: &Muscle,
        shapes: &[Option<Shape>],
        c: &Candidate,
        n_g: f64,
        f_top: f64,
    ) -> Result<Series, ChartError> {
        let sealed = Sealed::new(m, c.pressure_pa, n_g, self.motion, self.physics)?;
        let pts = longest_run(
            shapes
                .iter()
                .map(|s| s.map(|s| (s.length_m * 100.0, sealed.at(s).1))),
        );
        Ok(Series {
            label: "sealed (charged at 35°)".into(),
            // Its force shoots up as it is stretched: clipped at the top of the axis.
            points: clip_y(&until_negative(pts, |q| q.1), f_top),
            style: self.pressures_pa.len() + 1,
        })
    }

    /// The required force as a dashed line, and the caption naming the candidate.
    fn label(&self, panel: &mut Panel, rank: usize, c: &Candidate) {
        panel.line(
            self.force_n,
            false,
            LineKind::Requirement,
            Some(format!("{} N", trim(self.force_n, 1))),
        );
        panel.caption = Some(format!(
            "{}: D_o = {} cm, {}, d/D_o = {}, {} kPa",
            rank_name(rank),
            cm(c.d_o_m),
            turns(c.turns),
            trim(c.fixture_ratio, 3),
            kpa(c.pressure_pa)
        ));
    }

    /// Compute the curves.
    pub fn chart(&self) -> Result<Chart, ChartError> {
        let panels = self
            .candidates
            .iter()
            .take(6)
            .map(|(r, c)| self.panel(*r, c))
            .collect::<Result<Vec<_>, _>>()?;
        let cols = match panels.len() {
            0 | 1 => 1,
            2 | 4 => 2,
            _ => 3,
        };
        let what = if self.sealed.is_some() {
            "shaded: the operating range of lengths; ringed: the operating point of the sealed muscle"
        } else {
            "shaded: the stroke from rest to contracted length; ringed: its ends at the candidate's pressure"
        };
        Ok(Chart::new(
            ChartKind::Candidate,
            Figure {
                title: self.title.clone(),
                subtitle: vec![format!(
                    "{} against length, one panel per ranked candidate; {what}; dashed: the required force.",
                    model_name(self.physics)
                )],
                layout: Layout::Grid(cols),
                panels,
            },
        ))
    }
}

/// Muscle `m`'s shapes over its braid angles within 17°–50°, where it can take them.
fn shapes(m: &Muscle) -> Result<Vec<Option<Shape>>, ChartError> {
    let (lo, hi) = geometry::frustum_angle_range(m)?;
    let t0 = lo.max(17f64.to_radians());
    let t1 = hi.min(50f64.to_radians());
    Ok(linspace(t0, t1, SAMPLES)
        .map(|t| geometry::frustum_shape(m, t).ok())
        .collect())
}

/// Isometric: the operating range of lengths (cm) shaded, the operating point ringed.
fn operating_band(
    m: &Muscle,
    (a_lo, a_hi): (f64, f64),
    c: &Candidate,
) -> Result<(Band, Vec<(f64, f64)>), ChartError> {
    let l_short = geometry::frustum_shape(m, a_hi)?.length_m * 100.0;
    let l_long = geometry::frustum_shape(m, a_lo)?.length_m * 100.0;
    let band = Band {
        from: l_short,
        to: l_long,
        vertical: true,
        label: None,
    };
    let marks = c
        .operating_length_m
        .map(|l| (l * 100.0, c.force_n))
        .into_iter()
        .collect();
    Ok((band, marks))
}

/// Concentric: the stroke from the contracted to the rest length (cm) shaded, its ends ringed.
fn stroke_band(c: &Candidate) -> (Band, Vec<(f64, f64)>) {
    let rest = c.rest_length_m * 100.0;
    let end = c.contracted_length_m.map_or(rest, |l| l * 100.0);
    let band = Band {
        from: end,
        to: rest,
        vertical: true,
        label: None,
    };
    let mut marks = Vec::new();
    if let Some(f) = c.force_max_n {
        marks.push((rest, f));
    }
    if let Some(f) = c.force_min_n {
        marks.push((end, f));
    }
    (band, marks)
}

/// The length axis (cm) over every curve, or None when the curves span no length.
fn length_axis(series: &[Series]) -> Option<Range<f64>> {
    let xs = || series.iter().flat_map(|s| s.points.iter().map(|p| p.0));
    let x_lo = xs().fold(f64::INFINITY, f64::min);
    let x_hi = xs().fold(f64::NEG_INFINITY, f64::max);
    if x_hi.partial_cmp(&x_lo) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let x = nice_range(x_lo, x_hi);
    Some(x.start.max(0.0)..x.end)
}

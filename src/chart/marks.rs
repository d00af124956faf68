//! Where any candidate reads on a drawn chart: the point, per panel, at which a page marks it.
//!
//! A chart rings only the few candidates it was drawn for; an interactive report lets the
//! designer pick any row of the candidate table and see it on every chart. This module says
//! where that row lies in each panel's display units, with the same rule the chart uses for the
//! candidates it rings, so a marked row sits exactly on a drawn ring when it is one of them:
//!
//! - concentric (Fig. 6-1): left, the stroke the chart draws (L(20°) − L(40°), or for
//!   full-stroke the usable stroke at the candidate's own pressure) of the candidate's muscle
//!   against D_o; right, the judged force against D_o;
//! - isometric (Fig. 6-5): left, the stiffness at the operating length; right, the force there;
//! - braid angle (Figs. 6-2, 6-3): the judged force at the angle where it is judged (30° for the
//!   thesis criterion, the end of the stroke for full-stroke, the operating angle for isometric),
//!   and the rest and contracted (or operating) lengths at their angles;
//! - end fixture (Fig. 6-4): the candidate's D_40°/d against its force at 40° at its pressure,
//!   and against its stroke L(20°) − L(40°);
//! - candidate chart: only in the panel drawn for that candidate, at the panel's first ring.
//!
//! On the single-candidate charts (braid angle, end fixture) another candidate's curves are not
//! drawn; its point then reads on the axes alone (how it compares with the drawn muscle).
//! `None` where the candidate's muscle cannot be built or the angle cannot be reached.

use super::{Chart, ChartKind};
use crate::model::{Muscle, geometry};
use crate::spec::{CHARGE_ANGLE, Criterion, DesignSpec, Mode, THESIS_ANGLES};
use crate::sweep::Candidate;

/// D_40° / D_o = sin 40° / sin θ_o, the end-fixture chart's conversion (D = D_o sin θ / sin θ_o).
fn d40_over_d_o() -> f64 {
    super::end_fixture::d40_over_d_o()
}

/// Same candidate (the design variables equal).
fn same(a: &Candidate, b: &Candidate) -> bool {
    a.turns == b.turns
        && a.d_o_m == b.d_o_m
        && a.end_diameter_m == b.end_diameter_m
        && a.pressure_pa == b.pressure_pa
}

/// The muscle of a candidate, built from the spec's family (`None` when it cannot be built): one
/// build serves every chart's [`candidate_points`].
pub fn muscle_of(spec: &DesignSpec, c: &Candidate) -> Option<Muscle> {
    spec.family.build(c.turns, c.d_o_m, c.end_diameter_m).ok()
}

/// The point of `c` (whose muscle is `m`, from [`muscle_of`]) in each panel of `chart`, in the
/// display units of the panel's axes, in panel order.
pub fn candidate_points(
    chart: &Chart,
    spec: &DesignSpec,
    c: &Candidate,
    m: Option<&Muscle>,
) -> Vec<Option<(f64, f64)>> {
    let panels = &chart.figure.panels;
    let d_o = c.d_o_m * 100.0;
    let pts: Vec<Option<(f64, f64)>> = match chart.kind {
        ChartKind::Concentric => {
            let f_req = spec.mode.force_n();
            let drawn = m.and_then(|m| {
                let (crit, motion) = (spec.criterion, spec.force_motion);
                super::concentric::drawn_stroke(crit, f_req, motion, m, c.pressure_pa)
            });
            vec![drawn.map(|s| (s * 100.0, d_o)), Some((c.force_n, d_o))]
        }
        ChartKind::Isometric => {
            let l = c.operating_length_m.map(|l| l * 100.0);
            vec![
                l.zip(c.stiffness_n_per_m).map(|(l, k)| (k / 1e3, l)),
                l.map(|l| (c.force_n, l)),
            ]
        }
        ChartKind::BraidAngle => braid_angle_points(spec, c, m),
        ChartKind::EndFixture => end_fixture_points(spec, c, m),
        ChartKind::Candidate | ChartKind::Simulation | ChartKind::Residuals => panels
            .iter()
            .map(|p| match &p.subject {
                Some(s) if same(s, c) => p.marks.first().copied(),
                _ => None,
            })
            .collect(),
    };
    // As many entries as panels, whatever the kind computed.
    (0..panels.len())
        .map(|i| {
            pts.get(i)
                .copied()
                .flatten()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
        })
        .collect()
}

/// The braid-angle chart's points: force at the judged angle, and the length at the end of the
/// stroke (or the operating point), else at the rest angle.
fn braid_angle_points(
    spec: &DesignSpec,
    c: &Candidate,
    m: Option<&Muscle>,
) -> Vec<Option<(f64, f64)>> {
    let judged = m.and_then(|m| match (&spec.mode, spec.criterion) {
        (Mode::Concentric { .. }, Criterion::Thesis) => Some(THESIS_ANGLES.1),
        (Mode::Concentric { .. }, Criterion::FullStroke { .. }) => {
            angle_at(m, c.contracted_length_m?)
        }
        (Mode::Isometric { .. }, _) => angle_at(m, c.operating_length_m?),
    });
    let first = match (&spec.mode, spec.criterion) {
        (Mode::Concentric { .. }, Criterion::FullStroke { rest_angle }) => rest_angle,
        (Mode::Isometric { .. }, _) => CHARGE_ANGLE,
        _ => THESIS_ANGLES.0,
    };
    let length = m.and_then(|m| {
        let l = c.contracted_length_m.or(c.operating_length_m)?;
        Some((angle_at(m, l)?.to_degrees(), l * 100.0))
    });
    let rest = m.and_then(|m| Some((first.to_degrees(), length_at(m, first)? * 100.0)));
    vec![
        judged.map(|t| (t.to_degrees(), c.force_n)),
        // The length panel rings two points; the page marks the end of the stroke (or
        // the operating point), and the rest length when there is none.
        length.or(rest),
    ]
}

/// The end-fixture chart's points: the force at 40° and the 20°–40° stroke against D_40/d.
fn end_fixture_points(
    spec: &DesignSpec,
    c: &Candidate,
    m: Option<&Muscle>,
) -> Vec<Option<(f64, f64)>> {
    let ratio = c.d_o_m * d40_over_d_o() / c.end_diameter_m;
    let force = m.and_then(|m| {
        let rest = Some(THESIS_ANGLES.0);
        super::force_at(
            m,
            THESIS_ANGLES.2,
            c.pressure_pa,
            spec.force_motion,
            rest,
            spec.physics,
        )
    });
    let stroke =
        m.and_then(|m| Some(length_at(m, THESIS_ANGLES.0)? - length_at(m, THESIS_ANGLES.2)?));
    vec![
        force.map(|f| (ratio, f)),
        stroke.map(|s| (ratio, s * 100.0)),
    ]
}

/// The overall length at braid angle `t` (rad), m.
fn length_at(m: &Muscle, t: f64) -> Option<f64> {
    geometry::frustum_shape(m, t).ok().map(|s| s.length_m)
}

/// The braid angle at overall length `l` (m), rad.
fn angle_at(m: &Muscle, l: f64) -> Option<f64> {
    geometry::frustum_angle_at_length(m, l).ok()
}

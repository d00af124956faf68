//! Evaluating one geometry cell (n, D_o, d/D_o) at every pressure of the grid.
//!
//! Geometry does not depend on the pressure, so each cell computes its shapes and the
//! pressure-independent part of the force once ([`ForceBased::prepare`]) and then runs a loop
//! over pressures that allocates nothing and builds a [`Candidate`] only for the few that a kept
//! list admits (the lists decide on a [`RankKey`] or [`MissKey`]).
//!
//! - Concentric, `thesis` criterion (6.1): stroke L(20°) − L(40°) from the frustum model, force at
//!   30°, force range over 20°…40°; air per stroke from the gas volumes at 20° (deflated) and 40°.
//! - Concentric, `full-stroke`: from the rest angle the muscle must shorten by the required stroke;
//!   force falls as it shortens, so the force at the end of the stroke is the one judged. The end
//!   angle solves L(θ) = L(θ_rest) − stroke (4-5) by Newton's method on the analytic dL/dθ
//!   ([`Frustum::angle_at_length`]), bracketed by the rest angle and the family's reachable range
//!   ([`Plan`]), from a cubic Hermite guess on the family's table of lengths: one or two length
//!   evaluations instead of the range scan and Brent's method of the direct evaluation. The angle
//!   agrees with Brent's to its 10⁻¹³ rad tolerance.
//! - Isometric (6.2): charged at 35° to the swept pressure and sealed; at each operating angle the
//!   gas follows P_abs V^n_g = const, and the force and the stiffness (dF/dL at constant mass,
//!   along an eccentric stretch, 5-32…5-45) are evaluated there, the bladder compressed from the
//!   charge length where the muscle was moved shorter ([`Inflation`]). The operating length whose
//!   stiffness is nearest the requirement among those that meet everything is reported. Each
//!   operating angle's geometry, (V_c/V)^n_g and central-difference [`Stencil`] are computed once
//!   per cell and evaluated at every charge pressure: the same numbers as [`stiffness_full_after`], which
//!   builds them (and scans the range) at every call.
//!
//! Cells the fast path does not cover go to the direct evaluation of [`reference`](mod@reference), which also
//! serves as the tests' oracle: a geometry error (its message is reproduced there), an angle
//! within [`EDGE_MARGIN`] of the family's range, a family whose range was not found.
//!
//! [`stiffness_full_after`]: crate::model::stiffness::stiffness_full_after
//! [`Inflation`]: crate::model::bladder::Inflation
//! [`RankKey`]: super::rank::RankKey
//! [`MissKey`]: super::rank::MissKey
//! [`EDGE_MARGIN`]: super::plan::EDGE_MARGIN

mod concentric;
mod isometric;

use concentric::{concentric, full_stroke, thesis_stroke};
use isometric::isometric;

use super::Sink;
use super::candidate::{Candidate, Misses};
use super::plan::Plan;
use super::rank::score_of;
use super::reference;
use crate::model::{ATMOSPHERE_PA, ModelError};
use crate::spec::{Criterion, DesignSpec, Mode, Physics};

/// Coefficients, volumes and pressures below this bound cannot make a force or an air volume
/// overflow (see [`Prepared::bounded`](crate::model::force::Prepared::bounded)).
pub(crate) const BOUND: f64 = 1e50;

/// Free air (m³ at atmospheric pressure) to take a muscle from `v0` at atmospheric pressure to
/// `v1` at gauge pressure `p_pa`.
#[inline]
pub(crate) fn free_air(v0: f64, v1: f64, p_pa: f64) -> f64 {
    air_numerator(v0, v1, p_pa) / ATMOSPHERE_PA
}

/// The numerator of [`free_air`], P_abs V1 − P_atm V0 (Pa m³).
#[inline(always)]
fn air_numerator(v0: f64, v1: f64, p_pa: f64) -> f64 {
    (p_pa + ATMOSPHERE_PA) * v1 - ATMOSPHERE_PA * v0
}

/// Relative tolerance of every requirement and limit check, dimensionless.
///
/// A requirement `x ≥ x_req` is met when `x ≥ x_req (1 − REL_TOL)`, a limit `x ≤ x_max` when
/// `x ≤ x_max (1 + REL_TOL)`, and the stiffness band `|k − k_req| ≤ tol k_req` within
/// `REL_TOL k_req`. 10⁻⁹ is far above the round-off of the geometry (a full-stroke end angle is
/// solved to ~10⁻¹⁵ relative, so its stroke equals the requirement only to round-off) and far
/// below any difference a designer could mean: 10⁻⁹ of a 5 cm stroke is 50 pm.
pub const REL_TOL: f64 = 1e-9;

/// How far `achieved` falls short of `required` (0 within [`REL_TOL`]).
#[inline]
fn short_of(required: f64, achieved: f64) -> f64 {
    let d = required - achieved;
    if d <= REL_TOL * required.abs() {
        0.0
    } else {
        d
    }
}

/// How far `value` exceeds `limit` (0 within [`REL_TOL`]; an infinite limit is never exceeded).
#[inline]
fn over(value: f64, limit: f64) -> f64 {
    let d = value - limit;
    if d <= REL_TOL * limit.abs() { 0.0 } else { d }
}

/// The quantities of a candidate that the requirements judge, as [`finish`] reads them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Judged {
    /// The judged force, N.
    pub force_n: f64,
    /// The candidate's (charge) pressure, Pa: what the `pressure` objective ranks.
    pub pressure_pa: f64,
    /// The pressure the limit applies to (the operating pressure when there is one), Pa.
    pub limited_pressure_pa: f64,
    /// The length the limit applies to: the larger of the rest and operating lengths, m.
    pub limited_length_m: f64,
    /// Rest length, m.
    pub rest_length_m: f64,
    /// Largest diameter, m.
    pub max_diameter_m: f64,
    /// Free air, m³.
    pub air_m3: f64,
    /// Stroke (concentric; 0 when none), m.
    pub stroke_m: f64,
    /// Stiffness (isometric; 0 when none), N/m.
    pub stiffness_n_per_m: f64,
    /// Whether every judged quantity is finite ([`Candidate::judged_finite`]).
    pub finite: bool,
}

/// What [`judge`] says of a candidate.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Judgement {
    pub misses: Misses,
    pub force_margin: f64,
    pub margin: f64,
    pub shortfall: f64,
    pub score: f64,
}

/// Misses, shortfall, margins and score of a candidate's judged quantities: the one place the
/// requirements and limits are applied. [`finish`] calls it; the fast loops call its parts
/// ([`misses_of`], [`shortfall_of`], [`margins_of`], [`score_of`]) only where they need them.
#[inline(always)]
pub(crate) fn judge(spec: &DesignSpec, q: &Judged) -> Judgement {
    let misses = misses_of(spec, q);
    let shortfall = shortfall_of(spec, &misses, q.finite);
    let (force_margin, margin) = margins_of(spec, q);
    let score = score_of(
        &spec.objective,
        q.air_m3,
        q.pressure_pa,
        q.rest_length_m,
        q.max_diameter_m,
        margin,
    );
    Judgement {
        misses,
        force_margin,
        margin,
        shortfall,
        score,
    }
}

/// How far the judged quantities miss each requirement and limit (0 within [`REL_TOL`]).
#[inline(always)]
pub(crate) fn misses_of(spec: &DesignSpec, q: &Judged) -> Misses {
    let lim = &spec.limits;
    let mut m = Misses {
        force_n: short_of(spec.mode.force_n(), q.force_n),
        pressure_pa: over(q.limited_pressure_pa, lim.max_pressure_pa),
        length_m: over(q.limited_length_m, lim.max_length_m),
        diameter_m: over(q.max_diameter_m, lim.max_diameter_m),
        ..Misses::default()
    };
    match spec.mode {
        Mode::Concentric { stroke_m, .. } => m.stroke_m = short_of(stroke_m, q.stroke_m),
        Mode::Isometric {
            stiffness_n_per_m: k,
            tolerance,
            ..
        } => {
            let dev = (q.stiffness_n_per_m - k).abs();
            let d = dev - tolerance * k;
            m.stiffness_n_per_m = if d <= REL_TOL * k { 0.0 } else { d };
        }
    }
    m
}

/// The relative shortfalls [force, pressure, length, diameter, stroke or stiffness]: each miss
/// over its requirement or limit. Every one is ≥ 0 and not NaN (misses are ≥ 0, scales > 0).
#[inline(always)]
pub(crate) fn relative(spec: &DesignSpec, m: &Misses) -> [f64; 5] {
    let lim = &spec.limits;
    let last = match spec.mode {
        Mode::Concentric { stroke_m, .. } => m.stroke_m / stroke_m,
        Mode::Isometric {
            stiffness_n_per_m: k,
            ..
        } => m.stiffness_n_per_m / k,
    };
    [
        m.force_n / spec.mode.force_n(),
        m.pressure_pa / lim.max_pressure_pa,
        m.length_m / lim.max_length_m,
        m.diameter_m / lim.max_diameter_m,
        last,
    ]
}

/// The largest relative shortfall over the requirements and limits (∞ when a judged quantity is
/// not finite). It is 0 exactly when every miss is 0. Being a maximum of non-NaN numbers, it can
/// be assembled from parts in any order (the fast loops take the pressure's part from the plan
/// and the cell's once per cell).
#[inline(always)]
pub(crate) fn shortfall_of(spec: &DesignSpec, m: &Misses, finite: bool) -> f64 {
    if finite {
        relative(spec, m).iter().copied().fold(0.0, f64::max)
    } else {
        f64::INFINITY
    }
}

/// The misses of a candidate at operating pressure `p` that meets everything else (only the
/// pressure miss is non-zero).
pub(crate) fn pressure_miss(spec: &DesignSpec, p: f64) -> Misses {
    Misses {
        pressure_pa: over(p, spec.limits.max_pressure_pa),
        ..Misses::default()
    }
}

/// (relative force margin, smallest relative margin over the requirements).
#[inline(always)]
pub(crate) fn margins_of(spec: &DesignSpec, q: &Judged) -> (f64, f64) {
    let f_req = spec.mode.force_n();
    let force_margin = (q.force_n - f_req) / f_req;
    (force_margin, force_margin.min(other_margin(spec, q)))
}

/// The relative margin of the requirement besides the force: stroke (concentric) or stiffness
/// band (isometric).
#[inline(always)]
pub(crate) fn other_margin(spec: &DesignSpec, q: &Judged) -> f64 {
    match spec.mode {
        Mode::Concentric { stroke_m, .. } => (q.stroke_m - stroke_m) / stroke_m,
        Mode::Isometric {
            stiffness_n_per_m: k,
            tolerance,
            ..
        } => {
            let dev = (q.stiffness_n_per_m - k).abs();
            (tolerance * k - dev) / k
        }
    }
}

/// Fill in misses, shortfall, margins and score. A candidate whose judged quantities are not all
/// finite gets an infinite shortfall (it is never feasible); the sweep counts it as invalid.
pub fn finish(spec: &DesignSpec, c: &mut Candidate) {
    let j = judge(
        spec,
        &Judged {
            force_n: c.force_lo_n.unwrap_or(c.force_n),
            pressure_pa: c.pressure_pa,
            limited_pressure_pa: c.operating_pressure_pa.unwrap_or(c.pressure_pa),
            limited_length_m: c.rest_length_m.max(c.operating_length_m.unwrap_or(0.0)),
            rest_length_m: c.rest_length_m,
            max_diameter_m: c.max_diameter_m,
            air_m3: c.air_m3,
            stroke_m: c.stroke_lo_m.or(c.stroke_m).unwrap_or(0.0),
            stiffness_n_per_m: c.stiffness_n_per_m.unwrap_or(0.0),
            finite: c.judged_finite(),
        },
    );
    c.misses = j.misses;
    c.force_margin = j.force_margin;
    c.margin = j.margin;
    c.shortfall = j.shortfall;
    c.score = j.score;
}

/// The pessimistic side of a concentric candidate's prediction band at the spec's confidence
/// ([`crate::validate::band::design_laws`]): (force factor e^(−z σ_F(c_j)), stroke reduction
/// z σ_s(c_e) in m), with c_j = L_judged / L_y the state the force is judged at and
/// c_e = L_end / L_y the stroke's end state (the force-based model's laws of ln F and of the
/// contraction in cm). (1, 0) without confidence, so a spec without it is judged exactly as
/// before; NaN (an invalid candidate) if the laws could not be fitted, which the design
/// refuses before it sweeps.
#[inline]
pub(crate) fn pessimism(spec: &DesignSpec, judged_c: f64, end_c: f64) -> (f64, f64) {
    let Some(level) = spec.confidence else {
        return (1.0, 0.0);
    };
    match crate::validate::band::design_laws() {
        Ok((force, stroke)) => (
            (-force.half_width(judged_c, level, 0.0)).exp(),
            stroke.half_width(end_c, level, 0.0) / 100.0,
        ),
        Err(_) => (f64::NAN, f64::NAN),
    }
}

/// A candidate with the cell's design variables and placeholders for the rest.
pub(crate) fn base(index: u64, turns: f64, d_o: f64, ratio: f64, p: f64) -> Candidate {
    Candidate {
        index,
        d_o_m: d_o,
        turns,
        pressure_pa: p,
        fixture_ratio: ratio,
        end_diameter_m: ratio * d_o,
        rest_length_m: 0.0,
        contracted_length_m: None,
        operating_length_m: None,
        stroke_m: None,
        force_n: 0.0,
        force_min_n: None,
        force_max_n: None,
        force_lo_n: None,
        stroke_lo_m: None,
        stiffness_n_per_m: None,
        operating_pressure_pa: None,
        max_diameter_m: 0.0,
        air_m3: 0.0,
        margin: 0.0,
        force_margin: 0.0,
        misses: Misses::default(),
        shortfall: 0.0,
        score: 0.0,
        sim_velocity_m_s: None,
        sim_stroke_time_s: None,
    }
}

/// Evaluate every pressure of cell `cell` into `sink`. An `Err` means the cell's geometry is
/// impossible (every candidate of it is invalid), with the reason.
pub fn eval_cell(plan: &Plan, cell: u64, sink: &mut impl Sink) -> Result<(), ModelError> {
    let spec = plan.spec();
    if spec.physics == Physics::Thesis {
        return super::thesis::eval_cell(spec, cell, &mut |c| sink.candidate(c, cell));
    }
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let m = spec.family.build(turns, d_o, ratio * d_o)?;
    let done = match (spec.criterion, &spec.mode) {
        (_, Mode::Isometric { .. }) => isometric(plan, cell, &m, sink),
        (Criterion::Thesis, Mode::Concentric { .. }) => thesis_stroke(plan, &m)
            .map(|s| concentric(plan, cell, &m, &s, sink))
            .is_some(),
        (Criterion::FullStroke { rest_angle }, Mode::Concentric { stroke_m, .. }) => {
            full_stroke(plan, cell, &m, rest_angle, *stroke_m)
                .and_then(|required| {
                    if spec.confidence.is_none() {
                        return Some(required);
                    }
                    // Confident: the judged end lies the stroke band's width beyond the
                    // required end, as in the direct evaluation.
                    let ly = m.braid.fibre_length_m;
                    let (_, w) = pessimism(spec, 0.0, required.end.length_m / ly);
                    let mut s = full_stroke(plan, cell, &m, rest_angle, stroke_m + w)?;
                    s.band_end_length_m = required.end.length_m;
                    Some(s)
                })
                .map(|s| concentric(plan, cell, &m, &s, sink))
                .is_some()
        }
    };
    if done {
        Ok(())
    } else {
        reference::eval_cell(spec, cell, &mut |c| sink.candidate(c, cell))
    }
}

/// For a concentric `full-stroke` candidate: the stroke over which it still delivers the required
/// force, m ([`usable_stroke`](crate::model::equilibrium::usable_stroke) at its pressure; used to
/// tell a designer how close a miss came). `None` for other modes or criteria.
pub fn achievable_stroke(spec: &DesignSpec, c: &Candidate) -> Option<f64> {
    let (Criterion::FullStroke { rest_angle }, Mode::Concentric { force_n, .. }) =
        (spec.criterion, &spec.mode)
    else {
        return None;
    };
    let m = spec.family.build(c.turns, c.d_o_m, c.end_diameter_m).ok()?;
    crate::model::equilibrium::usable_stroke(
        &m,
        rest_angle,
        c.pressure_pa,
        *force_n,
        spec.force_motion,
    )
}

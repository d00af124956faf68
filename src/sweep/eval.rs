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
//!   along an eccentric stretch, 5-32…5-45) are evaluated there. The operating length whose
//!   stiffness is nearest the requirement among those that meet everything is reported. Each
//!   operating angle's geometry, (V_c/V)^n_g and central-difference [`Stencil`] are computed once
//!   per cell and evaluated at every charge pressure: the same numbers as [`stiffness_full`], which
//!   builds them (and scans the range) at every call.
//!
//! Cells the fast path does not cover go to the direct evaluation of [`reference`](mod@reference), which also
//! serves as the tests' oracle: a geometry error (its message is reproduced there), an angle
//! within [`EDGE_MARGIN`] of the family's range, a family whose range was not found.
//!
//! [`stiffness_full`]: crate::model::stiffness::stiffness_full
//! [`RankKey`]: super::rank::RankKey
//! [`MissKey`]: super::rank::MissKey
//! [`EDGE_MARGIN`]: super::plan::EDGE_MARGIN

use super::candidate::{Candidate, Misses};
use super::plan::{EDGE_MARGIN, Family, Plan, STENCIL_STEP};
use super::rank::{score_of, scores_of};
use super::reference::{self, Stroke};
use super::{ParetoSearch, Sink};
use crate::model::force::{ForceBased, Motion};
use crate::model::geometry::{self, Angle, Frustum, Shape};
use crate::model::stiffness::{Stencil, stencil_step};
use crate::model::{ATMOSPHERE_PA, ModelError, Muscle};
use crate::spec::{Criterion, DesignSpec, Mode, Physics};

/// Free air (m³ at atmospheric pressure) to take a muscle from `v0` at atmospheric pressure to
/// `v1` at gauge pressure `p_pa`.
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
fn short_of(required: f64, achieved: f64) -> f64 {
    let d = required - achieved;
    if d <= REL_TOL * required.abs() {
        0.0
    } else {
        d
    }
}

/// How far `value` exceeds `limit` (0 within [`REL_TOL`]; an infinite limit is never exceeded).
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
            force_n: c.force_n,
            pressure_pa: c.pressure_pa,
            limited_pressure_pa: c.operating_pressure_pa.unwrap_or(c.pressure_pa),
            limited_length_m: c.rest_length_m.max(c.operating_length_m.unwrap_or(0.0)),
            rest_length_m: c.rest_length_m,
            max_diameter_m: c.max_diameter_m,
            air_m3: c.air_m3,
            stroke_m: c.stroke_m.unwrap_or(0.0),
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

/// The thesis criterion's shapes at 20°, 30° and 40° (`None`: an angle the muscle cannot take).
fn thesis_stroke(plan: &Plan, m: &Muscle) -> Option<Stroke> {
    let f = Frustum::new(m);
    let [r, a, e] = &plan.angles.thesis;
    let (rest, mid, end) = (f.shape_at(r)?, f.shape_at(a)?, f.shape_at(e)?);
    let cos_end = f.end_angle().cos();
    Some(Stroke {
        rest,
        end,
        judged: ForceBased::prepare_at(m, mid, a, cos_end),
        at_rest: ForceBased::prepare_at(m, rest, r, cos_end),
        at_end: ForceBased::prepare_at(m, end, e, cos_end),
        stroke_m: rest.length_m - end.length_m,
    })
}

/// The full-stroke criterion's shapes: rest at `rest_angle`, end where the muscle is `stroke_m`
/// shorter, or at the shortest reachable length if it cannot be (as in the direct evaluation).
/// `None` leaves the cell to the direct evaluation.
fn full_stroke(
    plan: &Plan,
    cell: u64,
    m: &Muscle,
    rest_angle: f64,
    stroke_m: f64,
) -> Option<Stroke> {
    let fam = plan.family(cell)?;
    if !(rest_angle > fam.lo + EDGE_MARGIN && rest_angle < fam.hi - EDGE_MARGIN) {
        return None;
    }
    let f = Frustum::new(m);
    let rest_at = &plan.angles.rest;
    let rest = f.shape_at(rest_at)?;
    let target = rest.length_m - stroke_m;
    let ly = m.braid.fibre_length_m;
    // Well above the family's shortest length, the stroke cannot end at the edge; near or below
    // it, the cell's own edge decides (the shortest length is L at the last admissible angle).
    let (hi, at_edge) = if target > fam.shortest * ly * (1.0 + 1e-9) {
        (fam.hi, false)
    } else {
        let jam = geometry::jamming_angles(&m.braid).ok()?;
        let hi = Plan::cell_upper_edge(fam, &f, jam)?;
        (hi, target <= f.length(hi)?.0)
    };
    let end_angle = if at_edge {
        hi
    } else {
        let guess = fam.guess(target / ly)?;
        f.angle_at_length(target, rest_angle, hi, guess)?
    };
    let end = f.shape(end_angle)?;
    let cos_end = f.end_angle().cos();
    let at_end = ForceBased::prepare_at(m, end, &Angle::new(end_angle), cos_end);
    Some(Stroke {
        rest,
        end,
        judged: at_end,
        at_rest: ForceBased::prepare_at(m, rest, rest_at, cos_end),
        at_end,
        stroke_m: rest.length_m - end.length_m,
    })
}

/// The pressure loop of a concentric cell.
///
/// Only the force changes the verdict from one pressure to the next, besides the pressure limit:
/// length, diameter and stroke are the cell's, so their misses and relative shortfalls are found
/// once ([`misses_of`], [`relative`] on the cell's quantities), the pressure's come from the plan,
/// and each candidate adds its force miss. A feasible candidate then gets its margins and score, an
/// infeasible one its shortfall, and only a candidate that a list keeps is built (by the same code
/// as the direct evaluation: [`finish`]).
fn concentric(plan: &Plan, cell: u64, m: &Muscle, s: &Stroke, sink: &mut impl Sink) {
    let spec = plan.spec();
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let np = spec.grid.pressure_pa.len() as u64;
    let motion = spec.force_motion;
    let f_req = spec.mode.force_n();
    let rest_m = s.rest.length_m;
    let end_m = s.end.length_m;
    let stroke = s.stroke_m;
    let max_d = s.end.diameter_m.max(s.rest.diameter_m) + m.braid.thickness_m;
    let (v0, v1) = (s.rest.gas_volume_m3, s.end.gas_volume_m3);
    let cell_finite =
        rest_m.is_finite() && max_d.is_finite() && end_m.is_finite() && stroke.is_finite();
    // The cell's part of the verdict: a candidate of it at zero force and pressure misses.
    let cell_q = Judged {
        force_n: f_req,
        pressure_pa: 0.0,
        limited_pressure_pa: 0.0,
        limited_length_m: rest_m.max(0.0),
        rest_length_m: rest_m,
        max_diameter_m: max_d,
        air_m3: 0.0,
        stroke_m: stroke,
        stiffness_n_per_m: 0.0,
        finite: true,
    };
    let cell_misses = misses_of(spec, &cell_q);
    let cell_rel = relative(spec, &cell_misses);
    let cell_shortfall = cell_rel[2].max(cell_rel[3]).max(cell_rel[4]);
    let cell_feasible =
        cell_misses.length_m == 0.0 && cell_misses.diameter_m == 0.0 && cell_misses.stroke_m == 0.0;
    // The stroke's part of the smallest margin.
    let stroke_margin = other_margin(spec, &cell_q);
    let make = |i: usize, force_n: f64| {
        let p = spec.grid.pressure_pa[i];
        let mut c = base(cell * np + i as u64, turns, d_o, ratio, p);
        c.rest_length_m = rest_m;
        c.contracted_length_m = Some(end_m);
        c.stroke_m = Some(stroke);
        c.force_n = force_n;
        c.force_max_n = Some(s.at_rest.force(p, motion));
        c.force_min_n = Some(s.at_end.force(p, motion));
        c.max_diameter_m = max_d;
        c.air_m3 = free_air(v0, v1, p);
        finish(spec, &mut c);
        c
    };
    // Finiteness once per cell: with bounded coefficients and volumes no force or air of the grid
    // can overflow (the plan checks |P| ≤ BOUND), so only a cell that is not bounded checks each
    // candidate.
    let bounded = plan.pressures_bounded
        && [&s.judged, &s.at_rest, &s.at_end]
            .iter()
            .all(|q| q.bounded(BOUND))
        && v0.abs() <= BOUND
        && v1.abs() <= BOUND;
    // Pareto front: every candidate of a cell has its rest length, and along an ascending
    // pressure axis its pressure and air (P_abs V1 − P_atm V0)/P_atm (V1 ≥ 0) do not decrease, in
    // floating point too. So the cell's first feasible candidate dominates every later feasible one;
    // it is either on the front or dominated by a member, which then dominates them as well
    // (nothing enters the front in between). Only the first is searched for.
    let monotone = plan.pressures_ascending && v1 >= 0.0;
    // Blocks of pressures: first every number of the block without a branch (structure of
    // arrays, so the compiler can use SIMD), then the sink takes the block at once.
    let cell_part = CellPart {
        f_req,
        motion,
        rest_m,
        max_d,
        v0,
        v1,
        stroke_margin,
        cell_feasible,
        cell_finite,
        cell_shortfall,
        cell_misses,
        bounded,
        monotone,
    };
    BLOCKS.with_borrow_mut(|b| concentric_blocks(plan, cell, s, &cell_part, b, &make, sink));
}

/// What a concentric cell's blocks share.
struct CellPart {
    f_req: f64,
    motion: Motion,
    rest_m: f64,
    max_d: f64,
    v0: f64,
    v1: f64,
    stroke_margin: f64,
    cell_feasible: bool,
    cell_finite: bool,
    cell_shortfall: f64,
    cell_misses: Misses,
    bounded: bool,
    monotone: bool,
}

thread_local! {
    /// One block per thread, reused by every cell (zeroing it per cell cost more than a small
    /// cell's whole pressure loop).
    static BLOCKS: std::cell::RefCell<Block> = std::cell::RefCell::new(Block::default());
}

/// The blocks of a concentric cell (see [`concentric`]).
///
/// Kept as one function although it is long: it is the sweep's hottest loop, and moving the
/// block's judging and its finiteness check into helpers (even `#[inline(always)]`, with the
/// slices re-cut to one length) measured 16 % slower on `benches/specs/thesis-50m.toml` (whole
/// process, 21 runs paired against the unsplit build).
fn concentric_blocks(
    plan: &Plan,
    cell: u64,
    s: &Stroke,
    c: &CellPart,
    b: &mut Block,
    make: &dyn Fn(usize, f64) -> Candidate,
    sink: &mut impl Sink,
) {
    let spec = plan.spec();
    let np = spec.grid.pressure_pa.len() as u64;
    let CellPart {
        f_req,
        motion,
        rest_m,
        max_d,
        v0,
        v1,
        stroke_margin,
        cell_feasible,
        cell_finite,
        cell_shortfall,
        cell_misses,
        bounded,
        monotone,
    } = *c;
    let mut cell_had_feasible = false;
    let n = spec.grid.pressure_pa.len();
    for start in (0..n).step_by(BLOCK) {
        let len = BLOCK.min(n - start);
        let range = start..start + len;
        let ps = &spec.grid.pressure_pa[range.clone()];
        let roots = &plan.root_p[range.clone()];
        let p_miss = &plan.pressure_misses[range.clone()];
        let p_rel = &plan.pressure_relative[range];
        // For a finite candidate no operand below is NaN and none is −0.0 (misses are +0.0 or
        // positive, margins (x − x_req)/x_req are +0.0 when x = x_req), so a compare-and-select
        // gives exactly f64::max / f64::min, without their NaN handling. A non-finite candidate's
        // numbers here are never used (it is built and judged whole).
        let max = |a: f64, b: f64| if a > b { a } else { b };
        let min = |a: f64, b: f64| if a < b { a } else { b };
        let mut any_feasible = false;
        let (mut force_missed, mut pressure_missed) = (0u64, 0u64);
        for k in 0..len {
            let (p, root) = (ps[k], roots[k]);
            let force_n = s.judged.force_with_root(p, root, motion);
            let force_miss = short_of(f_req, force_n);
            let force_margin = (force_n - f_req) / f_req;
            b.force[k] = force_n;
            let feasible = (force_miss == 0.0) & (p_miss[k] == 0.0) & cell_feasible;
            b.feasible[k] = feasible;
            any_feasible |= feasible;
            force_missed += u64::from(!feasible & (force_miss > 0.0));
            pressure_missed += u64::from(!feasible & (p_miss[k] > 0.0));
            b.force_miss[k] = force_miss;
            b.air[k] = free_air(v0, v1, p);
            b.force_margin[k] = force_margin;
            b.margin[k] = min(force_margin, stroke_margin);
            b.shortfall[k] = max(max(force_miss / f_req, p_rel[k]), cell_shortfall);
        }
        scores_of(
            &spec.objective,
            &b.air[..len],
            ps,
            rest_m,
            max_d,
            &b.margin[..len],
            &mut b.score[..len],
        );
        let all_finite = if bounded {
            cell_finite
        } else {
            (0..len).all(|k| {
                let (p, root) = (ps[k], roots[k]);
                // free_air divides a finite numerator by the atmosphere: finite exactly when
                // it is.
                cell_finite
                    && b.force[k].is_finite()
                    && air_numerator(v0, v1, p).is_finite()
                    && s.at_end.force_with_root(p, root, motion).is_finite()
                    && s.at_rest.force_with_root(p, root, motion).is_finite()
            })
        };
        let make_k = |k: usize| make(start + k, b.force[k]);
        if all_finite {
            let pareto = if !monotone {
                ParetoSearch::All
            } else if cell_had_feasible {
                ParetoSearch::None
            } else {
                ParetoSearch::First
            };
            sink.block(
                &super::Block {
                    first_index: cell * np + start as u64,
                    feasible: &b.feasible[..len],
                    score: &b.score[..len],
                    force_margin: &b.force_margin[..len],
                    pressure_pa: ps,
                    air_m3: &b.air[..len],
                    rest_length_m: rest_m,
                    shortfall: &b.shortfall[..len],
                    force_miss: &b.force_miss[..len],
                    pressure_miss: p_miss,
                    cell_misses,
                    missed_counts: (force_missed, pressure_missed),
                    pareto,
                },
                &make_k,
            );
            cell_had_feasible |= any_feasible;
        } else {
            // A block with a non-finite candidate: every candidate built and offered whole
            // (the Pareto front searched for each).
            for k in 0..len {
                let c = make_k(k);
                cell_had_feasible |= c.judged_finite() && c.feasible();
                sink.candidate(&c, cell);
            }
        }
    }
}

/// Coefficients, volumes and pressures below this bound cannot make a force or an air volume
/// overflow (see [`Prepared::bounded`](crate::model::force::Prepared::bounded)).
pub(crate) const BOUND: f64 = 1e50;

/// Pressures per block of the concentric loop.
const BLOCK: usize = 256;

/// One block of the concentric loop, structure of arrays.
struct Block {
    force: [f64; BLOCK],
    feasible: [bool; BLOCK],
    force_miss: [f64; BLOCK],
    air: [f64; BLOCK],
    force_margin: [f64; BLOCK],
    margin: [f64; BLOCK],
    score: [f64; BLOCK],
    shortfall: [f64; BLOCK],
}

impl Default for Block {
    fn default() -> Block {
        Block {
            force: [0.0; BLOCK],
            feasible: [false; BLOCK],
            force_miss: [0.0; BLOCK],
            air: [0.0; BLOCK],
            force_margin: [0.0; BLOCK],
            margin: [0.0; BLOCK],
            score: [0.0; BLOCK],
            shortfall: [0.0; BLOCK],
        }
    }
}

/// One operating angle of an isometric cell: its shape, stencil and gas compression.
struct Operating {
    shape: Shape,
    stencil: Stencil,
    /// (V_charge / V)^n_g.
    compression: f64,
    /// The larger of the charge and operating lengths, m.
    limited_length_m: f64,
    /// Largest diameter, m.
    max_diameter_m: f64,
}

/// An isometric cell; `false` leaves it to the direct evaluation (before anything is offered).
fn isometric(plan: &Plan, cell: u64, m: &Muscle, sink: &mut impl Sink) -> bool {
    let spec = plan.spec();
    let Mode::Isometric { .. } = spec.mode else {
        return false;
    };
    let Some(fam) = plan.family(cell) else {
        return false;
    };
    let n_g = spec.polytropic_index;
    // stiffness_full's own check of the index.
    if !(n_g.is_finite() && (1.0..=1.4).contains(&n_g)) {
        return false;
    }
    let f = Frustum::new(m);
    let Some(charge) = f.shape_at(&plan.angles.charge) else {
        return false;
    };
    let Some(ops) = operating_points(plan, fam, m, &f, &charge) else {
        return false;
    };
    // stiffness_full refuses a non-finite pressure: such a cell goes to the direct evaluation.
    let p_top = spec.grid.pressure_pa.iter().copied().fold(0.0, f64::max) + ATMOSPHERE_PA;
    if ops.iter().any(|o| !(p_top * o.compression).is_finite()) {
        return false;
    }
    ISO.with_borrow_mut(|best| {
        best.clear();
        best.resize(spec.grid.pressure_pa.len(), Best::default());
        scan_operating_angles(spec, &ops, &charge, best);
        if !ops.is_empty() {
            emit_isometric(spec, cell, &ops, &charge, best, sink);
        }
    });
    true
}

/// The cell's operating points, one per operating angle of the grid, or `None` (leave the cell
/// to the direct evaluation) where an angle is too near the edge of the braid's range for the
/// plan's stencil, or a shape cannot be built.
fn operating_points(
    plan: &Plan,
    fam: &Family,
    m: &Muscle,
    f: &Frustum,
    charge: &Shape,
) -> Option<Vec<Operating>> {
    let spec = plan.spec();
    let n_g = spec.polytropic_index;
    let t_f = m.braid.thickness_m;
    let range = (fam.lo, fam.hi);
    let cos_end = f.end_angle().cos();
    let mut ops = Vec::with_capacity(spec.grid.operating_angle.len());
    for (&t, [a, ap, am]) in spec.grid.operating_angle.iter().zip(&plan.angles.operating) {
        // Far enough inside the range that the cell's own range gives the same step.
        if !(t - fam.lo > 2e-6 + EDGE_MARGIN && fam.hi - t > 2e-6 + EDGE_MARGIN) {
            return None;
        }
        // stiffness_full's step, which is the plan's inside the range.
        let h = stencil_step(t, range);
        if h != STENCIL_STEP {
            return None;
        }
        let (Some(s), Some(sp), Some(sm)) = (f.shape_at(a), f.shape_at(ap), f.shape_at(am)) else {
            return None;
        };
        let prepare = |s, a| ForceBased::prepare_at(m, s, a, cos_end);
        let stencil = Stencil::from_parts(prepare(s, a), prepare(sp, ap), prepare(sm, am), h, &s);
        let compression = (charge.gas_volume_m3 / s.gas_volume_m3).powf(n_g);
        ops.push(Operating {
            shape: s,
            stencil,
            compression,
            limited_length_m: charge.length_m.max(s.length_m),
            max_diameter_m: s.diameter_m.max(charge.diameter_m) + t_f,
        });
    }
    Some(ops)
}

/// Gauge pressure at an operating point of a muscle charged to `p_c` (gauge), and its root:
/// P_abs = (p_c + P_atm)(V_charge/V)^n_g.
#[inline(always)]
fn operating_pressure(o: &Operating, p_c: f64) -> (f64, f64) {
    let p_abs = (p_c + ATMOSPHERE_PA) * o.compression;
    let p = (p_abs - ATMOSPHERE_PA).max(0.0);
    (p, p.max(0.0).sqrt())
}

/// Angles outer, pressures inner: each angle's constants once, and a running best per pressure
/// in `best`. The best is the first angle of smallest (shortfall, |k − k_req|), as in the
/// direct evaluation (the angles are visited in the same order).
fn scan_operating_angles(spec: &DesignSpec, ops: &[Operating], charge: &Shape, best: &mut [Best]) {
    let Mode::Isometric {
        stiffness_n_per_m: k_req,
        ..
    } = spec.mode
    else {
        return;
    };
    let (n_g, motion) = (spec.polytropic_index, spec.force_motion);
    let charge_finite = charge.length_m.is_finite();
    for (j, o) in ops.iter().enumerate() {
        // The judged quantities of this angle that do not depend on the pressure.
        let q0 = Judged {
            force_n: spec.mode.force_n(),
            pressure_pa: 0.0,
            limited_pressure_pa: 0.0,
            limited_length_m: o.limited_length_m,
            rest_length_m: charge.length_m,
            max_diameter_m: o.max_diameter_m,
            air_m3: 0.0,
            stroke_m: 0.0,
            stiffness_n_per_m: k_req,
            finite: true,
        };
        let angle_misses = misses_of(spec, &q0);
        let angle_finite =
            charge_finite && o.max_diameter_m.is_finite() && o.shape.length_m.is_finite();
        for (&p_c, b) in spec.grid.pressure_pa.iter().zip(best.iter_mut()) {
            let (p, root) = operating_pressure(o, p_c);
            let force = o.stencil.center().force_with_root(p, root, motion);
            let k = o
                .stencil
                .stiffness_with_root(p, root, n_g, Motion::Stretching);
            let air = free_air(charge.gas_volume_m3, charge.gas_volume_m3, p_c);
            let finite = angle_finite
                && force.is_finite()
                && air.is_finite()
                && k.is_finite()
                && p.is_finite();
            let q = Judged {
                force_n: force,
                limited_pressure_pa: p,
                stiffness_n_per_m: k,
                ..q0
            };
            let m = misses_of(spec, &q);
            let misses = Misses {
                length_m: angle_misses.length_m,
                diameter_m: angle_misses.diameter_m,
                ..m
            };
            let shortfall = shortfall_of(spec, &misses, finite);
            let kd = (k - k_req).abs();
            if j == 0 {
                // As the direct evaluation: from ±∞, through f64::min/max (NaN-ignoring).
                *b = Best {
                    angle: 0,
                    shortfall,
                    kd,
                    f_min: f64::INFINITY.min(force),
                    f_max: f64::NEG_INFINITY.max(force),
                };
            } else {
                b.f_min = b.f_min.min(force);
                b.f_max = b.f_max.max(force);
                if shortfall
                    .total_cmp(&b.shortfall)
                    .then(kd.total_cmp(&b.kd))
                    .is_lt()
                {
                    b.angle = j;
                    b.shortfall = shortfall;
                    b.kd = kd;
                }
            }
        }
    }
}

/// Each charge pressure's candidate at its chosen operating angle, built as the direct
/// evaluation builds it, offered to `sink`.
fn emit_isometric(
    spec: &DesignSpec,
    cell: u64,
    ops: &[Operating],
    charge: &Shape,
    best: &[Best],
    sink: &mut impl Sink,
) {
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let np = spec.grid.pressure_pa.len();
    let (n_g, motion) = (spec.polytropic_index, spec.force_motion);
    for (i, (&p_c, b)) in spec.grid.pressure_pa.iter().zip(best.iter()).enumerate() {
        let o = &ops[b.angle];
        let (p, root) = operating_pressure(o, p_c);
        let mut c = base(cell * np as u64 + i as u64, turns, d_o, ratio, p_c);
        c.rest_length_m = charge.length_m;
        c.operating_length_m = Some(o.shape.length_m);
        c.force_n = o.stencil.center().force_with_root(p, root, motion);
        c.stiffness_n_per_m = Some(
            o.stencil
                .stiffness_with_root(p, root, n_g, Motion::Stretching),
        );
        c.operating_pressure_pa = Some(p);
        c.max_diameter_m = o.max_diameter_m;
        c.air_m3 = free_air(charge.gas_volume_m3, charge.gas_volume_m3, p_c);
        finish(spec, &mut c);
        c.force_min_n = Some(b.f_min);
        c.force_max_n = Some(b.f_max);
        sink.candidate(&c, cell);
    }
}

/// The running best operating angle of one charge pressure.
#[derive(Clone, Copy, Debug, Default)]
struct Best {
    angle: usize,
    shortfall: f64,
    kd: f64,
    f_min: f64,
    f_max: f64,
}

thread_local! {
    /// The isometric loop's running bests, one per pressure, reused by every cell of a thread.
    static ISO: std::cell::RefCell<Vec<Best>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// For a concentric `full-stroke` candidate: the stroke over which it still delivers the required
/// force, m (used to tell a designer how close a miss came). `None` for other modes or criteria.
pub fn achievable_stroke(spec: &DesignSpec, c: &Candidate) -> Option<f64> {
    let (Criterion::FullStroke { rest_angle }, Mode::Concentric { force_n, .. }) =
        (spec.criterion, &spec.mode)
    else {
        return None;
    };
    let m = spec.family.build(c.turns, c.d_o_m, c.end_diameter_m).ok()?;
    let (_, hi) = geometry::frustum_angle_range(&m).ok()?;
    let rest = geometry::frustum_shape(&m, rest_angle).ok()?;
    let f = |t: f64| {
        geometry::frustum_shape(&m, t).map_or(f64::NAN, |s| {
            ForceBased::prepare(&m, s).force(c.pressure_pa, spec.force_motion) - force_n
        })
    };
    if f(rest_angle) <= 0.0 {
        return Some(0.0);
    }
    let end = if f(hi) >= 0.0 {
        hi
    } else {
        crate::model::roots::brent(f, rest_angle, hi, 1e-10).ok()?
    };
    Some(rest.length_m - geometry::frustum_shape(&m, end).ok()?.length_m)
}

//! The concentric fast path: a cell's stroke shapes once (the thesis's 20°/30°/40°, or the
//! full-stroke end angle by Newton on the family's table), then every pressure in blocks that
//! allocate nothing and admit only what a kept list wants. See [`eval`](super) for the criteria.

use super::{
    BOUND, Judged, air_numerator, base, finish, free_air, misses_of, other_margin, pessimism,
    relative, short_of,
};
use crate::model::Muscle;
use crate::model::bladder::Inflation;
use crate::model::force::{ForceBased, Motion};
use crate::model::geometry::{self, Angle, Frustum};
use crate::sweep::candidate::{Candidate, Misses};
use crate::sweep::plan::{EDGE_MARGIN, Plan};
use crate::sweep::rank::scores_of;
use crate::sweep::reference::Stroke;
use crate::sweep::{ParetoSearch, Sink};

/// The thesis criterion's shapes at 20°, 30° and 40° (`None`: an angle the muscle cannot take).
pub(super) fn thesis_stroke(plan: &Plan, m: &Muscle) -> Option<Stroke> {
    let f = Frustum::new(m);
    let [r, a, e] = &plan.angles.thesis;
    let (rest, mid, end) = (f.shape_at(r)?, f.shape_at(a)?, f.shape_at(e)?);
    let cos_end = f.end_angle().cos();
    // Inflated at rest: the stroke compresses the bladder from there (`Inflation`).
    let inflation = Inflation::with_modulus(m, rest.length_m, plan.bladder_modulus_pa);
    Some(Stroke {
        rest,
        end,
        judged: ForceBased::prepare_at_after(m, mid, a, cos_end, &inflation),
        at_rest: ForceBased::prepare_at(m, rest, r, cos_end),
        at_end: ForceBased::prepare_at_after(m, end, e, cos_end, &inflation),
        stroke_m: rest.length_m - end.length_m,
        judged_length_m: mid.length_m,
        band_end_length_m: end.length_m,
    })
}

/// The full-stroke criterion's shapes: rest at `rest_angle`, end where the muscle is `stroke_m`
/// shorter, or at the shortest reachable length if it cannot be (as in the direct evaluation).
/// `None` leaves the cell to the direct evaluation.
pub(super) fn full_stroke(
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
    let inflation = Inflation::with_modulus(m, rest.length_m, plan.bladder_modulus_pa);
    let at_end = ForceBased::prepare_at_after(m, end, &Angle::new(end_angle), cos_end, &inflation);
    Some(Stroke {
        rest,
        end,
        judged: at_end,
        at_rest: ForceBased::prepare_at(m, rest, rest_at, cos_end),
        at_end,
        stroke_m: rest.length_m - end.length_m,
        judged_length_m: end.length_m,
        band_end_length_m: end.length_m,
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
pub(super) fn concentric(plan: &Plan, cell: u64, m: &Muscle, s: &Stroke, sink: &mut impl Sink) {
    let spec = plan.spec();
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let np = spec.grid.pressure_pa.len() as u64;
    let motion = spec.force_motion;
    let f_req = spec.mode.force_n();
    let rest_m = s.rest.length_m;
    let end_m = s.end.length_m;
    // The band's pessimistic side (1 and 0 without a confidence: judged as before).
    let ly = m.braid.fibre_length_m;
    let confident = spec.confidence.is_some();
    let (force_factor, stroke_cut) =
        pessimism(spec, s.judged_length_m / ly, s.band_end_length_m / ly);
    let stroke = s.stroke_m;
    let judged_stroke = stroke - stroke_cut;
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
        stroke_m: judged_stroke,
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
        if confident {
            c.force_lo_n = Some(force_n * force_factor);
            c.stroke_lo_m = Some(judged_stroke);
        }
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
        force_factor,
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
    /// e^(−z σ_F) of the confidence band (1 without one): the judged force is the central one
    /// times this.
    force_factor: f64,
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
        force_factor,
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
            let judged = force_n * force_factor;
            let force_miss = short_of(f_req, judged);
            let force_margin = (judged - f_req) / f_req;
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
                &crate::sweep::Block {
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

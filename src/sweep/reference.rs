//! The direct evaluation of a cell, as the sweep did it before the fast path of [`eval`]: the
//! reachable range scanned and the end angle found by Brent's method in every full-stroke cell,
//! [`stiffness_full`] (with its own range scan) at every operating angle and pressure of an
//! isometric cell.
//!
//! It stays for two reasons: the fast path hands it the rare cells it does not cover (a geometry
//! error, whose message it must reproduce; an operating or rest angle at the edge of the reachable
//! range; a family whose range could not be found once), and the tests compare the fast path with
//! it, candidate by candidate ([`run`]).
//!
//! [`eval`]: super::eval

use super::candidate::Candidate;
use super::eval::{base, finish, free_air, pessimism};
use super::{Shard, SweepState};
use crate::model::bladder::Inflation;
use crate::model::force::{ForceBased, Motion, Prepared};
use crate::model::geometry::{self, Shape};
use crate::model::stiffness::stiffness_full_after;
use crate::model::thesis::{ChargeLaw, sealed_pressure_pa};
use crate::model::{GaugePressure, ModelError, Muscle};
use crate::spec::{CHARGE_ANGLE, Criterion, DesignSpec, Mode, Physics, THESIS_ANGLES};

/// The shapes and prepared forces of one concentric cell.
pub(crate) struct Stroke {
    pub rest: Shape,
    pub end: Shape,
    pub judged: Prepared,
    pub at_rest: Prepared,
    pub at_end: Prepared,
    pub stroke_m: f64,
    /// Length of the shape the force is judged at, m (30° for the thesis criterion, the end of
    /// the stroke for full-stroke): its state sets the force band.
    pub judged_length_m: f64,
    /// Length of the end state the stroke band is taken at, m: the end of the stroke, or with a
    /// confidence under the full-stroke criterion the end of the required stroke (the judged end
    /// then lies the band's width further).
    pub band_end_length_m: f64,
}

fn concentric_shapes(spec: &DesignSpec, m: &Muscle) -> Result<Stroke, ModelError> {
    match (spec.criterion, &spec.mode) {
        (Criterion::Thesis, _) => {
            let (r, f, e) = THESIS_ANGLES;
            let rest = geometry::frustum_shape(m, r)?;
            let mid = geometry::frustum_shape(m, f)?;
            let end = geometry::frustum_shape(m, e)?;
            let inflation = Inflation::new(m, rest.length_m);
            Ok(Stroke {
                rest,
                end,
                judged: ForceBased::prepare_after(m, mid, &inflation),
                at_rest: ForceBased::prepare(m, rest),
                at_end: ForceBased::prepare_after(m, end, &inflation),
                stroke_m: rest.length_m - end.length_m,
                judged_length_m: mid.length_m,
                band_end_length_m: end.length_m,
            })
        }
        (Criterion::FullStroke { rest_angle }, Mode::Concentric { stroke_m, .. }) => {
            let required = full_stroke_shapes(m, rest_angle, *stroke_m)?;
            if spec.confidence.is_none() {
                return Ok(required);
            }
            // Confident: the judged end lies the stroke band's width beyond the required end.
            let ly = m.braid.fibre_length_m;
            let (_, w) = pessimism(spec, 0.0, required.end.length_m / ly);
            let mut s = full_stroke_shapes(m, rest_angle, stroke_m + w)?;
            s.band_end_length_m = required.end.length_m;
            Ok(s)
        }
        (Criterion::FullStroke { .. }, Mode::Isometric { .. }) => {
            unreachable!("isometric cells use eval_isometric")
        }
    }
}

/// The full-stroke shapes: rest at `rest_angle`, end `stroke_m` shorter (or at the shortest
/// reachable length).
fn full_stroke_shapes(m: &Muscle, rest_angle: f64, stroke_m: f64) -> Result<Stroke, ModelError> {
    let rest = geometry::frustum_shape(m, rest_angle)?;
    let range = geometry::frustum_angle_range(m)?;
    let shortest = geometry::frustum_shape(m, range.1)?.length_m;
    let target = rest.length_m - stroke_m;
    // A stroke longer than the braid can give ends at the shortest reachable length.
    let end_angle = if target <= shortest {
        range.1
    } else {
        geometry::frustum_angle_at_length_within(m, target, range)?
    };
    let end = geometry::frustum_shape(m, end_angle)?;
    let at_end = ForceBased::prepare_after(m, end, &Inflation::new(m, rest.length_m));
    Ok(Stroke {
        rest,
        end,
        judged: at_end,
        at_rest: ForceBased::prepare(m, rest),
        at_end,
        stroke_m: rest.length_m - end.length_m,
        judged_length_m: end.length_m,
        band_end_length_m: end.length_m,
    })
}

/// Evaluate every pressure of cell `cell`; `sink` receives each candidate. An `Err` means the
/// cell's geometry is impossible (every candidate of it is invalid), with the reason.
pub fn eval_cell(
    spec: &DesignSpec,
    cell: u64,
    sink: &mut impl FnMut(&Candidate),
) -> Result<(), ModelError> {
    if spec.physics == Physics::Thesis {
        return super::thesis::eval_cell(spec, cell, sink);
    }
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let m = spec.family.build(turns, d_o, ratio * d_o)?;
    let np = spec.grid.pressure_pa.len() as u64;
    match spec.mode {
        Mode::Concentric { .. } => {
            let s = concentric_shapes(spec, &m)?;
            let motion = spec.force_motion;
            for (i, &p) in spec.grid.pressure_pa.iter().enumerate() {
                let mut c = base(cell * np + i as u64, turns, d_o, ratio, p);
                c.rest_length_m = s.rest.length_m;
                c.contracted_length_m = Some(s.end.length_m);
                c.stroke_m = Some(s.stroke_m);
                c.force_n = s.judged.force(p, motion);
                if spec.confidence.is_some() {
                    let ly = m.braid.fibre_length_m;
                    let (k, w) = pessimism(spec, s.judged_length_m / ly, s.band_end_length_m / ly);
                    c.force_lo_n = Some(c.force_n * k);
                    c.stroke_lo_m = Some(s.stroke_m - w);
                }
                c.force_max_n = Some(s.at_rest.force(p, motion));
                c.force_min_n = Some(s.at_end.force(p, motion));
                c.max_diameter_m = s.end.diameter_m.max(s.rest.diameter_m) + m.braid.thickness_m;
                c.air_m3 = free_air(s.rest.gas_volume_m3, s.end.gas_volume_m3, p);
                finish(spec, &mut c);
                sink(&c);
            }
        }
        Mode::Isometric { .. } => eval_isometric(spec, &m, cell, sink)?,
    }
    Ok(())
}

fn eval_isometric(
    spec: &DesignSpec,
    m: &Muscle,
    cell: u64,
    sink: &mut impl FnMut(&Candidate),
) -> Result<(), ModelError> {
    let n_g = spec.polytropic_index;
    let modulus = m.bladder.law.neo_hookean_modulus_pa();
    isometric_cell(spec, m, cell, sink, |charge, s, p_c| {
        let p = sealed_pressure_pa(m, charge, s, p_c, n_g, ChargeLaw::AbsoluteFrustum);
        // Charged at 35° and moved to the operating length sealed: the bladder compressed from
        // the charge length (`Inflation`).
        let inflation = Inflation::with_modulus(m, charge.length_m, modulus);
        let f = ForceBased::prepare_after(m, *s, &inflation).force(p, spec.force_motion);
        let k = stiffness_full_after(
            m,
            s.theta,
            GaugePressure(p),
            n_g,
            Motion::Stretching,
            &inflation,
        )?;
        Ok((p, f, k))
    })
}

/// An isometric cell, charged at 35° and sealed, with `point(charge, shape, charge pressure)`
/// giving (gauge pressure in Pa, force in N, stiffness in N/m) at each operating shape: every
/// charge pressure's best operating length (by [`keep_better_operating`]) goes to `sink`, with
/// the force range over the operating lengths. Shared by this direct evaluation and the
/// thesis's printed physics ([`super::thesis`]).
pub(crate) fn isometric_cell(
    spec: &DesignSpec,
    m: &Muscle,
    cell: u64,
    sink: &mut impl FnMut(&Candidate),
    point: impl Fn(&Shape, &Shape, f64) -> Result<(f64, f64, f64), ModelError>,
) -> Result<(), ModelError> {
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let np = spec.grid.pressure_pa.len() as u64;
    let charge = geometry::frustum_shape(m, CHARGE_ANGLE)?;
    let shapes: Vec<Shape> = spec
        .grid
        .operating_angle
        .iter()
        .map(|&t| geometry::frustum_shape(m, t))
        .collect::<Result<_, _>>()?;
    for (i, &p_c) in spec.grid.pressure_pa.iter().enumerate() {
        let mut best: Option<Candidate> = None;
        let mut f_min = f64::INFINITY;
        let mut f_max = f64::NEG_INFINITY;
        for s in &shapes {
            let (p, f, k) = point(&charge, s, p_c)?;
            f_min = f_min.min(f);
            f_max = f_max.max(f);
            let mut c = base(cell * np + i as u64, turns, d_o, ratio, p_c);
            c.rest_length_m = charge.length_m;
            c.operating_length_m = Some(s.length_m);
            c.force_n = f;
            c.stiffness_n_per_m = Some(k);
            c.operating_pressure_pa = Some(p);
            c.max_diameter_m = s.diameter_m.max(charge.diameter_m) + m.braid.thickness_m;
            c.air_m3 = free_air(charge.gas_volume_m3, charge.gas_volume_m3, p_c);
            finish(spec, &mut c);
            keep_better_operating(spec, c, &mut best);
        }
        if let Some(mut c) = best {
            c.force_min_n = Some(f_min);
            c.force_max_n = Some(f_max);
            sink(&c);
        }
    }
    Ok(())
}

/// Keep `c` in `best` if it is the better operating length of an isometric candidate: feasible
/// first, then the stiffness nearest the requirement.
fn keep_better_operating(spec: &DesignSpec, c: Candidate, best: &mut Option<Candidate>) {
    let key = |c: &Candidate| {
        let kd = match spec.mode {
            Mode::Isometric {
                stiffness_n_per_m, ..
            } => (c.stiffness_n_per_m.unwrap_or(0.0) - stiffness_n_per_m).abs(),
            Mode::Concentric { .. } => 0.0,
        };
        (c.shortfall, kd)
    };
    let better = best.as_ref().is_none_or(|b| {
        let (a, b) = (key(&c), key(b));
        a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)).is_lt()
    });
    if better {
        *best = Some(c);
    }
}

/// The whole sweep of `shard` by the direct evaluation, one cell after another on one thread:
/// the oracle the fast path is compared with.
pub fn run(spec: &DesignSpec, shard: Shard) -> SweepState {
    let keep = spec.top.max(spec.speed.as_ref().map_or(0, |s| s.shortlist));
    let np = spec.grid.pressure_pa.len() as u64;
    let mut st = SweepState::new(keep);
    for cell in super::shard_cells(spec, shard) {
        if let Err(e) = eval_cell(spec, cell, &mut |c| st.offer(c, cell)) {
            st.invalid += np;
            if st.invalid_reason.is_none() {
                let (n, d_o, ratio) = spec.grid.cell(cell);
                let why = format!(
                    "n = {n}, D_o = {:.3} cm, d/D_o = {ratio:.3}: {e}",
                    d_o * 100.0
                );
                st.invalid_reason = Some((cell, why));
            }
        }
    }
    st
}

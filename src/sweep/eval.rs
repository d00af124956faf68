//! Evaluating one geometry cell (n, D_o, d/D_o) at every pressure of the grid.
//!
//! Geometry does not depend on the pressure, so each cell computes its shapes and the
//! pressure-independent part of the force once ([`ForceBased::prepare`]) and then runs a loop
//! over pressures that allocates nothing.
//!
//! - Concentric, `thesis` criterion (6.1): stroke L(20°) − L(40°) from the frustum model, force at
//!   30°, force range over 20°…40°; air per stroke from the gas volumes at 20° (deflated) and 40°.
//! - Concentric, `full-stroke`: from the rest angle the muscle must shorten by the required stroke;
//!   force falls as it shortens, so the force at the end of the stroke is the one judged.
//! - Isometric (6.2): charged at 35° to the swept pressure and sealed; at each operating angle the
//!   gas follows P_abs V^n_g = const, and the force and the stiffness (dF/dL at constant mass,
//!   along an eccentric stretch) are evaluated there. The operating length whose stiffness is
//!   nearest the requirement among those that meet everything is reported.

use super::candidate::{Candidate, Misses};
use super::rank::score;
use crate::model::force::{ForceBased, Motion, Prepared};
use crate::model::geometry::{self, Shape};
use crate::model::stiffness::stiffness_full;
use crate::model::{ATMOSPHERE_PA, GaugePressure, ModelError, Muscle};
use crate::spec::{CHARGE_ANGLE, Criterion, DesignSpec, Mode, THESIS_ANGLES};

/// Free air (m³ at atmospheric pressure) to take a muscle from `v0` at atmospheric pressure to
/// `v1` at gauge pressure `p_pa`.
fn free_air(v0: f64, v1: f64, p_pa: f64) -> f64 {
    ((p_pa + ATMOSPHERE_PA) * v1 - ATMOSPHERE_PA * v0) / ATMOSPHERE_PA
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

/// Fill in misses, shortfall, margins and score. A candidate whose judged quantities are not all
/// finite gets an infinite shortfall (it is never feasible); the sweep counts it as invalid.
pub fn finish(spec: &DesignSpec, c: &mut Candidate) {
    let lim = &spec.limits;
    let f_req = spec.mode.force_n();
    let mut m = Misses {
        force_n: short_of(f_req, c.force_n),
        pressure_pa: over(
            c.operating_pressure_pa.unwrap_or(c.pressure_pa),
            lim.max_pressure_pa,
        ),
        length_m: over(
            c.rest_length_m.max(c.operating_length_m.unwrap_or(0.0)),
            lim.max_length_m,
        ),
        diameter_m: over(c.max_diameter_m, lim.max_diameter_m),
        ..Misses::default()
    };
    c.force_margin = (c.force_n - f_req) / f_req;
    let mut rel = [
        m.force_n / f_req,
        m.pressure_pa / lim.max_pressure_pa,
        m.length_m / lim.max_length_m,
        m.diameter_m / lim.max_diameter_m,
        0.0,
    ];
    match spec.mode {
        Mode::Concentric { stroke_m, .. } => {
            let s = c.stroke_m.unwrap_or(0.0);
            m.stroke_m = short_of(stroke_m, s);
            rel[4] = m.stroke_m / stroke_m;
            c.margin = c.force_margin.min((s - stroke_m) / stroke_m);
        }
        Mode::Isometric {
            stiffness_n_per_m: k,
            tolerance,
            ..
        } => {
            let dev = (c.stiffness_n_per_m.unwrap_or(0.0) - k).abs();
            let d = dev - tolerance * k;
            m.stiffness_n_per_m = if d <= REL_TOL * k { 0.0 } else { d };
            rel[4] = m.stiffness_n_per_m / k;
            c.margin = c.force_margin.min((tolerance * k - dev) / k);
        }
    }
    c.misses = m;
    c.shortfall = if c.judged_finite() {
        rel.iter().copied().fold(0.0, f64::max)
    } else {
        f64::INFINITY
    };
    c.score = score(c, &spec.objective);
}

/// A candidate with the cell's design variables and placeholders for the rest.
fn base(index: u64, turns: f64, d_o: f64, ratio: f64, p: f64) -> Candidate {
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

struct Stroke {
    rest: Shape,
    end: Shape,
    judged: Prepared,
    at_rest: Prepared,
    at_end: Prepared,
    stroke_m: f64,
}

fn concentric_shapes(spec: &DesignSpec, m: &Muscle) -> Result<Stroke, ModelError> {
    match (spec.criterion, &spec.mode) {
        (Criterion::Thesis, _) => {
            let (r, f, e) = THESIS_ANGLES;
            let rest = geometry::frustum_shape(m, r)?;
            let mid = geometry::frustum_shape(m, f)?;
            let end = geometry::frustum_shape(m, e)?;
            Ok(Stroke {
                rest,
                end,
                judged: ForceBased::prepare(m, mid),
                at_rest: ForceBased::prepare(m, rest),
                at_end: ForceBased::prepare(m, end),
                stroke_m: rest.length_m - end.length_m,
            })
        }
        (Criterion::FullStroke { rest_angle }, Mode::Concentric { stroke_m, .. }) => {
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
            let at_end = ForceBased::prepare(m, end);
            Ok(Stroke {
                rest,
                end,
                judged: at_end,
                at_rest: ForceBased::prepare(m, rest),
                at_end,
                stroke_m: rest.length_m - end.length_m,
            })
        }
        (Criterion::FullStroke { .. }, Mode::Isometric { .. }) => {
            unreachable!("isometric cells use eval_isometric")
        }
    }
}

/// Evaluate every pressure of cell `cell`; `sink` receives each candidate. An `Err` means the
/// cell's geometry is impossible (every candidate of it is invalid), with the reason.
pub fn eval_cell(
    spec: &DesignSpec,
    cell: u64,
    sink: &mut impl FnMut(&Candidate),
) -> Result<(), ModelError> {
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
    let (turns, d_o, ratio) = spec.grid.cell(cell);
    let np = spec.grid.pressure_pa.len() as u64;
    let charge = geometry::frustum_shape(m, CHARGE_ANGLE)?;
    let shapes: Vec<Shape> = spec
        .grid
        .operating_angle
        .iter()
        .map(|&t| geometry::frustum_shape(m, t))
        .collect::<Result<_, _>>()?;
    let n_g = spec.polytropic_index;
    for (i, &p_c) in spec.grid.pressure_pa.iter().enumerate() {
        let mut best: Option<Candidate> = None;
        let mut f_min = f64::INFINITY;
        let mut f_max = f64::NEG_INFINITY;
        for s in &shapes {
            let p_abs = (p_c + ATMOSPHERE_PA) * (charge.gas_volume_m3 / s.gas_volume_m3).powf(n_g);
            let p = (p_abs - ATMOSPHERE_PA).max(0.0);
            let f = ForceBased::prepare(m, *s).force(p, spec.force_motion);
            f_min = f_min.min(f);
            f_max = f_max.max(f);
            let k = stiffness_full(m, s.theta, GaugePressure(p), n_g, Motion::Stretching)?;
            let mut c = base(cell * np + i as u64, turns, d_o, ratio, p_c);
            c.rest_length_m = charge.length_m;
            c.operating_length_m = Some(s.length_m);
            c.force_n = f;
            c.stiffness_n_per_m = Some(k);
            c.operating_pressure_pa = Some(p);
            c.max_diameter_m = s.diameter_m.max(charge.diameter_m) + m.braid.thickness_m;
            c.air_m3 = free_air(charge.gas_volume_m3, charge.gas_volume_m3, p_c);
            finish(spec, &mut c);
            // Among operating lengths: feasible first, then stiffness nearest the requirement.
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
                best = Some(c);
            }
        }
        if let Some(mut c) = best {
            c.force_min_n = Some(f_min);
            c.force_max_n = Some(f_max);
            sink(&c);
        }
    }
    Ok(())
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

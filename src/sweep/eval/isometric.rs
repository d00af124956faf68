//! The isometric fast path: each operating angle's shape, stencil and gas compression once per
//! cell, then every charge pressure, keeping per pressure the operating length whose stiffness
//! is nearest the requirement (6.2). See [`eval`](super) for the criterion.

use super::{Judged, base, finish, free_air, misses_of, shortfall_of};
use crate::model::bladder::Inflation;
use crate::model::force::{ForceBased, Motion};
use crate::model::geometry::{Frustum, Shape};
use crate::model::stiffness::{Stencil, stencil_step};
use crate::model::{ATMOSPHERE_PA, Muscle};
use crate::spec::{DesignSpec, Mode};
use crate::sweep::Sink;
use crate::sweep::candidate::Misses;
use crate::sweep::plan::{EDGE_MARGIN, Family, Plan, STENCIL_STEP};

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
pub(super) fn isometric(plan: &Plan, cell: u64, m: &Muscle, sink: &mut impl Sink) -> bool {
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
    // Charged at 35° and moved to each operating length sealed: the bladder is compressed from
    // the charge length (`Inflation`), in the force and its stencil alike.
    let inflation = Inflation::with_modulus(m, charge.length_m, plan.bladder_modulus_pa);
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
        let prepare = |s, a| ForceBased::prepare_at_after(m, s, a, cos_end, &inflation);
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

//! What the chart kinds compute alike: the candidates a chart is drawn for, the physics several
//! charts evaluate (force at an angle, sealed pressure), axis values and curve clean-up, round
//! axis ranges, and number formatting for labels.
//!
//! None of it draws anything: it is the data side every chart kind file (`concentric.rs`,
//! `candidate.rs`, …) shares, kept apart from the drawing machinery so a kind's data can be read
//! without the plotters code. `mod.rs` re-exports it, so the kind files reach it as `super::…`.

use crate::model::bladder::Inflation;
use crate::model::force::{ForceBased, Motion};
use crate::model::geometry::{self, Shape};
use crate::model::stiffness::{stiffness_cylindrical_thesis_gauge, stiffness_full_after};
use crate::model::thesis::{ChargeLaw, printed_force, sealed_pressure_pa};
use crate::model::{GaugePressure, ModelError, Muscle};
use crate::spec::{CHARGE_ANGLE, Physics};
use crate::sweep::{Candidate, SweepState};
use std::ops::Range;

/// The candidate the single-candidate charts are drawn for: the best ranked, else the nearest
/// miss. The flag is true for a miss.
pub(crate) fn chosen(state: &SweepState) -> Option<(&Candidate, bool)> {
    state
        .top
        .items
        .first()
        .map(|c| (c, false))
        .or_else(|| state.misses.items.first().map(|c| (c, true)))
}

/// Up to `k` of the best candidates with distinct (n, pressure) and D_o at least `spacing` m
/// apart (so their lines on a chart stay apart), with their 1-based rank; the nearest miss
/// (rank 0) when nothing is feasible.
pub(crate) fn marked_candidates(
    state: &SweepState,
    k: usize,
    spacing: f64,
) -> Vec<(usize, Candidate)> {
    let mut out: Vec<(usize, Candidate)> = Vec::new();
    for (i, c) in state.top.items.iter().enumerate() {
        if out.len() == k {
            break;
        }
        let dup = out.iter().any(|(_, o)| {
            (o.turns == c.turns && (o.pressure_pa - c.pressure_pa).abs() < 1e-6 * c.pressure_pa)
                || (o.d_o_m - c.d_o_m).abs() < spacing
        });
        if !dup {
            out.push((i + 1, c.clone()));
        }
    }
    if out.is_empty()
        && let Some(c) = state.misses.items.first()
    {
        out.push((0, c.clone()));
    }
    out
}

/// "#1" or "nearest miss".
pub(crate) fn rank_name(rank: usize) -> String {
    if rank == 0 {
        "nearest miss".into()
    } else {
        format!("#{rank}")
    }
}

/// Up to about `max` values of a sorted axis, evenly strided, always with the first and last.
pub(crate) fn pick_values(values: &[f64], max: usize) -> Vec<f64> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-300));
    if v.len() <= max || max < 2 {
        return v;
    }
    let stride = (v.len() - 1).div_ceil(max - 1);
    let mut out: Vec<f64> = v.iter().copied().step_by(stride).collect();
    let last = *v.last().expect("non-empty");
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

/// Insert `x` into sorted `v` unless a value within 1e-9 relative is already there.
pub(crate) fn with_value(mut v: Vec<f64>, x: f64) -> Vec<f64> {
    if !v.iter().any(|y| (y - x).abs() <= 1e-9 * x.abs().max(1e-12)) {
        v.push(x);
        v.sort_by(f64::total_cmp);
    }
    v
}

/// The grid value nearest `target`.
pub(crate) fn nearest(values: &[f64], target: f64) -> f64 {
    values
        .iter()
        .copied()
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(target)
}

/// The force a chart draws at shape `s` and gauge pressure `p_pa` (Pa), N, in the spec's
/// `physics`: the validated force-based model with `motion`'s friction, of a muscle inflated as
/// `inflation` says (a concentric stroke from its rest, [`Inflation`]) or, with `None`, where it
/// is held; or the thesis's printed (5-16) (`physics = "thesis"`, its friction always lowering
/// the force), as the sweep judges the candidates.
pub(crate) fn force_of(
    m: &Muscle,
    s: Shape,
    p_pa: f64,
    motion: Motion,
    physics: Physics,
    inflation: Option<&Inflation>,
) -> f64 {
    match (physics, inflation) {
        (Physics::Thesis, _) => printed_force(m, &s, p_pa).force_n,
        (Physics::Validated, Some(i)) => ForceBased::prepare_after(m, s, i).force(p_pa, motion),
        (Physics::Validated, None) => ForceBased::prepare(m, s).force(p_pa, motion),
    }
}

/// The model a chart's curves are drawn with, as its subtitle names it.
pub(crate) fn model_name(physics: Physics) -> &'static str {
    match physics {
        Physics::Validated => "Force-based model",
        Physics::Thesis => "The thesis's printed equations (physics = \"thesis\")",
    }
}

/// [`force_of`] at braid angle `theta` (rad) of a muscle inflated at braid angle `inflated_at`
/// (rad), or where it is held with `None`; `None` where the geometry cannot take the angle or
/// the force is not finite.
pub(crate) fn force_at(
    m: &Muscle,
    theta: f64,
    p_pa: f64,
    motion: Motion,
    inflated_at: Option<f64>,
    physics: Physics,
) -> Option<f64> {
    let s = geometry::frustum_shape(m, theta).ok()?;
    let inflation = match inflated_at {
        Some(rest) => Some(Inflation::new(
            m,
            geometry::frustum_shape(m, rest).ok()?.length_m,
        )),
        None => None,
    };
    let f = force_of(m, s, p_pa, motion, physics, inflation.as_ref());
    f.is_finite().then_some(f)
}

/// A muscle charged to a gauge pressure at 35° and sealed, as the isometric sweep judges it in
/// the spec's physics: validated, P_abs V^n_g = const on the frustum's gas volume with the
/// bladder compressed from the charge length ([`Inflation`]); printed (`physics = "thesis"`),
/// the gauge-pressure law on the cylinder's volume, (5-16) and (5-45) with gauge pressure
/// ([`crate::sweep::thesis`]).
pub(crate) struct Sealed<'a> {
    m: &'a Muscle,
    charge: Shape,
    charge_pa: f64,
    n_g: f64,
    motion: Motion,
    physics: Physics,
    inflation: Inflation,
}

impl<'a> Sealed<'a> {
    /// Muscle `m` charged to `charge_pa` (gauge, Pa) at 35° with polytropic index `n_g`.
    pub(crate) fn new(
        m: &'a Muscle,
        charge_pa: f64,
        n_g: f64,
        motion: Motion,
        physics: Physics,
    ) -> Result<Sealed<'a>, ModelError> {
        let charge = geometry::frustum_shape(m, CHARGE_ANGLE)?;
        Ok(Sealed {
            m,
            charge,
            charge_pa,
            n_g,
            motion,
            physics,
            inflation: Inflation::new(m, charge.length_m),
        })
    }

    /// Gauge pressure (Pa) and force (N) at shape `s`.
    pub(crate) fn at(&self, s: Shape) -> (f64, f64) {
        let law = match self.physics {
            Physics::Validated => ChargeLaw::AbsoluteFrustum,
            Physics::Thesis => ChargeLaw::GaugeCylinder,
        };
        let p = sealed_pressure_pa(self.m, &self.charge, &s, self.charge_pa, self.n_g, law);
        let inflation = Some(&self.inflation);
        (
            p,
            force_of(self.m, s, p, self.motion, self.physics, inflation),
        )
    }

    /// Stiffness (N/m) at shape `s` and its gauge pressure `p_pa` along an eccentric stretch.
    pub(crate) fn stiffness(&self, s: Shape, p_pa: f64) -> Option<f64> {
        let p = GaugePressure(p_pa);
        match self.physics {
            Physics::Validated => stiffness_full_after(
                self.m,
                s.theta,
                p,
                self.n_g,
                Motion::Stretching,
                &self.inflation,
            )
            .ok(),
            Physics::Thesis => {
                stiffness_cylindrical_thesis_gauge(self.m, s.theta, p, self.n_g).ok()
            }
        }
    }
}

/// `n` evenly spaced values from `a` to `b`.
pub(crate) fn linspace(a: f64, b: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| {
        if n < 2 {
            a
        } else {
            a + (b - a) * i as f64 / (n - 1) as f64
        }
    })
}

/// The longest run of consecutive `Some` points (a curve is drawn as one polyline).
pub(crate) fn longest_run(points: impl IntoIterator<Item = Option<(f64, f64)>>) -> Vec<(f64, f64)> {
    let mut best = Vec::new();
    let mut cur = Vec::new();
    for p in points {
        match p {
            Some(p) if p.0.is_finite() && p.1.is_finite() => cur.push(p),
            _ => {
                if cur.len() > best.len() {
                    best = std::mem::take(&mut cur);
                } else {
                    cur.clear();
                }
            }
        }
    }
    if cur.len() > best.len() { cur } else { best }
}

/// Cut a curve where `f(point)` first drops below zero (the crossing interpolated); points after
/// it are dropped. Used to end force curves where the muscle stops pulling.
pub(crate) fn until_negative(
    points: Vec<(f64, f64)>,
    value: impl Fn(&(f64, f64)) -> f64,
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(points.len());
    for p in points {
        let v = value(&p);
        if v < 0.0 {
            if let Some(&q) = out.last() {
                let vq = value(&q);
                let t = vq / (vq - v);
                out.push((q.0 + t * (p.0 - q.0), q.1 + t * (p.1 - q.1)));
            }
            break;
        }
        out.push(p);
    }
    out
}

/// The longest stretch of a curve with y ≤ `max`, entering and leaving at y = `max`
/// (interpolated), so a curve that shoots up does not set the axis range.
pub(crate) fn clip_y(points: &[(f64, f64)], max: f64) -> Vec<(f64, f64)> {
    let cross = |p: (f64, f64), q: (f64, f64)| {
        let t = (max - p.1) / (q.1 - p.1);
        (p.0 + t * (q.0 - p.0), max)
    };
    let mut best: Vec<(f64, f64)> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for (i, &p) in points.iter().enumerate() {
        if p.1 <= max {
            if cur.is_empty() && i > 0 {
                cur.push(cross(points[i - 1], p));
            }
            cur.push(p);
        } else if !cur.is_empty() {
            cur.push(cross(points[i - 1], p));
            if cur.len() > best.len() {
                best = std::mem::take(&mut cur);
            }
            cur.clear();
        }
    }
    if cur.len() > best.len() { cur } else { best }
}

/// A round upper axis limit above `v` (with ~4 % headroom).
pub(crate) fn nice_max(v: f64) -> f64 {
    if !(v.is_finite() && v > 0.0) {
        return 1.0;
    }
    let v = v * 1.04;
    let step = nice_step(v / 8.0);
    (v / step).ceil() * step
}

/// A round axis range around [lo, hi] with a little headroom (for axes that do not start at 0).
pub(crate) fn nice_range(lo: f64, hi: f64) -> Range<f64> {
    let span = (hi - lo).abs().max(1e-9 * hi.abs()).max(1e-12);
    let step = nice_step(span / 10.0);
    let a = ((lo - 0.02 * span) / step).floor() * step;
    let b = ((hi + 0.03 * span) / step).ceil() * step;
    a..b
}

fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let n = if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 2.5 {
        2.5
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    n * p
}

/// A value in cm with two decimals, e.g. "1.45".
pub(crate) fn cm(x_m: f64) -> String {
    format!("{:.2}", x_m * 100.0)
}

/// A pressure in kPa without needless decimals, e.g. "200" or "212.5".
pub(crate) fn kpa(p_pa: f64) -> String {
    trim(p_pa / 1e3, 1)
}

/// `x` with at most `decimals` decimals, trailing zeros dropped.
pub(crate) fn trim(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { "0".into() } else { s }
}

/// "n = 3" with fractional turns shown.
pub(crate) fn turns(n: f64) -> String {
    format!("n = {}", trim(n, 2))
}

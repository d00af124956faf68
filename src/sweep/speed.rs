//! The speed requirement: simulate the statically best candidates on their valves.
//!
//! The static sweep cannot tell how fast a muscle moves; the dynamic model can, at a few
//! milliseconds per candidate. The short-list (the best `speed.shortlist` candidates by the static
//! ranking) is simulated in parallel: each candidate lifts the required force as a hanging mass
//! (F / g) from its rest length, inflated from its operating pressure (or the spec's supply)
//! through the spec's valve. Candidates that miss the speed are dropped from the ranking and
//! reported; the order of the others is kept.

use super::Candidate;
use crate::model::GRAVITY;
use crate::model::dynamics::{Phase, PhaseKind, simulate};
use crate::spec::{DesignSpec, Mode};
use rayon::prelude::*;

/// A short-listed candidate that missed the speed requirement, and why.
#[derive(Clone, Debug)]
pub struct SpeedMiss {
    /// The candidate, with its simulated figures.
    pub candidate: Candidate,
    /// What it missed.
    pub reason: String,
}

/// The outcome of the speed check.
#[derive(Clone, Debug, Default)]
pub struct SpeedOutcome {
    /// Ranked candidates that pass (static order kept), with simulated figures.
    pub ranked: Vec<Candidate>,
    /// Short-listed candidates that failed.
    pub misses: Vec<SpeedMiss>,
    /// How many were simulated.
    pub simulated: usize,
}

fn check(spec: &DesignSpec, c: &Candidate) -> (Candidate, Option<String>) {
    let (Some(sp), Mode::Concentric { force_n, stroke_m }) = (&spec.speed, &spec.mode) else {
        return (c.clone(), None);
    };
    let mut out = c.clone();
    let m = match spec.family.build(c.turns, c.d_o_m, c.end_diameter_m) {
        Ok(m) => m,
        Err(e) => return (out, Some(e.to_string())),
    };
    let supply = sp.supply_pa.unwrap_or(c.pressure_pa);
    let duration = sp.max_stroke_time_s.map_or(10.0, |t| (3.0 * t).max(2.0));
    let schedule = vec![Phase {
        kind: PhaseKind::Inflate,
        duration_s: duration,
        opening: 1.0,
    }];
    let cfg = crate::simulate::config(
        supply,
        force_n / GRAVITY,
        sp.inlet_area_m2,
        sp.inlet_area_m2,
        sp.area_basis,
        schedule,
        1.3,
        c.rest_length_m,
        None,
    );
    let r = match simulate(&m, &cfg) {
        Ok(r) => r,
        Err(e) => return (out, Some(e.to_string())),
    };
    out.sim_velocity_m_s = Some(r.peak_velocity_m_s);
    out.sim_stroke_time_s = r
        .samples
        .iter()
        .find(|s| s.contraction_m >= *stroke_m)
        .map(|s| s.t_s);
    let mut why = Vec::new();
    if let Some(v) = sp.min_velocity_m_s
        && r.peak_velocity_m_s < v
    {
        why.push(format!(
            "peak velocity {:.2} cm/s below {:.2} cm/s",
            r.peak_velocity_m_s * 100.0,
            v * 100.0
        ));
    }
    if let Some(t) = sp.max_stroke_time_s {
        match out.sim_stroke_time_s {
            Some(s) if s <= t => {}
            Some(s) => why.push(format!("stroke takes {s:.2} s, more than {t:.2} s")),
            None => why.push(format!(
                "does not complete the {:.2} cm stroke within {duration:.1} s",
                stroke_m * 100.0
            )),
        }
    }
    (out, (!why.is_empty()).then(|| why.join("; ")))
}

/// Apply the speed requirement to `top` (the static ranking), returning at most `spec.top`.
pub fn apply(spec: &DesignSpec, top: &[Candidate]) -> SpeedOutcome {
    let Some(sp) = &spec.speed else {
        return SpeedOutcome {
            ranked: top.iter().take(spec.top).cloned().collect(),
            ..SpeedOutcome::default()
        };
    };
    let n = sp.shortlist.min(top.len());
    let checked: Vec<(Candidate, Option<String>)> =
        top[..n].par_iter().map(|c| check(spec, c)).collect();
    let mut out = SpeedOutcome {
        simulated: n,
        ..SpeedOutcome::default()
    };
    for (c, why) in checked {
        match why {
            None => out.ranked.push(c),
            Some(reason) => out.misses.push(SpeedMiss {
                candidate: c,
                reason,
            }),
        }
    }
    out.ranked.truncate(spec.top);
    out
}

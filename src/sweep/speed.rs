//! The speed requirement: simulate the statically best candidates on their valves.
//!
//! The static sweep cannot tell how fast a muscle moves; the dynamic model can, at a few
//! milliseconds per candidate. The statically best candidates are simulated in parallel batches
//! ([`search`]), starting with the short-list (`speed.shortlist`) and going on down the static
//! ranking until `top` candidates pass: the statically best designs are often the slowest (low
//! pressure, small diameter), so judging only the first short-list would report "nothing is fast
//! enough" while fast designs sit further down. Each candidate lifts the required force as a
//! hanging mass (F / g) from its rest length, inflated from its operating pressure (or the spec's
//! supply) through the spec's valve. Candidates that miss the speed are dropped from the ranking
//! and reported; the order of the others is kept.

use super::{Candidate, SweepState};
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
    /// How many candidates met the static requirements (the pool the search draws from).
    pub feasible_static: u64,
    /// True when the search stopped at [`MAX_SIMULATED`] before finding `top` passing candidates
    /// or simulating every feasible one.
    pub stopped_at_limit: bool,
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
        spec.polytropic_index,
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

/// The static ranking, unchecked: the first `spec.top` of `state` (a shard, or a spec without a
/// speed requirement).
pub fn static_ranking(spec: &DesignSpec, state: &SweepState) -> SpeedOutcome {
    SpeedOutcome {
        ranked: state.top.items.iter().take(spec.top).cloned().collect(),
        feasible_static: state.feasible,
        ..SpeedOutcome::default()
    }
}

/// Most candidates the speed search simulates before it stops (about a minute of simulation on
/// two cores at a few milliseconds each). A search that stops here says so in the report.
pub const MAX_SIMULATED: usize = 10_000;

/// Apply the speed requirement: simulate the static ranking in batches, best first, until
/// `spec.top` candidates pass, every feasible candidate has been simulated, or
/// [`MAX_SIMULATED`] is reached. The first batch is the spec's short-list (taken from `state`);
/// each further batch is twice the size of the one before and comes from
/// [`ranked_after`](super::ranked_after), which sweeps the grid again and keeps only the
/// candidates ranked after the last one simulated. `progress` receives one line per batch.
///
/// For a partial (sharded) state the search is not run: the speed requirement is judged on the
/// merged ranking.
pub fn search(spec: &DesignSpec, state: &SweepState, progress: &dyn Fn(&str)) -> SpeedOutcome {
    let Some(sp) = &spec.speed else {
        return static_ranking(spec, state);
    };
    let feasible = usize::try_from(state.feasible).unwrap_or(usize::MAX);
    let mut out = SpeedOutcome {
        feasible_static: state.feasible,
        ..SpeedOutcome::default()
    };
    let mut pool: std::collections::VecDeque<Candidate> = state.top.items.iter().cloned().collect();
    let mut batch_size = sp.shortlist.max(1);
    let mut last: Option<Candidate> = None;
    while out.ranked.len() < spec.top && out.simulated < feasible.min(MAX_SIMULATED) {
        let want = batch_size.min(MAX_SIMULATED - out.simulated);
        if pool.is_empty() {
            let Some(after) = &last else { break };
            pool.extend(super::ranked_after(spec, after, want));
            if pool.is_empty() {
                break;
            }
        }
        let batch: Vec<Candidate> = pool.drain(..want.min(pool.len())).collect();
        last = batch.last().cloned();
        let checked: Vec<(Candidate, Option<String>)> =
            batch.par_iter().map(|c| check(spec, c)).collect();
        out.simulated += batch.len();
        for (c, why) in checked {
            match why {
                None => out.ranked.push(c),
                Some(reason) => out.misses.push(SpeedMiss {
                    candidate: c,
                    reason,
                }),
            }
        }
        progress(&format!(
            "speed: simulated {} of {} feasible candidates, {} pass",
            out.simulated,
            state.feasible,
            out.ranked.len()
        ));
        batch_size = batch_size.saturating_mul(2);
    }
    out.stopped_at_limit = out.ranked.len() < spec.top
        && out.simulated >= MAX_SIMULATED
        && (out.simulated as u64) < state.feasible;
    out.ranked.truncate(spec.top);
    out
}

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

/// How long a candidate's simulated lift lasts, s: three times the longest acceptable stroke time
/// (at least 2 s), or 10 s without one.
fn lift_duration(sp: &crate::spec::Speed) -> f64 {
    sp.max_stroke_time_s.map_or(10.0, |t| (3.0 * t).max(2.0))
}

/// The simulation of candidate `c`'s lift: its muscle and configuration.
fn lift(
    spec: &DesignSpec,
    sp: &crate::spec::Speed,
    force_n: f64,
    c: &Candidate,
) -> Result<
    (
        crate::model::muscle::Muscle,
        crate::model::dynamics::SimConfig,
    ),
    String,
> {
    let m = spec
        .family
        .build(c.turns, c.d_o_m, c.end_diameter_m)
        .map_err(|e| e.to_string())?;
    let supply = sp.supply_pa.unwrap_or(c.pressure_pa);
    let schedule = vec![Phase {
        kind: PhaseKind::Inflate,
        duration_s: lift_duration(sp),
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
    Ok((m, cfg))
}

fn check(spec: &DesignSpec, c: &Candidate) -> (Candidate, Option<String>) {
    let (Some(sp), Mode::Concentric { force_n, stroke_m }) = (&spec.speed, &spec.mode) else {
        return (c.clone(), None);
    };
    let mut out = c.clone();
    let duration = lift_duration(sp);
    let (m, cfg) = match lift(spec, sp, *force_n, c) {
        Ok(x) => x,
        Err(e) => return (out, Some(e)),
    };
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
/// each further batch is twice the size of the one before and comes from the sweep's
/// [`pool`](super::SweepState::pool) (the best [`MAX_SIMULATED`] of the static ranking, kept by
/// the one sweep). A state without a pool (a merge of shards) gets further batches from
/// [`ranked_after`](super::ranked_after), which sweeps the grid again. `progress` receives one line per batch.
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
    // The sweep's pool holds every candidate the search may reach (then the grid is swept once);
    // a merged or reference state has only its top list, and the search sweeps for the rest.
    let mut pool: std::collections::VecDeque<Candidate> = match &state.pool {
        Some(p) => p.sorted().into(),
        None => state.top.items.iter().cloned().collect(),
    };
    let mut batch_size = sp.shortlist.max(1);
    let mut last: Option<Candidate> = None;
    while out.ranked.len() < spec.top && out.simulated < feasible.min(MAX_SIMULATED) {
        let want = batch_size.min(MAX_SIMULATED - out.simulated);
        if pool.is_empty() {
            let Some(after) = last.as_ref().filter(|_| state.pool.is_none()) else {
                break;
            };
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

/// Integration steps a probe simulation of [`estimate`] may take (a few tens of milliseconds).
const PROBE_STEPS: usize = 20_000;

/// The up-front estimate of the speed search's simulations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedEstimate {
    /// Estimated wall time of one simulation, s (at most its step budget's worth).
    pub per_simulation_s: f64,
    /// Integration steps one simulation is estimated to take (at most the budget).
    pub steps: f64,
    /// Most simulations the search may run: every feasible candidate, at most
    /// [`MAX_SIMULATED`].
    pub simulations: u64,
    /// Simulations of the first batch (the short-list).
    pub shortlist: u64,
    /// Wall time of the first batch on the current pool, s.
    pub shortlist_s: f64,
    /// Wall time of every batch the search may run on the current pool, s.
    pub seconds: f64,
}

/// Estimate the simulations of [`search`] after the sweep, before any batch: a probe lift of the
/// first two candidates of the static ranking (at most [`PROBE_STEPS`] steps each) gives the
/// cost of a step and the steps a lift needs: the probe's own when it finishes, else the whole
/// step budget (a lift over budget stops there and counts as a miss; the lift lasts three times
/// the requested stroke time, and a valve that fills slowly needs many steps). The search may
/// simulate every batch until [`MAX_SIMULATED`] or every feasible candidate: the short-list,
/// then twice as many each time, each batch sharing the pool's threads. `None` without a speed
/// requirement or a feasible candidate.
pub fn estimate(spec: &DesignSpec, state: &SweepState) -> Option<SpeedEstimate> {
    let (Some(sp), Mode::Concentric { force_n, .. }) = (&spec.speed, &spec.mode) else {
        return None;
    };
    let mut per_step = 0.0f64;
    let mut steps = 0.0f64;
    let mut probed = false;
    for c in state.top.items.iter().take(2) {
        let Ok((m, mut cfg)) = lift(spec, sp, *force_n, c) else {
            continue;
        };
        cfg.max_steps = PROBE_STEPS;
        let t0 = std::time::Instant::now();
        let r = simulate(&m, &cfg);
        let took = t0.elapsed().as_secs_f64();
        let (n, need) = match r {
            Ok(_) => (PROBE_STEPS as f64, PROBE_STEPS as f64),
            // The rate of a lift's first steps is no bound on the rest (the steps shrink once
            // the muscle moves): a lift longer than the probe is taken at its whole budget.
            Err(crate::model::dynamics::SimError::StepBudget { steps, .. }) => (
                steps.max(1) as f64,
                crate::model::dynamics::MAX_STEPS as f64,
            ),
            Err(_) => continue,
        };
        probed = true;
        per_step = per_step.max(took / n);
        steps = steps.max(need);
    }
    if !probed {
        return None;
    }
    let per_simulation_s = per_step * steps;
    let threads = rayon::current_num_threads().max(1) as u64;
    let simulations = state.feasible.min(MAX_SIMULATED as u64);
    let shortlist = (sp.shortlist.max(1) as u64).min(simulations);
    let batch_s = |n: u64| n.div_ceil(threads) as f64 * per_simulation_s;
    let (mut seconds, mut done, mut batch) = (0.0, 0u64, shortlist);
    while done < simulations {
        let n = batch.min(simulations - done);
        seconds += batch_s(n);
        done += n;
        batch = batch.saturating_mul(2);
    }
    Some(SpeedEstimate {
        per_simulation_s,
        steps,
        simulations,
        shortlist,
        shortlist_s: batch_s(shortlist),
        seconds,
    })
}

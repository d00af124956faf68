//! `summary.json` of a design run, and the JSON form of a candidate (display units).

use super::round_to as r;
use crate::spec::DesignSpec;
use crate::sweep::speed::SpeedOutcome;
use crate::sweep::{Candidate, Shard, SweepState};
use serde_json::{Value, json};

fn opt(x: Option<f64>, scale: f64, digits: i32) -> Value {
    x.map_or(Value::Null, |v| json!(r(v * scale, digits)))
}

/// A candidate as a JSON object in the units of `candidates.csv`.
pub fn candidate(c: &Candidate) -> Value {
    let mut v = json!({
        "d_o_cm": r(c.d_o_m * 100.0, 4),
        "n": c.turns,
        "pressure_kpa": r(c.pressure_pa / 1e3, 2),
        "fixture_ratio": r(c.fixture_ratio, 4),
        "end_diameter_cm": r(c.end_diameter_m * 100.0, 4),
        "rest_length_cm": r(c.rest_length_m * 100.0, 3),
        "contracted_length_cm": opt(c.contracted_length_m, 100.0, 3),
        "operating_length_cm": opt(c.operating_length_m, 100.0, 3),
        "stroke_cm": opt(c.stroke_m, 100.0, 3),
        "force_n": r(c.force_n, 2),
        "force_min_n": opt(c.force_min_n, 1.0, 2),
        "force_max_n": opt(c.force_max_n, 1.0, 2),
        "stiffness_kn_per_m": opt(c.stiffness_n_per_m, 1e-3, 4),
        "operating_pressure_kpa": opt(c.operating_pressure_pa, 1e-3, 2),
        "max_diameter_cm": r(c.max_diameter_m * 100.0, 4),
        "air_per_stroke_l": r(c.air_m3 * 1e3, 5),
        "force_margin_pct": r(c.force_margin * 100.0, 2),
        "score": c.score,
        "sim_peak_velocity_cm_per_s": opt(c.sim_velocity_m_s, 100.0, 3),
        "sim_stroke_time_s": opt(c.sim_stroke_time_s, 1.0, 3),
    });
    // Judged at a confidence: the band's pessimistic force and stroke.
    if c.force_lo_n.is_some() {
        v["force_lo_n"] = opt(c.force_lo_n, 1.0, 2);
        v["stroke_lo_cm"] = opt(c.stroke_lo_m, 100.0, 3);
    }
    v
}

/// Run facts that differ between runs (and are the only such values in the outputs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunInfo {
    /// Wall time of the sweep, s.
    pub elapsed_s: f64,
    /// Worker threads.
    pub threads: usize,
}

/// `summary.json`.
///
/// `feasible` counts the candidates known to meet every requirement: with a speed requirement,
/// those that passed the simulation (`feasible_static` is then the count before it), so that
/// `feasible > 0` always comes with a `best`. `verdict` is the reason when there is no best (or
/// the note that a shard is partial).
pub fn summary(
    spec: &DesignSpec,
    st: &SweepState,
    speed: &SpeedOutcome,
    info: RunInfo,
    verdict: Option<&str>,
    partial: Option<Shard>,
) -> String {
    let ranked = &speed.ranked;
    let feasible = match (&spec.speed, partial) {
        (Some(_), None) => (speed.simulated - speed.misses.len()) as u64,
        _ => st.feasible,
    };
    let mut v = json!({
        "spec": spec.name,
        "mode": spec.mode.name(),
        "objective": spec.objective.name(),
        "physics": spec.physics.as_str(),
        "grid_candidates": spec.grid.candidates(),
        "candidates_evaluated": st.evaluated,
        "invalid_geometry": st.invalid,
        "feasible": feasible,
        "elapsed_s": r(info.elapsed_s, 3),
        "threads": info.threads,
        "best": ranked.first().map_or(Value::Null, candidate),
        "verdict": verdict.map_or(Value::Null, |s| json!(s)),
    });
    if let Some(sh) = partial {
        v["partial"] = json!(format!("shard {}/{}", sh.index, sh.count));
    }
    if spec.speed.is_some() && partial.is_none() {
        v["feasible_static"] = json!(st.feasible);
        v["speed_simulated"] = json!(speed.simulated);
        v["speed_passed"] = json!(feasible);
        v["speed_search_stopped_at_limit"] = json!(speed.stopped_at_limit);
    }
    let mut s = serde_json::to_string_pretty(&v).expect("json serialises");
    s.push('\n');
    s
}

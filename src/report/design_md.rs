//! `report.md`: the spec, the best candidates and why they win, and what fell short.

use crate::model::stiffness::{stiffness_cylindrical, stiffness_cylindrical_thesis_gauge};
use crate::model::{GaugePressure, geometry};
use crate::spec::{Criterion, DesignSpec, Mode, Objective, Physics};
use crate::sweep::speed::SpeedOutcome;
use crate::sweep::{Candidate, MISS_KINDS, SweepState};
use crate::units::{Dimension, format_si};
use std::fmt::Write;

pub(crate) fn q(x: f64, d: Dimension) -> String {
    if x.is_finite() {
        format_si(x, d)
    } else {
        "none".into()
    }
}

fn axis(v: &[f64], d: Option<Dimension>) -> String {
    let f = |x: f64| d.map_or_else(|| format!("{x}"), |d| q(x, d));
    match v {
        [one] => f(*one),
        _ => format!("{} … {} ({} values)", f(v[0]), f(v[v.len() - 1]), v.len()),
    }
}

fn design_vars(c: &Candidate) -> String {
    format!(
        "n = {}, D_o = {}, d = {} (d/D_o = {:.2}), p = {}",
        c.turns,
        q(c.d_o_m, Dimension::Length),
        q(c.end_diameter_m, Dimension::Length),
        c.fixture_ratio,
        q(c.pressure_pa, Dimension::Pressure)
    )
}

fn metric(c: &Candidate, o: &Objective) -> String {
    match o {
        Objective::AirPerStroke => format!("{:.3} L of free air per stroke", c.air_m3 * 1e3),
        Objective::Pressure => format!("a pressure of {}", q(c.pressure_pa, Dimension::Pressure)),
        Objective::Length => format!("a rest length of {}", q(c.rest_length_m, Dimension::Length)),
        Objective::Diameter => format!(
            "a largest diameter of {}",
            q(c.max_diameter_m, Dimension::Length)
        ),
        Objective::Margin => format!("a margin of {:+.1} %", c.margin * 100.0),
        Objective::Weights(_) => format!("a weighted score of {:.4}", c.score),
    }
}

/// The one-sentence verdict when nothing is feasible.
pub fn nearest_sentence(
    spec: &DesignSpec,
    st: &SweepState,
    achievable: Option<f64>,
) -> Option<String> {
    if st.feasible > 0 {
        return None;
    }
    let Some(c) = st.misses.items.first() else {
        return Some("no candidate has a valid geometry; check the sweep ranges".into());
    };
    let lim = &spec.limits;
    let below = if lim.max_pressure_pa.is_finite() {
        format!(" below {}", q(lim.max_pressure_pa, Dimension::Pressure))
    } else {
        String::new()
    };
    let m = &c.misses;
    let who = format!(
        "n = {}, D_o = {}, d/D_o = {:.2} at {}",
        c.turns,
        q(c.d_o_m, Dimension::Length),
        c.fixture_ratio,
        q(c.pressure_pa, Dimension::Pressure)
    );
    let f_req = spec.mode.force_n();
    Some(match spec.mode {
        Mode::Concentric { .. } if achievable == Some(0.0) => format!(
            "no candidate gives {}{below} even at rest; the nearest gives {} at rest with {who}",
            q(f_req, Dimension::Force),
            q(c.force_max_n.unwrap_or(c.force_n), Dimension::Force)
        ),
        Mode::Concentric { stroke_m, .. }
            if m.stroke_m > 0.0 || (m.force_n > 0.0 && achievable.is_some()) =>
        {
            let got = achievable.or(c.stroke_m).unwrap_or(0.0);
            format!(
                "no candidate reaches {} with {}{below}; the closest reaches {} with {who}",
                q(stroke_m, Dimension::Length),
                q(f_req, Dimension::Force),
                q(got, Dimension::Length)
            )
        }
        _ if m.force_n > 0.0 => format!(
            "no candidate gives {}{below}; the closest gives {} with {who}",
            q(f_req, Dimension::Force),
            q(c.force_n, Dimension::Force)
        ),
        Mode::Isometric {
            stiffness_n_per_m, ..
        } if m.stiffness_n_per_m > 0.0 => format!(
            "no candidate has a stiffness of {} with {}{below}; the closest has {} with {who}",
            q(stiffness_n_per_m, Dimension::Stiffness),
            q(f_req, Dimension::Force),
            q(c.stiffness_n_per_m.unwrap_or(0.0), Dimension::Stiffness)
        ),
        _ => format!(
            "no candidate meets the limits; the closest is {who}, {}",
            misses_text(c)
        ),
    })
}

fn misses_text(c: &Candidate) -> String {
    // In the order of MISS_KINDS: force, stroke, stiffness, pressure, length, diameter.
    const PHRASES: [(&str, &str, Dimension); 6] = [
        ("force short by", "", Dimension::Force),
        ("stroke short by", "", Dimension::Length),
        (
            "stiffness off by",
            " beyond the tolerance",
            Dimension::Stiffness,
        ),
        ("pressure over the limit by", "", Dimension::Pressure),
        ("length over the limit by", "", Dimension::Length),
        ("diameter over the limit by", "", Dimension::Length),
    ];
    c.misses
        .values()
        .iter()
        .zip(PHRASES)
        .filter(|(x, _)| **x > 0.0)
        .map(|(x, (pre, post, dim))| format!("{pre} {}{post}", q(*x, dim)))
        .collect::<Vec<_>>()
        .join(", ")
}

pub(crate) fn requirement(spec: &DesignSpec) -> String {
    match spec.mode {
        Mode::Concentric { force_n, stroke_m } => {
            let crit = match spec.criterion {
                Criterion::Thesis => {
                    "thesis criterion: force at θ = 30°, stroke from 20° to 40° (6.1)".to_string()
                }
                Criterion::FullStroke { rest_angle } => format!(
                    "full stroke from a rest angle of {:.1}°",
                    rest_angle.to_degrees()
                ),
            };
            let conf = spec.confidence.map_or(String::new(), |l| {
                format!(
                    ", judged at {:.0} % confidence (the pessimistic side of the prediction band)",
                    l * 100.0
                )
            });
            format!(
                "pull {} over {} ({crit}){conf}",
                q(force_n, Dimension::Force),
                q(stroke_m, Dimension::Length)
            )
        }
        Mode::Isometric {
            force_n,
            stiffness_n_per_m,
            tolerance,
        } => format!(
            "hold {} with a stiffness of {} ± {:.0} %, charged at 35° and sealed (n_g = {}) (6.2)",
            q(force_n, Dimension::Force),
            q(stiffness_n_per_m, Dimension::Stiffness),
            tolerance * 100.0,
            spec.polytropic_index
        ),
    }
}

fn thesis_physics_note(spec: &DesignSpec, c: &Candidate, out: &mut String) {
    if spec.physics == Physics::Thesis {
        let _ = writeln!(
            out,
            "## Physics: the thesis's equations as printed\n\n\
             Judged with `physics = \"thesis\"`: the force (5-16) with its printed projection cos θ_e cos β and cone terms \
             (5-10), the stiffness (5-45) with gauge pressure, the sealed charge's gas law in gauge pressure on the cylinder's \
             volume, n_g = {}. This reproduces the thesis's design charts; it is not the physics `bpm validate` scores \
             (leave `physics` out for that).\n",
            spec.polytropic_index
        );
        return;
    }
    let (Mode::Isometric { .. }, Some(l), Some(p), Some(k)) = (
        &spec.mode,
        c.operating_length_m,
        c.operating_pressure_pa,
        c.stiffness_n_per_m,
    ) else {
        return;
    };
    let Ok(m) = spec.family.build(c.turns, c.d_o_m, c.end_diameter_m) else {
        return;
    };
    let Ok(theta) = geometry::frustum_angle_at_length(&m, l) else {
        return;
    };
    let n_g = spec.polytropic_index;
    let Ok(ours) = stiffness_cylindrical(&m, theta, GaugePressure(p), n_g) else {
        return;
    };
    let Ok(thesis) = stiffness_cylindrical_thesis_gauge(&m, theta, GaugePressure(p), n_g) else {
        return;
    };
    let _ = writeln!(out, "## Where this physics differs from the thesis\n");
    let _ = writeln!(
        out,
        "At the best candidate's operating point ({} gauge), the cylindrical stiffness (5-45) is {} with the absolute \
         pressure in the gas term (this tool) and {} with gauge pressure as the thesis appears to use it ({:+.0} %). \
         The full model (frustum ends, bladder, friction, dF/dL at constant gas mass) gives {}; the design is judged on the full model.\n",
        q(p, Dimension::Pressure),
        q(ours, Dimension::Stiffness),
        q(thesis, Dimension::Stiffness),
        (thesis - ours) / ours * 100.0,
        q(k, Dimension::Stiffness)
    );
}

fn speed_section(spec: &DesignSpec, speed: &SpeedOutcome, out: &mut String) {
    let Some(sp) = &spec.speed else { return };
    let _ = writeln!(out, "## Speed on the valve\n");
    let mut req = Vec::new();
    if let Some(v) = sp.min_velocity_m_s {
        req.push(format!(
            "a peak velocity of at least {}",
            q(v, Dimension::Velocity)
        ));
    }
    if let Some(t) = sp.max_stroke_time_s {
        req.push(format!("the stroke within {}", q(t, Dimension::Time)));
    }
    let supply = sp
        .supply_pa
        .map_or("each candidate's operating pressure".to_string(), |p| {
            q(p, Dimension::Pressure)
        });
    let _ = writeln!(
        out,
        "Required: {}, lifting the required force as a hanging mass through a valve of {} ({} basis) from {supply}. \
         {} candidates simulated, best first down the static ranking of {} feasible ones; {} pass, {} miss.\n",
        req.join(" and "),
        q(sp.inlet_area_m2, Dimension::Area),
        match sp.area_basis {
            crate::simulate::AreaBasis::Absolute => "absolute",
            crate::simulate::AreaBasis::Gauge => "gauge",
        },
        speed.simulated,
        speed.feasible_static,
        speed.simulated - speed.misses.len(),
        speed.misses.len()
    );
    if let Some(best) = speed.ranked.first() {
        let _ = writeln!(
            out,
            "Rank 1 reaches {} and completes the stroke in {}.\n",
            best.sim_velocity_m_s
                .map_or("-".into(), |v| q(v, Dimension::Velocity)),
            best.sim_stroke_time_s
                .map_or("-".into(), |t| q(t, Dimension::Time))
        );
    }
    for m in speed.misses.iter().take(10) {
        let _ = writeln!(out, "- {}: {}", design_vars(&m.candidate), m.reason);
    }
    if !speed.misses.is_empty() {
        let _ = writeln!(out);
    }
}

/// The verdict when candidates meet the static requirements but none that was simulated meets
/// the speed requirement (`None` otherwise).
pub fn speed_verdict(speed: &SpeedOutcome) -> Option<String> {
    if !speed.ranked.is_empty() || speed.simulated == 0 {
        return None;
    }
    let v = |m: &crate::sweep::speed::SpeedMiss| m.candidate.sim_velocity_m_s.unwrap_or(0.0);
    let fastest = speed.misses.iter().max_by(|a, b| {
        v(a).total_cmp(&v(b))
            .then(b.candidate.index.cmp(&a.candidate.index))
    })?;
    let of = if speed.stopped_at_limit {
        format!(
            "the first {} of {} statically feasible candidates were simulated (the search stops at {})",
            speed.simulated,
            speed.feasible_static,
            crate::sweep::speed::MAX_SIMULATED
        )
    } else {
        format!(
            "all {} statically feasible candidates were simulated",
            speed.simulated
        )
    };
    Some(format!(
        "none meets the speed requirement ({of}); the fastest, {}, reaches {} ({})",
        design_vars(&fastest.candidate),
        fastest
            .candidate
            .sim_velocity_m_s
            .map_or("-".into(), |x| q(x, Dimension::Velocity)),
        fastest.reason
    ))
}

/// `report.md`. `partial` names the shard when the sweep covered only a slice of the grid.
pub fn render(
    spec: &DesignSpec,
    st: &SweepState,
    speed: &SpeedOutcome,
    nearest: Option<&str>,
    partial: Option<crate::sweep::Shard>,
    skipped_charts: &[String],
) -> String {
    let mut out = String::new();
    header(spec, partial, &mut out);
    sweep_section(spec, st, &mut out);
    for why in skipped_charts {
        let _ = writeln!(out, "Chart not drawn: {why}.\n");
    }
    if let Some(s) = nearest {
        let _ = writeln!(out, "**No feasible design:** {s}.\n");
    }
    if let Some(v) = speed_verdict(speed) {
        let _ = writeln!(out, "**No feasible design:** {v}.\n");
    }
    if !speed.ranked.is_empty() {
        best_section(spec, st, &speed.ranked, &mut out);
    }
    speed_section(spec, speed, &mut out);
    shortfall_section(st, &mut out);
    let _ = writeln!(out, "\n## Spec\n\n```toml\n{}\n```", spec.text.trim_end());
    out
}

/// The title, the partial-result warning of a shard, and the requirement, limits, family and
/// ranking.
fn header(spec: &DesignSpec, partial: Option<crate::sweep::Shard>, out: &mut String) {
    let _ = writeln!(out, "# Design report: {}\n", spec.name);
    if let Some(sh) = partial {
        let _ = writeln!(
            out,
            "> **Partial result: shard {}/{} of the grid.** The candidates below are the best of \
             this slice only, and the speed requirement is not judged here. Merge all {} shards \
             with `bpm merge` for the design verdict.\n",
            sh.index, sh.count, sh.count
        );
    }
    let _ = writeln!(out, "- Mode: {} — {}", spec.mode.name(), requirement(spec));
    let lim = &spec.limits;
    let _ = writeln!(
        out,
        "- Limits: pressure {}, length {}, diameter {}",
        q(lim.max_pressure_pa, Dimension::Pressure),
        q(lim.max_length_m, Dimension::Length),
        q(lim.max_diameter_m, Dimension::Length)
    );
    let _ = writeln!(
        out,
        "- Muscle family: {} (force-based model)",
        spec.family.source
    );
    let _ = writeln!(
        out,
        "- Ranking: {} (lower first; ties by force margin)\n",
        spec.objective.name()
    );
}

/// `## Sweep`: the axes and how many candidates were evaluated, impossible and feasible.
fn sweep_section(spec: &DesignSpec, st: &SweepState, out: &mut String) {
    let g = &spec.grid;
    let _ = writeln!(out, "## Sweep\n");
    let _ = writeln!(out, "| axis | values |\n|---|---|");
    let _ = writeln!(out, "| D_o | {} |", axis(&g.d_o_m, Some(Dimension::Length)));
    let _ = writeln!(out, "| n | {} |", axis(&g.turns, None));
    let pname = if matches!(spec.mode, Mode::Isometric { .. }) {
        "charge pressure"
    } else {
        "pressure"
    };
    let _ = writeln!(
        out,
        "| {pname} | {} |",
        axis(&g.pressure_pa, Some(Dimension::Pressure))
    );
    let _ = writeln!(out, "| d / D_o | {} |", axis(&g.fixture_ratio, None));
    if let Mode::Isometric { .. } = spec.mode {
        let _ = writeln!(
            out,
            "| operating angle | {} |",
            axis(&g.operating_angle, Some(Dimension::Angle))
        );
    }
    let _ = writeln!(
        out,
        "\n{} candidates: {} evaluated, {} with impossible geometry, **{} feasible**.\n",
        g.candidates(),
        st.evaluated,
        st.invalid,
        st.feasible
    );
    if let Some((_, why)) = &st.invalid_reason {
        let _ = writeln!(out, "Impossible geometry, for example: {why}.\n");
    }
}

/// `## Best candidates`: the top ten (non-empty `ranked`) and why rank 1 is first.
fn best_section(spec: &DesignSpec, st: &SweepState, ranked: &[Candidate], out: &mut String) {
    let _ = writeln!(out, "## Best candidates\n");
    let _ = writeln!(
        out,
        "| rank | n | D_o | d | p | rest L | stroke / op. L | force | margin | air/stroke | score |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (i, c) in ranked.iter().take(10).enumerate() {
        let sl = c
            .stroke_m
            .or(c.operating_length_m)
            .map_or("".into(), |x| q(x, Dimension::Length));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:+.1} % | {:.3} L | {:.4e} |",
            i + 1,
            c.turns,
            q(c.d_o_m, Dimension::Length),
            q(c.end_diameter_m, Dimension::Length),
            q(c.pressure_pa, Dimension::Pressure),
            q(c.rest_length_m, Dimension::Length),
            sl,
            q(c.force_n, Dimension::Force),
            c.force_margin * 100.0,
            c.air_m3 * 1e3,
            c.score
        );
    }
    let best = &ranked[0];
    let _ = writeln!(out, "\n### Why rank 1\n");
    let _ = write!(
        out,
        "{}: it has {} — the best of the {} feasible candidates",
        design_vars(best),
        metric(best, &spec.objective),
        st.feasible
    );
    if let Some(second) = ranked.get(1) {
        let _ = write!(out, " (rank 2 has {})", metric(second, &spec.objective));
    }
    let _ = writeln!(out, ".");
    best_reading(spec, best, out);
    thesis_physics_note(spec, best, out);
}

/// The confidence a candidate was judged at and its margin at its worst point, on the band's
/// pessimistic side (`None` without `[requirement] confidence`).
pub(crate) fn confidence_reading(spec: &DesignSpec, c: &Candidate) -> Option<String> {
    let level = spec.confidence?;
    let (lo, stroke_lo) = (c.force_lo_n?, c.stroke_lo_m?);
    let worst = match spec.criterion {
        Criterion::Thesis => "at θ = 30°",
        Criterion::FullStroke { .. } => "at the end of the stroke",
    };
    Some(format!(
        "At {:.0} % confidence (the pessimistic side of the force-based model's prediction band \
         on the thesis tables, `bpm validate --band`) it gives at least {} {worst}, {:+.1} % over \
         the requirement, and contracts at least {}.",
        level * 100.0,
        q(lo, Dimension::Force),
        c.force_margin * 100.0,
        q(stroke_lo, Dimension::Length)
    ))
}

/// What the best candidate delivers: its force over the stroke, or its sealed operating point.
fn best_reading(spec: &DesignSpec, best: &Candidate, out: &mut String) {
    match spec.mode {
        Mode::Concentric { .. } => {
            let _ = writeln!(
                out,
                "It gives {} (from {} at rest to {} at the end of the stroke), {:+.1} % over the requirement, over a stroke of {}, \
                 at most {} wide.\n",
                q(best.force_n, Dimension::Force),
                q(best.force_max_n.unwrap_or(f64::NAN), Dimension::Force),
                q(best.force_min_n.unwrap_or(f64::NAN), Dimension::Force),
                best.force_margin * 100.0,
                q(best.stroke_m.unwrap_or(0.0), Dimension::Length),
                q(best.max_diameter_m, Dimension::Length)
            );
            if let Some(text) = confidence_reading(spec, best) {
                let _ = writeln!(out, "{text}\n");
            }
        }
        Mode::Isometric { .. } => {
            let _ = writeln!(
                out,
                "At an operating length of {} the sealed muscle gives {} with a stiffness of {} at {} gauge; charged at {} long.\n",
                q(best.operating_length_m.unwrap_or(0.0), Dimension::Length),
                q(best.force_n, Dimension::Force),
                q(best.stiffness_n_per_m.unwrap_or(0.0), Dimension::Stiffness),
                q(
                    best.operating_pressure_pa.unwrap_or(0.0),
                    Dimension::Pressure
                ),
                q(best.rest_length_m, Dimension::Length)
            );
        }
    }
}

/// `## What fell short`: how many candidates miss each requirement or limit, and the nearest
/// misses.
fn shortfall_section(st: &SweepState, out: &mut String) {
    let _ = writeln!(out, "## What fell short\n");
    let infeasible = st.evaluated - st.feasible;
    let _ = writeln!(
        out,
        "{infeasible} evaluated candidates miss at least one requirement or limit:\n"
    );
    for (k, n) in MISS_KINDS.iter().zip(st.miss_counts) {
        if n > 0 {
            let _ = writeln!(out, "- {n} miss the {k}");
        }
    }
    if !st.misses.items.is_empty() {
        let _ = writeln!(out, "\nNearest misses:\n");
        for c in &st.misses.items {
            let _ = writeln!(out, "- {}: {}", design_vars(c), misses_text(c));
        }
    }
}

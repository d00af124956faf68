//! `bpm simulate`: a muscle on its valves, from a prototype code or a muscle file, to a time
//! series and a summary; and the constant-volume tank test of thesis 7.3.
//!
//! Valve areas: the orifice law of [`valve`](crate::model::valve) uses absolute pressures. The
//! thesis identified its valve's effective area (0.00258 cm² fully open, Table A-7) with the
//! *gauge* supply pressure in the choked-flow law: Table A-7's 10 L/min at 282.5 kPa gives
//! 0.0030 cm² that way and 0.0022 cm² with the absolute pressure, and its N12 = 1 at 32 kPa (a
//! ratio that is not choked in absolute terms) shows the same convention. `AreaBasis::Gauge`
//! converts such an area to the physical one at the supply pressure, A = A_g · P_s,gauge /
//! P_s,abs; `AreaBasis::Absolute` takes the area as it is.

use crate::model::dynamics::{self, Phase, PhaseKind, SimConfig, SimError, SimResult};
use crate::model::equilibrium::hanging_equilibrium;
use crate::model::muscle::THETA_O;
use crate::model::{
    ATMOSPHERE_PA, AbsolutePressure, GaugePressure, ModelError, ModelId, Muscle, geometry,
};
use crate::report::round_to as r;
use serde_json::json;
use std::fmt::Write;
use thiserror::Error;

/// How a given valve area is to be read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AreaBasis {
    /// A physical effective area for the absolute-pressure orifice law.
    Absolute,
    /// An area identified with gauge pressure in the choked-flow law, as the thesis's are.
    Gauge,
}

impl AreaBasis {
    /// The physical area for a supply of gauge pressure `supply_gauge_pa`.
    pub fn physical(self, area_m2: f64, supply_gauge_pa: f64) -> f64 {
        match self {
            AreaBasis::Absolute => area_m2,
            AreaBasis::Gauge => area_m2 * supply_gauge_pa / (supply_gauge_pa + ATMOSPHERE_PA),
        }
    }
}

/// Parse a thesis prototype code such as `n2_D1.9_E1.3_B2.0` (also `2n_D1.9_E1.3`): turns,
/// braid diameter D_o (cm), end fixture (cm), bladder (cm, default 2.0). Supply (`P…`), mass
/// (`M…`) and length (`L…`) parts are accepted and ignored. Returns SI (turns, D_o, d, B).
pub fn parse_prototype(code: &str) -> Result<(f64, f64, f64, f64), String> {
    let example = "e.g. n2_D1.9_E1.3_B2.0 (turns, D_o cm, end fixture cm, bladder cm)";
    let mut turns = None;
    let (mut d_o, mut end, mut bladder) = (None, None, Some(2.0));
    // Which part letters have been seen: a second n, D, E or B would silently win over the first.
    let mut seen: Vec<char> = Vec::new();
    for part in code.split(['_', ' ']).filter(|p| !p.is_empty()) {
        let letter = if part.ends_with('n') && !part.starts_with('n') {
            Some('n')
        } else {
            part.chars().next().filter(|c| "nDEB".contains(*c))
        };
        if let Some(l) = letter {
            if seen.contains(&l) {
                return Err(format!(
                    "prototype \"{code}\": the part {l} is given twice (\"{part}\" is the second); \
                     give each part once, {example}"
                ));
            }
            seen.push(l);
        }
        let num = |s: &str| {
            s.parse::<f64>().map_err(|_| {
                format!("prototype \"{code}\": \"{part}\" is not a valid part; {example}")
            })
        };
        if let Some(v) = part.strip_prefix('n') {
            turns = Some(num(v)?);
        } else if let Some(v) = part.strip_suffix('n') {
            turns = Some(num(v)?);
        } else if let Some(v) = part.strip_prefix('D') {
            d_o = Some(num(v)?);
        } else if let Some(v) = part.strip_prefix('E') {
            end = Some(num(v)?);
        } else if let Some(v) = part.strip_prefix('B') {
            bladder = Some(num(v)?);
        } else if part.starts_with(['P', 'M', 'L']) {
        } else {
            return Err(format!(
                "prototype \"{code}\": unknown part \"{part}\"; {example}"
            ));
        }
    }
    match (turns, d_o, end, bladder) {
        (Some(n), Some(d), Some(e), Some(b)) => Ok((n, d / 100.0, e / 100.0, b / 100.0)),
        _ => Err(format!(
            "prototype \"{code}\" needs turns, D and E parts; {example}"
        )),
    }
}

/// Why a prototype code gives no muscle that can be simulated. Messages name the part of the
/// code, its valid range and a code that works.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum PrototypeError {
    /// The code does not parse ([`parse_prototype`]'s message).
    #[error("{0}")]
    Syntax(String),
    /// A part of the code is out of its physical range.
    #[error("prototype \"{code}\": {part} is out of range: {expected}; e.g. {example}")]
    OutOfRange {
        /// The code as given.
        code: String,
        /// The part and its value, e.g. "the end fixture E = 6 cm".
        part: String,
        /// The valid range.
        expected: String,
        /// A code that works.
        example: String,
    },
    /// Too few turns: the fibre is shorter than the two end cones need at the angle as made.
    #[error(
        "prototype \"{code}\": turns n = {turns} is too few for this braid diameter and end fixture: the fibre, L_y = π n D_o / sin 20° = {}, is shorter than the two end cones need at the braid angle as made (20°); the valid range is n ≥ {min_turns} for D and E as given, e.g. {example}",
        crate::units::format_si(*.fibre_m, crate::units::Dimension::Length)
    )]
    TooFewTurns {
        /// The code as given.
        code: String,
        /// Turns n of the code (a count of revolutions).
        turns: f64,
        /// Its fibre length L_y, m.
        fibre_m: f64,
        /// The fewest turns that give a muscle at 20° (rounded up to 0.001).
        min_turns: f64,
        /// A code that works.
        example: String,
    },
    /// Any other reason the muscle cannot be simulated.
    #[error("prototype \"{code}\": {reason}")]
    Muscle {
        /// The code as given.
        code: String,
        /// The reason, naming the muscle keys.
        reason: String,
    },
}

/// `code` with its turns part replaced by `n{turns}`.
fn with_turns(code: &str, turns: f64) -> String {
    code.split('_')
        .map(|p| {
            let is_turns = (p.starts_with('n') && p[1..].parse::<f64>().is_ok())
                || (p.ends_with('n') && p[..p.len() - 1].parse::<f64>().is_ok());
            if is_turns {
                format!("n{turns}")
            } else {
                p.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("_")
}

/// Whether the preset braid with `n` turns can take the braid angle as made (20°), strictly
/// short of its full-contraction stop, so that it can start there and contract.
fn starts_at_theta_o(n: f64, d_o: f64, end: f64, bladder: f64) -> bool {
    Muscle::doumit_pet(n, d_o, end, bladder)
        .ok()
        .and_then(|m| geometry::frustum_angle_range(&m).ok())
        .is_some_and(|(lo, hi)| lo <= THETA_O && THETA_O < hi - 1e-6 * (hi - lo))
}

/// The muscle of a thesis prototype code (the `doumit-pet` preset), checked so that the
/// simulator can start it at the braid angle as made: a part out of range is named in the code's
/// own terms (n, D, E, B) with its valid range.
pub fn prototype_muscle(code: &str) -> Result<Muscle, PrototypeError> {
    let (n, d_o, end, bladder) = parse_prototype(code).map_err(PrototypeError::Syntax)?;
    let example = "n2_D1.9_E1.3_B2.0".to_string();
    let m = Muscle::doumit_pet(n, d_o, end, bladder).map_err(|e| match e {
        ModelError::InvalidParameter {
            name,
            value,
            expected,
        } => {
            let part = match name {
                "braid.turns" => format!("the turns n = {value}"),
                "d_o" => format!("the braid diameter D = {} cm", value * 100.0),
                "end_diameter_m" => format!("the end fixture E = {} cm", value * 100.0),
                "bladder.diameter_m" => format!("the bladder B = {} cm", value * 100.0),
                other => format!("{other} = {value}"),
            };
            PrototypeError::OutOfRange {
                code: code.to_string(),
                part,
                expected,
                example: example.clone(),
            }
        }
        other => PrototypeError::Muscle {
            code: code.to_string(),
            reason: other.to_string(),
        },
    })?;
    if starts_at_theta_o(n, d_o, end, bladder) {
        return Ok(m);
    }
    // More turns lengthen the fibre and leave the cones as they are: find the fewest that work.
    let mut good = n.max(1e-3);
    while !starts_at_theta_o(good, d_o, end, bladder) {
        good *= 2.0;
        if good > 1e4 {
            return Err(PrototypeError::Muscle {
                code: code.to_string(),
                reason: dynamics::shape_diagnosis(&m),
            });
        }
    }
    if good <= n {
        // Not a matter of turns (the code's n is already enough).
        return Err(PrototypeError::Muscle {
            code: code.to_string(),
            reason: dynamics::shape_diagnosis(&m),
        });
    }
    let mut bad = n;
    for _ in 0..60 {
        let mid = 0.5 * (good + bad);
        if starts_at_theta_o(mid, d_o, end, bladder) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    let min_turns = (good * 1000.0).ceil() / 1000.0;
    let whole = (1..=64)
        .map(|k| (min_turns.ceil() as i64 + k - 1) as f64)
        .find(|&k| starts_at_theta_o(k, d_o, end, bladder))
        .unwrap_or(min_turns);
    Err(PrototypeError::TooFewTurns {
        code: code.to_string(),
        turns: n,
        fibre_m: m.braid.fibre_length_m,
        min_turns,
        example: with_turns(code, whole),
    })
}

/// Parse a valve schedule such as `inflate:5s,hold:2s,exhaust:3s` or `inflate@60%:4s`
/// (a proportional valve opened to 60 %). Durations and openings use `units`.
pub fn parse_schedule(text: &str) -> Result<Vec<Phase>, String> {
    let example = "e.g. inflate:5s,hold:2s,exhaust:3s (or inflate@60%:4s for a proportional valve)";
    let mut out = Vec::new();
    for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let (head, dur) = item
            .split_once(':')
            .ok_or_else(|| format!("schedule phase \"{item}\" has no duration; {example}"))?;
        let (kind, opening) = match head.split_once('@') {
            Some((k, o)) => (
                k,
                crate::units::parse_quantity(o, crate::units::Dimension::Ratio)
                    .map_err(|e| format!("schedule phase \"{item}\": {e}"))?,
            ),
            None => (head, 1.0),
        };
        let kind = match kind.trim() {
            "inflate" => PhaseKind::Inflate,
            "hold" => PhaseKind::Hold,
            "exhaust" => PhaseKind::Exhaust,
            other => {
                return Err(format!(
                    "schedule phase \"{other}\" is not inflate, hold or exhaust; {example}"
                ));
            }
        };
        let duration_s = crate::units::parse_quantity(dur, crate::units::Dimension::Time)
            .map_err(|e| format!("schedule phase \"{item}\": {e}"))?;
        out.push(Phase {
            kind,
            duration_s,
            opening,
        });
    }
    if out.is_empty() {
        return Err(format!("the schedule is empty; {example}"));
    }
    Ok(out)
}

/// A validated simulation request.
#[derive(Clone, Debug)]
pub struct SimRequest {
    /// The muscle.
    pub muscle: Muscle,
    /// Where the muscle came from.
    pub source: String,
    /// Dynamics settings (areas already physical).
    pub config: SimConfig,
    /// The areas as given and their basis, for the report.
    pub given_inlet_area_m2: f64,
    /// Basis of the given areas.
    pub area_basis: AreaBasis,
    /// Constant-volume tank test instead of the muscle, m³.
    pub tank_m3: Option<f64>,
}

/// The deflated length to start from when none is given: the frustum length at the braid angle
/// as made, 20°, m. A muscle whose ends do not let it take 20° is an input error
/// ([`SimError::Muscle`]) that says which angles it can take and what limits them.
pub fn default_deflated_length(m: &Muscle) -> Result<f64, SimError> {
    let (lo, hi) = geometry::frustum_angle_range(m).map_err(|_| SimError::Muscle {
        reason: dynamics::shape_diagnosis(m),
    })?;
    match geometry::frustum_shape(m, THETA_O) {
        Ok(s) => Ok(s.length_m),
        Err(_) => {
            let (l_min, l_max) = geometry::frustum_length_range(m)?;
            Err(SimError::Muscle {
                reason: format!(
                    "it cannot take the braid angle as made (20°), at which the default deflated length is measured: it takes {:.2}°…{:.2}° only (lengths {}…{}); give the deflated length within that range",
                    lo.to_degrees(),
                    hi.to_degrees(),
                    crate::units::format_si(l_min, crate::units::Dimension::Length),
                    crate::units::format_si(l_max, crate::units::Dimension::Length)
                ),
            })
        }
    }
}

fn timeseries_csv(r: &SimResult) -> String {
    let mut out = String::from(
        "t_s,pressure_kpa,length_cm,contraction_cm,velocity_cm_per_s,force_n,inflow_g_per_s,outflow_g_per_s,phase\n",
    );
    for s in &r.samples {
        let _ = writeln!(
            out,
            "{:.4},{:.4},{:.5},{:.5},{:.5},{:.4},{:.6},{:.6},{}",
            s.t_s,
            s.pressure_pa / 1e3,
            s.length_m * 100.0,
            s.contraction_m * 100.0,
            s.velocity_m_s * 100.0,
            s.force_n,
            s.inflow_kg_s * 1e3,
            s.outflow_kg_s * 1e3,
            s.phase
        );
    }
    out
}

/// The `summary.json` of a muscle simulation `res` of `req`: the run's figures, the static
/// hanging-mass equilibrium at the supply pressure (force-based model), the mass and energy
/// balances.
pub fn summary(req: &SimRequest, res: &SimResult) -> Result<serde_json::Value, SimError> {
    let cfg = &req.config;
    let eq = hanging_equilibrium(
        ModelId::ForceBased.model(),
        &req.muscle,
        GaugePressure(cfg.supply.pa() - ATMOSPHERE_PA),
        cfg.mass_kg,
        cfg.deflated_length_m,
    )?;
    let balance_err = if res.net_flow_kg != 0.0 {
        (res.gas_mass_change_kg - res.net_flow_kg) / res.net_flow_kg
    } else {
        0.0
    };
    let e = &res.energy;
    Ok(json!({
        "muscle": req.source,
        "supply_kpa": r((cfg.supply.pa() - ATMOSPHERE_PA) / 1e3, 3),
        "mass_kg": cfg.mass_kg,
        "inlet_area_cm2": r(req.given_inlet_area_m2 * 1e4, 7),
        "area_basis": match req.area_basis { AreaBasis::Absolute => "absolute", AreaBasis::Gauge => "gauge" },
        "effective_inlet_area_cm2": r(cfg.inlet_area_m2 * 1e4, 7),
        "polytropic_index": cfg.polytropic_index,
        "deflated_length_cm": r(cfg.deflated_length_m * 100.0, 4),
        "steady_contraction_cm": r(res.steady_contraction_m * 100.0, 4),
        "static_equilibrium_contraction_cm": r(eq.contraction_m * 100.0, 4),
        "peak_velocity_cm_per_s": r(res.peak_velocity_m_s * 100.0, 4),
        "velocity_window_s": dynamics::VELOCITY_WINDOW_S,
        "peak_instantaneous_velocity_cm_per_s": r(res.peak_instantaneous_velocity_m_s * 100.0, 4),
        "rise_time_s": res.rise_time_s.map(|x| r(x, 3)),
        "air_used_g": r(res.air_used_kg * 1e3, 5),
        "mass_balance": {
            "gas_mass_change_g": r(res.gas_mass_change_kg * 1e3, 7),
            "net_inflow_g": r(res.net_flow_kg * 1e3, 7),
            "relative_error": balance_err,
        },
        "energy": {
            "input_j": r(e.input_j, 3),
            "stored_j": r(e.stored_j, 3),
            "potential_j": r(e.potential_j, 6),
            "friction_j": r(e.friction_j, 6),
            "mechanical_work_j": r(e.mechanical_work_j, 6),
            "kinetic_j": r(e.kinetic_j, 6),
            "impact_j": r(e.impact_j, 6),
            "lost_j": r(e.lost_j, 3),
            "lost_pct": r(e.lost_pct, 2),
        },
        "sample_interval_s": cfg.sample_interval_s,
        "max_samples": dynamics::MAX_SAMPLES,
        "steps": res.steps,
    }))
}

/// Run a request; returns the output files (relative path, contents).
pub fn run(req: &SimRequest) -> Result<Vec<(String, Vec<u8>)>, SimError> {
    let cfg = &req.config;
    if let Some(v) = req.tank_m3 {
        let samples = dynamics::tank(v, cfg)?;
        let mut csv = String::from("t_s,pressure_kpa,mass_g,inflow_g_per_s\n");
        for s in &samples {
            let _ = writeln!(
                csv,
                "{:.4},{:.4},{:.6},{:.6}",
                s.t_s,
                s.pressure_pa / 1e3,
                s.mass_kg * 1e3,
                s.inflow_kg_s * 1e3
            );
        }
        let last = samples.last().expect("at least one sample");
        let summary = json!({
            "mode": "tank",
            "tank_l": r(v * 1e3, 4),
            "supply_kpa": r((cfg.supply.pa() - ATMOSPHERE_PA) / 1e3, 3),
            "inlet_area_cm2": r(cfg.inlet_area_m2 * 1e4, 7),
            "final_pressure_kpa": r(last.pressure_pa / 1e3, 3),
            "air_used_g": r((last.mass_kg - samples[0].mass_kg) * 1e3, 5),
        });
        let html = crate::report::html::render(&crate::report::html::simulate::SimulatePage {
            source: "tank",
            summary: &summary,
            chart: None,
        });
        return Ok(vec![
            ("timeseries.csv".into(), csv.into_bytes()),
            (
                "summary.json".into(),
                (serde_json::to_string_pretty(&summary).expect("json") + "\n").into_bytes(),
            ),
            (crate::report::html::FILE.into(), html.into_bytes()),
        ]);
    }
    let res = dynamics::simulate(&req.muscle, cfg)?;
    let summary = summary(req, &res)?;
    let mut files = vec![
        (
            "timeseries.csv".to_string(),
            timeseries_csv(&res).into_bytes(),
        ),
        (
            "summary.json".to_string(),
            (serde_json::to_string_pretty(&summary).expect("json") + "\n").into_bytes(),
        ),
    ];
    let (charts, inline) = crate::chart::timeseries::render_framed(&res, &req.source)
        .map_err(|e| SimError::Input(e.to_string()))?;
    files.extend(charts);
    let html = crate::report::html::render(&crate::report::html::simulate::SimulatePage {
        source: &req.source,
        summary: &summary,
        chart: Some(&inline),
    });
    files.push((crate::report::html::FILE.to_string(), html.into_bytes()));
    Ok(files)
}

/// Build the dynamics settings from SI inputs. The sample interval is
/// [`dynamics::default_sample_interval`] of the schedule (0.01 s up to about 200 s, coarser
/// beyond, so that at most [`dynamics::MAX_SAMPLES`] rows are written) and the step budget
/// [`dynamics::MAX_STEPS`]; set the fields afterwards to change them.
#[allow(clippy::too_many_arguments)]
pub fn config(
    supply_gauge_pa: f64,
    mass_kg: f64,
    inlet_area_m2: f64,
    exhaust_area_m2: f64,
    basis: AreaBasis,
    schedule: Vec<Phase>,
    n_g: f64,
    deflated_length_m: f64,
    friction_sharpness: Option<f64>,
) -> SimConfig {
    let total_s: f64 = schedule.iter().map(|p| p.duration_s).sum();
    SimConfig {
        supply: AbsolutePressure(supply_gauge_pa + ATMOSPHERE_PA),
        mass_kg,
        inlet_area_m2: basis.physical(inlet_area_m2, supply_gauge_pa),
        exhaust_area_m2: basis.physical(exhaust_area_m2, supply_gauge_pa),
        schedule,
        polytropic_index: n_g,
        temperature_k: 293.15,
        friction_sharpness,
        deflated_length_m,
        sample_interval_s: dynamics::default_sample_interval(total_s),
        max_steps: dynamics::MAX_STEPS,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prototype_codes() {
        let (n, d, e, b) = parse_prototype("n2_D1.9_E1.3_B2.0").unwrap();
        assert_eq!(n, 2.0);
        for (got, want) in [(d, 0.019), (e, 0.013), (b, 0.02)] {
            assert!((got - want).abs() < 1e-15, "{got} vs {want}");
        }
        assert_eq!(parse_prototype("2n_D1.9_E2.5_P207_M4.6").unwrap().0, 2.0);
        assert!(
            parse_prototype("n2_X1")
                .unwrap_err()
                .contains("unknown part")
        );
        assert!(parse_prototype("n2_E1.3").unwrap_err().contains("needs"));
    }

    #[test]
    fn schedules() {
        let s = parse_schedule("inflate:5s, hold:2s, exhaust@50%:3 s").unwrap();
        assert_eq!(s.len(), 3);
        assert_eq!(s[2].opening, 0.5);
        assert!(parse_schedule("inflate").is_err());
        assert!(
            parse_schedule("blow:3s")
                .unwrap_err()
                .contains("not inflate")
        );
        assert!(parse_schedule("inflate:3").unwrap_err().contains("no unit"));
    }

    #[test]
    fn gauge_area_basis() {
        let a = AreaBasis::Gauge.physical(2.58e-7, 207e3);
        assert!((a - 2.58e-7 * 207.0 / 308.325).abs() < 1e-12);
        assert_eq!(AreaBasis::Absolute.physical(2.58e-7, 207e3), 2.58e-7);
    }
}

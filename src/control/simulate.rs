//! `bpm control simulate`: the two-valve PID loop ([`two_valve`](super::two_valve)) on the
//! nonlinear model of `bpm simulate` through the controller hook of
//! [`model::dynamics`](crate::model::dynamics), a setpoint schedule and mass disturbances, to a
//! time series, a summary and a chart.
//!
//! Figures of the summary, per setpoint change i at t_i from the previous target r_(i−1) to
//! r_i, read on the samples up to the next setpoint or mass change (or the end):
//! - rise time: 10–90 % of the step r_i − r_(i−1), s;
//! - overshoot: the largest excursion beyond r_i in the step's direction, % of |r_i − r_(i−1)|;
//! - settling time: from t_i to the last instant outside r_i ± [`SETTLE_BAND_M`], s (`None` if
//!   still outside at the window's end);
//! - steady error: |x − r_i| at the window's last sample, cm.
//!
//! Per mass change at t_d, up to the next setpoint or mass change: the peak deviation
//! max |x − r| and the recovery time, from t_d to the last instant outside r ± [`SETTLE_BAND_M`].
//! The band is 1 mm (the acceptance; 2 % of a 2 cm step would be 0.4 mm, finer than the
//! stick–slip of the braid allows).

use super::tune::Tuning;
use super::two_valve::{Gains, TwoValvePid, setpoint_at};
use crate::model::dynamics::{self, ControlPlan, ControlledResult, PhaseKind, SimConfig, SimError};
use crate::model::equilibrium::hanging_equilibrium;
use crate::model::{ATMOSPHERE_PA, GaugePressure, ModelId, Muscle};
use crate::report::round_to as r;
use crate::units::{Dimension, parse_quantity};
use serde_json::json;
use std::fmt::Write;

/// Band around the setpoint within which a step has settled and a disturbance is rejected, m.
pub const SETTLE_BAND_M: f64 = 1.0e-3;

/// Where the gains come from.
#[derive(Clone, Debug)]
pub enum GainSource {
    /// Given (a gains file).
    Given(Gains),
    /// `--tune auto` with ζ and the two natural frequencies, rad/s.
    Auto {
        /// Damping ratio.
        zeta: f64,
        /// Natural frequency for contraction, rad/s.
        wn_contraction: f64,
        /// Natural frequency for relaxation, rad/s.
        wn_relaxation: f64,
    },
}

/// A validated `bpm control simulate` request.
#[derive(Clone, Debug)]
pub struct ControlRequest {
    /// The muscle.
    pub muscle: Muscle,
    /// Where it came from.
    pub source: String,
    /// Valves, gas, friction, start (its schedule is not used).
    pub config: SimConfig,
    /// (time s, contraction m) in increasing time; the first at 0 s.
    pub setpoints: Vec<(f64, f64)>,
    /// (time s, mass change kg) in increasing time.
    pub disturbances: Vec<(f64, f64)>,
    /// The gains.
    pub gains: GainSource,
    /// Controller period, s.
    pub period_s: f64,
    /// Run length, s.
    pub duration_s: f64,
}

/// Parse `"0s:2cm,20s:4cm"`: (time s, contraction m), strictly increasing in time. A schedule
/// that does not start at 0 s holds 0 cm until its first entry.
pub fn parse_setpoints(text: &str) -> Result<Vec<(f64, f64)>, String> {
    let v = parse_pairs(text, Dimension::Length, "\"0s:2cm,20s:4cm\"")?;
    if let Some((t, x)) = v.iter().find(|(_, x)| *x < 0.0) {
        return Err(format!(
            "the setpoint at {t} s is negative ({} cm); contractions are ≥ 0, e.g. \"0s:2cm\"",
            x * 100.0
        ));
    }
    let mut out = v;
    if out[0].0 > 0.0 {
        out.insert(0, (0.0, 0.0));
    }
    Ok(out)
}

/// Parse `"60s:+4.6kg,75s:-4.6kg"`: (time s, mass change kg), strictly increasing in time.
pub fn parse_disturbances(text: &str) -> Result<Vec<(f64, f64)>, String> {
    parse_pairs(text, Dimension::Mass, "\"60s:+4.6kg,75s:-4.6kg\"")
}

fn parse_pairs(text: &str, dim: Dimension, example: &str) -> Result<Vec<(f64, f64)>, String> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (i, item) in text.split(',').map(str::trim).enumerate() {
        let (t, v) = item.split_once(':').ok_or_else(|| {
            format!(
                "entry {} \"{item}\" is not time:value; e.g. {example}",
                i + 1
            )
        })?;
        let t = parse_quantity(t, Dimension::Time)
            .map_err(|e| format!("entry {} \"{item}\": {e}", i + 1))?;
        let v = parse_quantity(v, dim).map_err(|e| format!("entry {} \"{item}\": {e}", i + 1))?;
        if t < 0.0 {
            return Err(format!("entry {} \"{item}\": the time is negative", i + 1));
        }
        if let Some((prev, _)) = out.last()
            && t <= *prev
        {
            return Err(format!(
                "entry {} \"{item}\": times must increase, but {t} s follows {prev} s; e.g. {example}",
                i + 1
            ));
        }
        out.push((t, v));
    }
    Ok(out)
}

/// The hung mass at `t` (kg): the start mass plus the changes at or before `t`.
fn mass_at(start: f64, changes: &[(f64, f64)], t: f64) -> f64 {
    start
        + changes
            .iter()
            .filter(|(at, _)| *at <= t + 1e-9)
            .map(|(_, d)| d)
            .sum::<f64>()
}

/// Refuse what cannot run: times beyond the run, a mass that would not be positive, a setpoint
/// the muscle cannot hold at the supply with the heaviest mass hung while it is in force.
pub fn check(req: &ControlRequest) -> Result<(), String> {
    let cfg = &req.config;
    if !(req.period_s > 0.0 && req.duration_s >= req.period_s) {
        return Err(format!(
            "the run ({} s) is shorter than one controller period ({} s); a run lasts at least \
             one period, e.g. --duration 60s",
            req.duration_s, req.period_s
        ));
    }
    for (t, _) in req.setpoints.iter().chain(&req.disturbances) {
        if *t >= req.duration_s {
            return Err(format!(
                "a setpoint or disturbance at {t} s is not within the run (--duration {} s)",
                req.duration_s
            ));
        }
    }
    for (t, _) in &req.disturbances {
        let m = mass_at(cfg.mass_kg, &req.disturbances, *t);
        if m <= 0.0 {
            return Err(format!(
                "--disturbance: after the change at {t} s the hung mass would be {m} kg; it must \
                 stay above zero"
            ));
        }
    }
    let supply = GaugePressure(cfg.supply.pa() - ATMOSPHERE_PA);
    for (i, (t, x)) in req.setpoints.iter().enumerate() {
        let end = req.setpoints.get(i + 1).map_or(req.duration_s, |s| s.0);
        let heaviest = std::iter::once(*t)
            .chain(
                req.disturbances
                    .iter()
                    .map(|d| d.0)
                    .filter(|d| *d > *t && *d < end),
            )
            .map(|tt| mass_at(cfg.mass_kg, &req.disturbances, tt))
            .fold(0.0, f64::max);
        let eq = hanging_equilibrium(
            ModelId::ForceBased.model(),
            &req.muscle,
            supply,
            heaviest,
            cfg.deflated_length_m,
        )
        .map_err(|e| format!("the reachable contraction at {heaviest} kg: {e}"))?;
        if *x > eq.contraction_m {
            return Err(format!(
                "--setpoints: {} cm at {t} s is beyond reach: with {heaviest} kg hung, the muscle \
                 contracts 0 … {:.2} cm at the supply {:.0} kPa (static equilibrium, force-based \
                 model)",
                x * 100.0,
                eq.contraction_m * 100.0,
                supply.0 / 1e3
            ));
        }
    }
    Ok(())
}

/// The closed-loop run of a request with the gains it resolves to.
pub struct Outcome {
    /// The run.
    pub result: ControlledResult,
    /// The gains used.
    pub gains: Gains,
    /// The tuning, for `--tune auto`.
    pub tuning: Option<Tuning>,
}

/// Run the request (after [`check`]).
pub fn run_loop(req: &ControlRequest) -> Result<Outcome, String> {
    let (gains, tuning) = match &req.gains {
        GainSource::Given(g) => (*g, None),
        GainSource::Auto {
            zeta,
            wn_contraction,
            wn_relaxation,
        } => {
            let t = super::tune::auto_tune(
                &req.muscle,
                &req.config,
                *zeta,
                *wn_contraction,
                *wn_relaxation,
            )?;
            (t.gains, Some(t))
        }
    };
    let plan = ControlPlan {
        duration_s: req.duration_s,
        period_s: req.period_s,
        mass_changes: req
            .disturbances
            .iter()
            .map(|(t, _)| (*t, mass_at(req.config.mass_kg, &req.disturbances, *t)))
            .collect(),
    };
    let mut cfg = req.config.clone();
    cfg.sample_interval_s = dynamics::default_sample_interval(req.duration_s);
    let periods = (req.duration_s / req.period_s).ceil() as usize;
    cfg.max_steps = dynamics::MAX_STEPS.max(30 * periods);
    let mut ctrl = TwoValvePid::new(gains, req.period_s, req.setpoints.clone());
    let result = dynamics::simulate_controlled(&req.muscle, &cfg, &plan, &mut ctrl)
        .map_err(|e: SimError| e.to_string())?;
    Ok(Outcome {
        result,
        gains,
        tuning,
    })
}

/// The figures of one setpoint step.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepReport {
    /// When the setpoint changed, s.
    pub at_s: f64,
    /// The new setpoint, cm.
    pub target_cm: f64,
    /// 10–90 % rise time, s.
    pub rise_time_s: Option<f64>,
    /// Overshoot, % of the step.
    pub overshoot_pct: f64,
    /// Settling time into ± 1 mm, s.
    pub settling_time_s: Option<f64>,
    /// |x − r| at the end of the window, cm.
    pub steady_error_cm: f64,
}

/// The figures of one mass change.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct DisturbanceReport {
    /// When the mass changed, s.
    pub at_s: f64,
    /// The change, kg.
    pub mass_change_kg: f64,
    /// Largest |x − r| until the next change, cm.
    pub peak_deviation_cm: f64,
    /// Time back into ± 1 mm for good, s.
    pub recovery_time_s: Option<f64>,
}

/// The times of every setpoint change and mass change, s.
fn events(req: &ControlRequest) -> Vec<f64> {
    req.setpoints
        .iter()
        .map(|p| p.0)
        .chain(req.disturbances.iter().map(|d| d.0))
        .collect()
}

/// The (time s, contraction m) samples from `t0` until the next of `events` after it: the window
/// a step's or a disturbance's figures are read in.
fn window(samples: &[dynamics::Sample], t0: f64, events: &[f64]) -> Vec<(f64, f64)> {
    let end = events
        .iter()
        .copied()
        .filter(|t| *t > t0 + 1e-9)
        .fold(f64::INFINITY, f64::min);
    samples
        .iter()
        .filter(|p| p.t_s >= t0 - 1e-9 && p.t_s < end - 1e-9)
        .map(|p| (p.t_s, p.contraction_m))
        .collect()
}

/// The step figures of a run (see the module documentation).
pub fn steps(req: &ControlRequest, res: &ControlledResult) -> Vec<StepReport> {
    let s = &res.sim.samples;
    let mut out = Vec::new();
    let events = events(req);
    for (i, (t0, target)) in req.setpoints.iter().enumerate() {
        let prev = if i == 0 { 0.0 } else { req.setpoints[i - 1].1 };
        let w = window(s, *t0, &events);
        let Some(last) = w.last() else { continue };
        let step = target - prev;
        let dir = if step >= 0.0 { 1.0 } else { -1.0 };
        let first = |f: f64| {
            w.iter()
                .find(|(_, x)| (x - prev) * dir >= f * step.abs())
                .map(|(t, _)| *t)
        };
        let rise = if step == 0.0 {
            None
        } else {
            first(0.1).zip(first(0.9)).map(|(a, b)| b - a)
        };
        let over = w
            .iter()
            .map(|(_, x)| (x - target) * dir)
            .fold(0.0, f64::max);
        out.push(StepReport {
            at_s: *t0,
            target_cm: r(target * 100.0, 4),
            rise_time_s: rise.map(|v| r(v, 3)),
            overshoot_pct: if step == 0.0 {
                0.0
            } else {
                r(over / step.abs() * 100.0, 2)
            },
            settling_time_s: settle(&w, |_| *target, *t0).map(|v| r(v, 3)),
            steady_error_cm: r((last.1 - target).abs() * 100.0, 4),
        });
    }
    out
}

/// Time from `t0` to the last sample outside ± [`SETTLE_BAND_M`] of the reference (`None`:
/// outside at the end).
fn settle(w: &[(f64, f64)], reference: impl Fn(f64) -> f64, t0: f64) -> Option<f64> {
    let last_out = w
        .iter()
        .rposition(|(t, x)| (x - reference(*t)).abs() > SETTLE_BAND_M);
    match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < w.len() => Some(w[i + 1].0 - t0),
        Some(_) => None,
    }
}

/// The disturbance figures of a run.
pub fn disturbances(req: &ControlRequest, res: &ControlledResult) -> Vec<DisturbanceReport> {
    let s = &res.sim.samples;
    let events = events(req);
    req.disturbances
        .iter()
        .map(|(t0, dm)| {
            let w = window(s, *t0, &events);
            let reference = |t: f64| setpoint_at(&req.setpoints, t);
            let peak = w
                .iter()
                .map(|(t, x)| (x - reference(*t)).abs())
                .fold(0.0, f64::max);
            DisturbanceReport {
                at_s: *t0,
                mass_change_kg: *dm,
                peak_deviation_cm: r(peak * 100.0, 4),
                recovery_time_s: settle(&w, reference, *t0).map(|v| r(v, 3)),
            }
        })
        .collect()
}

fn csv(req: &ControlRequest, res: &ControlledResult, period: f64) -> String {
    let mut out = String::from(
        "t_s,setpoint_cm,contraction_cm,pressure_kpa,inlet_opening,exhaust_opening,mass_kg\n",
    );
    for (s, mass) in res.sim.samples.iter().zip(&res.sample_mass_kg) {
        let k = ((s.t_s / period + 1e-9).floor() as usize).min(res.commands.len() - 1);
        let c = res.commands[k];
        let (i, e) = match c.kind {
            PhaseKind::Inflate => (c.opening, 0.0),
            PhaseKind::Exhaust => (0.0, c.opening),
            PhaseKind::Hold => (0.0, 0.0),
        };
        let _ = writeln!(
            out,
            "{:.4},{:.4},{:.5},{:.4},{:.5},{:.5},{}",
            s.t_s,
            setpoint_at(&req.setpoints, s.t_s) * 100.0,
            s.contraction_m * 100.0,
            s.pressure_pa / 1e3,
            i,
            e,
            r(*mass, 6)
        );
    }
    out
}

fn pid_json(p: &crate::control::pid::Pid) -> serde_json::Value {
    json!({"kp": p.kp, "ki": p.ki, "kd": p.kd})
}

/// The gains file (`gains.json`) format: what `--gains FILE` reads.
pub fn gains_json(g: &Gains) -> serde_json::Value {
    json!({
        "units": {"error": "m", "output": "valve opening (0-1)"},
        "contraction": pid_json(&g.contraction),
        "relaxation": pid_json(&g.relaxation),
    })
}

/// Read a gains file: `{"contraction": {"kp","ki","kd"}, "relaxation": {…}}` with the error in m
/// and the outputs valve openings (0…1), as `bpm control simulate` writes it.
pub fn parse_gains(file: &str, text: &str) -> Result<Gains, String> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| format!("{file}: not JSON: {e}"))?;
    let pid = |key: &str| -> Result<crate::control::pid::Pid, String> {
        let o = v.get(key).ok_or_else(|| {
            format!(
                "{file}: no key \"{key}\"; e.g. {{\"contraction\": {{\"kp\": 40, \"ki\": 8, \
                 \"kd\": 5}}, \"relaxation\": {{\"kp\": -40, \"ki\": -8, \"kd\": -5}}}}"
            )
        })?;
        let g = |k: &str| {
            o.get(k)
                .and_then(|x| x.as_f64())
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("{file}: \"{key}.{k}\" must be a finite number"))
        };
        Ok(crate::control::pid::Pid {
            kp: g("kp")?,
            ki: g("ki")?,
            kd: g("kd")?,
        })
    };
    Ok(Gains {
        contraction: pid("contraction")?,
        relaxation: pid("relaxation")?,
    })
}

/// The result files: `timeseries.csv`, `summary.json`, `gains.json`, `chart.svg`, `chart.png`.
pub fn files(req: &ControlRequest, o: &Outcome) -> Result<Vec<(String, Vec<u8>)>, String> {
    let res = &o.result;
    let steps = steps(req, res);
    let dist = disturbances(req, res);
    let tuning = o.tuning.as_ref().map(tuning_json);
    let cfg = &req.config;
    let summary = json!({
        "muscle": req.source,
        "supply_kpa": r((cfg.supply.pa() - ATMOSPHERE_PA) / 1e3, 3),
        "mass_kg": cfg.mass_kg,
        "effective_inlet_area_cm2": r(cfg.inlet_area_m2 * 1e4, 7),
        "effective_exhaust_area_cm2": r(cfg.exhaust_area_m2 * 1e4, 7),
        "sample_time_s": req.period_s,
        "duration_s": req.duration_s,
        "settle_band_cm": SETTLE_BAND_M * 100.0,
        "gains": gains_json(&o.gains),
        "tuning": tuning,
        "steps": steps,
        "disturbances": dist,
        "steps_integrated": res.sim.steps,
    });
    let mut files = vec![
        (
            "timeseries.csv".to_string(),
            csv(req, res, req.period_s).into_bytes(),
        ),
        (
            "summary.json".to_string(),
            (serde_json::to_string_pretty(&summary).expect("json") + "\n").into_bytes(),
        ),
        (
            "gains.json".to_string(),
            (serde_json::to_string_pretty(&gains_json(&o.gains)).expect("json") + "\n")
                .into_bytes(),
        ),
    ];
    let setpoint = setpoint_series(req, res);
    let openings = openings_series(req, res);
    files.extend(
        crate::chart::control::render(
            &res.sim,
            &setpoint,
            &openings,
            &res.sample_mass_kg,
            &req.source,
        )
        .map_err(|e| e.to_string())?,
    );
    Ok(files)
}

/// The `tuning` block of `summary.json`: the identification steps and, per valve, the plant,
/// its fit, warnings and the designed loop's poles.
fn tuning_json(t: &super::tune::Tuning) -> serde_json::Value {
    let ph = |p: &super::tune::TunedPhase| {
        json!({
            "plant": p.plant.to_string(),
            "fit_pct": p.identification.train.fit_pct.map(|v| r(v, 2)),
            "warnings": p.identification.warnings,
            "closed_loop_poles": p.design.poles.iter().map(|z| json!({"re": z.re, "im": z.im})).collect::<Vec<_>>(),
            "separation": r(p.design.separation, 4),
        })
    };
    json!({
        "step_opening": super::tune::STEP_OPENING,
        "step_s": super::tune::STEP_S,
        "dt_s": super::tune::IDENTIFY_DT_S,
        "contraction": ph(&t.contraction),
        "relaxation": ph(&t.relaxation),
    })
}

/// The setpoint at every sample, (t s, m).
fn setpoint_series(req: &ControlRequest, res: &ControlledResult) -> Vec<(f64, f64)> {
    res.sim
        .samples
        .iter()
        .map(|s| (s.t_s, setpoint_at(&req.setpoints, s.t_s)))
        .collect()
}

/// The valve openings at every sample, (t s, inlet, exhaust).
fn openings_series(req: &ControlRequest, res: &ControlledResult) -> Vec<(f64, f64, f64)> {
    res.sim
        .samples
        .iter()
        .map(|s| {
            let k = ((s.t_s / req.period_s + 1e-9).floor() as usize).min(res.commands.len() - 1);
            let c = res.commands[k];
            match c.kind {
                PhaseKind::Inflate => (s.t_s, c.opening, 0.0),
                PhaseKind::Exhaust => (s.t_s, 0.0, c.opening),
                PhaseKind::Hold => (s.t_s, 0.0, 0.0),
            }
        })
        .collect()
}

//! A muscle lifting a hanging mass on its valves (thesis chapter 7, appendix B).
//!
//! States: middle braid angle θ (rad), contraction velocity v (m/s, positive shortening), gas
//! pressure P (absolute, Pa), gas mass M (kg), and the running totals of mass in and out, the
//! exergy delivered and the work of friction.
//!
//! - Geometry: the frustum-end model at θ gives the length L(θ) and the gas volume V(θ) (7-5,
//!   Table 4-1 on the inner diameters); dL/dθ and dV/dθ are analytic. Using θ as the state avoids
//!   an inverse-geometry root find per evaluation: dθ/dt = −v / (dL/dθ).
//! - Valves: orifice flow (B-8…B-12, [`valve`](super::valve)) from the supply into the muscle and
//!   from the muscle to the atmosphere, with effective areas scaled by the schedule's opening.
//! - Pressure (7-13, polytropic): dP/dt = (n_g / V)(R T_in W_in − R T_gas W_out) − n_g (P / V) dV/dt,
//!   with all pressures absolute (MODEL_NOTES). Gas entering carries the supply temperature, gas
//!   leaving the gas temperature T_gas = P V / (M R); for n_g = 1 the gas stays at the supply
//!   temperature and P V = M R T holds exactly.
//! - Motion (7-2, 7-3): m dv/dt = F_0 − m g − f, with F_0 the lossless part of the force-based
//!   model at the current P and θ and the friction of [`friction`](super::friction) with μ_d,
//!   smoothed as μ_d tanh(K_f v) while sliding (7-20, 7-21). At rest the friction is static
//!   (μ_s): the mass sticks while |F_0 − m g| ≤ f_s, which is what makes the end of a slow inflation
//!   agree with the static equilibrium ([`hanging_equilibrium`](super::equilibrium)).
//! - Hard stops: the full-contraction limit of the frustum geometry (the cones lie flat at the
//!   jammed diameter) and the deflated length below which the hung mass cannot pull the braid.
//! - Integration: Dormand–Prince 5(4) with error control ([`ode`](super::ode)); events (valve
//!   phase changes, stick/slip transitions, stops) are located by halving the step until it is
//!   below 10 µs, and samples are written at a fixed interval.

use super::force::ForceBased;
use super::geometry::{self, Shape};
use super::ode::{Tolerances, dp_step};
use super::valve::{R_AIR, mass_flow};
use super::{ATMOSPHERE_PA, AbsolutePressure, GRAVITY, ModelError, Muscle};
use crate::units::{Dimension, format_si};
use thiserror::Error;

/// What the valves do during one phase of the schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PhaseKind {
    /// Inlet open, exhaust closed.
    Inflate,
    /// Both closed.
    Hold,
    /// Inlet closed, exhaust open.
    Exhaust,
}

/// One phase of a valve schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Phase {
    /// What the valves do.
    pub kind: PhaseKind,
    /// Duration, s.
    pub duration_s: f64,
    /// Opening of the active valve, 0…1 (a proportional valve's command; 1 = fully open).
    pub opening: f64,
}

/// A simulation request. Pressures absolute where typed so; areas m²; lengths m.
#[derive(Clone, Debug, PartialEq)]
pub struct SimConfig {
    /// Supply pressure (absolute).
    pub supply: AbsolutePressure,
    /// Hanging mass, kg.
    pub mass_kg: f64,
    /// Inlet valve effective area when fully open, m².
    pub inlet_area_m2: f64,
    /// Exhaust valve effective area when fully open, m².
    pub exhaust_area_m2: f64,
    /// The valve schedule, in order.
    pub schedule: Vec<Phase>,
    /// Polytropic index n_g, 1…1.4.
    pub polytropic_index: f64,
    /// Supply and ambient temperature, K.
    pub temperature_k: f64,
    /// Friction smoothing K_f of (7-21), s/m: `Some(K_f)` uses μ_d tanh(K_f v) while sliding, as
    /// the thesis does; `None` (the default) uses Coulomb friction μ_d sign(v), which the
    /// stick/slip events make exact.
    pub friction_sharpness: Option<f64>,
    /// Deflated length with the mass hung (the start), m.
    pub deflated_length_m: f64,
    /// Sample interval of the output, s.
    pub sample_interval_s: f64,
}

/// Window over which the reported peak velocity is read from the contraction curve, s.
pub const VELOCITY_WINDOW_S: f64 = 0.1;

/// One output sample. SI; pressure gauge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t_s: f64,
    /// Muscle gauge pressure, Pa.
    pub pressure_pa: f64,
    /// Overall length, m.
    pub length_m: f64,
    /// Contraction from the deflated length, m.
    pub contraction_m: f64,
    /// Contraction velocity, m/s.
    pub velocity_m_s: f64,
    /// Muscle force (lossless part minus friction), N.
    pub force_n: f64,
    /// Mass flow in through the inlet, kg/s.
    pub inflow_kg_s: f64,
    /// Mass flow out through the exhaust, kg/s.
    pub outflow_kg_s: f64,
    /// Index of the schedule phase.
    pub phase: usize,
}

/// Energy bookkeeping in the spirit of Table A-3, J.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Energy {
    /// Exergy of the air delivered by the supply, ∫ W_in R T ln(P_s / P_atm) dt.
    pub input_j: f64,
    /// Exergy of the gas in the muscle at the end of inflation, P V ln(P / P_atm) − (P − P_atm) V.
    pub stored_j: f64,
    /// Potential energy given to the mass, m g x.
    pub potential_j: f64,
    /// Work of friction.
    pub friction_j: f64,
    /// input − stored − potential (friction, throttling in the valve, heat).
    pub lost_j: f64,
    /// lost / input, %.
    pub lost_pct: f64,
}

/// The result of a simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimResult {
    /// Samples at the fixed interval.
    pub samples: Vec<Sample>,
    /// Contraction at the end of the first inflation (or of the run), m.
    pub steady_contraction_m: f64,
    /// Largest contraction velocity read as the slope of the sampled contraction over
    /// [`VELOCITY_WINDOW_S`], the way a contraction curve such as Fig. 3-8 is read, m/s.
    pub peak_velocity_m_s: f64,
    /// Largest instantaneous contraction velocity, m/s (includes the stick–slip jerks of an
    /// undamped Coulomb contact, which a real, highly damped muscle smooths out; thesis 3.7).
    pub peak_instantaneous_velocity_m_s: f64,
    /// 10–90 % rise time of the contraction during the first inflation, s.
    pub rise_time_s: Option<f64>,
    /// Air taken from the supply, kg.
    pub air_used_kg: f64,
    /// Gas mass in the muscle at the end minus at the start, kg.
    pub gas_mass_change_kg: f64,
    /// Integrated inflow minus outflow, kg.
    pub net_flow_kg: f64,
    /// Energy bookkeeping.
    pub energy: Energy,
    /// Accepted integration steps.
    pub steps: usize,
}

/// Why a simulation cannot run. Messages say what is wrong and what would be right.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimError {
    /// An input out of range.
    #[error("{0}")]
    Input(String),
    /// The load is too heavy for the muscle at the supply pressure.
    #[error(
        "the muscle cannot lift {mass_kg} kg ({weight_n:.1} N) at the supply pressure: at its deflated length it pulls at most {max_force_n:.1} N there (friction included)"
    )]
    CannotLift {
        /// The load, kg.
        mass_kg: f64,
        /// Its weight, N.
        weight_n: f64,
        /// The most the muscle gives at the supply pressure at the deflated length, N.
        max_force_n: f64,
    },
    /// The geometry failed (an internal error for a valid muscle).
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// Finite and strictly positive.
fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

fn check(cfg: &SimConfig) -> Result<(), SimError> {
    let bad = |s: String| Err(SimError::Input(s));
    let q = format_si;
    if !pos(cfg.supply.pa() - ATMOSPHERE_PA) {
        return bad(format!(
            "supply pressure {} (absolute) is not above the atmosphere (101.3 kPa); give a supply above the atmosphere, e.g. 207 kPa gauge",
            q(cfg.supply.pa(), Dimension::Pressure)
        ));
    }
    if !pos(cfg.mass_kg) {
        return bad(format!(
            "mass {} must be greater than zero, e.g. 4.6 kg",
            q(cfg.mass_kg, Dimension::Mass)
        ));
    }
    if !pos(cfg.inlet_area_m2) {
        return bad(format!(
            "inlet area {} must be greater than zero, e.g. 0.00258 cm2",
            q(cfg.inlet_area_m2, Dimension::Area)
        ));
    }
    if !(cfg.exhaust_area_m2.is_finite() && cfg.exhaust_area_m2 >= 0.0) {
        return bad(format!(
            "exhaust area {} must not be negative, e.g. 0.00258 cm2",
            q(cfg.exhaust_area_m2, Dimension::Area)
        ));
    }
    if !(1.0..=1.4).contains(&cfg.polytropic_index) {
        return bad(format!(
            "polytropic index {} is outside 1.0 (isothermal) … 1.4 (adiabatic)",
            cfg.polytropic_index
        ));
    }
    if cfg.schedule.is_empty()
        || cfg
            .schedule
            .iter()
            .any(|p| !pos(p.duration_s) || !(0.0..=1.0).contains(&p.opening))
    {
        return bad("the schedule needs at least one phase, each with a positive duration and an opening within 0…100 %".into());
    }
    if !pos(cfg.sample_interval_s)
        || !pos(cfg.temperature_k)
        || cfg.friction_sharpness.is_some_and(|k| !pos(k))
    {
        return bad(
            "sample interval, temperature and friction sharpness must be greater than zero".into(),
        );
    }
    Ok(())
}

const S_THETA: usize = 0;
const S_V: usize = 1;
const S_P: usize = 2;
const S_M: usize = 3;
const S_MIN: usize = 4;
const S_MOUT: usize = 5;
const S_EIN: usize = 6;
const S_EF: usize = 7;
const S_AIR: usize = 8;
const NS: usize = 9;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Slip,
    Stick,
}

struct Eval {
    shape: Shape,
    lossless_n: f64,
    static_friction_n: f64,
    dynamic_friction_n: f64,
    w_in: f64,
    w_out: f64,
    t_gas: f64,
}

struct Model<'a> {
    m: &'a Muscle,
    cfg: &'a SimConfig,
    weight: f64,
    mu_ratio: f64,
    /// Direction of the slip that just started (+1 contracting), for the friction sign at v = 0.
    direction: std::cell::Cell<f64>,
}

impl Model<'_> {
    /// Sliding friction, N (positive opposes contraction).
    fn friction(&self, f_d: f64, v: f64, mode: Mode) -> f64 {
        match (mode, self.cfg.friction_sharpness) {
            (Mode::Stick, _) => 0.0,
            (Mode::Slip, Some(k)) => f_d * (k * v).tanh(),
            // The slip direction is fixed for the whole slip phase, so that no stage of a step sees
            // the sign flip; a velocity reaching zero is an event that ends the phase.
            (Mode::Slip, None) => f_d * self.direction.get(),
        }
    }

    fn eval(&self, y: &[f64; NS], phase: &Phase) -> Eval {
        let shape = geometry::frustum_shape(self.m, y[S_THETA]).unwrap_or_else(|_| {
            // The step is rejected by non-finite derivatives and retried smaller.
            let mut s = geometry::frustum_shape(self.m, 0.5)
                .expect("a valid muscle has a shape at 0.5 rad");
            s.gas_volume_m3 = f64::NAN;
            s
        });
        let p = y[S_P];
        let (hoop, long, fric) = ForceBased::prepare(self.m, shape).terms(p - ATMOSPHERE_PA);
        let t_s = self.cfg.temperature_k;
        let t_gas = p * shape.gas_volume_m3 / (y[S_M] * R_AIR);
        let (a_in, a_out) = match phase.kind {
            PhaseKind::Inflate => (self.cfg.inlet_area_m2 * phase.opening, 0.0),
            PhaseKind::Hold => (0.0, 0.0),
            PhaseKind::Exhaust => (0.0, self.cfg.exhaust_area_m2 * phase.opening),
        };
        let atm = AbsolutePressure(ATMOSPHERE_PA);
        Eval {
            shape,
            lossless_n: hoop - long,
            static_friction_n: fric,
            dynamic_friction_n: fric * self.mu_ratio,
            w_in: mass_flow(a_in, self.cfg.supply, t_s, AbsolutePressure(p), t_gas),
            w_out: mass_flow(a_out, AbsolutePressure(p), t_gas, atm, t_s),
            t_gas,
        }
    }

    fn rhs(&self, y: &[f64; NS], phase: &Phase, mode: Mode) -> [f64; NS] {
        let e = self.eval(y, phase);
        let n_g = self.cfg.polytropic_index;
        let t_s = self.cfg.temperature_k;
        let v = if mode == Mode::Slip { y[S_V] } else { 0.0 };
        let dtheta = -v / e.shape.dlength_dtheta;
        let dvol = e.shape.dgas_volume_dtheta * dtheta;
        let vol = e.shape.gas_volume_m3;
        let t_in = if e.w_in >= 0.0 { t_s } else { e.t_gas };
        let t_out = if e.w_out >= 0.0 { e.t_gas } else { t_s };
        let dp = n_g / vol * (R_AIR * t_in * e.w_in - R_AIR * t_out * e.w_out)
            - n_g * y[S_P] / vol * dvol;
        let friction = self.friction(e.dynamic_friction_n, v, mode);
        let dv = if mode == Mode::Slip {
            (e.lossless_n - self.weight - friction) / self.cfg.mass_kg
        } else {
            0.0
        };
        let exergy = R_AIR * t_s * (self.cfg.supply.pa() / ATMOSPHERE_PA).ln();
        let mut d = [0.0; NS];
        d[S_THETA] = dtheta;
        d[S_V] = dv;
        d[S_P] = dp;
        d[S_M] = e.w_in - e.w_out;
        d[S_MIN] = e.w_in;
        d[S_MOUT] = e.w_out;
        d[S_AIR] = e.w_in.max(0.0);
        d[S_EIN] = e.w_in.max(0.0) * exergy;
        d[S_EF] = friction * v;
        d
    }
}

/// Simulate muscle `m` lifting the mass of `cfg` through its valve schedule.
pub fn simulate(m: &Muscle, cfg: &SimConfig) -> Result<SimResult, SimError> {
    check(cfg)?;
    let (lo, hi) = geometry::frustum_angle_range(m)?;
    let theta0 = geometry::frustum_angle_at_length(m, cfg.deflated_length_m)
        .map_err(|e| SimError::Input(format!("deflated length: {e}")))?;
    let weight = cfg.mass_kg * GRAVITY;
    // Can the muscle lift the load at all? Static force at the supply pressure at the start.
    let start = geometry::frustum_shape(m, theta0)?;
    let p_supply_g = cfg.supply.pa() - ATMOSPHERE_PA;
    let best = ForceBased::prepare(m, start).force(p_supply_g, super::Motion::Contracting);
    if best <= weight {
        return Err(SimError::CannotLift {
            mass_kg: cfg.mass_kg,
            weight_n: weight,
            max_force_n: best,
        });
    }
    let model = Model {
        m,
        cfg,
        weight,
        direction: std::cell::Cell::new(1.0),
        mu_ratio: if m.braid.friction_static > 0.0 {
            m.braid.friction_dynamic / m.braid.friction_static
        } else {
            0.0
        },
    };
    let tol = Tolerances {
        rtol: 1e-7,
        atol: 1e-9,
        max_step: 0.01,
    };
    let mut y = [0.0; NS];
    y[S_THETA] = theta0;
    y[S_P] = ATMOSPHERE_PA;
    y[S_M] = ATMOSPHERE_PA * start.gas_volume_m3 / (R_AIR * cfg.temperature_k);
    let m0 = y[S_M];
    let l0 = start.length_m;
    let theta_stop = hi - 1e-6 * (hi - lo);
    let mut mode = Mode::Stick;
    let mut t = 0.0;
    let mut h: f64 = 1e-4;
    let mut samples = Vec::new();
    let mut next_sample = 0.0;
    let mut steps = 0;
    let mut peak_v: f64 = 0.0;
    let mut first_inflation_end: Option<(f64, [f64; NS])> = None;
    let mut phase_start = 0.0;
    let dt_event = 1e-5;
    let sample =
        |t: f64, y: &[f64; NS], phase_idx: usize, mode: Mode, samples: &mut Vec<Sample>| {
            let ph = &cfg.schedule[phase_idx];
            let e = model.eval(y, ph);
            let v = if mode == Mode::Slip { y[S_V] } else { 0.0 };
            // While stuck, static friction takes up the difference and the load sees its own weight.
            let force = match mode {
                Mode::Slip => e.lossless_n - model.friction(e.dynamic_friction_n, v, mode),
                Mode::Stick => e
                    .lossless_n
                    .clamp(weight - e.static_friction_n, weight + e.static_friction_n),
            };
            samples.push(Sample {
                t_s: t,
                pressure_pa: y[S_P] - ATMOSPHERE_PA,
                length_m: e.shape.length_m,
                contraction_m: l0 - e.shape.length_m,
                velocity_m_s: v,
                force_n: force,
                inflow_kg_s: e.w_in,
                outflow_kg_s: e.w_out,
                phase: phase_idx,
            });
        };
    for (pi, phase) in cfg.schedule.iter().enumerate() {
        let t_end = phase_start + phase.duration_s;
        while t < t_end - 1e-12 {
            if t >= next_sample - 1e-12 {
                sample(t, &y, pi, mode, &mut samples);
                next_sample += cfg.sample_interval_s;
            }
            let limit = (t_end - t).min(next_sample - t).max(1e-12);
            let mut step = h.min(tol.max_step).min(limit);
            let (y_new, err) = loop {
                let (y_new, err) = dp_step(
                    &mut |_, yy: &[f64; NS]| model.rhs(yy, phase, mode),
                    t,
                    &y,
                    step,
                    &tol,
                );
                if y_new.iter().all(|v| v.is_finite()) && err <= 1.0 {
                    break (y_new, err);
                }
                step *= if err.is_finite() {
                    (0.9 * err.powf(-0.25)).clamp(0.1, 0.5)
                } else {
                    0.1
                };
                if step < 1e-13 {
                    return Err(SimError::Model(ModelError::Numerical(format!(
                        "step size underflow at t = {t:.6} s"
                    ))));
                }
            };
            // Events inside this step: locate by halving.
            let e_new = model.eval(&y_new, phase);
            let net_new = e_new.lossless_n - weight;
            let event = match mode {
                Mode::Slip => {
                    (y[S_V] > 0.0 && y_new[S_V] <= 0.0)
                        || (y[S_V] < 0.0 && y_new[S_V] >= 0.0)
                        || y_new[S_THETA] >= theta_stop
                        || y_new[S_THETA] <= theta0
                }
                Mode::Stick => {
                    let at_top = y[S_THETA] >= theta_stop;
                    let at_bottom = y[S_THETA] <= theta0 + 1e-12;
                    (net_new > e_new.static_friction_n && !at_top)
                        || (net_new < -e_new.static_friction_n && !at_bottom)
                }
            };
            if event && step > dt_event {
                h = step * 0.5;
                continue;
            }
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            h = (step * grow).max(1e-9);
            t += step;
            y = y_new;
            steps += 1;
            // Apply the event (mode switch, stops) at the located instant.
            match mode {
                Mode::Slip => {
                    if y[S_THETA] >= theta_stop {
                        y[S_THETA] = theta_stop;
                        y[S_V] = 0.0;
                        mode = Mode::Stick;
                    } else if y[S_THETA] <= theta0 {
                        y[S_THETA] = theta0;
                        y[S_V] = 0.0;
                        mode = Mode::Stick;
                    } else if event {
                        let e = model.eval(&y, phase);
                        let net = e.lossless_n - weight;
                        y[S_V] = 0.0;
                        if net.abs() <= e.static_friction_n {
                            mode = Mode::Stick;
                        } else {
                            model.direction.set(net.signum());
                        }
                    }
                }
                Mode::Stick => {
                    if event {
                        mode = Mode::Slip;
                        y[S_V] = 0.0;
                        model
                            .direction
                            .set(if model.eval(&y, phase).lossless_n > weight {
                                1.0
                            } else {
                                -1.0
                            });
                    }
                }
            }
            if mode == Mode::Slip {
                peak_v = peak_v.max(y[S_V]);
            }
        }
        t = t_end;
        phase_start = t_end;
        if phase.kind == PhaseKind::Inflate && first_inflation_end.is_none() {
            first_inflation_end = Some((t, y));
        }
    }
    let last_phase = cfg.schedule.len() - 1;
    if t >= next_sample - 1e-9 {
        sample(t, &y, last_phase, mode, &mut samples);
    }
    let (_, y_inf) = first_inflation_end.unwrap_or((t, y));
    let s_inf = geometry::frustum_shape(m, y_inf[S_THETA])?;
    let steady = l0 - s_inf.length_m;
    let rise_time_s = rise_time(&samples, steady, cfg);
    let p_inf = y_inf[S_P];
    let v_inf = s_inf.gas_volume_m3;
    let stored = p_inf * v_inf * (p_inf / ATMOSPHERE_PA).ln() - (p_inf - ATMOSPHERE_PA) * v_inf;
    let potential = weight * steady;
    let input = y_inf[S_EIN];
    let lost = input - stored - potential;
    let peak_velocity_m_s = windowed_peak(&samples, cfg.sample_interval_s);
    Ok(SimResult {
        samples,
        steady_contraction_m: steady,
        peak_velocity_m_s,
        peak_instantaneous_velocity_m_s: peak_v,
        rise_time_s,
        air_used_kg: y[S_AIR],
        gas_mass_change_kg: y[S_M] - m0,
        net_flow_kg: y[S_MIN] - y[S_MOUT],
        energy: Energy {
            input_j: input,
            stored_j: stored,
            potential_j: potential,
            friction_j: y_inf[S_EF],
            lost_j: lost,
            lost_pct: if input > 0.0 {
                lost / input * 100.0
            } else {
                0.0
            },
        },
        steps,
    })
}

/// Largest slope of the contraction over [`VELOCITY_WINDOW_S`], m/s.
fn windowed_peak(samples: &[Sample], dt: f64) -> f64 {
    let k = ((VELOCITY_WINDOW_S / dt).round() as usize).max(1);
    samples
        .windows(k + 1)
        .map(|w| (w[k].contraction_m - w[0].contraction_m) / (w[k].t_s - w[0].t_s))
        .fold(0.0, f64::max)
}

/// 10–90 % rise time of the contraction within the first inflation phase.
fn rise_time(samples: &[Sample], steady: f64, cfg: &SimConfig) -> Option<f64> {
    if steady <= 0.0 {
        return None;
    }
    let first = cfg
        .schedule
        .iter()
        .position(|p| p.kind == PhaseKind::Inflate)?;
    let within = samples.iter().filter(|s| s.phase == first);
    let mut t10 = None;
    let mut t90 = None;
    for s in within {
        if t10.is_none() && s.contraction_m >= 0.1 * steady {
            t10 = Some(s.t_s);
        }
        if t90.is_none() && s.contraction_m >= 0.9 * steady {
            t90 = Some(s.t_s);
        }
    }
    Some(t90? - t10?)
}

/// One sample of the constant-volume tank test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TankSample {
    /// Time, s.
    pub t_s: f64,
    /// Gauge pressure, Pa.
    pub pressure_pa: f64,
    /// Gas mass, kg.
    pub mass_kg: f64,
    /// Inflow, kg/s.
    pub inflow_kg_s: f64,
}

/// The constant-volume tank test of thesis 7.3 (7-16…7-19): a tank of `volume_m3` at atmospheric
/// pressure filled through the inlet from `supply` (and emptied through the exhaust) by the
/// schedule, with the same valve and gas model as the muscle (dV/dt = 0).
pub fn tank(volume_m3: f64, cfg: &SimConfig) -> Result<Vec<TankSample>, SimError> {
    check(cfg)?;
    if !pos(volume_m3) {
        return Err(SimError::Input(format!(
            "tank volume {} must be greater than zero, e.g. 0.35 L",
            format_si(volume_m3, Dimension::Volume)
        )));
    }
    let t_s = cfg.temperature_k;
    let n_g = cfg.polytropic_index;
    let atm = AbsolutePressure(ATMOSPHERE_PA);
    let flows = |y: &[f64; 2], ph: &Phase| {
        let t_gas = y[0] * volume_m3 / (y[1] * R_AIR);
        let (a_in, a_out) = match ph.kind {
            PhaseKind::Inflate => (cfg.inlet_area_m2 * ph.opening, 0.0),
            PhaseKind::Hold => (0.0, 0.0),
            PhaseKind::Exhaust => (0.0, cfg.exhaust_area_m2 * ph.opening),
        };
        let w_in = mass_flow(a_in, cfg.supply, t_s, AbsolutePressure(y[0]), t_gas);
        let w_out = mass_flow(a_out, AbsolutePressure(y[0]), t_gas, atm, t_s);
        (w_in, w_out, t_gas)
    };
    let tol = Tolerances {
        rtol: 1e-9,
        atol: 1e-9,
        max_step: cfg.sample_interval_s,
    };
    let mut y = [ATMOSPHERE_PA, ATMOSPHERE_PA * volume_m3 / (R_AIR * t_s)];
    let mut out = Vec::new();
    let mut t = 0.0;
    let mut h = 1e-4;
    for ph in &cfg.schedule {
        let t_end = t + ph.duration_s;
        let n = (ph.duration_s / cfg.sample_interval_s).round().max(1.0) as usize;
        for i in 0..n {
            let (w_in, _, _) = flows(&y, ph);
            if out.is_empty() || i > 0 {
                out.push(TankSample {
                    t_s: t,
                    pressure_pa: y[0] - ATMOSPHERE_PA,
                    mass_kg: y[1],
                    inflow_kg_s: w_in,
                });
            }
            let t_next = if i + 1 == n {
                t_end
            } else {
                t + cfg.sample_interval_s
            };
            let rhs = |_: f64, yy: &[f64; 2]| {
                let (w_in, w_out, t_gas) = flows(yy, ph);
                let t_in = if w_in >= 0.0 { t_s } else { t_gas };
                let t_out = if w_out >= 0.0 { t_gas } else { t_s };
                [
                    n_g / volume_m3 * R_AIR * (t_in * w_in - t_out * w_out),
                    w_in - w_out,
                ]
            };
            let (t1, y1, _) = super::ode::integrate(rhs, t, y, t_next, &mut h, &tol, |_, _| true);
            t = t1;
            y = y1;
        }
    }
    let last = cfg.schedule.last().expect("checked non-empty");
    out.push(TankSample {
        t_s: t,
        pressure_pa: y[0] - ATMOSPHERE_PA,
        mass_kg: y[1],
        inflow_kg_s: flows(&y, last).0,
    });
    Ok(out)
}

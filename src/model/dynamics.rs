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
//!   phase changes, stick/slip transitions, stops, a valve falling behind the muscle) are located
//!   by halving the step until it is below 10 µs, and samples are written at a fixed interval.
//! - Stiff valves: the orifice law has an infinite slope at equal pressures (N(r) ∝ √(1 − r)), so
//!   an open valve makes the pressure equation stiff once the pressure has caught up with the
//!   supply (or the atmosphere), and a large valve makes it stiff throughout: explicit steps would
//!   shrink in proportion to the valve area (a 1000 cm² inlet needs some 10⁸ steps per second).
//!   The integrator switches instead: an open valve whose pressure is within
//!   [`VALVE_EQUILIBRIUM_RTOL`] of its upstream side, or that would get there within
//!   [`INSTANT_FILL_S`] at its present flow, *holds* the pressure there (the pressure state is
//!   set to the upstream pressure, the gas mass following the constant-volume solution of (7-13),
//!   M += V ΔP / (n_g R T_in) for inflow and P ∝ M^n_g for outflow), and the valve then passes
//!   exactly the flow that keeps dP/dt = 0 as the volume changes, R T W = P dV/dt. It lets go
//!   (an event) when that flow exceeds what the valve carries across a pressure difference of
//!   [`VALVE_EQUILIBRIUM_RTOL`] of its upstream pressure; the pressure is then integrated again.
//! - Bounds: a run covers at most [`MAX_DURATION_S`], writes at most [`MAX_SAMPLES`] rows (see
//!   [`default_sample_interval`]), and takes at most [`SimConfig::max_steps`] steps
//!   ([`MAX_STEPS`] by default); a request beyond them is refused with [`SimError`], never run
//!   for hours. The peak velocity and the rise time are read on their own grid of
//!   [`ANALYSIS_INTERVAL_S`] (the contraction interpolated between steps), so a coarse output
//!   interval does not coarsen them.
//! - Energy ([`Energy`]): besides the exergy figures of Table A-3, the mechanical work of the
//!   lossless force ∫ F_0 v dt, the friction work ∫ f v dt and the energy absorbed at the hard
//!   stops are integrated as states of their own, so that
//!   ∫ F_0 v dt = ½ m v² + m g x + friction + stops is a balance whose terms are computed apart.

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
    /// Sample interval of the output, s; the schedule may need at most [`MAX_SAMPLES`] rows at
    /// it ([`default_sample_interval`] gives the finest interval that fits).
    pub sample_interval_s: f64,
    /// Budget of accepted integration steps (a count); [`MAX_STEPS`] unless a caller needs a
    /// tighter bound. A run that needs more stops with [`SimError::StepBudget`].
    pub max_steps: usize,
}

/// Window over which the reported peak velocity is read from the contraction curve, s.
pub const VELOCITY_WINDOW_S: f64 = 0.1;

/// Spacing of the grid on which the peak velocity and the rise time are read, s: a tenth of
/// [`VELOCITY_WINDOW_S`], or the sample interval when that is finer. The contraction is
/// interpolated linearly between accepted steps onto it, whatever the output interval.
pub const ANALYSIS_INTERVAL_S: f64 = VELOCITY_WINDOW_S / 10.0;

/// The most rows a simulation writes (the time series, one row per sample; a count). A request
/// whose schedule needs more at its sample interval is refused with [`SimError::TooManySamples`].
pub const MAX_SAMPLES: usize = 20_000;

/// The longest schedule a run may cover, s (about 11.6 days): at 10⁶ s the spacing of the time
/// variable is still 1.2·10⁻¹⁰ s, fine enough for the 10 µs event location; longer requests are
/// refused with [`SimError::TooLong`].
pub const MAX_DURATION_S: f64 = 1.0e6;

/// The default budget of accepted integration steps of one run (a count; about 3 s of work).
pub const MAX_STEPS: usize = 1_000_000;

/// The finest default sample interval, s: what [`default_sample_interval`] returns for a
/// schedule of up to (`MAX_SAMPLES` − 1) × 0.01 s ≈ 200 s.
pub const FINEST_DEFAULT_SAMPLE_S: f64 = 0.01;

/// Relative band (dimensionless, of the upstream absolute pressure) within which an open valve
/// holds the muscle pressure at its upstream pressure: 10⁻⁵ is 3 Pa at a 207 kPa supply.
pub const VALVE_EQUILIBRIUM_RTOL: f64 = 1.0e-5;

/// An open valve that would bring the muscle to its upstream pressure within this time at its
/// present flow is treated as instantaneous (the constant-volume fill is applied at once), s.
pub const INSTANT_FILL_S: f64 = 1.0e-5;

/// Contraction resolution of the record the rise time is read from, m: the record keeps the
/// first instant the contraction enters each 10 µm band, so it stays bounded for any run.
pub const RISE_RESOLUTION_M: f64 = 1.0e-5;

/// Number of rows a schedule of `total_s` (s) writes at a sample interval of `interval_s` (s):
/// one at 0 and one per whole interval after it.
pub fn sample_rows(total_s: f64, interval_s: f64) -> f64 {
    (total_s / interval_s + 1e-9).floor() + 1.0
}

/// The finest sample interval of the series 0.01, 0.02, 0.05, 0.1, … s at which a schedule of
/// `total_s` (s) writes at most [`MAX_SAMPLES`] rows, s: 0.01 s up to about 200 s, 0.5 s for
/// 5000 s, 50 s for 10⁶ s.
pub fn default_sample_interval(total_s: f64) -> f64 {
    if !(total_s.is_finite() && total_s > 0.0) {
        return FINEST_DEFAULT_SAMPLE_S;
    }
    for exp in -2..=308 {
        for mantissa in [1.0, 2.0, 5.0] {
            let dt = mantissa * 10f64.powi(exp);
            if sample_rows(total_s, dt) <= MAX_SAMPLES as f64 {
                return dt;
            }
        }
    }
    total_s
}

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
    /// Magnitude of the friction force the braid exerts while it slides (μ_d, at this pressure
    /// and braid angle), N; the friction work is this force times the sliding distance.
    pub dynamic_friction_n: f64,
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
    /// Work of friction, ∫ f v dt (integrated as a state of its own; never negative).
    pub friction_j: f64,
    /// Work of the lossless muscle force on the load, ∫ F_0 v dt (a state of its own).
    pub mechanical_work_j: f64,
    /// Kinetic energy of the mass, ½ m v², at the end of inflation.
    pub kinetic_j: f64,
    /// Kinetic energy absorbed at the hard stops and at the located velocity reversals (with the
    /// work of setting the state onto the stop), summed when it happens.
    pub impact_j: f64,
    /// input − stored − potential (friction, throttling in the valve, heat, bladder strain
    /// energy, kinetic energy): the one remainder of the bookkeeping.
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
    /// The muscle description admits no shape of the frustum model: its keys contradict each
    /// other (an input error; the reason names the keys).
    #[error("the muscle cannot be simulated: {reason}")]
    Muscle {
        /// What is wrong, naming the muscle keys and what would be right.
        reason: String,
    },
    /// The deflated length (the start) is outside the lengths the muscle can take.
    #[error(
        "deflated length {} is outside the lengths this muscle can take, {}…{} (braid angles {:.2}°…{:.2}°){note}; give a deflated length within that range, e.g. {}",
        format_si(*.length_m, Dimension::Length),
        format_si(*.min_m, Dimension::Length),
        format_si(*.max_m, Dimension::Length),
        .min_deg,
        .max_deg,
        format_si(0.5 * (.min_m + .max_m), Dimension::Length)
    )]
    DeflatedLength {
        /// The length asked for, m.
        length_m: f64,
        /// The shortest length the muscle can start from (just short of its full-contraction
        /// stop), m.
        min_m: f64,
        /// The longest length, m.
        max_m: f64,
        /// Braid angle at the longest length, degrees.
        min_deg: f64,
        /// Braid angle at the shortest length, degrees.
        max_deg: f64,
        /// What limits the range when it is narrower than the jamming angles (names the keys),
        /// starting with "; ", or empty.
        note: String,
    },
    /// The schedule is longer than [`MAX_DURATION_S`].
    #[error(
        "the schedule lasts {} in all, more than the {} a run may cover (beyond it the clock cannot resolve the 10 µs events); give a shorter schedule, e.g. 10 s",
        format_si(*.duration_s, Dimension::Time),
        format_si(MAX_DURATION_S, Dimension::Time)
    )]
    TooLong {
        /// The total duration asked for, s.
        duration_s: f64,
    },
    /// The output would have more than [`MAX_SAMPLES`] rows.
    #[error(
        "a sample interval of {} over the {} schedule would write {rows} rows, more than the {MAX_SAMPLES} a time series may hold; give a sample interval of at least {}, e.g. {}",
        format_si(*.interval_s, Dimension::Time),
        format_si(*.duration_s, Dimension::Time),
        format_si(*.min_interval_s, Dimension::Time),
        format_si(*.min_interval_s, Dimension::Time)
    )]
    TooManySamples {
        /// Rows the request would write (a count).
        rows: f64,
        /// The sample interval asked for, s.
        interval_s: f64,
        /// The total duration of the schedule, s.
        duration_s: f64,
        /// The finest interval that fits ([`default_sample_interval`]), s.
        min_interval_s: f64,
    },
    /// The run needs more integration steps than its budget ([`SimConfig::max_steps`]).
    #[error(
        "the simulation needs more than its budget of {budget} integration steps: it stopped at t = {} of {} after {steps} steps, and the whole run would take about {estimate:.2e}; {hint}",
        format_si(*.t_s, Dimension::Time),
        format_si(*.duration_s, Dimension::Time)
    )]
    StepBudget {
        /// The budget (a count).
        budget: usize,
        /// Time reached, s.
        t_s: f64,
        /// Total duration of the schedule, s.
        duration_s: f64,
        /// Steps taken (a count).
        steps: usize,
        /// Steps the whole run would need at the rate so far (a count).
        estimate: f64,
        /// What made the steps small, and what would fit.
        hint: String,
        /// What made the steps small.
        cause: StiffCause,
    },
    /// The geometry failed (an internal error for a valid muscle).
    #[error(transparent)]
    Model(#[from] ModelError),
}

impl SimError {
    /// Whether the error is the caller's (bad input, exit code 2) rather than internal.
    pub fn is_input(&self) -> bool {
        !matches!(self, SimError::Model(_))
    }
}

/// What used up a run's step budget ([`SimError::StepBudget`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StiffCause {
    /// The pressure dynamics through the inlet valve.
    InletValve,
    /// The pressure dynamics through the exhaust valve.
    ExhaustValve,
    /// The smoothed friction μ_d tanh(K_f v) with a large K_f.
    FrictionSharpness,
    /// Nothing stiff: the schedule is long for the motion it contains.
    Duration,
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
    if cfg.max_steps == 0 {
        return bad("the step budget must be at least one step, e.g. 1000000".into());
    }
    let total: f64 = cfg.schedule.iter().map(|p| p.duration_s).sum();
    if total > MAX_DURATION_S {
        return Err(SimError::TooLong { duration_s: total });
    }
    let rows = sample_rows(total, cfg.sample_interval_s);
    if rows > MAX_SAMPLES as f64 {
        return Err(SimError::TooManySamples {
            rows,
            interval_s: cfg.sample_interval_s,
            duration_s: total,
            min_interval_s: default_sample_interval(total),
        });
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
/// Work of the lossless force, ∫ F_0 v dt.
const S_WM: usize = 9;
const NS: usize = 10;

/// Shortest step to which an event is located by halving, s.
const DT_EVENT_S: f64 = 1e-5;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Slip,
    Stick,
}

/// Whether the pressure of an open valve is integrated or held at the valve's upstream side.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Valve {
    Integrated,
    Held,
}

/// The open valve of a phase.
#[derive(Clone, Copy, Debug)]
struct OpenValve {
    /// The inlet (from the supply) rather than the exhaust (to the atmosphere).
    inlet: bool,
    /// Effective area at the phase's opening, m².
    area_m2: f64,
    /// Absolute pressure on the far side (supply or atmosphere), Pa.
    p_up: f64,
}

/// A shape that makes every derivative NaN: the step that reaches it is rejected and retried
/// smaller.
const NAN_SHAPE: Shape = Shape {
    theta: f64::NAN,
    theta_end: f64::NAN,
    beta: f64::NAN,
    diameter_m: f64::NAN,
    length_m: f64::NAN,
    middle_length_m: f64::NAN,
    cone_length_m: f64::NAN,
    cone_fibre_m: f64::NAN,
    volume_m3: f64::NAN,
    gas_volume_m3: f64::NAN,
    area_m2: f64::NAN,
    dlength_dtheta: f64::NAN,
    dgas_volume_dtheta: f64::NAN,
};

struct Eval {
    shape: Shape,
    lossless_n: f64,
    static_friction_n: f64,
    dynamic_friction_n: f64,
    w_in: f64,
    w_out: f64,
    t_gas: f64,
    /// dV/dt of the gas, m³/s.
    dvol_dt: f64,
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

    /// The valve open in `phase`, if any.
    fn open_valve(&self, phase: &Phase) -> Option<OpenValve> {
        let v = match phase.kind {
            PhaseKind::Inflate => OpenValve {
                inlet: true,
                area_m2: self.cfg.inlet_area_m2 * phase.opening,
                p_up: self.cfg.supply.pa(),
            },
            PhaseKind::Exhaust => OpenValve {
                inlet: false,
                area_m2: self.cfg.exhaust_area_m2 * phase.opening,
                p_up: ATMOSPHERE_PA,
            },
            PhaseKind::Hold => return None,
        };
        (v.area_m2 > 0.0).then_some(v)
    }

    fn eval(&self, y: &[f64; NS], phase: &Phase, mode: Mode, valve: Valve) -> Eval {
        // Outside the valid range the step is rejected by non-finite derivatives.
        let shape = geometry::frustum_shape(self.m, y[S_THETA]).unwrap_or(NAN_SHAPE);
        let p = y[S_P];
        let (hoop, long, fric) = ForceBased::prepare(self.m, shape).terms(p - ATMOSPHERE_PA);
        let t_s = self.cfg.temperature_k;
        let t_gas = p * shape.gas_volume_m3 / (y[S_M] * R_AIR);
        let v = if mode == Mode::Slip { y[S_V] } else { 0.0 };
        let dvol_dt = shape.dgas_volume_dtheta * (-v / shape.dlength_dtheta);
        let open = self.open_valve(phase);
        let (w_in, w_out) = match (valve, open) {
            (Valve::Held, Some(o)) => {
                let w = self.held_flow(p, dvol_dt, t_gas, o);
                if o.inlet { (w, 0.0) } else { (0.0, w) }
            }
            _ => {
                let (a_in, a_out) = match open {
                    Some(o) if o.inlet => (o.area_m2, 0.0),
                    Some(o) => (0.0, o.area_m2),
                    None => (0.0, 0.0),
                };
                let atm = AbsolutePressure(ATMOSPHERE_PA);
                (
                    mass_flow(a_in, self.cfg.supply, t_s, AbsolutePressure(p), t_gas),
                    mass_flow(a_out, AbsolutePressure(p), t_gas, atm, t_s),
                )
            }
        };
        Eval {
            shape,
            lossless_n: hoop - long,
            static_friction_n: fric,
            dynamic_friction_n: fric * self.mu_ratio,
            w_in,
            w_out,
            t_gas,
            dvol_dt,
        }
    }

    /// The flow through `o` that keeps the pressure at `p` as the gas volume changes at
    /// `dvol_dt` (dP/dt = 0 in 7-13: R T W = P dV/dt), kg/s, positive in the valve's forward
    /// direction (into the muscle for the inlet, out of it for the exhaust).
    fn held_flow(&self, p: f64, dvol_dt: f64, t_gas: f64, o: OpenValve) -> f64 {
        let t_s = self.cfg.temperature_k;
        if o.inlet {
            let t_in = if dvol_dt >= 0.0 { t_s } else { t_gas };
            p * dvol_dt / (R_AIR * t_in)
        } else {
            let t_out = if dvol_dt <= 0.0 { t_gas } else { t_s };
            -p * dvol_dt / (R_AIR * t_out)
        }
    }

    /// What `o` carries across a pressure difference of [`VALVE_EQUILIBRIUM_RTOL`] of its
    /// upstream pressure, kg/s.
    fn capacity(&self, o: OpenValve, t_gas: f64) -> f64 {
        let t_s = self.cfg.temperature_k;
        let (p, q) = (o.p_up, o.p_up * (1.0 - VALVE_EQUILIBRIUM_RTOL));
        if o.inlet {
            mass_flow(
                o.area_m2,
                AbsolutePressure(p),
                t_s,
                AbsolutePressure(q),
                t_gas,
            )
        } else {
            let p_in = o.p_up * (1.0 + VALVE_EQUILIBRIUM_RTOL);
            mass_flow(
                o.area_m2,
                AbsolutePressure(p_in),
                t_gas,
                AbsolutePressure(p),
                t_s,
            )
        }
    }

    /// The flow a held valve would have to pass relative to what it carries within the band
    /// (≤ 1: it keeps up), at the state evaluated as `e` with pressure `p`.
    fn demand_ratio(&self, e: &Eval, p: f64, o: OpenValve) -> f64 {
        let need = self.held_flow(p, e.dvol_dt, e.t_gas, o).abs();
        if need == 0.0 {
            0.0
        } else {
            need / self.capacity(o, e.t_gas)
        }
    }

    /// Whether the integrated pressure of the open valve of `phase` has equalised with the
    /// upstream side (or would within [`INSTANT_FILL_S`]) and the valve can hold it there.
    fn should_hold(&self, y: &[f64; NS], phase: &Phase, mode: Mode) -> bool {
        let Some(o) = self.open_valve(phase) else {
            return false;
        };
        let e = self.eval(y, phase, mode, Valve::Integrated);
        let gap = o.p_up - y[S_P];
        let near = gap.abs() <= VALVE_EQUILIBRIUM_RTOL * o.p_up;
        let (n_g, t_s) = (self.cfg.polytropic_index, self.cfg.temperature_k);
        let rate = if o.inlet {
            let t_in = if e.w_in >= 0.0 { t_s } else { e.t_gas };
            n_g / e.shape.gas_volume_m3 * R_AIR * t_in * e.w_in
        } else {
            let t_out = if e.w_out >= 0.0 { e.t_gas } else { t_s };
            -n_g / e.shape.gas_volume_m3 * R_AIR * t_out * e.w_out
        };
        let fast = rate * gap > 0.0 && gap.abs() < INSTANT_FILL_S * rate.abs();
        (near || fast) && self.demand_ratio(&e, o.p_up, o) <= 1.0
    }

    /// Bring the pressure to the upstream side of the open valve at constant volume, with the
    /// gas mass and the flow totals of the constant-volume solution of (7-13): inflow at T_in
    /// adds V ΔP / (n_g R T_in), outflow keeps P ∝ M^n_g. Returns false (and changes nothing)
    /// when there is no open valve or no shape.
    fn hold(&self, y: &mut [f64; NS], phase: &Phase) -> bool {
        let (Some(o), Ok(shape)) = (
            self.open_valve(phase),
            geometry::frustum_shape(self.m, y[S_THETA]),
        ) else {
            return false;
        };
        let (n_g, t_s) = (self.cfg.polytropic_index, self.cfg.temperature_k);
        let (p, mass, vol) = (y[S_P], y[S_M], shape.gas_volume_m3);
        // Gas enters the muscle when the far side is at the higher pressure.
        let dm = if o.p_up >= p {
            vol * (o.p_up - p) / (n_g * R_AIR * t_s)
        } else {
            mass * ((o.p_up / p).powf(1.0 / n_g) - 1.0)
        };
        y[S_P] = o.p_up;
        y[S_M] += dm;
        if o.inlet {
            y[S_MIN] += dm;
            if dm > 0.0 {
                y[S_AIR] += dm;
                y[S_EIN] += dm * self.exergy_per_kg();
            }
        } else {
            y[S_MOUT] -= dm;
        }
        true
    }

    /// Exergy of a kilogram of supply air, R T ln(P_s / P_atm), J/kg.
    fn exergy_per_kg(&self) -> f64 {
        R_AIR * self.cfg.temperature_k * (self.cfg.supply.pa() / ATMOSPHERE_PA).ln()
    }

    fn rhs(&self, y: &[f64; NS], phase: &Phase, mode: Mode, valve: Valve) -> [f64; NS] {
        let e = self.eval(y, phase, mode, valve);
        let n_g = self.cfg.polytropic_index;
        let t_s = self.cfg.temperature_k;
        let v = if mode == Mode::Slip { y[S_V] } else { 0.0 };
        let dtheta = -v / e.shape.dlength_dtheta;
        let vol = e.shape.gas_volume_m3;
        let t_in = if e.w_in >= 0.0 { t_s } else { e.t_gas };
        let t_out = if e.w_out >= 0.0 { e.t_gas } else { t_s };
        let dp = if valve == Valve::Held && self.open_valve(phase).is_some() {
            // Finite-checked like the rest, so that a step leaving the shape is still rejected.
            0.0 * vol
        } else {
            n_g / vol * (R_AIR * t_in * e.w_in - R_AIR * t_out * e.w_out)
                - n_g * y[S_P] / vol * e.dvol_dt
        };
        let friction = self.friction(e.dynamic_friction_n, v, mode);
        let dv = if mode == Mode::Slip {
            (e.lossless_n - self.weight - friction) / self.cfg.mass_kg
        } else {
            0.0
        };
        let mut d = [0.0; NS];
        d[S_THETA] = dtheta;
        d[S_V] = dv;
        d[S_P] = dp;
        d[S_M] = e.w_in - e.w_out;
        d[S_MIN] = e.w_in;
        d[S_MOUT] = e.w_out;
        d[S_AIR] = e.w_in.max(0.0);
        d[S_EIN] = e.w_in.max(0.0) * self.exergy_per_kg();
        d[S_EF] = friction * v;
        d[S_WM] = e.lossless_n * v;
        d
    }
}

/// Accepted steps spent on each stiff part of the model, for the message of a run over budget.
#[derive(Default)]
struct StepUse {
    /// Steps with the inlet open and its pressure integrated.
    inlet: usize,
    /// Steps with the exhaust open and its pressure integrated.
    exhaust: usize,
    /// Steps sliding with the smoothed (tanh) friction.
    smooth_slip: usize,
    /// Largest [`Model::demand_ratio`] seen on an integrated open valve.
    max_demand: f64,
    /// Largest dynamic friction force seen while sliding, N.
    max_friction_n: f64,
}

/// The error of a run that reached its step budget at time `t_s` of `total_s`.
fn budget_error(cfg: &SimConfig, steps: usize, t_s: f64, total_s: f64, u: &StepUse) -> SimError {
    let estimate = steps as f64 * total_s / t_s.max(1e-300);
    // How much the stiff quantity would have to shrink for the run to fit, with a margin.
    let fit = 0.5 * cfg.max_steps as f64 / estimate;
    let q = format_si;
    // The smoothed friction is the stiff part when its stiffness K_f f_d / m beats the mean step.
    let friction_stiff = cfg.friction_sharpness.is_some_and(|k| {
        2 * u.smooth_slip >= steps && k * u.max_friction_n / cfg.mass_kg * t_s / steps as f64 > 1.0
    });
    let (cause, hint) = if !friction_stiff && (2 * u.inlet >= steps || 2 * u.exhaust >= steps) {
        let inlet = u.inlet >= u.exhaust;
        let (name, far, area) = if inlet {
            ("inlet", "supply", cfg.inlet_area_m2)
        } else {
            ("exhaust", "atmosphere", cfg.exhaust_area_m2)
        };
        let keep = if u.max_demand.is_finite() && u.max_demand > 0.0 {
            format!(
                ", or one of at least {} holds the pressure at the {far} while the muscle moves (an ideal valve)",
                q(area * u.max_demand * 2.0, Dimension::Area)
            )
        } else {
            String::new()
        };
        (
            if inlet {
                StiffCause::InletValve
            } else {
                StiffCause::ExhaustValve
            },
            format!(
                "most steps went to the pressure behind the {name} valve, whose dynamics are stiff at an effective area of {}: the steps shrink in proportion to the area, so an {name} area of at most {} fits this schedule{keep}; a shorter schedule also fits",
                q(area, Dimension::Area),
                q(area * fit, Dimension::Area)
            ),
        )
    } else if let (Some(k), true) = (cfg.friction_sharpness, 2 * u.smooth_slip >= steps) {
        (
            StiffCause::FrictionSharpness,
            format!(
                "most steps went to sliding with the smoothed friction μ_d tanh(K_f v) at K_f = {k} s/m, which is stiff: a K_f of at most {:.3e} s/m, or Coulomb friction (no K_f), fits",
                k * fit
            ),
        )
    } else {
        (
            StiffCause::Duration,
            format!(
                "a schedule of at most {} in all fits",
                q(total_s * fit, Dimension::Time)
            ),
        )
    };
    SimError::StepBudget {
        budget: cfg.max_steps,
        t_s,
        duration_s: total_s,
        steps,
        estimate,
        hint,
        cause,
    }
}

/// (θ − θ_e)/(sin θ − sin θ_e): the cone fibre per unit cone generator (see `geometry`).
fn cone_fibre_ratio(theta: f64, theta_e: f64) -> f64 {
    if (theta - theta_e).abs() < 1e-9 {
        1.0 / theta.cos()
    } else {
        (theta - theta_e) / (theta.sin() - theta_e.sin())
    }
}

/// Why the frustum model of `m` has no braid angle at all, naming the muscle keys and what
/// would be right.
pub fn shape_diagnosis(m: &Muscle) -> String {
    let b = &m.braid;
    let (d, lz, d90) = (m.end_diameter_m, m.cone_generator_m, b.d90_m());
    let (js, jc) = match geometry::jamming_angles(b) {
        Ok(j) => j,
        Err(e) => return e.to_string(),
    };
    let cm = |x: f64| format_si(x, Dimension::Length);
    let theta_e = (d / d90).clamp(-1.0, 1.0).asin();
    let mut min_span = f64::INFINITY;
    let mut min_fibre = f64::INFINITY;
    const SCAN: usize = 400;
    for i in 0..=SCAN {
        let t = js + (jc - js) * i as f64 / SCAN as f64;
        let gap = (d90 * t.sin() - d).abs() / 2.0;
        min_span = min_span.min(gap);
        if gap <= lz {
            min_fibre = min_fibre.min(2.0 * lz * cone_fibre_ratio(t, theta_e));
        }
    }
    if !min_fibre.is_finite() {
        format!(
            "its end cones are too short to reach from the fixture to the braid at any braid angle: cone_generator_m = {lz} m spans a diameter difference of at most {}, while end_diameter_m = {d} m and the braid's diameter runs from {} to {} between its jamming angles; a cone_generator_m of at least {} m would",
            cm(2.0 * lz),
            cm(d90 * js.sin()),
            cm(d90 * jc.sin()),
            (min_span * 1e5).ceil() / 1e5
        )
    } else if min_fibre > b.fibre_length_m {
        format!(
            "its two end cones need at least {} of fibre (at the braid angle where they need least), more than the whole braid has (braid.fibre_length_m = {} m over braid.turns = {}); a fibre at least that long (more turns for the same diameter) or a shorter cone_generator_m (now {lz} m) would do",
            cm(min_fibre),
            b.fibre_length_m,
            b.turns
        )
    } else {
        format!(
            "at no braid angle between the jamming angles {:.2}° and {:.2}° does the frustum muscle shorten as it inflates; check cone_generator_m = {lz} m and end_diameter_m = {d} m against braid.fibre_length_m = {} m",
            js.to_degrees(),
            jc.to_degrees(),
            b.fibre_length_m
        )
    }
}

/// What narrows the braid angles of `m` to `lo…hi` inside its jamming angles, naming the keys
/// (each clause starts with "; "), or an empty string when the jamming angles set both ends.
fn limit_note(m: &Muscle, lo: f64, hi: f64) -> String {
    let b = &m.braid;
    let Ok((js, jc)) = geometry::jamming_angles(b) else {
        return String::new();
    };
    let (d, lz, d90) = (m.end_diameter_m, m.cone_generator_m, b.d90_m());
    let cm = |x: f64| format_si(x, Dimension::Length);
    let span = |t: f64| (d90 * t.sin() - d) / (2.0 * lz);
    let theta_e = (d / d90).clamp(-1.0, 1.0).asin();
    let middle_fibre = |t: f64| b.fibre_length_m - 2.0 * lz * cone_fibre_ratio(t, theta_e);
    let eps = 1e-6 * (jc - js);
    let mut out = String::new();
    if hi < jc - eps {
        let t = hi + eps;
        let why = if span(t) > 1.0 {
            format!(
                "the end cones lie flat at the braid angle {:.2}°, where the braid reaches end_diameter_m + 2 × cone_generator_m = {} (cone_generator_m = {lz} m), so the muscle cannot contract further; a cone_generator_m of at least {} m, (D_max − d)/2, lets it contract to its jamming angle {:.2}°",
                hi.to_degrees(),
                cm(d + 2.0 * lz),
                ((d90 * jc.sin() - d) / 2.0 * 1e5).ceil() / 1e5,
                jc.to_degrees()
            )
        } else if middle_fibre(t) < 0.0 {
            format!(
                "beyond the braid angle {:.2}° the two end cones (cone_generator_m = {lz} m) would take more fibre than the braid has (braid.fibre_length_m = {} m)",
                hi.to_degrees(),
                b.fibre_length_m
            )
        } else {
            format!(
                "beyond the braid angle {:.2}° the frustum muscle would lengthen as it inflates",
                hi.to_degrees()
            )
        };
        out.push_str("; ");
        out.push_str(&why);
    }
    if lo > js + eps {
        let t = lo - eps;
        let why = if span(t) < -1.0 {
            format!(
                "below the braid angle {:.2}° the end cones (cone_generator_m = {lz} m) cannot reach from end_diameter_m = {d} m down to the braid",
                lo.to_degrees()
            )
        } else {
            format!(
                "below the braid angle {:.2}° the frustum muscle would not shorten as it inflates",
                lo.to_degrees()
            )
        };
        out.push_str("; ");
        out.push_str(&why);
    }
    out
}

/// The braid angle at the deflated length, which must lie between the full-contraction stop
/// `theta_stop` and the longest length (at `lo`).
fn start_angle(
    m: &Muscle,
    length_m: f64,
    (lo, hi): (f64, f64),
    theta_stop: f64,
) -> Result<f64, SimError> {
    let max_m = geometry::frustum_shape(m, lo)?.length_m;
    let min_m = geometry::frustum_shape(m, theta_stop)?.length_m;
    if !(length_m.is_finite() && length_m > min_m && length_m <= max_m) {
        let mut note = limit_note(m, lo, hi);
        let stop_m = geometry::frustum_shape(m, hi)?.length_m;
        if length_m.is_finite() && length_m <= min_m && length_m >= stop_m - 1e-9 {
            note.push_str("; this length is the muscle's full-contraction stop, from which it cannot contract");
        }
        return Err(SimError::DeflatedLength {
            length_m,
            min_m,
            max_m,
            min_deg: lo.to_degrees(),
            max_deg: theta_stop.to_degrees(),
            note,
        });
    }
    Ok(geometry::frustum_angle_at_length_within(
        m,
        length_m,
        (lo, hi),
    )?)
}

/// Simulate muscle `m` lifting the mass of `cfg` through its valve schedule.
pub fn simulate(m: &Muscle, cfg: &SimConfig) -> Result<SimResult, SimError> {
    check(cfg)?;
    let (lo, hi) = geometry::frustum_angle_range(m).map_err(|e| SimError::Muscle {
        reason: match e {
            ModelError::InvalidParameter {
                name: "cone_generator_m",
                ..
            } => shape_diagnosis(m),
            other => other.to_string(),
        },
    })?;
    let theta_stop = hi - 1e-6 * (hi - lo);
    let theta0 = start_angle(m, cfg.deflated_length_m, (lo, hi), theta_stop)?;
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
    let total: f64 = cfg.schedule.iter().map(|p| p.duration_s).sum();
    let tol = Tolerances {
        rtol: 1e-7,
        atol: 1e-9,
        // Steps are cut at every sample anyway; a coarse output lets quiet stretches (a muscle
        // held still with its valve holding the pressure) go in long steps.
        max_step: cfg.sample_interval_s.max(FINEST_DEFAULT_SAMPLE_S),
    };
    let mut y = [0.0; NS];
    y[S_THETA] = theta0;
    y[S_P] = ATMOSPHERE_PA;
    y[S_M] = ATMOSPHERE_PA * start.gas_volume_m3 / (R_AIR * cfg.temperature_k);
    let m0 = y[S_M];
    let l0 = start.length_m;
    let contraction = |theta: f64| -> Result<f64, SimError> {
        Ok(l0 - geometry::frustum_shape(m, theta)?.length_m)
    };
    let mut mode = Mode::Stick;
    let mut t = 0.0;
    let mut h: f64 = 1e-4;
    let mut samples = Vec::with_capacity(sample_rows(total, cfg.sample_interval_s) as usize);
    let mut next_sample = 0.0;
    let mut steps = 0;
    let mut used = StepUse::default();
    let mut peak_v: f64 = 0.0;
    let mut impact = 0.0;
    let mut first_inflation_end: Option<([f64; NS], f64)> = None;
    let mut phase_start = 0.0;
    let first_inflate = cfg
        .schedule
        .iter()
        .position(|p| p.kind == PhaseKind::Inflate);
    let rise_window = first_inflate.map(|i| {
        let a: f64 = cfg.schedule[..i].iter().map(|p| p.duration_s).sum();
        (a, a + cfg.schedule[i].duration_s)
    });
    let (l_min, l_max) = (
        geometry::frustum_shape(m, theta_stop)?.length_m,
        geometry::frustum_shape(m, lo)?.length_m,
    );
    let mut analysis = Analysis::new(
        cfg.sample_interval_s.min(ANALYSIS_INTERVAL_S),
        rise_window,
        (l_max - l_min) / RISE_BANDS as f64,
    );
    let sample = |t: f64, y: &[f64; NS], phase_idx: usize, mode: Mode, valve: Valve| {
        let ph = &cfg.schedule[phase_idx];
        let e = model.eval(y, ph, mode, valve);
        let v = if mode == Mode::Slip { y[S_V] } else { 0.0 };
        // While stuck, static friction takes up the difference and the load sees its own weight.
        let force = match mode {
            Mode::Slip => e.lossless_n - model.friction(e.dynamic_friction_n, v, mode),
            Mode::Stick => e
                .lossless_n
                .clamp(weight - e.static_friction_n, weight + e.static_friction_n),
        };
        Sample {
            t_s: t,
            pressure_pa: y[S_P] - ATMOSPHERE_PA,
            length_m: e.shape.length_m,
            contraction_m: l0 - e.shape.length_m,
            velocity_m_s: v,
            force_n: force,
            inflow_kg_s: e.w_in,
            outflow_kg_s: e.w_out,
            dynamic_friction_n: e.dynamic_friction_n,
            phase: phase_idx,
        }
    };
    let mut valve = Valve::Integrated;
    for (pi, phase) in cfg.schedule.iter().enumerate() {
        let t_end = phase_start + phase.duration_s;
        let open = model.open_valve(phase);
        valve = Valve::Integrated;
        while t < t_end - 1e-12 {
            if t >= next_sample - 1e-12 {
                samples.push(sample(t, &y, pi, mode, valve));
                next_sample += cfg.sample_interval_s;
            }
            if steps >= cfg.max_steps {
                return Err(budget_error(cfg, steps, t, total, &used));
            }
            // Stiffness switch: an open valve that has caught up holds the pressure.
            if valve == Valve::Integrated
                && model.should_hold(&y, phase, mode)
                && model.hold(&mut y, phase)
            {
                valve = Valve::Held;
            }
            let limit = (t_end - t).min(next_sample - t).max(1e-12);
            let mut step = h.min(tol.max_step).min(limit);
            let (y_new, err) = loop {
                let (y_new, err) = dp_step(
                    &mut |_, yy: &[f64; NS]| model.rhs(yy, phase, mode, valve),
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
            let e_new = model.eval(&y_new, phase, mode, valve);
            let net_new = e_new.lossless_n - weight;
            let lets_go = match (valve, open) {
                (Valve::Held, Some(o)) => model.demand_ratio(&e_new, y_new[S_P], o) > 1.0,
                _ => false,
            };
            let mech_event = match mode {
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
            let event = mech_event || lets_go;
            if event && step > DT_EVENT_S {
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
            if let (Valve::Integrated, Some(o)) = (valve, open) {
                if o.inlet {
                    used.inlet += 1;
                } else {
                    used.exhaust += 1;
                }
                used.max_demand = used.max_demand.max(model.demand_ratio(&e_new, y[S_P], o));
            }
            if mode == Mode::Slip && cfg.friction_sharpness.is_some() {
                used.smooth_slip += 1;
                used.max_friction_n = used.max_friction_n.max(e_new.dynamic_friction_n);
            }
            let mut x_now = l0 - e_new.shape.length_m;
            // Apply the event (mode switch, stops) at the located instant. What the stop takes
            // (the kinetic energy, and the work of setting the state onto the stop) is booked.
            let kinetic = 0.5 * cfg.mass_kg * y[S_V] * y[S_V];
            match mode {
                Mode::Slip => {
                    let stop = if y[S_THETA] >= theta_stop {
                        Some(theta_stop)
                    } else if y[S_THETA] <= theta0 {
                        Some(theta0)
                    } else {
                        None
                    };
                    if let Some(theta) = stop {
                        let x_stop = contraction(theta)?;
                        impact += kinetic + weight * (x_now - x_stop);
                        x_now = x_stop;
                        y[S_THETA] = theta;
                        y[S_V] = 0.0;
                        mode = Mode::Stick;
                    } else if mech_event {
                        // y is y_new, evaluated as e_new.
                        impact += kinetic;
                        y[S_V] = 0.0;
                        if net_new.abs() <= e_new.static_friction_n {
                            mode = Mode::Stick;
                        } else {
                            model.direction.set(net_new.signum());
                        }
                    }
                }
                Mode::Stick => {
                    if mech_event {
                        mode = Mode::Slip;
                        y[S_V] = 0.0;
                        model.direction.set(if net_new > 0.0 { 1.0 } else { -1.0 });
                    }
                }
            }
            if lets_go {
                valve = Valve::Integrated;
            }
            analysis.feed(t, x_now);
            if mode == Mode::Slip {
                peak_v = peak_v.max(y[S_V]);
            }
        }
        t = t_end;
        phase_start = t_end;
        if phase.kind == PhaseKind::Inflate && first_inflation_end.is_none() {
            first_inflation_end = Some((y, impact));
        }
    }
    let last_phase = cfg.schedule.len() - 1;
    if t >= next_sample - 1e-9 {
        samples.push(sample(t, &y, last_phase, mode, valve));
    }
    let (y_inf, impact_inf) = first_inflation_end.unwrap_or((y, impact));
    let s_inf = geometry::frustum_shape(m, y_inf[S_THETA])?;
    let steady = l0 - s_inf.length_m;
    let rise_time_s = analysis.rise_time(steady);
    let p_inf = y_inf[S_P];
    let v_inf = s_inf.gas_volume_m3;
    let stored = p_inf * v_inf * (p_inf / ATMOSPHERE_PA).ln() - (p_inf - ATMOSPHERE_PA) * v_inf;
    let potential = weight * steady;
    let input = y_inf[S_EIN];
    let lost = input - stored - potential;
    Ok(SimResult {
        samples,
        steady_contraction_m: steady,
        peak_velocity_m_s: analysis.peak,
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
            mechanical_work_j: y_inf[S_WM],
            kinetic_j: 0.5 * cfg.mass_kg * y_inf[S_V] * y_inf[S_V],
            impact_j: impact_inf,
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

/// Bands of the muscle's stroke (L_max − L_min) that the rise-time record resolves (a count):
/// the record keeps the first grid instant at which the contraction enters each band, so it
/// holds at most this many entries, for any run.
pub const RISE_BANDS: usize = 100_000;

/// The contraction on a grid of its own, for the peak velocity (slope over
/// [`VELOCITY_WINDOW_S`]) and the rise time, fed with the contraction after each accepted step
/// and interpolated linearly in between. Memory: the window and the rise record, both bounded.
struct Analysis {
    /// Grid spacing, s.
    dt: f64,
    /// Grid intervals per velocity window.
    window: usize,
    /// Index of the next grid point.
    next: u64,
    /// The last point fed (t, x).
    last: (f64, f64),
    /// The last `window + 1` grid values.
    ring: std::collections::VecDeque<f64>,
    /// How many of the latest grid values are equal.
    equal_run: usize,
    /// Largest slope so far, m/s.
    peak: f64,
    /// The first inflation phase [start, end], s.
    rise_window: Option<(f64, f64)>,
    /// Band width of the rise record, m.
    band_m: f64,
    /// Highest band recorded.
    band: f64,
    /// (t, x) at the first grid instant in each new band, within the first inflation.
    record: Vec<(f64, f64)>,
}

impl Analysis {
    fn new(dt: f64, rise_window: Option<(f64, f64)>, band_m: f64) -> Self {
        let window = ((VELOCITY_WINDOW_S / dt).round() as usize).max(1);
        let mut a = Analysis {
            dt,
            window,
            next: 0,
            last: (0.0, 0.0),
            ring: std::collections::VecDeque::with_capacity(window + 2),
            equal_run: 0,
            peak: 0.0,
            rise_window,
            band_m: if band_m > 0.0 { band_m } else { 1e-9 },
            band: f64::NEG_INFINITY,
            record: Vec::new(),
        };
        a.point(0.0, 0.0);
        a.next = 1;
        a
    }

    fn point(&mut self, t: f64, x: f64) {
        if self.ring.back() == Some(&x) {
            self.equal_run += 1;
        } else {
            self.equal_run = 1;
        }
        self.ring.push_back(x);
        if self.ring.len() > self.window + 1 {
            self.ring.pop_front();
        }
        if let (true, Some(a), Some(b)) = (
            self.ring.len() == self.window + 1,
            self.ring.front(),
            self.ring.back(),
        ) {
            self.peak = self.peak.max((b - a) / (self.window as f64 * self.dt));
        }
        if let Some((a, b)) = self.rise_window {
            let slack = 1e-9 * self.dt;
            if t >= a - slack && t <= b + slack {
                let band = (x / self.band_m).floor();
                if band > self.band {
                    self.band = band;
                    self.record.push((t, x));
                }
            }
        }
    }

    /// The contraction `x` (m) at time `t` (s), after the last point fed.
    fn feed(&mut self, t: f64, x: f64) {
        let (t0, x0) = self.last;
        let slack = 1e-9 * self.dt;
        loop {
            let tk = self.next as f64 * self.dt;
            if tk > t + slack {
                break;
            }
            if x == x0 && self.ring.back() == Some(&x) && self.equal_run > self.window {
                // Standing still with a window of equal values: no slope, no new band.
                self.next = ((t + slack) / self.dt).floor() as u64 + 1;
                break;
            }
            let x_k = if t > t0 {
                x0 + (x - x0) * ((tk - t0) / (t - t0)).clamp(0.0, 1.0)
            } else {
                x
            };
            self.point(tk, x_k);
            self.next += 1;
        }
        self.last = (t, x);
    }

    /// 10–90 % rise time of the contraction within the first inflation phase, s.
    fn rise_time(&self, steady: f64) -> Option<f64> {
        if steady <= 0.0 {
            return None;
        }
        let at = |f: f64| {
            self.record
                .iter()
                .find(|(_, x)| *x >= f * steady)
                .map(|(t, _)| *t)
        };
        Some(at(0.9)? - at(0.1)?)
    }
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
    let total: f64 = cfg.schedule.iter().map(|p| p.duration_s).sum();
    let mut steps = 0;
    let mut used = StepUse::default();
    for ph in &cfg.schedule {
        let t_end = t + ph.duration_s;
        let n = (ph.duration_s / cfg.sample_interval_s).round().max(1.0) as usize;
        // The open valve: upstream pressure and whether it is the inlet.
        let open = match ph.kind {
            PhaseKind::Inflate if cfg.inlet_area_m2 * ph.opening > 0.0 => {
                Some((cfg.supply.pa(), true))
            }
            PhaseKind::Exhaust if cfg.exhaust_area_m2 * ph.opening > 0.0 => {
                Some((ATMOSPHERE_PA, false))
            }
            _ => None,
        };
        // Once the tank has equalised with the open side it stays there (the volume is fixed):
        // the same stiffness switch as the muscle's, without the flow that follows the volume.
        let mut held = false;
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
            if let (false, Some((p_up, inlet))) = (held, open) {
                let (w_in, w_out, t_gas) = flows(&y, ph);
                let rate = if inlet {
                    let t_in = if w_in >= 0.0 { t_s } else { t_gas };
                    n_g / volume_m3 * R_AIR * t_in * w_in
                } else {
                    let t_out = if w_out >= 0.0 { t_gas } else { t_s };
                    -n_g / volume_m3 * R_AIR * t_out * w_out
                };
                let gap = p_up - y[0];
                let near = gap.abs() <= VALVE_EQUILIBRIUM_RTOL * p_up;
                if near || (rate * gap > 0.0 && gap.abs() < INSTANT_FILL_S * rate.abs()) {
                    let dm = if gap >= 0.0 {
                        volume_m3 * gap / (n_g * R_AIR * t_s)
                    } else {
                        y[1] * ((p_up / y[0]).powf(1.0 / n_g) - 1.0)
                    };
                    y = [p_up, y[1] + dm];
                    held = true;
                }
            }
            if held {
                t = t_next;
                continue;
            }
            if steps >= cfg.max_steps {
                return Err(budget_error(cfg, steps, t, total, &used));
            }
            let budget_left = cfg.max_steps - steps;
            let mut taken = 0;
            let (t1, y1, n_ok) = super::ode::integrate(rhs, t, y, t_next, &mut h, &tol, |_, _| {
                taken += 1;
                taken < budget_left
            });
            steps += n_ok;
            match open {
                Some((_, true)) => used.inlet += n_ok,
                Some((_, false)) => used.exhaust += n_ok,
                None => {}
            }
            if t1 < t_next - 1e-9 * t_next.abs().max(1.0) {
                if steps >= cfg.max_steps {
                    return Err(budget_error(cfg, steps, t1, total, &used));
                }
                return Err(SimError::Model(ModelError::Numerical(format!(
                    "the tank integration stalled at t = {t1:.6} s"
                ))));
            }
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

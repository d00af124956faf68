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
//!
//! ## Layout
//!
//! The module is split by responsibility, because the parts change for different reasons and
//! are checked against different things: the right-hand side against the equations of chapter 7,
//! the valve hold against the constant-volume solution of (7-13), the recorder against the way
//! Fig. 3-8 is read, the messages against what a user can act on. Each file opens with the
//! equations it implements:
//!
//! - `config.rs`: the request ([`SimConfig`], the [`Phase`]s of the schedule), the bounds of a
//!   run ([`MAX_SAMPLES`], [`MAX_DURATION_S`], [`MAX_STEPS`]) and the checks that refuse a
//!   request before the first step.
//! - `error.rs`: [`SimError`] and the step-budget message that says what made the steps small.
//! - `rhs.rs`: the state vector and the right-hand side, (7-2, 7-3, 7-5, 7-13, 7-20, 7-21) and
//!   the valve flow (B-8…B-12).
//! - `hold.rs`: the valve-equilibrium hold that keeps the stiff pressure dynamics out of the
//!   explicit integrator.
//! - `run.rs`: [`simulate`] itself: the set-up, the integration loop, the located events (stops,
//!   stick/slip, a held valve letting go) and the finished [`SimResult`].
//! - `record.rs`: the samples of the time series and the grid the peak velocity and the rise
//!   time are read on.
//! - `result.rs`: [`Sample`], [`SimResult`] and the energy bookkeeping of Table A-3 ([`Energy`]).
//! - `diagnosis.rs`: why a muscle has no shape, or why a deflated length is out of reach, in
//!   terms of the muscle keys ([`shape_diagnosis`]).
//! - `controlled.rs`: the controller hook: the valve commands of a sampled controller (one valve
//!   at a time, openings within 0…1) and changes of the hung mass, run through the same loop
//!   ([`simulate_controlled`]).
//! - `tank.rs`: the constant-volume tank test of thesis 7.3 ([`tank`]).

mod config;
mod controlled;
mod diagnosis;
mod error;
mod hold;
mod record;
mod result;
mod rhs;
mod run;
mod tank;

pub use config::{
    FINEST_DEFAULT_SAMPLE_S, MAX_DURATION_S, MAX_SAMPLES, MAX_STEPS, MIN_MASS_KG, Phase, PhaseKind,
    SimConfig, default_sample_interval, sample_rows,
};
pub use controlled::{
    Command, ControlPlan, ControlledResult, Controller, MAX_PERIODS, Observation,
    simulate_controlled,
};
pub use diagnosis::shape_diagnosis;
pub use error::{SimError, StiffCause};
pub use hold::{INSTANT_FILL_S, VALVE_EQUILIBRIUM_RTOL};
pub use record::{ANALYSIS_INTERVAL_S, RISE_BANDS, RISE_RESOLUTION_M, VELOCITY_WINDOW_S};
pub use result::{Energy, Sample, SimResult};
pub use run::simulate;
pub use tank::{TankSample, tank};

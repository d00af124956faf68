//! The state vector and the right-hand side of the muscle on its valves (thesis chapter 7,
//! appendix B): a pure function of the state, the schedule phase, the contact mode (sliding or
//! stuck) and the valve mode (pressure integrated or held).
//!
//! States y: braid angle θ, contraction velocity v, absolute pressure P, gas mass M, and the
//! running totals of mass in and out, the air taken from the supply, its exergy, the friction
//! work and the work of the lossless force.
//!
//! - Geometry (7-5, Table 4-1 on the inner diameters): L(θ) and V(θ) of the frustum-end model,
//!   with dL/dθ and dV/dθ analytic, so dθ/dt = −v / (dL/dθ) and dV/dt = (dV/dθ) dθ/dt.
//! - Valves (B-8…B-12, [`valve`](crate::model::valve)): W_in = W(A_in; P_s, T_s → P, T_gas) and
//!   W_out = W(A_out; P, T_gas → P_atm, T_s), T_s the supply and ambient temperature and
//!   T_gas = P V / (M R).
//! - Pressure (7-13, polytropic): dP/dt = (n_g / V)(R T_in W_in − R T_out W_out) − n_g (P / V)
//!   dV/dt, gas entering at T_in = T_s and leaving at T_out = T_gas (a reversed flow swaps
//!   them); dP/dt = 0 while the open valve is held (`hold.rs`).
//! - Motion (7-2, 7-3): m dv/dt = F_0 − m g − f while sliding, dv/dt = 0 while stuck, with F_0
//!   the lossless part of the force-based model (hoop minus longitudinal term, the longitudinal
//!   term with the bladder compressed since the deflated length,
//!   [`Inflation`](crate::model::bladder::Inflation)) at P − P_atm and
//!   θ, and f the friction of [`friction`](crate::model::friction): μ_d tanh(K_f v) (7-20, 7-21)
//!   or Coulomb μ_d sign(v) with the sign fixed for the slip phase. The static friction (μ_s) is
//!   reported for the stick test of `run.rs`.
//! - Totals (Table A-3): dM_in/dt = W_in, dM_out/dt = W_out, d(air)/dt = max(W_in, 0), exergy
//!   max(W_in, 0) R T_s ln(P_s / P_atm), friction work f v, lossless work F_0 v.
//!
//! Why apart: everything the integrator adds (events, the valve hold, samples, bookkeeping) lives
//! in the other files, so this one can be read against the equations line by line, and a change
//! of the physics is a change of this file alone.

use crate::model::bladder::Inflation;
use crate::model::force::ForceBased;
use crate::model::geometry::{self, Shape};
use crate::model::valve::{R_AIR, mass_flow};
use crate::model::{ATMOSPHERE_PA, AbsolutePressure, Muscle};

use super::config::{Phase, PhaseKind, SimConfig};

pub(super) const S_THETA: usize = 0;
pub(super) const S_V: usize = 1;
pub(super) const S_P: usize = 2;
pub(super) const S_M: usize = 3;
pub(super) const S_MIN: usize = 4;
pub(super) const S_MOUT: usize = 5;
pub(super) const S_EIN: usize = 6;
pub(super) const S_EF: usize = 7;
pub(super) const S_AIR: usize = 8;
/// Work of the lossless force, ∫ F_0 v dt.
pub(super) const S_WM: usize = 9;
pub(super) const NS: usize = 10;

/// Contact of the braid: sliding (the velocity is integrated) or stuck by static friction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Mode {
    /// Sliding: m dv/dt = F_0 − m g − f (7-2, 7-3).
    Slip,
    /// Stuck: v = 0 while |F_0 − m g| ≤ f_s.
    Stick,
}

/// Whether the pressure of an open valve is integrated or held at the valve's upstream side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Valve {
    /// The pressure follows (7-13).
    Integrated,
    /// The pressure stays at the upstream side (`hold.rs`).
    Held,
}

/// The open valve of a phase.
#[derive(Clone, Copy, Debug)]
pub(super) struct OpenValve {
    /// The inlet (from the supply) rather than the exhaust (to the atmosphere).
    pub(super) inlet: bool,
    /// Effective area at the phase's opening, m².
    pub(super) area_m2: f64,
    /// Absolute pressure on the far side (supply or atmosphere), Pa.
    pub(super) p_up: f64,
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

/// The right-hand side's intermediate quantities at one state, for the events and the samples.
pub(super) struct Eval {
    /// The frustum shape at θ (NaN outside the valid range).
    pub(super) shape: Shape,
    /// Lossless force F_0 of the force-based model, N.
    pub(super) lossless_n: f64,
    /// Static friction f_s at this pressure and braid angle, N.
    pub(super) static_friction_n: f64,
    /// Dynamic friction f_d = f_s μ_d / μ_s, N.
    pub(super) dynamic_friction_n: f64,
    /// Mass flow in through the inlet, kg/s.
    pub(super) w_in: f64,
    /// Mass flow out through the exhaust, kg/s.
    pub(super) w_out: f64,
    /// Gas temperature P V / (M R), K.
    pub(super) t_gas: f64,
    /// dV/dt of the gas, m³/s.
    pub(super) dvol_dt: f64,
}

/// The muscle `m` on the valves of `cfg`, lifting a weight: what the right-hand side needs.
pub(super) struct Model<'a> {
    /// The muscle.
    pub(super) m: &'a Muscle,
    /// The request (valves, gas, load, friction law).
    pub(super) cfg: &'a SimConfig,
    /// Weight of the mass, m g, N.
    pub(super) weight: f64,
    /// The hanging mass now, kg (the request's, until a controlled run changes the load).
    pub(super) mass_kg: f64,
    /// μ_d / μ_s (0 without static friction).
    pub(super) mu_ratio: f64,
    /// Direction of the slip that just started (+1 contracting), for the friction sign at v = 0.
    pub(super) direction: std::cell::Cell<f64>,
    /// The bladder inflated at the deflated length of `cfg` ([`Inflation`]). A shortcut, named:
    /// the reference stays there for the whole schedule, also after an exhaust, which is exact
    /// while every exhaust lets the mass pull the muscle back to its deflated length (as in the
    /// thesis's tests) and approximate for a partial exhaust followed by a new inflation.
    pub(super) inflation: Inflation,
}

impl<'a> Model<'a> {
    /// The model of `m` lifting the mass of `cfg`, whose weight is `weight` (N); the first slip
    /// is taken to contract.
    pub(super) fn new(m: &'a Muscle, cfg: &'a SimConfig, weight: f64) -> Self {
        Model {
            m,
            cfg,
            weight,
            mass_kg: cfg.mass_kg,
            direction: std::cell::Cell::new(1.0),
            inflation: Inflation::new(m, cfg.deflated_length_m),
            mu_ratio: if m.braid.friction_static > 0.0 {
                m.braid.friction_dynamic / m.braid.friction_static
            } else {
                0.0
            },
        }
    }

    /// Sliding friction, N (positive opposes contraction).
    pub(super) fn friction(&self, f_d: f64, v: f64, mode: Mode) -> f64 {
        match (mode, self.cfg.friction_sharpness) {
            (Mode::Stick, _) => 0.0,
            (Mode::Slip, Some(k)) => f_d * (k * v).tanh(),
            // The slip direction is fixed for the whole slip phase, so that no stage of a step sees
            // the sign flip; a velocity reaching zero is an event that ends the phase.
            (Mode::Slip, None) => f_d * self.direction.get(),
        }
    }

    /// The valve open in `phase`, if any.
    pub(super) fn open_valve(&self, phase: &Phase) -> Option<OpenValve> {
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

    /// The geometry, the forces and the valve flows at `y`.
    pub(super) fn eval(&self, y: &[f64; NS], phase: &Phase, mode: Mode, valve: Valve) -> Eval {
        // Outside the valid range the step is rejected by non-finite derivatives.
        let shape = geometry::frustum_shape(self.m, y[S_THETA]).unwrap_or(NAN_SHAPE);
        let p = y[S_P];
        let (hoop, long, fric) =
            ForceBased::prepare_after(self.m, shape, &self.inflation).terms(p - ATMOSPHERE_PA);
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

    /// Exergy of a kilogram of supply air, R T ln(P_s / P_atm), J/kg.
    pub(super) fn exergy_per_kg(&self) -> f64 {
        R_AIR * self.cfg.temperature_k * (self.cfg.supply.pa() / ATMOSPHERE_PA).ln()
    }

    /// dy/dt at `y` in `phase` (7-2, 7-3, 7-13 and the totals; see the module notes).
    pub(super) fn rhs(&self, y: &[f64; NS], phase: &Phase, mode: Mode, valve: Valve) -> [f64; NS] {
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
            (e.lossless_n - self.weight - friction) / self.mass_kg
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

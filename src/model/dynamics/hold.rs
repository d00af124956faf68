//! The valve-equilibrium hold: how an open valve whose pressure has caught up with its upstream
//! side keeps the stiff pressure dynamics out of the explicit integrator.
//!
//! Why: the orifice law has an infinite slope at equal pressures (N(r) ∝ √(1 − r) in B-10), so
//! once the muscle pressure is near the supply (or the atmosphere) the pressure equation (7-13)
//! is stiff, and a large valve makes it stiff throughout: the explicit steps would shrink in
//! proportion to the valve area (some 10⁸ steps per second for a 1000 cm² inlet). Instead:
//!
//! - Catch-up ([`Model::should_hold`]): the open valve holds when |P_up − P| ≤
//!   [`VALVE_EQUILIBRIUM_RTOL`] P_up, or when its present rate would close the gap within
//!   [`INSTANT_FILL_S`], provided it can carry the flow the hold needs.
//! - Fill at constant volume ([`Model::hold`]), the constant-volume solution of (7-13):
//!   ΔM = V (P_up − P) / (n_g R T_in) for inflow, M_new = M (P_up / P)^(1/n_g) (P ∝ M^n_g) for
//!   outflow; P is set to P_up and the flow totals follow.
//! - Held flow ([`Model::held_flow`]): dP/dt = 0 in (7-13) as the volume changes, so the valve
//!   passes R T W = P dV/dt (T = T_in for gas entering, T_gas for gas leaving).
//! - Letting go ([`Model::demand_ratio`] > 1): the held flow exceeds what the valve carries
//!   across a pressure difference of [`VALVE_EQUILIBRIUM_RTOL`] of its upstream pressure (the
//!   orifice law at r = 1 − 10⁻⁵); the pressure is then integrated again.

use crate::model::AbsolutePressure;
use crate::model::geometry;
use crate::model::valve::{R_AIR, mass_flow};

use super::config::Phase;
use super::rhs::{
    Eval, Mode, Model, NS, OpenValve, S_AIR, S_EIN, S_M, S_MIN, S_MOUT, S_P, S_THETA, Valve,
};

/// Relative band (dimensionless, of the upstream absolute pressure) within which an open valve
/// holds the muscle pressure at its upstream pressure: 10⁻⁵ is 3 Pa at a 207 kPa supply.
pub const VALVE_EQUILIBRIUM_RTOL: f64 = 1.0e-5;

/// An open valve that would bring the muscle to its upstream pressure within this time at its
/// present flow is treated as instantaneous (the constant-volume fill is applied at once), s.
pub const INSTANT_FILL_S: f64 = 1.0e-5;

impl Model<'_> {
    /// The flow through `o` that keeps the pressure at `p` as the gas volume changes at
    /// `dvol_dt` (dP/dt = 0 in 7-13: R T W = P dV/dt), kg/s, positive in the valve's forward
    /// direction (into the muscle for the inlet, out of it for the exhaust).
    pub(super) fn held_flow(&self, p: f64, dvol_dt: f64, t_gas: f64, o: OpenValve) -> f64 {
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
    pub(super) fn demand_ratio(&self, e: &Eval, p: f64, o: OpenValve) -> f64 {
        let need = self.held_flow(p, e.dvol_dt, e.t_gas, o).abs();
        if need == 0.0 {
            0.0
        } else {
            need / self.capacity(o, e.t_gas)
        }
    }

    /// Whether the integrated pressure of the open valve of `phase` has equalised with the
    /// upstream side (or would within [`INSTANT_FILL_S`]) and the valve can hold it there.
    pub(super) fn should_hold(&self, y: &[f64; NS], phase: &Phase, mode: Mode) -> bool {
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
    pub(super) fn hold(&self, y: &mut [f64; NS], phase: &Phase) -> bool {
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
}

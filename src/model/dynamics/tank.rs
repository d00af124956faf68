//! The constant-volume tank test of thesis 7.3 (7-16…7-19): the valve and gas model of the
//! muscle on a rigid tank, which the thesis measured to identify the valve.
//!
//! States: absolute pressure P and gas mass M of a tank of volume V, starting at the atmosphere.
//! With dV/dt = 0 the pressure equation (7-13) becomes
//!
//! dP/dt = (n_g R / V)(T_in W_in − T_out W_out),   dM/dt = W_in − W_out,
//!
//! with the orifice flows of (B-8…B-12), gas entering at the supply temperature and leaving at
//! T_gas = P V / (M R) (a reversed flow swaps them). Once the tank has equalised with the open
//! side (within [`VALVE_EQUILIBRIUM_RTOL`], or within [`INSTANT_FILL_S`] at its present rate) it
//! is set there by the constant-volume solution, ΔM = V ΔP / (n_g R T_in) for inflow and
//! M ∝ P^(1/n_g) for outflow, and stays (no flow follows a fixed volume).
//!
//! Why apart: the test shares only the valve law, the request check and the step budget with the
//! muscle; its samples fall on the phase's own grid and it is integrated by
//! [`integrate`](crate::model::ode::integrate) without events.

use crate::model::ode::{self, Tolerances};
use crate::model::valve::{R_AIR, mass_flow};
use crate::model::{ATMOSPHERE_PA, AbsolutePressure, ModelError};
use crate::units::{Dimension, format_si};

use super::config::{Phase, PhaseKind, SimConfig, check, pos};
use super::error::{SimError, StepUse, budget_error};
use super::hold::{INSTANT_FILL_S, VALVE_EQUILIBRIUM_RTOL};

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
    let mut run = TankRun::new(volume_m3, cfg);
    for ph in &cfg.schedule {
        run.phase(ph)?;
    }
    let last = cfg.schedule.last().expect("checked non-empty");
    let inflow_kg_s = run.gas.flows(&run.y, last).0;
    run.out.push(TankSample {
        t_s: run.t,
        pressure_pa: run.y[0] - ATMOSPHERE_PA,
        mass_kg: run.y[1],
        inflow_kg_s,
    });
    Ok(run.out)
}

/// The tank's gas and valves: state y = [P (absolute, Pa), M (kg)].
struct TankGas<'a> {
    cfg: &'a SimConfig,
    /// Tank volume, m³.
    volume_m3: f64,
    /// Supply and ambient temperature, K.
    t_s: f64,
    /// Polytropic index.
    n_g: f64,
}

impl TankGas<'_> {
    /// Inflow, outflow (kg/s) and gas temperature (K) at `y` in phase `ph`.
    fn flows(&self, y: &[f64; 2], ph: &Phase) -> (f64, f64, f64) {
        let cfg = self.cfg;
        let atm = AbsolutePressure(ATMOSPHERE_PA);
        let t_gas = y[0] * self.volume_m3 / (y[1] * R_AIR);
        let (a_in, a_out) = match ph.kind {
            PhaseKind::Inflate => (cfg.inlet_area_m2 * ph.opening, 0.0),
            PhaseKind::Hold => (0.0, 0.0),
            PhaseKind::Exhaust => (0.0, cfg.exhaust_area_m2 * ph.opening),
        };
        let w_in = mass_flow(a_in, cfg.supply, self.t_s, AbsolutePressure(y[0]), t_gas);
        let w_out = mass_flow(a_out, AbsolutePressure(y[0]), t_gas, atm, self.t_s);
        (w_in, w_out, t_gas)
    }

    /// dy/dt: (7-13) at constant volume, and the mass balance.
    fn rhs(&self, yy: &[f64; 2], ph: &Phase) -> [f64; 2] {
        let (t_s, n_g, volume_m3) = (self.t_s, self.n_g, self.volume_m3);
        let (w_in, w_out, t_gas) = self.flows(yy, ph);
        let t_in = if w_in >= 0.0 { t_s } else { t_gas };
        let t_out = if w_out >= 0.0 { t_gas } else { t_s };
        [
            n_g / volume_m3 * R_AIR * (t_in * w_in - t_out * w_out),
            w_in - w_out,
        ]
    }

    /// The open valve of `ph`: its upstream pressure (absolute, Pa) and whether it is the inlet.
    fn open(&self, ph: &Phase) -> Option<(f64, bool)> {
        let cfg = self.cfg;
        match ph.kind {
            PhaseKind::Inflate if cfg.inlet_area_m2 * ph.opening > 0.0 => {
                Some((cfg.supply.pa(), true))
            }
            PhaseKind::Exhaust if cfg.exhaust_area_m2 * ph.opening > 0.0 => {
                Some((ATMOSPHERE_PA, false))
            }
            _ => None,
        }
    }

    /// The state set at the upstream pressure `p_up` of the open valve (the inlet if `inlet`)
    /// by the constant-volume solution, when `y` has equalised with it or would within
    /// [`INSTANT_FILL_S`]; `None` otherwise.
    fn hold(&self, y: &[f64; 2], ph: &Phase, p_up: f64, inlet: bool) -> Option<[f64; 2]> {
        let (t_s, n_g, volume_m3) = (self.t_s, self.n_g, self.volume_m3);
        let (w_in, w_out, t_gas) = self.flows(y, ph);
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
            Some([p_up, y[1] + dm])
        } else {
            None
        }
    }
}

/// A tank test under way.
struct TankRun<'a> {
    gas: TankGas<'a>,
    tol: Tolerances,
    /// The state [P, M].
    y: [f64; 2],
    out: Vec<TankSample>,
    /// Time, s.
    t: f64,
    /// Step size to try next, s.
    h: f64,
    /// Total duration of the schedule, s.
    total: f64,
    /// Accepted steps.
    steps: usize,
    used: StepUse,
}

impl<'a> TankRun<'a> {
    /// The tank of `volume_m3` (m³) at the atmosphere and the supply temperature.
    fn new(volume_m3: f64, cfg: &'a SimConfig) -> Self {
        let t_s = cfg.temperature_k;
        TankRun {
            gas: TankGas {
                cfg,
                volume_m3,
                t_s,
                n_g: cfg.polytropic_index,
            },
            tol: Tolerances {
                rtol: 1e-9,
                atol: 1e-9,
                max_step: cfg.sample_interval_s,
            },
            y: [ATMOSPHERE_PA, ATMOSPHERE_PA * volume_m3 / (R_AIR * t_s)],
            out: Vec::new(),
            t: 0.0,
            h: 1e-4,
            total: cfg.schedule.iter().map(|p| p.duration_s).sum(),
            steps: 0,
            used: StepUse::default(),
        }
    }

    /// Run phase `ph` to its end, a sample at each of its grid points.
    fn phase(&mut self, ph: &Phase) -> Result<(), SimError> {
        let cfg = self.gas.cfg;
        let t_end = self.t + ph.duration_s;
        let n = (ph.duration_s / cfg.sample_interval_s).round().max(1.0) as usize;
        let open = self.gas.open(ph);
        // Once the tank has equalised with the open side it stays there (the volume is fixed):
        // the same stiffness switch as the muscle's, without the flow that follows the volume.
        let mut held = false;
        for i in 0..n {
            let (w_in, _, _) = self.gas.flows(&self.y, ph);
            if self.out.is_empty() || i > 0 {
                self.out.push(TankSample {
                    t_s: self.t,
                    pressure_pa: self.y[0] - ATMOSPHERE_PA,
                    mass_kg: self.y[1],
                    inflow_kg_s: w_in,
                });
            }
            let t_next = if i + 1 == n {
                t_end
            } else {
                self.t + cfg.sample_interval_s
            };
            if let (false, Some((p_up, inlet))) = (held, open)
                && let Some(y) = self.gas.hold(&self.y, ph, p_up, inlet)
            {
                self.y = y;
                held = true;
            }
            if held {
                self.t = t_next;
                continue;
            }
            self.integrate(ph, open, t_next)?;
        }
        Ok(())
    }

    /// Integrate from the present time to `t_next` (s) in phase `ph`, whose open valve is `open`,
    /// within the step budget.
    fn integrate(
        &mut self,
        ph: &Phase,
        open: Option<(f64, bool)>,
        t_next: f64,
    ) -> Result<(), SimError> {
        let cfg = self.gas.cfg;
        if self.steps >= cfg.max_steps {
            let u = &self.used;
            return Err(budget_error(cfg, self.steps, self.t, self.total, u));
        }
        let budget_left = cfg.max_steps - self.steps;
        let mut taken = 0;
        let gas = &self.gas;
        let rhs = |_: f64, yy: &[f64; 2]| gas.rhs(yy, ph);
        let (t1, y1, n_ok) = ode::integrate(
            rhs,
            self.t,
            self.y,
            t_next,
            &mut self.h,
            &self.tol,
            |_, _| {
                taken += 1;
                taken < budget_left
            },
        );
        self.steps += n_ok;
        match open {
            Some((_, true)) => self.used.inlet += n_ok,
            Some((_, false)) => self.used.exhaust += n_ok,
            None => {}
        }
        if t1 < t_next - 1e-9 * t_next.abs().max(1.0) {
            if self.steps >= cfg.max_steps {
                return Err(budget_error(cfg, self.steps, t1, self.total, &self.used));
            }
            return Err(SimError::Model(ModelError::Numerical(format!(
                "the tank integration stalled at t = {t1:.6} s"
            ))));
        }
        self.t = t1;
        self.y = y1;
        Ok(())
    }
}

//! The request of a run: the valve schedule, the load and the valves, the gas, and the bounds
//! every run is held to, with the checks that refuse a request before the first step.
//!
//! Equations: none of the model's. The quantities named here enter the pressure equation (7-13)
//! and the orifice law (B-8…B-12) in `rhs.rs`: the supply pressure P_s (absolute), the effective
//! areas A scaled by the phase's opening, the polytropic index n_g and the supply temperature
//! T_in. The bounds are the project's, not the thesis's: a schedule of T = Σ durations writes
//! N = ⌊T / Δt + 10⁻⁹⌋ + 1 ≤ [`MAX_SAMPLES`] rows ([`sample_rows`]), T ≤ [`MAX_DURATION_S`], and
//! at most [`SimConfig::max_steps`] accepted steps are taken.
//!
//! Why apart: a request is checked once and whole, before a run starts, so that a bad input is
//! refused with a message naming the value and what would be right (exit 2) instead of being
//! found half-way through an integration; the same check serves the muscle and the tank test.

use super::error::SimError;
use crate::model::{ATMOSPHERE_PA, AbsolutePressure};
use crate::units::{Dimension, format_si};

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

/// The most rows a simulation writes (the time series, one row per sample; a count). A request
/// whose schedule needs more at its sample interval is refused with [`SimError::TooManySamples`].
pub const MAX_SAMPLES: usize = 20_000;

/// The longest schedule a run may cover, s (about 11.6 days): at 10⁶ s the spacing of the time
/// variable is still 1.2·10⁻¹⁰ s, fine enough for the 10 µs event location; longer requests are
/// refused with [`SimError::TooLong`].
pub const MAX_DURATION_S: f64 = 1.0e6;

/// The lightest hung mass a run accepts, kg (1 g). Below it the load is lighter than a muscle's
/// own end fittings, which the model leaves out, so the motion computed is not the muscle's; and
/// the motion's time constant shrinks with the square root of the mass until the integrator's
/// steps underflow (`--mass 1e-300kg` stopped at "step size underflow").
pub const MIN_MASS_KG: f64 = 1e-3;

/// The default budget of accepted integration steps of one run (a count; about 3 s of work).
pub const MAX_STEPS: usize = 1_000_000;

/// The finest default sample interval, s: what [`default_sample_interval`] returns for a
/// schedule of up to (`MAX_SAMPLES` − 1) × 0.01 s ≈ 200 s.
pub const FINEST_DEFAULT_SAMPLE_S: f64 = 0.01;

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

/// Finite and strictly positive.
pub(super) fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

pub(super) fn check(cfg: &SimConfig) -> Result<(), SimError> {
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
    if cfg.mass_kg < MIN_MASS_KG {
        return bad(format!(
            "the hung mass {} (--mass) is below the lightest the model simulates, 1 g: a lighter load is lighter \
             than the muscle's own end fittings, which the model leaves out; e.g. 4.6 kg",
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

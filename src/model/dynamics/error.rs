//! Why a run is refused or stopped, in words a user can act on: each message names the quantity,
//! the value and what would be right.
//!
//! Equations: none of the thesis's. The step-budget message ([`SimError::StepBudget`]) estimates
//! the steps the whole run would need at the rate so far, N ≈ n T / t (n steps to reach t of a
//! T-long schedule), and the factor by which the stiff quantity would have to shrink to fit with
//! a margin, ½ N_max / N: the explicit steps of the valve-pressure equation (7-13) shrink in
//! proportion to the valve area, those of the smoothed friction μ_d tanh(K_f v) (7-21) in
//! proportion to K_f. The smoothed friction is taken for the stiff part when its stiffness
//! K_f f_d / m beats the mean step, K_f f_d / m · t / n > 1.
//!
//! Why apart: the messages are what a user reads and are reworded for reasons the model never
//! has; the counts of what the steps went to ([`StepUse`]) live beside the one message that reads
//! them, so that the integration loops only count.

use super::config::{MAX_DURATION_S, MAX_SAMPLES, SimConfig};
use crate::model::ModelError;
use crate::units::{Dimension, format_si};
use thiserror::Error;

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
        /// The finest interval that fits
        /// ([`default_sample_interval`](super::default_sample_interval)), s.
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

/// Accepted steps spent on each stiff part of the model, for the message of a run over budget.
#[derive(Default)]
pub(super) struct StepUse {
    /// Steps with the inlet open and its pressure integrated.
    pub(super) inlet: usize,
    /// Steps with the exhaust open and its pressure integrated.
    pub(super) exhaust: usize,
    /// Steps sliding with the smoothed (tanh) friction.
    pub(super) smooth_slip: usize,
    /// Largest [`Model::demand_ratio`](super::rhs::Model::demand_ratio) seen on an integrated open
    /// valve.
    pub(super) max_demand: f64,
    /// Largest dynamic friction force seen while sliding, N.
    pub(super) max_friction_n: f64,
}

/// The error of a run that reached its step budget at time `t_s` of `total_s`.
pub(super) fn budget_error(
    cfg: &SimConfig,
    steps: usize,
    t_s: f64,
    total_s: f64,
    u: &StepUse,
) -> SimError {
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

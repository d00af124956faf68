//! What a run returns: the samples of the time series, the figures read from them, the mass
//! balance and the energy bookkeeping.
//!
//! Energy, in the spirit of Table A-3 (appendix A), taken at the end of the first inflation (or
//! of the run):
//!
//! - input exergy E_in = ∫ W_in R T ln(P_s / P_atm) dt (a state of the integration);
//! - stored exergy of the gas E_s = P V ln(P / P_atm) − (P − P_atm) V;
//! - potential energy m g x, kinetic energy ½ m v²;
//! - friction work ∫ f v dt and lossless work ∫ F_0 v dt, states of their own, and the energy
//!   absorbed at the hard stops, summed when it happens, so that
//!   ∫ F_0 v dt = ½ m v² + m g x + friction + stops is a balance of terms computed apart;
//! - lost = E_in − E_s − m g x, the one remainder, and lost / E_in in %.
//!
//! Why apart: these are the types the callers (the CLI, the charts, the speed search) read, and
//! the closed forms of the bookkeeping are checked against the integrated terms by the tests;
//! neither depends on how the run was integrated.

use crate::model::ATMOSPHERE_PA;

use super::rhs::{NS, S_EF, S_EIN, S_P, S_V, S_WM};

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
    /// [`VELOCITY_WINDOW_S`](super::VELOCITY_WINDOW_S), the way a contraction curve such as
    /// Fig. 3-8 is read, m/s.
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

impl Energy {
    /// The bookkeeping at the state `y` (the end of the first inflation), with `impact_j` (J)
    /// absorbed at the stops until then, the gas volume `gas_volume_m3` (m³) and the contraction
    /// `steady_m` (m) there, for a mass of `mass_kg` (kg) weighing `weight_n` (N).
    pub(super) fn at(
        y: &[f64; NS],
        impact_j: f64,
        gas_volume_m3: f64,
        steady_m: f64,
        weight_n: f64,
        mass_kg: f64,
    ) -> Energy {
        let p_inf = y[S_P];
        let v_inf = gas_volume_m3;
        let stored = p_inf * v_inf * (p_inf / ATMOSPHERE_PA).ln() - (p_inf - ATMOSPHERE_PA) * v_inf;
        let potential = weight_n * steady_m;
        let input = y[S_EIN];
        let lost = input - stored - potential;
        Energy {
            input_j: input,
            stored_j: stored,
            potential_j: potential,
            friction_j: y[S_EF],
            mechanical_work_j: y[S_WM],
            kinetic_j: 0.5 * mass_kg * y[S_V] * y[S_V],
            impact_j,
            lost_j: lost,
            lost_pct: if input > 0.0 {
                lost / input * 100.0
            } else {
                0.0
            },
        }
    }
}

//! Bladder strains and wall stresses (thesis 5.1.1, eq. 5-1).
//!
//! The bladder is pressed against the inner face of the braid, so its outer diameter is D − t_f
//! (D the braid's mid-surface diameter). Hoop strain ε_h = (D − t_f)/B − 1 against the original
//! outer diameter B; longitudinal strain ε_l = L/L_b − 1 against its original length (thesis
//! 5.2: "hoop strain from D against B, longitudinal strain from L against the bladder's original
//! length"). Stresses follow [`StressLaw`](super::StressLaw): zero in compression (the tube
//! buckles), the (5-1) polynomial within its fit, its tangent beyond. The wall force per unit
//! length is σ·t_b with the original thickness, as in (5-2) and (5-4).

use super::Muscle;

/// Bladder stresses at a muscle state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BladderState {
    /// Hoop strain (dimensionless).
    pub hoop_strain: f64,
    /// Longitudinal strain (dimensionless).
    pub longitudinal_strain: f64,
    /// Hoop engineering stress σ_bh, Pa.
    pub hoop_stress_pa: f64,
    /// Longitudinal engineering stress σ_bl, Pa.
    pub longitudinal_stress_pa: f64,
}

/// Bladder state at braid diameter `diameter_m` (mid-surface) and overall length `length_m`.
pub fn bladder_state(m: &Muscle, diameter_m: f64, length_m: f64) -> BladderState {
    let bl = &m.bladder;
    let hoop_strain = (diameter_m - m.braid.thickness_m) / bl.diameter_m - 1.0;
    let longitudinal_strain = length_m / bl.length_m - 1.0;
    BladderState {
        hoop_strain,
        longitudinal_strain,
        hoop_stress_pa: bl.law.stress_pa(hoop_strain),
        longitudinal_stress_pa: bl.law.stress_pa(longitudinal_strain),
    }
}

//! Orifice mass flow through a valve (thesis 7.3 and appendix B, eqs. B-8…B-12, 7-11).
//!
//! W = K P_up A N(r) / √T_up, r = P_down / P_up, with
//!
//! K = √( γ/R · (2/(γ+1))^((γ+1)/(γ−1)) )                                   (B-12)
//! N(r) = √( (r^(2/γ) − r^((γ+1)/γ)) / ((γ−1)/2 · (2/(γ+1))^((γ+1)/(γ−1))) )  (B-10)
//!
//! and N = 1 when the flow is choked, r ≤ r_cr = (2/(γ+1))^(γ/(γ−1)) ≈ 0.528 for air. Corrections
//! to the printed text (MODEL_NOTES): the factor g in (B-2…B-12) is a British-units artefact and
//! is dropped in SI, and every pressure here is **absolute**. When the downstream pressure exceeds
//! the upstream one the flow reverses, with the roles of the two sides swapped.

use super::AbsolutePressure;

/// Ratio of specific heats of air.
pub const GAMMA: f64 = 1.4;
/// Specific gas constant of air, J/(kg·K).
pub const R_AIR: f64 = 287.05;

/// The flow constant K of (B-12), √(kg·K/J) = s·√K/m.
pub fn flow_constant() -> f64 {
    let g = GAMMA;
    (g / R_AIR * (2.0 / (g + 1.0)).powf((g + 1.0) / (g - 1.0))).sqrt()
}

/// Critical pressure ratio r_cr = (2/(γ+1))^(γ/(γ−1)).
pub fn critical_ratio() -> f64 {
    (2.0 / (GAMMA + 1.0)).powf(GAMMA / (GAMMA - 1.0))
}

/// The flow function N(r) of (B-10); 1 when choked.
pub fn flow_function(r: f64) -> f64 {
    let g = GAMMA;
    if r <= critical_ratio() {
        return 1.0;
    }
    if r >= 1.0 {
        return 0.0;
    }
    let num = r.powf(2.0 / g) - r.powf((g + 1.0) / g);
    let den = (g - 1.0) / 2.0 * (2.0 / (g + 1.0)).powf((g + 1.0) / (g - 1.0));
    (num / den).max(0.0).sqrt()
}

/// Mass flow from side a to side b through effective area `area_m2` (m²), kg/s; negative when
/// the flow goes from b to a. `t_a_k`, `t_b_k` are the gas temperatures (K) on each side.
pub fn mass_flow(
    area_m2: f64,
    p_a: AbsolutePressure,
    t_a_k: f64,
    p_b: AbsolutePressure,
    t_b_k: f64,
) -> f64 {
    if area_m2 <= 0.0 {
        return 0.0;
    }
    let (pa, pb) = (p_a.pa(), p_b.pa());
    if pa >= pb {
        flow_constant() * pa * area_m2 * flow_function(pb / pa) / t_a_k.sqrt()
    } else {
        -flow_constant() * pb * area_m2 * flow_function(pa / pb) / t_b_k.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn constants_of_air() {
        // K = √(1.4/287.05 · 0.8333^6) = 0.040418
        assert_relative_eq!(flow_constant(), 0.040_418, epsilon = 2e-5);
        assert_relative_eq!(critical_ratio(), 0.528_28, epsilon = 1e-5);
    }

    #[test]
    fn flow_function_is_continuous_at_the_critical_ratio() {
        let r = critical_ratio();
        assert_relative_eq!(flow_function(r + 1e-9), 1.0, epsilon = 1e-4);
        assert_eq!(flow_function(1.0), 0.0);
        assert!(flow_function(0.9) > 0.0 && flow_function(0.9) < 1.0);
    }

    #[test]
    fn choked_flow_hand_value_and_reversal() {
        // 0.00258 cm² from 308.3 kPa abs to the atmosphere at 293.15 K:
        // W = 0.040418 · 308325 · 2.58e-7 / √293.15 = 1.8766e-4 kg/s.
        let w = mass_flow(
            2.58e-7,
            AbsolutePressure(308_325.0),
            293.15,
            AbsolutePressure(101_325.0),
            293.15,
        );
        assert_relative_eq!(w, 1.8766e-4, max_relative = 1e-3);
        let back = mass_flow(
            2.58e-7,
            AbsolutePressure(101_325.0),
            293.15,
            AbsolutePressure(308_325.0),
            293.15,
        );
        assert_relative_eq!(back, -w, max_relative = 1e-12);
    }
}

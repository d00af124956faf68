//! Bladder strains and wall stresses (thesis 5.1.1, eq. 5-1), and the compression of a bladder
//! that shortens while the gas holds it against the braid.
//!
//! The bladder is pressed against the inner face of the braid, so its outer diameter is D − t_f
//! (D the braid's mid-surface diameter). Hoop strain ε_h = (D − t_f)/B − 1 against the original
//! outer diameter B; longitudinal strain ε_l = L/L_b − 1 against its original length (thesis
//! 5.2: "hoop strain from D against B, longitudinal strain from L against the bladder's original
//! length"). Stresses follow [`StressLaw`](super::StressLaw): zero in compression (the tube
//! buckles), the (5-1) polynomial within its fit, its tangent beyond. The wall force per unit
//! length is σ·t_b with the original thickness, as in (5-2) and (5-4).
//!
//! ## A bladder compressed under pressure ([`Inflation`])
//! A deflated bladder that is shortened buckles into loose folds and carries nothing, which is
//! what (5-1)'s zero in compression says; that is the state of an isometric test, set to its
//! length before it is inflated. A muscle that contracts *while inflated* shortens a bladder that
//! the gas presses on the fibres (at 200 kPa over the whole wall): it can neither slide nor buckle
//! away, so it follows the braid and is compressed axially, pushing the fixtures apart. How much
//! depends on its hoop state. A bladder the braid stretches round (λ_h > 1, the thesis's B ≈ D_o
//! prototypes, λ_h ≈ 1.9 when contracted) shortens by itself: an incompressible membrane held at
//! λ_h is free of axial stress at λ = λ_h^(−1/2) (0.73 at λ_h = 1.9), about as far as the muscle
//! contracts. A bladder *wider than the braid* (B = 2.0 cm in the 0.9 cm braid of Tables;
//! thesis 3.3.5: a bladder wider than the braid "is initially deformed and this can lead to a
//! disproportional inflation of the bladder and the muscle", and 3.2 on the D0.9 braid expanded
//! by its bladder) is folded round at every state, gets no such shortening, and is compressed by
//! the whole contraction.
//!
//! With incompressible neo-Hookean rubber (Treloar 1975; Ogden 1984, 4.3), σ_r = 0 through the
//! thin wall, axial stretch λ = L / L_r from the length L_r = min(L_b, L_i) at which the muscle was
//! inflated (L_i; a bladder already shortened when deflated keeps that slack in its folds), and
//! hoop stretch λ_h = max((D − t_f)/B, λ^(−1/2)) (the braid's, or, while the bladder is folded,
//! the free lateral stretch λ^(−1/2) of uniaxial compression), the axial force on the original
//! section A_0 = π (B − t_b) t_b is
//!
//! N_z = μ A_0 (λ − 1/(λ³ λ_h²)),
//!
//! and its compressive part C = max(0, −N_z) adds to the longitudinal load the fibres carry
//! (F_l of (5-4), so also to friction's μ_s F_l). Folded, C = μ A_0 (1/λ² − λ), the uniaxial
//! neo-Hookean compression. μ is the least-squares neo-Hookean modulus of the bladder's own law
//! ([`StressLaw::neo_hookean_modulus_pa`](super::StressLaw::neo_hookean_modulus_pa), 392.4 kPa for
//! (5-1)); nothing is fitted to the contraction tables. The tension side stays (5-1) against L_b,
//! as before: the coupled membrane in tension as well (a hoop-stretched bladder held at its
//! length pulls the fixtures together) was tried in an earlier stop (issue 10's variant A) and
//! took the isometric MAPE from 11.1 % to 16.2 %.
//!
//! Carried wherever a muscle moves under pressure after it was inflated: the hanging-mass
//! equilibrium and the usable stroke ([`equilibrium`](super::equilibrium)), a design's concentric
//! stroke (the sweep and its charts, inflated at rest), an isometric design's sealed muscle
//! (charged at 35°, then moved to its operating length: force and stiffness, sweep and charts),
//! and the simulation on valves. Shortcuts, named: the simulation keeps the deflated length as
//! the reference for the whole schedule (exact while every exhaust lets the mass pull the muscle
//! back there); the maps of `bpm export` and the force and stiffness at a state (`bpm predict`,
//! the Python `Muscle.force`, `stiffness`) are of a muscle inflated where it is held.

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

/// The inflation history of a muscle that its bladder remembers: the length L_i at which the
/// muscle was inflated (see the [module doc](self)). Build it once per muscle and inflation with
/// [`Inflation::new`]; [`Inflation::compression_n`] is then a few flops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inflation {
    /// Axial reference length L_r = min(L_b, L_i), m.
    reference_m: f64,
    /// Neo-Hookean modulus μ of the bladder, Pa.
    modulus_pa: f64,
    /// Original section A_0 = π (B − t_b) t_b, m².
    section_m2: f64,
    /// Original outer diameter B, m.
    diameter_m: f64,
    /// Braid wall thickness t_f, m.
    braid_thickness_m: f64,
}

impl Inflation {
    /// Muscle `m` inflated at overall length `inflated_at_m` (m): the deflated length under the
    /// mass of a concentric test, the rest length of a design's stroke.
    pub fn new(m: &Muscle, inflated_at_m: f64) -> Inflation {
        Self::with_modulus(m, inflated_at_m, m.bladder.law.neo_hookean_modulus_pa())
    }

    /// [`Inflation::new`] with the bladder law's neo-Hookean modulus `modulus_pa` (Pa) already
    /// known: a sweep computes it once for its family, not once per cell.
    pub fn with_modulus(m: &Muscle, inflated_at_m: f64, modulus_pa: f64) -> Inflation {
        let bl = &m.bladder;
        Inflation {
            reference_m: bl.length_m.min(inflated_at_m),
            modulus_pa,
            section_m2: std::f64::consts::PI * (bl.diameter_m - bl.thickness_m) * bl.thickness_m,
            diameter_m: bl.diameter_m,
            braid_thickness_m: m.braid.thickness_m,
        }
    }

    /// The bladder's axial compression C ≥ 0 at braid diameter `diameter_m` (mid-surface) and
    /// overall length `length_m`, N: zero unless the muscle is shorter than L_r.
    #[inline]
    pub fn compression_n(&self, diameter_m: f64, length_m: f64) -> f64 {
        let lam = length_m / self.reference_m;
        if !(lam < 1.0 && lam > 0.0) {
            return 0.0;
        }
        let braid_hoop = (diameter_m - self.braid_thickness_m) / self.diameter_m;
        let free_hoop_sq = 1.0 / lam;
        let hoop = braid_hoop.max(0.0);
        let hoop_sq = (hoop * hoop).max(free_hoop_sq);
        let excess = 1.0 / (lam * lam * lam * hoop_sq) - lam;
        if excess > 0.0 {
            self.modulus_pa * self.section_m2 * excess
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn d09() -> Muscle {
        Muscle::doumit_pet(3.0, 0.009, 0.013, 0.020).unwrap()
    }

    #[test]
    fn thesis_butyl_neo_hookean_modulus() {
        // Least squares of μ(λ − λ⁻²) to (5-1) over 0–100 % strain, by hand with 1001 points:
        // 392.40 kPa.
        let mu = crate::model::StressLaw::thesis_butyl().neo_hookean_modulus_pa();
        assert_relative_eq!(mu, 392.4e3, max_relative = 5e-4);
    }

    #[test]
    fn a_folded_bladder_is_in_uniaxial_compression() {
        // n3_D0.9: B = 2 cm is wider than the braid's bore at 1.8 cm, so λ_h is the free
        // λ^(−1/2) and C = μ A_0 (1/λ² − λ). At λ = 0.8: 1.5625 − 0.8 = 0.7625;
        // A_0 = π·19 mm·1 mm = 59.69 mm²; C = 392.4 kPa · 59.69 mm² · 0.7625 = 17.86 N.
        let m = d09();
        let inf = Inflation::new(&m, 0.20);
        let c = inf.compression_n(0.018, 0.16);
        let mu = m.bladder.law.neo_hookean_modulus_pa();
        let a0 = std::f64::consts::PI * 0.019 * 0.001;
        assert_relative_eq!(c, mu * a0 * (1.0 / 0.64 - 0.8), max_relative = 1e-12);
        assert_relative_eq!(c, 17.86, max_relative = 2e-3);
    }

    #[test]
    fn a_bladder_stretched_round_shortens_by_itself() {
        // A D1.9 muscle contracted from 32.1 to 23.4 cm (λ = 0.729) at D = 3.8 cm: λ_h =
        // (3.8 − 0.0508)/2.0 = 1.8746, and λ_h^(−1/2) = 0.730 > λ: a compression of
        // μ A_0 (1/(λ³ λ_h²) − λ) = μ A_0 · 0.0018, a few tenths of a newton.
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        let inf = Inflation::new(&m, 0.321);
        let (lam, hoop) = (0.234 / 0.321, (0.038 - m.braid.thickness_m) / 0.020);
        let expect = m.bladder.law.neo_hookean_modulus_pa()
            * std::f64::consts::PI
            * 0.019
            * 0.001
            * (1.0 / (lam * lam * lam * hoop * hoop) - lam);
        let c = inf.compression_n(0.038, 0.234);
        assert_relative_eq!(c, expect, max_relative = 1e-12);
        assert!(c > 0.0 && c < 0.5, "{c}");
        // Contracted less, the stretched bladder is free of axial compression.
        assert_eq!(inf.compression_n(0.038, 0.25), 0.0);
    }

    #[test]
    fn no_compression_where_the_muscle_was_inflated_or_beyond() {
        let m = d09();
        let inf = Inflation::new(&m, 0.215);
        assert_eq!(inf.compression_n(0.013, 0.215), 0.0);
        assert_eq!(inf.compression_n(0.012, 0.22), 0.0);
        // An isometric test: inflated at the length it is held at.
        assert_eq!(Inflation::new(&m, 0.18).compression_n(0.018, 0.18), 0.0);
        // A muscle inflated longer than its bladder: compressed only from L_b on.
        let lb = m.bladder.length_m;
        let long = Inflation::new(&m, lb + 0.01);
        assert_eq!(long.compression_n(0.012, lb), 0.0);
        assert!(long.compression_n(0.012, lb - 0.01) > 0.0);
    }

    #[test]
    fn compression_grows_with_contraction() {
        let m = d09();
        let inf = Inflation::new(&m, 0.215);
        let mut last = 0.0;
        for i in 1..40 {
            let l = 0.215 - 0.001 * i as f64;
            let c = inf.compression_n(0.016, l);
            assert!(c > last, "{l}: {c} after {last}");
            last = c;
        }
    }
}

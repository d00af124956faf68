//! The muscle as data: braid, bladder, end fixtures, and the `doumit-pet` preset.
//!
//! A muscle is described by what can be measured on the bench, not by derived angles:
//!
//! - braid: uncoiled fibre length L_y, turns n, band count N, band width w, braid wall thickness
//!   t_f, fibre modulus E and Poisson ratio ν, friction coefficients μ_s, μ_d;
//! - bladder: original outer diameter B, wall thickness t_b, original length, stress–strain law;
//! - ends: fixture diameter d and cone generator length L_z (thesis 4.1).
//!
//! The braid as made is measured at θ_o = 20° (thesis 3.2): D_o and L_o there, so
//! L_y = π n D_o / sin θ_o and L_o = L_y cos θ_o (from 4-1, 4-2).
//!
//! ## The `doumit-pet` preset (thesis prototypes) and where each value comes from
//! | value | source |
//! |---|---|
//! | θ_o = 20° | 3.2: "D_o and L_o are measured when the braid angle is 20°" |
//! | w = 0.96 mm | 5.1.2: four 0.254 mm PET monofilaments form a band ≈ 0.96 mm wide |
//! | N·w | Table 4-2 with (4-10): sin θ_js cos θ_js = N w / (2 L_y / n); 12° for the D1.9 braid, 13.5° for the D0.9 braid; between and beyond them the power law through both ([`pet_band_cover_m`]), so the family is smooth in D_o |
//! | t_f = 0.508 mm | two crossing layers of 0.254 mm filaments (5.1.2) |
//! | E = 3 GPa | 5.1.2, PET tensile test (Fig. 5-2) |
//! | ν = 0.40 | PET handbook value (the thesis gives none) |
//! | μ_s = μ_d = 0.20 | 5.1.2: PET on PET 0.2–0.3; the lower bound, not fitted |
//! | B, t_b = 1.0 mm | 3.3.5 (bladder codes B2.0, B1.4), 5.1.1 (test strips 0.1 cm thick) |
//! | bladder length = L_o | 3.3.5: bladder length selected to match the braid |
//! | stress law | (5-1), fitted by the thesis up to about 100 % strain |
//! | L_z = max(D_max − d, d − D_min)/2 | see below |
//!
//! The thesis measured L_z but printed no value. The preset takes the shortest generator that
//! lets the end reach every diameter the braid can take, from the fixture to the jammed diameters
//! D_min and D_max (4-8, 4-11): for the usual fixture, smaller than the mid-range diameter, the
//! end cone lies flat (β = 90°) at full contraction. This is geometry, not a fitted constant; a
//! muscle TOML may override it.

use super::wall::Wall;
use super::{ModelError, in_range, positive};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Braid angle at which D_o and L_o are measured (thesis 3.2), rad.
pub const THETA_O: f64 = 20.0 * PI / 180.0;

/// A bladder stress–strain law: engineering stress (Pa) against engineering strain.
///
/// Within `0 ≤ ε ≤ fit_max_strain` the stress is the polynomial
/// σ = Σ c_k ε^k (coefficients in kPa, ascending powers), as the thesis fitted it (5-1), floored at
/// zero. Beyond the fitted range the tangent at `fit_max_strain` is continued: the polynomial's
/// ε⁶ term makes it meaningless past the test (MODEL_NOTES). A compressed bladder (ε ≤ 0) buckles
/// and carries no stress in this law; a bladder compressed while the gas holds it against the
/// braid cannot buckle away, and [`Inflation`](super::bladder::Inflation) gives its load.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StressLaw {
    /// Polynomial coefficients in kPa, c_0 first.
    pub coefficients_kpa: [f64; 7],
    /// Largest strain of the tensile test the polynomial was fitted to (dimensionless).
    pub fit_max_strain: f64,
}

impl StressLaw {
    /// Thesis eq. (5-1) for the butyl (bicycle tube) bladder:
    /// σ_b = 17331ε⁶ − 58131ε⁵ + 75592ε⁴ − 46824ε³ + 13175ε² − 408ε − 3.5 (kPa).
    pub fn thesis_butyl() -> Self {
        StressLaw {
            coefficients_kpa: [-3.5, -408.0, 13175.0, -46824.0, 75592.0, -58131.0, 17331.0],
            fit_max_strain: 1.0,
        }
    }

    fn poly(&self, e: f64) -> (f64, f64) {
        // Horner for value and derivative, kPa.
        let c = &self.coefficients_kpa;
        let mut v = 0.0;
        let mut d = 0.0;
        for &ck in c.iter().rev() {
            d = d * e + v;
            v = v * e + ck;
        }
        (v, d)
    }

    /// Engineering stress in Pa at engineering strain `strain`.
    pub fn stress_pa(&self, strain: f64) -> f64 {
        if strain <= 0.0 {
            return 0.0;
        }
        let em = self.fit_max_strain;
        let kpa = if strain <= em {
            self.poly(strain).0
        } else {
            let (v, d) = self.poly(em);
            v + d * (strain - em)
        };
        kpa.max(0.0) * 1e3
    }

    /// The shear modulus μ of the incompressible neo-Hookean rubber closest to this law, Pa: the
    /// least-squares fit of the neo-Hookean uniaxial engineering stress μ (λ − 1/λ²), λ = 1 + ε
    /// (Treloar 1975; Ogden 1984, 4.3), to [`StressLaw::stress_pa`] over the tested range
    /// 0 ≤ ε ≤ `fit_max_strain`, μ = ∫ b σ dε / ∫ b² dε with b = λ − 1/λ² (composite Simpson, 128
    /// intervals). For the thesis butyl (5-1) it is 392.4 kPa (initial Young's modulus 3μ =
    /// 1.18 MPa). [`Inflation`](super::bladder::Inflation) uses it for the bladder's compression,
    /// which the tensile test of Fig. 5-1 does not cover; it scales with the law, so a calibrated
    /// `bladder_stiffness` scales it too.
    pub fn neo_hookean_modulus_pa(&self) -> f64 {
        const N: usize = 128;
        let h = self.fit_max_strain / N as f64;
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..=N {
            let e = i as f64 * h;
            let w = if i == 0 || i == N {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let l = 1.0 + e;
            let b = l - 1.0 / (l * l);
            num += w * b * self.stress_pa(e);
            den += w * b * b;
        }
        if den > 0.0 { num / den } else { 0.0 }
    }
}

/// Uncoiled fibre length L_y = π n D_o / sin θ_o of a braid of `turns` revolutions whose
/// original diameter is `d_o` at θ_o (4-1, 4-2), in the unit of `d_o`.
pub fn fibre_length(turns: f64, d_o: f64) -> f64 {
    PI * turns * d_o / THETA_O.sin()
}

/// The braided sleeve. All lengths in m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Braid {
    /// Uncoiled fibre (yarn) length L_y, m.
    pub fibre_length_m: f64,
    /// Fibre revolutions n over the braid length (may be fractional).
    pub turns: f64,
    /// Number of fibre bands N in the braid (both directions together; effective value).
    pub band_count: f64,
    /// Width w of one band, m.
    pub band_width_m: f64,
    /// Braid wall thickness t_f, m.
    pub thickness_m: f64,
    /// Fibre Young's modulus E, Pa.
    pub fibre_modulus_pa: f64,
    /// Fibre Poisson ratio ν (dimensionless).
    pub poisson_ratio: f64,
    /// Static fibre-on-fibre friction coefficient μ_s.
    pub friction_static: f64,
    /// Dynamic fibre-on-fibre friction coefficient μ_d.
    pub friction_dynamic: f64,
}

impl Braid {
    /// Braid diameter at θ = 90°, D_90 = L_y / (π n), m (4-1 at θ = 90°).
    pub fn d90_m(&self) -> f64 {
        self.fibre_length_m / (PI * self.turns)
    }
    /// Fibre length per turn L_y / n, m.
    pub fn fibre_per_turn_m(&self) -> f64 {
        self.fibre_length_m / self.turns
    }
    /// Original braid diameter D_o at θ_o = 20°, m.
    pub fn original_diameter_m(&self) -> f64 {
        self.d90_m() * THETA_O.sin()
    }
    /// Original braid length L_o = L_y cos θ_o, m.
    pub fn original_length_m(&self) -> f64 {
        self.fibre_length_m * THETA_O.cos()
    }
}

/// The elastic inner tube. Lengths in m.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bladder {
    /// Original (unstretched) outer diameter B, m.
    pub diameter_m: f64,
    /// Wall thickness t_b, m.
    pub thickness_m: f64,
    /// Original length between the fixtures, m.
    pub length_m: f64,
    /// Stress–strain law of the wall material.
    pub law: StressLaw,
}

/// A complete muscle description. Build it with [`Muscle::new`] (validates) or
/// [`Muscle::doumit_pet`] (the thesis preset).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Muscle {
    /// The braided sleeve.
    pub braid: Braid,
    /// The bladder.
    pub bladder: Bladder,
    /// End-fixture diameter d, m.
    pub end_diameter_m: f64,
    /// Cone generator length L_z of each end, m (invariant, thesis 4.1).
    pub cone_generator_m: f64,
    /// The thick elastomer wall of a muscle whose fibres are embedded in it (a commercial tube
    /// such as the Festo DMSP, [`Wall`]); `None` for a braid over a thin bladder (the thesis
    /// prototypes). Its presence selects the thick-tube terms of the force-based model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall: Option<Wall>,
}

/// Band width of the thesis PET braid, m (5.1.2).
pub const PET_BAND_WIDTH_M: f64 = 0.96e-3;
/// PET filament diameter, m (5.1.2).
pub const PET_FILAMENT_M: f64 = 0.254e-3;

/// Braid coverage N·w of the thesis's D1.9 braid, m: (4-10) with its computed stretched
/// jamming angle of 12° (Table 4-2), N·w = 2 (π D_o / sin θ_o) sin 12° cos 12°.
fn pet_cover_d19() -> f64 {
    let js = 12.0 * PI / 180.0;
    2.0 * (PI * 0.019 / THETA_O.sin()) * js.sin() * js.cos()
}

/// Braid coverage N·w of the thesis's D0.9 braid, m: (4-10) with 13.5° (Table 4-2).
fn pet_cover_d09() -> f64 {
    let js = 13.5 * PI / 180.0;
    2.0 * (PI * 0.009 / THETA_O.sin()) * js.sin() * js.cos()
}

/// Band coverage N·w of a PET braid of original diameter `d_o_m` (m), m.
///
/// The thesis measured two braids: D1.9 (12°) and D0.9 (13.5°), Table 4-2. Through (4-10) they
/// fix N·w = 7.10 cm and 3.75 cm: the narrower braid has fewer bands, but not in proportion to
/// its circumference (a braid of the D1.9 coverage scaled down to 0.9 cm would jam at 32°). A
/// sweep needs one smooth family, so N·w follows the power law through the two measured braids,
/// N·w = N·w₁.₉ (D_o / 1.9 cm)^α with α = ln(N·w₀.₉ / N·w₁.₉) / ln(0.9 / 1.9) = 0.855: both
/// measured braids are reproduced exactly and every other diameter lies on one curve (12.5° at
/// 1.45 cm, 10.4° at 5 cm, 14.8° at 0.5 cm). It replaces a switch at D_o = 0.9 ± 0.1 cm that
/// made the jamming angle jump inside a continuous design variable.
pub fn pet_band_cover_m(d_o_m: f64) -> f64 {
    let (c19, c09) = (pet_cover_d19(), pet_cover_d09());
    let alpha = (c09 / c19).ln() / (0.009f64 / 0.019).ln();
    c19 * (d_o_m / 0.019).powf(alpha)
}

/// The smallest diameter (bladder, end fixture) of a muscle a user describes, m: about the size of
/// the smallest braided muscles made (micro-McKibben, about 1 mm across).
pub const MIN_DIAMETER_M: f64 = 1e-3;
/// The largest diameter, m: five times the largest braided muscles made (about 10 cm across).
pub const MAX_DIAMETER_M: f64 = 0.5;
/// The shortest bladder or fibre, m.
pub const MIN_LENGTH_M: f64 = 1e-3;
/// The longest bladder or fibre, m: twice the longest commercial muscles (about 9 m).
pub const MAX_LENGTH_M: f64 = 20.0;
/// The softest braid fibre, Pa: below polyethylene's 0.2 GPa a fibre stretches instead of
/// turning pressure into pull (a modulus of 1 Pa predicted 0 N).
pub const MIN_FIBRE_MODULUS_PA: f64 = 100e6;
/// The stiffest braid fibre, Pa: above carbon fibre's 0.9 TPa.
pub const MAX_FIBRE_MODULUS_PA: f64 = 1e12;

impl Muscle {
    /// Validate and build a muscle description.
    pub fn new(
        braid: Braid,
        bladder: Bladder,
        end_diameter_m: f64,
        cone_generator_m: f64,
    ) -> Result<Self, ModelError> {
        let m = Muscle {
            braid,
            bladder,
            end_diameter_m,
            cone_generator_m,
            wall: None,
        };
        m.validate()?;
        Ok(m)
    }

    /// The thesis preset: PET braid of original diameter `d_o_m` (at 20°) with `turns`
    /// revolutions, end fixtures of diameter `end_m`, butyl bladder of diameter `bladder_m`.
    pub fn doumit_pet(
        turns: f64,
        d_o_m: f64,
        end_m: f64,
        bladder_m: f64,
    ) -> Result<Self, ModelError> {
        positive("braid.turns", turns)?;
        positive("d_o", d_o_m)?;
        positive("end_diameter_m", end_m)?;
        positive("bladder.diameter_m", bladder_m)?;
        let fibre_length = fibre_length(turns, d_o_m);
        let nw = pet_band_cover_m(d_o_m);
        let braid = Braid {
            fibre_length_m: fibre_length,
            turns,
            band_count: nw / PET_BAND_WIDTH_M,
            band_width_m: PET_BAND_WIDTH_M,
            thickness_m: 2.0 * PET_FILAMENT_M,
            fibre_modulus_pa: 3.0e9,
            poisson_ratio: 0.40,
            friction_static: 0.20,
            friction_dynamic: 0.20,
        };
        let bladder = Bladder {
            diameter_m: bladder_m,
            thickness_m: 1.0e-3,
            length_m: braid.original_length_m(),
            law: StressLaw::thesis_butyl(),
        };
        let cone = default_cone_generator(&braid, end_m)?;
        Muscle::new(braid, bladder, end_m, cone)
    }

    /// Check every field against its physical range.
    pub fn validate(&self) -> Result<(), ModelError> {
        self.validate_with_max_diameter(None)
    }

    /// [`Muscle::validate`] and the physical ranges of a muscle a user describes (a muscle file):
    /// sizes and a fibre stiffness that a braided pneumatic muscle can have. The model would
    /// compute numbers outside them (a 1 µm bladder gave 2.8·10⁷ N, a fibre modulus of 1 Pa 0 N),
    /// but they would describe no muscle; such a value is a unit slip.
    pub fn validate_physical(&self) -> Result<(), ModelError> {
        self.validate()?;
        let range = |name: &'static str, value: f64, lo: f64, hi: f64, why: &str| {
            if (lo..=hi).contains(&value) {
                Ok(())
            } else {
                Err(ModelError::InvalidParameter {
                    name,
                    value,
                    expected: format!("a value in [{lo}, {hi}] ({why})"),
                })
            }
        };
        let why_d = "1 mm to 50 cm: the smallest braided muscles made are about 1 mm across, \
                     the largest about 10 cm; is the value in m?";
        let why_l =
            "1 mm to 20 m: the longest commercial muscles are about 9 m; is the value in m?";
        range(
            "bladder.diameter_m",
            self.bladder.diameter_m,
            MIN_DIAMETER_M,
            MAX_DIAMETER_M,
            why_d,
        )?;
        range(
            "end_diameter_m",
            self.end_diameter_m,
            MIN_DIAMETER_M,
            MAX_DIAMETER_M,
            why_d,
        )?;
        range(
            "bladder.length_m",
            self.bladder.length_m,
            MIN_LENGTH_M,
            MAX_LENGTH_M,
            why_l,
        )?;
        range(
            "braid.fibre_length_m",
            self.braid.fibre_length_m,
            MIN_LENGTH_M,
            MAX_LENGTH_M,
            why_l,
        )?;
        range(
            "braid.fibre_modulus_pa",
            self.braid.fibre_modulus_pa,
            MIN_FIBRE_MODULUS_PA,
            MAX_FIBRE_MODULUS_PA,
            "100 MPa to 1 TPa: braid fibres run from polyethylene (about 0.2 GPa) through PET \
             (3 GPa, the thesis's) to carbon (up to 0.9 TPa); is the value in Pa?",
        )
    }

    /// [`Muscle::validate`] with D_max (4-11) of this braid already known (as the cone generator
    /// computes it), or computed here when `None`.
    pub(crate) fn validate_with_max_diameter(&self, d_max: Option<f64>) -> Result<(), ModelError> {
        let b = &self.braid;
        positive("braid.fibre_length_m", b.fibre_length_m)?;
        positive("braid.turns", b.turns)?;
        positive("braid.band_count", b.band_count)?;
        positive("braid.band_width_m", b.band_width_m)?;
        in_range("braid.thickness_m", b.thickness_m, 0.0, 0.1 * b.d90_m())?;
        positive("braid.fibre_modulus_pa", b.fibre_modulus_pa)?;
        in_range("braid.poisson_ratio", b.poisson_ratio, 0.0, 0.5)?;
        in_range("braid.friction_static", b.friction_static, 0.0, 2.0)?;
        in_range("braid.friction_dynamic", b.friction_dynamic, 0.0, 2.0)?;
        let cover = b.band_count * b.band_width_m / (2.0 * b.fibre_per_turn_m());
        if cover >= 0.5 {
            return Err(ModelError::InvalidParameter {
                name: "braid.band_count",
                value: b.band_count,
                expected: format!(
                    "N·w/(2 L_y/n) < 0.5 so that the braid can move between its jamming angles (4-10); \
                     here it is {cover:.3}"
                ),
            });
        }
        let bl = &self.bladder;
        positive("bladder.diameter_m", bl.diameter_m)?;
        in_range(
            "bladder.thickness_m",
            bl.thickness_m,
            0.0,
            0.25 * bl.diameter_m,
        )?;
        positive("bladder.length_m", bl.length_m)?;
        positive("bladder.law.fit_max_strain", bl.law.fit_max_strain)?;
        if bl.law.coefficients_kpa.iter().any(|c| !c.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "bladder.law.coefficients_kpa",
                value: f64::NAN,
                expected: "finite coefficients".into(),
            });
        }
        positive("end_diameter_m", self.end_diameter_m)?;
        let d_max = match d_max {
            Some(d) => d,
            None => super::geometry::max_diameter_m(b)?,
        };
        if self.end_diameter_m >= d_max {
            return Err(ModelError::InvalidParameter {
                name: "end_diameter_m",
                value: self.end_diameter_m,
                expected: format!(
                    "less than the largest diameter the braid can reach, D_max = {:.2} cm (4-11)",
                    d_max * 100.0
                ),
            });
        }
        positive("cone_generator_m", self.cone_generator_m)?;
        if let Some(w) = &self.wall {
            w.validate(b)?;
        }
        Ok(())
    }
}

/// The preset's cone generator: the shortest that lets the end span from the fixture to every
/// diameter the braid can take, L_z = max(D_max − d, d − D_min)/2 (for the usual fixture, smaller
/// than the mid-range diameter, (D_max − d)/2: the end opens flat at jamming).
pub fn default_cone_generator(braid: &Braid, end_m: f64) -> Result<f64, ModelError> {
    Ok(cone_generator_and_max_diameter(braid, end_m)?.0)
}

/// [`default_cone_generator`] and the braid's D_max, m.
pub(crate) fn cone_generator_and_max_diameter(
    braid: &Braid,
    end_m: f64,
) -> Result<(f64, f64), ModelError> {
    // D_max = D_90 sin θ_jc and D_min = D_90 sin θ_js (4-11), from one evaluation of (4-10).
    let (js, jc) = super::geometry::jamming_angles(braid)?;
    cone_generator_with(braid, end_m, [js.sin(), jc.sin()])
}

/// [`cone_generator_and_max_diameter`] with the sines of the braid's jamming angles
/// `[sin θ_js, sin θ_jc]` already known (a family knows them once for all its braids).
pub(crate) fn cone_generator_with(
    braid: &Braid,
    end_m: f64,
    [sin_js, sin_jc]: [f64; 2],
) -> Result<(f64, f64), ModelError> {
    let d_max = braid.d90_m() * sin_jc;
    if end_m >= d_max {
        return Err(ModelError::InvalidParameter {
            name: "end_diameter_m",
            value: end_m,
            expected: format!(
                "less than the largest diameter the braid can reach, D_max = {:.2} cm (4-11)",
                d_max * 100.0
            ),
        });
    }
    let d_min = braid.d90_m() * sin_js;
    Ok(((d_max - end_m).max(end_m - d_min) / 2.0, d_max))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn preset_matches_the_thesis_braid() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        // L_y = π·2·1.9 cm / sin 20° = 34.9046 cm; L_o = 32.800 cm.
        assert_relative_eq!(m.braid.fibre_length_m, 0.349_046, epsilon = 1e-6);
        assert_relative_eq!(m.braid.original_length_m(), 0.327_996, epsilon = 1e-6);
        assert_relative_eq!(m.braid.original_diameter_m(), 0.019, epsilon = 1e-12);
        // N·w = 2·17.45 cm·sin12°cos12° = 7.10 cm → 74 bands of 0.96 mm.
        assert_relative_eq!(m.braid.band_count, 73.94, epsilon = 0.01);
    }

    #[test]
    fn stress_law_pins_the_thesis_polynomial() {
        let law = StressLaw::thesis_butyl();
        // Hand value at ε = 0.5: 270.8 − 1816.6 + 4724.5 − 5853 + 3293.75 − 204 − 3.5 = 412.0 kPa.
        assert_relative_eq!(law.stress_pa(0.5), 411_953.1, epsilon = 1.0);
        // ε = 1: 17331 − 58131 + 75592 − 46824 + 13175 − 408 − 3.5 = 731.5 kPa.
        assert_relative_eq!(law.stress_pa(1.0), 731_500.0, epsilon = 1.0);
        // Beyond the fit: tangent slope at 1 is 1169 kPa per unit strain.
        assert_relative_eq!(
            law.stress_pa(1.5),
            731_500.0 + 0.5 * 1_169_000.0,
            epsilon = 1.0
        );
        assert_eq!(law.stress_pa(-0.1), 0.0);
        assert_eq!(law.stress_pa(0.01), 0.0); // the fit's toe is negative: floored
    }

    #[test]
    fn invalid_fixture_is_an_error_not_a_panic() {
        let err = Muscle::doumit_pet(2.0, 0.019, 0.06, 0.02).unwrap_err();
        assert!(err.to_string().contains("end_diameter_m"), "{err}");
        assert!(Muscle::doumit_pet(-1.0, 0.019, 0.013, 0.02).is_err());
    }
}

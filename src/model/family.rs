//! A muscle family: how a sweep (or a validation over many prototypes) builds a muscle of any
//! turns n, original diameter D_o and fixture d from one template.
//!
//! It lives with the physics because what carries over from the template is a physical claim:
//! the same materials (fibre, bladder, friction), the same wall thicknesses, the same
//! bladder-to-braid diameter ratio B / D_o, and the same end geometry relative to the braid. The
//! braid follows from the definitions of thesis 4.1: L_y = π n D_o / sin θ_o (4-1, 4-2).
//!
//! - **Coverage N·w.** The template's coverage per unit fibre length per turn, N·w / (L_y / n),
//!   carries over, which keeps its jamming angles (4-10) at every diameter: the family is one
//!   braid construction scaled, its band count growing with its circumference. For the
//!   `doumit-pet` family the template is the D1.9 braid (12°). The prototype preset
//!   [`Muscle::doumit_pet`] instead follows the PET braid law through the two measured braids
//!   ([`pet_band_cover_m`](super::muscle::pet_band_cover_m)), which reproduces the D0.9 braid's
//!   13.5° as well; a family keeps one coverage so that its geometry in braid angles is the same
//!   at every D_o (every length of the frustum model, L_y, D_90, d and L_z, is then proportional
//!   to D_o at a given n and d/D_o), which the sweep relies on to find a braid family's
//!   reachable angles once.
//! - **End cones.** The cone generator L_z keeps the template's ratio to the shortest generator
//!   that reaches every reachable diameter, L_z / max(D_max − d, d − D_min)/2. For the preset that
//!   ratio is exactly 1; for a muscle whose cone was calibrated (`bpm calibrate --fit cone`) the
//!   calibrated end geometry carries over, so the calibrated muscle predicts the same in
//!   `validate --muscle` and `design --muscle` as in `predict` (for its own n, D_o and d the
//!   family gives back the template itself).
//! - **A thick wall** (`[wall]`, the `tube` family of commercial muscles, [`Wall`]) keeps its
//!   bore and cover in proportion to D_o and its rest length in proportion to L_o, so the
//!   unstressed braid angle θ_r and the wall's share of the cross-section carry over.

use super::muscle::{cone_generator_and_max_diameter, cone_generator_with, default_cone_generator};
use super::{ModelError, Muscle, Wall};
use serde::{Deserialize, Serialize};

/// The braid and bladder family a sweep builds its candidates from (see the module doc). It is
/// stored whole in a shard's state, so a merge builds exactly the muscles the shards built.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MuscleFamily {
    /// Where it came from ("doumit-pet" or a file).
    pub source: String,
    template: Muscle,
    /// N·w / (L_y / n) of the template, dimensionless.
    coverage: f64,
    /// L_z of the template over its shortest reaching generator, dimensionless.
    cone_ratio: f64,
    /// [sin θ_js, sin θ_jc] of the coverage (4-10), the same for every braid of the family, so
    /// that building a muscle evaluates no trigonometry for its cone; `None` (a coverage that
    /// jams, or a state written before this field) evaluates them per braid.
    #[serde(default)]
    jamming_sines: Option<[f64; 2]>,
}

impl MuscleFamily {
    /// The thesis PET braid with a bladder that matches the braid (B = D_o, thesis 3.3.5).
    pub fn doumit_pet() -> MuscleFamily {
        let template = Muscle::doumit_pet(1.0, 0.019, 0.013, 0.019).expect("preset is valid");
        MuscleFamily::from_muscle("doumit-pet".into(), template)
    }

    /// The neo-Hookean modulus of the family's bladder law, Pa: every muscle of the family keeps
    /// the template's law ([`Inflation::with_modulus`](super::bladder::Inflation::with_modulus)).
    pub fn bladder_modulus_pa(&self) -> f64 {
        self.template.bladder.law.neo_hookean_modulus_pa()
    }

    /// A family from any muscle description. Its cone ratio is measured against the shortest
    /// reaching generator of its own braid; a template whose fixture is too wide for that keeps
    /// ratio 1.
    pub fn from_muscle(source: String, template: Muscle) -> MuscleFamily {
        let b = &template.braid;
        let coverage = b.band_count * b.band_width_m / b.fibre_per_turn_m();
        let cone_ratio = default_cone_generator(b, template.end_diameter_m)
            .map_or(1.0, |lz| template.cone_generator_m / lz);
        let jamming_sines = super::geometry::jamming_angles(b)
            .ok()
            .map(|(js, jc)| [js.sin(), jc.sin()]);
        MuscleFamily {
            source,
            template,
            coverage,
            cone_ratio,
            jamming_sines,
        }
    }

    /// The template muscle.
    pub fn template(&self) -> &Muscle {
        &self.template
    }

    /// The candidate with `turns` revolutions, original diameter `d_o_m` (m) and fixture `end_m`
    /// (m).
    pub fn build(&self, turns: f64, d_o_m: f64, end_m: f64) -> Result<Muscle, ModelError> {
        let (m, d_max) = self.build_parts(turns, d_o_m, end_m)?;
        m.validate_with_max_diameter(Some(d_max))?;
        Ok(m)
    }

    /// [`MuscleFamily::build`] without the range checks of [`Muscle::validate`] (still an error
    /// when the fixture is too wide for a cone generator). Every length of the frustum geometry
    /// of the family (L_y, D_90, d, L_z) is proportional to D_o at given n and d/D_o, so the sweep
    /// uses this to find the reachable braid angles of (n, d/D_o) once, at any D_o.
    pub fn build_unchecked(
        &self,
        turns: f64,
        d_o_m: f64,
        end_m: f64,
    ) -> Result<Muscle, ModelError> {
        Ok(self.build_parts(turns, d_o_m, end_m)?.0)
    }

    /// The unchecked muscle and its braid's D_max (4-11), m.
    fn build_parts(&self, turns: f64, d_o_m: f64, end_m: f64) -> Result<(Muscle, f64), ModelError> {
        let t = &self.template;
        let mut braid = t.braid.clone();
        braid.turns = turns;
        braid.fibre_length_m = super::muscle::fibre_length(turns, d_o_m);
        braid.band_count = self.coverage * braid.fibre_per_turn_m() / braid.band_width_m;
        let mut bladder = t.bladder.clone();
        bladder.diameter_m = d_o_m * t.bladder.diameter_m / t.braid.original_diameter_m();
        bladder.length_m = braid.original_length_m();
        let (cone, d_max) = match self.jamming_sines {
            Some(sines) => cone_generator_with(&braid, end_m, sines)?,
            None => cone_generator_and_max_diameter(&braid, end_m)?,
        };
        // A thick wall scales with the braid like the bladder: its diameters with D_o, its rest
        // length with L_o (the ratios first, exactly 1 for the template's own size).
        let wall = t.wall.as_ref().map(|w| {
            let k = d_o_m / t.braid.original_diameter_m();
            let kl = braid.original_length_m() / t.braid.original_length_m();
            Wall {
                inner_diameter_m: w.inner_diameter_m * k,
                cover_m: w.cover_m * k,
                rest_length_m: w.rest_length_m * kl,
                ..w.clone()
            }
        });
        Ok((
            Muscle {
                braid,
                bladder,
                end_diameter_m: end_m,
                cone_generator_m: cone * self.cone_ratio,
                wall,
            },
            d_max,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_pet_family_keeps_the_d19_braid_at_every_diameter() {
        let f = MuscleFamily::doumit_pet();
        for d_o in [0.005, 0.009, 0.019, 0.05] {
            let m = f.build(2.0, d_o, 0.6 * d_o).unwrap();
            let (js, _) = crate::model::geometry::jamming_angles(&m.braid).unwrap();
            assert_relative_eq!(js.to_degrees(), 12.0, epsilon = 1e-9);
        }
        // Its own template size is the preset itself.
        let m = f.build(2.0, 0.019, 0.013).unwrap();
        let p = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.019).unwrap();
        assert_eq!(m, p);
    }

    #[test]
    fn the_pet_preset_is_smooth_across_the_measured_braids() {
        for (d_o, deg) in [(0.019, 12.0), (0.009, 13.5)] {
            let p = Muscle::doumit_pet(2.0, d_o, 0.6 * d_o, d_o).unwrap();
            let (js, _) = crate::model::geometry::jamming_angles(&p.braid).unwrap();
            assert_relative_eq!(js.to_degrees(), deg, epsilon = 1e-9);
        }
        // No jump across 0.75…1.25 cm: the angle falls monotonically with D_o in small steps.
        let js = |d: f64| {
            let p = Muscle::doumit_pet(2.0, d, 0.6 * d, d).unwrap();
            crate::model::geometry::jamming_angles(&p.braid).unwrap().0
        };
        let mut prev = js(0.0075);
        for i in 1..=50 {
            let d = 0.0075 + i as f64 * 1e-4;
            let x = js(d);
            assert!(
                x < prev && prev - x < 0.1f64.to_radians(),
                "{d}: {prev} → {x}"
            );
            prev = x;
        }
    }

    #[test]
    fn a_calibrated_cone_carries_over() {
        let mut m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        m.cone_generator_m *= 1.3;
        let f = MuscleFamily::from_muscle("calibrated".into(), m.clone());
        // Its own geometry gives the template back, cone included.
        let same = f.build(2.0, 0.019, 0.013).unwrap();
        assert_relative_eq!(same.cone_generator_m, m.cone_generator_m, epsilon = 1e-12);
        assert_relative_eq!(same.braid.band_count, m.braid.band_count, epsilon = 1e-9);
        // Another fixture keeps the 1.3 ratio to its own shortest generator.
        let other = f.build(2.0, 0.019, 0.016).unwrap();
        let lz = default_cone_generator(&other.braid, 0.016).unwrap();
        assert_relative_eq!(other.cone_generator_m / lz, 1.3, epsilon = 1e-9);
    }

    #[test]
    fn a_tube_family_keeps_its_wall_in_proportion() {
        // A DMSP-10-like tube: fibre layer of 12 mm at 20°, 10 mm bore, 1 mm cover.
        let mut m = Muscle::doumit_pet(2.41, 0.012, 0.012, 0.012).unwrap();
        m.wall = Some(Wall {
            inner_diameter_m: 0.010,
            cover_m: 0.001,
            rest_length_m: m.braid.original_length_m(),
            c10_pa: crate::model::wall::CHLOROPRENE_C10_PA,
            c01_pa: crate::model::wall::CHLOROPRENE_C01_PA,
        });
        m.validate().unwrap();
        let f = MuscleFamily::from_muscle("tube".into(), m.clone());
        // Its own size is the template itself, wall included (the calibrated muscle predicts the
        // same in `validate --muscle` and `design --muscle` as in `predict`).
        let d_o = m.braid.original_diameter_m();
        let same = f.build(m.braid.turns, d_o, m.end_diameter_m).unwrap();
        assert_eq!(same, m);
        // Twice the diameter: bore and cover double, the rest angle stays.
        let big = f
            .build(m.braid.turns, 2.0 * d_o, 2.0 * m.end_diameter_m)
            .unwrap();
        let (w, w2) = (m.wall.as_ref().unwrap(), big.wall.as_ref().unwrap());
        assert_relative_eq!(
            w2.inner_diameter_m,
            2.0 * w.inner_diameter_m,
            epsilon = 1e-15
        );
        assert_relative_eq!(w2.cover_m, 2.0 * w.cover_m, epsilon = 1e-15);
        assert_relative_eq!(
            w2.rest_angle(&big.braid).1,
            w.rest_angle(&m.braid).1,
            epsilon = 1e-12
        );
    }
}

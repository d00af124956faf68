//! Static force models behind one trait.
//!
//! | id | equation | geometry |
//! |---|---|---|
//! | `chou-hannaford` | F = (π D_90² / 4) P (3 cos² θ − 1) (2-14, = Gaylord 2-6) | cylindrical |
//! | `tsagarakis-caldwell` | F = (π P / 4)(2 D_90² cos² θ − max(D, d)²) (2-20, 2-21) | cylindrical |
//! | `tondu-lopez` | F = π r_o² P [a (1 − k ε)² − b], a = 3/tan² α_o, b = 1/sin² α_o (2-25) | cylindrical |
//! | `force-based` | hoop − longitudinal tension with walls, bladder, cones and friction (5-2…5-27) | frustum |
//!
//! In Tsagarakis–Caldwell's notation D_o is the diameter at 90° (our D_90) and D_cap the end cap
//! (our d): while the braid is narrower than the cap, the cap's area carries the end load (2-21).
//! Tondu–Lopez's k is "estimated experimentally"; here it is set from one measured fact of the
//! thesis instead of from rows: their force must vanish at the measured maximum contraction angle
//! of 48° (3.4), which gives k = ε(54.7°)/ε(48°) = 1.339 for θ_o = 20°.
//!
//! ## The force-based model
//! Middle section, thin walls (5-2, 5-4, corrected as MODEL_NOTES lists): the gas acts on the
//! bladder's inner diameter D_p = D − t_f − 2 t_b; the bladder (mid-surface D_b = D − t_f − t_b)
//! carries σ_bh t_b of the hoop load and σ_bl π D_b t_b of the end load. Per unit length one wall
//! of the braid carries h = P D_p / 2 − σ_bh t_b; the N fibres crossing an axial cut, each at θ,
//! give N T sin θ tan θ / (π D) = h (5-5, 5-9), so the total fibre tension is
//! N T_h = π D h / (sin θ tan θ), and its axial part N T_h cos θ = π D h cot² θ. The longitudinal
//! load (5-4, 5-12 without its stray L) is F_l = N T_l cos θ = P π D_p² / 4 − σ_bl π D_b t_b.
//!
//! The net force on the fixture is F = N T_h cos θ − F_l ∓ f_s (5-13, 5-16, 5-17), friction from
//! [`friction`](super::friction). Cutting the muscle through its middle section shows that this
//! already contains the ends: the fixture, the cone and the gas inside it form one free body whose
//! axial balance needs only the tension and the gas thrust at the cut. The cones enter through the
//! geometry (a given length puts the middle section at a larger angle when the ends are small) and
//! through the fibre tension at the fixture, where the fibres arrive at θ_e on a cone of angle β:
//! T_e = (F + P π d_p² / 4) / (N cos θ_e cos β) (5-14, 5-15). Applying cos θ_e cos β to the middle
//! tension instead, as (5-16) is printed, counts the cone wall load twice; on the shipped data it
//! gives 13.2 % isometric error instead of 11.3 % (measured while choosing the model, on a prototype
//! of it before the Hertz term; the shipped model scores 11.1 %).
//!
//! A muscle that contracts under pressure compresses a bladder the gas holds against the braid;
//! for a bladder wider than the braid that load is large ([`Inflation`], the module doc of
//! [`bladder`](super::bladder)). It adds to F_l, so the force depends on where the muscle was
//! inflated: [`ForceModel::force_after_inflation`] and [`ForceBased::prepare_after`] (concentric
//! tests, a design's stroke, the simulation) against [`ForceModel::force_at_length`] and
//! [`ForceBased::prepare`] (inflated where it is held: isometric tests).

use super::bladder::{Inflation, bladder_state};
use super::friction::{Contact, hertz_contact, hertz_contact_with};
use super::geometry::{self, Angle, Shape};
use super::{GaugePressure, ModelError, Muscle, check_pressure};
use std::f64::consts::PI;

/// Which way the muscle is moving, which sets the sign of friction (5-26).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Motion {
    /// Contracting, or held at a length while being inflated: friction lowers the force.
    Contracting,
    /// Being stretched: friction raises the force.
    Stretching,
    /// No friction (the lossless force).
    Frictionless,
}

impl Motion {
    fn sign(self) -> f64 {
        match self {
            Motion::Contracting => -1.0,
            Motion::Stretching => 1.0,
            Motion::Frictionless => 0.0,
        }
    }
}

/// A static force model.
pub trait ForceModel: Sync + Send {
    /// The model's id (`chou-hannaford`, …).
    fn id(&self) -> ModelId;

    /// Muscle force in N at overall length `length_m` (m) and gauge pressure `p`.
    fn force_at_length(
        &self,
        m: &Muscle,
        length_m: f64,
        p: GaugePressure,
        motion: Motion,
    ) -> Result<f64, ModelError>;

    /// The overall lengths [min, max] in m at which the model can be evaluated.
    fn length_range(&self, m: &Muscle) -> Result<(f64, f64), ModelError>;

    /// Muscle force in N at overall length `length_m` (m) and gauge pressure `p` of a muscle that
    /// was inflated at length `inflated_at_m` (m) and has contracted (or been stretched) to
    /// `length_m` under pressure, as in a concentric test. [`ForceModel::force_at_length`] is the
    /// same muscle inflated where it is held (an isometric test). Only the force-based model
    /// remembers the inflation (a bladder compressed under pressure, [`Inflation`]); for the
    /// others this is their force at the length.
    fn force_after_inflation(
        &self,
        m: &Muscle,
        length_m: f64,
        p: GaugePressure,
        motion: Motion,
        inflated_at_m: f64,
    ) -> Result<f64, ModelError> {
        let _ = inflated_at_m;
        self.force_at_length(m, length_m, p, motion)
    }
}

/// The ids of the built-in models.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModelId {
    /// Gaylord / Chou–Hannaford (2-14).
    ChouHannaford,
    /// Tsagarakis–Caldwell with end caps (2-20, 2-21).
    TsagarakisCaldwell,
    /// Tondu–Lopez with contraction correction (2-25).
    TonduLopez,
    /// The force-based model (5-2…5-27).
    ForceBased,
}

impl ModelId {
    /// Every model, in report order.
    pub const ALL: [ModelId; 4] = [
        ModelId::ChouHannaford,
        ModelId::TsagarakisCaldwell,
        ModelId::TonduLopez,
        ModelId::ForceBased,
    ];

    /// The id as written on the command line and in reports.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelId::ChouHannaford => "chou-hannaford",
            ModelId::TsagarakisCaldwell => "tsagarakis-caldwell",
            ModelId::TonduLopez => "tondu-lopez",
            ModelId::ForceBased => "force-based",
        }
    }

    /// Parse an id; the error lists the valid ones.
    pub fn parse(s: &str) -> Result<ModelId, String> {
        ModelId::ALL
            .into_iter()
            .find(|m| m.as_str() == s)
            .ok_or_else(|| {
                let ids: Vec<_> = ModelId::ALL.iter().map(|m| m.as_str()).collect();
                format!("unknown model \"{s}\"; valid models: {}", ids.join(", "))
            })
    }

    /// The model implementation with its default parameters.
    pub fn model(self) -> &'static dyn ForceModel {
        match self {
            ModelId::ChouHannaford => &ChouHannaford,
            ModelId::TsagarakisCaldwell => &TsagarakisCaldwell,
            ModelId::TonduLopez => &TONDU_LOPEZ_THESIS,
            ModelId::ForceBased => &ForceBased,
        }
    }
}

impl std::fmt::Display for ModelId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

fn cylindrical_range(m: &Muscle) -> Result<(f64, f64), ModelError> {
    let (js, jc) = geometry::jamming_angles(&m.braid)?;
    Ok((
        geometry::cylindrical_length_m(&m.braid, jc),
        geometry::cylindrical_length_m(&m.braid, js),
    ))
}

/// Gaylord / Chou–Hannaford ideal model (2-14): lossless, zero wall thickness, cylindrical.
#[derive(Clone, Copy, Debug, Default)]
pub struct ChouHannaford;

impl ChouHannaford {
    /// F = (π D_90² / 4) P (3 cos² θ − 1), N, at braid angle `theta` (rad) and gauge `p_pa` (Pa).
    pub fn force_at_angle(m: &Muscle, theta: f64, p_pa: f64) -> f64 {
        let d90 = m.braid.d90_m();
        let c = theta.cos();
        PI * d90 * d90 / 4.0 * p_pa * (3.0 * c * c - 1.0)
    }
}

impl ForceModel for ChouHannaford {
    fn id(&self) -> ModelId {
        ModelId::ChouHannaford
    }
    fn force_at_length(
        &self,
        m: &Muscle,
        l: f64,
        p: GaugePressure,
        _: Motion,
    ) -> Result<f64, ModelError> {
        let p = check_pressure(p)?;
        let t = geometry::cylindrical_angle(&m.braid, l)?;
        Ok(Self::force_at_angle(m, t, p))
    }
    fn length_range(&self, m: &Muscle) -> Result<(f64, f64), ModelError> {
        cylindrical_range(m)
    }
}

/// Tsagarakis–Caldwell with end caps (2-20, 2-21).
#[derive(Clone, Copy, Debug, Default)]
pub struct TsagarakisCaldwell;

impl ForceModel for TsagarakisCaldwell {
    fn id(&self) -> ModelId {
        ModelId::TsagarakisCaldwell
    }
    fn force_at_length(
        &self,
        m: &Muscle,
        l: f64,
        p: GaugePressure,
        _: Motion,
    ) -> Result<f64, ModelError> {
        let p = check_pressure(p)?;
        let t = geometry::cylindrical_angle(&m.braid, l)?;
        let d90 = m.braid.d90_m();
        let cap = geometry::cylindrical_diameter_m(&m.braid, t).max(m.end_diameter_m);
        let c = t.cos();
        Ok(PI * p / 4.0 * (2.0 * d90 * d90 * c * c - cap * cap))
    }
    fn length_range(&self, m: &Muscle) -> Result<(f64, f64), ModelError> {
        cylindrical_range(m)
    }
}

/// Tondu–Lopez with the contraction correction k (2-25).
#[derive(Clone, Copy, Debug)]
pub struct TonduLopez {
    /// Contraction correction factor k (dimensionless).
    pub k: f64,
}

/// Tondu–Lopez with k set so that the force vanishes at 48° (thesis 3.4), for θ_o = 20°.
pub const TONDU_LOPEZ_THESIS: TonduLopez = TonduLopez { k: 1.339_221_074 };

impl TonduLopez {
    /// k such that the force vanishes at `zero_angle` for a braid made at `theta_o` (rad).
    pub fn k_for_zero_force_at(zero_angle: f64, theta_o: f64) -> f64 {
        let eps = |t: f64| 1.0 - t.cos() / theta_o.cos();
        let ideal = (1.0f64 / 3.0).sqrt().acos();
        eps(ideal) / eps(zero_angle)
    }
}

impl ForceModel for TonduLopez {
    fn id(&self) -> ModelId {
        ModelId::TonduLopez
    }
    fn force_at_length(
        &self,
        m: &Muscle,
        l: f64,
        p: GaugePressure,
        _: Motion,
    ) -> Result<f64, ModelError> {
        let p = check_pressure(p)?;
        geometry::cylindrical_angle(&m.braid, l)?; // range check
        let a0 = super::muscle::THETA_O;
        let l0 = m.braid.original_length_m();
        let r0 = m.braid.original_diameter_m() / 2.0;
        let eps = (l0 - l) / l0;
        let a = 3.0 / a0.tan().powi(2);
        let b = 1.0 / a0.sin().powi(2);
        Ok(PI * r0 * r0 * p * (a * (1.0 - self.k * eps).powi(2) - b))
    }
    fn length_range(&self, m: &Muscle) -> Result<(f64, f64), ModelError> {
        cylindrical_range(m)
    }
}

/// The force-based model (5-2…5-27) on the frustum-end geometry.
#[derive(Clone, Copy, Debug, Default)]
pub struct ForceBased;

/// Every term of the force-based model at one state. Forces in N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForceBreakdown {
    /// The geometry at this state.
    pub shape: Shape,
    /// Axial part of the hoop-driven fibre tension, N T_h cos θ, N.
    pub hoop_n: f64,
    /// Longitudinal load F_l, N.
    pub longitudinal_n: f64,
    /// Static friction magnitude f_s, N.
    pub friction_n: f64,
    /// Net muscle force F, N (positive pulls the ends together).
    pub force_n: f64,
    /// Tension of one fibre band at the end fixture T_e, N (5-15).
    pub fixture_tension_n: f64,
    /// The Hertz contact of the crossings.
    pub contact: Contact,
}

impl ForceBased {
    /// Force and its terms at middle braid angle `theta` (rad).
    pub fn breakdown_at_angle(
        m: &Muscle,
        theta: f64,
        p: GaugePressure,
        motion: Motion,
    ) -> Result<ForceBreakdown, ModelError> {
        let p = check_pressure(p)?;
        let shape = geometry::frustum_shape(m, theta)?;
        Ok(Self::breakdown(m, shape, p, motion))
    }

    /// Force at middle braid angle `theta` (rad), N.
    pub fn force_at_angle(
        m: &Muscle,
        theta: f64,
        p: GaugePressure,
        motion: Motion,
    ) -> Result<f64, ModelError> {
        Ok(Self::breakdown_at_angle(m, theta, p, motion)?.force_n)
    }

    /// The model on a precomputed shape; `p_pa` gauge, Pa.
    pub fn breakdown(m: &Muscle, shape: Shape, p_pa: f64, motion: Motion) -> ForceBreakdown {
        let prep = Self::prepare(m, shape);
        let (hoop, longitudinal, friction) = prep.terms(p_pa);
        let force = hoop - longitudinal + motion.sign() * friction;
        let fixture_tension = (force + p_pa * prep.fixture_area_m2) / prep.fixture_projection;
        ForceBreakdown {
            shape,
            hoop_n: hoop,
            longitudinal_n: longitudinal,
            friction_n: friction,
            force_n: force,
            fixture_tension_n: fixture_tension,
            contact: hertz_contact(m, &shape, p_pa),
        }
    }

    /// Everything of the model at one shape that does not depend on the pressure, so that a sweep
    /// over pressures evaluates each geometry once ([`Prepared::force`] is a few flops).
    pub fn prepare(m: &Muscle, shape: Shape) -> Prepared {
        Self::prepare_at(m, shape, &Angle::new(shape.theta), shape.theta_end.cos())
    }

    /// [`ForceBased::prepare`] for a muscle that contracted to `shape` under pressure after it was
    /// inflated as `inflation` says: the bladder's compression ([`Inflation`]) adds to the
    /// longitudinal load F_l the fibres carry. A muscle with a thick bonded wall
    /// ([`Wall`](super::wall::Wall)) has no separate bladder; its wall's axial load is already
    /// in [`ForceBased::prepare`].
    pub fn prepare_after(m: &Muscle, shape: Shape, inflation: &Inflation) -> Prepared {
        let a = Angle::new(shape.theta);
        Self::prepare_at_after(m, shape, &a, shape.theta_end.cos(), inflation)
    }

    /// [`ForceBased::prepare_after`] with the angle functions known, as [`ForceBased::prepare_at`].
    #[inline]
    pub fn prepare_at_after(
        m: &Muscle,
        shape: Shape,
        a: &Angle,
        cos_end: f64,
        inflation: &Inflation,
    ) -> Prepared {
        let mut prep = Self::prepare_at(m, shape, a, cos_end);
        if m.wall.is_none() {
            prep.long_bladder_n -= inflation.compression_n(shape.diameter_m, shape.length_m);
        }
        prep
    }

    /// [`ForceBased::prepare`] with the shape's angle functions (`a`, of `shape.theta`) and
    /// `cos_end` = cos θ_e already known: the same numbers (a sweep knows its angles' functions
    /// before its cells, and θ_e is one per muscle).
    #[inline]
    pub fn prepare_at(m: &Muscle, shape: Shape, a: &Angle, cos_end: f64) -> Prepared {
        if let Some(w) = &m.wall {
            return Self::prepare_tube(m, w, shape, a, cos_end);
        }
        let t_f = m.braid.thickness_m;
        let t_b = m.bladder.thickness_m;
        let d = shape.diameter_m;
        let d_p = d - t_f - 2.0 * t_b;
        let d_b = d - t_f - t_b;
        let bl = bladder_state(m, d, shape.length_m);
        let (s, c) = (a.sin, a.cos);
        let cot2 = (c * c) / (s * s);
        let d_pe = (m.end_diameter_m - t_f - 2.0 * t_b).max(0.0);
        Prepared {
            hoop_per_pa: PI * d * cot2 * d_p / 2.0,
            hoop_bladder_n: PI * d * cot2 * bl.hoop_stress_pa * t_b,
            area_p_m2: PI * d_p * d_p / 4.0,
            long_bladder_n: bl.longitudinal_stress_pa * PI * d_b * t_b,
            // The Hertz width grows as √P (5-21, 5-22), so A_ff(P) = A_ff(1 Pa)·√P.
            contact_area_per_sqrt_pa: hertz_contact_with(m, &shape, 1.0, a.sin_2).area_m2,
            mu_s: m.braid.friction_static,
            fixture_area_m2: PI * d_pe * d_pe / 4.0,
            fixture_projection: m.braid.band_count * cos_end * shape.beta.cos(),
        }
    }
}

impl ForceBased {
    /// [`ForceBased::prepare_at`] for a muscle with a thick wall bonded to its fibres
    /// ([`Wall`](super::wall::Wall), see [`wall`](super::wall)): the gas pressure reaches the
    /// fibre layer D through the incompressible rubber, the wall consumes P_w of it and adds its
    /// reduced axial force N_w,
    ///
    /// N T_h cos θ = (P − P_w) π D² cot² θ / 2,   F_l = (P − P_w) π D² / 4 − N_w,
    ///
    /// so F = N T_h cos θ − F_l ∓ f_s = (P − P_w) π D² (2 cot² θ − 1)/4 + N_w ∓ f_s; friction and
    /// the fixture tension as in the thin-bladder model.
    fn prepare_tube(
        m: &Muscle,
        w: &super::wall::Wall,
        shape: Shape,
        a: &Angle,
        cos_end: f64,
    ) -> Prepared {
        let d = shape.diameter_m;
        let (s, c) = (a.sin, a.cos);
        let cot2 = (c * c) / (s * s);
        let loads = w.loads(&m.braid, s, c);
        let hoop_per_pa = PI * d * d * cot2 / 2.0;
        let area = PI * d * d / 4.0;
        let t_w = 0.5 * (d - loads.bore_m).max(0.0);
        let d_pe = (m.end_diameter_m - 2.0 * t_w).max(0.0);
        Prepared {
            hoop_per_pa,
            hoop_bladder_n: loads.pressure_pa * hoop_per_pa,
            area_p_m2: area,
            long_bladder_n: loads.pressure_pa * area + loads.axial_n,
            contact_area_per_sqrt_pa: hertz_contact_with(m, &shape, 1.0, a.sin_2).area_m2,
            mu_s: m.braid.friction_static,
            fixture_area_m2: PI * d_pe * d_pe / 4.0,
            fixture_projection: m.braid.band_count * cos_end * shape.beta.cos(),
        }
    }

    /// [`ForceModel::force_at_length`] of the force-based model with the muscle's reachable
    /// braid angles `range` already known ([`geometry::frustum_angle_range`]): the same number,
    /// for callers that evaluate one muscle at many (length, pressure) points. N.
    pub fn force_at_length_within(
        m: &Muscle,
        length_m: f64,
        p: GaugePressure,
        motion: Motion,
        range: (f64, f64),
    ) -> Result<f64, ModelError> {
        let p_pa = check_pressure(p)?;
        let t = geometry::frustum_angle_at_length_within(m, length_m, range)?;
        let shape = geometry::frustum_shape(m, t)?;
        Ok(Self::breakdown(m, shape, p_pa, motion).force_n)
    }
}

/// The pressure-independent part of the force-based model at one shape (see
/// [`ForceBased::prepare`]). Forces in N, areas in m².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prepared {
    hoop_per_pa: f64,
    hoop_bladder_n: f64,
    area_p_m2: f64,
    long_bladder_n: f64,
    contact_area_per_sqrt_pa: f64,
    mu_s: f64,
    fixture_area_m2: f64,
    fixture_projection: f64,
}

impl Prepared {
    /// Are the coefficients of [`Prepared::force`] finite and at most `limit` in magnitude? With
    /// `limit` = 10⁵⁰ and |P| ≤ 10⁵⁰ no term of the force can overflow, so the force is finite at
    /// every such pressure (a sweep then checks finiteness once per cell).
    pub fn bounded(&self, limit: f64) -> bool {
        [
            self.hoop_per_pa,
            self.hoop_bladder_n,
            self.area_p_m2,
            self.long_bladder_n,
            self.contact_area_per_sqrt_pa,
            self.mu_s,
        ]
        .iter()
        .all(|x| x.abs() <= limit)
    }

    /// (hoop N T_h cos θ, longitudinal F_l, friction f_s) at gauge pressure `p_pa`, N.
    #[inline]
    pub fn terms(&self, p_pa: f64) -> (f64, f64, f64) {
        self.terms_with_root(p_pa, p_pa.max(0.0).sqrt())
    }

    /// [`Prepared::terms`] given `root_p` = √max(P, 0) (a sweep computes the roots of its
    /// pressure axis once).
    #[inline(always)]
    pub fn terms_with_root(&self, p_pa: f64, root_p: f64) -> (f64, f64, f64) {
        let hoop = self.hoop_per_pa * p_pa - self.hoop_bladder_n;
        let longitudinal = p_pa * self.area_p_m2 - self.long_bladder_n;
        let contact = self.contact_area_per_sqrt_pa * root_p;
        let friction = self.mu_s * (p_pa * contact + longitudinal.max(0.0));
        (hoop, longitudinal, friction)
    }

    /// Net muscle force at gauge pressure `p_pa` (Pa), N.
    #[inline]
    pub fn force(&self, p_pa: f64, motion: Motion) -> f64 {
        self.force_with_root(p_pa, p_pa.max(0.0).sqrt(), motion)
    }

    /// [`Prepared::force`] given `root_p` = √max(P, 0): the same number.
    #[inline(always)]
    pub fn force_with_root(&self, p_pa: f64, root_p: f64, motion: Motion) -> f64 {
        let (hoop, longitudinal, friction) = self.terms_with_root(p_pa, root_p);
        hoop - longitudinal + motion.sign() * friction
    }
}

impl ForceModel for ForceBased {
    fn id(&self) -> ModelId {
        ModelId::ForceBased
    }
    fn force_at_length(
        &self,
        m: &Muscle,
        l: f64,
        p: GaugePressure,
        motion: Motion,
    ) -> Result<f64, ModelError> {
        Self::force_at_length_within(m, l, p, motion, geometry::frustum_angle_range(m)?)
    }
    fn length_range(&self, m: &Muscle) -> Result<(f64, f64), ModelError> {
        geometry::frustum_length_range(m)
    }
    fn force_after_inflation(
        &self,
        m: &Muscle,
        l: f64,
        p: GaugePressure,
        motion: Motion,
        inflated_at_m: f64,
    ) -> Result<f64, ModelError> {
        let p_pa = check_pressure(p)?;
        let t = geometry::frustum_angle_at_length_within(m, l, geometry::frustum_angle_range(m)?)?;
        let shape = geometry::frustum_shape(m, t)?;
        let inflation = Inflation::new(m, inflated_at_m);
        Ok(Self::prepare_after(m, shape, &inflation).force(p_pa, motion))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn n2() -> Muscle {
        Muscle::doumit_pet(2.0, 0.019, 0.025, 0.020).unwrap()
    }

    #[test]
    fn chou_hannaford_hand_value() {
        // D90 = 5.5552 cm → π D90²/4 = 24.237 cm²; at 30°, 3cos² − 1 = 1.25; P = 200 kPa → 606 N.
        let f = ChouHannaford::force_at_angle(&n2(), 30f64.to_radians(), 200e3);
        assert_relative_eq!(f, 605.9, epsilon = 0.2);
        let zero = ChouHannaford::force_at_angle(&n2(), (1.0f64 / 3.0).sqrt().acos(), 200e3);
        assert!(zero.abs() < 1e-9);
    }

    #[test]
    fn tondu_lopez_k_from_48_degrees() {
        let k = TonduLopez::k_for_zero_force_at(48f64.to_radians(), 20f64.to_radians());
        assert_relative_eq!(k, TONDU_LOPEZ_THESIS.k, epsilon = 1e-8);
        // With k = 1 it is the ideal model.
        let m = n2();
        let l = 0.30;
        let tl = TonduLopez { k: 1.0 }
            .force_at_length(&m, l, GaugePressure(2e5), Motion::Frictionless)
            .unwrap();
        let ch = ChouHannaford
            .force_at_length(&m, l, GaugePressure(2e5), Motion::Frictionless)
            .unwrap();
        assert_relative_eq!(tl, ch, max_relative = 1e-10);
    }

    #[test]
    fn tsagarakis_caldwell_uses_the_cap_when_narrower() {
        let m = n2(); // d = 2.5 cm > D at 20° (1.9 cm)
        let t = 20f64.to_radians();
        let l = geometry::cylindrical_length_m(&m.braid, t);
        let f = TsagarakisCaldwell
            .force_at_length(&m, l, GaugePressure(2e5), Motion::Frictionless)
            .unwrap();
        let d90 = m.braid.d90_m();
        let expect = PI * 2e5 / 4.0 * (2.0 * d90 * d90 * t.cos().powi(2) - 0.025f64.powi(2));
        assert_relative_eq!(f, expect, max_relative = 1e-12);
    }

    #[test]
    fn force_based_hand_value_without_walls_is_ideal() {
        // With no walls, no bladder stress and no friction, the middle-section balance is the
        // ideal model at the middle angle.
        let mut m = n2();
        m.braid.thickness_m = 0.0;
        m.bladder.thickness_m = 0.0;
        m.braid.friction_static = 0.0;
        let t = 33f64.to_radians();
        let f = ForceBased::force_at_angle(&m, t, GaugePressure(2e5), Motion::Contracting).unwrap();
        assert_relative_eq!(
            f,
            ChouHannaford::force_at_angle(&m, t, 2e5),
            max_relative = 1e-12
        );
    }

    #[test]
    fn force_based_terms_hand_value() {
        // n2_D1.9_E2.5 at θ = 30°, 207 kPa: D = 2.7776 cm, D_p = 2.5268 cm; bladder hoop strain
        // (2.7776 − 0.0508)/2.0 − 1 = 0.3634.
        let m = n2();
        let b = ForceBased::breakdown_at_angle(
            &m,
            30f64.to_radians(),
            GaugePressure(207e3),
            Motion::Contracting,
        )
        .unwrap();
        let sigma = m
            .bladder
            .law
            .stress_pa(0.027776 / 0.02 - 0.000508 / 0.02 - 1.0);
        let hoop = PI * 0.027_776 * (207e3 * 0.025_268 / 2.0 - sigma * 1e-3) * 3.0;
        assert_relative_eq!(b.hoop_n, hoop, max_relative = 1e-3);
        let long = 207e3 * PI * 0.025_268f64.powi(2) / 4.0; // bladder shortened: σ_bl = 0
        assert_relative_eq!(b.longitudinal_n, long, max_relative = 1e-3);
        assert_relative_eq!(
            b.force_n,
            b.hoop_n - b.longitudinal_n - b.friction_n,
            epsilon = 1e-9
        );
        assert_relative_eq!(
            b.friction_n,
            0.2 * (207e3 * b.contact.area_m2 + b.longitudinal_n),
            max_relative = 1e-12
        );
        // The Hertz term alone is a few newtons (MODEL_NOTES).
        assert!(0.2 * 207e3 * b.contact.area_m2 < 15.0);
    }

    #[test]
    fn parse_lists_valid_ids() {
        assert_eq!(ModelId::parse("force-based").unwrap(), ModelId::ForceBased);
        let e = ModelId::parse("nope").unwrap_err();
        assert!(
            e.contains("chou-hannaford") && e.contains("tondu-lopez"),
            "{e}"
        );
    }

    #[test]
    fn a_compressed_bladder_loads_the_fibres_and_their_friction() {
        // n3_D0.9 (B = 2 cm) contracted from 20° to 40° while inflated: its bladder's compression
        // C adds to F_l, so the force drops by C without friction and by C (1 ± μ_s) with it.
        let m = Muscle::doumit_pet(3.0, 0.009, 0.013, 0.020).unwrap();
        let rest = geometry::frustum_shape(&m, 20f64.to_radians()).unwrap();
        let s = geometry::frustum_shape(&m, 40f64.to_radians()).unwrap();
        let inf = Inflation::new(&m, rest.length_m);
        let c = inf.compression_n(s.diameter_m, s.length_m);
        assert!(c > 5.0, "{c}");
        let (iso, after) = (
            ForceBased::prepare(&m, s),
            ForceBased::prepare_after(&m, s, &inf),
        );
        let mu = m.braid.friction_static;
        for (motion, factor) in [
            (Motion::Frictionless, 1.0),
            (Motion::Contracting, 1.0 + mu),
            (Motion::Stretching, 1.0 - mu),
        ] {
            let drop = iso.force(150e3, motion) - after.force(150e3, motion);
            assert_relative_eq!(drop, c * factor, max_relative = 1e-9);
        }
        // Held where it was inflated (an isometric test), nothing changes.
        let at_rest = ForceBased::prepare_after(&m, rest, &inf).force(150e3, Motion::Contracting);
        assert_eq!(
            at_rest,
            ForceBased::prepare(&m, rest).force(150e3, Motion::Contracting)
        );
    }
}

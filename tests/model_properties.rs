//! Property tests of the muscle model over the valid design domain of the `doumit-pet` preset.
//!
//! Domain: turns n ∈ [1, 8], D_o ∈ [0.5, 2.5] cm, end fixture d/D_o ∈ [0.6, 1.4], bladder
//! B/D_o ∈ [0.7, 1.1], gauge pressure P ∈ [0, 400] kPa, middle braid angle θ strictly inside
//! `frustum_angle_range` (a uniform fraction in [0.02, 0.98] of the range).
//!
//! One corner of that box is not a valid muscle: the preset's bladder wall is t_b = 1 mm and
//! `Muscle::validate` requires t_b ≤ B/4, so B < 4 mm (D_o below 5.7 mm with a narrow bladder) is
//! rejected with an error naming `bladder.thickness_m`. [`build`] checks that this is the only
//! reason a design in the box is refused and rejects those cases (`preset_rejects_thin_bladders`
//! pins it).

use approx::{assert_relative_eq, relative_eq};
use bpm_design::model::equilibrium::hanging_equilibrium;
use bpm_design::model::force::{ChouHannaford, ForceBased, ForceBreakdown, TONDU_LOPEZ_THESIS};
use bpm_design::model::geometry::{
    self, Shape, cylindrical_length_m, frustum_angle_at_length, frustum_angle_range, frustum_shape,
    jamming_angles,
};
use bpm_design::model::stiffness::{stiffness_cylindrical, stiffness_full};
use bpm_design::model::{
    ATMOSPHERE_PA, ForceModel, GRAVITY, GaugePressure, ModelError, ModelId, Motion, Muscle,
};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use std::f64::consts::PI;

const MOTIONS: [Motion; 3] = [
    Motion::Contracting,
    Motion::Stretching,
    Motion::Frictionless,
];

/// A point of the design box, in SI.
#[derive(Clone, Copy, Debug)]
struct Design {
    turns: f64,
    d_o_m: f64,
    end_m: f64,
    bladder_m: f64,
}

fn design() -> impl Strategy<Value = Design> {
    (1.0..=8.0f64, 0.005..=0.025f64, 0.6..=1.4f64, 0.7..=1.1f64).prop_map(|(n, d_o, e, b)| Design {
        turns: n,
        d_o_m: d_o,
        end_m: e * d_o,
        bladder_m: b * d_o,
    })
}

/// Gauge pressure over the whole domain, [0, 400] kPa (0 itself included now and then).
fn pressure() -> impl Strategy<Value = f64> {
    prop_oneof![1 => Just(0.0), 15 => 0.0..=400e3f64]
}

/// The preset muscle of a design; the thin-bladder corner of the box (see the file docs) is
/// rejected, any other refusal fails the test.
fn build(d: &Design) -> Result<Muscle, TestCaseError> {
    match Muscle::doumit_pet(d.turns, d.d_o_m, d.end_m, d.bladder_m) {
        Ok(m) => Ok(m),
        Err(ModelError::InvalidParameter {
            name: "bladder.thickness_m",
            ..
        }) if d.bladder_m < 4.0e-3 => Err(TestCaseError::reject("bladder thinner than 4 t_b")),
        Err(e) => Err(TestCaseError::fail(format!(
            "valid design {d:?} refused: {e}"
        ))),
    }
}

/// θ at fraction `u` of the frustum angle range.
fn angle_at(m: &Muscle, u: f64) -> Result<f64, TestCaseError> {
    let (lo, hi) = frustum_angle_range(m).map_err(|e| TestCaseError::fail(e.to_string()))?;
    Ok(lo + u * (hi - lo))
}

fn ok<T>(r: Result<T, ModelError>, what: &str) -> Result<T, TestCaseError> {
    r.map_err(|e| TestCaseError::fail(format!("{what}: {e}")))
}

fn shape_fields(s: &Shape) -> [(&'static str, f64); 13] {
    [
        ("theta", s.theta),
        ("theta_end", s.theta_end),
        ("beta", s.beta),
        ("diameter_m", s.diameter_m),
        ("length_m", s.length_m),
        ("middle_length_m", s.middle_length_m),
        ("cone_length_m", s.cone_length_m),
        ("cone_fibre_m", s.cone_fibre_m),
        ("volume_m3", s.volume_m3),
        ("gas_volume_m3", s.gas_volume_m3),
        ("area_m2", s.area_m2),
        ("dlength_dtheta", s.dlength_dtheta),
        ("dgas_volume_dtheta", s.dgas_volume_dtheta),
    ]
}

fn breakdown_fields(b: &ForceBreakdown) -> [(&'static str, f64); 10] {
    [
        ("hoop_n", b.hoop_n),
        ("longitudinal_n", b.longitudinal_n),
        ("friction_n", b.friction_n),
        ("force_n", b.force_n),
        ("fixture_tension_n", b.fixture_tension_n),
        ("contact.crossings", b.contact.crossings),
        ("contact.side_m", b.contact.side_m),
        ("contact.load_per_crossing_n", b.contact.load_per_crossing_n),
        ("contact.width_m", b.contact.width_m),
        ("contact.area_m2", b.contact.area_m2),
    ]
}

/// Length at fraction `u` of a model's length range (0 = shortest).
fn length_at(model: &dyn ForceModel, m: &Muscle, u: f64) -> Result<f64, TestCaseError> {
    let (lmin, lmax) = ok(model.length_range(m), "length_range")?;
    // Clamped: lmin + 1·(lmax − lmin) can round one ulp past lmax.
    Ok((lmin + u * (lmax - lmin)).min(lmax))
}

/// Gas volume at overall length `l`, and the angle there.
fn gas_at_length(m: &Muscle, l: f64) -> Result<(f64, f64), TestCaseError> {
    let t = ok(frustum_angle_at_length(m, l), "frustum_angle_at_length")?;
    let s = ok(frustum_shape(m, t), "frustum_shape")?;
    Ok((t, s.gas_volume_m3))
}

/// Finite-difference stiffness along the constant-gas-mass path, independent of `stiffness_full`.
fn fd_stiffness(
    m: &Muscle,
    theta: f64,
    p: f64,
    n_g: f64,
    motion: Motion,
    h: f64,
) -> Result<f64, TestCaseError> {
    let s0 = ok(frustum_shape(m, theta), "frustum_shape")?;
    let (l0, v0) = (s0.length_m, s0.gas_volume_m3);
    let p_abs0 = p + ATMOSPHERE_PA;
    let force = |l: f64| -> Result<f64, TestCaseError> {
        let (t, v) = gas_at_length(m, l)?;
        let gauge = p_abs0 * (v0 / v).powf(n_g) - ATMOSPHERE_PA;
        ok(
            ForceBased::force_at_angle(m, t, GaugePressure(gauge), motion),
            "force_at_angle",
        )
    };
    Ok((force(l0 + h)? - force(l0 - h)?) / (2.0 * h))
}

/// The strain at which the bladder law turns positive: below it the (5-1) fit is negative and
/// the stress is floored at zero, a kink in the force (≈ 0.0434 for the thesis butyl; the fit
/// stays positive above it).
fn bladder_root(m: &Muscle) -> f64 {
    let law = &m.bladder.law;
    let first = (1..=10_000)
        .map(|i| law.fit_max_strain * i as f64 / 10_000.0)
        .find(|&e| law.stress_pa(e) > 0.0)
        .unwrap_or(0.0);
    let (mut lo, mut hi) = (first - law.fit_max_strain / 10_000.0, first);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if law.stress_pa(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// Whether `x` lies in the window spanned by `a` and `b`, widened to three times its width.
fn window_contains(a: f64, b: f64, x: f64) -> bool {
    let (lo, hi) = (a.min(b), a.max(b));
    let w = hi - lo;
    x >= lo - w && x <= hi + w
}

/// A value that may be anything a caller could pass: NaN, ±∞, ±0, subnormal, huge, negative, or
/// an ordinary magnitude.
fn wild() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(f64::MIN_POSITIVE),
        Just(f64::MAX),
        Just(-f64::MAX),
        Just(5e-324),
        proptest::num::f64::ANY,
        -1.0..1.0f64,
        0.0..0.1f64,
        -1e6..1e6f64,
    ]
}

#[test]
fn preset_rejects_thin_bladders() {
    // t_b = 1 mm > B/4 for B = 3.5 mm (D_o = 5 mm, B/D_o = 0.7): refused, naming the field.
    let err = Muscle::doumit_pet(2.0, 0.005, 0.004, 0.0035).unwrap_err();
    assert!(
        matches!(
            err,
            ModelError::InvalidParameter {
                name: "bladder.thickness_m",
                ..
            }
        ),
        "{err}"
    );
    assert!(Muscle::doumit_pet(2.0, 0.005, 0.004, 0.004).is_ok());
}

#[test]
fn thesis_bladder_law_turns_positive_near_4_percent() {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    assert_relative_eq!(bladder_root(&m), 0.0434, epsilon = 1e-3);
}

#[test]
fn ideal_force_vanishes_at_the_magic_angle_on_a_thesis_muscle() {
    let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
    let magic = (1.0f64 / 3.0).sqrt().acos();
    assert_relative_eq!(magic.to_degrees(), 54.735_610_317, epsilon = 1e-8);
    let l = cylindrical_length_m(&m.braid, magic);
    let f = ChouHannaford
        .force_at_length(&m, l, GaugePressure(207e3), Motion::Frictionless)
        .unwrap();
    let d90 = m.braid.d90_m();
    assert!(f.abs() <= 1e-9 * PI * d90 * d90 / 4.0 * 207e3, "{f}");
}

proptest! {
    // No regression files: the suite must not write into the source tree.
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::with_cases(256)
    })]

    // ---------------------------------------------------------------------------------------
    // 1. Every output is finite.
    // ---------------------------------------------------------------------------------------

    #[test]
    fn every_output_is_finite(
        d in design(),
        u in 0.02..=0.98f64,
        ul in 0.0..=1.0f64,
        p in pressure(),
        n_g in 1.0..=1.4f64,
    ) {
        let m = build(&d)?;
        let theta = angle_at(&m, u)?;
        let s = ok(frustum_shape(&m, theta), "frustum_shape")?;
        for (name, v) in shape_fields(&s) {
            prop_assert!(v.is_finite(), "shape.{name} = {v} at θ = {theta}, {d:?}");
        }
        let (js, jc) = ok(jamming_angles(&m.braid), "jamming_angles")?;
        prop_assert!(js.is_finite() && jc.is_finite() && js < jc);
        let kc = ok(stiffness_cylindrical(&m, theta, GaugePressure(p), n_g), "stiffness_cyl")?;
        prop_assert!(kc.is_finite(), "stiffness_cylindrical = {kc}");
        for motion in MOTIONS {
            let b = ok(
                ForceBased::breakdown_at_angle(&m, theta, GaugePressure(p), motion),
                "breakdown_at_angle",
            )?;
            for (name, v) in breakdown_fields(&b) {
                prop_assert!(v.is_finite(), "breakdown.{name} = {v} ({motion:?}, θ = {theta}, P = {p}, {d:?})");
            }
            let k = ok(
                stiffness_full(&m, theta, GaugePressure(p), n_g, motion),
                "stiffness_full",
            )?;
            prop_assert!(k.is_finite(), "stiffness_full = {k} ({motion:?}, θ = {theta}, P = {p}, {d:?})");
            for id in ModelId::ALL {
                let model = id.model();
                let l = length_at(model, &m, ul)?;
                let f = ok(model.force_at_length(&m, l, GaugePressure(p), motion), id.as_str())?;
                prop_assert!(f.is_finite(), "{id} F({l}) = {f} ({motion:?}, P = {p}, {d:?})");
            }
        }
    }

    // ---------------------------------------------------------------------------------------
    // 2. Force falls as the muscle shortens.
    // ---------------------------------------------------------------------------------------

    /// At P = 0 the three cylindrical models are identically zero, so strict monotonicity needs
    /// P > 0; any P > 0 will do since their force is P times a function of length.
    ///
    /// Tondu–Lopez is tested only down to L* = L_o (1 − 1/k), where its factor (1 − k ε) reaches
    /// zero. With the thesis k = 1.339 (zero force at 48°) the strain at the jamming angle,
    /// ε = 1 − cos θ_jc / cos 20° = 0.779 (0.752 for the 13.5° D0.9 braid), exceeds 1/k = 0.747,
    /// so a (1 − k ε)² − b has its minimum inside the range, at θ = 76.23°, and between there
    /// and θ_jc the force rises again as the muscle shortens (n2_D1.9: F(L*) = −484.76 N,
    /// F(L_min) = −482.39 N at 200 kPa). That sliver is all at negative force (the muscle
    /// pushes), but it is a genuine non-monotonicity of the formula, not a rounding wiggle.
    #[test]
    fn cylindrical_force_falls_as_the_muscle_shortens(
        d in design(),
        a in 0.0..=1.0f64,
        b in 0.0..=1.0f64,
        p in 1.0..=400e3f64,
    ) {
        prop_assume!((a - b).abs() > 1e-6);
        let m = build(&d)?;
        for id in [ModelId::ChouHannaford, ModelId::TsagarakisCaldwell, ModelId::TonduLopez] {
            let model = id.model();
            let (mut lmin, lmax) = ok(model.length_range(&m), "length_range")?;
            if id == ModelId::TonduLopez {
                lmin = lmin.max(m.braid.original_length_m() * (1.0 - 1.0 / TONDU_LOPEZ_THESIS.k));
            }
            let at = |u: f64| (lmin + u * (lmax - lmin)).min(lmax);
            let (l1, l2) = (at(a.max(b)), at(a.min(b)));
            for motion in [Motion::Frictionless, Motion::Contracting] {
                let f1 = ok(model.force_at_length(&m, l1, GaugePressure(p), motion), id.as_str())?;
                let f2 = ok(model.force_at_length(&m, l2, GaugePressure(p), motion), id.as_str())?;
                prop_assert!(f1 > f2, "{id} {motion:?}: F({l1}) = {f1} ≤ F({l2}) = {f2} at P = {p}, {d:?}");
            }
        }
    }

    /// The force-based model falls as the muscle shortens only on part of its range; scanning
    /// the design box (n, D_o, d/D_o, B/D_o on grids, 3000 angles per muscle, P from 0 to
    /// 400 kPa, both motions) found two regions where dF/dL < 0:
    ///
    /// - **Near full extension**, at every pressure: from the lower angle edge up to 13.4°
    ///   (D_o = 2.5 cm) … 25.29° (D_o = 0.5 cm, B/D_o = 1.1). The gas acts on
    ///   D_p = D − t_f − 2 t_b, and with 2.5 mm of wall D_p grows faster in relative terms than
    ///   cot² θ falls, so the hoop term rises with θ until the bladder starts carrying hoop
    ///   stress (which is why B enters). Not a bladder wiggle: it scales with P. Example, the
    ///   thesis muscle n2_D1.9_E1.3_B2.0 at 207 kPa: F(34.127 cm, θ = 12°) = 738.3 N,
    ///   F(34.027 cm) = 744.3 N, F(33.627 cm, θ = 15.6°) = 749.4 N. Where the range starts above
    ///   θ_js (d/D_o = 1.4, n = 1: 12.05°) L(θ) is flat at the edge and the rise is steep:
    ///   n1, D_o = 1.6 cm, d = 2.24 cm, B = 1.12 cm, 200 kPa: F(13.893 cm) = 480.45 N but
    ///   F(13.887 cm) = 488.31 N.
    /// - **Past the zero-force angle**, below 300 kPa: from 35.0° (P = 0) / 40.97° (50 kPa) /
    ///   52.98° (200 kPa) upwards, always at negative force (never found with F > 0): the
    ///   bladder's hoop stress, on the tangent continued beyond its fit, outgrows the gas.
    ///
    /// So the property is tested where it holds: middle angle θ ≥ 26° and positive force (the
    /// muscle pulls), P ∈ [1, 400] kPa. That is stronger than restricting to P ≥ 50 kPa, which
    /// would not remove either region.
    #[test]
    fn force_based_force_falls_as_the_muscle_shortens_while_it_pulls(
        d in design(),
        a in 0.0..=1.0f64,
        b in 0.0..=1.0f64,
        p in 1e3..=400e3f64,
    ) {
        prop_assume!((a - b).abs() > 1e-6);
        let m = build(&d)?;
        let model = ModelId::ForceBased.model();
        let (lo, hi) = ok(frustum_angle_range(&m), "range")?;
        let t_lo = lo.max(26f64.to_radians());
        for motion in [Motion::Frictionless, Motion::Contracting] {
            let f = |t: f64| ok(ForceBased::force_at_angle(&m, t, GaugePressure(p), motion), "F(θ)");
            if f(t_lo)? <= 0.0 {
                continue; // low pressure and a stiff bladder: no pulling state above 26°
            }
            // The zero-force angle (or the range end), by bisection.
            let t_hi = if f(hi)? > 0.0 {
                hi
            } else {
                let (mut good, mut bad) = (t_lo, hi);
                for _ in 0..60 {
                    let mid = 0.5 * (good + bad);
                    if f(mid)? > 0.0 { good = mid } else { bad = mid }
                }
                good
            };
            let angle = |u: f64| t_lo + u * (t_hi - t_lo);
            // The longer muscle has the smaller angle.
            let l1 = ok(frustum_shape(&m, angle(a.min(b))), "shape")?.length_m;
            let l2 = ok(frustum_shape(&m, angle(a.max(b))), "shape")?.length_m;
            prop_assert!(l1 > l2);
            let f1 = ok(model.force_at_length(&m, l1, GaugePressure(p), motion), "force-based")?;
            let f2 = ok(model.force_at_length(&m, l2, GaugePressure(p), motion), "force-based")?;
            prop_assert!(f1 > f2, "force-based {motion:?}: F({l1}) = {f1} ≤ F({l2}) = {f2} at P = {p}, {d:?}");
        }
    }

    // ---------------------------------------------------------------------------------------
    // 3. The ideal model and its limit in the force-based model.
    // ---------------------------------------------------------------------------------------

    #[test]
    fn ideal_force_vanishes_at_the_magic_angle(d in design(), p in pressure()) {
        let m = build(&d)?;
        let magic = (1.0f64 / 3.0).sqrt().acos();
        let d90 = m.braid.d90_m();
        let scale = PI * d90 * d90 / 4.0 * p;
        let f = ChouHannaford::force_at_angle(&m, magic, p);
        prop_assert!(f.abs() <= 1e-9 * scale, "F = {f} at {magic} rad, scale {scale}");
        let l = cylindrical_length_m(&m.braid, magic);
        let f = ok(ChouHannaford.force_at_length(&m, l, GaugePressure(p), Motion::Frictionless), "ch")?;
        prop_assert!(f.abs() <= 1e-9 * scale, "F(L) = {f} at L = {l}, scale {scale}");
    }

    #[test]
    fn force_based_without_walls_friction_or_bladder_is_ideal(
        d in design(),
        u in 0.02..=0.98f64,
        p in pressure(),
    ) {
        let mut m = build(&d)?;
        m.braid.thickness_m = 0.0;
        m.bladder.thickness_m = 0.0;
        m.braid.friction_static = 0.0;
        m.braid.friction_dynamic = 0.0;
        m.bladder.law.coefficients_kpa = [0.0; 7];
        ok(m.validate(), "validate")?;
        let theta = angle_at(&m, u)?;
        let ideal = ChouHannaford::force_at_angle(&m, theta, p);
        let d90 = m.braid.d90_m();
        let scale = PI * d90 * d90 / 4.0 * p;
        for motion in MOTIONS {
            let f = ok(ForceBased::force_at_angle(&m, theta, GaugePressure(p), motion), "fb")?;
            prop_assert!(
                (f - ideal).abs() <= 1e-9 * scale,
                "{motion:?}: force-based {f} vs ideal {ideal} at θ = {theta}, P = {p}, {d:?}"
            );
        }
    }

    // ---------------------------------------------------------------------------------------
    // 4. The frustum muscle is shorter than the cylinder — once inflated.
    // ---------------------------------------------------------------------------------------
    //
    // With the preset's L_z = (D_max − d)/2 both lengths scale with D_o, and the sign of
    // L_frustum − L_y cos θ = 2 (L_z cos β − ℓ_c cos θ) depends only on θ, θ_e (i.e. d/D_o) and
    // θ_jc. It is zero at D = d (the cone is a cylinder at θ). Just above D = d the cone fibres
    // lie flatter than θ (θ_e < θ) while the cone has barely tilted, so the ends are *longer*
    // than the same fibre on the cylinder: the thesis's deflated lengths show it
    // (n1_D1.9_E1.3 measures 16.5–16.8 cm deflated against L_o = 16.4 cm). Once the muscle has
    // inflated enough the cones tilt (β grows, cos β falls) and the frustum is shorter. Scanning
    // d/D_o over [0.6, 1.4] (in 0.01 steps, θ in 0.0005° steps) the crossing angle rises from
    // 26.6° (d/D_o = 0.6) to 45.91° (d/D_o = 1.4; 45.12° for the 13.5° D0.9 braid), at
    // D/d = 2.18 (d/D_o = 0.6) falling to 1.50 (d/D_o = 1.4). So over the whole domain the
    // frustum is strictly shorter for θ ≥ 46°, and also wherever D ≥ 2.2 d; it is longer for
    // 1 < D/d ≤ 1.45.

    #[test]
    fn frustum_is_shorter_than_the_cylinder_above_46_degrees(
        d in design(),
        u in 0.02..=0.98f64,
    ) {
        let m = build(&d)?;
        let (lo, hi) = ok(frustum_angle_range(&m), "range")?;
        let lo = lo.max(46f64.to_radians());
        prop_assume!(lo < hi);
        let theta = lo + u * (hi - lo);
        let s = ok(frustum_shape(&m, theta), "frustum_shape")?;
        let cyl = cylindrical_length_m(&m.braid, theta);
        prop_assert!(s.length_m < cyl, "frustum {} ≥ cylinder {cyl} at θ = {}°, {d:?}", s.length_m, theta.to_degrees());
    }

    #[test]
    fn frustum_is_shorter_than_the_cylinder_once_d_exceeds_2_2_d(
        d in design(),
        u in 0.0..=1.0f64,
    ) {
        let m = build(&d)?;
        let (lo, hi) = ok(frustum_angle_range(&m), "range")?;
        let d90 = m.braid.d90_m();
        let r = (2.2 * m.end_diameter_m / d90).min(1.0);
        let lo = lo.max(r.asin());
        prop_assume!(lo < hi);
        let theta = lo + (0.02 + 0.96 * u) * (hi - lo);
        let s = ok(frustum_shape(&m, theta), "frustum_shape")?;
        prop_assert!(s.diameter_m >= 2.2 * m.end_diameter_m * (1.0 - 1e-12));
        let cyl = cylindrical_length_m(&m.braid, theta);
        prop_assert!(s.length_m < cyl, "frustum {} ≥ cylinder {cyl} at D/d = {}, {d:?}", s.length_m, s.diameter_m / m.end_diameter_m);
    }

    /// The other side of the boundary: barely inflated past the fixture, the ends are longer.
    #[test]
    fn frustum_is_longer_than_the_cylinder_just_above_d_equals_d(
        d in design(),
        ratio in 1.02..=1.45f64,
    ) {
        let m = build(&d)?;
        let (lo, hi) = ok(frustum_angle_range(&m), "range")?;
        let sin_t = ratio * m.end_diameter_m / m.braid.d90_m();
        prop_assume!(sin_t < 1.0);
        let theta = sin_t.asin();
        prop_assume!(theta > lo && theta < hi);
        let s = ok(frustum_shape(&m, theta), "frustum_shape")?;
        let cyl = cylindrical_length_m(&m.braid, theta);
        prop_assert!(s.length_m > cyl, "frustum {} ≤ cylinder {cyl} at D/d = {ratio}, {d:?}", s.length_m);
    }

    // ---------------------------------------------------------------------------------------
    // 5. The full stiffness is the derivative of the force along the constant-gas-mass path.
    // ---------------------------------------------------------------------------------------
    //
    // P ≥ 10 kPa: from zero gauge one side of the finite difference goes below the atmosphere
    // (wherever the gas volume grows as the muscle lengthens or shortens), and the force model
    // rightly refuses a negative gauge pressure. The smallest muscles hold so little gas
    // (D_p = D − 2.5 mm) that ± 10 µm moves the pressure by up to ~1.7 kPa (n1, D_o = 5 mm).
    // States within 5 % of the angle range edges are skipped (the difference of ± h in length
    // must stay inside the range).
    //
    // Where dL/dθ is small (d > D near full extension, e.g. n1, d/D_o = 1.39, θ = 15.3°:
    // dL/dθ = −7.3 mm/rad) ± 10 µm spans 0.16° of braid angle and the plain difference has an
    // O(h²) error of up to 4e-4 (K = 56492.96, FD(h) = 56516.35, FD(h/10) = 56493.19). So K is
    // compared at 1e-4 with the Richardson extrapolation (4 FD(h) − FD(2h))/3 everywhere, and
    // with the plain FD(h) wherever its estimated error |FD(2h) − FD(h)|/3 is below 2e-5.
    //
    // Three more exclusions, all of the finite difference and not of `stiffness_full`:
    // - The bladder law is floored at zero below the root of (5-1), ε_r ≈ 0.043, so the force has
    //   a kink where a bladder strain passes ε_r (dF/dL jumps, e.g. from 25.6 to 49.5 kN/m on
    //   n1, D_o = 9.44 mm at θ ≈ 17.1°). A ± h = 10 µm difference straddling it is off by up to
    //   17 %, so states whose hoop or longitudinal strain window (widened 3×) contains ε_r are
    //   skipped. The same for the end of the fit, ε = 1, where the tangent continuation keeps
    //   the slope but drops the curvature (the ±10 µm difference was off by 1.8e-3 there;
    //   ±0.1 µm agrees to 4e-8). Likewise for Contracting where F_l changes sign (friction
    //   takes max(F_l, 0)).
    // - Where K itself crosses zero the comparison is absolute: the inverse geometry solves θ to
    //   1e-13 rad, which leaves ~1e-5 N/m of noise in the difference; the floor is 1e-6 of the
    //   natural scale k_0 = P_abs (π D_90²/4) / L_y (floor ≈ 5e-5…1e-2 N/m).

    #[test]
    fn stiffness_is_the_finite_difference_of_the_force(
        d in design(),
        u in 0.05..=0.95f64,
        p in 10e3..=400e3f64,
        n_g in 1.0..=1.4f64,
    ) {
        let m = build(&d)?;
        let theta = angle_at(&m, u)?;
        let h = 1e-5;
        let l0 = ok(frustum_shape(&m, theta), "frustum_shape")?.length_m;
        let (t_plus, _) = gas_at_length(&m, l0 + h)?;
        let (t_minus, _) = gas_at_length(&m, l0 - h)?;
        let root = bladder_root(&m);
        let hoop = |t: f64| (m.braid.d90_m() * t.sin() - m.braid.thickness_m) / m.bladder.diameter_m - 1.0;
        let long = |l: f64| l / m.bladder.length_m - 1.0;
        for kink in [root, m.bladder.law.fit_max_strain] {
            prop_assume!(!window_contains(hoop(t_plus), hoop(t_minus), kink));
            prop_assume!(!window_contains(long(l0 + h), long(l0 - h), kink));
        }
        let d90 = m.braid.d90_m();
        let k0 = (p + ATMOSPHERE_PA) * PI * d90 * d90 / 4.0 / m.braid.fibre_length_m;
        for motion in [Motion::Frictionless, Motion::Contracting] {
            if motion == Motion::Contracting {
                let fl = |t: f64| -> Result<f64, TestCaseError> {
                    Ok(ok(ForceBased::breakdown_at_angle(&m, t, GaugePressure(p), motion), "breakdown")?.longitudinal_n)
                };
                if fl(t_plus)?.signum() != fl(t_minus)?.signum() {
                    continue;
                }
            }
            let k = ok(stiffness_full(&m, theta, GaugePressure(p), n_g, motion), "stiffness_full")?;
            let fd = fd_stiffness(&m, theta, p, n_g, motion, h)?;
            let fd2 = fd_stiffness(&m, theta, p, n_g, motion, 2.0 * h)?;
            // Richardson: the O(h²) error of `fd` is ≈ (fd2 − fd)/3.
            let extrapolated = (4.0 * fd - fd2) / 3.0;
            prop_assert!(
                relative_eq!(k, extrapolated, max_relative = 1e-4, epsilon = 1e-6 * k0),
                "{motion:?}: K = {k} vs extrapolated FD {extrapolated} (rel {:e}, k0 {k0}) at θ = {theta}, P = {p}, n_g = {n_g}, {d:?}",
                ((k - extrapolated) / extrapolated).abs()
            );
            if (fd2 - fd).abs() / 3.0 <= 2e-5 * fd.abs() {
                prop_assert!(
                    relative_eq!(k, fd, max_relative = 1e-4, epsilon = 1e-6 * k0),
                    "{motion:?}: K = {k} vs FD {fd} (rel {:e}, k0 {k0}) at θ = {theta}, P = {p}, n_g = {n_g}, {d:?}",
                    ((k - fd) / fd).abs()
                );
            }
        }
    }

    // ---------------------------------------------------------------------------------------
    // 6. Inverse geometry.
    // ---------------------------------------------------------------------------------------

    #[test]
    fn inverse_geometry_round_trips(d in design(), u in 0.02..=0.98f64) {
        let m = build(&d)?;
        let theta = angle_at(&m, u)?;
        let s = ok(frustum_shape(&m, theta), "frustum_shape")?;
        let back = ok(frustum_angle_at_length(&m, s.length_m), "frustum_angle_at_length")?;
        prop_assert!((back - theta).abs() <= 1e-9, "θ = {theta} → L = {} → θ = {back}", s.length_m);
    }

    #[test]
    fn lengths_outside_the_range_are_errors_that_state_it(
        d in design(),
        beyond in prop_oneof![1e-6..0.5f64, Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
        longer in any::<bool>(),
    ) {
        let m = build(&d)?;
        let (lmin, lmax) = ok(geometry::frustum_length_range(&m), "range")?;
        let l = if longer { lmax + beyond } else { lmin - beyond };
        let err = frustum_angle_at_length(&m, l).unwrap_err();
        let range = format!("{:.2}..{:.2} cm", lmin * 100.0, lmax * 100.0);
        match &err {
            ModelError::LengthOutOfRange { min_cm, max_cm, .. } => {
                prop_assert_eq!(*min_cm, lmin * 100.0);
                prop_assert_eq!(*max_cm, lmax * 100.0);
            }
            other => prop_assert!(false, "expected LengthOutOfRange, got {other:?}"),
        }
        prop_assert!(err.to_string().contains(&range), "{err} does not state {range}");
        // Every model refuses it the same way (each with its own range).
        for id in ModelId::ALL {
            let model = id.model();
            let (a, b) = ok(model.length_range(&m), "length_range")?;
            let l = if longer { b + beyond } else { a - beyond };
            let err = model
                .force_at_length(&m, l, GaugePressure(2e5), Motion::Frictionless)
                .unwrap_err();
            let range = format!("{:.2}..{:.2} cm", a * 100.0, b * 100.0);
            prop_assert!(matches!(err, ModelError::LengthOutOfRange { .. }), "{id}: {err}");
            prop_assert!(err.to_string().contains(&range), "{id}: {err} does not state {range}");
        }
    }

    // ---------------------------------------------------------------------------------------
    // 7. Hanging equilibrium.
    // ---------------------------------------------------------------------------------------

    #[test]
    fn hanging_equilibrium_balances_the_weight(
        d in design(),
        ul in 0.05..=1.0f64,
        load in 0.02..=0.98f64,
        p in 50e3..=400e3f64,
        between in 0.0..=1.0f64,
    ) {
        let m = build(&d)?;
        let model = ModelId::ForceBased.model();
        let (lmin, _) = ok(model.length_range(&m), "length_range")?;
        let l0 = length_at(model, &m, ul)?;
        let f0 = ok(model.force_at_length(&m, l0, GaugePressure(p), Motion::Contracting), "F(L0)")?;
        prop_assume!(f0 > 0.0);
        let mass = load * f0 / GRAVITY;
        let weight = mass * GRAVITY;
        let eq = ok(hanging_equilibrium(model, &m, GaugePressure(p), mass, l0), "equilibrium")?;
        prop_assert!(eq.lifts && !eq.at_limit, "{eq:?}");
        // The force of the muscle inflated at L0 (its bladder compressed from there), which is
        // what the equilibrium balances.
        let force = |l: f64| {
            ok(model.force_after_inflation(&m, l, GaugePressure(p), Motion::Contracting, l0), "F(l)")
        };
        let f = force(eq.length_m)?;
        // `hanging_equilibrium` solves the length to 1e-9 m, which is worth |dF/dL|·1e-9 of
        // force; for a light load that exceeds 1e-6 m g (seen: m g = 0.2399 N, rel 1.07e-6), so
        // the tolerance is 1e-6 m g plus that.
        let dl = 1e-7;
        let slope = (force(eq.length_m + dl)? - force((eq.length_m - dl).max(lmin))?)
            / (eq.length_m + dl - (eq.length_m - dl).max(lmin));
        let tol = 1e-6 * weight + 1e-9 * slope.abs();
        prop_assert!(
            (f - weight).abs() <= tol,
            "F(eq) = {f} vs m g = {weight} (rel {:e}, tol {tol:e}) at L = {}, {eq:?}, P = {p}, {d:?}",
            ((f - weight) / weight).abs(), eq.length_m
        );
        prop_assert!(eq.contraction_m >= 0.0, "{eq:?}");
        prop_assert!(eq.contraction_m < l0 - lmin, "{eq:?}, L0 − Lmin = {}", l0 - lmin);
        prop_assert!((eq.length_m + eq.contraction_m - l0).abs() <= 1e-15);
        // It is the first balance below L0: the muscle still lifts the mass on the way there.
        let l = eq.length_m + between * (l0 - eq.length_m);
        let fl = force(l)?;
        prop_assert!(fl >= weight - tol, "F({l}) = {fl} < m g = {weight} between L_eq and L0");
    }

    // ---------------------------------------------------------------------------------------
    // 8. Validation never panics.
    // ---------------------------------------------------------------------------------------

    #[test]
    fn preset_validation_never_panics(
        n in wild(),
        d_o in wild(),
        e in wild(),
        b in wild(),
        l in wild(),
        p in wild(),
        theta in wild(),
        n_g in wild(),
        mass in wild(),
    ) {
        let Ok(m) = Muscle::doumit_pet(n, d_o, e, b) else {
            return Ok(());
        };
        // Whatever was accepted is a valid muscle; every entry point answers Ok or Err.
        prop_assert!(m.validate().is_ok());
        let _ = frustum_angle_range(&m);
        let _ = geometry::frustum_length_range(&m);
        let _ = frustum_shape(&m, theta);
        let _ = frustum_angle_at_length(&m, l);
        let _ = stiffness_cylindrical(&m, theta, GaugePressure(p), n_g);
        for motion in MOTIONS {
            let _ = ForceBased::breakdown_at_angle(&m, theta, GaugePressure(p), motion);
            let _ = stiffness_full(&m, theta, GaugePressure(p), n_g, motion);
            for id in ModelId::ALL {
                let r = id.model().force_at_length(&m, l, GaugePressure(p), motion);
                if p.is_nan() || p < 0.0 {
                    prop_assert!(r.is_err(), "{id}: P = {p} accepted");
                }
            }
        }
        for id in ModelId::ALL {
            let _ = hanging_equilibrium(id.model(), &m, GaugePressure(p), mass, l);
        }
    }

    #[test]
    fn force_at_length_never_panics_on_a_valid_muscle(
        d in design(),
        l in prop_oneof![wild(), 0.0..1.0f64],
        p in prop_oneof![wild(), -400e3..400e3f64],
        theta in prop_oneof![wild(), 0.0..1.6f64],
        n_g in prop_oneof![wild(), 0.9..1.5f64],
        mass in prop_oneof![wild(), 0.0..50.0f64],
    ) {
        let m = build(&d)?;
        for motion in MOTIONS {
            for id in ModelId::ALL {
                let r = id.model().force_at_length(&m, l, GaugePressure(p), motion);
                if p < 0.0 || p.is_nan() {
                    prop_assert!(
                        matches!(r, Err(ModelError::InvalidPressure(_))),
                        "{id}: P = {p} gave {r:?}"
                    );
                }
                // A finite but absurd pressure (1e308 Pa) may overflow to ±∞; that is not a panic.
                if let (Ok(f), true) = (&r, p <= 1e9) {
                    prop_assert!(f.is_finite(), "{id}: F({l}, {p}) = {f}");
                }
            }
            let r = ForceBased::breakdown_at_angle(&m, theta, GaugePressure(p), motion);
            if p < 0.0 || p.is_nan() {
                prop_assert!(r.is_err());
            }
            let r = stiffness_full(&m, theta, GaugePressure(p), n_g, motion);
            if p < 0.0 || p.is_nan() || !(1.0..=1.4).contains(&n_g) {
                prop_assert!(r.is_err());
            }
        }
        for id in ModelId::ALL {
            let _ = hanging_equilibrium(id.model(), &m, GaugePressure(p), mass, l);
        }
    }
}

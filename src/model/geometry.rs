//! Braid geometry: the cylindrical model, the frustum-end model, volume, area and jamming.
//!
//! ## Cylindrical model (4-1, 4-2)
//! D = L_y sin θ / (π n), L = L_y cos θ, so D_90 = L_y / (π n).
//!
//! ## Frustum-end model (4-3…4-5, Table 4-1)
//! A cylinder of length L_m and diameter D between two cone frusta from the fixture diameter d to
//! D, each of generator L_z: L_L = L_z cos β with sin β = (D − d)/(2 L_z) (4-4), L = L_m + 2 L_L
//! (4-5). The thesis never says how the fibre length and turns split between the three sections;
//! here both are conserved over the whole braid, and the braid stays a pantograph on the cones:
//! every rhombic cell keeps its side, so the local diameter is D_90 sin ψ wherever the local braid
//! angle is ψ. (MODEL_NOTES calls this Clairaut's relation; a geodesic would keep r sin ψ, which
//! would make the end angle *larger* than θ and cannot reach a small fixture. The pantograph gives
//! the notes' formula.) Hence the end braid angle
//!
//! sin θ_e = d / D_90 = (d / D) sin θ,
//!
//! and along a cone of slant s (r = d/2 + s sin β) the fibre length and the turns integrate in
//! closed form:
//!
//! ℓ_c = L_z (θ − θ_e) / (sin θ − sin θ_e),   turns_c = ℓ_c / (2π · D_90/2) = ℓ_c n / L_y,
//!
//! so turns are conserved automatically once fibre length is: L_m = (L_y − 2 ℓ_c) cos θ.
//! For d < D the cone fibres lie flatter than θ; when the muscle is inflated (D ≫ d) the cones
//! tilt (β grows) and the frustum muscle is shorter than L_y cos θ, as Fig. 4-7 shows.
//!
//! ## Jamming (4-10…4-12)
//! sin θ cos θ = N w / (2 L_y / n): two roots θ_js < 45° < θ_jc = 90° − θ_js;
//! D_max = D_90 sin θ_jc, L_min = L_y cos θ_jc.

use super::roots::brent;
use super::{Braid, ModelError, Muscle};
use std::f64::consts::FRAC_PI_2;

/// The two jamming angles (θ_js, θ_jc) of a braid, rad (4-10).
pub fn jamming_angles(b: &Braid) -> Result<(f64, f64), ModelError> {
    let s = b.band_count * b.band_width_m / b.fibre_per_turn_m(); // = sin 2θ
    if !(s.is_finite() && s > 0.0 && s < 1.0) {
        return Err(ModelError::InvalidParameter {
            name: "braid.band_count",
            value: b.band_count,
            expected: "N·w < L_y/n (otherwise the braid is jammed at every angle, 4-10)".into(),
        });
    }
    let js = 0.5 * s.asin();
    Ok((js, FRAC_PI_2 - js))
}

/// Largest braid diameter D_max = D_90 sin θ_jc, m (4-11).
pub fn max_diameter_m(b: &Braid) -> Result<f64, ModelError> {
    Ok(b.d90_m() * jamming_angles(b)?.1.sin())
}

/// Cylindrical model length L = L_y cos θ, m (4-2).
pub fn cylindrical_length_m(b: &Braid, theta: f64) -> f64 {
    b.fibre_length_m * theta.cos()
}

/// Cylindrical model diameter D = L_y sin θ / (π n), m (4-1).
pub fn cylindrical_diameter_m(b: &Braid, theta: f64) -> f64 {
    b.d90_m() * theta.sin()
}

/// Cylindrical model braid angle at overall length `length_m`, checked against the jamming range.
pub fn cylindrical_angle(b: &Braid, length_m: f64) -> Result<f64, ModelError> {
    let (js, jc) = jamming_angles(b)?;
    let (lmin, lmax) = (cylindrical_length_m(b, jc), cylindrical_length_m(b, js));
    if !(length_m.is_finite() && length_m >= lmin && length_m <= lmax) {
        return Err(ModelError::LengthOutOfRange {
            length_cm: length_m * 100.0,
            min_cm: lmin * 100.0,
            max_cm: lmax * 100.0,
        });
    }
    Ok((length_m / b.fibre_length_m).acos())
}

/// The state of a frustum-end muscle at one middle-section braid angle. Lengths in m, angles in
/// rad, volume in m³, area in m².
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Middle-section braid angle θ, rad.
    pub theta: f64,
    /// Braid angle at the end fixture θ_e, rad.
    pub theta_end: f64,
    /// Cone angle β (negative when D < d), rad.
    pub beta: f64,
    /// Middle-section diameter D, m.
    pub diameter_m: f64,
    /// Overall length L, m.
    pub length_m: f64,
    /// Middle (cylindrical) section length L_m, m.
    pub middle_length_m: f64,
    /// Axial length of one cone L_L, m.
    pub cone_length_m: f64,
    /// Fibre length on one cone ℓ_c, m.
    pub cone_fibre_m: f64,
    /// Enclosed volume of the braid surface (Table 4-1), m³.
    pub volume_m3: f64,
    /// Gas volume inside the bladder (Table 4-1 on the inner diameters), m³.
    pub gas_volume_m3: f64,
    /// Braid surface area (Table 4-1), m².
    pub area_m2: f64,
    /// dL/dθ, m/rad.
    pub dlength_dtheta: f64,
    /// d(gas volume)/dθ, m³/rad.
    pub dgas_volume_dtheta: f64,
}

/// (θ − θ_e)/(sin θ − sin θ_e) and its derivative in θ, stable as θ → θ_e.
fn cone_ratio(theta: f64, theta_e: f64) -> (f64, f64) {
    let h = 0.5 * (theta - theta_e);
    let mid = 0.5 * (theta + theta_e);
    let (h_over_sin, dh_term) = if h.abs() < 1e-4 {
        (1.0 + h * h / 6.0, h / 3.0)
    } else {
        let s = h.sin();
        (h / s, (s - h * h.cos()) / (s * s))
    };
    let c = mid.cos();
    let g = h_over_sin / c;
    let dg = 0.5 * dh_term / c + 0.5 * h_over_sin * mid.sin() / (c * c);
    (g, dg)
}

/// Frustum volume (π h / 3)(R² + R r + r²) and its derivative given h', R' (r fixed).
fn frustum(h: f64, dh: f64, big_r: f64, dbig_r: f64, r: f64) -> (f64, f64) {
    let k = big_r * big_r + big_r * r + r * r;
    let v = std::f64::consts::PI / 3.0 * h * k;
    let dv = std::f64::consts::PI / 3.0 * (dh * k + h * (2.0 * big_r + r) * dbig_r);
    (v, dv)
}

/// The constants of the frustum-end model for one muscle: D_90, d, L_z, L_y, the wall t_f + 2 t_b
/// and the end braid angle θ_e (sin θ_e = d / D_90). Every evaluation of the model in this file
/// goes through [`Frustum::shape`] (or its length part, [`Frustum::length`], which computes the
/// same expressions and stops after L and dL/dθ), so one muscle's many angles share these
/// constants and a change of the equations applies to every caller at once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    d90: f64,
    d: f64,
    lz: f64,
    ly: f64,
    wall: f64,
    theta_e: f64,
}

/// A braid angle with its sine, cosine and sin 2θ: the trigonometry the frustum model (4-1…4-5)
/// and the Hertz contact of the crossings (5-18) take of it, computed once. A sweep evaluates the
/// same angles in every cell; [`Angle::new`] is what every single evaluation computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Angle {
    /// θ, rad.
    pub theta: f64,
    /// sin θ.
    pub sin: f64,
    /// cos θ.
    pub cos: f64,
    /// sin 2θ.
    pub sin_2: f64,
}

impl Angle {
    /// The angle `theta` (rad) and its functions.
    #[inline]
    pub fn new(theta: f64) -> Angle {
        let (sin, cos) = theta.sin_cos();
        Angle {
            theta,
            sin,
            cos,
            sin_2: (2.0 * theta).sin(),
        }
    }
}

/// The length part of the frustum model at one angle (4-3…4-5 with the pantograph cones): what
/// the inverse problem and the reachable range need, before volumes and areas.
#[derive(Clone, Copy, Debug)]
struct Core {
    diameter: f64,
    ddiameter: f64,
    sin_beta: f64,
    cone_fibre: f64,
    middle: f64,
    dmiddle: f64,
    cone_len: f64,
    dcone_len: f64,
    length: f64,
    dlength: f64,
}

impl Frustum {
    /// The model constants of muscle `m`.
    pub fn new(m: &Muscle) -> Frustum {
        let d90 = m.braid.d90_m();
        let d = m.end_diameter_m;
        Frustum {
            d90,
            d,
            lz: m.cone_generator_m,
            ly: m.braid.fibre_length_m,
            wall: m.braid.thickness_m + 2.0 * m.bladder.thickness_m,
            // NaN when d > D_90; `core` then refuses every angle.
            theta_e: (d / d90).asin(),
        }
    }

    /// L(θ) and dL/dθ (4-5): L = L_m + 2 L_L with L_m = (L_y − 2 ℓ_c) cos θ, ℓ_c = L_z (θ − θ_e) /
    /// (sin θ − sin θ_e), L_L = L_z cos β, sin β = (D − d) / (2 L_z), D = D_90 sin θ. `None` where
    /// the shape does not exist (|sin β| > 1, no fibre left for the middle, θ outside (0, 90°)).
    #[inline]
    fn core(&self, theta: f64) -> Option<Core> {
        self.core_at(&Angle::new(theta))
    }

    /// [`Frustum::core`] with the angle's sine and cosine already known.
    #[inline]
    fn core_at(&self, a: &Angle) -> Option<Core> {
        let (d90, d, lz) = (self.d90, self.d, self.lz);
        let theta = a.theta;
        if !(theta.is_finite() && theta > 0.0 && theta < FRAC_PI_2) || d >= d90 {
            return None;
        }
        let (sin_t, cos_t) = (a.sin, a.cos);
        let diameter = d90 * sin_t;
        let ddiameter = d90 * cos_t;
        let sin_beta = (diameter - d) / (2.0 * lz);
        if sin_beta.abs() > 1.0 {
            return None;
        }
        let cos_beta = (1.0 - sin_beta * sin_beta).sqrt();
        let (g, dg) = cone_ratio(theta, self.theta_e);
        let cone_fibre = lz * g;
        let middle_fibre = self.ly - 2.0 * cone_fibre;
        if middle_fibre < 0.0 {
            return None;
        }
        let middle = middle_fibre * cos_t;
        let dmiddle = -2.0 * lz * dg * cos_t - middle_fibre * sin_t;
        let cone_len = lz * cos_beta;
        // d(L_L)/dθ = −L_z sin β β' with cos β β' = D'/(2 L_z); singular when the cone lies flat.
        let dcone_len = if cos_beta > 0.0 {
            -sin_beta * ddiameter / (2.0 * cos_beta)
        } else {
            f64::NEG_INFINITY
        };
        Some(Core {
            diameter,
            ddiameter,
            sin_beta,
            cone_fibre,
            middle,
            dmiddle,
            cone_len,
            dcone_len,
            length: middle + 2.0 * cone_len,
            dlength: dmiddle + 2.0 * dcone_len,
        })
    }

    /// (L, dL/dθ) at middle braid angle `theta`, m and m/rad: the same numbers as
    /// [`Frustum::shape`]'s `length_m` and `dlength_dtheta`, without volumes and areas.
    #[inline]
    pub fn length(&self, theta: f64) -> Option<(f64, f64)> {
        self.core(theta).map(|c| (c.length, c.dlength))
    }

    /// The full shape at middle braid angle `theta` (volumes and area from Table 4-1).
    #[inline]
    pub fn shape(&self, theta: f64) -> Option<Shape> {
        self.shape_at(&Angle::new(theta))
    }

    /// [`Frustum::shape`] at an angle whose sine and cosine are already known (the same shape).
    #[inline]
    pub fn shape_at(&self, a: &Angle) -> Option<Shape> {
        use std::f64::consts::PI;
        let theta = a.theta;
        let c = self.core_at(a)?;
        let (d, diameter, ddiameter, middle) = (self.d, c.diameter, c.ddiameter, c.middle);
        let (big_r, r) = (diameter / 2.0, d / 2.0);
        let (vc, _) = frustum(c.cone_len, c.dcone_len, big_r, ddiameter / 2.0, r);
        let volume = PI * diameter * diameter / 4.0 * middle + 2.0 * vc;
        let area = PI * diameter * middle + 2.0 * PI * (big_r + r) * self.lz;
        let wall = self.wall;
        let di = (diameter - wall).max(0.0);
        let ri = ((d - wall) / 2.0).max(0.0);
        let (vci, dvci) = frustum(c.cone_len, c.dcone_len, di / 2.0, ddiameter / 2.0, ri);
        let gas = PI * di * di / 4.0 * middle + 2.0 * vci;
        let dgas = PI / 4.0 * (2.0 * di * ddiameter * middle + di * di * c.dmiddle) + 2.0 * dvci;
        Some(Shape {
            theta,
            theta_end: self.theta_e,
            beta: c.sin_beta.asin(),
            diameter_m: diameter,
            length_m: c.length,
            middle_length_m: middle,
            cone_length_m: c.cone_len,
            cone_fibre_m: c.cone_fibre,
            volume_m3: volume,
            gas_volume_m3: gas,
            area_m2: area,
            dlength_dtheta: c.dlength,
            dgas_volume_dtheta: dgas,
        })
    }

    /// The end braid angle θ_e, rad (sin θ_e = d / D_90).
    pub fn end_angle(&self) -> f64 {
        self.theta_e
    }

    /// Can the muscle be at `theta` with a finite, negative dL/dθ? (the test behind
    /// [`frustum_angle_range`])
    #[inline]
    pub fn admissible(&self, theta: f64) -> bool {
        self.core(theta)
            .is_some_and(|c| c.dlength.is_finite() && c.dlength < 0.0)
    }

    /// The reachable range of middle braid angles inside the jamming angles `(js, jc)`: the first
    /// run of admissible angles on a scan of 96 steps, its edges refined by bisection to the last
    /// admissible float. `None` when no scanned angle is admissible.
    pub fn angle_range(&self, (js, jc): (f64, f64)) -> Option<(f64, f64)> {
        const SCAN: usize = 96;
        let ok = |t: f64| self.admissible(t);
        let grid = |i: usize| js + (jc - js) * i as f64 / SCAN as f64;
        let first = (0..=SCAN).find(|&i| ok(grid(i)))?;
        let last = (first..=SCAN)
            .take_while(|&i| ok(grid(i)))
            .last()
            .unwrap_or(first);
        // Bisection on admissibility. Once `good` and `bad` are neighbouring floats the midpoint is
        // one of them and nothing changes any more, so the loop stops there (same result as running
        // all 60 halvings).
        let refine = |mut good: f64, mut bad: f64| {
            for _ in 0..60 {
                let mid = 0.5 * (good + bad);
                if mid == good || mid == bad {
                    break;
                }
                if ok(mid) {
                    good = mid;
                } else {
                    bad = mid;
                }
            }
            good
        };
        let lo = if first == 0 {
            js
        } else {
            refine(grid(first), grid(first - 1))
        };
        let hi = if last == SCAN {
            jc
        } else {
            refine(grid(last), grid(last + 1))
        };
        Some((lo, hi))
    }

    /// The middle braid angle at which L(θ) = `target`, by Newton's method with the analytic
    /// dL/dθ of (4-5), safeguarded on the bracket [`a`, `b`] (L(a) > target > L(b); L decreases
    /// over the reachable range): a step that leaves the bracket, or lands where the model has no
    /// shape, is replaced by bisection. It starts from `guess` and returns once a Newton step is
    /// below 10⁻⁹ rad, taking that step: convergence is quadratic, so the angle returned is within
    /// about 10⁻¹⁶ rad (times |L''/L'|) of the root, well inside the 10⁻¹³ rad of the bracketing
    /// solver ([`frustum_angle_at_length_within`]). `None` if it has not converged in 100 steps.
    pub fn angle_at_length(&self, target: f64, mut a: f64, mut b: f64, guess: f64) -> Option<f64> {
        if !(a < b && target.is_finite()) {
            return None;
        }
        let mut t = if guess > a && guess < b {
            guess
        } else {
            0.5 * (a + b)
        };
        for _ in 0..100 {
            let Some((l, dl)) = self.length(t).filter(|(l, _)| l.is_finite()) else {
                // No shape here: the bracket's reachable part lies below.
                b = t;
                t = 0.5 * (a + b);
                continue;
            };
            let f = l - target;
            if f > 0.0 {
                a = t;
            } else if f < 0.0 {
                b = t;
            } else {
                return Some(t);
            }
            let step = -f / dl;
            let next = t + step;
            if step.is_finite() && next > a && next < b {
                if step.abs() < 1e-9 {
                    return Some(next);
                }
                t = next;
            } else {
                let mid = 0.5 * (a + b);
                if mid == a || mid == b {
                    return Some(t);
                }
                t = mid;
            }
        }
        None
    }
}

/// The frustum-end shape at middle braid angle `theta`.
pub fn frustum_shape(m: &Muscle, theta: f64) -> Result<Shape, ModelError> {
    let shape = Frustum::new(m).shape(theta);
    match shape {
        Some(s) => Ok(s),
        None => {
            let (lo, hi) = frustum_angle_range(m)?;
            Err(ModelError::AngleOutOfRange {
                angle_deg: theta.to_degrees(),
                min_deg: lo.to_degrees(),
                max_deg: hi.to_degrees(),
            })
        }
    }
}

/// The range of middle braid angles [θ_lo, θ_hi] the frustum model can take: inside the jamming
/// angles, with the cones able to span |D − d| and fibre left for the middle section, and L
/// decreasing ([`Frustum::angle_range`]).
pub fn frustum_angle_range(m: &Muscle) -> Result<(f64, f64), ModelError> {
    let jam = jamming_angles(&m.braid)?;
    Frustum::new(m)
        .angle_range(jam)
        .ok_or_else(|| ModelError::InvalidParameter {
            name: "cone_generator_m",
            value: m.cone_generator_m,
            expected:
                "a cone generator long enough for the end to span |D − d| at some braid angle"
                    .into(),
        })
}

/// Frustum-model length range [L_min, L_max], m.
pub fn frustum_length_range(m: &Muscle) -> Result<(f64, f64), ModelError> {
    let (lo, hi) = frustum_angle_range(m)?;
    Ok((
        frustum_shape(m, hi)?.length_m,
        frustum_shape(m, lo)?.length_m,
    ))
}

/// Inverse problem: the middle braid angle at which the frustum muscle has overall length
/// `length_m`. A length outside the reachable range is an error that states the range.
pub fn frustum_angle_at_length(m: &Muscle, length_m: f64) -> Result<f64, ModelError> {
    frustum_angle_at_length_within(m, length_m, frustum_angle_range(m)?)
}

/// [`frustum_angle_at_length`] with the angle range already known (from
/// [`frustum_angle_range`]), for callers that need both. Brent's method to 10⁻¹³ rad.
pub fn frustum_angle_at_length_within(
    m: &Muscle,
    length_m: f64,
    (lo, hi): (f64, f64),
) -> Result<f64, ModelError> {
    let lmax = frustum_shape(m, lo)?.length_m;
    let lmin = frustum_shape(m, hi)?.length_m;
    if !(length_m.is_finite() && length_m >= lmin && length_m <= lmax) {
        return Err(ModelError::LengthOutOfRange {
            length_cm: length_m * 100.0,
            min_cm: lmin * 100.0,
            max_cm: lmax * 100.0,
        });
    }
    let f = Frustum::new(m);
    brent(
        |t| f.length(t).map_or(f64::NAN, |(l, _)| l - length_m),
        lo,
        hi,
        1e-13,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn n2() -> Muscle {
        Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap()
    }

    #[test]
    fn at_the_jamming_angles_the_bands_fill_the_circumference() {
        // Not the calculated angles of Table 4-2 again (the preset's coverage is chosen to give
        // them; tests/validate_cli.rs checks the measured ones): the jamming state itself, Ko
        // et al.'s (4-6, 4-7), from which (4-10) is derived. At a jamming angle the N/2 bands
        // of width w of one helix, each crossing the circumference at its braid angle, lie side
        // by side with no gap: π D = N w / (2 cos θ) (4-7), D = D_90 sin θ (4-1). Between the two
        // roots there is a gap (the braid can move), outside them the bands would overlap; and
        // the braid can be neither longer than L_y cos θ_js (4-9) nor wider than D_90 sin θ_jc
        // (4-11).
        use std::f64::consts::PI;
        for m in [n2(), Muscle::doumit_pet(1.0, 0.009, 0.0065, 0.009).unwrap()] {
            let b = &m.braid;
            let (js, jc) = jamming_angles(b).unwrap();
            let nw = b.band_count * b.band_width_m;
            let gap = |t: f64| PI * b.d90_m() * t.sin() - nw / (2.0 * t.cos());
            assert!(gap(js).abs() < 1e-12 && gap(jc).abs() < 1e-12);
            assert!(gap(0.5 * (js + jc)) > 0.0);
            assert!(gap(0.9 * js) < 0.0 && gap(jc + 0.1 * (FRAC_PI_2 - jc)) < 0.0);
            assert!(js < PI / 4.0 && jc > PI / 4.0);
            assert_relative_eq!(max_diameter_m(b).unwrap(), b.d90_m() * jc.sin());
            assert!(cylindrical_angle(b, b.fibre_length_m * js.cos() * 1.001).is_err());
        }
    }

    #[test]
    fn cylinder_pins_hand_values() {
        let b = n2().braid;
        // L_y = 34.9046 cm: at 30°, L = 30.228 cm, D = 5.5552·0.5 = 2.7776 cm.
        assert_relative_eq!(
            cylindrical_length_m(&b, 30f64.to_radians()),
            0.302_282,
            epsilon = 1e-5
        );
        assert_relative_eq!(
            cylindrical_diameter_m(&b, 30f64.to_radians()),
            0.027_776,
            epsilon = 1e-6
        );
    }

    #[test]
    fn frustum_hand_values() {
        // n2_D1.9_E1.3 at θ = 40°: D90 = 5.5552 cm, D = 3.5708 cm, θ_e = asin(1.3/5.5552) = 13.533°.
        // L_z = (D90 sin 78° − d)/2 = (5.4338 − 1.3)/2 = 2.0669 cm.
        let m = n2();
        let s = frustum_shape(&m, 40f64.to_radians()).unwrap();
        assert_relative_eq!(s.diameter_m, 0.035_708, epsilon = 1e-6);
        assert_relative_eq!(s.theta_end.to_degrees(), 13.533, epsilon = 1e-3);
        // sin β = (3.5708 − 1.3)/(2·2.0669) = 0.54934 → L_L = 2.0669·0.83560 = 1.7271 cm.
        assert_relative_eq!(s.cone_length_m, 0.017_271, epsilon = 2e-6);
        // ℓ_c = L_z (0.69813 − 0.23620)/(0.64279 − 0.23401) = 2.0669·1.13003 = 2.3357 cm.
        assert_relative_eq!(s.cone_fibre_m, 0.023_357, epsilon = 3e-6);
        // L_m = (34.9046 − 4.6713)·cos 40° = 23.160 cm; L = 23.160 + 3.454 = 26.614 cm.
        assert_relative_eq!(s.length_m, 0.266_14, epsilon = 2e-5);
        assert!(s.length_m < cylindrical_length_m(&m.braid, 40f64.to_radians()));
    }

    #[test]
    fn analytic_derivatives_match_finite_differences() {
        let m = n2();
        for deg in [15.0, 25.0, 35.0, 45.0, 55.0] {
            let t = f64::to_radians(deg);
            let h = 1e-6;
            let a = frustum_shape(&m, t - h).unwrap();
            let b = frustum_shape(&m, t + h).unwrap();
            let s = frustum_shape(&m, t).unwrap();
            assert_relative_eq!(
                s.dlength_dtheta,
                (b.length_m - a.length_m) / (2.0 * h),
                max_relative = 1e-6
            );
            assert_relative_eq!(
                s.dgas_volume_dtheta,
                (b.gas_volume_m3 - a.gas_volume_m3) / (2.0 * h),
                max_relative = 1e-6
            );
        }
    }

    #[test]
    fn newton_inverse_agrees_with_brent() {
        // Over braids, fixtures and lengths across the whole reachable range, the Newton solver
        // of the sweep and the Brent solver (10⁻¹³ rad) agree to 10⁻¹² rad.
        for (n, d_o, d) in [
            (1.0, 0.005, 0.003),
            (2.0, 0.019, 0.013),
            (3.0, 0.0144, 0.02),
            (6.0, 0.025, 0.01),
            (10.0, 0.01, 0.012),
        ] {
            let m = Muscle::doumit_pet(n, d_o, d, d_o).unwrap();
            let (lo, hi) = frustum_angle_range(&m).unwrap();
            let f = Frustum::new(&m);
            for i in 1..40 {
                let t = lo + (hi - lo) * i as f64 / 40.0;
                let target = f.length(t).unwrap().0;
                let brent = frustum_angle_at_length_within(&m, target, (lo, hi)).unwrap();
                let guess = lo + (hi - lo) * 0.5;
                let newton = f.angle_at_length(target, lo, hi, guess).unwrap();
                assert!(
                    (newton - brent).abs() <= 1e-12,
                    "n = {n}, D_o = {d_o}, θ = {t}: {newton} against {brent}"
                );
            }
        }
    }

    #[test]
    fn length_is_the_shape_length() {
        let m = n2();
        let f = Frustum::new(&m);
        for deg in [13.0, 20.0, 40.0, 60.0, 77.0] {
            let t = f64::to_radians(deg);
            let s = f.shape(t).unwrap();
            assert_eq!(f.length(t), Some((s.length_m, s.dlength_dtheta)));
        }
    }

    #[test]
    fn inverse_recovers_the_angle_and_reports_the_range() {
        let m = n2();
        let s = frustum_shape(&m, 0.6).unwrap();
        let t = frustum_angle_at_length(&m, s.length_m).unwrap();
        assert_relative_eq!(t, 0.6, epsilon = 1e-10);
        let err = frustum_angle_at_length(&m, 0.40).unwrap_err();
        assert!(matches!(err, ModelError::LengthOutOfRange { .. }), "{err}");
        assert!(err.to_string().contains("reachable range"));
    }
}

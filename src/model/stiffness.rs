//! Muscle stiffness at constant gas mass (thesis 5.7, eqs. 5-32…5-45).
//!
//! ## Cylindrical model (5-45)
//! K = n_g (P / V) (dV/dL)² + 3 P L / (2 π n²), with V = (L_y² − L²) L / (4 π n²) and
//! dV/dL = (L_y² − 3 L²) / (4 π n²). The first term is the bulk stiffness of the trapped gas, so
//! its P is **absolute** (P_abs V^n_g = const); the second comes from differentiating the ideal
//! force (5-38) and takes the **gauge** pressure. The thesis appears to use gauge pressure in both,
//! which underestimates the gas term by the factor P_g / P_abs (about 0.55 at 125 kPa).
//!
//! ## Full model
//! K = dF/dL along the path of constant gas mass, with the force-based model and the frustum
//! geometry: as the length changes, the gas volume V(θ) changes and the pressure follows
//! P_abs V^n_g = const, so
//!
//! dF/dL = (∂F/∂θ + ∂F/∂P · dP/dθ) / (dL/dθ),   dP/dθ = −n_g (P_abs / V) dV/dθ.
//!
//! dL/dθ and dV/dθ are analytic (see [`geometry`](super::geometry)); the partial derivatives of the
//! force are central differences, which the tests check against a finite difference of the force
//! along the constant-mass path.

use super::bladder::Inflation;
use super::force::{ForceBased, Motion, Prepared};
use super::geometry::{self, Shape, cylindrical_length_m};
use super::{GaugePressure, ModelError, Muscle, check_pressure, in_range};
use std::f64::consts::PI;

/// Thesis (5-45) for the cylindrical, lossless muscle at braid angle `theta` (rad) and gauge
/// pressure `p`; the gas term uses the absolute pressure. `n_g` is the polytropic index (1…1.4).
/// Returns N/m.
pub fn stiffness_cylindrical(
    m: &Muscle,
    theta: f64,
    p: GaugePressure,
    n_g: f64,
) -> Result<f64, ModelError> {
    let p_g = check_pressure(p)?;
    cylindrical_545(m, theta, p.absolute().pa(), p_g, n_g)
}

/// (5-45) as the thesis appears to evaluate it, with the gauge pressure `p` in the gas term too;
/// for reporting how far this tool's physics is from the thesis's. N/m.
pub fn stiffness_cylindrical_thesis_gauge(
    m: &Muscle,
    theta: f64,
    p: GaugePressure,
    n_g: f64,
) -> Result<f64, ModelError> {
    let p_g = check_pressure(p)?;
    cylindrical_545(m, theta, p_g, p_g, n_g)
}

/// (5-45) with the gas term's pressure `p_gas` and the geometric term's `p_force` (Pa).
fn cylindrical_545(
    m: &Muscle,
    theta: f64,
    p_gas: f64,
    p_force: f64,
    n_g: f64,
) -> Result<f64, ModelError> {
    in_range("n_g", n_g, 1.0, 1.4)?;
    let b = &m.braid;
    let l = cylindrical_length_m(b, theta);
    let ly = b.fibre_length_m;
    let k = 4.0 * PI * b.turns * b.turns;
    let v = (ly * ly - l * l) * l / k;
    let dv = (ly * ly - 3.0 * l * l) / k;
    Ok(n_g * p_gas / v * dv * dv + 3.0 * p_force * l / (2.0 * PI * b.turns * b.turns))
}

/// Full-model stiffness dF/dL at constant gas mass, N/m, at middle braid angle `theta` (rad) and
/// gauge pressure `p` (the gas law inside uses P + atmosphere). `motion` sets the friction sign
/// (an eccentric stretch is [`Motion::Stretching`]).
pub fn stiffness_full(
    m: &Muscle,
    theta: f64,
    p: GaugePressure,
    n_g: f64,
    motion: Motion,
) -> Result<f64, ModelError> {
    stiffness_full_within(m, theta, p, n_g, motion, geometry::frustum_angle_range(m)?)
}

/// [`stiffness_full`] with the muscle's reachable braid angles `range` already known
/// ([`geometry::frustum_angle_range`]): the same number, for many points of one muscle. N/m.
pub fn stiffness_full_within(
    m: &Muscle,
    theta: f64,
    p: GaugePressure,
    n_g: f64,
    motion: Motion,
    range: (f64, f64),
) -> Result<f64, ModelError> {
    stiffness_at(m, theta, p, n_g, motion, range, None)
}

/// [`stiffness_full`] of a sealed muscle that was inflated as `inflation` says and then moved
/// to `theta` under pressure (an isometric design's muscle, charged at 35°): its bladder's
/// compression ([`Inflation`]) is in the force and so in dF/dL. N/m.
pub fn stiffness_full_after(
    m: &Muscle,
    theta: f64,
    p: GaugePressure,
    n_g: f64,
    motion: Motion,
    inflation: &Inflation,
) -> Result<f64, ModelError> {
    let range = geometry::frustum_angle_range(m)?;
    stiffness_at(m, theta, p, n_g, motion, range, Some(inflation))
}

fn stiffness_at(
    m: &Muscle,
    theta: f64,
    p: GaugePressure,
    n_g: f64,
    motion: Motion,
    range: (f64, f64),
    inflation: Option<&Inflation>,
) -> Result<f64, ModelError> {
    let p_g = check_pressure(p)?;
    in_range("n_g", n_g, 1.0, 1.4)?;
    let shape = geometry::frustum_shape(m, theta)?;
    let st = Stencil::new_after(m, shape, stencil_step(theta, range), inflation)?;
    Ok(st.stiffness(p_g, n_g, motion))
}

/// The step of the central differences at `theta`: 10⁻⁶ rad, or less so that θ ± h stays inside
/// the reachable range `(lo, hi)`.
#[inline]
pub fn stencil_step(theta: f64, (lo, hi): (f64, f64)) -> f64 {
    1e-6_f64
        .min(0.5 * (theta - lo).max(1e-9))
        .min(0.5 * (hi - theta).max(1e-9))
}

/// What the full-model stiffness needs at one braid angle θ, independent of the pressure: the
/// force-based model prepared at θ and θ ± h (the central-difference stencil of ∂F/∂θ and ∂F/∂P),
/// and V, dV/dθ, dL/dθ at θ. A sweep builds one per operating angle of a cell and evaluates it at
/// every pressure; [`stiffness_full`] builds one per call. Both give the same numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    center: Prepared,
    plus: Prepared,
    minus: Prepared,
    h: f64,
    gas_volume_m3: f64,
    dgas_volume_dtheta: f64,
    dlength_dtheta: f64,
}

impl Stencil {
    /// The stencil of muscle `m` at `shape` (its angle θ) with step `h` (rad); an error if θ ± h
    /// is outside the reachable range.
    pub fn new(m: &Muscle, shape: Shape, h: f64) -> Result<Stencil, ModelError> {
        Self::new_after(m, shape, h, None)
    }

    /// [`Stencil::new`] of a muscle inflated as `inflation` says ([`ForceBased::prepare_after`]),
    /// or where it is held with `None`.
    pub fn new_after(
        m: &Muscle,
        shape: Shape,
        h: f64,
        inflation: Option<&Inflation>,
    ) -> Result<Stencil, ModelError> {
        let theta = shape.theta;
        let prepare = |s: Shape| match inflation {
            Some(i) => ForceBased::prepare_after(m, s, i),
            None => ForceBased::prepare(m, s),
        };
        let plus = prepare(geometry::frustum_shape(m, theta + h)?);
        let minus = prepare(geometry::frustum_shape(m, theta - h)?);
        Ok(Stencil::from_parts(prepare(shape), plus, minus, h, &shape))
    }

    /// A stencil from the prepared model at θ (`center`, of `shape`), θ + h and θ − h.
    pub fn from_parts(
        center: Prepared,
        plus: Prepared,
        minus: Prepared,
        h: f64,
        shape: &Shape,
    ) -> Stencil {
        Stencil {
            center,
            plus,
            minus,
            h,
            gas_volume_m3: shape.gas_volume_m3,
            dgas_volume_dtheta: shape.dgas_volume_dtheta,
            dlength_dtheta: shape.dlength_dtheta,
        }
    }

    /// The force model prepared at θ itself.
    pub fn center(&self) -> &Prepared {
        &self.center
    }

    /// dF/dL at constant gas mass at gauge pressure `p_g` (Pa, ≥ 0), N/m:
    /// (∂F/∂θ + ∂F/∂P · dP/dθ) / (dL/dθ) with dP/dθ = −n_g (P_abs / V) dV/dθ.
    #[inline]
    pub fn stiffness(&self, p_g: f64, n_g: f64, motion: Motion) -> f64 {
        self.stiffness_with_root(p_g, p_g.max(0.0).sqrt(), n_g, motion)
    }

    /// [`Stencil::stiffness`] given `root_p` = √max(P, 0): the same number.
    #[inline(always)]
    pub fn stiffness_with_root(&self, p_g: f64, root_p: f64, n_g: f64, motion: Motion) -> f64 {
        let h = self.h;
        let df_dtheta = (self.plus.force_with_root(p_g, root_p, motion)
            - self.minus.force_with_root(p_g, root_p, motion))
            / (2.0 * h);
        let hp = 1e-4 * p_g + 1.0;
        let df_dp = (self.center.force(p_g + hp, motion)
            - self.center.force((p_g - hp).max(0.0), motion))
            / (p_g + hp - (p_g - hp).max(0.0));
        let dp_dtheta = -n_g * GaugePressure(p_g).absolute().pa() / self.gas_volume_m3
            * self.dgas_volume_dtheta;
        (df_dtheta + df_dp * dp_dtheta) / self.dlength_dtheta
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn cylindrical_hand_value() {
        // n2_D1.9 at 30°: L_y = 0.349017 m, L = 0.302258 m, 4πn² = 50.265.
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        let ly: f64 = 0.349_017;
        let l = ly * 30f64.to_radians().cos();
        let v = (ly * ly - l * l) * l / 50.265_482;
        let dv = (ly * ly - 3.0 * l * l) / 50.265_482;
        let expect = 1.3 * (125e3 + 101_325.0) / v * dv * dv + 3.0 * 125e3 * l / (2.0 * PI * 4.0);
        let k = stiffness_cylindrical(&m, 30f64.to_radians(), GaugePressure(125e3), 1.3).unwrap();
        assert_relative_eq!(k, expect, max_relative = 1e-4);
        // Order of the thesis's eccentric test (5–26 kN/m, Fig. 3-23).
        assert!(k > 5e3 && k < 30e3, "{k}");
    }

    #[test]
    fn rejects_bad_polytropic_index() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        assert!(stiffness_full(&m, 0.5, GaugePressure(1e5), 2.0, Motion::Frictionless).is_err());
    }
}

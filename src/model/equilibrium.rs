//! Static equilibrium under a hanging mass (the concentric tests of Tables ).
//!
//! The mass first stretches the deflated muscle to its deflated length L_0 (measured with the mass
//! hung; this fixes the starting state, including a braid pre-expanded by a wide bladder). On
//! inflation to the supply pressure the muscle contracts while its force, lowered by friction
//! ([`Motion::Contracting`]) and by the bladder it compresses on the way
//! ([`ForceModel::force_after_inflation`] from L_0), exceeds the weight m g; it stops at the first
//! length below L_0 where F(L) = m g, or at the shortest length the braid can reach. A muscle
//! whose force at L_0 is already below m g does not lift the load and its contraction is zero.

use super::bladder::Inflation;
use super::force::{ForceBased, ForceModel, Motion};
use super::geometry;
use super::roots::brent;
use super::{EQUILIBRIUM_SCAN_STEPS, GRAVITY, GaugePressure, ModelError, Muscle};

/// The result of the hanging-mass equilibrium. Lengths in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    /// Length at which the muscle holds the mass, m.
    pub length_m: f64,
    /// Contraction from the deflated length, m.
    pub contraction_m: f64,
    /// Whether the muscle lifts the load at all.
    pub lifts: bool,
    /// Whether the muscle stopped at the end of its reachable range rather than in force balance.
    pub at_limit: bool,
}

/// Equilibrium length of `m` holding `mass_kg` at gauge pressure `p`, starting from the deflated
/// length `deflated_length_m` (m).
pub fn hanging_equilibrium(
    model: &dyn ForceModel,
    m: &Muscle,
    p: GaugePressure,
    mass_kg: f64,
    deflated_length_m: f64,
) -> Result<Equilibrium, ModelError> {
    super::positive("mass_kg", mass_kg)?;
    let weight = mass_kg * GRAVITY;
    let (lmin, lmax) = model.length_range(m)?;
    if !(deflated_length_m.is_finite() && deflated_length_m > lmin && deflated_length_m <= lmax) {
        return Err(ModelError::LengthOutOfRange {
            length_cm: deflated_length_m * 100.0,
            min_cm: lmin * 100.0,
            max_cm: lmax * 100.0,
        });
    }
    // Inflated at L_0: the bladder is compressed from there on (`Inflation`).
    let net = |l: f64| -> Result<f64, ModelError> {
        Ok(model.force_after_inflation(m, l, p, Motion::Contracting, deflated_length_m)? - weight)
    };
    let start = net(deflated_length_m)?;
    if start <= 0.0 {
        return Ok(Equilibrium {
            length_m: deflated_length_m,
            contraction_m: 0.0,
            lifts: false,
            at_limit: false,
        });
    }
    let step = (deflated_length_m - lmin) / EQUILIBRIUM_SCAN_STEPS as f64;
    let mut upper = deflated_length_m;
    for i in 1..=EQUILIBRIUM_SCAN_STEPS {
        // Stop just short of the very end, where the geometry is singular (the cone lies flat).
        let l = (deflated_length_m - step * i as f64).max(lmin + 1e-9);
        let v = net(l)?;
        if v <= 0.0 {
            let mut err = None;
            let root = brent(
                |x| match net(x) {
                    Ok(v) => v,
                    Err(e) => {
                        err = Some(e);
                        f64::NAN
                    }
                },
                l,
                upper,
                1e-9,
            );
            if let Some(e) = err {
                return Err(e);
            }
            let length = root?;
            return Ok(Equilibrium {
                length_m: length,
                contraction_m: deflated_length_m - length,
                lifts: true,
                at_limit: false,
            });
        }
        upper = l;
    }
    Ok(Equilibrium {
        length_m: lmin,
        contraction_m: deflated_length_m - lmin,
        lifts: true,
        at_limit: true,
    })
}

/// The usable stroke of `m` from braid angle `rest` (rad) at gauge pressure `p_pa` (Pa), m: the
/// longest contraction over which its force, with `motion`'s friction and inflated at rest
/// ([`ForceBased::prepare_after`]), still reaches `force_n` (N). The force falls as the muscle
/// contracts (4-5, 5-17), so the stroke ends at the largest angle θ* up to the braid's contracted
/// limit where F(θ*) = `force_n`: L(rest) − L(θ*), solved on the frustum geometry by Brent's
/// method. Zero when the muscle does not even pull `force_n` at rest; `None` when the geometry or
/// the force cannot be evaluated there. The full-stroke criterion's reading of a muscle: the
/// concentric chart draws it and `bpm design` quotes it for the nearest miss.
pub fn usable_stroke(
    m: &Muscle,
    rest: f64,
    p_pa: f64,
    force_n: f64,
    motion: Motion,
) -> Option<f64> {
    let l_rest = geometry::frustum_shape(m, rest).ok()?.length_m;
    let limit = geometry::frustum_angle_range(m).ok()?.1;
    let inflation = Inflation::new(m, l_rest);
    let surplus = |t: f64| {
        let s = geometry::frustum_shape(m, t).ok()?;
        let f = ForceBased::prepare_after(m, s, &inflation).force(p_pa, motion);
        f.is_finite().then_some(f - force_n)
    };
    if surplus(rest)? < 0.0 {
        return Some(0.0);
    }
    let end = if surplus(limit)? >= 0.0 {
        limit
    } else {
        brent(|t| surplus(t).unwrap_or(f64::NAN), rest, limit, 1e-10).ok()?
    };
    Some(l_rest - geometry::frustum_shape(m, end).ok()?.length_m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The usable stroke is the contraction of the same muscle lifting `force_n / g` from its rest
    /// length: the length scan of [`hanging_equilibrium`] and the angle solve of
    /// [`usable_stroke`] must agree.
    #[test]
    fn usable_stroke_is_the_hanging_contraction_from_rest() {
        let m = Muscle::doumit_pet(2.0, 0.019, 0.013, 0.020).unwrap();
        let rest = 20f64.to_radians();
        let l_rest = geometry::frustum_shape(&m, rest).unwrap().length_m;
        let p = 207e3;
        for force_n in [20.0, 100.0, 300.0] {
            let s = usable_stroke(&m, rest, p, force_n, Motion::Contracting).unwrap();
            let eq =
                hanging_equilibrium(&ForceBased, &m, GaugePressure(p), force_n / GRAVITY, l_rest)
                    .unwrap();
            assert!(eq.lifts && !eq.at_limit, "{force_n} N: {eq:?}");
            assert_relative_eq!(s, eq.contraction_m, max_relative = 1e-6);
        }
        // A load the muscle cannot lift at rest leaves no stroke.
        let too_heavy = usable_stroke(&m, rest, p, 1e5, Motion::Contracting).unwrap();
        assert_eq!(too_heavy, 0.0);
    }
}

//! Static equilibrium under a hanging mass (the concentric tests of Tables ).
//!
//! The mass first stretches the deflated muscle to its deflated length L_0 (measured with the mass
//! hung; this fixes the starting state, including a braid pre-expanded by a wide bladder). On
//! inflation to the supply pressure the muscle contracts while its force, lowered by friction
//! ([`Motion::Contracting`]), exceeds the weight m g; it stops at the first length below L_0
//! where F(L) = m g, or at the shortest length the braid can reach. A muscle whose force at L_0 is
//! already below m g does not lift the load and its contraction is zero.

use super::force::{ForceModel, Motion};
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
    let net = |l: f64| -> Result<f64, ModelError> {
        Ok(model.force_at_length(m, l, p, Motion::Contracting)? - weight)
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

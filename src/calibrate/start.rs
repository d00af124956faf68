//! Starting muscles: thesis prototypes from per-row columns, and commercial muscles known only by
//! their size.

use crate::model::muscle::{PET_FILAMENT_M, THETA_O};
use crate::model::wall::{CHLOROPRENE_C01_PA, CHLOROPRENE_C10_PA};
use crate::model::{ModelError, Muscle, Wall};
use std::fmt::Write;

/// Bladder diameter of a row that has prototype columns but no `bladder_cm`, m (the thesis's
/// B2.0, as `bpm validate` assumes).
pub const DEFAULT_BLADDER_M: f64 = crate::validate::DEFAULT_BLADDER_M;

/// Bladder wall thickness assumed for a commercial muscle, m (the butyl tube of the preset).
pub const COMMERCIAL_BLADDER_THICKNESS_M: f64 = 1.0e-3;

/// The starting muscle of a commercial muscle known only by its nominal length and inner
/// diameter (lengths in m).
///
/// The braid is the `doumit-pet` preset's (PET bands, 12° coverage, walls, friction 0.2) made to
/// size: the bladder is a butyl tube of the inner diameter with the preset's 1 mm wall, so its
/// outer diameter is B = ID + 2 t_b; the braid sits on it with no slack, so the braid's
/// mid-surface diameter at the braid angle as made (θ_o = 20°) is D_o = B + t_f (the model
/// presses the bladder against the braid's inner face, D − t_f); its length there is the nominal
/// length, L_o = L_y cos θ_o, which fixes the turns n = L_o tan θ_o / (π D_o) (4-1, 4-2). The
/// bladder is as long as the muscle. The end fixture defaults to the bladder's outer diameter
/// (a plug inside the tube). A real commercial braid is made at another angle with another
/// weave: that is what fitting `fibre_length` and `turns` finds.
pub fn commercial_start(
    nominal_length_m: f64,
    inner_diameter_m: f64,
    end_m: Option<f64>,
) -> Result<Muscle, ModelError> {
    check_size(nominal_length_m, inner_diameter_m)?;
    let bladder = inner_diameter_m + 2.0 * COMMERCIAL_BLADDER_THICKNESS_M;
    let d_o = bladder + 2.0 * PET_FILAMENT_M;
    let turns = turns_at_nominal_length(nominal_length_m, d_o);
    let mut m = Muscle::doumit_pet(turns, d_o, end_m.unwrap_or(bladder), bladder)?;
    m.bladder.thickness_m = COMMERCIAL_BLADDER_THICKNESS_M;
    m.bladder.length_m = nominal_length_m;
    m.validate()?;
    Ok(m)
}

/// The nominal size of a commercial muscle, checked: length and inner diameter positive (m).
fn check_size(nominal_length_m: f64, inner_diameter_m: f64) -> Result<(), ModelError> {
    crate::model::positive("nominal_length_m", nominal_length_m)?;
    crate::model::positive("inner_diameter_m", inner_diameter_m)?;
    Ok(())
}

/// The turns n of a braid of diameter `d_o_m` at θ_o that is `nominal_length_m` long there:
/// L_o = L_y cos θ_o with L_y = π n D_o / sin θ_o, so n = L_o tan θ_o / (π D_o) (4-1, 4-2).
fn turns_at_nominal_length(nominal_length_m: f64, d_o_m: f64) -> f64 {
    nominal_length_m * THETA_O.tan() / (std::f64::consts::PI * d_o_m)
}

/// Rubber between the bore and the fibre layer assumed for a `tube` start, m. Festo publishes
/// the bore (10 mm for the DMSP-10) but not the wall; a few mm of wall in all (this and
/// [`TUBE_COVER_M`]) is what a cut DMSP shows. The fit of `fibre_length` and `turns` moves the
/// fibre layer (and with it this layer) where the data put it.
pub const TUBE_INNER_LAYER_M: f64 = 1.0e-3;

/// Rubber outside the fibre layer assumed for a `tube` start, m (see [`TUBE_INNER_LAYER_M`]).
pub const TUBE_COVER_M: f64 = 1.0e-3;

/// The starting muscle of a commercial muscle of the `tube` family (fibres embedded in a thick
/// elastomer wall, [`Wall`]) known by its nominal length and bore (m), for rows no longer than
/// the nominal length: [`commercial_tube_start_reaching`] with the nominal length as the longest.
pub fn commercial_tube_start(
    nominal_length_m: f64,
    inner_diameter_m: f64,
    end_m: Option<f64>,
) -> Result<Muscle, ModelError> {
    commercial_tube_start_reaching(nominal_length_m, inner_diameter_m, end_m, nominal_length_m)
}

/// The starting muscle of a commercial muscle of the `tube` family (fibres embedded in a thick
/// elastomer wall, [`Wall`]) known by its nominal length and bore (m), whose longest row is
/// `longest_m` long.
///
/// The wall is unstressed at the nominal length (rest length = nominal length, at braid angle
/// θ_r), with its fibre layer [`TUBE_INNER_LAYER_M`] outside the bore, D_r = ID + 2 t_i, covered
/// by [`TUBE_COVER_M`] of rubber, Mooney–Rivlin chloroprene ([`CHLOROPRENE_C10_PA`],
/// [`CHLOROPRENE_C01_PA`]).
///
/// The fibre net is chosen so that every row is reachable. A commercial muscle is mounted
/// pre-stretched (Festo permits a pre-tension of up to 5 % of the nominal length, *Fluidic
/// Muscle DMSP/MAS* catalogue), so a force map may run beyond the nominal length. The net is
/// the one that is at θ_o = 20° (the PET preset's angle as made, well above its jamming angle
/// of about 13°, 4-10) at the longest of the nominal length and the longest row, L_o = max(L_n,
/// L_max) = L_y cos θ_o (4-2); the nominal length then fixes the rest angle, cos θ_r = L_n / L_y
/// = cos θ_o L_n / L_o, and the rest diameter the turns, n = L_n tan θ_r / (π D_r) (4-1, 4-2).
/// For rows no longer than the nominal length this is θ_r = θ_o, the net of
/// [`commercial_start`] at the nominal length. Beyond the rest length the stretched wall is in
/// tension, which is the muscle's passive force at zero pressure (see [`Wall`]).
///
/// The fibres are a layer inside the wall (braid wall t_f = 0) and do not rub (friction 0,
/// Festo: "no mechanical parts moving against one another"). The `[bladder]` section keeps only
/// the gas volume: its thickness is the inner layer, so the bore of the geometry's gas volume
/// (D − 2 t_b) is the tube's at rest. The band count (jamming angles, 4-10) is the PET preset's
/// at the net's diameter at θ_o, a braid property the embedded net shares only approximately; it
/// bounds the reachable lengths, not the force. The end fixture defaults to the fibre layer's
/// diameter at rest (the tube clamped as made).
pub fn commercial_tube_start_reaching(
    nominal_length_m: f64,
    inner_diameter_m: f64,
    end_m: Option<f64>,
    longest_m: f64,
) -> Result<Muscle, ModelError> {
    check_size(nominal_length_m, inner_diameter_m)?;
    crate::model::positive("longest row length", longest_m)?;
    let d_rest = inner_diameter_m + 2.0 * TUBE_INNER_LAYER_M;
    let (turns, d_o) = if longest_m > nominal_length_m {
        let theta_r = (THETA_O.cos() * nominal_length_m / longest_m).acos();
        (
            nominal_length_m * theta_r.tan() / (std::f64::consts::PI * d_rest),
            d_rest * THETA_O.sin() / theta_r.sin(),
        )
    } else {
        (turns_at_nominal_length(nominal_length_m, d_rest), d_rest)
    };
    let mut m = Muscle::doumit_pet(turns, d_o, end_m.unwrap_or(d_rest), d_rest)?;
    m.braid.thickness_m = 0.0;
    m.braid.friction_static = 0.0;
    m.braid.friction_dynamic = 0.0;
    m.bladder.thickness_m = TUBE_INNER_LAYER_M;
    m.bladder.length_m = nominal_length_m;
    m.wall = Some(Wall {
        inner_diameter_m,
        cover_m: TUBE_COVER_M,
        rest_length_m: nominal_length_m,
        c10_pa: CHLOROPRENE_C10_PA,
        c01_pa: CHLOROPRENE_C01_PA,
    });
    m.validate()?;
    Ok(m)
}

/// The construction of a commercial muscle (rows with `nominal_length_m, inner_diameter_mm`):
/// `bpm calibrate --family` / `bpm predict --family`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// A braid over a thin bladder ([`commercial_start`]), the thesis's construction.
    #[default]
    Braid,
    /// Fibres embedded in a thick elastomer tube ([`commercial_tube_start`]), e.g. Festo DMSP.
    Tube,
}

impl Family {
    /// Parse `braid` or `tube`; the error lists both.
    pub fn parse(s: &str) -> Result<Family, String> {
        match s.trim() {
            "braid" => Ok(Family::Braid),
            "tube" => Ok(Family::Tube),
            other => Err(format!(
                "unknown family \"{other}\"; valid families: braid (a braid over a thin bladder), \
                 tube (fibres embedded in a thick elastomer wall, e.g. Festo DMSP)"
            )),
        }
    }
}

/// A number for a key: rounded to 10⁻⁶ so that unit conversions leave no binary residue.
fn short(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    format!("{r}")
}

/// Where a row's starting muscle comes from when no muscle is given. Lengths in m.
#[derive(Clone, Debug, PartialEq)]
pub enum Prototype {
    /// A thesis prototype: [`Muscle::doumit_pet`]`(turns, d_o_m, end_m, bladder_m)`.
    Thesis {
        /// Fibre revolutions n.
        turns: f64,
        /// Braid diameter at 20°, m.
        d_o_m: f64,
        /// End fixture diameter, m.
        end_m: f64,
        /// Bladder outer diameter, m.
        bladder_m: f64,
    },
    /// A commercial muscle of unknown braid: [`commercial_start`].
    Commercial {
        /// Nominal (rest) length, m.
        nominal_length_m: f64,
        /// Inner diameter of the bladder, m.
        inner_diameter_m: f64,
        /// End fixture diameter, m, if given.
        end_m: Option<f64>,
    },
    /// A commercial muscle of the `tube` family: [`commercial_tube_start`].
    Tube {
        /// Nominal (rest) length, m.
        nominal_length_m: f64,
        /// Bore of the tube, m.
        inner_diameter_m: f64,
        /// End fixture diameter, m, if given.
        end_m: Option<f64>,
    },
}

impl Prototype {
    /// A short key for reports, e.g. `n2_D1.9_E2.5_B2` or `L20_ID8mm`.
    pub fn key(&self) -> String {
        match self {
            Prototype::Thesis {
                turns,
                d_o_m,
                end_m,
                bladder_m,
            } => format!(
                "n{}_D{}_E{}_B{}",
                short(*turns),
                short(d_o_m * 100.0),
                short(end_m * 100.0),
                short(bladder_m * 100.0)
            ),
            Prototype::Commercial {
                nominal_length_m,
                inner_diameter_m,
                end_m,
            }
            | Prototype::Tube {
                nominal_length_m,
                inner_diameter_m,
                end_m,
            } => {
                let mut k = format!(
                    "L{}_ID{}mm",
                    short(nominal_length_m * 100.0),
                    short(inner_diameter_m * 1e3)
                );
                if let Some(e) = end_m {
                    let _ = write!(k, "_E{}", short(e * 100.0));
                }
                if matches!(self, Prototype::Tube { .. }) {
                    k.push_str("_tube");
                }
                k
            }
        }
    }

    /// The starting muscle of the prototype.
    pub fn muscle(&self) -> Result<Muscle, ModelError> {
        self.muscle_reaching(0.0)
    }

    /// The starting muscle of the prototype for rows up to `longest_m` long (m): a `tube`
    /// prototype's fibre net reaches them ([`commercial_tube_start_reaching`]); the others do not
    /// depend on it.
    pub fn muscle_reaching(&self, longest_m: f64) -> Result<Muscle, ModelError> {
        match *self {
            Prototype::Thesis {
                turns,
                d_o_m,
                end_m,
                bladder_m,
            } => Muscle::doumit_pet(turns, d_o_m, end_m, bladder_m),
            Prototype::Commercial {
                nominal_length_m,
                inner_diameter_m,
                end_m,
            } => commercial_start(nominal_length_m, inner_diameter_m, end_m),
            Prototype::Tube {
                nominal_length_m,
                inner_diameter_m,
                end_m,
            } => commercial_tube_start_reaching(
                nominal_length_m,
                inner_diameter_m,
                end_m,
                longest_m.max(nominal_length_m),
            ),
        }
    }

    /// The prototype as a muscle of `family`: a commercial row becomes a [`Prototype::Tube`]
    /// for [`Family::Tube`] (and back for [`Family::Braid`]); a thesis prototype stays as it is.
    pub fn in_family(&self, family: Family) -> Prototype {
        match *self {
            Prototype::Commercial {
                nominal_length_m,
                inner_diameter_m,
                end_m,
            }
            | Prototype::Tube {
                nominal_length_m,
                inner_diameter_m,
                end_m,
            } => match family {
                Family::Braid => Prototype::Commercial {
                    nominal_length_m,
                    inner_diameter_m,
                    end_m,
                },
                Family::Tube => Prototype::Tube {
                    nominal_length_m,
                    inner_diameter_m,
                    end_m,
                },
            },
            ref thesis => thesis.clone(),
        }
    }
}

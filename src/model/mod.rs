//! The physics of the braided pneumatic muscle, as pure functions over plain data.
//!
//! Nothing here knows about files, specs or the command line: the sweep, the charts, the
//! validation and (later) the simulator all call into this module with SI values. Each file
//! opens with the equations it implements and their numbers in the thesis (Doumit, *Braided
//! pneumatic muscle*, chapters 4 and 5), and says where it departs from the printed text.
//!
//! Units: everything is SI (m, N, Pa, kg, s, rad). Pressures that drive forces are **gauge**
//! ([`GaugePressure`]); pressures in gas laws are **absolute** ([`AbsolutePressure`]). The two
//! are different types so one cannot be passed where the other is meant.

pub mod as_built;
pub mod band;
pub mod bladder;
pub mod dynamics;
pub mod envelope;
pub mod equilibrium;
pub mod family;
pub mod force;
pub mod friction;
pub mod geometry;
pub mod muscle;
pub mod ode;
pub mod roots;
pub mod stiffness;
pub mod thesis;
pub mod valve;
pub mod wall;

pub use force::{ForceModel, ModelId, Motion};
pub use muscle::{Bladder, Braid, Muscle, StressLaw};
pub use wall::Wall;

use thiserror::Error;

/// Standard atmosphere, Pa. Used to turn gauge pressures into absolute ones.
pub const ATMOSPHERE_PA: f64 = 101_325.0;

/// The highest gauge pressure an input may give, Pa (10 MPa, 100 bar). Braided pneumatic muscles
/// work at up to about 0.6–0.8 MPa (the thesis's 250 kPa limit, Festo's 6 bar); shop air is at
/// most 1.6 MPa, and bladder and braid burst long before 10 MPa. A higher value is a unit slip
/// (kPa for Pa), not a muscle: `--max-pressure 1e300 kPa` wrote a map of zeros, and a table row
/// of 5·10⁵ kPa predicted 0 N.
pub const MAX_GAUGE_PRESSURE_PA: f64 = 10e6;

/// Steps of the coarse scan that brackets the hanging-mass equilibrium.
pub(crate) const EQUILIBRIUM_SCAN_STEPS: usize = 400;

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.806_65;

/// A pressure above the surrounding atmosphere, in Pa. Forces are driven by gauge pressure.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, serde::Serialize, serde::Deserialize)]
pub struct GaugePressure(pub f64);

/// An absolute pressure, in Pa. Gas laws (ideal gas, polytropic change, orifice flow) use it.
#[derive(Clone, Copy, Debug, PartialEq, PartialOrd, serde::Serialize, serde::Deserialize)]
pub struct AbsolutePressure(pub f64);

impl GaugePressure {
    /// Gauge pressure in Pa.
    pub fn pa(self) -> f64 {
        self.0
    }
    /// The same pressure measured from vacuum.
    pub fn absolute(self) -> AbsolutePressure {
        AbsolutePressure(self.0 + ATMOSPHERE_PA)
    }
}

impl AbsolutePressure {
    /// Absolute pressure in Pa.
    pub fn pa(self) -> f64 {
        self.0
    }
    /// The same pressure measured from the atmosphere.
    pub fn gauge(self) -> GaugePressure {
        GaugePressure(self.0 - ATMOSPHERE_PA)
    }
}

/// Why a model could not be evaluated. Messages name the quantity and the valid range.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A muscle description value is outside its physical range.
    #[error("{name} = {value} is out of range: {expected}")]
    InvalidParameter {
        /// Parameter name as it appears in a muscle TOML.
        name: &'static str,
        /// The offending value (SI).
        value: f64,
        /// What would be valid.
        expected: String,
    },
    /// A braid angle the geometry cannot take.
    #[error(
        "braid angle {angle_deg:.2}° is outside the reachable range {min_deg:.2}°..{max_deg:.2}°"
    )]
    AngleOutOfRange {
        /// Requested angle, degrees.
        angle_deg: f64,
        /// Smallest reachable angle, degrees.
        min_deg: f64,
        /// Largest reachable angle, degrees.
        max_deg: f64,
    },
    /// A muscle length the braid cannot reach.
    #[error(
        "length {length_cm:.2} cm is outside the reachable range {min_cm:.2}..{max_cm:.2} cm for this braid"
    )]
    LengthOutOfRange {
        /// Requested overall length, cm.
        length_cm: f64,
        /// Shortest reachable length, cm.
        min_cm: f64,
        /// Longest reachable length, cm.
        max_cm: f64,
    },
    /// A negative or non-finite pressure.
    #[error("pressure {0} Pa (gauge) must be finite and not negative")]
    InvalidPressure(f64),
    /// A numerical method failed to converge (an internal error, not bad input).
    #[error("{0}")]
    Numerical(String),
}

/// Check that a value is finite and strictly positive.
#[inline]
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ModelError::InvalidParameter {
            name,
            value,
            expected: "a finite value > 0".into(),
        })
    }
}

/// Check that a value lies in `[lo, hi]`.
#[inline]
pub(crate) fn in_range(
    name: &'static str,
    value: f64,
    lo: f64,
    hi: f64,
) -> Result<f64, ModelError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ModelError::InvalidParameter {
            name,
            value,
            expected: format!("a value in [{lo}, {hi}]"),
        })
    }
}

#[inline]
pub(crate) fn check_pressure(p: GaugePressure) -> Result<f64, ModelError> {
    if p.0.is_finite() && p.0 >= 0.0 {
        Ok(p.0)
    } else {
        Err(ModelError::InvalidPressure(p.0))
    }
}

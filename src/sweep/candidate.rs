//! One evaluated design and what it misses.

use serde::{Deserialize, Serialize};

/// How far a candidate falls short of each requirement and limit (0 where it meets it). SI.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Misses {
    /// Force below the requirement, N.
    pub force_n: f64,
    /// Stroke below the requirement, m.
    pub stroke_m: f64,
    /// Stiffness outside the tolerance band, N/m.
    pub stiffness_n_per_m: f64,
    /// Pressure above the limit, Pa.
    pub pressure_pa: f64,
    /// Length above the limit, m.
    pub length_m: f64,
    /// Diameter above the limit, m.
    pub diameter_m: f64,
}

impl Misses {
    /// The shortfalls in the order of [`MISS_KINDS`](super::MISS_KINDS), SI.
    pub fn values(&self) -> [f64; 6] {
        [
            self.force_n,
            self.stroke_m,
            self.stiffness_n_per_m,
            self.pressure_pa,
            self.length_m,
            self.diameter_m,
        ]
    }
}

/// An evaluated candidate muscle. Lengths m, forces N, pressures gauge Pa, volumes m³ of free air
/// (at atmospheric pressure). `None` where a quantity does not apply to the mode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    /// Position in the grid (cells × pressures); the final tie-break of every ordering.
    pub index: u64,
    /// Original braid diameter D_o, m.
    pub d_o_m: f64,
    /// Fibre turns n.
    pub turns: f64,
    /// Operating gauge pressure (the charge pressure in isometric mode), Pa.
    pub pressure_pa: f64,
    /// End-fixture ratio d / D_o.
    pub fixture_ratio: f64,
    /// End-fixture diameter d, m.
    pub end_diameter_m: f64,
    /// Length at rest (the charge length in isometric mode), m.
    pub rest_length_m: f64,
    /// Length at the end of the stroke, m.
    pub contracted_length_m: Option<f64>,
    /// Isometric operating length at which the requirement is met (or best approached), m.
    pub operating_length_m: Option<f64>,
    /// Stroke, m (concentric).
    pub stroke_m: Option<f64>,
    /// The force the criterion judges, N.
    pub force_n: f64,
    /// Smallest force over the stroke or operating range, N.
    pub force_min_n: Option<f64>,
    /// Largest force over the stroke or operating range, N.
    pub force_max_n: Option<f64>,
    /// The judged force on the pessimistic side of the prediction band at the spec's
    /// confidence, N (`None` without `[requirement] confidence`); judged instead of `force_n`.
    #[serde(default)]
    pub force_lo_n: Option<f64>,
    /// The stroke on the pessimistic side of the band, m (concentric with confidence; judged
    /// instead of `stroke_m`).
    #[serde(default)]
    pub stroke_lo_m: Option<f64>,
    /// Stiffness at the operating length, N/m (isometric).
    pub stiffness_n_per_m: Option<f64>,
    /// Gauge pressure at the operating length, Pa (isometric; rises as the sealed muscle is stretched).
    pub operating_pressure_pa: Option<f64>,
    /// Largest diameter the muscle takes, m.
    pub max_diameter_m: f64,
    /// Free air per stroke (concentric) or to charge the muscle (isometric), m³.
    pub air_m3: f64,
    /// Relative margin over the requirements: min(force, stroke or stiffness margins).
    pub margin: f64,
    /// Relative force margin (F − F_req)/F_req.
    pub force_margin: f64,
    /// What it misses.
    pub misses: Misses,
    /// Largest relative shortfall over all requirements and limits (0 when feasible).
    pub shortfall: f64,
    /// Ranking score (lower ranks first).
    pub score: f64,
    /// Simulated peak contraction velocity on the spec's valve, m/s (with a speed requirement).
    #[serde(default)]
    pub sim_velocity_m_s: Option<f64>,
    /// Simulated time to complete the required stroke, s (`None` if it never does).
    #[serde(default)]
    pub sim_stroke_time_s: Option<f64>,
}

impl Candidate {
    /// True when it meets every requirement and limit.
    pub fn feasible(&self) -> bool {
        self.shortfall == 0.0
    }

    /// True when every quantity the requirements judge (force, force range, stroke, stiffness,
    /// lengths, diameter, air) is a finite number. A model that returns NaN or ±∞ for a design
    /// gives no answer about it, so such a candidate is never feasible.
    pub fn judged_finite(&self) -> bool {
        let opt = |x: Option<f64>| x.is_none_or(f64::is_finite);
        [
            self.force_n,
            self.rest_length_m,
            self.max_diameter_m,
            self.air_m3,
        ]
        .iter()
        .all(|x| x.is_finite())
            && [
                self.contracted_length_m,
                self.operating_length_m,
                self.stroke_m,
                self.force_min_n,
                self.force_max_n,
                self.stiffness_n_per_m,
                self.operating_pressure_pa,
            ]
            .into_iter()
            .all(opt)
    }
}

//! The validity envelope: the ranges of the states a model was validated on, and the check of
//! a state against them. The ranges come from measured rows
//! ([`crate::validate::envelope`] builds them from the built-in thesis tables); this file is the
//! data and the check, pure.

use super::Muscle;
use super::geometry;

/// One variable's validated range [lo, hi], in SI (the ratios dimensionless, θ in rad).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Range {
    /// Smallest value of the rows.
    pub lo: f64,
    /// Largest value of the rows.
    pub hi: f64,
}

/// The validated ranges of the five variables.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Envelope {
    /// Contraction ratio L / L_y.
    pub contraction_ratio: Range,
    /// Gauge pressure, Pa.
    pub pressure_pa: Range,
    /// Middle braid angle, rad.
    pub braid_angle_rad: Range,
    /// Braid diameter as made D_o, m.
    pub d_o_m: Range,
    /// End-fixture ratio d / D_o.
    pub fixture_ratio: Range,
}

/// A muscle state to check: the muscle, its overall length (m) and gauge pressure (Pa).
#[derive(Clone, Copy, Debug)]
pub struct State<'a> {
    /// The muscle.
    pub muscle: &'a Muscle,
    /// Overall length, m.
    pub length_m: f64,
    /// Gauge pressure, Pa.
    pub pressure_pa: f64,
}

impl Range {
    /// The range of the finite values of `xs` (empty: lo = ∞, hi = −∞, which nothing is inside).
    pub fn of(xs: impl Iterator<Item = f64>) -> Range {
        xs.filter(|x| x.is_finite()).fold(
            Range {
                lo: f64::INFINITY,
                hi: f64::NEG_INFINITY,
            },
            |r, x| Range {
                lo: r.lo.min(x),
                hi: r.hi.max(x),
            },
        )
    }
}

impl Envelope {
    /// `None` when `s` lies inside every range; otherwise each variable that is out, with its
    /// value, the range and how far outside, joined by "; ".
    pub fn check(&self, s: State) -> Option<String> {
        let m = s.muscle;
        let d_o = m.braid.original_diameter_m();
        let c = s.length_m / m.braid.fibre_length_m;
        let theta = geometry::frustum_angle_at_length(m, s.length_m).ok();
        let mut out: Vec<String> = Vec::new();
        let mut test = |name: &str, x: f64, r: Range, scale: f64, unit: &str, digits: usize| {
            // Round-off of the geometry (D_o from D_90 sin θ_o) is not outside: 10⁻⁹ of the
            // range's size, as the design's requirement checks allow.
            let tol = 1e-9 * r.lo.abs().max(r.hi.abs());
            let (edge, by) = if x < r.lo - tol {
                (r.lo, x - r.lo)
            } else if x > r.hi + tol {
                (r.hi, x - r.hi)
            } else {
                return;
            };
            out.push(format!(
                "{name} {:.digits$}{unit} outside {:.digits$}…{:.digits$}{unit} ({:+.digits$}{unit}, {:+.0} %)",
                x * scale,
                r.lo * scale,
                r.hi * scale,
                by * scale,
                100.0 * by / edge.abs()
            ));
        };
        test("L/L_y", c, self.contraction_ratio, 1.0, "", 3);
        test("pressure", s.pressure_pa, self.pressure_pa, 1e-3, " kPa", 0);
        if let Some(t) = theta {
            test(
                "braid angle",
                t,
                self.braid_angle_rad,
                180.0 / std::f64::consts::PI,
                "°",
                1,
            );
        }
        test("D_o", d_o, self.d_o_m, 100.0, " cm", 2);
        test(
            "d/D_o",
            m.end_diameter_m / d_o,
            self.fixture_ratio,
            1.0,
            "",
            2,
        );
        (!out.is_empty()).then(|| out.join("; "))
    }
}

//! Prediction bands: how far the truth may lie from a model's answer.
//!
//! A model's discrepancy (what it misses of a real muscle) is not one number: the force-based
//! model is within a few percent of the isometric rows near rest and off by a third near free
//! contraction. It is described here as a heteroscedastic normal error whose spread depends on
//! the state,
//!
//! r ~ N(0, σ(c)²), ln σ(c) = a + b (c − c̄),
//!
//! where c = L / L_y is the contraction ratio (4-2: c = cos θ for the cylinder) and r the residual
//! in the unit the error is described in: ln(F_measured / F_model) for a force (an error
//! proportional to the force), s_measured − s_model in cm for a contraction. a and b are the
//! maximum-likelihood estimates on a set of residuals (Newton's
//! method on the two-parameter log-likelihood ℓ = Σ −ln σ(c_i) − r_i² / (2 σ(c_i)²), which is
//! concave in (a, b)); c̄ is the residuals' mean state, which makes a and b nearly uncorrelated.
//! Outside the states the residuals covered, σ is held at its value at the nearer edge: the law
//! is not extrapolated (a prediction there is outside the validated envelope).
//!
//! A band at level γ (0.9 for 90 %) is r ∈ ±z σ(c), z = Φ⁻¹((1 + γ) / 2), the standard normal
//! quantile ([`normal_quantile`], Wichura's AS 241). Combined with a parameter uncertainty
//! (the delta method on a calibration's covariance, variance v_p of r) the spread is
//! √(σ(c)² + v_p).
//!
//! Where the residuals come from (leave-one-prototype-out, so that a band is judged on muscles it
//! did not see) is the validation's business ([`crate::validate::band`]); this file is the law.

use super::ModelError;

/// The fitted spread law ln σ(c) = a + b (c − c̄) over the states [c_min, c_max].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Discrepancy {
    /// a: ln σ at the mean state c̄ (σ in the residual's unit).
    pub log_sigma: f64,
    /// b: d ln σ / dc.
    pub slope: f64,
    /// c̄: the residuals' mean contraction ratio.
    pub mean_state: f64,
    /// The smallest contraction ratio of the residuals.
    pub min_state: f64,
    /// The largest contraction ratio of the residuals.
    pub max_state: f64,
    /// How many residuals it was fitted to.
    pub rows: usize,
}

impl Discrepancy {
    /// The maximum-likelihood law of `points`, each (contraction ratio c, residual r). At least
    /// three points with two distinct states and a residual that is not zero are needed.
    pub fn fit(points: &[(f64, f64)]) -> Result<Discrepancy, ModelError> {
        let n = points.len();
        let finite = points.iter().all(|(c, r)| c.is_finite() && r.is_finite());
        let (cmin, cmax) = points
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &(c, _)| {
                (lo.min(c), hi.max(c))
            });
        let ss: f64 = points.iter().map(|(_, r)| r * r).sum();
        if n < 3 || !finite || cmax <= cmin || ss <= 0.0 {
            return Err(ModelError::InvalidParameter {
                name: "band residuals",
                value: n as f64,
                expected: "at least 3 finite residuals at 2 or more states, not all zero".into(),
            });
        }
        let cbar = points.iter().map(|(c, _)| c).sum::<f64>() / n as f64;
        let (mut a, mut b) = (0.5 * (ss / n as f64).ln(), 0.0);
        for _ in 0..100 {
            // ℓ = Σ −(a + b x) − w/2 with w = r² e^{−2(a + b x)}: gradient Σ (w − 1)(1, x),
            // Hessian −2 Σ w (1, x)(1, x)ᵀ.
            let (mut g0, mut g1, mut h00, mut h01, mut h11) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for &(c, r) in points {
                let x = c - cbar;
                let w = r * r * (-2.0 * (a + b * x)).exp();
                g0 += w - 1.0;
                g1 += (w - 1.0) * x;
                h00 += 2.0 * w;
                h01 += 2.0 * w * x;
                h11 += 2.0 * w * x * x;
            }
            let det = h00 * h11 - h01 * h01;
            if !(det.is_finite() && det > 0.0) {
                break;
            }
            let da = (h11 * g0 - h01 * g1) / det;
            let db = (h00 * g1 - h01 * g0) / det;
            a += da;
            b += db;
            if da.abs() + db.abs() < 1e-13 {
                break;
            }
        }
        if !(a.is_finite() && b.is_finite()) {
            return Err(ModelError::InvalidParameter {
                name: "band residuals",
                value: n as f64,
                expected: "residuals whose spread a log-linear law in the state can describe"
                    .into(),
            });
        }
        Ok(Discrepancy {
            log_sigma: a,
            slope: b,
            mean_state: cbar,
            min_state: cmin,
            max_state: cmax,
            rows: n,
        })
    }

    /// σ(c) in the residual's unit, held at the edge value outside [c_min, c_max].
    pub fn sigma(&self, state: f64) -> f64 {
        let c = state.clamp(self.min_state, self.max_state);
        (self.log_sigma + self.slope * (c - self.mean_state)).exp()
    }

    /// The half-width z σ(c) of the band at `level` (a fraction, 0 < level < 1), with an extra
    /// variance `parameter_variance` of the residual (0 for a muscle nothing was fitted to).
    pub fn half_width(&self, state: f64, level: f64, parameter_variance: f64) -> f64 {
        let s = self.sigma(state);
        normal_quantile(0.5 * (1.0 + level)) * (s * s + parameter_variance.max(0.0)).sqrt()
    }
}

/// Check a band level: a fraction strictly between 0 and 1 (`"90 %"` is 0.9).
pub fn check_level(level: f64) -> Result<f64, ModelError> {
    if level.is_finite() && level > 0.0 && level < 1.0 {
        Ok(level)
    } else {
        Err(ModelError::InvalidParameter {
            name: "band level",
            value: level,
            expected: "a level between 0 % and 100 %, e.g. \"90 %\"".into(),
        })
    }
}

/// The standard normal quantile Φ⁻¹(p) for 0 < p < 1: Wichura's algorithm AS 241 (PPND16,
/// Applied Statistics 37(3), 1988), relative accuracy about 1e-16.
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return f64::NAN;
    }
    let q = p - 0.5;
    if q.abs() <= 0.425 {
        let r = 0.180625 - q * q;
        return q * poly(&A, r) / poly(&B, r);
    }
    let r = if q < 0.0 { p } else { 1.0 - p };
    let r = (-r.ln()).sqrt();
    let x = if r <= 5.0 {
        let r = r - 1.6;
        poly(&C, r) / poly(&D, r)
    } else {
        let r = r - 5.0;
        poly(&E, r) / poly(&F, r)
    };
    if q < 0.0 { -x } else { x }
}

fn poly(c: &[f64; 8], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

const A: [f64; 8] = [
    3.387_132_872_796_366_5,
    133.141_667_891_784_38,
    1_971.590_950_306_551_3,
    13_731.693_765_509_46,
    45_921.953_931_549_87,
    67_265.770_927_008_7,
    33_430.575_583_588_13,
    2_509.080_928_730_122_7,
];
const B: [f64; 8] = [
    1.0,
    42.313_330_701_600_91,
    687.187_007_492_057_9,
    5_394.196_021_424_751,
    21_213.794_301_586_597,
    39_307.895_800_092_71,
    28_729.085_735_721_943,
    5_226.495_278_852_545,
];
const C: [f64; 8] = [
    1.423_437_110_749_683_5,
    4.630_337_846_156_546,
    5.769_497_221_460_691,
    3.647_848_324_763_204_5,
    1.270_458_252_452_368_4,
    0.241_780_725_177_450_6,
    0.022_723_844_989_269_184,
    7.745_450_142_783_414e-4,
];
const D: [f64; 8] = [
    1.0,
    2.053_191_626_637_759,
    1.676_384_830_183_803_8,
    0.689_767_334_985_1,
    0.148_103_976_427_480_08,
    0.015_198_666_563_616_457,
    5.475_938_084_995_345e-4,
    1.050_750_071_644_416_9e-9,
];
const E: [f64; 8] = [
    6.657_904_643_501_103,
    5.463_784_911_164_114,
    1.784_826_539_917_291_3,
    0.296_560_571_828_504_87,
    0.026_532_189_526_576_124,
    0.001_242_660_947_388_078_4,
    2.711_555_568_743_487_6e-5,
    2.010_334_399_292_288e-7,
];
const F: [f64; 8] = [
    1.0,
    0.599_832_206_555_888,
    0.136_929_880_922_735_8,
    0.014_875_361_290_850_615,
    7.868_691_311_456_133e-4,
    1.846_318_317_510_054_8e-5,
    1.421_511_758_316_446e-7,
    2.044_263_103_389_939_7e-15,
];

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Tabulated quantiles (Abramowitz & Stegun, Table 26.5).
    #[test]
    fn normal_quantiles() {
        assert_relative_eq!(normal_quantile(0.5), 0.0);
        assert_relative_eq!(
            normal_quantile(0.95),
            1.644_853_626_951_472_2,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            normal_quantile(0.975),
            1.959_963_984_540_054,
            epsilon = 1e-14
        );
        assert_relative_eq!(
            normal_quantile(0.005),
            -2.575_829_303_548_901,
            epsilon = 1e-13
        );
        assert_relative_eq!(
            normal_quantile(1e-10),
            -6.361_340_902_404_056,
            epsilon = 1e-12
        );
        assert!(normal_quantile(0.0).is_nan() && normal_quantile(1.0).is_nan());
    }

    /// Residuals of constant spread fit b = 0 and σ = their RMS (the ML estimate of a normal's
    /// spread with known mean 0).
    #[test]
    fn constant_spread_is_the_rms() {
        let pts = [(0.7, 0.1), (0.8, -0.1), (0.9, 0.1), (0.75, -0.1)];
        let d = Discrepancy::fit(&pts).unwrap();
        assert_relative_eq!(d.slope, 0.0, epsilon = 1e-9);
        assert_relative_eq!(d.sigma(0.8), 0.1, epsilon = 1e-12);
    }

    /// Residuals whose spread is e^{a + b x} exactly recover (a, b) when |r| = σ at every point
    /// (the likelihood's stationary point is then w_i = 1 for all i).
    #[test]
    fn a_known_log_linear_spread_is_recovered() {
        let (a, b) = (-2.0, -4.0);
        let cs = [0.70, 0.74, 0.78, 0.82, 0.86, 0.90];
        let cbar = cs.iter().sum::<f64>() / cs.len() as f64;
        let pts: Vec<(f64, f64)> = cs
            .iter()
            .enumerate()
            .map(|(i, &c)| {
                let s = (a + b * (c - cbar)).exp();
                (c, if i % 2 == 0 { s } else { -s })
            })
            .collect();
        let d = Discrepancy::fit(&pts).unwrap();
        assert_relative_eq!(d.log_sigma, a, epsilon = 1e-10);
        assert_relative_eq!(d.slope, b, epsilon = 1e-9);
        // Held at the edges, not extrapolated.
        assert_relative_eq!(d.sigma(0.5), d.sigma(0.70));
        // 90 %: z = 1.6449 times σ.
        assert_relative_eq!(
            d.half_width(0.8, 0.9, 0.0),
            1.644_853_626_951_472_2 * d.sigma(0.8),
            epsilon = 1e-12
        );
    }

    #[test]
    fn too_few_or_degenerate_residuals_are_refused() {
        assert!(Discrepancy::fit(&[(0.8, 0.1), (0.9, 0.1)]).is_err());
        assert!(Discrepancy::fit(&[(0.8, 0.1), (0.8, 0.2), (0.8, 0.3)]).is_err());
        assert!(Discrepancy::fit(&[(0.7, 0.0), (0.8, 0.0), (0.9, 0.0)]).is_err());
        assert!(check_level(1.0).is_err() && check_level(0.9).is_ok());
    }
}

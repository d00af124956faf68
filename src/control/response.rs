//! The closed loop of a plant G = N/D and a PID G_c (9-4) in unity feedback on the error, as in
//! Fig. 9-5: its poles (roots of Δ = s D + N (K_d s² + K_p s + K_i)), its dominant pole and the
//! damping ratio and natural frequency that pole stands for, and its step response
//! T(s) = N (K_d s² + K_p s + K_i) / Δ(s) (figures read the way a step response is read:
//! 10–90 % rise time, peak overshoot over the final value, 2 % settling time).
//!
//! The step response is integrated in the controllable canonical form of T by the classical
//! Runge–Kutta method with a step of 1/50 of the fastest pole's time constant over ten times
//! the 2 % settling time of the slowest pole, 4 / |Re p| (at most [`MAX_STEPS`] steps). Why apart:
//! the design (`pid`) is checked by evaluating the loop it returns here, with no shared code
//! path beyond the characteristic polynomial.

use super::pid::{Pid, characteristic};
use super::poly::{self, Complex};
use super::tf::Plant;

/// Most integration steps of a step response (a count).
pub const MAX_STEPS: usize = 400_000;

/// The closed loop's poles and the dominant pole's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct Loop {
    /// Every closed-loop pole, sorted by real part, 1/s.
    pub poles: Vec<Complex>,
    /// The pole nearest the imaginary axis (of a complex pair, the one with Im > 0), 1/s.
    pub dominant: Complex,
    /// Its damping ratio −Re p / |p| (1 for a real pole).
    pub zeta: f64,
    /// Its natural frequency |p|, rad/s.
    pub wn: f64,
    /// Every pole has Re p < 0.
    pub stable: bool,
    /// min over the other poles of Re p / Re p_dominant (dimensionless).
    pub separation: f64,
}

/// The closed loop of `g` with `c`.
pub fn closed_loop(g: &Plant, c: &Pid) -> Loop {
    let poles = poly::roots(&characteristic(g, c)).unwrap_or_default();
    let dominant = poles
        .iter()
        .copied()
        .max_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)))
        .unwrap_or(Complex::real(f64::NAN));
    let others = super::pid::other_poles(&poles, dominant);
    let others: Vec<Complex> = if dominant.im == 0.0 {
        // A real dominant pole is not a pair: only it is removed.
        let mut v = poles.clone();
        if let Some(i) = v.iter().position(|p| *p == dominant) {
            v.remove(i);
        }
        v
    } else {
        others
    };
    Loop {
        stable: poles.iter().all(|p| p.re < 0.0),
        zeta: if dominant.im == 0.0 {
            1.0
        } else {
            -dominant.re / dominant.abs()
        },
        wn: dominant.abs(),
        separation: others
            .iter()
            .map(|p| p.re / dominant.re)
            .fold(f64::INFINITY, f64::min),
        dominant,
        poles,
    }
}

/// Figures of a unit step response of the linear closed loop.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StepFigures {
    /// Final value T(0) (1 with integral action).
    pub final_value: f64,
    /// 10–90 % rise time, s (`None` if never reached).
    pub rise_time_s: Option<f64>,
    /// Peak over the final value, % (0 when the response never exceeds it).
    pub overshoot_pct: f64,
    /// Time of the peak, s (read at the integration steps: within 1/50 of the fastest pole's
    /// time constant).
    pub peak_time_s: f64,
    /// Last time outside ±2 % of the final value, s (`None` if still outside at the end).
    pub settling_time_s: Option<f64>,
    /// Length of the response computed, s.
    pub horizon_s: f64,
}

/// The step response of the closed loop of `g` and `c` (unstable loops: `None`).
pub fn step(g: &Plant, c: &Pid) -> Option<StepFigures> {
    let lp = closed_loop(g, c);
    if !lp.stable || lp.poles.is_empty() {
        return None;
    }
    let t = Canonical::new(
        &characteristic(g, c),
        &poly::trim(&poly::mul(&g.num, &c.numerator())),
    );
    let fastest = lp.poles.iter().map(|p| p.abs()).fold(0.0, f64::max);
    let slowest = lp.poles.iter().map(|p| -p.re).fold(f64::INFINITY, f64::min);
    let horizon = 10.0 * 4.0 / slowest;
    let mut h = 0.02 / fastest;
    if horizon / h > MAX_STEPS as f64 {
        h = horizon / MAX_STEPS as f64;
    }
    let n = (horizon / h).ceil() as usize;
    let mut x = vec![0.0; t.a.len() - 1];
    let mut read = Reading::new(t.final_value, h, t.output(&x));
    for k in 1..=n {
        t.rk4(&mut x, h);
        read.sample(k as f64 * h, t.output(&x));
    }
    Some(read.figures(n as f64 * h))
}

/// T(s) = b(s)/a(s) in controllable canonical form: states x_1 … x_m with x_i' = x_{i+1},
/// x_m' = u − Σ a_(m+1−i) x_i, output y = d u + Σ c_i x_i with the strictly proper remainder.
struct Canonical {
    /// Denominator divided by its leading coefficient, highest power first.
    a: Vec<f64>,
    /// Output coefficients c_1 … c_m of the strictly proper part.
    c: Vec<f64>,
    /// Direct feedthrough d.
    d: f64,
    /// T(0), the unit step's final value.
    final_value: f64,
}

impl Canonical {
    /// From the denominator `den` and numerator `num`, highest power first, deg num ≤ deg den.
    fn new(den: &[f64], num: &[f64]) -> Canonical {
        let m = den.len() - 1;
        let lead = den[0];
        let a: Vec<f64> = den.iter().map(|x| x / lead).collect();
        let mut bp = vec![0.0; m + 1];
        for (i, v) in num.iter().enumerate() {
            bp[m + 1 - num.len() + i] = v / lead;
        }
        let d = bp[0];
        let c = (1..=m).map(|i| bp[i] - d * a[i]).collect();
        let final_value =
            poly::eval(num, Complex::real(0.0)).re / poly::eval(&a, Complex::real(0.0)).re / lead;
        Canonical {
            a,
            c,
            d,
            final_value,
        }
    }

    /// dx/dt under a unit step input.
    fn derivative(&self, x: &[f64]) -> Vec<f64> {
        let m = x.len();
        let mut dx = vec![0.0; m];
        dx[..m - 1].copy_from_slice(&x[1..m]);
        dx[m - 1] = 1.0 - (0..m).map(|i| self.a[m - i] * x[i]).sum::<f64>();
        dx
    }

    /// The output; with x_1 the lowest derivative, y = Σ c_(m−i) x_(i+1) + d.
    fn output(&self, x: &[f64]) -> f64 {
        let m = x.len();
        self.d + (0..m).map(|i| self.c[m - 1 - i] * x[i]).sum::<f64>()
    }

    /// One classical Runge–Kutta step of length `h` s.
    fn rk4(&self, x: &mut [f64], h: f64) {
        let k1 = self.derivative(x);
        let x2: Vec<f64> = x.iter().zip(&k1).map(|(a, b)| a + 0.5 * h * b).collect();
        let k2 = self.derivative(&x2);
        let x3: Vec<f64> = x.iter().zip(&k2).map(|(a, b)| a + 0.5 * h * b).collect();
        let k3 = self.derivative(&x3);
        let x4: Vec<f64> = x.iter().zip(&k3).map(|(a, b)| a + h * b).collect();
        let k4 = self.derivative(&x4);
        for i in 0..x.len() {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

/// Reads a step response sample by sample: the peak, the 10 % and 90 % crossings and the last
/// entry into the ±2 % band, each crossing placed by linear interpolation between samples.
struct Reading {
    final_value: f64,
    h: f64,
    peak: f64,
    peak_t: f64,
    t10: Option<f64>,
    t90: Option<f64>,
    last_out: Option<f64>,
    y_prev: f64,
}

impl Reading {
    /// A reading of a response with final value `final_value`, sampled every `h` s, that starts
    /// at `y0`.
    fn new(final_value: f64, h: f64, y0: f64) -> Reading {
        Reading {
            final_value,
            h,
            peak: y0,
            peak_t: 0.0,
            t10: None,
            t90: None,
            last_out: Some(0.0),
            y_prev: y0,
        }
    }

    /// The instant in (t − h, t] at which the response, linear between steps, crosses `level`.
    fn cross(&self, t: f64, y1: f64, level: f64) -> f64 {
        let y0 = self.y_prev;
        if y1 == y0 {
            t
        } else {
            t - self.h * ((y1 - level) / (y1 - y0)).clamp(0.0, 1.0)
        }
    }

    /// The response is `y` at time `t` s.
    fn sample(&mut self, t: f64, y: f64) {
        let fv = self.final_value;
        let sg = fv.signum();
        let band = 0.02 * fv.abs();
        if (y - self.peak) * sg > 0.0 {
            self.peak = y;
            self.peak_t = t;
        }
        if self.t10.is_none() && y * sg >= 0.1 * fv.abs() {
            self.t10 = Some(self.cross(t, y, 0.1 * fv));
        }
        if self.t90.is_none() && y * sg >= 0.9 * fv.abs() {
            self.t90 = Some(self.cross(t, y, 0.9 * fv));
        }
        if (y - fv).abs() > band {
            self.last_out = None;
        } else if self.last_out.is_none() {
            let edge = if self.y_prev > fv {
                fv + band
            } else {
                fv - band
            };
            self.last_out = Some(self.cross(t, y, edge));
        }
        self.y_prev = y;
    }

    /// The figures of the response read over `horizon_s` s.
    fn figures(&self, horizon_s: f64) -> StepFigures {
        let fv = self.final_value;
        StepFigures {
            final_value: fv,
            rise_time_s: self.t10.zip(self.t90).map(|(a, b)| b - a),
            overshoot_pct: ((self.peak - fv) / fv * 100.0).max(0.0),
            peak_time_s: self.peak_t,
            settling_time_s: self.last_out,
            horizon_s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn integral_action_gives_unit_final_value() {
        // G = 1/(s+1)³ under pure integral action: four closed-loop poles, stable for a small
        // K_i, and the step response ends at T(0) = 1.
        let g = Plant::parse("1/(s^3+3s^2+3s+1)").unwrap();
        let c = Pid {
            kp: 0.0,
            ki: 0.1,
            kd: 0.0,
        };
        let lp = closed_loop(&g, &c);
        assert_eq!(lp.poles.len(), 4);
        assert!(lp.stable);
        let s = step(&g, &c).unwrap();
        assert_relative_eq!(s.final_value, 1.0, epsilon = 1e-12);
    }

    #[test]
    fn designed_loop_meets_zeta_and_wn() {
        // The design's loop evaluated here: the dominant pole, ζ and ω_n as asked.
        let g = Plant::parse("14998.601/(s^2+1.499s+0.5)").unwrap();
        let d = super::super::pid::design(&g, 0.9, 0.6).unwrap();
        let lp = closed_loop(&g, &d.pid);
        assert_relative_eq!(lp.zeta, 0.9, max_relative = 1e-6);
        assert_relative_eq!(lp.wn, 0.6, max_relative = 1e-6);
        assert_relative_eq!(lp.separation, 5.0, max_relative = 1e-6);
        let s = step(&g, &d.pid).unwrap();
        assert_relative_eq!(s.final_value, 1.0, epsilon = 1e-9);
        assert!(s.settling_time_s.is_some());
    }

    #[test]
    fn first_order_step_is_exact() {
        // G = 1/(s+1), PI with K_p = 1, K_i = 1 cancels the pole: T = 1/(s+1)·(s+1)/s … closed
        // loop Δ = s(s+1) + (s+1) = (s+1)²; T = (s+1)/(s+1)² = 1/(s+1): rise 10–90 % = ln 9,
        // 2 % settling = ln 50, no overshoot.
        let g = Plant::parse("1/(s+1)").unwrap();
        let c = Pid {
            kp: 1.0,
            ki: 1.0,
            kd: 0.0,
        };
        let s = step(&g, &c).unwrap();
        assert_relative_eq!(s.rise_time_s.unwrap(), 9f64.ln(), max_relative = 1e-3);
        assert_relative_eq!(s.settling_time_s.unwrap(), 50f64.ln(), max_relative = 1e-3);
        assert!(s.overshoot_pct < 1e-6);
    }

    #[test]
    fn a_pure_second_order_loop_has_the_textbook_figures() {
        // G = 1/(s + 2ζω) under K_i = ω² alone: T = ω² / (s² + 2ζω s + ω²), whose overshoot is
        // exp(−πζ/√(1−ζ²)) and whose peak is at π / (ω √(1−ζ²)).
        for (zeta, wn) in [(0.5, 0.6), (0.9, 0.6), (0.7, 2.0)] {
            let g = Plant::new(&[1.0], &[1.0, 2.0 * zeta * wn]).unwrap();
            let c = Pid {
                kp: 0.0,
                ki: wn * wn,
                kd: 0.0,
            };
            let lp = closed_loop(&g, &c);
            assert_relative_eq!(lp.zeta, zeta, max_relative = 1e-9);
            assert_relative_eq!(lp.wn, wn, max_relative = 1e-9);
            let s = step(&g, &c).unwrap();
            let wd = wn * (1.0 - zeta * zeta).sqrt();
            let over = 100.0 * (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
            assert_relative_eq!(s.overshoot_pct, over, max_relative = 1e-4);
            // The peak is read at the integration steps, 1/50 of the fastest time constant.
            let h = 0.02 / wn;
            let tp = std::f64::consts::PI / wd;
            assert!((s.peak_time_s - tp).abs() <= h, "{} vs {tp}", s.peak_time_s);
            // The 2 % settling time is near 4/(ζω_n) (9-1), which bounds the envelope.
            let ts = s.settling_time_s.unwrap();
            assert!(
                ts < 4.0 / (zeta * wn) * 1.1 && ts > 2.0 / (zeta * wn),
                "{ts}"
            );
        }
    }
}

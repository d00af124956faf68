//! An adaptive Dormand–Prince 5(4) integrator with error control.
//!
//! Why our own: the muscle model is a small system (ten states, six of them running totals)
//! integrated in short pieces between events (valve phase changes, stick/slip transitions, hard
//! stops), with output at fixed sample times. Dormand–Prince 5(4) with the standard PI-free step
//! controller is the classic choice for non-stiff problems (it is MATLAB's ode45, which the thesis
//! used through Simulink); writing it takes fifty lines and keeps the step, the tolerance and the
//! event handling in our hands, with no allocation per step.
//!
//! The one stiff part of the model, the pressure behind an open valve once it has caught up with
//! the far side (the orifice law's slope is infinite at equal pressures) or behind a very large
//! valve, is not integrated here: [`dynamics`](super::dynamics) switches it to a held pressure
//! (see its module notes), so that the explicit steps stay sized by the motion. Callers bound the
//! work by counting steps: [`integrate`] reports how many it took and stops when `accept` says so.

/// Tolerances and step limits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance per state (same units as the state).
    pub atol: f64,
    /// Largest step, s.
    pub max_step: f64,
}

// Dormand–Prince coefficients.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// One attempted step of size `h` from (t, y): returns the 5th-order solution and the scaled
/// error norm (≤ 1 means accept).
pub fn dp_step<const N: usize, F: FnMut(f64, &[f64; N]) -> [f64; N]>(
    f: &mut F,
    t: f64,
    y: &[f64; N],
    h: f64,
    tol: &Tolerances,
) -> ([f64; N], f64) {
    let mut k = [[0.0; N]; 7];
    k[0] = f(t, y);
    for s in 1..7 {
        let mut ys = *y;
        for (j, kj) in k.iter().enumerate().take(s) {
            let a = A[s][j];
            if a != 0.0 {
                for i in 0..N {
                    ys[i] += h * a * kj[i];
                }
            }
        }
        k[s] = f(t + C[s] * h, &ys);
    }
    let mut y5 = *y;
    let mut err = 0.0f64;
    for i in 0..N {
        let mut d5 = 0.0;
        let mut d4 = 0.0;
        for s in 0..7 {
            d5 += B5[s] * k[s][i];
            d4 += B4[s] * k[s][i];
        }
        y5[i] += h * d5;
        let scale = tol.atol + tol.rtol * y[i].abs().max(y5[i].abs());
        err = err.max((h * (d5 - d4) / scale).abs());
    }
    (y5, err)
}

/// Integrate from `t0` to `t1` with adaptive steps, calling `accept(t, &y)` after each accepted
/// step; `accept` may return `false` to stop early (an event, or a step budget spent). `h` is the
/// initial step guess (s) and is updated to the last step size. Returns the final (t, y) and the
/// number of accepted steps. It also stops, short of `t1`, when the step would fall below
/// 10⁻¹⁴ s: a caller must compare the returned t with `t1`.
pub fn integrate<const N: usize, F, G>(
    mut f: F,
    t0: f64,
    y0: [f64; N],
    t1: f64,
    h: &mut f64,
    tol: &Tolerances,
    mut accept: G,
) -> (f64, [f64; N], usize)
where
    F: FnMut(f64, &[f64; N]) -> [f64; N],
    G: FnMut(f64, &[f64; N]) -> bool,
{
    let mut t = t0;
    let mut y = y0;
    let mut steps = 0;
    while t < t1 {
        let step = h.min(tol.max_step).min(t1 - t).max(1e-12);
        let (y_new, err) = dp_step(&mut f, t, &y, step, tol);
        let finite = y_new.iter().all(|v| v.is_finite()) && err.is_finite();
        if finite && err <= 1.0 {
            t += step;
            y = y_new;
            steps += 1;
            let grow = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            *h = step * grow;
            if !accept(t, &y) {
                break;
            }
        } else {
            let shrink = if finite {
                (0.9 * err.powf(-0.25)).clamp(0.1, 0.5)
            } else {
                0.1
            };
            *h = step * shrink;
            if *h < 1e-14 {
                break;
            }
        }
    }
    (t, y, steps)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn harmonic_oscillator_to_tolerance() {
        let tol = Tolerances {
            rtol: 1e-9,
            atol: 1e-12,
            max_step: 1.0,
        };
        let mut h = 1e-3;
        let (t, y, steps) = integrate(
            |_, y: &[f64; 2]| [y[1], -y[0]],
            0.0,
            [1.0, 0.0],
            10.0,
            &mut h,
            &tol,
            |_, _| true,
        );
        assert_relative_eq!(t, 10.0, epsilon = 1e-12);
        assert_relative_eq!(y[0], 10f64.cos(), epsilon = 1e-7);
        assert_relative_eq!(y[1], -10f64.sin(), epsilon = 1e-7);
        assert!(steps < 2000, "{steps}");
    }

    #[test]
    fn exponential_decay() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-12,
            max_step: 10.0,
        };
        let mut h = 1e-2;
        let (_, y, _) = integrate(
            |_, y: &[f64; 1]| [-2.0 * y[0]],
            0.0,
            [1.0],
            3.0,
            &mut h,
            &tol,
            |_, _| true,
        );
        assert_relative_eq!(y[0], (-6.0f64).exp(), max_relative = 1e-6);
    }
}

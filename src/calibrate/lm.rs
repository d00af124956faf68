//! Levenberg–Marquardt with box bounds, for a handful of parameters.
//!
//! Minimises ½‖r(x)‖² for residuals r that come from the physics model. Each iteration solves
//!
//! [J; √λ D] δ = [−r; 0]   (D = diag‖J_:,i‖, Marquardt's scaling)
//!
//! by QR on faer ([`linalg::lstsq`](super::linalg::lstsq)) and projects x + δ onto the bounds.
//! Why this and not something cleverer:
//!
//! - the problems are small (≤ 8 parameters, tens to hundreds of rows) and smooth except for the
//!   max(F, 0) of a slack muscle, where LM's trust-region behaviour (λ grows when a step fails)
//!   is what copes with the kink;
//! - the bounds are physical (friction in 0…1, positive thicknesses, geometry that can still be
//!   built): projection keeps every trial inside them, and any trial the model cannot evaluate
//!   (a length the braid no longer reaches, an invalid muscle) is treated like a step that raised
//!   the cost, so λ grows and the step shrinks back into the valid region. A log/logit transform
//!   would also keep x inside, but distorts the standard errors, which are wanted in SI;
//! - the Jacobian is by central differences with a step relative to each parameter's scale
//!   (h = 10⁻⁵ · scale: the model's root finds are converged to about 10⁻¹³, so the rounding part
//!   of the error is ~10⁻⁸ and the truncation part ~10⁻¹⁰), one-sided next to a bound or where
//!   one side cannot be evaluated.
//!
//! Variables are scaled internally by `scale` so that every parameter is of order one.
//!
//! ## Bounds: an active set, not projection alone
//! Projecting the full Gauss–Newton step onto the box is not a descent method when parameters
//! are correlated: with friction pressed against its lower bound and the bladder stiffness free,
//! the step wants friction below zero *and* moves the stiffness to compensate; the projection
//! removes the first part and keeps the compensation, which then raises the cost, λ grows until
//! the loop gives up, and the fit stops away from the optimum on the bound (issue 9 #3: a
//! two-parameter fit ending at 19.1 N RMS where friction alone reached 16.2 N). So each
//! iteration first freezes every parameter that sits on a bound with the gradient pushing it
//! outward (at the lower bound with ∂cost/∂x > 0, at the upper with ∂cost/∂x < 0): its step
//! is zero and the others take the Gauss–Newton step of the reduced problem, which is a descent
//! direction. The gradient test uses the same projected gradient, so a point where only the
//! frozen parameters would like to move counts as converged (the bound-constrained optimality
//! condition).

use super::linalg;

/// A bounded least-squares problem. `residuals` returns `None` where the model cannot be
/// evaluated.
pub(crate) struct Problem<'a> {
    /// Lower bounds (SI).
    pub lower: Vec<f64>,
    /// Upper bounds (SI).
    pub upper: Vec<f64>,
    /// Typical magnitude of each parameter (SI), > 0.
    pub scale: Vec<f64>,
    /// r(x).
    pub residuals: &'a dyn Fn(&[f64]) -> Option<Vec<f64>>,
}

/// The outcome of [`solve`].
pub(crate) struct Solution {
    /// Parameters at the minimum (SI).
    pub x: Vec<f64>,
    /// Residuals there.
    pub r: Vec<f64>,
    /// Jacobian there, row-major m × p, in SI units of the parameters.
    pub jacobian: Vec<Vec<f64>>,
    /// Iterations taken.
    pub iterations: usize,
    /// Whether a convergence test was met (otherwise the iteration limit was hit).
    pub converged: bool,
    /// Parameters whose Jacobian column could not be evaluated on either side.
    pub blind: Vec<usize>,
}

fn cost(r: &[f64]) -> f64 {
    r.iter().map(|v| v * v).sum()
}

impl Problem<'_> {
    fn project(&self, x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate() {
            *v = v.clamp(self.lower[i], self.upper[i]);
        }
    }

    /// Central-difference Jacobian at x (r0 = r(x)); returns it and the blind columns.
    fn jacobian(&self, x: &[f64], r0: &[f64]) -> (Vec<Vec<f64>>, Vec<usize>) {
        let m = r0.len();
        let p = x.len();
        let mut jac = vec![vec![0.0; p]; m];
        let mut blind = Vec::new();
        for i in 0..p {
            let h = 1e-5 * self.scale[i];
            let eval = |dx: f64| {
                let mut xt = x.to_vec();
                xt[i] += dx;
                if xt[i] < self.lower[i] || xt[i] > self.upper[i] {
                    return None;
                }
                (self.residuals)(&xt)
            };
            let plus = eval(h);
            let minus = eval(-h);
            let col: Option<Vec<f64>> = match (plus, minus) {
                (Some(a), Some(b)) => {
                    Some(a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * h)).collect())
                }
                (Some(a), None) => Some(a.iter().zip(r0).map(|(a, b)| (a - b) / h).collect()),
                (None, Some(b)) => Some(r0.iter().zip(&b).map(|(a, b)| (a - b) / h).collect()),
                (None, None) => None,
            };
            match col {
                Some(c) => {
                    for (row, v) in jac.iter_mut().zip(c) {
                        row[i] = v;
                    }
                }
                None => blind.push(i),
            }
        }
        (jac, blind)
    }
}

/// Minimise ‖r(x)‖² from `x0` (projected onto the bounds). Errors if r(x0) cannot be evaluated.
pub(crate) fn solve(pb: &Problem<'_>, x0: &[f64], max_iterations: usize) -> Option<Solution> {
    let mut x = x0.to_vec();
    pb.project(&mut x);
    let mut r = (pb.residuals)(&x)?;
    let mut c = cost(&r);
    let mut lambda: f64 = 1e-3;
    let mut iterations = 0;
    let mut converged = false;
    let (mut jac, mut blind) = pb.jacobian(&x, &r);
    while iterations < max_iterations {
        iterations += 1;
        if c == 0.0 {
            converged = true;
            break;
        }
        let Some(sys) = Reduced::at(pb, &jac, &x, &r, c) else {
            converged = true; // nothing moves the residuals, or the projected gradient vanishes
            break;
        };
        match sys.damped_step(pb, &x, &r, c, &mut lambda) {
            Step::Accepted {
                x: xt,
                r: rt,
                small,
            } => {
                x = xt;
                r = rt;
                c = cost(&r);
                (jac, blind) = pb.jacobian(&x, &r);
                if small {
                    converged = true;
                    break;
                }
            }
            Step::Small | Step::Failed => {
                converged = true;
                break;
            }
        }
    }
    Some(Solution {
        x,
        r,
        jacobian: jac,
        iterations,
        converged,
        blind,
    })
}

/// One iteration's linear system: the scaled Jacobian with the frozen columns zeroed, the
/// damping diagonal, and which parameters a bound holds.
struct Reduced {
    js: Vec<Vec<f64>>,
    diag: Vec<f64>,
    frozen: Vec<bool>,
}

/// What the damped step of one iteration did.
enum Step {
    /// A trial lowered the cost; `small` when the gain or the step was negligible.
    Accepted {
        x: Vec<f64>,
        r: Vec<f64>,
        small: bool,
    },
    /// The projected step was too small to try.
    Small,
    /// λ grew past its limit without a trial lowering the cost.
    Failed,
}

impl Reduced {
    /// The system at `x` with residuals `r` and cost `c`; `None` when the iteration has
    /// converged: no column moves the residuals, or the projected gradient test passes.
    fn at(pb: &Problem<'_>, jac: &[Vec<f64>], x: &[f64], r: &[f64], c: f64) -> Option<Reduced> {
        let p = x.len();
        // Scaled Jacobian: columns in units of each parameter's scale.
        let js: Vec<Vec<f64>> = jac
            .iter()
            .map(|row| row.iter().zip(&pb.scale).map(|(v, s)| v * s).collect())
            .collect();
        let norms: Vec<f64> = (0..p)
            .map(|i| js.iter().map(|row| row[i] * row[i]).sum::<f64>().sqrt())
            .collect();
        let nmax = norms.iter().cloned().fold(0.0, f64::max);
        if nmax == 0.0 {
            return None;
        }
        // Gradient (scaled) Jᵀr, and the parameters a bound holds (see the module documentation).
        let grad: Vec<f64> = (0..p)
            .map(|i| js.iter().zip(r).map(|(row, ri)| row[i] * ri).sum::<f64>())
            .collect();
        let frozen: Vec<bool> = (0..p)
            .map(|i| {
                (x[i] <= pb.lower[i] && grad[i] > 0.0) || (x[i] >= pb.upper[i] && grad[i] < 0.0)
            })
            .collect();
        // Gradient test on the projected gradient: ‖Jᵀr‖∞ over the free parameters relative to
        // ‖J‖‖r‖.
        let gmax = grad
            .iter()
            .zip(&frozen)
            .filter(|(_, f)| !**f)
            .map(|(g, _)| g.abs())
            .fold(0.0, f64::max);
        if gmax <= 1e-12 * nmax * c.sqrt() {
            return None;
        }
        // The reduced problem: frozen columns are zero, so their damping row alone sets δ_i = 0.
        let js = js
            .iter()
            .map(|row| {
                row.iter()
                    .zip(&frozen)
                    .map(|(v, f)| if *f { 0.0 } else { *v })
                    .collect()
            })
            .collect();
        let diag = norms.iter().map(|n| n.max(1e-9 * nmax)).collect();
        Some(Reduced { js, diag, frozen })
    }

    /// Solve [J; √λ D] δ = [−r; 0], project x + δ onto the bounds and try it, growing λ until a
    /// trial lowers the cost `c` (then λ shrinks).
    fn damped_step(
        &self,
        pb: &Problem<'_>,
        x: &[f64],
        r: &[f64],
        c: f64,
        lambda: &mut f64,
    ) -> Step {
        let p = x.len();
        while *lambda < 1e12 {
            let sl = lambda.sqrt();
            let mut a = self.js.clone();
            for (i, d) in self.diag.iter().enumerate() {
                let mut row = vec![0.0; p];
                row[i] = sl * d;
                a.push(row);
            }
            let mut b: Vec<f64> = r.iter().map(|v| -v).collect();
            b.extend(std::iter::repeat_n(0.0, p));
            let Some(mut delta) = linalg::lstsq(&a, p, &b) else {
                *lambda *= 10.0;
                continue;
            };
            for (d, f) in delta.iter_mut().zip(&self.frozen) {
                if *f {
                    *d = 0.0;
                }
            }
            let mut xt: Vec<f64> = x
                .iter()
                .zip(&delta)
                .zip(&pb.scale)
                .map(|((xi, di), s)| xi + di * s)
                .collect();
            pb.project(&mut xt);
            let step: f64 = xt
                .iter()
                .zip(x)
                .zip(&pb.scale)
                .map(|((a, b), s)| ((a - b) / s).abs())
                .fold(0.0, f64::max);
            if step < 1e-12 {
                return Step::Small;
            }
            match (pb.residuals)(&xt) {
                Some(rt) if rt.len() == r.len() && cost(&rt) < c => {
                    let rel = (c - cost(&rt)) / c;
                    *lambda = (*lambda / 10.0).max(1e-12);
                    return Step::Accepted {
                        x: xt,
                        r: rt,
                        small: rel < 1e-14 || step < 1e-10,
                    };
                }
                _ => *lambda *= 10.0,
            }
        }
        Step::Failed
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_an_exponential_and_respects_bounds() {
        // r_i = a exp(−b t_i) − y_i with a = 2, b = 0.7.
        let t: Vec<f64> = (0..20).map(|i| i as f64 * 0.25).collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 * (-0.7 * t).exp()).collect();
        let f = |x: &[f64]| -> Option<Vec<f64>> {
            Some(
                t.iter()
                    .zip(&y)
                    .map(|(t, y)| x[0] * (-x[1] * t).exp() - y)
                    .collect(),
            )
        };
        let pb = Problem {
            lower: vec![0.0, 0.0],
            upper: vec![10.0, 10.0],
            scale: vec![1.0, 1.0],
            residuals: &f,
        };
        let s = solve(&pb, &[1.0, 0.1], 200).unwrap();
        assert!(s.converged);
        assert!(
            (s.x[0] - 2.0).abs() < 1e-8 && (s.x[1] - 0.7).abs() < 1e-8,
            "{:?}",
            s.x
        );
        // With b capped at 0.5 the fit stops on the bound.
        let pb = Problem {
            upper: vec![10.0, 0.5],
            ..pb
        };
        let s = solve(&pb, &[1.0, 0.1], 200).unwrap();
        assert_eq!(s.x[1], 0.5);
    }

    #[test]
    fn a_bound_on_one_of_two_correlated_parameters_does_not_stall_the_other() {
        // Linear r = x₀ a + x₁ c − y with nearly parallel columns; the free optimum (−1, 2) lies
        // outside x₀ ≥ 0, so the optimum is x₀ = 0, x₁ = (c·y)/(c·c). Projecting the full
        // Gauss–Newton step keeps x₁'s compensation for the x₀ it cannot take and stalls.
        let c: Vec<f64> = (0..8).map(|i| 1.0 + 0.05 * i as f64).collect();
        let y: Vec<f64> = c.iter().map(|c| -1.0 + 2.0 * c).collect();
        let f = |x: &[f64]| -> Option<Vec<f64>> {
            Some(c.iter().zip(&y).map(|(c, y)| x[0] + x[1] * c - y).collect())
        };
        let pb = Problem {
            lower: vec![0.0, 0.0],
            upper: vec![10.0, 10.0],
            scale: vec![1.0, 1.0],
            residuals: &f,
        };
        let best = c.iter().zip(&y).map(|(c, y)| c * y).sum::<f64>()
            / c.iter().map(|c| c * c).sum::<f64>();
        for start in [[0.5, 0.5], [3.0, 0.1], [0.0, 5.0]] {
            let s = solve(&pb, &start, 200).unwrap();
            assert!(s.converged, "{start:?}");
            assert_eq!(s.x[0], 0.0, "{start:?}: {:?}", s.x);
            assert!(
                (s.x[1] - best).abs() < 1e-9,
                "{start:?}: {:?} vs {best}",
                s.x
            );
        }
    }
}

//! Nested starts over every subset of the fitted parameters (see the module documentation of
//! [`calibrate`](super)): what makes a fit of more parameters never worse than one of fewer.

use super::{Group, MAX_ITERATIONS, Param, lm, predict_all};

/// Largest number of parameters fitted at once: every [`Param`] once.
pub(super) const MAX_PARAMS: usize = Param::ALL.len();

/// `params` in the canonical order of [`Param::ALL`] (the declaration order, which `Ord`
/// follows), repeats removed.
pub(super) fn canonical(params: &[Param]) -> Vec<Param> {
    let mut out = params.to_vec();
    out.sort_unstable();
    out.dedup();
    out
}

/// The outcome of [`fit_nested`].
pub(super) struct NestedFit {
    /// The best run of the full set.
    pub(super) sol: lm::Solution,
    /// The nested subset the best run started from (empty: the plain start).
    pub(super) started_from: Vec<Param>,
    /// LM runs made.
    pub(super) runs: usize,
}

/// The best fit of one subset in [`fit_nested`]: its values in the subset's order, its cost
/// ‖r‖² (N²) and the solution.
pub(super) struct SubsetFit {
    x: Vec<f64>,
    cost: f64,
    sol: lm::Solution,
    started_from: Vec<Param>,
}

/// Fit `params` (canonical order) so that the result is never worse than the fit of any subset
/// of them (see the module documentation): every subset, smallest first, is fitted by
/// Levenberg–Marquardt from the plain start `x0` and from the best fit of its subsets one
/// parameter smaller (that parameter back at its start value), and keeps the better run. LM never
/// raises the cost of its start, so by induction each subset's cost is at most that of every
/// subset nested in it. A subset's fit depends only on the subset, so a separate calibration of
/// a subset gives exactly the fit found here. `None` if the plain start cannot be evaluated.
pub(super) fn fit_nested(
    groups: &[Group],
    params: &[Param],
    measured: &[f64],
    x0: &[f64],
    (lower, upper, scale): (&[f64], &[f64], &[f64]),
) -> Option<NestedFit> {
    let k = params.len();
    debug_assert!((1..=MAX_PARAMS).contains(&k));
    let m = measured.len();
    let members = |mask: usize| -> Vec<usize> { (0..k).filter(|i| mask >> i & 1 == 1).collect() };
    let cost = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
    let mut fits: Vec<Option<SubsetFit>> = (0..1usize << k).map(|_| None).collect();
    let mut runs = 0;
    // Masks by size, then by value: subsets before the sets that contain them.
    let mut masks: Vec<usize> = (1..1usize << k).collect();
    masks.sort_by_key(|&mask| (mask.count_ones(), mask));
    for mask in masks {
        let idx = members(mask);
        let sub: Vec<Param> = idx.iter().map(|&i| params[i]).collect();
        let pick = |v: &[f64]| -> Vec<f64> { idx.iter().map(|&i| v[i]).collect() };
        let residuals_fn = |x: &[f64]| -> Option<Vec<f64>> {
            let f = predict_all(groups, &sub, x, m).ok()?;
            Some(f.iter().zip(measured).map(|(f, y)| f - y).collect())
        };
        let problem = lm::Problem {
            lower: pick(lower),
            upper: pick(upper),
            scale: pick(scale),
            residuals: &residuals_fn,
        };
        // The best nested fit one parameter smaller, embedded (first in mask order on ties).
        let mut nested: Option<(f64, Vec<f64>, Vec<Param>)> = None;
        for &drop in &idx {
            let Some(f) = &fits[mask & !(1 << drop)] else {
                continue;
            };
            if nested.as_ref().is_none_or(|(c, _, _)| f.cost < *c) {
                let inner = members(mask & !(1 << drop));
                let x: Vec<f64> = idx
                    .iter()
                    .map(|&i| inner.iter().position(|&j| j == i).map_or(x0[i], |p| f.x[p]))
                    .collect();
                let from = inner.iter().map(|&i| params[i]).collect();
                nested = Some((f.cost, x, from));
            }
        }
        let mut best: Option<SubsetFit> = None;
        let starts = nested
            .map(|(_, x, from)| (x, from))
            .into_iter()
            .chain(std::iter::once((pick(x0), Vec::new())));
        for (start, from) in starts {
            runs += 1;
            let Some(sol) = lm::solve(&problem, &start, MAX_ITERATIONS) else {
                continue;
            };
            let c = cost(&sol.r);
            if best.as_ref().is_none_or(|b| c < b.cost) {
                best = Some(SubsetFit {
                    x: sol.x.clone(),
                    cost: c,
                    sol,
                    started_from: from,
                });
            }
        }
        fits[mask] = best;
    }
    let full = fits.pop().flatten()?;
    Some(NestedFit {
        sol: full.sol,
        started_from: full.started_from,
        runs,
    })
}

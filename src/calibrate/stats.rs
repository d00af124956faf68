//! The statistics of a fit: standard errors and correlations from the Jacobian at the solution,
//! and the residuals per length, which show where a calibrated muscle is wrong (a parameter set
//! that fits on average can still miss the short lengths).

use super::{
    CONDITION_LIMIT, CORRELATION_LIMIT, LengthFit, Param, Residual, linalg, lm, nrms, rms,
};

/// Standard errors, correlations and the condition number from the Jacobian at the solution.
pub(super) struct Statistics {
    pub(super) std_error: Vec<Option<f64>>,
    pub(super) correlation: Vec<Vec<f64>>,
    pub(super) condition_number: Option<f64>,
}

/// cov = s² (JᵀJ)⁻¹ with s² = RSS / (m − p), computed on the column-normalised J (whose Gram
/// matrix has a unit diagonal, so its condition number measures the parameters' dependence and
/// not their units). Columns that are zero (a parameter no row depends on) are left out.
pub(super) fn statistics(
    sol: &lm::Solution,
    params: &[Param],
    warnings: &mut Vec<String>,
) -> Statistics {
    let np = params.len();
    let m = sol.r.len();
    let rss: f64 = sol.r.iter().map(|r| r * r).sum();
    let s2 = rss / (m - np) as f64;
    let (norms, active) = active_columns(sol, params, warnings);
    let jn: Vec<Vec<f64>> = sol
        .jacobian
        .iter()
        .map(|row| active.iter().map(|&i| row[i] / norms[i]).collect())
        .collect();
    let gram = linalg::gram(&jn, active.len());
    let cond = linalg::condition_number(&gram);
    let condition_number = (cond.is_finite() && !active.is_empty()).then_some(cond);
    let mut std_error = vec![None; np];
    let mut correlation = vec![vec![0.0; np]; np];
    for (i, row) in correlation.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    match linalg::spd_inverse(&gram) {
        Some(inv) => {
            for (a, &i) in active.iter().enumerate() {
                let var = s2 * inv[a][a] / (norms[i] * norms[i]);
                std_error[i] = (var.is_finite() && var >= 0.0).then(|| var.sqrt());
                for (b, &j) in active.iter().enumerate() {
                    let c = inv[a][b] / (inv[a][a] * inv[b][b]).sqrt();
                    correlation[i][j] = if c.is_finite() { c.clamp(-1.0, 1.0) } else { 0.0 };
                }
            }
        }
        None if !active.is_empty() => warnings.push(
            "JᵀJ is singular: the parameters cannot be told apart on this data (no standard errors)"
                .to_string(),
        ),
        None => {}
    }
    dependence_warnings(params, &correlation, condition_number, warnings);
    Statistics {
        std_error,
        correlation,
        condition_number,
    }
}

/// The Jacobian's column norms, and the columns a row's prediction depends on (the others, and
/// those the solver held blind, get a warning and no statistics).
fn active_columns(
    sol: &lm::Solution,
    params: &[Param],
    warnings: &mut Vec<String>,
) -> (Vec<f64>, Vec<usize>) {
    let np = params.len();
    let norms: Vec<f64> = (0..np)
        .map(|i| {
            sol.jacobian
                .iter()
                .map(|row| row[i] * row[i])
                .sum::<f64>()
                .sqrt()
        })
        .collect();
    let nmax = norms.iter().cloned().fold(0.0, f64::max);
    let active: Vec<usize> = (0..np)
        .filter(|&i| norms[i] > 1e-12 * nmax && norms[i] > 0.0 && !sol.blind.contains(&i))
        .collect();
    for (i, p) in params.iter().enumerate() {
        if !active.contains(&i) {
            warnings.push(format!(
                "{p} is not identifiable: no row's prediction depends on it here"
            ));
        }
    }
    (norms, active)
}

/// Warnings for a near-singular JᵀJ and for every pair of parameters the data cannot tell apart.
fn dependence_warnings(
    params: &[Param],
    correlation: &[Vec<f64>],
    condition_number: Option<f64>,
    warnings: &mut Vec<String>,
) {
    let np = params.len();
    if let Some(c) = condition_number
        && c > CONDITION_LIMIT
    {
        warnings.push(format!(
            "JᵀJ is near-singular (condition number {c:.3e} > {CONDITION_LIMIT:.0e}): \
             some combination of the parameters is not determined by this data"
        ));
    }
    for i in 0..np {
        for j in i + 1..np {
            let c = correlation[i][j];
            if c.abs() > CORRELATION_LIMIT {
                warnings.push(format!(
                    "{} and {} are correlated (r = {c:.4}): the data cannot tell them apart; \
                     fit one of them, or add rows at other lengths and pressures",
                    params[i], params[j]
                ));
            }
        }
    }
}

/// Residual RMS and NRMS per (prototype, length), in order of first appearance.
pub(super) fn per_length(residuals: &[Residual]) -> Vec<LengthFit> {
    let mut out: Vec<LengthFit> = Vec::new();
    let mut members: Vec<Vec<usize>> = Vec::new();
    for (i, r) in residuals.iter().enumerate() {
        match out
            .iter()
            .position(|l| l.prototype == r.prototype && l.length_m == r.length_m)
        {
            Some(j) => members[j].push(i),
            None => {
                out.push(LengthFit {
                    prototype: r.prototype.clone(),
                    length_m: r.length_m,
                    rows: 0,
                    rms_n: 0.0,
                    nrms_pct: None,
                });
                members.push(vec![i]);
            }
        }
    }
    for (l, idx) in out.iter_mut().zip(&members) {
        l.rows = idx.len();
        l.rms_n = rms(idx
            .iter()
            .map(|&i| residuals[i].predicted_n - residuals[i].measured_n));
        let meas: Vec<f64> = idx.iter().map(|&i| residuals[i].measured_n).collect();
        l.nrms_pct = nrms(l.rms_n, &meas);
    }
    out
}

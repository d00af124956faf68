//! The few dense linear-algebra operations the calibration needs, on faer.
//!
//! - least squares by Householder QR (`Mat::qr().solve_lstsq`): the Levenberg–Marquardt step
//!   solves the augmented system [J; √λ D] δ = [−r; 0] this way, which avoids forming JᵀJ and so
//!   keeps the condition number of J rather than its square;
//! - the inverse of a symmetric positive definite matrix by Cholesky (LLᵀ), for the covariance
//!   s² (JᵀJ)⁻¹ and the ARX (ΦᵀΦ)⁻¹ of thesis (8-6);
//! - the eigenvalues of a symmetric matrix, for its condition number;
//! - the eigenvalues of a general matrix, for the roots of a polynomial (its companion matrix):
//!   the poles of an identified ARX model and of its transfer function.
//!
//! Matrices cross this module's boundary as row-major `Vec<Vec<f64>>` so that the rest of the
//! calibration stays plain Rust.

use faer::linalg::solvers::DenseSolveCore;
use faer::prelude::*;
use faer::{Mat, Side};

fn to_mat(rows: &[Vec<f64>], ncols: usize) -> Mat<f64> {
    Mat::from_fn(rows.len(), ncols, |i, j| rows[i][j])
}

/// Least-squares solution x of A x ≈ b (A: m × n with m ≥ n, row-major), by QR.
/// `None` if the solution is not finite (A rank deficient).
pub(crate) fn lstsq(a: &[Vec<f64>], ncols: usize, b: &[f64]) -> Option<Vec<f64>> {
    let am = to_mat(a, ncols);
    let bm = Mat::from_fn(b.len(), 1, |i, _| b[i]);
    let x = am.qr().solve_lstsq(&bm);
    let out: Vec<f64> = (0..ncols).map(|i| x[(i, 0)]).collect();
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// AᵀA of a row-major m × n matrix.
pub(crate) fn gram(a: &[Vec<f64>], ncols: usize) -> Vec<Vec<f64>> {
    let am = to_mat(a, ncols);
    let g = am.transpose() * &am;
    (0..ncols)
        .map(|i| (0..ncols).map(|j| g[(i, j)]).collect())
        .collect()
}

/// Inverse of a symmetric positive definite matrix by Cholesky; `None` if it is not (numerically)
/// positive definite.
pub(crate) fn spd_inverse(s: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = s.len();
    if n == 0 {
        return Some(Vec::new());
    }
    let m = to_mat(s, n);
    let llt = m.llt(Side::Lower).ok()?;
    let inv = llt.inverse();
    let out: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| 0.5 * (inv[(i, j)] + inv[(j, i)])).collect())
        .collect();
    out.iter().flatten().all(|v| v.is_finite()).then_some(out)
}

/// Eigenvalues of a symmetric matrix, ascending.
pub(crate) fn symmetric_eigenvalues(s: &[Vec<f64>]) -> Option<Vec<f64>> {
    let n = s.len();
    if n == 0 {
        return Some(Vec::new());
    }
    let m = to_mat(s, n);
    let ev = m.self_adjoint_eigenvalues(Side::Lower).ok()?;
    ev.iter().all(|v| v.is_finite()).then_some(ev)
}

/// Eigenvalues (re, im) of a general square matrix, in faer's order; `None` if the
/// decomposition fails or gives a value that is not finite.
pub(crate) fn eigenvalues(a: &[Vec<f64>]) -> Option<Vec<(f64, f64)>> {
    let n = a.len();
    if n == 0 {
        return Some(Vec::new());
    }
    let m = to_mat(a, n);
    let ev = m.eigenvalues().ok()?;
    let out: Vec<(f64, f64)> = ev.iter().map(|c| (c.re, c.im)).collect();
    out.iter()
        .all(|(r, i)| r.is_finite() && i.is_finite())
        .then_some(out)
}

/// Roots (re, im) of the monic polynomial z^n + c₁ z^(n−1) + … + c_n, given c₁ … c_n, as the
/// eigenvalues of its companion matrix; `None` if a coefficient is not finite.
pub(crate) fn monic_roots(c: &[f64]) -> Option<Vec<(f64, f64)>> {
    if !c.iter().all(|v| v.is_finite()) {
        return None;
    }
    let n = c.len();
    let comp: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == 0 {
                        -c[j]
                    } else if j + 1 == i {
                        1.0
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    eigenvalues(&comp)
}

/// Condition number λ_max / λ_min of a symmetric positive semi-definite matrix (∞ if singular).
pub(crate) fn condition_number(s: &[Vec<f64>]) -> f64 {
    match symmetric_eigenvalues(s) {
        Some(ev) if !ev.is_empty() => {
            let lo = ev[0];
            let hi = ev[ev.len() - 1];
            if lo > 0.0 { hi / lo } else { f64::INFINITY }
        }
        Some(_) => 1.0,
        None => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lstsq_solves_an_overdetermined_line_fit() {
        // y = 2 + 3x exactly.
        let a: Vec<Vec<f64>> = (0..5).map(|i| vec![1.0, i as f64]).collect();
        let b: Vec<f64> = (0..5).map(|i| 2.0 + 3.0 * i as f64).collect();
        let x = lstsq(&a, 2, &b).unwrap();
        assert!(
            (x[0] - 2.0).abs() < 1e-12 && (x[1] - 3.0).abs() < 1e-12,
            "{x:?}"
        );
    }

    #[test]
    fn spd_inverse_and_condition() {
        let s = vec![vec![4.0, 1.0], vec![1.0, 3.0]];
        let inv = spd_inverse(&s).unwrap();
        // det = 11: inverse [3 −1; −1 4]/11.
        assert!((inv[0][0] - 3.0 / 11.0).abs() < 1e-14);
        assert!((inv[0][1] + 1.0 / 11.0).abs() < 1e-14);
        let c = condition_number(&s);
        let (l1, l2) = ((7.0 - 5f64.sqrt()) / 2.0, (7.0 + 5f64.sqrt()) / 2.0);
        assert!((c - l2 / l1).abs() < 1e-12, "{c}");
        assert!(spd_inverse(&[vec![1.0, 1.0], vec![1.0, 1.0]]).is_none());
    }

    #[test]
    fn roots_of_a_monic_polynomial() {
        // (z − 2)(z + 0.5) = z² − 1.5 z − 1; z² + 1 has ±i.
        let mut r = monic_roots(&[-1.5, -1.0]).unwrap();
        r.sort_by(|a, b| a.0.total_cmp(&b.0));
        assert!(
            (r[0].0 + 0.5).abs() < 1e-12 && r[0].1.abs() < 1e-12,
            "{r:?}"
        );
        assert!(
            (r[1].0 - 2.0).abs() < 1e-12 && r[1].1.abs() < 1e-12,
            "{r:?}"
        );
        let r = monic_roots(&[0.0, 1.0]).unwrap();
        assert!(
            r.iter()
                .all(|(re, im)| re.abs() < 1e-12 && (im.abs() - 1.0).abs() < 1e-12)
        );
        assert_eq!(monic_roots(&[]).unwrap(), vec![]);
        assert!(monic_roots(&[f64::NAN, 1.0]).is_none());
    }
}

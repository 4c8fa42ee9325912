//! Routh-Hurwitz and Lienard-Chipart for characteristic polynomials
//! `lambda^n + a_1 lambda^{n-1} + ... + a_n`, and the Hurwitz-determinant
//! Hopf criterion of Hu et al. 2020, Theorems 1-3 and eq. (20) (after Liu,
//! "Criterion of Hopf bifurcations without using eigenvalues", 1994).

use nalgebra::DMatrix;

/// `a = [a_1, ..., a_n]` from monic coefficients in ascending order
/// (`c[0] + c[1] lambda + ... + c[n] lambda^n`, as [`crate::analysis::spectrum::char_poly`] returns).
pub fn from_ascending(c: &[f64]) -> Vec<f64> {
    let n = c.len() - 1;
    (1..=n).map(|k| c[n - k] / c[n]).collect()
}

/// The Hurwitz matrix, `H_ij = a_{2i - j}` (1-based, `a_0 = 1`).
pub fn hurwitz_matrix(a: &[f64]) -> DMatrix<f64> {
    let n = a.len();
    let coef = |k: i64| -> f64 {
        if k == 0 {
            1.0
        } else if k >= 1 && (k as usize) <= n {
            a[k as usize - 1]
        } else {
            0.0
        }
    };
    DMatrix::from_fn(n, n, |i, j| coef(2 * (i as i64 + 1) - (j as i64 + 1)))
}

/// Leading principal minors `Delta_1 .. Delta_n`.
pub fn determinants(a: &[f64]) -> Vec<f64> {
    let h = hurwitz_matrix(a);
    (1..=a.len()).map(|k| h.view((0, 0), (k, k)).determinant()).collect()
}

/// All roots in the open left half-plane (Lienard-Chipart: every a_i > 0
/// and Delta_{n-1}, Delta_{n-3}, ... > 0).
pub fn stable(a: &[f64]) -> bool {
    let n = a.len();
    let d = determinants(a);
    a.iter().all(|&v| v > 0.0) && (1..n).rev().step_by(2).all(|k| d[k - 1] > 0.0)
}

/// `omega^2 = a_n Delta_{n-3} / Delta_{n-2}` (eq. (20)), the square of the
/// frequency of the imaginary pair when `Delta_{n-1} = 0` (`Delta_0 = 1`).
pub fn hopf_omega2(a: &[f64]) -> f64 {
    let n = a.len();
    let d = determinants(a);
    let dk = |k: usize| if k == 0 { 1.0 } else { d[k - 1] };
    a[n - 1] * dk(n - 3) / dk(n - 2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_with_known_roots() {
        // (l + 1)(l^2 + 4) = l^3 + l^2 + 4 l + 4: roots -1, +-2i; Delta_2 = a1 a2 - a3 = 0
        let a = [1.0, 4.0, 4.0];
        let d = determinants(&a);
        assert_eq!(d[0], 1.0);
        assert!(d[1].abs() < 1e-12);
        assert!((hopf_omega2(&a) - 4.0).abs() < 1e-12);
        // (l + 1)^3: stable
        assert!(stable(&[3.0, 3.0, 1.0]));
        assert!(!stable(&[1.0, 1.0, 4.0]));
    }
}

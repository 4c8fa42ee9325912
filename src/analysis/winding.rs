//! How many characteristic roots lie to the right of a vertical line, by the
//! argument principle: the winding of `det Delta(c + i omega)` along the line
//! (Mikhailov's criterion, extended to retarded delay equations; Stépán,
//! *Retarded Dynamical Systems: Stability and Characteristic Functions*,
//! Longman 1989, ch. 2).
//!
//! The count is exact, not a discretisation: it needs only evaluations of
//! the `n x n` characteristic matrix, so it confirms (or refutes) that a set
//! of roots followed by Newton is complete to the right of `c`, at a small
//! fraction of the cost of a collocation eigenvalue problem.
//!
//! The contour is the segment `Re lambda = c`, `|Im lambda| <= R`, closed by
//! the half circle of radius `R` about `c` to its right. Every root with
//! `Re lambda >= c` satisfies `|lambda| <= ||D^-1 M(lambda) D||_inf <= B` for
//! `M(lambda) = A_0 + sum_k A_k exp(-lambda tau_k)`, any positive diagonal
//! `D`, and the Collatz-Wielandt bound `B = max_i (S v)_i / v_i` of
//! `S = |A_0| + sum_k |A_k| exp(-c tau_k)` (elementwise) with `v = diag D`.
//! With `R = 8 n (B + |c|) + |c|`, `det Delta = (lambda - c)^n (lambda / (lambda
//! - c))^n det(I - M / lambda)` turns by `n pi` along the half circle, to
//! within `4 n asin(1 / (8 n)) < pi / 4`. Conjugate symmetry (the matrices
//! are real) halves the segment: the count is
//! `n / 2 - (arg change of det Delta(c + i omega), omega: 0 -> R) / pi`.

use std::f64::consts::PI;

use crate::analysis::spectrum::Linearization;
use crate::dynamics::model::C64;

/// Why a count could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum CountFailure {
    /// A root lies on (or within rounding of) the line, at `c + i omega`.
    OnLine { omega: f64 },
    /// More than the allowed evaluations of the characteristic matrix.
    Budget { evaluations: usize },
    /// The winding did not come out an integer (it should; rounding).
    NotInteger { estimate: f64 },
}

/// A count of roots to the right of a line, with its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Count {
    /// Roots with `Re lambda > c`, with multiplicity (a conjugate pair is 2).
    pub roots: usize,
    /// Evaluations of the characteristic matrix the walk took.
    pub evaluations: usize,
    /// The radius `R` of the contour, rad/s.
    pub radius: f64,
    /// Where `|det Delta(c + i omega)|` has a local minimum along the walk,
    /// rad/s: near a root close to the line (a start for Newton on it).
    pub dips: Vec<f64>,
}

/// The Collatz-Wielandt bound `B` on `|lambda|` for the roots with
/// `Re lambda >= c` (module docs): `v` from a power iteration on `S` made
/// positive; the bound holds for any positive `v`, the iteration makes it
/// close to the spectral radius of `S`.
pub fn root_bound(lin: &Linearization, c: f64) -> f64 {
    disc_bound(lin, c, 0.0, &[])
}

/// The bound `|lambda - s| <= B_s` for the roots with `Re lambda >= c`
/// about a real centre `s`: for such a root and its eigenvector `x`,
/// `(lambda - s) x = (A_0 - s I) x + sum_k A_k exp(-lambda tau_k) x`, so
/// `|lambda - s| |x| <= S_s |x|` elementwise with
/// `S_s = |A_0 - s I| + sum_k |A_k| exp(-c tau_k)`, and `|lambda - s|` is at
/// most `max_i (S_s v)_i / v_i` for every positive `v` (Collatz-Wielandt).
/// `B_s` is the least of that over `v` from a power iteration on `S_s` and
/// over `hints` (made positive): a power iteration on an imprimitive `S_s`
/// (a chain of lags closed by one loop is cyclic) does not converge, where
/// the moduli of an eigenvector of a root near the line are close to the
/// Perron vector. Every candidate gives a valid bound; the hints only make
/// it tighter. [`root_bound`] is `s = 0` without hints.
pub fn disc_bound(lin: &Linearization, c: f64, s: f64, hints: &[nalgebra::DVector<f64>]) -> f64 {
    let n = lin.n();
    let mut m = lin.a[0].abs();
    for i in 0..n {
        m[(i, i)] = (lin.a[0][(i, i)] - s).abs();
    }
    for (ak, &tau) in lin.a[1..].iter().zip(&lin.delays) {
        m += ak.abs() * (-c * tau).exp();
    }
    let floor = 1e-12 * m.max().max(f64::MIN_POSITIVE);
    m.add_scalar_mut(floor);
    let mut v = nalgebra::DVector::<f64>::from_element(n, 1.0);
    for _ in 0..64 {
        let w = &m * &v;
        let top = w.max();
        if !(top > 0.0) || !top.is_finite() {
            break;
        }
        v = w / top;
    }
    m.add_scalar_mut(-floor);
    let cw = |v: &nalgebra::DVector<f64>| {
        let w = &m * v;
        (0..n).map(|i| w[i] / v[i]).fold(0.0, f64::max)
    };
    let mut best = cw(&v);
    for h in hints.iter().filter(|h| h.len() == n && h.iter().all(|x| x.is_finite())) {
        // positive: a relative floor on the zero components
        let top = h.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if !(top > 0.0 && top.is_finite()) {
            continue;
        }
        let h = h.map(|x| x.abs() / top + 1e-12);
        let b = cw(&h);
        if b < best && b.is_finite() {
            best = b;
        }
    }
    best
}

/// The number of roots of `det Delta(lambda)` with `Re lambda > c`, from at
/// most `budget` evaluations of `Delta`.
pub fn roots_right_of(lin: &Linearization, c: f64, budget: usize) -> Result<Count, CountFailure> {
    let n = lin.n();
    let b = root_bound(lin, c);
    if !b.is_finite() {
        return Err(CountFailure::Budget { evaluations: 0 });
    }
    let radius = 8.0 * n as f64 * (b + c.abs()) + c.abs() + 1e-300;
    let mut evaluations = 0;
    // (phase, log modulus, d log det / d omega) at c + i omega
    let mut eval = |omega: f64| -> Result<(C64, f64, C64), CountFailure> {
        evaluations += 1;
        if evaluations > budget {
            return Err(CountFailure::Budget { evaluations: evaluations - 1 });
        }
        let d = lin.log_det(C64::new(c, omega)).ok_or(CountFailure::OnLine { omega })?;
        let (phase, log_mod, trace) = (d.phase, d.log_modulus, d.trace);
        // d/d omega = i d/d lambda
        let g = C64::new(0.0, 1.0) * trace;
        if !(phase.is_finite() && log_mod.is_finite() && g.is_finite()) {
            return Err(CountFailure::OnLine { omega });
        }
        Ok((phase, log_mod, g))
    };
    let mut omega = 0.0;
    let mut here = eval(0.0)?;
    let mut turned = 0.0;
    let mut dips = Vec::new();
    let mut h = (0.5 / here.2.norm()).min(radius / 16.0);
    while omega < radius {
        let step = h.min(radius - omega);
        let next = eval(omega + step)?;
        let d_arg = (next.0 / here.0).arg();
        let d_log = next.1 - here.1;
        // the trapezoidal integral of d log det: the turn between the two
        // samples must be the one it predicts, not one a multiple of 2 pi off
        let trap = (here.2 + next.2) * (0.5 * step);
        let miss = (d_arg - trap.im).hypot(d_log - trap.re);
        if miss > 0.1 || d_arg.abs() > 1.0 {
            h = 0.25 * step;
            if h <= 1e-13 * omega.max(radius * 1e-3) {
                return Err(CountFailure::OnLine { omega });
            }
            continue;
        }
        turned += d_arg;
        if here.2.re < 0.0 && next.2.re >= 0.0 {
            // d log|det| / d omega changes sign: interpolated
            dips.push(omega + step * here.2.re / (here.2.re - next.2.re));
        }
        omega += step;
        here = next;
        h = (2.0 * step).min(0.5 / here.2.norm().max(f64::MIN_POSITIVE));
    }
    let estimate = n as f64 / 2.0 - turned / PI;
    let k = estimate.round();
    if (estimate - k).abs() > 0.25 || k < 0.0 {
        return Err(CountFailure::NotInteger { estimate });
    }
    Ok(Count { roots: k as usize, evaluations, radius, dips })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// `x' = -a x(t - tau)`: one real root right of c for small a tau, the
    /// first pair crosses at a tau = pi / 2 (Hayes 1950).
    #[test]
    fn scalar_delay_equation() {
        let lin = |a: f64, tau: f64| Linearization {
            a: vec![DMatrix::zeros(1, 1), DMatrix::from_element(1, 1, -a)],
            delays: vec![tau],
        };
        assert_eq!(roots_right_of(&lin(1.0, 1.5), 0.0, 100_000).unwrap().roots, 0);
        assert_eq!(roots_right_of(&lin(1.0, 1.65), 0.0, 100_000).unwrap().roots, 2);
        // x' = +x(t - tau) has one positive real root for every tau
        let grow = Linearization { a: vec![DMatrix::zeros(1, 1), DMatrix::from_element(1, 1, 1.0)], delays: vec![0.5] };
        assert_eq!(roots_right_of(&grow, 0.0, 100_000).unwrap().roots, 1);
    }

    #[test]
    fn ode_counts_eigenvalues() {
        // eigenvalues 1, -2 +- 3i, -0.5
        let a = DMatrix::from_row_slice(4, 4, &[1., 0., 0., 0., 0., -2., 3., 0., 0., -3., -2., 0., 0., 0., 0., -0.5]);
        let lin = Linearization { a: vec![a], delays: vec![] };
        for (c, want) in [(2.0, 0), (0.0, 1), (-1.0, 2), (-3.0, 4)] {
            assert_eq!(roots_right_of(&lin, c, 100_000).unwrap().roots, want, "c = {c}");
        }
        assert!(matches!(roots_right_of(&lin, -0.5, 100_000), Err(CountFailure::OnLine { .. })));
    }
}

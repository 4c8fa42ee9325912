//! The rightmost eigenvalues of a large collocation operator (or Jacobian)
//! by shift-invert Arnoldi, without forming the operator.
//!
//! The collocation operator `A_N` of [`Linearization::collocation_eigenvalues`]
//! has `n (N + 1)` rows; its dense eigenvalue problem costs `O(n^3 N^3)`
//! operations (a 100-state model at 24 nodes: 10^13). Its eigenvalues near
//! a shift `sigma` are the largest of `(A_N - sigma I)^{-1}`, and that
//! inverse applies in `O(n^2 + N^2 n)` per vector once an `n x n` matrix is
//! factored: the block rows of the history are a differentiation,
//! `(2 / tau_max) sum_j D_ij u_j - sigma u_i = v_i` for `i >= 1`, so
//! `u_j = g_j u_0 + h_j` with `g = -M_1^{-1} (2 / tau_max) D_{1:, 0}` and
//! `h = M_1^{-1} V_{1:}` (`M_1 = (2 / tau_max) D_{1:, 1:} - sigma I_N`), and the
//! first block row leaves `n` equations in `u_0`,
//! `S(sigma) u_0 = v_0 - sum_k A_k sum_{j >= 1} l_kj h_j` with
//! `S(sigma) = A_0 - sigma I + sum_k (sum_j l_kj g_j) A_k`,
//! the collocation's `-Delta(sigma)` (`sum_j l_kj g_j ~ exp(-sigma tau_k)`).
//!
//! Shifts are placed until their discs cover the part of the plane where
//! the wanted roots can lie: right of the real part of the `count`-th
//! rightmost eigenvalue found, inside the bound `|lambda| <= B(c)` of
//! [`crate::analysis::winding::root_bound`]. A shift's disc reaches to
//! 0.9 of its nearest Ritz value that has not converged: the Krylov space
//! resolves the eigenvalues nearest the shift first (Saad, *Numerical
//! Methods for Large Eigenvalue Problems*, 2nd ed., SIAM 2011, ch. 4 and
//! 8). This is the method of `eigs` and of DDE-BIFTOOL for large systems:
//! a covering, not a proof like [`crate::analysis::winding`]'s count.

use nalgebra::{DMatrix, DVector};

use super::{chebyshev, lagrange_at, Linearization};
use crate::analysis::lu::Lu;
use crate::dynamics::model::C64;

/// The operator's size from which [`Linearization::collocation_eigenvalues`]
/// uses shift-invert Arnoldi instead of the dense eigenvalue problem (a
/// dense 600 x 600 Schur form takes about 0.3 s here, and grows as the cube).
pub const DENSE_LIMIT: usize = 600;

/// The largest model (states) whose `n x n` factorisations the spectrum
/// takes on: one complex LU of 1000 x 1000 is 2.7e9 operations (about a
/// second here), 16 MB.
pub const MAX_STATES: usize = 1000;

/// Eigenvector moduli kept to tighten the root disc (those of the rightmost
/// eigenvalues found).
const HINTS: usize = 8;

/// Krylov vectors per shift.
const KRYLOV: usize = 40;

/// Shifts tried before the covering gives up (then the eigenvalues found so
/// far are returned, marked by `covered: false`).
const MAX_SHIFTS: usize = 48;

/// A converged Ritz value's residual `|h_{m+1,m} e_m^T y|` relative to `|theta|`.
const CONVERGED: f64 = 1e-10;

/// The collocation operator (or, without a positive delay, the Jacobian
/// `A_0 + sum_k A_k`) with what its shifted inverse needs.
struct Operator<'a> {
    lin: &'a Linearization,
    /// Chebyshev nodes N (0 without delays).
    nodes: usize,
    /// `(2 / tau_max) D`.
    d: DMatrix<f64>,
    /// Lagrange weights of each delay's argument at the nodes.
    l: Vec<Vec<f64>>,
    /// The Jacobian when there is no history.
    jac: Option<DMatrix<f64>>,
}

/// `(A_N - sigma I)^{-1}` factored.
struct Shifted {
    m1: Option<nalgebra::LU<C64, nalgebra::Dyn, nalgebra::Dyn>>,
    g: Vec<C64>,
    s: Lu,
}

impl<'a> Operator<'a> {
    fn new(lin: &'a Linearization, nodes: usize) -> Self {
        let tau_max = lin.delays.iter().copied().fold(0.0, f64::max);
        if tau_max == 0.0 {
            return Operator { lin, nodes: 0, d: DMatrix::zeros(0, 0), l: Vec::new(), jac: Some(lin.undelayed()) };
        }
        let (x, d) = chebyshev(nodes);
        let l = lin.delays.iter().map(|&tau| lagrange_at(&x, 1.0 - 2.0 * tau / tau_max)).collect();
        Operator { lin, nodes, d: d * (2.0 / tau_max), l, jac: None }
    }

    fn size(&self) -> usize {
        self.lin.n() * (self.nodes + 1)
    }

    fn shift(&self, sigma: C64) -> Option<Shifted> {
        let n = self.lin.n();
        let c = |v: f64| C64::new(v, 0.0);
        if let Some(j) = &self.jac {
            let s = j.map(c) - DMatrix::<C64>::identity(n, n) * sigma;
            return Lu::new(&s).map(|s| Shifted { m1: None, g: Vec::new(), s });
        }
        let nn = self.nodes;
        let m1 =
            DMatrix::<C64>::from_fn(nn, nn, |i, j| c(self.d[(i + 1, j + 1)]) - if i == j { sigma } else { c(0.0) });
        let m1 = m1.lu();
        if !m1.is_invertible() {
            return None;
        }
        let d0 = DVector::<C64>::from_fn(nn, |i, _| -c(self.d[(i + 1, 0)]));
        let g: Vec<C64> = m1.solve(&d0)?.iter().copied().collect();
        let mut s = self.lin.a[0].map(c) - DMatrix::<C64>::identity(n, n) * sigma;
        for (ak, lk) in self.lin.a[1..].iter().zip(&self.l) {
            let e: C64 = lk[0] + lk[1..].iter().zip(&g).map(|(&l, &g)| g * l).sum::<C64>();
            s += ak.map(|v| c(v) * e);
        }
        Lu::new(&s).map(|s| Shifted { m1: Some(m1), g, s })
    }

    /// `u = (A_N - sigma I)^{-1} v`.
    fn solve(&self, sh: &Shifted, v: &[C64]) -> Option<Vec<C64>> {
        let n = self.lin.n();
        let Some(m1) = &sh.m1 else {
            let mut u = v.to_vec();
            sh.s.solve_in_place(&mut u);
            return Some(u);
        };
        let nn = self.nodes;
        // h = M_1^{-1} V_{1:} (N x n, row i: node i + 1)
        let vr = DMatrix::<C64>::from_fn(nn, n, |i, r| v[(i + 1) * n + r]);
        let h = m1.solve(&vr)?;
        let mut rhs = DVector::<C64>::from_column_slice(&v[..n]);
        for (ak, lk) in self.lin.a[1..].iter().zip(&self.l) {
            let mut w = DVector::<C64>::zeros(n);
            for (i, &l) in lk[1..].iter().enumerate() {
                if l != 0.0 {
                    for r in 0..n {
                        w[r] += h[(i, r)] * l;
                    }
                }
            }
            for r in 0..n {
                let mut acc = C64::new(0.0, 0.0);
                for col in 0..n {
                    let a = ak[(r, col)];
                    if a != 0.0 {
                        acc += w[col] * a;
                    }
                }
                rhs[r] -= acc;
            }
        }
        let u0 = sh.s.solve(&rhs);
        let mut u = vec![C64::new(0.0, 0.0); n * (nn + 1)];
        u[..n].copy_from_slice(u0.as_slice());
        for j in 1..=nn {
            for r in 0..n {
                u[j * n + r] = sh.g[j - 1] * u0[r] + h[(j - 1, r)];
            }
        }
        Some(u)
    }
}

/// Eigenvalues found near one shift.
struct Near {
    sigma: C64,
    /// Converged eigenvalues.
    found: Vec<C64>,
    /// The disc about `sigma` whose eigenvalues are all in `found`.
    radius: f64,
    /// `|x|` of each found eigenvalue's eigenvector `x` (the Ritz vector's
    /// block at `theta = 0`, the state's part).
    moduli: Vec<DVector<f64>>,
}

/// A reproducible start vector (the same on every platform).
fn start(size: usize, seed: u64) -> Vec<C64> {
    let mut s = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    let mut next = || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    (0..size).map(|_| C64::new(next(), next())).collect()
}

/// Arnoldi on `(A_N - sigma I)^{-1}` with full reorthogonalisation.
fn near(op: &Operator, sigma: C64, seed: u64) -> Option<Near> {
    let sh = op.shift(sigma)?;
    let size = op.size();
    let m = KRYLOV.min(size);
    // the basis as the columns of one matrix: V^H w and w - V c as two products
    let mut v = DMatrix::<C64>::zeros(size, m + 1);
    let q = DVector::from_vec(start(size, seed));
    v.set_column(0, &(&q / C64::new(q.norm(), 0.0)));
    let mut h = DMatrix::<C64>::zeros(m + 1, m);
    let mut steps = m;
    let one = C64::new(1.0, 0.0);
    for j in 0..m {
        crate::dynamics::interrupt::check();
        let mut w = DVector::from_vec(op.solve(&sh, v.column(j).as_slice())?);
        let basis = v.columns(0, j + 1);
        // classical Gram-Schmidt, repeated where it cancelled (DGKS: the
        // norm fell below 1/sqrt 2 of what it was)
        let mut before = w.norm();
        for _ in 0..3 {
            let c = basis.ad_mul(&w);
            w.gemv(-one, &basis, &c, one);
            for (i, ci) in c.iter().enumerate() {
                h[(i, j)] += ci;
            }
            let after = w.norm();
            if after > std::f64::consts::FRAC_1_SQRT_2 * before {
                break;
            }
            before = after;
        }
        let nw = w.norm();
        h[(j + 1, j)] = C64::new(nw, 0.0);
        if !nw.is_finite() {
            return None;
        }
        if nw <= 1e-14 * h.column(j).norm() {
            // an invariant subspace: its Ritz values are exact
            steps = j + 1;
            break;
        }
        v.set_column(j + 1, &(w / C64::new(nw, 0.0)));
    }
    let hm = h.view((0, 0), (steps, steps)).into_owned();
    let beta = if steps < m { 0.0 } else { h[(m, m - 1)].norm() };
    let (qs, t) = nalgebra::linalg::Schur::try_new(hm, f64::EPSILON, 100 * steps.max(10))?.unpack();
    let mut found = Vec::new();
    let mut moduli = Vec::new();
    let n = op.lin.n();
    let mut radius = f64::INFINITY;
    let mut farthest: f64 = 0.0;
    for i in 0..steps {
        let theta = t[(i, i)];
        // the eigenvector of T for theta by back substitution, then Q z
        let mut z = vec![C64::new(0.0, 0.0); steps];
        z[i] = C64::new(1.0, 0.0);
        for r in (0..i).rev() {
            let s: C64 = (r + 1..=i).map(|c| t[(r, c)] * z[c]).sum();
            let mut den = t[(r, r)] - theta;
            if den.norm() < 1e-14 * theta.norm() {
                den = C64::new(1e-14 * theta.norm(), 0.0);
            }
            z[r] = -s / den;
        }
        let y = &qs * DVector::from_vec(z);
        let last = y[steps - 1].norm() / y.norm();
        let lambda = sigma + C64::new(1.0, 0.0) / theta;
        let dist = (lambda - sigma).norm();
        if theta.norm() > 0.0 && lambda.is_finite() && beta * last <= CONVERGED * theta.norm() {
            found.push(lambda);
            moduli.push((v.view((0, 0), (n, steps)) * &y).map(|x| x.norm()));
            farthest = farthest.max(dist);
        } else {
            radius = radius.min(0.9 * dist);
        }
    }
    if !radius.is_finite() {
        radius = farthest;
    }
    Some(Near { sigma, found, radius, moduli })
}

/// The rightmost eigenvalues of the collocation operator on `nodes + 1`
/// points (or of the Jacobian without delays), at least `count` of them
/// with `Im >= 0` where the operator has them, both members of each
/// conjugate pair, rightmost first; with whether the shifts covered the
/// region where the `count` rightmost can lie. None where a shifted
/// operator could not be factored (not finite).
pub fn rightmost(lin: &Linearization, nodes: usize, count: usize) -> Option<(Vec<C64>, bool)> {
    let op = Operator::new(lin, nodes);
    let mut discs: Vec<Near> = Vec::new();
    let mut all: Vec<C64> = Vec::new();
    let add = |all: &mut Vec<C64>, z: C64| {
        for z in [z, z.conj()] {
            if !all.iter().any(|o| (o - z).norm() <= 1e-8 * z.norm().max(1.0)) {
                all.push(z);
            }
        }
    };
    let mut sigma = C64::new(0.0, 0.0);
    let mut covered = false;
    // the eigenvector moduli of the rightmost found (they tighten the root disc)
    let mut hints: Vec<(C64, DVector<f64>)> = Vec::new();
    // the last line and its root disc (made again only for another line)
    let mut disc: Option<(f64, (f64, f64))> = None;
    'shifts: for k in 0..MAX_SHIFTS {
        // a shift on an eigenvalue of a block: nudged
        let near = near(&op, sigma, k as u64)
            .or_else(|| near(&op, sigma + C64::new(1e-7, 1e-7) * sigma.norm().max(1.0), k as u64))?;
        for &z in &near.found {
            add(&mut all, z);
        }
        hints.extend(near.found.iter().copied().zip(near.moduli.iter().cloned()));
        hints.sort_by(|a, b| b.0.re.total_cmp(&a.0.re));
        hints.truncate(HINTS);
        discs.push(near);
        all.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
        let upper: Vec<&C64> = all.iter().filter(|z| z.im >= 0.0).collect();
        // the line right of which the count rightmost lie, and the bound on
        // roots right of it; with fewer found, lines further left in turn,
        // each as far again below the lowest found as the last (beginning with
        // the spread of those found), the last at the lowest less its size or 1
        let low = all.iter().map(|z| z.re).fold(0.0, f64::min);
        let last = low - low.abs().max(1.0);
        let high = all.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
        let mut reach = (high - low).max(1e-3 * low.abs().max(1.0));
        loop {
            let c = if upper.len() >= count { upper[count - 1].re } else { (low - reach).max(last) };
            let (centre, b) = match disc {
                Some((dc, r)) if dc == c => r,
                _ => {
                    let v: Vec<DVector<f64>> = hints.iter().map(|h| h.1.clone()).collect();
                    let r = root_disc(lin, c, &v);
                    disc = Some((c, r));
                    r
                }
            };
            if !b.is_finite() {
                break 'shifts;
            }
            match uncovered(&discs, c, centre, b) {
                Some(p) => {
                    sigma = p;
                    break;
                }
                None if upper.len() >= count || c <= last => {
                    covered = true;
                    break 'shifts;
                }
                None => reach *= 4.0,
            }
        }
    }
    Some((all, covered))
}

/// A disc `|lambda - s| <= b` about a real centre `s` that holds every root
/// with `Re lambda >= c` ([`crate::analysis::winding::disc_bound`], with the
/// eigenvector moduli `hints`): `s = 0` is
/// [`crate::analysis::winding::root_bound`]; the mean of the diagonal of
/// `A_0` gives the smaller disc where the states share a time constant (a
/// chain of lags: radius 1 about -1 instead of 2 about 0). The smaller of
/// the two.
fn root_disc(lin: &Linearization, c: f64, hints: &[DVector<f64>]) -> (f64, f64) {
    let n = lin.n();
    let mean = (0..n).map(|i| lin.a[0][(i, i)]).sum::<f64>() / n.max(1) as f64;
    let mut best = (0.0, f64::INFINITY);
    for s in [0.0, mean] {
        let b = crate::analysis::winding::disc_bound(lin, c, s, hints);
        if b < best.1 {
            best = (s, b);
        }
    }
    best
}

/// A point of `{Re >= c, Im >= 0, |lambda - s| <= b}` outside every disc,
/// the rightmost of a 48 x 48 grid over it, or None.
fn uncovered(discs: &[Near], c: f64, s: f64, b: f64) -> Option<C64> {
    let (lo, hi) = (c.max(s - b), s + b);
    if hi < lo {
        return None;
    }
    const G: usize = 48;
    let inside = |z: C64| discs.iter().any(|d| (z - d.sigma).norm() <= d.radius);
    for i in (0..=G).rev() {
        let re = lo + (hi - lo) * i as f64 / G as f64;
        // the column's extent inside the disc
        let top = (b * b - (re - s) * (re - s)).max(0.0).sqrt();
        for j in 0..=G {
            let z = C64::new(re, top * j as f64 / G as f64);
            if !inside(z) {
                return Some(z);
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A lag chain `x_0' = -k x_{n-1}(t - tau) - x_0`, `x_i' = x_{i-1} - x_i`.
    fn chain(n: usize, k: f64, tau: f64) -> Linearization {
        let mut a0 = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            a0[(i, i)] = -1.0;
            if i > 0 {
                a0[(i, i - 1)] = 1.0;
            }
        }
        let mut a1 = DMatrix::<f64>::zeros(n, n);
        a1[(0, n - 1)] = -k;
        Linearization { a: vec![a0, a1], delays: vec![tau] }
    }

    /// The eigenvalues found by the shifts are the dense problem's (the same
    /// operator), to 1e-10, for a chain of 12 lags at 20 nodes (252 unknowns,
    /// dense still cheap): every dense eigenvalue right of `c = -3` inside
    /// the root bound `B(c)`. (Right of -3 the dense problem also has
    /// eigenvalues near `-14 + 128i`, far outside `B(c)`: artefacts of the
    /// discretisation, no roots of the delay equation, which the shifts rightly
    /// do not look for.)
    #[test]
    fn shifts_find_the_dense_eigenvalues() {
        let lin = chain(12, 1.5, 0.3);
        let dense = lin.collocation_eigenvalues(20);
        let (found, covered) = rightmost(&lin, 20, 10).unwrap();
        assert!(covered);
        let c = -3.0;
        let b = crate::analysis::winding::root_bound(&lin, c);
        let genuine: Vec<&C64> = dense.iter().filter(|z| z.im >= 0.0 && z.re >= c && z.norm() <= b).collect();
        assert_eq!(genuine.len(), 6, "{genuine:?}");
        for z in genuine {
            let d = found.iter().map(|f| (f - z).norm()).fold(f64::INFINITY, f64::min);
            assert!(d < 1e-10 * z.norm().max(1.0), "{z}: nearest found {d:e} away");
        }
    }

    /// Without delays: the eigenvalues of a 40 x 40 tridiagonal matrix,
    /// `-2 + 2 cos(j pi / 41)` (closed form).
    #[test]
    fn jacobian_without_delays() {
        let n = 40;
        let a = DMatrix::<f64>::from_fn(n, n, |i, j| match i.abs_diff(j) {
            0 => -2.0,
            1 => 1.0,
            _ => 0.0,
        });
        let lin = Linearization { a: vec![a], delays: vec![] };
        let (found, covered) = rightmost(&lin, 0, 5).unwrap();
        assert!(covered);
        for j in 1..=5 {
            let want = -2.0 + 2.0 * (j as f64 * std::f64::consts::PI / 41.0).cos();
            assert!((found[j - 1].re - want).abs() < 1e-10, "{j}: {} vs {want}", found[j - 1]);
        }
    }
}

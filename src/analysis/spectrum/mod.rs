//! Linear spectra: eigenvalues of ODE Jacobians and the characteristic
//! (quasi-)polynomial of a linearised delay model,
//! `det(lambda I - A_0 - sum_k A_k exp(-lambda tau_k))`.
//!
//! This module: the linearisation at an equilibrium, its characteristic
//! roots (Chebyshev collocation refined by Newton on `det Delta`) and
//! `log det Delta`; [`polynomial`]: the closed forms.

pub mod arnoldi;
pub mod polynomial;

pub use polynomial::{
    char_poly, eigenvalues, eval_quasi, fmt_num, format_quasi, quasi_polynomial, third_order_crossings, QuasiTerm,
};

use nalgebra::{DMatrix, DVector};

use crate::dynamics::model::C64;

/// The linearisation of a delay model at an equilibrium:
/// `x'(t) = A_0 x(t) + sum_k A_k x(t - tau_k)`.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// `[A_0, A_1, ..., A_K]`.
    pub a: Vec<DMatrix<f64>>,
    /// `tau_1 .. tau_K`, s.
    pub delays: Vec<f64>,
}

/// `det Delta(lambda)` in polar form with its logarithmic derivative
/// ([`Linearization::log_det`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogDet {
    /// `det Delta / |det Delta|`.
    pub phase: C64,
    /// `ln |det Delta|`.
    pub log_modulus: f64,
    /// `d log det Delta / d lambda = tr(Delta^-1 Delta')`.
    pub trace: C64,
}

/// A characteristic root with its accuracy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Root {
    pub lambda: C64,
    /// |Newton-refined root - collocation eigenvalue|: an upper estimate of
    /// the collocation error; the refined root itself solves det = 0 to
    /// [`Linearization::residual`]. 0 for a root followed by Newton and confirmed by the
    /// argument principle to belong to the complete set right of a line.
    pub error: f64,
}

/// States beyond which [`Linearization::refine`] steps by a bordered
/// solve instead of the trace of `Delta^{-1} Delta'`.
const BORDERED_FROM: usize = 16;

/// Newton from `guess` by `step(l)` (None: fail; `Some(None)`: `l` is a
/// root to working precision), until the step is below 1e-15 of the root,
/// or stops shrinking once below 1e-10 of it (the rounding floor is reached);
/// at most 50 steps, after which an iterate whose last step is above 1e-8 of
/// it is no root (None).
fn newton(guess: C64, mut step: impl FnMut(C64) -> Option<Option<C64>>) -> Option<C64> {
    let mut l = guess;
    let mut last = f64::INFINITY;
    for _ in 0..50 {
        let Some(s) = step(l)? else { return Some(l) };
        l -= s;
        let size = s.norm();
        if size <= 1e-15 * l.norm().max(1.0) || (size >= 0.5 * last && size <= 1e-10 * l.norm().max(1.0)) {
            return Some(l);
        }
        last = size;
    }
    // 50 steps without reaching the floor: not converged (a wandering
    // iterate is no root)
    (last <= 1e-8 * l.norm().max(1.0)).then_some(l)
}

/// Resolution of the spectral method.
#[derive(Clone, Copy, Debug)]
pub struct SpectrumOptions {
    /// Chebyshev nodes on [-tau_max, 0] (N + 1 points).
    pub nodes: usize,
    /// How many rightmost roots to return.
    pub count: usize,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        SpectrumOptions { nodes: 32, count: 8 }
    }
}

/// Chebyshev points x_j = cos(j pi / N) and the differentiation matrix
/// (Trefethen, *Spectral Methods in MATLAB*, ch. 6).
pub fn chebyshev(n: usize) -> (Vec<f64>, DMatrix<f64>) {
    let x: Vec<f64> = (0..=n).map(|j| (std::f64::consts::PI * j as f64 / n as f64).cos()).collect();
    let c = |j: usize| if j == 0 || j == n { 2.0 } else { 1.0 };
    let mut d = DMatrix::<f64>::zeros(n + 1, n + 1);
    for i in 0..=n {
        for j in 0..=n {
            if i != j {
                let sign = if (i + j) % 2 == 0 { 1.0 } else { -1.0 };
                d[(i, j)] = c(i) / c(j) * sign / (x[i] - x[j]);
            }
        }
        let s: f64 = (0..=n).filter(|&j| j != i).map(|j| d[(i, j)]).sum();
        d[(i, i)] = -s;
    }
    (x, d)
}

/// Lagrange basis values at `s` for Chebyshev points (barycentric form).
pub(crate) fn lagrange_at(x: &[f64], s: f64) -> Vec<f64> {
    let n = x.len() - 1;
    let w = |j: usize| {
        let sign = if j.is_multiple_of(2) { 1.0 } else { -1.0 };
        if j == 0 || j == n {
            0.5 * sign
        } else {
            sign
        }
    };
    if let Some(j) = x.iter().position(|&xj| (xj - s).abs() < 1e-15) {
        let mut l = vec![0.0; n + 1];
        l[j] = 1.0;
        return l;
    }
    let terms: Vec<f64> = (0..=n).map(|j| w(j) / (s - x[j])).collect();
    let sum: f64 = terms.iter().sum();
    terms.iter().map(|t| t / sum).collect()
}

impl Linearization {
    /// At the equilibrium of `model` for parameters `p` (default inputs).
    pub fn of(
        model: &dyn crate::dynamics::model::Model,
        p: &[f64],
    ) -> Result<Self, crate::dynamics::equilibrium::EquilibriumError> {
        crate::dynamics::interrupt::check();
        let x = crate::dynamics::equilibrium::at_rest(model, p)?;
        Self::at(model, p, &x)
    }

    /// At a given equilibrium `x` of `model` for parameters `p` (default
    /// inputs): one the model's own closed form or guess does not give, e.g.
    /// past a fold of a branch of equilibria.
    pub fn at(
        model: &dyn crate::dynamics::model::Model,
        p: &[f64],
        x: &[f64],
    ) -> Result<Self, crate::dynamics::equilibrium::EquilibriumError> {
        let info = model.info();
        let pd = model.pd(p);
        let a = model.linearization(x, &pd);
        if a.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
            return Err(crate::dynamics::equilibrium::EquilibriumError::NonFinite { model: info.full_name() });
        }
        Ok(Linearization { a, delays: info.delay_values(p) })
    }

    pub fn n(&self) -> usize {
        self.a[0].nrows()
    }

    /// `A_0 + sum_k A_k`: the Jacobian with every delay set to zero.
    pub fn undelayed(&self) -> DMatrix<f64> {
        let mut a = self.a[0].clone();
        for ak in &self.a[1..] {
            a += ak;
        }
        a
    }

    /// `Delta(lambda) = lambda I - A_0 - sum_k A_k exp(-lambda tau_k)`.
    pub fn char_matrix(&self, lambda: C64) -> DMatrix<C64> {
        let n = self.n();
        let mut m = DMatrix::<C64>::identity(n, n) * lambda;
        m -= self.a[0].map(|v| C64::new(v, 0.0));
        for (ak, &tau) in self.a[1..].iter().zip(&self.delays) {
            let e = (-lambda * tau).exp();
            m -= ak.map(|v| C64::new(v, 0.0) * e);
        }
        m
    }

    /// `d Delta / d lambda = I + sum_k tau_k A_k exp(-lambda tau_k)`.
    pub fn char_matrix_deriv(&self, lambda: C64) -> DMatrix<C64> {
        let n = self.n();
        let mut m = DMatrix::<C64>::identity(n, n);
        for (ak, &tau) in self.a[1..].iter().zip(&self.delays) {
            let e = (-lambda * tau).exp() * tau;
            m += ak.map(|v| C64::new(v, 0.0) * e);
        }
        m
    }

    /// Eigenvalues of the collocation discretisation of the infinitesimal
    /// generator on `nodes + 1` Chebyshev points of [-tau_max, 0] (Breda,
    /// Maset, Vermiglio, SIAM J. Sci. Comput. 27, 2005), rightmost first.
    /// Without positive delays: the eigenvalues of `A_0 + sum A_k`.
    pub fn collocation_eigenvalues(&self, nodes: usize) -> Vec<C64> {
        let tau_max = self.delays.iter().copied().fold(0.0, f64::max);
        if tau_max == 0.0 {
            return eigenvalues(&self.undelayed());
        }
        let n = self.n();
        let big = n * (nodes + 1);
        let (x, d) = chebyshev(nodes);
        // theta = tau_max (x - 1) / 2, d/dtheta = (2 / tau_max) d/dx
        let mut m = DMatrix::<f64>::zeros(big, big);
        // block row 0: the DDE at theta = 0 (x = 1, node 0)
        for r in 0..n {
            for c in 0..n {
                m[(r, c)] += self.a[0][(r, c)];
            }
        }
        for (ak, &tau) in self.a[1..].iter().zip(&self.delays) {
            let s = 1.0 - 2.0 * tau / tau_max;
            let l = lagrange_at(&x, s);
            for (j, &lj) in l.iter().enumerate() {
                if lj == 0.0 {
                    continue;
                }
                for r in 0..n {
                    for c in 0..n {
                        m[(r, j * n + c)] += lj * ak[(r, c)];
                    }
                }
            }
        }
        // block rows 1..N: differentiation
        for i in 1..=nodes {
            for j in 0..=nodes {
                let v = 2.0 / tau_max * d[(i, j)];
                for r in 0..n {
                    m[(i * n + r, j * n + r)] = v;
                }
            }
        }
        eigenvalues(&m)
    }

    /// Newton on `det Delta(lambda) = 0` (step `1 / tr(Delta^-1 Delta')`),
    /// until the step is below 1e-15 of the root, or stops shrinking once
    /// below 1e-10 of it (the rounding floor of `det Delta` is reached).
    pub fn refine(&self, guess: C64) -> Option<C64> {
        if self.n() > BORDERED_FROM {
            return self.refine_bordered(guess);
        }
        newton(guess, |l| {
            // None: Delta(l) is singular to working precision, l is a root
            let Some(d) = self.log_det(l) else { return Some(None) };
            if d.trace.norm() == 0.0 || !d.trace.is_finite() {
                return None;
            }
            Some(Some(C64::new(1.0, 0.0) / d.trace))
        })
    }

    /// Newton on `f(lambda) = 1 / (c^H Delta(lambda)^{-1} b)`, whose zeros are
    /// those of `det Delta` for `b`, `c` not orthogonal to the null vectors
    /// (fixed pseudo-random vectors): the step `f / f' = c^H x / c^H z` with
    /// `x = Delta^{-1} b`, `z = Delta^{-1} Delta' x` takes one LU and two
    /// solves, against [`Linearization::log_det`]'s LU and `n` solves for
    /// the trace. The same stopping rule as [`Linearization::refine`].
    fn refine_bordered(&self, guess: C64) -> Option<C64> {
        let n = self.n();
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            C64::new(((seed >> 11) as f64 / (1u64 << 53) as f64) + 0.5, 0.0)
        };
        let b = DVector::<C64>::from_fn(n, |_, _| next());
        let c = DVector::<C64>::from_fn(n, |_, _| next());
        newton(guess, |l| {
            crate::dynamics::interrupt::check();
            // None: Delta(l) is singular to working precision, l is a root
            let Some(lu) = crate::analysis::lu::Lu::new(&self.char_matrix(l)) else { return Some(None) };
            let x = lu.solve(&b);
            let z = lu.solve(&(self.char_matrix_deriv(l) * &x));
            let den = c.dotc(&z);
            if den.norm() == 0.0 || !den.is_finite() {
                return None;
            }
            let step = c.dotc(&x) / den;
            step.is_finite().then_some(Some(step))
        })
    }

    /// `det Delta(lambda)` as a unit phase and a log modulus, and its
    /// logarithmic derivative `d log det Delta / d lambda = tr(Delta^-1
    /// Delta')` (Jacobi's formula), by LU with partial pivoting; None when
    /// `Delta(lambda)` is singular to working precision (or not finite).
    /// The kernel of the Newton steps on the roots and of the
    /// argument-principle count: no allocation for up to 8 states.
    pub fn log_det(&self, lambda: C64) -> Option<LogDet> {
        let n = self.n();
        let mut small = [C64::new(0.0, 0.0); 128];
        let mut large = Vec::new();
        let buf: &mut [C64] = if 2 * n * n <= small.len() {
            &mut small[..2 * n * n]
        } else {
            large.resize(2 * n * n, C64::new(0.0, 0.0));
            &mut large
        };
        let (m, d) = buf.split_at_mut(n * n);
        // row-major: m = Delta, d = Delta'
        for r in 0..n {
            for c in 0..n {
                m[r * n + c] = C64::new(-self.a[0][(r, c)], 0.0);
            }
            m[r * n + r] += lambda;
            d[r * n + r] = C64::new(1.0, 0.0);
        }
        for (ak, &tau) in self.a[1..].iter().zip(&self.delays) {
            let e = (-lambda * tau).exp();
            let et = e * tau;
            for r in 0..n {
                for c in 0..n {
                    let v = ak[(r, c)];
                    if v != 0.0 {
                        m[r * n + c] -= e * v;
                        d[r * n + c] += et * v;
                    }
                }
            }
        }
        let mut phase = C64::new(1.0, 0.0);
        // |det| as a product, its logarithm taken once (by parts should the
        // product leave the floating-point range)
        let (mut modulus, mut log_modulus) = (1.0f64, 0.0);
        for k in 0..n {
            // pivot by |re| + |im| (no square roots); its modulus once
            let (p, l1) = (k..n).map(|i| (i, m[i * n + k].re.abs() + m[i * n + k].im.abs())).fold((k, -1.0), |a, b| {
                if b.1 > a.1 {
                    b
                } else {
                    a
                }
            });
            if !(l1 > 0.0) || !l1.is_finite() {
                return None;
            }
            let big = m[p * n + k].norm();
            if p != k {
                for j in 0..n {
                    m.swap(k * n + j, p * n + j);
                    d.swap(k * n + j, p * n + j);
                }
                phase = -phase;
            }
            let pivot = m[k * n + k];
            phase *= pivot / big;
            modulus *= big;
            if !(modulus > 1e-200 && modulus < 1e200) {
                log_modulus += modulus.ln();
                modulus = 1.0;
            }
            for i in k + 1..n {
                let f = m[i * n + k] / pivot;
                if f == C64::new(0.0, 0.0) {
                    continue;
                }
                for j in k + 1..n {
                    let v = m[k * n + j];
                    m[i * n + j] -= f * v;
                }
                for j in 0..n {
                    let v = d[k * n + j];
                    d[i * n + j] -= f * v;
                }
            }
        }
        // diag(U^-1 L^-1 P Delta'): each column by back substitution, in place
        let mut trace = C64::new(0.0, 0.0);
        for col in 0..n {
            for i in (0..n).rev() {
                let mut s = d[i * n + col];
                for j in i + 1..n {
                    s -= m[i * n + j] * d[j * n + col];
                }
                d[i * n + col] = s / m[i * n + i];
            }
            trace += d[col * n + col];
        }
        log_modulus += modulus.ln();
        let ok = phase.is_finite() && log_modulus.is_finite() && trace.is_finite();
        ok.then_some(LogDet { phase, log_modulus, trace })
    }

    /// Relative smallest singular value of `Delta(lambda)`.
    pub fn residual(&self, lambda: C64) -> f64 {
        let s = self.char_matrix(lambda).svd(false, false).singular_values;
        let max = s.iter().fold(0.0f64, |a, b| a.max(*b));
        let min = s.iter().fold(f64::INFINITY, |a, b| a.min(*b));
        if max > 0.0 {
            min / max
        } else {
            0.0
        }
    }

    /// The rightmost characteristic roots: collocation eigenvalues refined
    /// by Newton, conjugate pairs with non-negative imaginary part once.
    /// Collocation operators larger than [`arnoldi::DENSE_LIMIT`] rows give
    /// their rightmost eigenvalues by shift-invert Arnoldi ([`arnoldi`]).
    pub fn roots(&self, opts: SpectrumOptions) -> Vec<Root> {
        let tau_max = self.delays.iter().copied().fold(0.0, f64::max);
        let size = if tau_max > 0.0 { self.n() * (opts.nodes + 1) } else { self.n() };
        let ev = if size > arnoldi::DENSE_LIMIT {
            // the rightmost by shifts; both members of a pair are listed
            let want = opts.count;
            match arnoldi::rightmost(self, opts.nodes, want) {
                Some((ev, _)) => ev,
                None => vec![C64::new(f64::NAN, f64::NAN)],
            }
        } else {
            self.collocation_eigenvalues(opts.nodes)
        };
        // a large model's roots beyond the rightmost two are left as the
        // collocation gives them (error NaN: not refined): each Newton step
        // is an n x n factorisation
        let refined = if size > arnoldi::DENSE_LIMIT { 2 } else { usize::MAX };
        let mut out: Vec<Root> = Vec::new();
        for z in ev.into_iter().filter(|z| z.im >= -1e-9 * z.norm().max(1.0)) {
            if out.len() >= opts.count {
                break;
            }
            let (lambda, error) = if tau_max > 0.0 && out.len() >= refined {
                (z, f64::NAN)
            } else if tau_max > 0.0 {
                match self.refine(z) {
                    Some(r) if (r - z).norm() < 0.1 * z.norm().max(1.0) => (r, (r - z).norm()),
                    _ => (z, f64::INFINITY),
                }
            } else {
                (z, 0.0)
            };
            let lambda =
                if lambda.im.abs() < 1e-12 * lambda.norm().max(1.0) { C64::new(lambda.re, 0.0) } else { lambda };
            if out.iter().any(|r| (r.lambda - lambda).norm() < 1e-9 * lambda.norm().max(1.0)) {
                continue;
            }
            out.push(Root { lambda, error });
        }
        out.sort_by(|a, b| b.lambda.re.total_cmp(&a.lambda.re));
        out
    }
}

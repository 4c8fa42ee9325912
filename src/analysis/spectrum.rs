//! Linear spectra: eigenvalues of ODE Jacobians and the characteristic
//! (quasi-)polynomial of a linearised delay model,
//! `det(lambda I - A_0 - sum_k A_k exp(-lambda tau_k))`.

use nalgebra::DMatrix;

use crate::dynamics::model::C64;

/// Eigenvalues, rightmost first (ties: larger imaginary part first). A
/// matrix with non-finite entries, or one whose Schur iteration does not
/// converge, gives NaN eigenvalues rather than hanging.
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<C64> {
    let nan = || vec![C64::new(f64::NAN, f64::NAN); a.nrows()];
    if a.iter().any(|v| !v.is_finite()) {
        return nan();
    }
    let Some(schur) = a.clone().try_schur(f64::EPSILON, 100 * a.nrows().max(10)) else {
        return nan();
    };
    let mut ev: Vec<C64> = schur.complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|x, y| y.re.total_cmp(&x.re).then(y.im.total_cmp(&x.im)));
    ev
}

/// Coefficients `c[0..=n]` of `det(lambda I - A) = sum_k c[k] lambda^k`
/// (`c[n] = 1`), by the Faddeev-LeVerrier recursion.
pub fn char_poly(a: &DMatrix<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut c = vec![0.0; n + 1];
    c[n] = 1.0;
    let id = DMatrix::<f64>::identity(n, n);
    let mut m = DMatrix::<f64>::zeros(n, n);
    for k in 1..=n {
        m = a * &m + &id * c[n - k + 1];
        c[n - k] = -(a * &m).trace() / k as f64;
    }
    c
}

/// One term of a characteristic quasi-polynomial: `p(lambda) * prod_k exp(-e_k lambda tau_k)`.
#[derive(Clone, Debug, PartialEq)]
pub struct QuasiTerm {
    /// Power `e_k` of `exp(-lambda tau_k)` for each delay.
    pub exponents: Vec<u32>,
    /// `p(lambda) = sum_i coeffs[i] lambda^i`.
    pub coeffs: Vec<f64>,
}

/// `det(lambda I - A_0 - sum_k mu_k A_k)` as a polynomial in `lambda` and
/// `mu_k = exp(-lambda tau_k)`, from `mats = [A_0, A_1, ..., A_K]`.
///
/// The degree in `mu_k` is at most the rank of `A_k`; the coefficients are
/// recovered by interpolation at `mu_k = 0, 1, ..., rank`, which is exact for
/// a polynomial of that degree.
pub fn quasi_polynomial(mats: &[DMatrix<f64>]) -> Vec<QuasiTerm> {
    let n = mats[0].nrows();
    let k = mats.len() - 1;
    let degs: Vec<usize> = mats[1..].iter().map(numerical_rank).collect();
    // Evaluate the char poly on the tensor grid of nodes.
    let sizes: Vec<usize> = degs.iter().map(|d| d + 1).collect();
    let total: usize = sizes.iter().product();
    let mut grid: Vec<Vec<f64>> = Vec::with_capacity(total);
    for flat in 0..total {
        let idx = unflatten(flat, &sizes);
        let mut a = mats[0].clone();
        for (j, &i) in idx.iter().enumerate() {
            a += &mats[j + 1] * (i as f64);
        }
        grid.push(char_poly(&a));
    }
    // Convert node values to monomial coefficients, one delay axis at a time.
    let mut vals = grid;
    for axis in 0..k {
        let d = degs[axis];
        let inv = vandermonde_inverse(d);
        let mut next = vals.clone();
        for flat in 0..total {
            let idx = unflatten(flat, &sizes);
            let e = idx[axis];
            let mut acc = vec![0.0; n + 1];
            for node in 0..=d {
                let mut src = idx.clone();
                src[axis] = node;
                let v = &vals[flatten(&src, &sizes)];
                for (a, b) in acc.iter_mut().zip(v) {
                    *a += inv[(e, node)] * b;
                }
            }
            next[flat] = acc;
        }
        vals = next;
    }
    let mut out = Vec::new();
    for (flat, coeffs) in vals.into_iter().enumerate() {
        let exps: Vec<u32> = unflatten(flat, &sizes).into_iter().map(|e| e as u32).collect();
        let scale = coeffs.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        if scale > 0.0 {
            let cleaned: Vec<f64> =
                coeffs.iter().map(|&c| if c.abs() < 1e-13 * scale_of(mats) { 0.0 } else { c }).collect();
            if cleaned.iter().any(|&c| c != 0.0) {
                out.push(QuasiTerm { exponents: exps, coeffs: cleaned });
            }
        }
    }
    out
}

fn scale_of(mats: &[DMatrix<f64>]) -> f64 {
    let n = mats[0].nrows() as i32;
    let norm: f64 = mats.iter().map(|m| m.abs().max()).fold(1.0, f64::max);
    norm.powi(n)
}

fn numerical_rank(a: &DMatrix<f64>) -> usize {
    let s = a.clone().svd(false, false).singular_values;
    let max = s.iter().fold(0.0f64, |x, y| x.max(*y));
    s.iter().filter(|&&v| v > 1e-12 * max && max > 0.0).count()
}

fn unflatten(mut flat: usize, sizes: &[usize]) -> Vec<usize> {
    let mut idx = vec![0; sizes.len()];
    for (i, s) in sizes.iter().enumerate() {
        idx[i] = flat % s;
        flat /= s;
    }
    idx
}

fn flatten(idx: &[usize], sizes: &[usize]) -> usize {
    let mut flat = 0;
    for i in (0..sizes.len()).rev() {
        flat = flat * sizes[i] + idx[i];
    }
    flat
}

/// Inverse of the Vandermonde matrix at nodes `0, 1, ..., d`: row `e` gives
/// the coefficient of `mu^e` from the values at the nodes.
fn vandermonde_inverse(d: usize) -> DMatrix<f64> {
    let v = DMatrix::from_fn(d + 1, d + 1, |i, j| (i as f64).powi(j as i32));
    v.try_inverse().expect("Vandermonde matrices at distinct nodes are invertible")
}

/// Evaluates a quasi-polynomial at complex `lambda` for the given delays.
pub fn eval_quasi(terms: &[QuasiTerm], lambda: C64, delays: &[f64]) -> C64 {
    let mut s = C64::new(0.0, 0.0);
    for t in terms {
        let mut p = C64::new(0.0, 0.0);
        for c in t.coeffs.iter().rev() {
            p = p * lambda + c;
        }
        let mut e = C64::new(1.0, 0.0);
        for (k, &ek) in t.exponents.iter().enumerate() {
            e *= (-lambda * delays[k] * ek as f64).exp();
        }
        s += p * e;
    }
    s
}

/// Readable form, e.g. `lambda^3 + 38.6 lambda^2 + 3960 + (720 lambda) exp(-lambda tau)`.
pub fn format_quasi(terms: &[QuasiTerm], delay_names: &[&str]) -> String {
    let mut parts = Vec::new();
    for t in terms {
        let mut mono = Vec::new();
        for (i, &c) in t.coeffs.iter().enumerate().rev() {
            if c == 0.0 {
                continue;
            }
            let l = match i {
                0 => String::new(),
                1 => " λ".to_string(),
                _ => format!(" λ^{i}"),
            };
            if i > 0 && c == 1.0 {
                mono.push(l.trim().to_string());
            } else {
                mono.push(format!("{}{l}", fmt_num(c)));
            }
        }
        let poly = mono.join(" + ").replace("+ -", "- ");
        let exps: Vec<String> = t
            .exponents
            .iter()
            .enumerate()
            .filter(|(_, &e)| e > 0)
            .map(|(k, &e)| {
                if e == 1 {
                    format!("exp(-λ {})", delay_names[k])
                } else {
                    format!("exp(-{e} λ {})", delay_names[k])
                }
            })
            .collect();
        if exps.is_empty() {
            parts.push(poly);
        } else {
            parts.push(format!("({poly}) {}", exps.join(" ")));
        }
    }
    parts.join(" + ")
}

/// Six significant digits, scientific notation outside [1e-3, 1e6).
pub fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:.5e}")
    } else {
        let digits = if a == 0.0 { 0 } else { (5 - a.log10().floor() as i32).max(0) as usize };
        format!("{x:.digits$}")
    }
}

/// The imaginary-axis crossings `lambda = i beta` of the third-order
/// quasi-polynomial `lambda^3 + a1 lambda^2 + b1 + c1 lambda exp(-lambda tau)`
/// in closed form (Wang et al. 2007, eqs. (8), (12), (14)): every positive root
/// `beta` of eq. (12) with the first delay `tau_0` of eq. (14), sorted by delay.
pub fn third_order_crossings(a1: f64, b1: f64, c1: f64) -> Vec<(f64, f64)> {
    // g(gamma) = gamma^3 + a1^2 gamma^2 - (2 a1 b1 + c1^2) gamma + b1^2
    let comp =
        DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -(b1 * b1), 2.0 * a1 * b1 + c1 * c1, -(a1 * a1)]);
    let mut out = Vec::new();
    for r in eigenvalues(&comp) {
        if r.im.abs() < 1e-9 * r.re.abs() && r.re > 0.0 {
            let beta = r.re.sqrt();
            let cos = beta * beta / c1;
            let sin = (a1 * beta * beta - b1) / (c1 * beta);
            let mut theta = sin.atan2(cos);
            if theta < 0.0 {
                theta += 2.0 * std::f64::consts::PI;
            }
            out.push((beta, theta / beta));
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn char_poly_of_a_companion_matrix() {
        // companion of lambda^3 + 2 lambda^2 + 3 lambda + 4
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -4.0, -3.0, -2.0]);
        let c = char_poly(&a);
        for (x, y) in c.iter().zip([4.0, 3.0, 2.0, 1.0]) {
            assert!((x - y).abs() < 1e-12);
        }
    }

    #[test]
    fn quasi_polynomial_of_a_delayed_oscillator() {
        // x'' + 2 x' + 5 x(t - tau) = 0 : lambda^2 + 2 lambda + 5 e^{-lambda tau}
        let a0 = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, -2.0]);
        let a1 = DMatrix::from_row_slice(2, 2, &[0.0, 0.0, -5.0, 0.0]);
        let q = quasi_polynomial(&[a0, a1]);
        assert_eq!(q.len(), 2);
        let t0 = q.iter().find(|t| t.exponents == vec![0]).unwrap();
        let t1 = q.iter().find(|t| t.exponents == vec![1]).unwrap();
        assert!((t0.coeffs[1] - 2.0).abs() < 1e-12 && (t0.coeffs[2] - 1.0).abs() < 1e-12 && t0.coeffs[0].abs() < 1e-12);
        assert!((t1.coeffs[0] - 5.0).abs() < 1e-12 && t1.coeffs[1].abs() < 1e-12);
    }
}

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
    ) -> Result<Self, crate::analysis::equilibrium::EquilibriumError> {
        let info = model.info();
        let x = crate::analysis::equilibrium::equilibrium(model, p, &info.default_inputs())?;
        let pd = model.pd(p);
        let a = model.linearization(&x, &pd);
        if a.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
            return Err(crate::analysis::equilibrium::EquilibriumError::NonFinite { model: info.full_name() });
        }
        Ok(Linearization { a, delays: info.delays.iter().map(|&i| p[i]).collect() })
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
        let mut l = guess;
        let mut last = f64::INFINITY;
        for _ in 0..50 {
            let Some(d) = self.log_det(l) else {
                // Delta(l) is singular to working precision: l is a root
                return Some(l);
            };
            if d.trace.norm() == 0.0 || !d.trace.is_finite() {
                return None;
            }
            let step = C64::new(1.0, 0.0) / d.trace;
            l -= step;
            let size = step.norm();
            if size <= 1e-15 * l.norm().max(1.0) || (size >= 0.5 * last && size <= 1e-10 * l.norm().max(1.0)) {
                return Some(l);
            }
            last = size;
        }
        Some(l)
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
    pub fn roots(&self, opts: SpectrumOptions) -> Vec<Root> {
        let tau_max = self.delays.iter().copied().fold(0.0, f64::max);
        let ev = self.collocation_eigenvalues(opts.nodes);
        let mut out: Vec<Root> = Vec::new();
        for z in ev.into_iter().filter(|z| z.im >= -1e-9 * z.norm().max(1.0)) {
            if out.len() >= opts.count {
                break;
            }
            let (lambda, error) = if tau_max > 0.0 {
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

//! The characteristic polynomial of an ODE Jacobian and the
//! characteristic quasi-polynomial of a linearised delay model,
//! `det(lambda I - A_0 - sum_k A_k exp(-lambda tau_k))`, in closed form:
//! its terms, their printing, and the crossings of a third-order one.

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

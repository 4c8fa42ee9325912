//! The second Lyapunov coefficient `l2 = Re c2 / omega` of the Poincare
//! normal form `z' = i omega z + c1 z|z|^2 + c2 z|z|^4` at a generalised-Hopf
//! (Bautin) point, where `Re c1 = 0`: its sign says on which side of the
//! Hopf curve the cycles fold (Kuznetsov, *Elements of Applied Bifurcation
//! Theory*, sec. 8.3, the normal form `r' = r (beta1 + beta2 r^2 + s r^4)`,
//! `s = sign l2`).
//!
//! The centre manifold `x_t(theta) = x* + sum h_jk(theta) z^j zbar^k / (j! k!)`
//! (`h_10 = q e^{i omega theta}`, `h_kj` the conjugate of `h_jk`) is solved
//! order by order. Each coefficient is `h_jk(theta) = e^{lambda theta} P(theta)`,
//! `lambda = (j - k) i omega`, with `P` a polynomial where the lower orders of
//! the normal form force it: invariance on `theta < 0` gives
//!
//! ```text
//! h21' = i omega h21 + 2 c1 q e^{i omega theta},    h31' = 2 i omega h31 + 6 c1 h20,
//! h22' = 4 (c1 + c1bar) h11,    h32' = i omega h32 + 12 c2 q e^{i omega theta} + 12 (c1 + c1bar / 2) h21,
//! ```
//!
//! and the equation at `theta = 0` for `P = v + a theta + b theta^2` is
//! `Delta(lambda) v + Delta'(lambda) a + Delta''(lambda) b = G_jk`, with
//! `G_jk = j! k!` times the coefficient of `z^j zbar^k` in the nonlinear part
//! of `f` at the lower orders (for an ODE `Delta' = I`, `Delta'' = 0`: Kuznetsov's
//! formulas; for a delay equation the same through the characteristic matrix).
//! The resonant orders are solvable by `p^H Delta(i omega) = 0`: `c1 = p^H G21 / 2`
//! and, with `p^H Delta'(i omega) v21 = 0`,
//! `c2 = p^H G32 / 12 - (c1 + c1bar / 2) c1 p^H Delta''(i omega) q`.
//!
//! The `G_jk` are summed over every way the lower coefficients make the
//! monomial in `sum_m D^m f [W, ..., W] / m!` (the same sum as written by
//! hand, generated here so that no term is missed). `D^2`, `D^3` are the
//! generated forms; `D^4` and `D^5` are derivatives of the generated `D^3`
//! along a direction, by Ridders' extrapolation of central differences
//! (*Numerical Recipes*, sec. 5.7), from a step of a tenth of the length
//! `|D^2 f [d, d]| / |D^3 f [d, d, d]|` over which the curvature changes:
//! `l2` is right to about 1e-8 relative, not to rounding as `l1` is.

use nalgebra::{DMatrix, DVector};

use crate::analysis::spectrum::Linearization;
use crate::dynamics::model::{At, Model, C64};

/// `h(theta) = e^{lambda theta} sum_i poly[i] theta^i`.
#[derive(Clone, Debug)]
struct Mode {
    lambda: C64,
    poly: Vec<DVector<C64>>,
}

impl Mode {
    fn at(&self, theta: f64) -> DVector<C64> {
        let mut v = DVector::<C64>::zeros(self.poly[0].len());
        let mut power = 1.0;
        for c in &self.poly {
            v += c * C64::new(power, 0.0);
            power *= theta;
        }
        v * (self.lambda * theta).exp()
    }

    /// On the stacked argument `[h(0), h(-tau_1), ...]`.
    fn stacked(&self, delays: &[f64]) -> Vec<C64> {
        std::iter::once(0.0)
            .chain(delays.iter().map(|t| -t))
            .flat_map(|theta| self.at(theta).data.as_vec().clone())
            .collect()
    }

    fn conj(&self) -> Mode {
        Mode { lambda: self.lambda.conj(), poly: self.poly.iter().map(|c| c.map(|z| z.conj())).collect() }
    }
}

/// The multilinear forms of `f` at the equilibrium, on the stacked argument.
struct Forms<'a> {
    model: &'a dyn Model,
    x: Vec<f64>,
    xd: Vec<f64>,
    u: Vec<f64>,
    pd: Vec<f64>,
}

/// Steps of Ridders' tableau and their ratio.
const TABLEAU: usize = 10;
const SHRINK: f64 = 1.4;

impl Forms<'_> {
    fn n(&self) -> usize {
        self.x.len()
    }

    /// `D^3 f` at the equilibrium moved by `s` along the real stacked direction `d`.
    fn trilinear_at(&self, d: &[f64], s: f64, a: &[C64], b: &[C64], c: &[C64]) -> Option<Vec<C64>> {
        let n = self.n();
        let x: Vec<f64> = (0..n).map(|i| self.x[i] + s * d[i]).collect();
        let xd: Vec<f64> = (0..self.xd.len()).map(|i| self.xd[i] + s * d[n + i]).collect();
        let mut out = vec![C64::new(0.0, 0.0); n];
        self.model.trilinear(At { t: 0.0, x: &x, xd: &xd, u: &self.u, pd: &self.pd }, a, b, c, &mut out);
        out.iter().all(|z| z.re.is_finite() && z.im.is_finite()).then_some(out)
    }

    fn bilinear(&self, a: &[C64], b: &[C64]) -> Vec<C64> {
        let mut out = vec![C64::new(0.0, 0.0); self.n()];
        self.model.bilinear(At { t: 0.0, x: &self.x, xd: &self.xd, u: &self.u, pd: &self.pd }, a, b, &mut out);
        out
    }

    /// A first step along `d`: a tenth of `|D^2 f [d, d]| / |D^3 f [d, d, d]|`.
    fn step(&self, d: &[f64]) -> f64 {
        let dc: Vec<C64> = d.iter().map(|&v| C64::new(v, 0.0)).collect();
        let norm = |v: &[C64]| v.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let b = norm(&self.bilinear(&dc, &dc));
        let c = self.trilinear_at(d, 0.0, &dc, &dc, &dc).map_or(0.0, |v| norm(&v));
        let size = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let scale = self.x.iter().chain(&self.xd).fold(0.0f64, |m, v| m.max(v.abs())).max(1.0);
        let h = if c > 0.0 && b > 0.0 { 0.1 * b / c } else { 1e-2 * scale / size.max(1e-300) };
        // never more than a tenth of the states' size
        h.min(0.1 * scale / size.max(1e-300))
    }

    /// The `order`-th derivative (1 or 2) at `s = 0` of `D^3 f [a, b, c]` at the
    /// equilibrium moved by `s d`, by Ridders' extrapolation of central
    /// differences; None where no step gives finite values.
    fn ridders(&self, d: &[f64], order: u8, a: &[C64], b: &[C64], c: &[C64]) -> Option<Vec<C64>> {
        let centre = if order == 2 { Some(self.trilinear_at(d, 0.0, a, b, c)?) } else { None };
        let diff = |h: f64| -> Option<Vec<C64>> {
            let up = self.trilinear_at(d, h, a, b, c)?;
            let down = self.trilinear_at(d, -h, a, b, c)?;
            Some(match &centre {
                None => up.iter().zip(&down).map(|(u, w)| (u - w) / (2.0 * h)).collect(),
                Some(m) => up.iter().zip(&down).zip(m).map(|((u, w), m)| (u - m * 2.0 + w) / (h * h)).collect(),
            })
        };
        let mut h = self.step(d);
        let mut first = None;
        for _ in 0..8 {
            if let Some(v) = diff(h) {
                first = Some(v);
                break;
            }
            h /= 10.0;
        }
        let gap = |x: &[C64], y: &[C64]| x.iter().zip(y).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max);
        let mut table: Vec<Vec<Vec<C64>>> = vec![vec![first?]];
        let mut best = table[0][0].clone();
        let mut err = f64::INFINITY;
        for i in 1..TABLEAU {
            h /= SHRINK;
            let Some(v) = diff(h) else { break };
            let mut row = vec![v];
            let mut fac = SHRINK * SHRINK;
            for j in 1..=i {
                let prev = &table[i - 1][j - 1];
                let next: Vec<C64> = row[j - 1].iter().zip(prev).map(|(a, b)| (a * fac - b) / (fac - 1.0)).collect();
                let e = gap(&next, &row[j - 1]).max(gap(&next, prev));
                if e <= err {
                    err = e;
                    best = next.clone();
                }
                row.push(next);
                fac *= SHRINK * SHRINK;
            }
            let worse = gap(&row[i], &table[i - 1][i - 1]) >= 2.0 * err;
            table.push(row);
            if worse {
                break;
            }
        }
        Some(best)
    }

    /// `D^4 f [a, b, c, d]`, complex `d` split into its real and imaginary parts.
    fn d4(&self, a: &[C64], b: &[C64], c: &[C64], d: &[C64]) -> Option<Vec<C64>> {
        let mut out = vec![C64::new(0.0, 0.0); self.n()];
        for (part, unit) in [
            (d.iter().map(|z| z.re).collect::<Vec<_>>(), C64::new(1.0, 0.0)),
            (d.iter().map(|z| z.im).collect(), C64::new(0.0, 1.0)),
        ] {
            if part.iter().all(|v| *v == 0.0) {
                continue;
            }
            let v = self.ridders(&part, 1, a, b, c)?;
            for (o, w) in out.iter_mut().zip(v) {
                *o += unit * w;
            }
        }
        Some(out)
    }

    /// `D^5 f [a, b, c, d, e]`: for real `v`, `w`,
    /// `D^5 [.., v, w] = (g''(v + w) - g''(v - w)) / 4` with `g''(u)` the second
    /// derivative of `D^3 f [a, b, c]` along `u`; complex `d`, `e` bilinearly.
    fn d5(&self, a: &[C64], b: &[C64], c: &[C64], d: &[C64], e: &[C64]) -> Option<Vec<C64>> {
        let parts = |z: &[C64]| -> [(Vec<f64>, C64); 2] {
            [
                (z.iter().map(|v| v.re).collect(), C64::new(1.0, 0.0)),
                (z.iter().map(|v| v.im).collect(), C64::new(0.0, 1.0)),
            ]
        };
        let mut out = vec![C64::new(0.0, 0.0); self.n()];
        for (v, uv) in parts(d) {
            for (w, uw) in parts(e) {
                if v.iter().all(|x| *x == 0.0) || w.iter().all(|x| *x == 0.0) {
                    continue;
                }
                let plus: Vec<f64> = v.iter().zip(&w).map(|(a, b)| a + b).collect();
                let minus: Vec<f64> = v.iter().zip(&w).map(|(a, b)| a - b).collect();
                let gp = self.ridders(&plus, 2, a, b, c)?;
                let gm = self.ridders(&minus, 2, a, b, c)?;
                for ((o, p), m) in out.iter_mut().zip(gp).zip(gm) {
                    *o += uv * uw * (p - m) / 4.0;
                }
            }
        }
        Some(out)
    }

    /// `D^m f` for `m = args.len()` in 2..=5.
    fn form(&self, args: &[&[C64]]) -> Option<Vec<C64>> {
        match args {
            [a, b] => Some(self.bilinear(a, b)),
            [a, b, c] => self.trilinear_at(&vec![0.0; self.n() + self.xd.len()], 0.0, a, b, c),
            [a, b, c, d] => self.d4(a, b, c, d),
            [a, b, c, d, e] => self.d5(a, b, c, d, e),
            _ => None,
        }
    }
}

fn factorial(k: usize) -> f64 {
    (1..=k).map(|i| i as f64).product()
}

/// `G_jk = j! k!` times the coefficient of `z^j zbar^k` in
/// `sum_{m >= 2} D^m f [W, ..., W] / m!`, `W` the modes `known` (by their
/// `(j, k)`): every multiset of modes whose orders add up, with the number
/// of its orderings.
fn coefficient(
    forms: &Forms,
    delays: &[f64],
    known: &[((usize, usize), Mode)],
    target: (usize, usize),
) -> Option<DVector<C64>> {
    let stacked: Vec<Vec<C64>> = known.iter().map(|(_, m)| m.stacked(delays)).collect();
    let mut total = DVector::<C64>::zeros(forms.n());
    // multisets as non-decreasing index sequences
    fn walk(
        known: &[((usize, usize), Mode)],
        target: (usize, usize),
        start: usize,
        sum: (usize, usize),
        chosen: &mut Vec<usize>,
        out: &mut Vec<Vec<usize>>,
    ) {
        if sum == target && chosen.len() >= 2 {
            out.push(chosen.clone());
        }
        if chosen.len() == 5 {
            return;
        }
        for i in start..known.len() {
            let (j, k) = known[i].0;
            let next = (sum.0 + j, sum.1 + k);
            if next.0 <= target.0 && next.1 <= target.1 && next != sum {
                chosen.push(i);
                walk(known, target, i, next, chosen, out);
                chosen.pop();
            }
        }
    }
    let mut sets = Vec::new();
    walk(known, target, 0, (0, 0), &mut Vec::new(), &mut sets);
    for set in sets {
        let m = set.len();
        // orderings of the multiset: m! / prod (multiplicity!)
        let mut mult = std::collections::BTreeMap::<usize, usize>::new();
        for &i in &set {
            *mult.entry(i).or_default() += 1;
        }
        let orderings = factorial(m) / mult.values().map(|&c| factorial(c)).product::<f64>();
        let weight: f64 = set.iter().map(|&i| factorial(known[i].0 .0) * factorial(known[i].0 .1)).product();
        let args: Vec<&[C64]> = set.iter().map(|&i| stacked[i].as_slice()).collect();
        let v = forms.form(&args)?;
        let w = orderings / factorial(m) / weight;
        for (t, x) in total.iter_mut().zip(v) {
            *t += x * w;
        }
    }
    Some(total * C64::new(factorial(target.0) * factorial(target.1), 0.0))
}

/// `-sum_k A_k tau_k^2 e^{-lambda tau_k}`.
fn second_derivative(lin: &Linearization, lambda: C64) -> DMatrix<C64> {
    let n = lin.n();
    let mut d = DMatrix::<C64>::zeros(n, n);
    for (ak, &tau) in lin.a[1..].iter().zip(&lin.delays) {
        let e = -(-lambda * tau).exp() * tau * tau;
        d += ak.map(|v| C64::new(v, 0.0)) * e;
    }
    d
}

/// `c2` at the equilibrium `x` of `params` for the eigenvectors `q`, `p`
/// (normalised as for [`super::cubic_coefficient`]) and that point's `c1`;
/// None where a system is singular or a form is not finite.
pub fn quintic_coefficient(
    model: &dyn Model,
    params: &[f64],
    x: &[f64],
    lin: &Linearization,
    omega: f64,
    q: &DVector<C64>,
    p: &DVector<C64>,
) -> Option<(C64, C64)> {
    let info = model.info();
    let forms = Forms {
        model,
        x: x.to_vec(),
        xd: model.constant_history(x),
        u: info.default_inputs(params),
        pd: model.pd(params),
    };
    let delays = &lin.delays;
    let iw = C64::new(0.0, omega);
    let solve = |lambda: C64, rhs: &DVector<C64>| {
        crate::analysis::lu::Lu::new(&lin.char_matrix(lambda)).map(|lu| lu.solve(rhs))
    };
    let ph = |v: &DVector<C64>| -> C64 { p.iter().zip(v.iter()).map(|(a, b)| a.conj() * b).sum() };
    let mode = |lambda: C64, poly: Vec<DVector<C64>>| Mode { lambda, poly };
    let q1 = mode(iw, vec![q.clone()]);
    let mut known: Vec<((usize, usize), Mode)> = vec![((1, 0), q1.clone()), ((0, 1), q1.conj())];
    // second order
    let g20 = coefficient(&forms, delays, &known, (2, 0))?;
    let g11 = coefficient(&forms, delays, &known, (1, 1))?;
    let h20 = mode(iw * 2.0, vec![solve(iw * 2.0, &g20)?]);
    let h11 = mode(C64::new(0.0, 0.0), vec![solve(C64::new(0.0, 0.0), &g11)?]);
    known.extend([((2, 0), h20.clone()), ((1, 1), h11.clone()), ((0, 2), h20.conj())]);
    // third order
    let g30 = coefficient(&forms, delays, &known, (3, 0))?;
    let g21 = coefficient(&forms, delays, &known, (2, 1))?;
    let c1 = ph(&g21) / 2.0;
    let h30 = mode(iw * 3.0, vec![solve(iw * 3.0, &g30)?]);
    // Delta(i w) v21 = G21 - 2 c1 Delta'(i w) q with p^H Delta'(i w) v21 = 0: bordered
    let n = q.len();
    let dd = lin.char_matrix_deriv(iw);
    let dq = &dd * q;
    let pd_row = p.adjoint() * &dd;
    let mut m = DMatrix::<C64>::zeros(n + 1, n + 1);
    m.view_mut((0, 0), (n, n)).copy_from(&lin.char_matrix(iw));
    for i in 0..n {
        m[(i, n)] = dq[i];
        m[(n, i)] = pd_row[i];
    }
    let mut rhs = DVector::<C64>::zeros(n + 1);
    let r21 = &g21 - &dq * (c1 * 2.0);
    rhs.rows_mut(0, n).copy_from(&r21);
    let v21 = crate::analysis::lu::Lu::new(&m)?.solve(&rhs).rows(0, n).into_owned();
    let h21 = mode(iw, vec![v21.clone(), q * (c1 * 2.0)]);
    known.extend([((3, 0), h30.clone()), ((2, 1), h21.clone()), ((1, 2), h21.conj()), ((0, 3), h30.conj())]);
    // fourth order (the two coefficients that reach z^3 zbar^2, and their conjugates)
    let g31 = coefficient(&forms, delays, &known, (3, 1))?;
    let g22 = coefficient(&forms, delays, &known, (2, 2))?;
    let d2 = lin.char_matrix_deriv(iw * 2.0);
    let v31 = solve(iw * 2.0, &(&g31 - &d2 * &h20.poly[0] * (c1 * 6.0)))?;
    let h31 = mode(iw * 2.0, vec![v31, &h20.poly[0] * (c1 * 6.0)]);
    let zero = C64::new(0.0, 0.0);
    let s = c1 + c1.conj();
    let d0 = lin.char_matrix_deriv(zero);
    let v22 = solve(zero, &(&g22 - &d0 * &h11.poly[0] * (s * 4.0)))?;
    let h22 = mode(zero, vec![v22, &h11.poly[0] * (s * 4.0)]);
    known.extend([((3, 1), h31.clone()), ((2, 2), h22), ((1, 3), h31.conj())]);
    let g32 = coefficient(&forms, delays, &known, (3, 2))?;
    let kappa = c1 + c1.conj() / 2.0;
    let c2 = ph(&g32) / 12.0 - kappa * c1 * ph(&(second_derivative(lin, iw) * q));
    (c2.re.is_finite() && c2.im.is_finite()).then_some((c1, c2))
}

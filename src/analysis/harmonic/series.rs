//! Fourier series `x = C(theta) A` with `C = [1, cos theta, ..., cos N
//! theta, sin theta, ..., sin N theta]` (Wu et al. 2021, eq. (16)): the
//! time-delay action matrix, the series' extrema, padding to more harmonics,
//! and the truncation error of a response's series (`tail`).

use nalgebra::{DMatrix, DVector};

use super::Response;

/// The action matrix `Gamma(phi)` of eq. (19): `C(theta - phi) = C(theta) Gamma(phi)`.
pub fn gamma(n: usize, phi: f64) -> DMatrix<f64> {
    let m = 2 * n + 1;
    let mut g = DMatrix::<f64>::zeros(m, m);
    g[(0, 0)] = 1.0;
    for k in 1..=n {
        let (c, s) = ((k as f64 * phi).cos(), (k as f64 * phi).sin());
        // cos k(theta - phi) = cos k theta cos k phi + sin k theta sin k phi
        // sin k(theta - phi) = sin k theta cos k phi - cos k theta sin k phi
        g[(k, k)] = c;
        g[(k, n + k)] = -s;
        g[(n + k, k)] = s;
        g[(n + k, n + k)] = c;
    }
    g
}

#[cfg(test)]
pub(super) fn basis(n: usize, theta: f64) -> (Vec<f64>, Vec<f64>) {
    let mut c = vec![0.0; 2 * n + 1];
    let mut d = vec![0.0; 2 * n + 1];
    c[0] = 1.0;
    for k in 1..=n {
        let kf = k as f64;
        c[k] = (kf * theta).cos();
        c[n + k] = (kf * theta).sin();
        d[k] = -kf * (kf * theta).sin();
        d[n + k] = kf * (kf * theta).cos();
    }
    (c, d)
}

/// The largest (`sign` = 1) or smallest (-1) value of the Fourier series
/// `c = [a0, a1..aN, b1..bN]` over a period, that of the series itself: on
/// `M = 16 N + 32` samples, every local maximum of `sign * x` within reach of
/// the best is polished by Newton on `x'(theta) = 0` (the series' own
/// derivatives) and the largest kept. Within reach: by Bernstein's
/// inequality `|x''| <= N^2 sum_k (|a_k| + |b_k|)`, so the true maximum is
/// at most `N^2 sum (|a_k| + |b_k|) (pi / M)^2 / 2` above the sample
/// nearest it, and no sample further below the best can be next to it.
pub(super) fn extremum(c: &[f64], n: usize, sign: f64) -> f64 {
    let value = |th: f64| series(c, n, th).0;
    let m = 16 * n + 32;
    let step = 2.0 * std::f64::consts::PI / m as f64;
    let samples: Vec<f64> = (0..m).map(|j| sign * value(j as f64 * step)).collect();
    let best = samples.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let spread: f64 = c[1..].iter().map(|v| v.abs()).sum();
    let reach = (n * n) as f64 * spread * (0.5 * step).powi(2) / 2.0;
    let mut top = best;
    for j in 0..m {
        let (before, here, after) = (samples[(j + m - 1) % m], samples[j], samples[(j + 1) % m]);
        if here < before || here < after || here < best - reach {
            continue;
        }
        let start = j as f64 * step;
        let (mut th, mut v) = (start, here);
        for _ in 0..8 {
            let (_, d1, d2) = series(c, n, th);
            // a maximum of sign * x needs sign * x'' < 0; stay within a sample of the start
            if !(sign * d2 < 0.0) {
                break;
            }
            let next = th - d1 / d2;
            if !next.is_finite() || (next - start).abs() > step {
                break;
            }
            let w = sign * value(next);
            if w < v {
                break;
            }
            let done = (next - th).abs() < 1e-15;
            (th, v) = (next, w);
            if done {
                break;
            }
        }
        top = top.max(v);
    }
    sign * top
}

/// The Fourier series `c = [a0, a1..aN, b1..bN]` and its first two
/// derivatives in `theta`, the harmonics by the angle-addition recurrence.
fn series(c: &[f64], n: usize, theta: f64) -> (f64, f64, f64) {
    let (s1, c1) = theta.sin_cos();
    let (mut sk, mut ck) = (0.0, 1.0);
    let (mut x, mut d1, mut d2) = (c[0], 0.0, 0.0);
    for k in 1..=n {
        (sk, ck) = (sk * c1 + ck * s1, ck * c1 - sk * s1);
        let kf = k as f64;
        let (a, b) = (c[k], c[n + k]);
        x += a * ck + b * sk;
        d1 += kf * (b * ck - a * sk);
        d2 -= kf * kf * (a * ck + b * sk);
    }
    (x, d1, d2)
}

/// The coefficients of `r` with `n` harmonics (truncated or padded with zeros).
pub(crate) fn pad(r: &Response, n: usize) -> Vec<Vec<f64>> {
    r.coefficients
        .iter()
        .map(|c| {
            let k = r.harmonics;
            let mut g = vec![0.0; 2 * n + 1];
            let m = k.min(n);
            g[..=m].copy_from_slice(&c[..=m]);
            g[n + 1..=n + m].copy_from_slice(&c[k + 1..=k + m]);
            g
        })
        .collect()
}

/// Relative size of the highest two harmonics of a response: the truncation
/// error of its series, which the branches and curves of orbits keep below
/// their `tail` option by adding harmonics.
pub(crate) fn tail(r: &Response) -> f64 {
    let n = r.harmonics;
    let mut worst: f64 = 0.0;
    for (c, amp) in r.coefficients.iter().zip(&r.amplitude) {
        let top = (n.saturating_sub(1).max(1)..=n).map(|k| c[k].hypot(c[n + k])).fold(0.0, f64::max);
        worst = worst.max(top / amp.max(1e-300));
    }
    worst
}

/// Coefficients of `a` (with `from` harmonics) padded with zeros, or cut, to
/// `to` harmonics.
pub(crate) fn pad_to(a: &[DVector<f64>], from: usize, to: usize) -> Vec<DVector<f64>> {
    a.iter()
        .map(|c| {
            let mut g = DVector::<f64>::zeros(2 * to + 1);
            let m = from.min(to);
            g.rows_mut(0, m + 1).copy_from(&c.rows(0, m + 1));
            g.rows_mut(to + 1, m).copy_from(&c.rows(from + 1, m));
            g
        })
        .collect()
}

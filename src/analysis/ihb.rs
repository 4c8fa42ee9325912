//! Periodic responses of periodically forced delay models by incremental
//! harmonic balance (Wu, Zeng, Gao 2021, eqs. (9)-(25)).
//!
//! Every state is a truncated Fourier series in `theta = omega t`,
//! `x_i = C A_i` with `C = [1, cos theta, ..., cos N theta, sin theta, ..., sin N theta]`
//! (eq. (16)); a delayed state is `C Gamma(omega tau) A_i` with the explicit
//! time-delay action matrix `Gamma` of eq. (19). The Galerkin residual of
//! `omega x' - f(t, x, x(t - tau_k), u, p)` is evaluated on `M` points of
//! the period and its Jacobian is assembled from the generated Jacobian
//! `df/dv` (not from hand-typed coefficients). Newton increments `Delta A`
//! (eq. (20) with `Delta omega = 0`) until the residual vanishes; the number
//! of harmonics is raised until the amplitude no longer changes.

use nalgebra::{DMatrix, DVector};

use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as ContinuationOptions};
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// Errors of the harmonic balance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IhbError {
    #[error("Newton did not converge (residual {0:.3e} after {1} iterations)")]
    NoConvergence(f64, usize),
    #[error("the Jacobian is singular")]
    Singular,
    #[error("the harmonics did not converge up to N = {0} (last relative change {1:.3e})")]
    Harmonics(usize, f64),
}

/// A periodic response.
#[derive(Clone, Debug)]
pub struct Response {
    /// Angular frequency of the response, rad/s.
    pub omega: f64,
    pub harmonics: usize,
    /// Fourier coefficients per state, `[a0, a1..aN, b1..bN]` (eq. (16)).
    pub coefficients: Vec<Vec<f64>>,
    /// Half peak-to-peak amplitude of every state.
    pub amplitude: Vec<f64>,
    /// Mean value of every state.
    pub mean: Vec<f64>,
}

impl Response {
    /// The states at time `t` (s), `x_i = C(omega t) A_i` (eq. (16)).
    pub fn at(&self, t: f64) -> Vec<f64> {
        let n = self.harmonics;
        let mut out: Vec<f64> = self.coefficients.iter().map(|a| a[0]).collect();
        // the harmonics once for every state, by angle addition
        let (s1, c1) = (self.omega * t).sin_cos();
        let (mut sk, mut ck) = (0.0, 1.0);
        for k in 1..=n {
            (sk, ck) = (sk * c1 + ck * s1, ck * c1 - sk * s1);
            for (x, a) in out.iter_mut().zip(&self.coefficients) {
                *x += a[k] * ck + a[n + k] * sk;
            }
        }
        out
    }

    /// Period of the response, s.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
    }
}

impl crate::analysis::floquet::PeriodicSolution for Response {
    fn period(&self) -> f64 {
        Response::period(self)
    }
    fn state_at(&self, t: f64) -> Vec<f64> {
        self.at(t)
    }
}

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
fn basis(n: usize, theta: f64) -> (Vec<f64>, Vec<f64>) {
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

/// The Galerkin form of the balance with `n` harmonics: residual and
/// Jacobian of `omega x' - f(t, x, x(t - tau_k), u, p)` tested against `C^T`
/// on `M = 8 n + 16` points of the period (eqs. (20)-(24)).
///
/// The Jacobian's blocks `sum_j w C(theta_j)^T g(theta_j) C(theta_j)` (for
/// every entry `g` of the generated `df/dv`) are not summed point by point:
/// a product of two basis functions is a sum of two harmonics of order at
/// most `2 n < M` (`cos p cos q = (cos(p - q) + cos(p + q)) / 2`, ...), so each
/// block follows exactly from the discrete Fourier sums `G_c[k], G_s[k]`
/// (`k <= 2 n`) of `g`: `O(M n)` per entry of `df/dv` instead of `O(M n^2)`.
/// A delayed block is the same block times `Gamma(omega tau_k)` (eq. (19)),
/// whose 2 x 2 rotations cost `O(n^2)`.
pub(crate) struct Balance<'m> {
    pub(crate) model: &'m dyn Model,
    pub(crate) n: usize,
    thetas: Vec<f64>,
    /// `C(theta_j)` and `C'(theta_j)`, one row of `2 n + 1` per point.
    basis: Vec<Vec<f64>>,
    dbasis: Vec<Vec<f64>>,
    /// `cos(k theta_j)`, `sin(k theta_j)` for `k = 0..=2 n`, row per point.
    cos2: Vec<Vec<f64>>,
    sin2: Vec<Vec<f64>>,
    /// `sum_j w C(theta_j)^T C'(theta_j)`: the derivative term's block.
    derivative: DMatrix<f64>,
}

/// Residual, its Jacobian in the coefficients, and the scale of the terms.
pub(crate) struct Evaluated {
    pub(crate) r: DVector<f64>,
    pub(crate) jac: DMatrix<f64>,
    pub(crate) scale: f64,
}

impl<'m> Balance<'m> {
    pub(crate) fn new(model: &'m dyn Model, n: usize) -> Self {
        let nb = 2 * n + 1;
        let m = 8 * n + 16;
        let thetas: Vec<f64> = (0..m).map(|j| 2.0 * std::f64::consts::PI * j as f64 / m as f64).collect();
        // on the uniform grid cos(k theta_j) = cos(2 pi (k j mod M) / M): one table
        let (sin_t, cos_t): (Vec<f64>, Vec<f64>) = thetas.iter().map(|th| th.sin_cos()).unzip();
        let (mut basis, mut dbasis) = (vec![vec![0.0; nb]; m], vec![vec![0.0; nb]; m]);
        for j in 0..m {
            basis[j][0] = 1.0;
            for k in 1..=n {
                let (c, sn, kf) = (cos_t[k * j % m], sin_t[k * j % m], k as f64);
                (basis[j][k], basis[j][n + k]) = (c, sn);
                (dbasis[j][k], dbasis[j][n + k]) = (-kf * sn, kf * c);
            }
        }
        let harmonics =
            |t: &[f64]| -> Vec<Vec<f64>> { (0..m).map(|j| (0..=2 * n).map(|k| t[k * j % m]).collect()).collect() };
        let (cos2, sin2) = (harmonics(&cos_t), harmonics(&sin_t));
        let w = 2.0 / m as f64;
        let mut derivative = DMatrix::<f64>::zeros(nb, nb);
        for (c, d) in basis.iter().zip(&dbasis) {
            for q in 0..nb {
                for s in 0..nb {
                    derivative[(q, s)] += w * c[q] * d[s];
                }
            }
        }
        Balance { model, n, thetas, basis, dbasis, cos2, sin2, derivative }
    }

    pub(crate) fn nb(&self) -> usize {
        2 * self.n + 1
    }

    /// `sum_j w C(theta_j)^T g_j C(theta_j)` from the values `g_j`, subtracted
    /// (times `sign`) into the block of `jm` at (`row`, `col`), its columns
    /// rotated by `Gamma(phi)` when `phi` is given.
    fn add_block(&self, jm: &mut DMatrix<f64>, row: usize, col: usize, g: &[f64], sign: f64, phi: Option<f64>) {
        let n = self.n;
        let w = 2.0 / self.thetas.len() as f64;
        let mut gc = vec![0.0; 2 * n + 1];
        let mut gs = vec![0.0; 2 * n + 1];
        for (j, &gj) in g.iter().enumerate() {
            if gj != 0.0 {
                for k in 0..=2 * n {
                    gc[k] += gj * self.cos2[j][k];
                    gs[k] += gj * self.sin2[j][k];
                }
            }
        }
        if gc.iter().chain(&gs).all(|&v| v == 0.0) {
            return;
        }
        // sin of a negative order is minus that of the positive one
        let s_of = |k: i64| if k >= 0 { gs[k as usize] } else { -gs[(-k) as usize] };
        let nb = 2 * n + 1;
        let mut b = DMatrix::<f64>::zeros(nb, nb);
        b[(0, 0)] = gc[0];
        for q in 1..=n {
            b[(0, q)] = gc[q];
            b[(q, 0)] = gc[q];
            b[(0, n + q)] = gs[q];
            b[(n + q, 0)] = gs[q];
        }
        for p in 1..=n {
            for q in 1..=n {
                let (d, s) = ((p as i64 - q as i64).unsigned_abs() as usize, p + q);
                b[(p, q)] = 0.5 * (gc[d] + gc[s]);
                b[(n + p, n + q)] = 0.5 * (gc[d] - gc[s]);
                // cos p sin q = (sin(p + q) - sin(p - q)) / 2; sin p cos q = (sin(p + q) + sin(p - q)) / 2
                b[(p, n + q)] = 0.5 * (gs[s] - s_of(p as i64 - q as i64));
                b[(n + p, q)] = 0.5 * (gs[s] + s_of(p as i64 - q as i64));
            }
        }
        if let Some(phi) = phi {
            // B Gamma(phi): columns k and n + k mix by the rotation of eq. (19)
            for k in 1..=n {
                let (c, sn) = ((k as f64 * phi).cos(), (k as f64 * phi).sin());
                for r in 0..nb {
                    let (x, y) = (b[(r, k)], b[(r, n + k)]);
                    b[(r, k)] = x * c + y * sn;
                    b[(r, n + k)] = -x * sn + y * c;
                }
            }
        }
        let mut view = jm.view_mut((row, col), (nb, nb));
        view += b * (sign * w);
    }

    /// At coefficients `a` (state-major, `[a0, a1..aN, b1..bN]` per state),
    /// angular frequency `omega` and parameters `p`; `jac` only when asked.
    pub(crate) fn eval(&self, p: &[f64], omega: f64, a: &[DVector<f64>], jac: bool) -> Evaluated {
        let info = self.model.info();
        let ns = info.n_states();
        let nk = info.n_delays();
        let nb = self.nb();
        let m = self.thetas.len();
        let pd = self.model.pd(p);
        let u = info.default_inputs();
        let phis: Vec<f64> = info.delays.iter().map(|&i| omega * p[i]).collect();
        let unknowns = ns * nb;
        let mut r = DVector::<f64>::zeros(unknowns);
        let mut scale: f64 = 0.0;
        let w = 2.0 / m as f64;
        // the Jacobian's entries at every point: g[(row, col)][j]
        let mut g = if jac { vec![vec![0.0; m]; ns * ns * (nk + 1)] } else { Vec::new() };
        let dot = |c: &[f64], v: &DVector<f64>| c.iter().zip(v.as_slice()).map(|(x, y)| x * y).sum::<f64>();
        let mut x = vec![0.0; ns];
        let mut xd = vec![0.0; ns * nk];
        let mut f = vec![0.0; ns];
        // the delayed coefficients Gamma(omega tau_k) A_i (eq. (19)), once:
        // C(theta_j - phi) A_i = C(theta_j) Gamma(phi) A_i
        let n = self.n;
        let delayed: Vec<Vec<DVector<f64>>> = phis
            .iter()
            .map(|&phi| {
                a.iter()
                    .map(|ai| {
                        let mut g = ai.clone();
                        for k in 1..=n {
                            let (sn, cs) = (k as f64 * phi).sin_cos();
                            (g[k], g[n + k]) = (ai[k] * cs - ai[n + k] * sn, ai[k] * sn + ai[n + k] * cs);
                        }
                        g
                    })
                    .collect()
            })
            .collect();
        for j in 0..m {
            let t = self.thetas[j] / omega;
            let (c, d) = (&self.basis[j], &self.dbasis[j]);
            for i in 0..ns {
                x[i] = dot(c, &a[i]);
            }
            for (k, dk) in delayed.iter().enumerate() {
                for i in 0..ns {
                    xd[k * ns + i] = dot(c, &dk[i]);
                }
            }
            self.model.rhs(t, &x, &xd, &u, &pd, &mut f);
            if jac {
                let jv = self.model.jacobian_v(t, &x, &xd, &u, &pd);
                for (e, gv) in g.iter_mut().enumerate() {
                    let (i, col) = (e / (ns * (nk + 1)), e % (ns * (nk + 1)));
                    gv[j] = jv[(i, col)];
                }
            }
            for i in 0..ns {
                let dx = omega * dot(d, &a[i]);
                let res = dx - f[i];
                scale = scale.max(f[i].abs()).max(dx.abs());
                for q in 0..nb {
                    r[i * nb + q] += c[q] * w * res;
                }
            }
        }
        let mut jm = if jac { DMatrix::<f64>::zeros(unknowns, unknowns) } else { DMatrix::zeros(0, 0) };
        if jac {
            for i in 0..ns {
                // omega sum w C^T C' for the state's own derivative
                let mut view = jm.view_mut((i * nb, i * nb), (nb, nb));
                view += &self.derivative * omega;
                for l in 0..ns {
                    self.add_block(&mut jm, i * nb, l * nb, &g[i * ns * (nk + 1) + l], -1.0, None);
                    for (k, &phi) in phis.iter().enumerate() {
                        let e = i * ns * (nk + 1) + (k + 1) * ns + l;
                        self.add_block(&mut jm, i * nb, l * nb, &g[e], -1.0, Some(phi));
                    }
                }
            }
        }
        Evaluated { r, jac: jm, scale }
    }
}

pub(crate) fn flat(a: &[DVector<f64>]) -> DVector<f64> {
    DVector::from_iterator(a.iter().map(|v| v.len()).sum(), a.iter().flat_map(|v| v.iter().copied()))
}

pub(crate) fn unflat(y: &DVector<f64>, ns: usize, nb: usize) -> Vec<DVector<f64>> {
    (0..ns).map(|i| y.rows(i * nb, nb).into_owned()).collect()
}

/// Harmonic balance with `n` harmonics at angular frequency `omega` (the
/// forcing's), Newton from `guess` (zero coefficients when `None`).
pub fn solve(
    model: &dyn Model,
    p: &[f64],
    omega: f64,
    n: usize,
    guess: Option<&[Vec<f64>]>,
) -> Result<Response, IhbError> {
    let ns = model.info().n_states();
    let bal = Balance::new(model, n);
    let nb = bal.nb();
    let mut a: Vec<DVector<f64>> = match guess {
        Some(g) => g.iter().map(|v| DVector::from_column_slice(v)).collect(),
        None => vec![DVector::zeros(nb); ns],
    };
    let mut last = f64::INFINITY;
    for it in 0..50 {
        let e = bal.eval(p, omega, &a, true);
        let norm = e.r.amax();
        last = norm;
        if norm <= 1e-12 * e.scale.max(1e-300) {
            return Ok(finish(model, omega, n, a));
        }
        let mut delta = e.jac.lu().solve(&(-&e.r)).ok_or(IhbError::Singular)?;
        // backtracking: halve the increment while it does not reduce the residual
        let step = |a: &[DVector<f64>], d: &DVector<f64>, s: f64| -> Vec<DVector<f64>> {
            (0..ns).map(|i| &a[i] + d.rows(i * nb, nb) * s).collect()
        };
        let mut s = 1.0;
        while s > 1.0 / 64.0 && bal.eval(p, omega, &step(&a, &delta, s), false).r.norm() >= e.r.norm() {
            s /= 2.0;
        }
        delta *= s;
        a = step(&a, &delta, 1.0);
        if it > 0 && delta.amax() <= 1e-14 * a.iter().map(|v| v.amax()).fold(1e-300, f64::max) {
            return Ok(finish(model, omega, n, a));
        }
    }
    Err(IhbError::NoConvergence(last, 50))
}

/// Central difference of the residual in one scalar (`omega` or a parameter).
pub(crate) fn column(bal: &Balance, p: &[f64], omega: f64, a: &[DVector<f64>], which: Extra, h: f64) -> DVector<f64> {
    let at = |s: f64| {
        let (mut q, mut w) = (p.to_vec(), omega);
        match which {
            Extra::Omega { forcing } => {
                w += s;
                if let Some(fi) = forcing {
                    q[fi] = w / (2.0 * std::f64::consts::PI);
                }
            }
            Extra::Param(i) => q[i] += s,
        }
        bal.eval(&q, w, a, false).r
    };
    (at(h) - at(-h)) / (2.0 * h)
}

#[derive(Clone, Copy)]
pub(crate) enum Extra {
    /// The response frequency; for a forced model also the forcing parameter (Hz).
    Omega {
        forcing: Option<usize>,
    },
    Param(usize),
}

pub(crate) fn finish(model: &dyn Model, omega: f64, n: usize, a: Vec<DVector<f64>>) -> Response {
    let ns = model.info().n_states();
    let amplitude = (0..ns)
        .map(|i| {
            let c = a[i].as_slice();
            (extremum(c, n, 1.0) - extremum(c, n, -1.0)) / 2.0
        })
        .collect();
    Response {
        omega,
        harmonics: n,
        mean: a.iter().map(|v| v[0]).collect(),
        coefficients: a.into_iter().map(|v| v.iter().copied().collect()).collect(),
        amplitude,
    }
}

/// The largest (`sign` = 1) or smallest (-1) value of the Fourier series
/// `c = [a0, a1..aN, b1..bN]` over a period, that of the series itself: on
/// `M = 16 N + 32` samples, every local maximum of `sign * x` within reach of
/// the best is polished by Newton on `x'(theta) = 0` (the series' own
/// derivatives) and the largest kept. Within reach: by Bernstein's
/// inequality `|x''| <= N^2 sum_k (|a_k| + |b_k|)`, so the true maximum is
/// at most `N^2 sum (|a_k| + |b_k|) (pi / M)^2 / 2` above the sample
/// nearest it, and no sample further below the best can be next to it.
fn extremum(c: &[f64], n: usize, sign: f64) -> f64 {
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

/// `n` harmonics reached from one, each solve started from the last (more
/// robust than starting with all of them from rest).
fn ramp(model: &dyn Model, p: &[f64], omega: f64, n: usize) -> Result<Response, IhbError> {
    let mut r = solve(model, p, omega, 1, None)?;
    for k in 2..=n {
        r = solve(model, p, omega, k, Some(&pad(&r, k)))?;
    }
    Ok(r)
}

/// Raises the number of harmonics from 1 until the amplitude of every state
/// changes by less than `tol` (relative), continuing each solve from the last.
pub fn converged(
    model: &dyn Model,
    p: &[f64],
    omega: f64,
    tol: f64,
    max_harmonics: usize,
) -> Result<Response, IhbError> {
    let mut prev: Option<Response> = None;
    let mut change = f64::INFINITY;
    for n in 1..=max_harmonics {
        let guess = prev.as_ref().map(|r| pad(r, n));
        let r = solve(model, p, omega, n, guess.as_deref())?;
        if let Some(pr) = &prev {
            change = r
                .amplitude
                .iter()
                .zip(&pr.amplitude)
                .map(|(a, b)| (a - b).abs() / a.abs().max(1e-300))
                .fold(0.0, f64::max);
            if change < tol {
                return Ok(r);
            }
        }
        prev = Some(r);
    }
    Err(IhbError::Harmonics(max_harmonics, change))
}

/// One point of a frequency sweep.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    /// Forcing frequency, Hz.
    pub frequency: f64,
    pub response: Response,
}

/// Periodic responses along the forcing frequency `f` (Hz) of a model whose
/// parameter `f_index` is that frequency, each solve started from the
/// previous one (natural continuation; turning points need the arc-length
/// method of eq. (25), not done here).
pub fn sweep(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    frequencies: &[f64],
    harmonics: usize,
) -> Result<Vec<SweepPoint>, IhbError> {
    let mut out: Vec<SweepPoint> = Vec::new();
    for &f in frequencies {
        let q = with(p, f_index, f);
        let omega = 2.0 * std::f64::consts::PI * f;
        let guess = out.last().map(|s| s.response.coefficients.clone());
        let r = solve(model, &q, omega, harmonics, guess.as_deref())?;
        out.push(SweepPoint { frequency: f, response: r });
    }
    Ok(out)
}

/// Settings of the arc-length continuation.
#[derive(Clone, Copy, Debug)]
pub struct TraceOptions {
    /// Harmonics (fixed along the branch).
    pub harmonics: usize,
    /// First and largest step in scaled arc length (frequency scaled by the
    /// range, coefficients by their size at the start).
    pub step: f64,
    pub max_step: f64,
    /// Stop after this many points.
    pub max_points: usize,
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions { harmonics: 4, step: 0.01, max_step: 0.05, max_points: 2000 }
    }
}

/// Amplitude-frequency curve of the periodic response from `f_lo` to `f_hi`
/// (Hz, the model's parameter `f_index`) by pseudo-arc-length continuation:
/// eq. (25), `K_mc Delta A = R + R_mc Delta omega`, closed by the
/// arc-length condition `t . (y - y_pred) = 0` on `y = (A, omega)` so that
/// the curve is followed through turning points, where the frequency
/// alone cannot parameterise it. `R_mc` (the residual's derivative in
/// `omega`, which also moves the forcing) is a central difference of the
/// residual; `K_mc` is assembled from the generated Jacobian.
pub fn trace(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    f_lo: f64,
    f_hi: f64,
    opts: TraceOptions,
) -> Result<Vec<SweepPoint>, IhbError> {
    use std::f64::consts::PI;
    let n = opts.harmonics;
    let curve = FrequencyCurve {
        bal: Balance::new(model, n),
        p,
        f_index,
        omega_scale: 2.0 * PI * (f_hi - f_lo).abs().max(1e-9),
    };
    let first = ramp(model, &with(p, f_index, f_lo), 2.0 * PI * f_lo, n)?;
    let a: Vec<DVector<f64>> = first.coefficients.iter().map(|v| DVector::from_column_slice(v)).collect();
    let start = curve.pack(&a, 2.0 * PI * f_lo);
    let dim = start.len();
    let dir = (f_hi - f_lo).signum();
    // the first tangent points towards f_hi
    let mut towards = DVector::<f64>::zeros(dim);
    towards[dim - 1] = dir * curve.omega_scale * curve.omega_scale;
    let copts = ContinuationOptions {
        step: opts.step,
        max_step: opts.max_step,
        max_points: opts.max_points,
        ..Default::default()
    };
    let points = continuation::follow(&curve, start, &towards, copts, |y| {
        let f = y[dim - 1] / (2.0 * PI);
        if (f - f_hi) * dir >= 0.0 || (f - f_lo) * dir < -(f_hi - f_lo).abs() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    })
    .map_err(|e| match e {
        continuation::ContinuationError::Singular => IhbError::Singular,
        _ => IhbError::NoConvergence(f64::NAN, copts.iterations),
    })?;
    Ok(points
        .iter()
        .enumerate()
        .map(|(k, y)| {
            let (a, omega) = curve.unpack(y);
            let frequency = if k == 0 { f_lo } else { omega / (2.0 * PI) };
            SweepPoint { frequency, response: finish(model, omega, n, a) }
        })
        .collect())
}

/// The amplitude-frequency curve as a [`Curve`] in `y = (A, omega)`:
/// eq. (25)'s `[K_mc, R_mc]` as the Jacobian.
struct FrequencyCurve<'a, 'm> {
    bal: Balance<'m>,
    p: &'a [f64],
    f_index: usize,
    /// Scale of omega: the range, rad/s.
    omega_scale: f64,
}

impl FrequencyCurve<'_, '_> {
    fn pack(&self, a: &[DVector<f64>], omega: f64) -> DVector<f64> {
        let m = a.len() * self.bal.nb();
        let mut y = DVector::<f64>::zeros(m + 1);
        y.rows_mut(0, m).copy_from(&flat(a));
        y[m] = omega;
        y
    }

    fn unpack(&self, y: &DVector<f64>) -> (Vec<DVector<f64>>, f64) {
        let m = y.len() - 1;
        let nb = self.bal.nb();
        (unflat(&y.rows(0, m).into_owned(), m / nb, nb), y[m])
    }
}

impl Curve for FrequencyCurve<'_, '_> {
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
        let (a, omega) = self.unpack(y);
        if !(omega > 0.0) {
            return None;
        }
        let q = with(self.p, self.f_index, omega / (2.0 * std::f64::consts::PI));
        let e = self.bal.eval(&q, omega, &a, true);
        let m = y.len() - 1;
        let mut j = DMatrix::<f64>::zeros(m, m + 1);
        j.columns_mut(0, m).copy_from(&e.jac);
        let h = 1e-6 * omega.abs().max(1.0);
        let col = column(&self.bal, &q, omega, &a, Extra::Omega { forcing: Some(self.f_index) }, h);
        j.set_column(m, &col);
        Some(Evaluation { residual: e.r, jacobian: j, tolerance: 1e-11 * e.scale.max(1e-300) })
    }

    /// Each state's coefficients by their current size, omega by the range.
    fn scales(&self, y: &DVector<f64>) -> DVector<f64> {
        let (a, _) = self.unpack(y);
        let mut sc = DVector::<f64>::zeros(y.len());
        coefficient_scales(&a, &mut sc);
        sc[y.len() - 1] = self.omega_scale;
        sc
    }
}

/// Continuation scales of Fourier coefficients: each state's by the size of
/// its harmonics (at least 1e-6 of the largest state's), into `sc[..ns * nb]`.
pub(crate) fn coefficient_scales(a: &[DVector<f64>], sc: &mut DVector<f64>) {
    let nb = a.first().map_or(1, |v| v.len());
    let harmonics = |v: &DVector<f64>| if nb > 1 { v.rows(1, nb - 1).amax() } else { v.amax() };
    let biggest = a.iter().map(harmonics).fold(0.0, f64::max).max(1e-300);
    for (i, ai) in a.iter().enumerate() {
        let s = harmonics(ai).max(1e-6 * biggest);
        sc.rows_mut(i * nb, nb).fill(s);
    }
}

/// [`trace`] with the number of harmonics chosen by a convergence check:
/// starting from `opts.harmonics`, raised by two until the point of largest
/// amplitude, re-solved with two more harmonics, changes no state's
/// amplitude by more than `tol` (relative); at most `max_harmonics`.
#[allow(clippy::too_many_arguments)]
pub fn trace_converged(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    f_lo: f64,
    f_hi: f64,
    tol: f64,
    max_harmonics: usize,
    opts: TraceOptions,
) -> Result<Vec<SweepPoint>, IhbError> {
    let mut n = opts.harmonics.max(1);
    let mut change = f64::INFINITY;
    while n <= max_harmonics {
        let tr = trace(model, p, f_index, f_lo, f_hi, TraceOptions { harmonics: n, ..opts })?;
        let Some(big) = tr.iter().max_by(|a, b| a.response.amplitude[0].total_cmp(&b.response.amplitude[0])) else {
            return Ok(tr);
        };
        let q = with(p, f_index, big.frequency);
        let finer = solve(model, &q, big.response.omega, n + 2, Some(&pad(&big.response, n + 2)))?;
        change = finer
            .amplitude
            .iter()
            .zip(&big.response.amplitude)
            .map(|(a, b)| (a - b).abs() / a.abs().max(1e-300))
            .fold(0.0, f64::max);
        if change < tol {
            return Ok(tr);
        }
        n += 2;
    }
    Err(IhbError::Harmonics(max_harmonics, change))
}

/// Rotates the time origin so that the first harmonic of `state` is a pure cosine.
pub(crate) fn phase_shift(r: &Response, state: usize) -> Vec<DVector<f64>> {
    let n = r.harmonics;
    let c = &r.coefficients[state];
    let phi = c[n + 1].atan2(c[1]);
    r.coefficients
        .iter()
        .map(|v| {
            let mut w = DVector::from_column_slice(v);
            for k in 1..=n {
                let (cs, sn) = ((k as f64 * phi).cos(), (k as f64 * phi).sin());
                w[k] = v[k] * cs + v[n + k] * sn;
                w[n + k] = -v[k] * sn + v[n + k] * cs;
            }
            w
        })
        .collect()
}

/// Coefficients, angular frequency (rad/s) and parameters of a solution with
/// the frequency (and possibly a parameter) among the unknowns.
pub(crate) type FreeSolution = (Vec<DVector<f64>>, f64, Vec<f64>);

/// Newton on the balance with some coefficients pinned and `omega` and
/// possibly one parameter free; `pinned` are indices into the flattened
/// coefficients. Returns coefficients, omega and the parameter vector.
pub(crate) fn solve_free(
    bal: &Balance,
    p: &[f64],
    mut a: Vec<DVector<f64>>,
    mut omega: f64,
    pinned: &[usize],
    param: Option<usize>,
) -> Result<FreeSolution, IhbError> {
    let ns = bal.model.info().n_states();
    let nb = bal.nb();
    let free: Vec<usize> = (0..ns * nb).filter(|k| !pinned.contains(k)).collect();
    let mut q = p.to_vec();
    let mut last = f64::INFINITY;
    for _ in 0..40 {
        let e = bal.eval(&q, omega, &a, true);
        last = e.r.amax();
        if last <= 1e-11 * e.scale.max(1e-300) {
            return Ok((a, omega, q));
        }
        let cols = free.len() + 1 + usize::from(param.is_some());
        let mut j = DMatrix::<f64>::zeros(ns * nb, cols);
        for (c, &k) in free.iter().enumerate() {
            j.set_column(c, &e.jac.column(k));
        }
        j.set_column(
            free.len(),
            &column(bal, &q, omega, &a, Extra::Omega { forcing: None }, 1e-6 * omega.abs().max(1.0)),
        );
        if let Some(pi) = param {
            j.set_column(free.len() + 1, &column(bal, &q, omega, &a, Extra::Param(pi), 1e-6 * q[pi].abs().max(1e-6)));
        }
        if j.nrows() != j.ncols() {
            return Err(IhbError::Singular);
        }
        let d = j.lu().solve(&(-&e.r)).ok_or(IhbError::Singular)?;
        for (c, &k) in free.iter().enumerate() {
            a[k / nb][k % nb] += d[c];
        }
        omega += d[free.len()];
        if let Some(pi) = param {
            q[pi] += d[free.len() + 1];
        }
        if !(omega > 0.0) || q.iter().any(|v| !v.is_finite()) {
            return Err(IhbError::NoConvergence(last, 40));
        }
    }
    Err(IhbError::NoConvergence(last, 40))
}

/// A periodic orbit of an autonomous model (ODE or delay) by harmonic
/// balance with the frequency unknown (the `R_mc Delta omega` term of
/// eq. (25)) and the phase fixed by a zero sine coefficient of the first
/// harmonic of `state`. `guess` is a nearby response, e.g. fitted to a
/// simulation.
pub fn orbit(model: &dyn Model, p: &[f64], guess: &Response, state: usize) -> Result<Response, IhbError> {
    let n = guess.harmonics;
    let bal = Balance::new(model, n);
    let nb = bal.nb();
    let a = phase_shift(guess, state);
    let (a, omega, _) = solve_free(&bal, p, a, guess.omega, &[state * nb + n + 1], None)?;
    Ok(finish(model, omega, n, a))
}

/// The first-harmonic guess of the orbit near a Hopf point: the equilibrium
/// plus `amplitude * Re(q / q_state e^(i theta))`, so that `state` has the
/// cosine coefficient `amplitude` and no sine part.
pub fn hopf_guess(hopf: &crate::analysis::hopf::HopfPoint, state: usize, amplitude: f64, harmonics: usize) -> Response {
    let n = harmonics;
    let coefficients: Vec<Vec<f64>> = (0..hopf.q.len())
        .map(|i| {
            let r = hopf.q[i] / hopf.q[state];
            let mut c = vec![0.0; 2 * n + 1];
            c[0] = hopf.equilibrium[i];
            c[1] = amplitude * r.re;
            c[n + 1] = -amplitude * r.im;
            c
        })
        .collect();
    Response { omega: hopf.omega, harmonics: n, coefficients, amplitude: vec![], mean: vec![] }
}

/// One point of a branch of periodic orbits.
#[derive(Clone, Debug)]
pub struct BranchPoint {
    /// Value of the continuation parameter.
    pub param: f64,
    pub response: Response,
}

/// The branch of periodic orbits born at a Hopf point, continued in its
/// parameter with the first-harmonic amplitude of `state` as the control
/// increment (sec. 3: "we could choose the amplitude of a certain harmonic
/// ... as the control increment"): for each value in `amplitudes` (the
/// cosine coefficient of `state`, in its unit) the coefficients, the
/// frequency and the parameter are solved for. Started from the Hopf
/// eigenvector and the normal form's amplitude law.
pub fn branch(
    model: &dyn Model,
    hopf: &crate::analysis::hopf::HopfPoint,
    state: usize,
    amplitudes: &[f64],
    harmonics: usize,
) -> Result<Vec<BranchPoint>, IhbError> {
    let n = harmonics;
    let bal = Balance::new(model, n);
    let nb = bal.nb();
    let mut out: Vec<BranchPoint> = Vec::new();
    let mut prev: Option<(Vec<DVector<f64>>, f64, f64)> = None;
    for &amp in amplitudes {
        let (mut a, omega, mu) = match &prev {
            Some((a, w, mu)) => (a.clone(), *w, *mu),
            None => {
                let a: Vec<DVector<f64>> = hopf_guess(hopf, state, amp, n)
                    .coefficients
                    .iter()
                    .map(|c| DVector::from_column_slice(c))
                    .collect();
                // half peak-to-peak of `state` ~ amplitude[state] sqrt|mu - mu_c|
                let d = (amp / hopf.amplitude[state].max(1e-300)).powi(2);
                let mu = hopf.critical + if hopf.above { d } else { -d };
                (a, hopf.omega, mu)
            }
        };
        // scale the first harmonic of the guess to the new amplitude
        let s = amp / a[state][1];
        if s.is_finite() && prev.is_some() {
            for v in a.iter_mut() {
                for k in 1..nb {
                    v[k] *= s;
                }
            }
        }
        a[state][1] = amp;
        a[state][n + 1] = 0.0;
        let mut p = hopf.params.clone();
        p[hopf.param_index] = mu;
        let (a, omega, q) =
            solve_free(&bal, &p, a, omega, &[state * nb + 1, state * nb + n + 1], Some(hopf.param_index))?;
        let mu = q[hopf.param_index];
        out.push(BranchPoint { param: mu, response: finish(model, omega, n, a.clone()) });
        prev = Some((a, omega, mu));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::{basis, extremum, Balance, DVector};
    use crate::dynamics::models;

    /// The extrema of random Fourier series (1 to 24 harmonics, coefficients
    /// decaying or not, sharp peaks among them) are at least the largest and
    /// smallest of 200 000 samples of the series evaluated independently
    /// (`basis`), and within rounding of them: sampling is below the true
    /// maximum, the polished value is a value of the series.
    #[test]
    fn extremum_is_the_series_own() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(16);
        for case in 0..60 {
            let n = rng.random_range(1..=24);
            let decay: f64 = if case % 3 == 0 { 1.0 } else { rng.random_range(0.3..0.9) };
            let c: Vec<f64> = (0..2 * n + 1)
                .map(|i| {
                    let k = if i == 0 { 0 } else { (i - 1) % n + 1 };
                    rng.random_range(-1.0..1.0) * decay.powi(k as i32)
                })
                .collect();
            let samples = 200_000;
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for j in 0..samples {
                let (b, _) = basis(n, j as f64 * 2.0 * std::f64::consts::PI / samples as f64);
                let v: f64 = b.iter().zip(&c).map(|(x, y)| x * y).sum();
                (lo, hi) = (lo.min(v), hi.max(v));
            }
            let scale: f64 = c.iter().map(|v| v.abs()).sum();
            let (max, min) = (extremum(&c, n, 1.0), extremum(&c, n, -1.0));
            assert!(max >= hi - 1e-13 * scale && max - hi < 1e-6 * scale, "case {case}: max {max} vs sampled {hi}");
            assert!(min <= lo + 1e-13 * scale && lo - min < 1e-6 * scale, "case {case}: min {min} vs sampled {lo}");
        }
    }

    /// The Jacobian assembled from Fourier sums equals central differences of
    /// the residual (summed point by point) for an ODE and a delay model, at
    /// coefficients that decay like an orbit's.
    #[test]
    fn jacobian_equals_differences_of_the_residual() {
        for (name, variant, omega) in
            [("beam_mode", None, 20.0), ("delayed_pd", Some("paper"), 20.3), ("aero_lift", Some("paper"), 62.8)]
        {
            let m = models::find(name, variant).unwrap();
            let info = m.info();
            let p = info.default_params();
            let x0 = m.equilibrium_point(&m.pd(&p));
            let n = 5;
            let bal = Balance::new(m, n);
            let nb = bal.nb();
            let mut seed = 0x9e37_79b9_7f4a_7c15u64;
            let mut rnd = || {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let a: Vec<DVector<f64>> = (0..info.n_states())
                .map(|i| {
                    let size = 1e-3 * x0[i].abs().max(1e-3);
                    DVector::from_fn(nb, |k, _| {
                        let order = if k == 0 { 0 } else { (k - 1) % n + 1 };
                        if k == 0 {
                            x0[i]
                        } else {
                            size * rnd() * 0.5f64.powi(order as i32)
                        }
                    })
                })
                .collect();
            let e = bal.eval(&p, omega, &a, true);
            for i in 0..info.n_states() {
                for k in 0..nb {
                    // a step on the scale of the state's harmonics: both the
                    // truncation (h^2) and the rounding (1/h) errors stay below 1e-6
                    let h = 1e-4 * a[i].rows(1, nb - 1).amax();
                    let (mut up, mut dn) = (a.clone(), a.clone());
                    up[i][k] += h;
                    dn[i][k] -= h;
                    let col = (bal.eval(&p, omega, &up, false).r - bal.eval(&p, omega, &dn, false).r) / (2.0 * h);
                    let scale = col.amax().max(e.jac.column(i * nb + k).amax()).max(1e-300);
                    let diff = (&col - e.jac.column(i * nb + k)).amax() / scale;
                    assert!(diff < 1e-6, "{name}: column ({i}, {k}) differs by {diff:e}");
                }
            }
        }
    }
}

//! The Galerkin balance of `omega x' - f(t, x, x(t - tau_k), u, p)` on the
//! harmonics (Wu et al. 2021, eqs. (20)-(24)) and Newton on it at a fixed
//! frequency.

use nalgebra::{DMatrix, DVector};

use super::series::extremum;
use super::{IhbError, Response};
use crate::dynamics::model::{At, Model};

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
        let u = info.default_inputs(p);
        let phis: Vec<f64> = info.delay_values(p).iter().map(|tau| omega * tau).collect();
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
        let delayed = self.delayed(&phis, a);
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
            self.model.rhs(At { t, x: &x, xd: &xd, u: &u, pd: &pd }, &mut f);
            if jac {
                let jv = self.model.jacobian_v(At { t, x: &x, xd: &xd, u: &u, pd: &pd });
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

impl Balance<'_> {
    /// The residual's derivative in `omega`, exactly:
    /// `sum_j w C_j^T (C'_j a_i - sum_k df_i/dx(t - tau_k) dx(t - tau_k)/domega)`,
    /// where the delayed state `x(theta_j - omega tau_k)` moves with omega by
    /// `-tau_k x'(theta_j - omega tau_k)` (the derivative in theta of the
    /// delayed series). A central difference of the residual is exact only
    /// to about 1e-10 of it, which is the noise floor of anything made of
    /// this column (the fold of cycles' test function).
    /// The delayed coefficients Gamma(phi_k) A_i of every delay's phase
    /// `phi_k = omega tau_k` (eq. (19)): C(theta - phi) A_i = C(theta) Gamma(phi) A_i,
    /// each harmonic's cosine and sine rotated by k phi.
    fn delayed(&self, phis: &[f64], a: &[DVector<f64>]) -> Vec<Vec<DVector<f64>>> {
        let n = self.n;
        phis.iter()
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
            .collect()
    }

    pub(crate) fn omega_column(&self, p: &[f64], omega: f64, a: &[DVector<f64>]) -> DVector<f64> {
        let info = self.model.info();
        let (ns, nk, nb) = (info.n_states(), info.n_delays(), self.nb());
        let m = self.thetas.len();
        let pd = self.model.pd(p);
        let u = info.default_inputs(p);
        let taus: Vec<f64> = info.delay_values(p);
        let w = 2.0 / m as f64;
        let dot = |c: &[f64], v: &DVector<f64>| c.iter().zip(v.as_slice()).map(|(x, y)| x * y).sum::<f64>();
        let phis: Vec<f64> = taus.iter().map(|tau| omega * tau).collect();
        let delayed = self.delayed(&phis, a);
        let mut col = DVector::<f64>::zeros(ns * nb);
        let (mut x, mut xd, mut dxd) = (vec![0.0; ns], vec![0.0; ns * nk], vec![0.0; ns * nk]);
        for j in 0..m {
            let t = self.thetas[j] / omega;
            let (c, d) = (&self.basis[j], &self.dbasis[j]);
            for i in 0..ns {
                x[i] = dot(c, &a[i]);
            }
            for (k, dk) in delayed.iter().enumerate() {
                for i in 0..ns {
                    xd[k * ns + i] = dot(c, &dk[i]);
                    dxd[k * ns + i] = -taus[k] * dot(d, &dk[i]);
                }
            }
            let jv = if nk > 0 { Some(self.model.jacobian_v(At { t, x: &x, xd: &xd, u: &u, pd: &pd })) } else { None };
            for i in 0..ns {
                let mut term = dot(d, &a[i]);
                if let Some(jv) = &jv {
                    for k in 0..nk {
                        for l in 0..ns {
                            term -= jv[(i, (k + 1) * ns + l)] * dxd[k * ns + l];
                        }
                    }
                }
                for q in 0..nb {
                    col[i * nb + q] += c[q] * w * term;
                }
            }
        }
        col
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
        crate::dynamics::interrupt::check();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The exact omega column against Richardson-extrapolated central
    /// differences of the residual, on a model with two delays.
    #[test]
    fn omega_column_equals_the_difference_quotient() {
        let m = crate::dynamics::models::find("aero_lift", None).unwrap();
        let p = m.info().default_params();
        let n = 5;
        let bal = Balance::new(m, n);
        let nb = bal.nb();
        let a: Vec<DVector<f64>> = (0..m.info().n_states())
            .map(|i| {
                DVector::from_fn(nb, |k, _| if k == 0 { 1e-2 * (i + 1) as f64 } else { 1e-3 / (k * k + i + 1) as f64 })
            })
            .collect();
        let omega = 11.0;
        let exact = bal.omega_column(&p, omega, &a);
        let diff = |h: f64| column(&bal, &p, omega, &a, Extra::Omega { forcing: None }, h);
        let rich = (diff(1e-2) * 4.0 - diff(2e-2)) / 3.0;
        let err = (&exact - &rich).amax() / exact.amax();
        assert!(err < 1e-9, "relative difference {err:e}");
    }
}

//! The Galerkin balance of `omega x' - f(t, x, x(t - tau_k), u, p)` on the
//! harmonics (Wu et al. 2021, eqs. (20)-(24)) and Newton on it at a fixed
//! frequency.

use nalgebra::{DMatrix, DVector};

use super::series::extremum;
use super::{IhbError, Response};
use crate::dynamics::model::{At, Model, C64};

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
    /// `sum_j w C(theta_j)^T C(theta_j)`: the mass matrix, `diag(2, 1, .., 1)`.
    mass: DMatrix<f64>,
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
        let mut mass = DMatrix::<f64>::zeros(nb, nb);
        for c in &basis {
            for q in 0..nb {
                for s in 0..nb {
                    mass[(q, s)] += w * c[q] * c[s];
                }
            }
        }
        Balance { model, n, thetas, basis, dbasis, cos2, sin2, derivative, mass }
    }

    pub(crate) fn nb(&self) -> usize {
        2 * self.n + 1
    }

    /// `sum_j w C(theta_j)^T g_j C(theta_j)` from the values `g_j`, its
    /// columns rotated by `Gamma(phi)` when `phi` is given; None where every
    /// `g_j` is zero.
    fn block(&self, g: &[f64], phi: Option<f64>) -> Option<DMatrix<f64>> {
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
            return None;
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
        b *= w;
        Some(b)
    }

    /// The residual at every point and, with `jac`, the Jacobian of `f` in
    /// `(x, x(t - tau_k))` there.
    fn sample(&self, p: &[f64], omega: f64, a: &[DVector<f64>], jac: bool) -> Sampled {
        let info = self.model.info();
        let ns = info.n_states();
        let nk = info.n_delays();
        let nb = self.nb();
        let m = self.thetas.len();
        let pd = self.model.pd(p);
        let u = info.default_inputs(p);
        let phis: Vec<f64> = info.delay_values(p).iter().map(|tau| omega * tau).collect();
        let mut r = DVector::<f64>::zeros(ns * nb);
        let mut scale: f64 = 0.0;
        let w = 2.0 / m as f64;
        let mut g = if jac { vec![vec![0.0; m]; ns * ns * (nk + 1)] } else { Vec::new() };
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
        Sampled { r, scale, g, phis }
    }

    /// At coefficients `a` (state-major, `[a0, a1..aN, b1..bN]` per state),
    /// angular frequency `omega` and parameters `p`; `jac` only when asked.
    pub(crate) fn eval(&self, p: &[f64], omega: f64, a: &[DVector<f64>], jac: bool) -> Evaluated {
        let info = self.model.info();
        let (ns, nk, nb) = (info.n_states(), info.n_delays(), self.nb());
        let s = self.sample(p, omega, a, jac);
        let unknowns = ns * nb;
        let mut jm = if jac { DMatrix::<f64>::zeros(unknowns, unknowns) } else { DMatrix::zeros(0, 0) };
        if jac {
            for i in 0..ns {
                // omega sum w C^T C' for the state's own derivative
                let mut view = jm.view_mut((i * nb, i * nb), (nb, nb));
                view += &self.derivative * omega;
                for l in 0..ns {
                    for k in 0..=nk {
                        let phi = k.checked_sub(1).map(|d| s.phis[d]);
                        if let Some(b) = self.block(&s.g[i * ns * (nk + 1) + k * ns + l], phi) {
                            let mut view = jm.view_mut((i * nb, l * nb), (nb, nb));
                            view -= b;
                        }
                    }
                }
            }
        }
        Evaluated { r: s.r, jac: jm, scale: s.scale }
    }

    /// The Hill matrix `K(theta)` of the orbit and its derivative in `theta`:
    /// the Galerkin form, on the same harmonics and points, of the
    /// variational equation `omega v' = J_0 v + sum_k J_k v(phi - phi_k)`
    /// (phase `phi = omega t`) for a Floquet solution
    /// `v = exp(i nu phi) p(phi)`, `p` of period `2 pi`, `nu = theta / (2 pi)`:
    ///
    /// ```text
    /// omega (p' + i nu p) - J_0 p - sum_k exp(-i nu phi_k) J_k p(phi - phi_k) = 0,
    /// K(theta) = omega D + i nu omega M - B_0 - sum_k exp(-i nu phi_k) B_k Gamma(phi_k),
    /// ```
    ///
    /// `M = sum_j w C^T C` the mass matrix and `B` the blocks of
    /// [`Balance::eval`]'s Jacobian, which is `K(0)`. `K(theta)` is singular
    /// where `exp(i theta)` is a Floquet multiplier of the orbit (to the
    /// accuracy of its harmonics); always at `theta = 0`, the trivial one.
    pub(crate) fn hill(&self, p: &[f64], omega: f64, a: &[DVector<f64>], theta: f64) -> (DMatrix<C64>, DMatrix<C64>) {
        let info = self.model.info();
        let (ns, nk, nb) = (info.n_states(), info.n_delays(), self.nb());
        let s = self.sample(p, omega, a, true);
        let nu = theta / (2.0 * std::f64::consts::PI);
        let size = ns * nb;
        let mut k = DMatrix::<C64>::zeros(size, size);
        let mut dk = DMatrix::<C64>::zeros(size, size);
        let i = C64::new(0.0, 1.0);
        for r in 0..ns {
            for q in 0..nb {
                for c in 0..nb {
                    let d = self.derivative[(q, c)] * omega;
                    let mass = self.mass[(q, c)];
                    k[(r * nb + q, r * nb + c)] += C64::new(d, nu * omega * mass);
                    dk[(r * nb + q, r * nb + c)] += i * (omega * mass / (2.0 * std::f64::consts::PI));
                }
            }
            for l in 0..ns {
                for t in 0..=nk {
                    let phi = t.checked_sub(1).map(|d| s.phis[d]);
                    let Some(b) = self.block(&s.g[r * ns * (nk + 1) + t * ns + l], phi) else { continue };
                    let ph = phi.unwrap_or(0.0);
                    let c = C64::from_polar(1.0, -nu * ph);
                    // d/dtheta of -c B: i phi / (2 pi) c B
                    let dc = i * (ph / (2.0 * std::f64::consts::PI)) * c;
                    for q in 0..nb {
                        for col in 0..nb {
                            k[(r * nb + q, l * nb + col)] -= c * b[(q, col)];
                            dk[(r * nb + q, l * nb + col)] += dc * b[(q, col)];
                        }
                    }
                }
            }
        }
        (k, dk)
    }

    /// The gradient in the coefficients `a` of `w^T K(theta) v`
    /// ([`Balance::hill`]), for fixed complex `v`, `w` in `K`'s space.
    ///
    /// `K` depends on `a` only through the Jacobian `J(y_j)` of `f` at the
    /// orbit's points `y_j = (x, x(t - tau_k))(phi_j)`: with `U_j` the
    /// samples of `v` (its delayed parts times `exp(-i nu phi_k)`) and `W_j`
    /// those of `w`, `w^T K v` holds `-sum_j w W_j^T J(y_j) U_j`, whose
    /// derivative in `y` is `-(J'(y_j)[U_j])^T W_j` by the symmetry of second
    /// derivatives; `J'(y)[U]` is the central difference of `J` along the
    /// real and the imaginary part of `U`. Each `y_j` moves with `a` through
    /// the basis at `phi_j` and at `phi_j - phi_k`.
    pub(crate) fn hill_gradient(
        &self,
        p: &[f64],
        omega: f64,
        a: &[DVector<f64>],
        theta: f64,
        v: &DVector<C64>,
        w: &DVector<C64>,
    ) -> DVector<C64> {
        let info = self.model.info();
        let (ns, nk, nb, n) = (info.n_states(), info.n_delays(), self.nb(), self.n);
        let m = self.thetas.len();
        let stacked = ns * (nk + 1);
        let pd = self.model.pd(p);
        let u = info.default_inputs(p);
        let phis: Vec<f64> = info.delay_values(p).iter().map(|tau| omega * tau).collect();
        let nu = theta / (2.0 * std::f64::consts::PI);
        let factors: Vec<C64> = phis.iter().map(|ph| C64::from_polar(1.0, -nu * ph)).collect();
        let parts = |f: fn(&C64) -> f64| -> Vec<DVector<f64>> { unflat(&v.map(|z| f(&z)), ns, nb) };
        let (vr, vi) = (parts(|z| z.re), parts(|z| z.im));
        let (delayed, dvr, dvi) = (self.delayed(&phis, a), self.delayed(&phis, &vr), self.delayed(&phis, &vi));
        let wgt = 2.0 / m as f64;
        let size = v.iter().map(|z| z.norm()).fold(0.0, f64::max).max(1e-300);
        let rel = a.iter().map(|c| c.amax()).fold(0.0, f64::max).max(1e-300);
        let h = 1e-5 * rel / size;
        let mut grad = DVector::<C64>::zeros(ns * nb);
        let (mut y, mut ur, mut ui) = (vec![0.0; stacked], vec![0.0; stacked], vec![0.0; stacked]);
        let mut wj = vec![C64::new(0.0, 0.0); ns];
        let mut shifted = vec![vec![0.0; nb]; nk];
        for j in 0..m {
            let t = self.thetas[j] / omega;
            let c = &self.basis[j];
            for l in 0..ns {
                y[l] = dot(c, &a[l]);
                ur[l] = dot(c, &vr[l]);
                ui[l] = dot(c, &vi[l]);
                wj[l] = (0..nb).map(|q| w[l * nb + q] * c[q]).sum();
            }
            for k in 0..nk {
                let f = factors[k];
                for l in 0..ns {
                    let e = (k + 1) * ns + l;
                    y[e] = dot(c, &delayed[k][l]);
                    let z = f * C64::new(dot(c, &dvr[k][l]), dot(c, &dvi[k][l]));
                    (ur[e], ui[e]) = (z.re, z.im);
                }
                // the basis at phi_j - phi_k
                shifted[k][0] = 1.0;
                for kk in 1..=n {
                    let (sn, cs) = (kk as f64 * (self.thetas[j] - phis[k])).sin_cos();
                    (shifted[k][kk], shifted[k][n + kk]) = (cs, sn);
                }
            }
            let jac_at = |dir: &[f64], s: f64| {
                let ys: Vec<f64> = y.iter().zip(dir).map(|(a, b)| a + s * b).collect();
                self.model.jacobian_v(At { t, x: &ys[..ns], xd: &ys[ns..], u: &u, pd: &pd })
            };
            let dj_r = (jac_at(&ur, h) - jac_at(&ur, -h)) / (2.0 * h);
            let dj_i = (jac_at(&ui, h) - jac_at(&ui, -h)) / (2.0 * h);
            for e in 0..stacked {
                let q: C64 = (0..ns).map(|i| wj[i] * C64::new(dj_r[(i, e)], dj_i[(i, e)])).sum();
                if q == C64::new(0.0, 0.0) {
                    continue;
                }
                let (l, basis) = if e < ns { (e, c) } else { (e % ns, &shifted[e / ns - 1]) };
                for s in 0..nb {
                    grad[l * nb + s] -= q * (wgt * basis[s]);
                }
            }
        }
        grad
    }
}

/// What [`Balance::sample`] gives: the residual, the scale of its terms, the
/// Jacobian entries at every point `g[i * ns * (nk + 1) + col][j]` (empty
/// unless asked), and the delays' phases `omega tau_k`.
struct Sampled {
    r: DVector<f64>,
    scale: f64,
    g: Vec<Vec<f64>>,
    phis: Vec<f64>,
}

fn dot(c: &[f64], v: &DVector<f64>) -> f64 {
    c.iter().zip(v.as_slice()).map(|(x, y)| x * y).sum::<f64>()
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

    /// An orbit-like set of coefficients of aero_lift (two delays).
    fn aero_lift_coefficients(m: &dyn Model, nb: usize) -> Vec<DVector<f64>> {
        (0..m.info().n_states())
            .map(|i| {
                DVector::from_fn(nb, |k, _| if k == 0 { 1e-2 * (i + 1) as f64 } else { 1e-3 / (k * k + i + 1) as f64 })
            })
            .collect()
    }

    /// `K(0)` is the balance's Jacobian, and `dK/dtheta` the difference
    /// quotient of `K` in theta.
    #[test]
    fn hill_matrix_at_zero_is_the_jacobian_and_its_theta_derivative_is_exact() {
        let m = crate::dynamics::models::find("aero_lift", None).unwrap();
        let p = m.info().default_params();
        let bal = Balance::new(m, 4);
        let a = aero_lift_coefficients(m, bal.nb());
        let omega = 11.0;
        let jac = bal.eval(&p, omega, &a, true).jac;
        let (k0, _) = bal.hill(&p, omega, &a, 0.0);
        let err = k0.iter().zip(jac.iter()).map(|(z, x)| (z - x).norm()).fold(0.0, f64::max);
        assert!(err <= 1e-14 * jac.amax(), "K(0) - J: {err:e}");
        let theta = 1.3;
        let (_, dk) = bal.hill(&p, omega, &a, theta);
        let h = 1e-4;
        let diff =
            (bal.hill(&p, omega, &a, theta + h).0 - bal.hill(&p, omega, &a, theta - h).0) / C64::new(2.0 * h, 0.0);
        let err = dk.iter().zip(diff.iter()).map(|(x, y)| (x - y).norm()).fold(0.0, f64::max);
        let size = dk.iter().map(|z| z.norm()).fold(0.0, f64::max);
        assert!(err <= 1e-7 * size, "dK/dtheta off by {err:e} of {size:e}");
    }

    /// The gradient of `w^T K(theta) v` in the coefficients against the
    /// difference quotient along a direction, on a model with two delays.
    #[test]
    fn hill_gradient_equals_the_difference_quotient() {
        let m = crate::dynamics::models::find("aero_lift", None).unwrap();
        let p = m.info().default_params();
        let bal = Balance::new(m, 4);
        let nb = bal.nb();
        let a = aero_lift_coefficients(m, nb);
        let (omega, theta) = (11.0, 2.1);
        let size = a.len() * nb;
        let v = DVector::from_fn(size, |i, _| C64::new((0.3 * i as f64).sin(), (0.7 * i as f64).cos()));
        let w = DVector::from_fn(size, |i, _| C64::new((1.1 * i as f64).cos(), (0.2 * i as f64 + 1.0).sin()));
        let d = DVector::from_fn(size, |i, _| 1e-3 * (0.9 * i as f64 + 0.4).sin());
        let s = |e: f64| {
            let ae: Vec<DVector<f64>> = (0..a.len()).map(|i| &a[i] + d.rows(i * nb, nb) * e).collect();
            w.dot(&(bal.hill(&p, omega, &ae, theta).0 * &v))
        };
        let h = 1e-2;
        let rich = ((s(h) - s(-h)) * 4.0 / (2.0 * h) - (s(2.0 * h) - s(-2.0 * h)) / (4.0 * h)) / 3.0;
        let grad = bal.hill_gradient(&p, omega, &a, theta, &v, &w);
        let along: C64 = grad.iter().zip(d.iter()).map(|(g, x)| g * x).sum();
        assert!((along - rich).norm() <= 1e-6 * rich.norm(), "gradient {along} vs difference {rich}");
        assert!(rich.norm() > 0.0);
    }

    /// The exact omega column against Richardson-extrapolated central
    /// differences of the residual, on a model with two delays.
    #[test]
    fn omega_column_equals_the_difference_quotient() {
        let m = crate::dynamics::models::find("aero_lift", None).unwrap();
        let p = m.info().default_params();
        let n = 5;
        let bal = Balance::new(m, n);
        let nb = bal.nb();
        let a = aero_lift_coefficients(m, nb);
        let omega = 11.0;
        let exact = bal.omega_column(&p, omega, &a);
        let diff = |h: f64| column(&bal, &p, omega, &a, Extra::Omega { forcing: None }, h);
        let rich = (diff(1e-2) * 4.0 - diff(2e-2)) / 3.0;
        let err = (&exact - &rich).amax() / exact.amax();
        assert!(err < 1e-9, "relative difference {err:e}");
    }
}

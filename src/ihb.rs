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

use crate::model::Model;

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
        let (c, _) = basis(self.harmonics, self.omega * t);
        self.coefficients.iter().map(|a| c.iter().zip(a).map(|(x, y)| x * y).sum()).collect()
    }

    /// Period of the response, s.
    pub fn period(&self) -> f64 {
        2.0 * std::f64::consts::PI / self.omega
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

/// Harmonic balance with `n` harmonics at angular frequency `omega` (the
/// forcing's), Newton from `guess` (zero coefficients when `None`).
pub fn solve(model: &dyn Model, p: &[f64], omega: f64, n: usize, guess: Option<&[Vec<f64>]>) -> Result<Response, IhbError> {
    let info = model.info();
    let ns = info.n_states();
    let nk = info.n_delays();
    let nb = 2 * n + 1;
    let m = 8 * n + 16;
    let pd = model.pd(p);
    let u = info.default_inputs();
    let delays: Vec<f64> = info.delays.iter().map(|&i| p[i]).collect();
    let gammas: Vec<DMatrix<f64>> = delays.iter().map(|&tau| gamma(n, omega * tau)).collect();
    let thetas: Vec<f64> = (0..m).map(|j| 2.0 * std::f64::consts::PI * j as f64 / m as f64).collect();
    // basis rows: current and delayed values, derivative
    let rows: Vec<(DMatrix<f64>, Vec<DMatrix<f64>>, DMatrix<f64>)> = thetas
        .iter()
        .map(|&th| {
            let (c, d) = basis(n, th);
            let c = DMatrix::from_row_slice(1, nb, &c);
            let d = DMatrix::from_row_slice(1, nb, &d);
            let cd: Vec<DMatrix<f64>> = gammas.iter().map(|g| &c * g).collect();
            (c, cd, d)
        })
        .collect();
    let mut a: Vec<DVector<f64>> = match guess {
        Some(g) => g.iter().map(|v| DVector::from_column_slice(v)).collect(),
        None => vec![DVector::zeros(nb); ns],
    };
    let unknowns = ns * nb;
    let mut last = f64::INFINITY;
    for it in 0..50 {
        let mut r = DVector::<f64>::zeros(unknowns);
        let mut jac = DMatrix::<f64>::zeros(unknowns, unknowns);
        let mut scale: f64 = 0.0;
        for (j, (c, cd, d)) in rows.iter().enumerate() {
            let t = thetas[j] / omega;
            let x: Vec<f64> = (0..ns).map(|i| (c * &a[i])[(0, 0)]).collect();
            let mut xd = vec![0.0; ns * nk];
            for k in 0..nk {
                for i in 0..ns {
                    xd[k * ns + i] = (&cd[k] * &a[i])[(0, 0)];
                }
            }
            let mut f = vec![0.0; ns];
            model.rhs(t, &x, &xd, &u, &pd, &mut f);
            let jv = model.jacobian_v(t, &x, &xd, &u, &pd);
            let w = 2.0 / m as f64;
            for i in 0..ns {
                let dx = omega * (d * &a[i])[(0, 0)];
                let res = dx - f[i];
                scale = scale.max(f[i].abs()).max(dx.abs());
                for q in 0..nb {
                    let cq = c[(0, q)] * w;
                    r[i * nb + q] += cq * res;
                    // d res / d A_l: omega d (l == i) - sum over stacked arguments
                    for l in 0..ns {
                        let mut row = if l == i { d * omega } else { DMatrix::zeros(1, nb) };
                        row -= c * jv[(i, l)];
                        for k in 0..nk {
                            row -= &cd[k] * jv[(i, (k + 1) * ns + l)];
                        }
                        for s in 0..nb {
                            jac[(i * nb + q, l * nb + s)] += cq * row[(0, s)];
                        }
                    }
                }
            }
        }
        let norm = r.amax();
        last = norm;
        if norm <= 1e-12 * scale.max(1e-300) {
            return Ok(finish(model, omega, n, a));
        }
        let delta = jac.lu().solve(&(-&r)).ok_or(IhbError::Singular)?;
        for i in 0..ns {
            for q in 0..nb {
                a[i][q] += delta[i * nb + q];
            }
        }
        if it > 0 && delta.amax() <= 1e-14 * a.iter().map(|v| v.amax()).fold(1e-300, f64::max) {
            return Ok(finish(model, omega, n, a));
        }
    }
    Err(IhbError::NoConvergence(last, 50))
}

fn finish(model: &dyn Model, omega: f64, n: usize, a: Vec<DVector<f64>>) -> Response {
    let ns = model.info().n_states();
    let samples = 2048;
    let mut amplitude = vec![0.0; ns];
    for i in 0..ns {
        let (lo, hi) = (0..samples).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), j| {
            let (c, _) = basis(n, 2.0 * std::f64::consts::PI * j as f64 / samples as f64);
            let v: f64 = c.iter().zip(a[i].iter()).map(|(x, y)| x * y).sum();
            (lo.min(v), hi.max(v))
        });
        amplitude[i] = (hi - lo) / 2.0;
    }
    Response { omega, harmonics: n, mean: a.iter().map(|v| v[0]).collect(), coefficients: a.into_iter().map(|v| v.iter().copied().collect()).collect(), amplitude }
}

/// Raises the number of harmonics from 1 until the amplitude of every state
/// changes by less than `tol` (relative), continuing each solve from the last.
pub fn converged(model: &dyn Model, p: &[f64], omega: f64, tol: f64, max_harmonics: usize) -> Result<Response, IhbError> {
    let mut prev: Option<Response> = None;
    let mut change = f64::INFINITY;
    for n in 1..=max_harmonics {
        let guess = prev.as_ref().map(|r| {
            r.coefficients
                .iter()
                .map(|c| {
                    let k = r.harmonics;
                    let mut g = vec![0.0; 2 * n + 1];
                    g[0] = c[0];
                    for h in 1..=k.min(n) {
                        g[h] = c[h];
                        g[n + h] = c[k + h];
                    }
                    g
                })
                .collect::<Vec<_>>()
        });
        let r = solve(model, p, omega, n, guess.as_deref())?;
        if let Some(pr) = &prev {
            change = r.amplitude.iter().zip(&pr.amplitude).map(|(a, b)| (a - b).abs() / a.abs().max(1e-300)).fold(0.0, f64::max);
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
pub fn sweep(model: &dyn Model, p: &[f64], f_index: usize, frequencies: &[f64], harmonics: usize) -> Result<Vec<SweepPoint>, IhbError> {
    let mut out: Vec<SweepPoint> = Vec::new();
    for &f in frequencies {
        let mut q = p.to_vec();
        q[f_index] = f;
        let omega = 2.0 * std::f64::consts::PI * f;
        let guess = out.last().map(|s| s.response.coefficients.clone());
        let r = solve(model, &q, omega, harmonics, guess.as_deref())?;
        out.push(SweepPoint { frequency: f, response: r });
    }
    Ok(out)
}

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
//!
//! The rooms: [`series`] (the Fourier series and the action matrix),
//! `balance` (the Galerkin residual, its Jacobian and Newton), [`forced`]
//! (periodic responses of forced models, swept and continued in the
//! forcing frequency) and [`orbit`] (periodic orbits of autonomous models,
//! the frequency among the unknowns).

mod balance;
pub mod forced;
pub mod orbit;
pub mod series;

pub use balance::solve;
pub use forced::{converged, sweep, trace, trace_converged, SweepPoint, TraceOptions};
pub use orbit::{branch, hopf_guess, BranchPoint};
pub use series::gamma;

pub(crate) use balance::{coefficient_scales, column, finish, flat, unflat, Balance, Extra};
pub(crate) use orbit::solve_free;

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

#[cfg(test)]
mod tests {
    use super::balance::Balance;
    use super::series::{basis, extremum};
    use crate::dynamics::models;
    use nalgebra::DVector;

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
            let x0 = crate::dynamics::equilibrium::equilibrium(m, &p, &info.default_inputs(&p)).unwrap();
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

//! Hassard's formulas for the direction of a Hopf bifurcation of an ODE, in
//! the real Jordan basis `P` of Hu et al. 2020, eqs. (24)-(28) (after
//! Hassard, Kazarinoff, Wan, *Theory and Applications of Hopf Bifurcation*,
//! 1981): `y = P^{-1} x`, `P = [Re v1, -Im v1, v3, ..., vn]` with `v1` the
//! eigenvector of `+i omega_0` and every eigenvector scaled so that its last
//! component is -1 (the paper's eq. (23), (25)).
//!
//! The invariant result is the same as [`crate::analysis::hopf`]'s `c1` for
//! `q = v1 / 2`; computing it this way reproduces the paper's procedure and
//! checks the invariant formula a second way.

use nalgebra::DMatrix;

use crate::dynamics::model::{At, Model, C64};

/// The paper's quantities (eq. (27), (28), Table 3).
#[derive(Clone, Debug)]
pub struct Hassard {
    pub g20: C64,
    pub g11: C64,
    pub g02: C64,
    pub g21: C64,
    pub c1: C64,
    /// `-Re c1 / alpha'(0)` (Hassard; the paper's (28) prints it without the minus sign, its value 15.510 has it).
    pub mu2: f64,
    /// `2 Re c1`.
    pub beta2: f64,
    /// `-(Im c1 + mu2 omega'(0)) / omega_0`.
    pub tau2: f64,
}

fn eigvec(a: &DMatrix<f64>, lambda: C64) -> Vec<C64> {
    let n = a.nrows();
    let m = a.map(|v| C64::new(v, 0.0)) - DMatrix::<C64>::identity(n, n) * lambda;
    let svd = m.svd(false, true);
    let vt = svd.v_t.expect("V^T requested");
    let (k, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |(bk, bv), (k, &v)| if v < bv { (k, v) } else { (bk, bv) });
    let v: Vec<C64> = vt.row(k).iter().map(|z| z.conj()).collect();
    let last = v[n - 1];
    let s = if last.norm() > 1e-300 { C64::new(-1.0, 0.0) / last } else { C64::new(1.0, 0.0) };
    v.into_iter().map(|z| z * s).collect()
}

/// Hassard's quantities for an ODE model at the equilibrium `x` of `params`
/// where the Jacobian has `+- i omega`; `dlambda` is `d lambda / d mu` there.
pub fn hassard(model: &dyn Model, params: &[f64], x: &[f64], omega: f64, dlambda: C64) -> Hassard {
    let info = model.info();
    let n = info.n_states();
    let pd = model.pd(params);
    let xd = model.constant_history(x);
    let u = info.default_inputs(params);
    let a = model.jacobian_x(0.0, x, &pd);
    // the other eigenvalues, by closeness to none of +-i omega
    let ev = crate::analysis::spectrum::eigenvalues(&a);
    let mut rest: Vec<C64> = ev
        .into_iter()
        .filter(|z| {
            (z - C64::new(0.0, omega)).norm() > 1e-6 * omega && (z + C64::new(0.0, omega)).norm() > 1e-6 * omega
        })
        .collect();
    rest.sort_by(|a, b| b.im.total_cmp(&a.im));
    let v1 = eigvec(&a, C64::new(0.0, omega));
    let mut p = DMatrix::<C64>::zeros(n, n);
    for i in 0..n {
        p[(i, 0)] = C64::new(v1[i].re, 0.0);
        p[(i, 1)] = C64::new(-v1[i].im, 0.0);
    }
    for (k, &lk) in rest.iter().enumerate() {
        let vk = eigvec(&a, lk);
        for i in 0..n {
            p[(i, k + 2)] = vk[i];
        }
    }
    let pinv = p.clone().try_inverse().expect("the eigenvectors are independent");
    // F(y) = P^-1 f(P y): derivatives at y = 0 from the generated tensors
    let at = At { t: 0.0, x, xd: &xd, u: &u, pd: &pd };
    let (h, c3) = (model.hessian_dense(at), model.third_dense(at));
    let m = info.n_stacked();
    // second derivatives of f in y: f2[a](j, k) = sum_bc h[a][b,c] P[b,j] P[c,k] (no delays: m = n)
    let f2: Vec<DMatrix<C64>> = (0..n).map(|aa| p.transpose() * h[aa].map(|v| C64::new(v, 0.0)) * &p).collect();
    let f2y = |i: usize, j: usize, k: usize| -> C64 { (0..n).map(|aa| pinv[(i, aa)] * f2[aa][(j, k)]).sum() };
    let f3y = |i: usize, j: usize, k: usize, l: usize| -> C64 {
        let mut s = C64::new(0.0, 0.0);
        for aa in 0..n {
            let mut t = C64::new(0.0, 0.0);
            for b in 0..n {
                for c in 0..n {
                    for d in 0..n {
                        let v = c3[aa][(b * m + c) * m + d];
                        if v != 0.0 {
                            t += p[(b, j)] * p[(c, k)] * p[(d, l)] * v;
                        }
                    }
                }
            }
            s += pinv[(i, aa)] * t;
        }
        s
    };
    let i_ = C64::new(0.0, 1.0);
    let g20 =
        (f2y(0, 0, 0) - f2y(0, 1, 1) + f2y(1, 0, 1) * 2.0 + i_ * (f2y(1, 0, 0) - f2y(1, 1, 1) - f2y(0, 0, 1) * 2.0))
            * 0.25;
    let g11 = (f2y(0, 0, 0) + f2y(0, 1, 1) + i_ * (f2y(1, 0, 0) + f2y(1, 1, 1))) * 0.25;
    let g02 = (f2y(0, 0, 0) - f2y(0, 1, 1) - f2y(1, 0, 1) * 2.0
        + i_ * (f2y(1, 0, 0) - f2y(1, 1, 1) + f2y(0, 0, 1) * 2.0))
        * 0.25;
    let big_g21 = (f3y(0, 0, 0, 0)
        + f3y(0, 0, 1, 1)
        + f3y(1, 0, 0, 1)
        + f3y(1, 1, 1, 1)
        + i_ * (f3y(1, 0, 0, 0) + f3y(1, 0, 1, 1) - f3y(0, 0, 0, 1) - f3y(0, 1, 1, 1)))
        * 0.125;
    let mut g21 = big_g21;
    for (kk, &lk) in rest.iter().enumerate() {
        let k = kk + 2;
        let g110 = (f2y(0, 0, k) + f2y(1, 1, k) + i_ * (f2y(1, 0, k) - f2y(0, 1, k))) * 0.5;
        let g101 = (f2y(0, 0, k) - f2y(1, 1, k) + i_ * (f2y(1, 0, k) + f2y(0, 1, k))) * 0.5;
        let h11 = (f2y(k, 0, 0) + f2y(k, 1, 1)) * 0.25;
        let h20 = (f2y(k, 0, 0) - f2y(k, 1, 1) - i_ * f2y(k, 0, 1) * 2.0) * 0.25;
        let w11 = -h11 / lk;
        let w20 = h20 / (i_ * 2.0 * omega - lk);
        g21 += g110 * w11 * 2.0 + g101 * w20;
    }
    let c1 = i_ / (2.0 * omega) * (g20 * g11 - g11.norm_sqr() * 2.0 - g02.norm_sqr() / 3.0) + g21 * 0.5;
    let mu2 = -c1.re / dlambda.re;
    Hassard { g20, g11, g02, g21, c1, mu2, beta2: 2.0 * c1.re, tau2: -(c1.im + mu2 * dlambda.im) / omega }
}

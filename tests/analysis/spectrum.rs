//! Characteristic roots of the delay models: the spectral (collocation)
//! method at two resolutions and the Newton refinement agree.

use maglev::analysis::spectrum::{Linearization, SpectrumOptions};
use maglev::dynamics::models;

/// delayed_pd at tau = 0.03, 0.045, 0.05 s: the rightmost roots from
/// Chebyshev collocation with 24 and 32 nodes and their Newton refinements
/// agree to 1e-10; each refined root solves det Delta = 0.
#[test]
fn wang2007_roots_two_resolutions_and_newton_agree() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    for tau in [0.03, 0.045, 0.05] {
        let lin = Linearization::of(m, &m.info().params_with(&[("tau", tau)]).unwrap()).unwrap();
        let coarse = lin.roots(SpectrumOptions { nodes: 24, count: 3 });
        let fine = lin.roots(SpectrumOptions { nodes: 32, count: 3 });
        let ev30 = lin.collocation_eigenvalues(24);
        let ev60 = lin.collocation_eigenvalues(32);
        for (a, b) in coarse.iter().zip(&fine) {
            assert!((a.lambda - b.lambda).norm() < 1e-10 * b.lambda.norm(), "tau {tau}: {} vs {}", a.lambda, b.lambda);
            assert!(lin.residual(b.lambda) < 1e-12, "tau {tau}: residual {}", lin.residual(b.lambda));
            // the 60-node collocation eigenvalue itself is within 1e-10 of the refined root
            let nearest = ev60.iter().map(|z| (z - b.lambda).norm()).fold(f64::INFINITY, f64::min);
            let nearest30 = ev30.iter().map(|z| (z - b.lambda).norm()).fold(f64::INFINITY, f64::min);
            println!("tau {tau}: root {} collocation(32) off by {nearest:.3e}, (24) by {nearest30:.3e}, err est {:.3e} {:.3e}", b.lambda, a.error, b.error);
            assert!(
                nearest < 1e-10 * b.lambda.norm() && nearest30 < 1e-10 * b.lambda.norm(),
                "tau {tau}: collocation off by {nearest:.3e} / {nearest30:.3e}"
            );
        }
        let lead = fine[0].lambda;
        println!("tau = {tau}: rightmost root {lead}");
        if tau < 0.0472784 {
            assert!(lead.re < 0.0);
        } else {
            assert!(lead.re > 0.0);
        }
    }
}

/// `log_det` (the allocation-free kernel of Newton and of the count) against
/// nalgebra's LU determinant and `tr(Delta^-1 Delta')` by its inverse, on
/// random delay equations of 1 to 10 states (the large path above 8 too).
#[test]
fn log_det_equals_nalgebra_determinant_and_trace() {
    use maglev::dynamics::model::C64;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(7);
    for case in 0..300 {
        let n = rng.random_range(1..=10);
        let k = rng.random_range(0..=2);
        let a: Vec<DMatrix<f64>> =
            (0..=k).map(|_| DMatrix::from_fn(n, n, |_, _| rng.random_range(-5.0..5.0))).collect();
        let delays: Vec<f64> = (0..k).map(|_| rng.random_range(0.01..1.0)).collect();
        let lin = Linearization { a, delays };
        let lambda = C64::new(rng.random_range(-3.0..3.0), rng.random_range(-20.0..20.0));
        let d = lin.log_det(lambda).unwrap();
        let det = lin.char_matrix(lambda).lu().determinant();
        let ours = d.phase * d.log_modulus.exp();
        assert!((ours - det).norm() <= 1e-10 * det.norm(), "case {case}: {ours} vs {det}");
        let tr = (lin.char_matrix(lambda).try_inverse().unwrap() * lin.char_matrix_deriv(lambda)).trace();
        assert!((d.trace - tr).norm() <= 1e-9 * tr.norm().max(1.0), "case {case}: {} vs {tr}", d.trace);
    }
    // singular: x' = 0 at lambda = 0
    let zero = Linearization { a: vec![DMatrix::zeros(2, 2)], delays: vec![] };
    assert!(zero.log_det(C64::new(0.0, 0.0)).is_none());
}

/// A lag chain `x_0' = -k x_{n-1}(t - tau) - x_0`, `x_i' = x_{i-1} - x_i`: its
/// characteristic equation is `(lambda + 1)^n + k exp(-lambda tau) = 0`.
pub(crate) fn chain(n: usize, k: f64, tau: f64) -> Linearization {
    let mut a0 = nalgebra::DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        a0[(i, i)] = -1.0;
        if i > 0 {
            a0[(i, i - 1)] = 1.0;
        }
    }
    let mut a1 = nalgebra::DMatrix::<f64>::zeros(n, n);
    a1[(0, n - 1)] = -k;
    Linearization { a: vec![a0, a1], delays: vec![tau] }
}

/// The chain's rightmost root, independently: Newton on the scalar
/// `n ln(lambda + 1) + lambda tau - ln k - i pi = 0` (the branch of the
/// pair nearest the axis, `n arg(lambda + 1) + tau Im lambda = pi`).
fn chain_root(n: usize, k: f64, tau: f64) -> maglev::dynamics::model::C64 {
    use maglev::dynamics::model::C64;
    let mut l = C64::new(0.0, std::f64::consts::PI / n as f64);
    for _ in 0..60 {
        let g = (l + 1.0).ln() * n as f64 + l * tau - k.ln() - C64::new(0.0, std::f64::consts::PI);
        let dg = C64::new(n as f64, 0.0) / (l + 1.0) + tau;
        l -= g / dg;
    }
    l
}

/// Large delayed models go by shift-invert Arnoldi on the collocation
/// operator (beyond 600 unknowns): chains of 30 to 800 lags (750 to 20000
/// unknowns at 24 nodes, far beyond a dense eigenvalue problem) give the
/// rightmost root of the scalar closed form to 1e-10, and where the dense
/// problem is still affordable (30 states, 750 unknowns) the same
/// rightmost roots as it to 1e-10.
#[test]
fn large_delayed_chains_rightmost_root_closed_form() {
    for (n, k) in [(30, 0.5), (200, 2.0), (800, 0.9)] {
        let lin = chain(n, k, 0.1);
        let roots = lin.roots(SpectrumOptions { nodes: 24, count: 2 });
        let want = chain_root(n, k, 0.1);
        let got = roots[0].lambda;
        assert!((got - want).norm() < 1e-10 * want.norm().max(1e-3), "n = {n}: {got} vs {want}");
        if n == 30 {
            let dense = lin.collocation_eigenvalues(24);
            let d = dense.iter().map(|z| (z - got).norm()).fold(f64::INFINITY, f64::min);
            assert!(d < 1e-10, "n = {n}: dense collocation {d:e} from {got}");
        }
    }
}

/// A large model without delays: the eigenvalues of its Jacobian by shifts,
/// a 900 x 900 tridiagonal matrix's rightmost three against the closed form
/// `-2 + 2 cos(j pi / (n + 1))`.
#[test]
fn large_jacobian_closed_form() {
    let n = 900;
    let a = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| match i.abs_diff(j) {
        0 => -2.0,
        1 => 1.0,
        _ => 0.0,
    });
    let lin = Linearization { a: vec![a], delays: vec![] };
    let roots = lin.roots(SpectrumOptions { nodes: 24, count: 3 });
    for (j, r) in roots.iter().enumerate() {
        let want = -2.0 + 2.0 * ((j + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos();
        assert!((r.lambda.re - want).abs() < 1e-12 && r.lambda.im == 0.0, "{j}: {} vs {want}", r.lambda);
    }
}

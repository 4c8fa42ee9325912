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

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
            assert!(b.residual < 1e-12, "tau {tau}: residual {}", b.residual);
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

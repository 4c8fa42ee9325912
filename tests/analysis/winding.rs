//! The argument-principle count of characteristic roots right of a line
//! (analysis::winding) against an independent method: Chebyshev collocation
//! of the infinitesimal generator with many nodes, its eigenvalues refined by
//! Newton, on random delay equations and on the paper models.

use maglev::analysis::spectrum::{Linearization, SpectrumOptions};
use maglev::analysis::winding::{roots_right_of, CountFailure};
use maglev::dynamics::models;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

/// Roots right of `c` by collocation (multiplicity: a pair counts 2), when
/// the collocation resolves them: every root right of `c - 1` refined to
/// 1e-8 of its size, a listed root left of `c - 1`, none within 1e-3 of `c`.
fn by_collocation(lin: &Linearization, c: f64) -> Option<usize> {
    let roots = lin.roots(SpectrumOptions { nodes: 48, count: 40 });
    let near = roots.iter().filter(|r| r.lambda.re > c - 1.0);
    if near.clone().any(|r| !(r.error < 1e-8 * r.lambda.norm().max(1.0)) || (r.lambda.re - c).abs() < 1e-3) {
        return None;
    }
    if !roots.iter().any(|r| r.lambda.re < c - 1.0) {
        return None;
    }
    Some(roots.iter().filter(|r| r.lambda.re > c).map(|r| if r.lambda.im > 0.0 { 2 } else { 1 }).sum())
}

/// A random delay equation of 1 to `states` states with up to two delays in
/// [0.05, 2] s, matrix entries in [-3, 3].
fn random_system(rng: &mut rand::rngs::StdRng, states: usize) -> Linearization {
    let n = rng.random_range(1..=states);
    let k = rng.random_range(0..=2);
    let mut a = vec![DMatrix::from_fn(n, n, |_, _| rng.random_range(-3.0..3.0))];
    for _ in 0..k {
        a.push(DMatrix::from_fn(n, n, |_, _| rng.random_range(-3.0..3.0)));
    }
    let delays: Vec<f64> = (0..k).map(|_| rng.random_range(0.05..2.0)).collect();
    Linearization { a, delays }
}

/// 400 random systems of 1 to 4 states with up to two delays: the count
/// equals the collocation's wherever the collocation resolves the roots, and
/// never fails without a root near the line.
#[test]
fn count_equals_collocation_on_random_delay_equations() {
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261216);
    let (mut compared, mut nonzero) = (0, 0);
    for case in 0..400 {
        let lin = random_system(&mut rng, 4);
        let c = rng.random_range(-1.0..1.0);
        let Some(want) = by_collocation(&lin, c) else { continue };
        let got =
            roots_right_of(&lin, c, 1_000_000).unwrap_or_else(|e| panic!("case {case}: {e:?} ({lin:?}, c = {c})"));
        assert_eq!(got.roots, want, "case {case}: {lin:?}, c = {c}");
        compared += 1;
        if want > 0 {
            nonzero += 1;
        }
    }
    println!("{compared} compared, {nonzero} with roots right of the line");
    assert!(compared > 300 && nonzero > 100, "{compared} compared, {nonzero} nonzero");
}

/// The paper delay models across their delays: unstable count at c = 0 as
/// the collocation gives it, with few evaluations.
#[test]
fn count_on_the_paper_delay_models() {
    for (name, delay, values) in [
        ("delayed_pd", "tau", &[0.001, 0.01, 0.04, 0.05, 0.2, 0.5][..]),
        ("aero_lift", "t_p", &[0.001, 0.005, 0.02, 0.05, 0.1][..]),
    ] {
        let m = models::find(name, Some("paper")).unwrap();
        for &v in values {
            let lin = Linearization::of(m, &m.info().params_with(&[(delay, v)]).unwrap()).unwrap();
            let Some(want) = by_collocation(&lin, 0.0) else { continue };
            let got = roots_right_of(&lin, 0.0, 100_000).unwrap();
            println!("{name} {delay} = {v}: {} roots right of 0, {} evaluations", got.roots, got.evaluations);
            assert_eq!(got.roots, want, "{name} {delay} = {v}");
        }
    }
}

/// A root on the line is said to be there, not counted either way.
#[test]
fn a_root_on_the_line_is_refused() {
    // x' = -(pi / 2) x(t - 1): roots +- i pi / 2
    let lin = Linearization {
        a: vec![DMatrix::zeros(1, 1), DMatrix::from_element(1, 1, -std::f64::consts::FRAC_PI_2)],
        delays: vec![1.0],
    };
    match roots_right_of(&lin, 0.0, 100_000) {
        Err(CountFailure::OnLine { omega }) => assert!((omega - std::f64::consts::FRAC_PI_2).abs() < 1e-3, "{omega}"),
        other => panic!("{other:?}"),
    }
}

/// The disc `|lambda - s| <= B_s` of `disc_bound` holds every root right of
/// the line, whatever positive vectors are offered as hints: 300 random
/// systems of 1 to 5 states, roots by 48-node collocation refined by
/// Newton, centres 0 and the mean of A_0's diagonal, hints random positive
/// vectors and vectors with zeros, NaN and infinity (ignored).
#[test]
fn the_disc_bound_holds_every_root_right_of_the_line_whatever_the_hints() {
    use maglev::analysis::winding::disc_bound;
    let mut rng = rand::rngs::StdRng::seed_from_u64(20261223);
    let mut checked = 0;
    for case in 0..300 {
        let lin = random_system(&mut rng, 5);
        let n = lin.n();
        let c = rng.random_range(-2.0..0.5);
        let mean = (0..n).map(|i| lin.a[0][(i, i)]).sum::<f64>() / n as f64;
        let mut hints: Vec<nalgebra::DVector<f64>> =
            (0..3).map(|_| nalgebra::DVector::from_fn(n, |_, _| rng.random_range(0.0..1.0))).collect();
        hints.push(nalgebra::DVector::from_fn(n, |i, _| if i == 0 { 1.0 } else { 0.0 }));
        hints.push(nalgebra::DVector::from_fn(n, |i, _| if i == 0 { f64::NAN } else { 1.0 }));
        hints.push(nalgebra::DVector::from_fn(n, |i, _| if i == 0 { f64::INFINITY } else { 1.0 }));
        let roots = lin.roots(SpectrumOptions { nodes: 48, count: 40 });
        for s in [0.0, mean] {
            let b = disc_bound(&lin, c, s, &hints);
            assert!(b <= disc_bound(&lin, c, s, &[]), "case {case}: hints made the bound looser");
            for r in roots.iter().filter(|r| r.lambda.re >= c && r.error < 1e-8 * r.lambda.norm().max(1.0)) {
                let d = (r.lambda - s).norm();
                assert!(d <= b * (1.0 + 1e-12), "case {case}: root {} is {d} from {s}, bound {b}", r.lambda);
                checked += 1;
            }
        }
    }
    assert!(checked > 500, "{checked} roots checked");
}

/// A chain of `n` lags closed by one delayed loop, `x_0' = -k x_{n-1}(t -
/// tau) - x_0`, `x_i' = x_{i-1} - x_i`, is cyclic about `s = -1`:
/// `S = |A_0 + I| + k e^(-c tau) |A_1|` is a weighted cycle whose spectral
/// radius is `rho = (k e^(-c tau))^(1/n)` (its n-th power is `rho^n I`). The
/// power iteration on a cyclic matrix does not converge, so without hints
/// the bound stays far above rho (500 lags: by more than 0.05); with the
/// moduli of an eigenvector of the cycle, `v_i = rho^-i`, it is rho itself
/// to rounding: the Perron vector, the exact Collatz-Wielandt bound.
#[test]
fn eigenvector_moduli_make_the_bound_of_a_cyclic_chain_exact() {
    use maglev::analysis::winding::disc_bound;
    let (n, k, tau, c) = (500usize, 2.0, 0.1, -0.01);
    let lin = crate::spectrum::chain(n, k, tau);
    let rho = (k * (-c * tau).exp()).powf(1.0 / n as f64);
    let plain = disc_bound(&lin, c, -1.0, &[]);
    assert!(plain > rho + 0.05, "without hints {plain} vs rho {rho}");
    let v = nalgebra::DVector::from_fn(n, |i, _| rho.powi(-(i as i32)));
    let hinted = disc_bound(&lin, c, -1.0, &[v]);
    assert!((hinted - rho).abs() < 1e-12, "with the Perron vector {hinted} vs rho {rho}");
}

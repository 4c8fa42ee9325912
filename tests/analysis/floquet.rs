//! Floquet multipliers of aero_lift's periodic responses (Wu, Zeng, Gao 2021,
//! sec. 4), each checked a second way: against the characteristic roots of
//! the equilibrium (H = 0: the multipliers are exp(lambda T)), between the two
//! discretisations, and against the growth of a perturbation in direct
//! simulation.

use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
use maglev::analysis::harmonic;
use maglev::analysis::spectrum::{Linearization, SpectrumOptions};
use maglev::dynamics::model::C64;
use maglev::dynamics::models;

const F: f64 = 10.0;

fn response(set: &[(&str, f64)]) -> (Vec<f64>, harmonic::Response) {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let mut s = vec![("f", F)];
    s.extend_from_slice(set);
    let p = m.info().params_with(&s).unwrap();
    let r = harmonic::converged(m, &p, 2.0 * std::f64::consts::PI * F, 1e-10, 16).unwrap();
    (p, r)
}

fn system<'a>(p: &[f64], r: &'a harmonic::Response) -> PeriodicSystem<'a> {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    PeriodicSystem::of(m, p, r)
}

/// Distance from `z` to the nearest of `set`.
fn nearest(set: &[C64], z: C64) -> f64 {
    set.iter().map(|v| (v - z).norm()).fold(f64::INFINITY, f64::min)
}

#[test]
fn equilibrium_multipliers_are_exp_lambda_t() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    for (tp, td) in [(0.005, 0.0), (0.011, 0.0), (0.004, 0.002)] {
        let (p, r) = response(&[("H", 0.0), ("t_p", tp), ("t_d", td)]);
        assert!(r.amplitude[0] < 1e-14, "H = 0 has the equilibrium as its response");
        let lin = Linearization::of(m, &p).unwrap();
        let roots = lin.roots(SpectrumOptions { nodes: 40, count: 4 });
        let sys = system(&p, &r);
        let t = r.period();
        let cheb = sys.multipliers(Discretisation::Chebyshev { nodes: 16 }).unwrap();
        // the rightmost pair gives the largest multipliers
        for lambda in [roots[0].lambda, roots[0].lambda.conj()] {
            let expected = (lambda * t).exp();
            let err = nearest(&cheb.values[..4], expected);
            println!("t_p {tp} t_d {td}: lambda {lambda:.6} -> {expected:.8}, chebyshev off by {err:.2e}");
            assert!(err < 1e-9, "chebyshev at t_p = {tp}");
        }
        // the paper's finite differences converge to the same at first order
        let expected = (roots[0].lambda * t).exp();
        let e: Vec<f64> = [25, 50, 100]
            .iter()
            .map(|&n| {
                nearest(&sys.multipliers(Discretisation::FiniteDifference { stages: n }).unwrap().values[..4], expected)
            })
            .collect();
        println!("  finite differences N = 25, 50, 100 off by {:.2e}, {:.2e}, {:.2e}", e[0], e[1], e[2]);
        for w in e.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!((0.8..1.2).contains(&order), "first order: {order}");
        }
    }
}

#[test]
fn forced_response_two_discretisations_agree() {
    // Fig. 2's case under 25 kN, with both delays
    let (p, r) = response(&[("H", 25000.0), ("t_p", 0.005), ("t_d", 0.001)]);
    assert!(r.amplitude[0] > 1e-4);
    let sys = system(&p, &r);
    let c12 = sys.multipliers(Discretisation::Chebyshev { nodes: 12 }).unwrap();
    let c24 = sys.multipliers(Discretisation::Chebyshev { nodes: 24 }).unwrap();
    let f50 = sys.multipliers(Discretisation::FiniteDifference { stages: 50 }).unwrap();
    let f100 = sys.multipliers(Discretisation::FiniteDifference { stages: 100 }).unwrap();
    let (a, b) = (c12.values[0], c24.values[0]);
    // the dominant pair: compare the one in the upper half plane
    let up = |v: &[C64]| v[..2].iter().copied().find(|z| z.im >= 0.0).unwrap();
    let rich = up(&f100.values) * 2.0 - up(&f50.values);
    println!(
        "chebyshev 12: {:.10}, 24: {:.10}; fd 50 {:.8}, 100 {:.8}, extrapolated {:.8}",
        a,
        b,
        up(&f50.values),
        up(&f100.values),
        rich
    );
    assert!((c12.spectral_radius() - c24.spectral_radius()).abs() < 1e-9);
    assert!((up(&c24.values) - rich).norm() < 2e-6, "Richardson-extrapolated finite differences = Chebyshev");
    assert!((up(&c24.values) - up(&f100.values)).norm() > (up(&c24.values) - rich).norm() * 10.0);
}

/// The largest multiplier predicts how a perturbation of the periodic
/// response grows or decays per period; a direct simulation (method of
/// steps, DOPRI5) started on the response plus a perturbation measures it.
#[test]
fn verdict_equals_perturbation_growth_in_simulation() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    for tp in [0.009, 0.0105] {
        let (p, r) = response(&[("H", 25000.0), ("t_p", tp)]);
        let sys = system(&p, &r);
        let rho = sys.multipliers(Discretisation::Chebyshev { nodes: 16 }).unwrap().spectral_radius();
        let measured =
            maglev::analysis::floquet::growth_by_simulation(m, &p, r.period(), &|s| r.at(s), 1e-6, 40).unwrap();
        println!("t_p = {tp}: largest multiplier {rho:.6}, simulated growth per period {measured:.6}");
        assert!((measured - rho).abs() < 1e-4 * rho, "t_p = {tp}");
        assert_eq!(measured > 1.0, rho > 1.0);
    }
}

/// A short delay makes the history stiff; Radau IIA then takes the
/// coefficients' step where RK4 needed thousands. Checked two ways: for
/// constant coefficients against the characteristic root (y' = a y + b
/// y(t - tau): lambda = a + b exp(-lambda tau), solved here by Newton), and
/// for aero_lift's forced response against RK4 at its stable step.
#[test]
fn short_delays_by_radau_equal_the_root_and_rk4() {
    use maglev::analysis::floquet::Integrator;
    let (a, b) = (-1.0, -2.0);
    for tau in [1e-4, 1e-3, 1e-2] {
        let sys = PeriodicSystem::new(0.1, vec![tau], 1, move |_t: f64| {
            vec![nalgebra::DMatrix::from_element(1, 1, a), nalgebra::DMatrix::from_element(1, 1, b)]
        });
        let mut lambda = a + b;
        for _ in 0..50 {
            let f = lambda - a - b * (-lambda * tau).exp();
            let df = 1.0 + b * tau * (-lambda * tau).exp();
            lambda -= f / df;
        }
        let m = sys.multipliers(Discretisation::Chebyshev { nodes: 12 }).unwrap();
        let exact = (lambda * 0.1).exp();
        assert!((m.values[0].norm() - exact).abs() < 1e-10 * exact, "tau = {tau}: {} vs {exact}", m.values[0]);
        if tau < 1e-3 {
            assert!(m.steps <= 256, "tau = {tau}: {} steps (Radau takes the smooth step)", m.steps);
        }
    }
    for tp in [5e-5, 1e-4] {
        let (p, r) = response(&[("H", 25000.0), ("t_p", tp)]);
        let sys = system(&p, &r);
        let d = Discretisation::Chebyshev { nodes: 12 };
        let (fast, slow) = (sys.multipliers(d).unwrap(), sys.multipliers_by(d, Integrator::Rk4).unwrap());
        eprintln!(
            "t_p = {tp}: Radau {} steps, RK4 {} steps, largest {} vs {}",
            fast.steps, slow.steps, fast.values[0], slow.values[0]
        );
        assert!(fast.steps * 10 < slow.steps, "t_p = {tp}: Radau is used");
        for z in &fast.values[..4] {
            assert!(nearest(&slow.values, *z) < 1e-9, "t_p = {tp}: {z} not among RK4's");
        }
    }
}

/// Multipliers in closed form of a delay system with a sharply varying
/// coefficient: `y'(t) = a(t) y(t) + b y(t - T)`, the delay equal to the
/// period. A Floquet solution `y(t + T) = mu y(t)` has `y(t - T) = y(t)/mu`,
/// so `mu = exp(int_0^T a + b T / mu)`, i.e. `mu_k = b T / W_k(b T e^{-cT})`
/// over the branches `W_k` of Lambert's function, with `int_0^T a = c T`.
/// Here `a(t) = c + A (e^{kappa cos(2 pi t / T)} - I0(kappa))` (its mean is c
/// by the series of the Bessel function I0): a pulse that RK4 needs many
/// steps a period to resolve. Every multiplier down to |mu| ~ 0.02 is right
/// to 1e-9 once the nodes are raised by the estimate of
/// [`PeriodicSystem::multipliers_converged`] (at a fixed 16 they are off by 1e-4).
#[test]
fn multipliers_of_a_sharp_periodic_delay_system_equal_lambert_w() {
    let (t, b, c, amp, kappa) = (1.0f64, 0.5f64, -0.3f64, 0.02f64, 4.0f64);
    // I0(kappa) = sum (kappa/2)^(2m) / (m!)^2
    let (mut i0, mut term) = (0.0, 1.0);
    for m in 1..60 {
        i0 += term;
        term *= (kappa / 2.0).powi(2) / (m * m) as f64;
    }
    let a = move |s: f64| c + amp * ((kappa * (2.0 * std::f64::consts::PI * s / t).cos()).exp() - i0);
    let sys = PeriodicSystem::new(t, vec![t], 1, move |s: f64| {
        vec![nalgebra::DMatrix::from_element(1, 1, a(s)), nalgebra::DMatrix::from_element(1, 1, b)]
    });
    let x = C64::new(b * t * (-c * t).exp(), 0.0);
    // W_k(x) by Newton on w e^w = x from the asymptotic branch value
    let w = |k: i32| {
        let l = x.ln() + C64::new(0.0, 2.0 * std::f64::consts::PI * k as f64);
        let mut w = if k == 0 { C64::new(0.5, 0.0) } else { l - l.ln() };
        for _ in 0..60 {
            let e = w.exp();
            w -= (w * e - x) / (e * (w + 1.0));
        }
        assert!((w * w.exp() - x).norm() < 1e-14);
        w
    };
    let exact: Vec<C64> = (-3..=3).map(|k| C64::new(b * t, 0.0) / w(k)).collect();
    // at a fixed 16 nodes the smallest of them are off by 1e-4; raised by an
    // error estimate every one is right to 1e-9, and the estimate bounds the error
    let fixed = sys.multipliers(Discretisation::Chebyshev { nodes: 16 }).unwrap();
    let worst16 = exact.iter().map(|z| nearest(&fixed.values, *z)).fold(0.0, f64::max);
    let conv = sys.multipliers_converged(16, exact.len(), 1e-9, 64).unwrap();
    let worst = exact.iter().map(|z| nearest(&conv.multipliers.values, *z)).fold(0.0, f64::max);
    eprintln!(
        "16 nodes: off by {worst16:.1e}; converged at {} nodes: off by {worst:.1e}, estimate {:.1e}",
        conv.multipliers.discretisation.resolution(),
        conv.error
    );
    assert!(worst16 > 1e-6, "the test resolves nothing: {worst16:e} at 16 nodes");
    assert!(conv.met && worst < 1e-9 && worst <= conv.error.max(1e-13), "{worst:e} (estimate {:e})", conv.error);
}

/// Radau's step is accepted only where the trivial multiplier (exactly 1)
/// says it is right: on aero_lift's slow orbit next to its homoclinic end
/// (t_d = 34 ms, period 1.6 s, 63 harmonics) at 36 nodes, where the history
/// is stiff enough for Radau, its first step left the trivial multiplier
/// 4.4e-5 from 1 and the leading one as far off. The automatic choice now
/// agrees with RK4 (Richardson-extrapolated) at the same nodes.
#[test]
fn the_automatic_integrator_is_as_exact_as_rk4_on_a_slow_orbit() {
    use maglev::analysis::branch::{from_hopf, Options};
    use maglev::analysis::floquet::Integrator;
    use maglev::analysis::hopf::Tracker;
    let m = models::find("aero_lift", None).unwrap();
    let info = m.info();
    let p = maglev::dynamics::params::with(&info.default_params(), info.param("t_d").unwrap(), 0.034);
    let h = Tracker::new(m, &p, "t_p").unwrap().crossings(0.0088, 0.0095, 40).unwrap().remove(0);
    let mut o = Options::new((0.0088, 0.0095));
    o.nodes = 0;
    let b = from_hopf(m, &h, &o, |_| {}).unwrap();
    let last = b.points.last().unwrap();
    assert!(last.response.period() > 1.5, "period {}", last.response.period());
    let q = maglev::dynamics::params::with(&p, h.param_index, last.param);
    let sys = PeriodicSystem::of(m, &q, &last.response);
    let d = Discretisation::Chebyshev { nodes: 36 };
    let radau = sys.multipliers_by(d, Integrator::Radau).unwrap().nontrivial();
    let auto = sys.multipliers_by(d, Integrator::Auto).unwrap().nontrivial();
    let rk4 = sys.multipliers_by(d, Integrator::Rk4).unwrap().nontrivial();
    eprintln!(
        "trivial: radau {:.1e}, auto {:.1e}, rk4 {:.1e}",
        (radau.0 - 1.0).norm(),
        (auto.0 - 1.0).norm(),
        (rk4.0 - 1.0).norm()
    );
    // the case: Radau's first step is off
    assert!((radau.0 - 1.0).norm() > 1e-6, "{}", radau.0);
    assert!((auto.0 - 1.0).norm() < 1e-7, "{}", auto.0);
    assert!((auto.1[0] - rk4.1[0]).norm() < 1e-8, "{} vs {}", auto.1[0], rk4.1[0]);
}

//! Delays written as combinations of declared delays (`x(t - 2*tau)`,
//! `x(t - tau/2)`, `x(t - tau - tau_s)`): tests/data/hayes_combined.toml,
//! Hayes' equation x' = a x + b x(t - T) with T such a combination, against
//! Hayes' closed form T_c = arccos(-a/b) / sqrt(b^2 - a^2), against the same
//! equation written with its delay declared (tests/data/hayes.toml) and, with
//! two delays of one parameter, against the characteristic equation itself.

use maglev::analysis::hopf::Tracker;
use maglev::analysis::margin::{delay_margin, DelayMargin};
use maglev::dynamics::dde::{Options as SimOptions, Simulator};
use maglev::dynamics::params::with;
use maglev::Model;

fn load(file: &str, variant: &str) -> &'static dyn Model {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(file);
    let models = maglev::dynamics::runtime::load(&path).unwrap();
    models.into_iter().find(|m| m.info().variant == variant).unwrap_or_else(|| panic!("{file}: no variant {variant}"))
}

/// Hayes' critical delay T_c for b < -|a|.
fn hayes_tc(a: f64, b: f64) -> f64 {
    f64::acos(-a / b) / (b * b - a * a).sqrt()
}

/// The delay margin in tau of each variant is where its T reaches T_c:
/// tau_c = T_c/2, 2 T_c, T_c - tau_s; to 1e-9 over coefficients whose
/// critical delays span 0.02 to 4 s. Where T_c < tau_s (a = 2, b = -20:
/// T_c = 0.074 s) the sum is past T_c at tau = 0: unstable there.
#[test]
fn combined_delays_lose_stability_where_their_sum_reaches_hayes_critical_delay() {
    let tau_s = 0.1;
    // tau_c from T_c: T = factor tau + tau_s_part
    let cases = [("double", 2.0, 0.0), ("half", 0.5, 0.0), ("sum", 1.0, tau_s)];
    let mut worst = 0.0f64;
    for (variant, factor, offset) in cases {
        let expected = |tc: f64| (tc - offset) / factor;
        let m = load("hayes_combined.toml", variant);
        let info = m.info();
        let (ia, ib, it) = (info.param("a").unwrap(), info.param("b").unwrap(), info.param("tau").unwrap());
        assert_eq!(info.params[info.param("tau_s").unwrap()].value, tau_s);
        for (a, b) in [(-1.0, -2.0), (0.0, -1.0), (0.5, -3.0), (-3.0, -3.5), (2.0, -20.0)] {
            let exact = expected(hayes_tc(a, b));
            let p = with(&with(&info.default_params(), ia, a), ib, b);
            if exact < 0.0 {
                assert_eq!(delay_margin(m, &p, it), DelayMargin::Unstable(0.0), "{variant}, a = {a}, b = {b}");
                continue;
            }
            let DelayMargin::At(d) = delay_margin(m, &p, it) else {
                panic!("{variant}, a = {a}, b = {b}: {:?} (expected {exact})", delay_margin(m, &p, it))
            };
            worst = worst.max((d - exact).abs() / exact);
            assert!((d - exact).abs() <= 1e-9 * exact, "{variant}, a = {a}, b = {b}: {d} vs {exact}");
        }
    }
    eprintln!("critical delays of combined delays within {worst:.1e} of Hayes' closed form");
}

/// `x(t - 2*tau)` at tau is `x(t - tau)` at 2 tau: the same trajectory of
/// the integrator, sample for sample (2 tau is exact in floating point).
#[test]
fn a_doubled_delay_simulates_as_the_declared_delay_twice_as_long() {
    let double = load("hayes_combined.toml", "double");
    let plain = load("hayes.toml", "");
    let tau = 0.37;
    let pd = with(&double.info().default_params(), double.info().param("tau").unwrap(), tau);
    let pp = with(&plain.info().default_params(), plain.info().param("tau").unwrap(), 2.0 * tau);
    let opts = SimOptions { rtol: 1e-10, atol: 1e-13, ..SimOptions::default() };
    let mut s1 = Simulator::new(double, &pd, &[1e-3], 0.0, opts).unwrap();
    let mut s2 = Simulator::new(plain, &pp, &[1e-3], 0.0, opts).unwrap();
    let mut moved = 0.0f64;
    for k in 1..=200 {
        let t = 0.05 * k as f64;
        s1.advance(t).unwrap();
        s2.advance(t).unwrap();
        assert_eq!(s1.state(), s2.state(), "t = {t}");
        moved = moved.max((s1.state()[0] - 1e-3).abs());
    }
    assert!(moved > 1e-4, "the state moves: {moved}");
}

/// Two delays of one parameter, x' = a x + b x(t - 2 tau) + c x(t - tau):
/// at the Hopf point found by the scan in tau, lambda = i omega solves the
/// characteristic equation lambda = a + b e^{-2 lambda tau} + c e^{-lambda tau}
/// (evaluated here, not by the library) to 1e-10, and the equilibrium is
/// stable just below that tau and unstable just above it (the rightmost
/// root's real part).
#[test]
fn two_delays_of_one_parameter_cross_where_the_characteristic_equation_says() {
    let m = load("hayes_combined.toml", "both");
    let info = m.info();
    let labels: Vec<String> = (0..info.n_delays()).map(|k| info.delay_label(k)).collect();
    assert_eq!(labels, ["2*tau", "tau"], "the delays the equation writes, tau_s none of them");
    let it = info.param("tau").unwrap();
    for (a, b, c) in [(-1.0, -2.0, 0.5), (-0.5, -1.5, -0.8), (0.2, -3.0, 1.0)] {
        let p = [("a", a), ("b", b), ("c", c)]
            .iter()
            .fold(info.default_params(), |p, &(n, v)| with(&p, info.param(n).unwrap(), v));
        let h = Tracker::new(m, &p, "tau").unwrap().crossings(0.001, 5.0, 40).unwrap().remove(0);
        let (w, tau) = (h.omega, h.critical);
        let lambda = num_complex::Complex64::new(0.0, w);
        let residual = lambda - a - b * (-2.0 * lambda * tau).exp() - c * (-lambda * tau).exp();
        eprintln!(
            "a = {a}, b = {b}, c = {c}: tau_c = {tau:.12} s, omega = {w:.9} rad/s, residual {:.1e}",
            residual.norm()
        );
        assert!(residual.norm() < 1e-10 * (a.abs() + b.abs() + c.abs()), "residual {residual}");
        let re = |t: f64| maglev::analysis::margin::rightmost(m, &with(&p, it, t)).unwrap();
        assert!(re(tau * (1.0 - 1e-4)) < 0.0 && re(tau * (1.0 + 1e-4)) > 0.0);
    }
}

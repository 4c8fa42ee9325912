//! The stability margins of an equilibrium (`analysis::margin`, the FMUs'
//! `stability.*` outputs) against Hayes' closed form, over many coefficients.

use maglev::analysis::margin::{delay_margin, rightmost, DelayMargin};
use maglev::dynamics::params::with;

fn hayes() -> &'static dyn maglev::Model {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/hayes.toml");
    maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0)
}

/// For b < -|a| the equilibrium loses stability at tau_c = arccos(-a/b) /
/// sqrt(b^2 - a^2) (Hayes 1950), whatever tau is set to; the rightmost root at
/// tau = 0 is a + b.
#[test]
fn hayes_delay_margin_is_the_closed_form() {
    let m = hayes();
    let info = m.info();
    let (ia, ib, it) =
        (info.param_index("a").unwrap(), info.param_index("b").unwrap(), info.param_index("tau").unwrap());
    let mut worst = 0.0f64;
    for (a, b) in [(-1.0, -2.0), (0.0, -1.0), (0.5, -3.0), (-3.0, -3.5), (2.0, -20.0), (-0.1, -50.0)] {
        for set in [0.0, 0.3, 2.0] {
            let p = with(&with(&with(&info.default_params(), ia, a), ib, b), it, set);
            let exact = f64::acos(-a / b) / (b * b - a * a).sqrt();
            let DelayMargin::At(d) = delay_margin(m, &p, it) else {
                panic!("a = {a}, b = {b}: {:?}", delay_margin(m, &p, it))
            };
            worst = worst.max((d - exact).abs() / exact);
            assert!((d - exact).abs() <= 1e-9 * exact, "a = {a}, b = {b}, tau = {set}: {d} vs {exact}");
        }
        let r0 = rightmost(m, &with(&with(&with(&info.default_params(), ia, a), ib, b), it, 0.0)).unwrap();
        assert!((r0 - (a + b)).abs() < 1e-9 * (a + b).abs().max(1.0), "{r0} vs {}", a + b);
    }
    eprintln!("delay margins within {worst:.1e} of Hayes' closed form");
}

/// Unstable without delay (a + b > 0): the margin is the lowest delay, 0 s;
/// the delay out of the loop (b = 0) or too weak to destabilise (|b| < -a):
/// no delay makes it lose stability.
#[test]
fn hayes_unstable_and_delay_independent_cases() {
    let m = hayes();
    let info = m.info();
    let (ia, ib) = (info.param_index("a").unwrap(), info.param_index("b").unwrap());
    let it = info.param_index("tau").unwrap();
    let p = |a: f64, b: f64| with(&with(&info.default_params(), ia, a), ib, b);
    assert_eq!(delay_margin(m, &p(1.0, -0.5), it), DelayMargin::Unstable(0.0));
    assert_eq!(delay_margin(m, &p(-1.0, 0.0), it), DelayMargin::Never);
    assert_eq!(delay_margin(m, &p(-2.0, 1.0), it), DelayMargin::Never, "stable for every delay up to 100 s");
    assert_eq!(DelayMargin::Never.value(), f64::INFINITY);
}

//! Critical delay of aero_lift's forced response (Wu, Zeng, Gao 2021,
//! Table 2): Floquet by Chebyshev collocation, checked against the paper's
//! finite-difference approximation (Richardson-extrapolated) and against the
//! spectral method's critical delay of the equilibrium alone.

use maglev::analysis::critical::{critical_delay, richardson, Search};
use maglev::analysis::floquet::Discretisation;
use maglev::analysis::hopf::Tracker;
use maglev::dynamics::models;

const CHEB: Discretisation = Discretisation::Chebyshev { nodes: 12 };

#[test]
fn forced_critical_delay_two_discretisations_and_the_equilibrium() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let info = m.info();
    let (fi, ti) = (info.param_index("f").unwrap(), info.param_index("t_p").unwrap());
    for (cl, h) in [(0.0, 25000.0), (-1.2, 25000.0), (0.0, 1.0)] {
        let p = m.info().params_with(&[("H", h), ("f", 10.0), ("C_L", cl)]).unwrap();
        let search = |range, samples, d| Search { forcing: fi, delay: ti, range, samples, tol: 1e-10, d };
        let c =
            critical_delay(m, &p, &search((0.001, 0.03), 29, CHEB)).unwrap().expect("loses stability in (1, 30) ms");
        assert!((c.multiplier.norm() - 1.0).abs() < 1e-8);
        let (lo, hi) = (0.98 * c.delay, 1.02 * c.delay);
        let fd = |n| {
            critical_delay(m, &p, &search((lo, hi), 1, Discretisation::FiniteDifference { stages: n }))
                .unwrap()
                .unwrap()
                .delay
        };
        let (f50, f100) = (fd(50), fd(100));
        let rich = richardson(f50, f100);
        let eq = Tracker::new(m, &p, "t_p").unwrap().crossings(0.0005, 0.03, 30).unwrap()[0].critical;
        println!("C_L = {cl}, H = {h} N: chebyshev {:.9} s, finite differences N = 50: {f50:.9}, 100: {f100:.9}, extrapolated {rich:.9}; equilibrium {eq:.9} s", c.delay);
        assert!((rich - c.delay).abs() < 2e-5 * c.delay, "extrapolated finite differences agree with Chebyshev");
        assert!((f100 - c.delay).abs() < (f50 - c.delay).abs(), "finite differences converge");
        if h < 10.0 {
            // without forcing the response is the equilibrium: the same delay as its Hopf point
            assert!((c.delay - eq).abs() < 1e-8 * eq, "H -> 0: {} vs {eq}", c.delay);
        } else {
            // 25 kN moves it only slightly (the response is about 1 mm)
            assert!((c.delay - eq).abs() < 1e-3 * eq && c.delay != eq);
        }
    }
}

/// With v = 600 km/h, upward lift C_L = 1.2 needs I0 = 23.7 A > k_p delta0 =
/// 20 A: the equilibrium is statically unstable (a positive real root) and
/// no delay makes the response stable.
#[test]
fn upward_lift_at_600_kmh_is_unstable_at_every_delay() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let info = m.info();
    let (fi, ti) = (info.param_index("f").unwrap(), info.param_index("t_p").unwrap());
    let p = m.info().params_with(&[("H", 25000.0), ("f", 10.0), ("C_L", 1.2)]).unwrap();
    let pd = m.pd(&p);
    let i0 = pd[info.params.len() + info.derived.iter().position(|d| d.name == "I0").unwrap()];
    assert!(i0 > 2000.0 * 0.01, "I0 = {i0} A");
    let s = Search { forcing: fi, delay: ti, range: (0.0, 0.03), samples: 30, tol: 1e-9, d: CHEB };
    assert!(critical_delay(m, &p, &s).unwrap().is_none());
    let s = maglev::analysis::critical::stability(m, &p, fi, CHEB).unwrap();
    assert!(
        s.multipliers.values[0].im.abs() < 1e-9 && s.multipliers.values[0].re > 1.0,
        "a real multiplier above 1: {}",
        s.multipliers.values[0]
    );
}

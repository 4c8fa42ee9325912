//! Hopf curves in two parameters against independent boundaries: the
//! Hurwitz condition Delta_(n-1) = 0 (an ODE), the grid of the stability
//! chart (Hu 2020, Fig. 2), and Hopf points found in one parameter by the
//! spectral scan at fixed values of the other (Wu 2021, Fig. 11).

use maglev::analysis::hopf::Tracker;
use maglev::analysis::hopf_curve::{from_hopf, Options};
use maglev::analysis::hurwitz;
use maglev::analysis::region::{linspace, stability_region};
use maglev::analysis::spectrum::{char_poly, Linearization};
use maglev::dynamics::model::Model;
use maglev::dynamics::models;
use maglev::dynamics::params::with;

/// Hu 2020's beam_mode in (k_p, k_d): every point of the curve satisfies the
/// Hurwitz condition (k_p solved from Delta_4 = 0 at the curve's k_d equals
/// the curve's to 1e-8 relative), and the curve passes between the last
/// stable and the first unstable cell of every row of the 100 x 100 grid of
/// Fig. 2 (stable on the left of the Hopf boundary).
#[test]
fn beam_mode_hopf_curve_is_the_hurwitz_boundary_and_the_grid_boundary() {
    let m = models::find("beam_mode", None).unwrap();
    let info = m.info();
    let base = info.default_params();
    let (kp, kd) = (info.param("kp").unwrap(), info.param("kd").unwrap());
    let h = Tracker::new(m, &with(&base, kd, 100.0), "kp").unwrap().crossings(1300.0, 2500.0, 40).unwrap().remove(0);
    let t = std::time::Instant::now();
    let c = from_hopf(m, &h, kd, &Options::new((1300.0, 2500.0))).unwrap();
    eprintln!("{} points in {:?}; ends: {:?}", c.points.len(), t.elapsed(), c.ends);
    assert!(c.points.len() >= 50);
    let delta4 = |kpv: f64, kdv: f64| {
        let p = with(&with(&base, kp, kpv), kd, kdv);
        let a = hurwitz::from_ascending(&char_poly(&Linearization::of(m, &p).unwrap().a[0]));
        let d = hurwitz::determinants(&a);
        d[d.len() - 2]
    };
    let mut worst: f64 = 0.0;
    for q in &c.points {
        // secant on Delta_4(k_p) at the curve's k_d, from 1 % either side
        let (mut x0, mut x1) = (q.p1 * 0.99, q.p1 * 1.01);
        let (mut f0, mut f1) = (delta4(x0, q.p2), delta4(x1, q.p2));
        for _ in 0..60 {
            let x2 = x1 - f1 * (x1 - x0) / (f1 - f0);
            (x0, f0) = (x1, f1);
            x1 = x2;
            f1 = delta4(x1, q.p2);
            if (x1 - x0).abs() < 1e-14 * x1.abs() {
                break;
            }
        }
        worst = worst.max((x1 - q.p1).abs() / q.p1);
        assert!(q.omega > 0.0 && q.l1.is_some());
    }
    assert!(worst < 1e-8, "Hurwitz k_p differs by {worst:e} (relative)");
    // the grid of Fig. 2
    let (xs, ys) = (linspace(1300.0, 2500.0, 100), linspace(0.0, 400.0, 100));
    let grid = stability_region(m, &base, "kp", &xs, "kd", &ys).unwrap();
    let dx = xs[1] - xs[0];
    let mut checked = 0;
    for (r, &y) in ys.iter().enumerate() {
        // stable on the left: the last stable column before an unstable one, in this row
        let Some(j) = (0..xs.len() - 1).find(|&j| grid[r][j] && !grid[r][j + 1]) else { continue };
        // the curve's k_p at this k_d
        let Some(x) = c.p1_where(y, xs[j]) else { continue };
        assert!(
            x >= xs[j] - dx && x <= xs[j + 1] + dx,
            "k_d = {y}: curve k_p = {x}, grid between {} and {}",
            xs[j],
            xs[j + 1]
        );
        checked += 1;
    }
    assert!(checked >= 80, "only {checked} rows compared");
}

/// Wu 2021's aero_lift (C_L = 0, H = 25 kN, k_p = 2000 V/m, k_d = 20 V s/m):
/// the Hopf curve in (t_p, t_d) through the point at t_d = 30 ms gives, at
/// each t_d of Fig. 11's axis, the critical t_p of the equilibrium that the
/// one-parameter spectral scan finds at that t_d.
#[test]
fn aero_lift_hopf_curve_in_the_two_delays_equals_the_scans() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let info = m.info();
    let set = [("H", 25000.0), ("kp", 2000.0), ("kd", 20.0), ("f", 10.0), ("t_p", 0.0), ("t_d", 0.03)];
    let base = info.params_with(&set).unwrap();
    let td = info.param("t_d").unwrap();
    let scan = |tdv: f64| {
        Tracker::new(m, &with(&base, td, tdv), "t_p").unwrap().crossings(1e-4, 0.03, 60).ok().map(|mut v| v.remove(0))
    };
    let h = scan(0.03).expect("a Hopf point in t_p at t_d = 30 ms");
    let c = from_hopf(m, &h, td, &Options::new((1e-4, 0.03))).unwrap();
    eprintln!("{} points; ends: {:?}", c.points.len(), c.ends);
    let mut compared = 0;
    for tdv in linspace(0.0, 0.06, 13) {
        let Some(hs) = scan(tdv) else { continue };
        // the curve's t_p where its t_d equals tdv, nearest the scanned crossing
        let Some(tp) = c.p1_where(tdv, hs.critical) else { continue };
        // linear interpolation between points: second order in the step
        assert!((tp - hs.critical).abs() < 1e-6, "t_d = {tdv}: curve t_p = {tp}, scan {}", hs.critical);
        compared += 1;
    }
    assert!(compared >= 5, "only {compared} delays compared");
}

/// The count of other unstable roots, taken by collocation at every 8th
/// point and refined where it changes, equals the count at every point
/// (delayed_pd in (tau, k_p), where it changes along the curve).
#[test]
fn other_unstable_roots_are_counted_at_every_point() {
    use maglev::analysis::spectrum::SpectrumOptions;
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let info = m.info();
    let base = info.default_params();
    let (tau, kp) = (info.param("tau").unwrap(), info.param("kp").unwrap());
    let h = Tracker::new(m, &base, "tau").unwrap().crossings(0.01, 0.1, 40).unwrap().remove(0);
    let c = from_hopf(m, &h, kp, &Options::new((0.01, 0.1))).unwrap();
    let mut changes = 0;
    for w in c.points.windows(2) {
        changes += usize::from(w[0].others_unstable != w[1].others_unstable);
    }
    assert!(changes > 0, "the count changes along this curve");
    for q in &c.points {
        let p = with(&with(&base, tau, q.p1), kp, q.p2);
        let roots = Linearization::of(m, &p).unwrap().roots(SpectrumOptions { nodes: 24, count: 8 });
        let n = roots
            .iter()
            .filter(|r| {
                r.lambda.re > 1e-7 * r.lambda.norm().max(1.0) && (r.lambda.im.abs() - q.omega).abs() > 1e-6 * q.omega
            })
            .count();
        assert_eq!(n, q.others_unstable, "tau = {}, kp = {}", q.p1, q.p2);
    }
}

/// A Bautin point in closed form (tests/data/bautin_two_parameters.toml): on
/// the Hopf curve b1 = sin(b2), omega = 1 + b2^2/4, l1 = 2 (exp(b2) - 2) / omega
/// (the factor 2 from |q| = 1: x + i y = sqrt(2) z) changes sign at b2 = ln 2. l1 is not linear along the curve, so the zero of
/// the chord between two curve points is off (by 3e-7 in b1 at the default
/// steps); refined along the curve the point is exact to 1e-12.
#[test]
fn bautin_point_is_refined_onto_l1_equal_zero() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bautin_two_parameters.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let info = m.info();
    let base = info.default_params();
    let b2 = info.param("b2").unwrap();
    let h = Tracker::new(m, &base, "b1").unwrap().crossings(-1.0, 1.0, 40).unwrap().remove(0);
    // the start: b1 = sin(0.3)
    assert!((h.critical - 0.3f64.sin()).abs() < 1e-12, "{}", h.critical);
    let c = from_hopf(m, &h, b2, &Options::new((-1.0, 1.0))).unwrap();
    assert_eq!(c.bautin.len(), 1, "{:?}", c.bautin);
    let b = &c.bautin[0];
    let ln2 = std::f64::consts::LN_2;
    eprintln!("Bautin at b1 = {:.16}, b2 = {:.16}, omega = {:.16}", b.p1, b.p2, b.omega);
    assert!((b.p2 - ln2).abs() < 1e-12, "b2 = {}", b.p2);
    assert!((b.p1 - ln2.sin()).abs() < 1e-12, "b1 = {}", b.p1);
    assert!((b.omega - (1.0 + ln2 * ln2 / 4.0)).abs() < 1e-12, "omega = {}", b.omega);
    // every point's l1 is the closed form
    for q in &c.points {
        let l1 = 2.0 * (q.p2.exp() - 2.0) / (1.0 + q.p2 * q.p2 / 4.0);
        assert!((q.l1.unwrap() - l1).abs() < 1e-9, "b2 = {}: l1 {:?} against {l1}", q.p2, q.l1);
    }
}

/// delayed_pd (physical variant) in (tau, k_d): the Bautin point refined
/// along the curve is where the Hopf point in tau changes direction: at k_d
/// 1e-7 (relative) either side of it, the one-parameter scan in tau finds
/// l1 of opposite signs and equal sizes to 1 %, i.e. the zero of l1 (linear
/// over so short an interval) is within 1e-9 of the refined k_d.
#[test]
fn bautin_point_of_delayed_pd_separates_the_two_directions() {
    let m = models::find("delayed_pd", Some("physical")).unwrap();
    let info = m.info();
    let base = info.default_params();
    let kd = info.param("kd").unwrap();
    let h = Tracker::new(m, &base, "tau").unwrap().crossings(0.001, 0.2, 40).unwrap().remove(0);
    let c = from_hopf(m, &h, kd, &Options::new((0.001, 0.2))).unwrap();
    assert!(!c.bautin.is_empty());
    let b = &c.bautin[0];
    let l1_at = |kdv: f64| {
        let t = Tracker::new(m, &with(&base, kd, kdv), "tau").unwrap();
        let pts = t.crossings(b.p1 * 0.99, b.p1 * 1.01, 4).unwrap();
        pts.into_iter().min_by(|x, y| (x.critical - b.p1).abs().total_cmp(&(y.critical - b.p1).abs())).unwrap().l1
    };
    let (below, above) = (l1_at(b.p2 * (1.0 - 1e-7)), l1_at(b.p2 * (1.0 + 1e-7)));
    eprintln!("Bautin at tau = {}, kd = {}: l1 {below:e} / {above:e}, start {:e}", b.p1, b.p2, h.l1);
    assert!(below * above < 0.0, "l1 {below} and {above}");
    assert!((below + above).abs() < 1e-2 * (below - above).abs(), "l1 {below} and {above}");
}

/// `l2` at a Bautin point against closed forms, for the three ways a normal
/// form can be reached:
/// - tests/data/bautin_two_parameters.toml, already in normal form:
///   l2 = Re c2 / omega = -4 / omega (|q| = 1);
/// - tests/data/bautin_transformed.toml, the same after the change
///   x = u + 0.7 u v, y = v - 0.4 u^2, where every derivative of orders 2 to 5
///   enters (a wrong term of the generated sum would be off by O(1));
/// - tests/data/rotating_waves.toml, a delay equation whose orbits are
///   rotating waves z = r e^{i Omega t}: mu(r^2) and Omega(r^2) come from
///   i Omega = mu + i + kappa e^{-i Omega tau} + alpha r^2 + beta r^4, and
///   Re lambda'(mu - mu_c) = -(Re c1 r^2 / 2 + Re c2 r^4 / 4) along the branch
///   gives the Bautin point a_B and l2 by expanding to r^4 (the delay's
///   Delta' and Delta'' terms and Im c1 != 0 all enter).
///
/// D^4 and D^5 are differences of the generated D^3: to 1e-9 relative here.
#[test]
fn second_lyapunov_coefficient_at_bautin_points_equals_closed_forms() {
    let load = |f: &str| {
        let path = format!("{}/tests/data/{f}", env!("CARGO_MANIFEST_DIR"));
        maglev::dynamics::runtime::load(std::path::Path::new(&path)).unwrap().remove(0)
    };
    let ln2 = std::f64::consts::LN_2;
    for file in ["bautin_two_parameters.toml", "bautin_transformed.toml"] {
        let m = load(file);
        let info = m.info();
        let h = Tracker::new(m, &info.default_params(), "b1").unwrap().crossings(-1.0, 1.0, 40).unwrap().remove(0);
        let c = from_hopf(m, &h, info.param("b2").unwrap(), &Options::new((-1.0, 1.0))).unwrap();
        let b = &c.bautin[0];
        let omega = 1.0 + ln2 * ln2 / 4.0;
        let l2 = b.l2.unwrap();
        eprintln!("{file}: b2 = {:.16}, l2 = {l2:.15} (closed form {:.15})", b.p2, -4.0 / omega);
        assert!((b.p2 - ln2).abs() < 1e-12);
        assert!((l2 + 4.0 / omega).abs() < 1e-9 * 4.0 / omega, "{file}: l2 = {l2}");
    }
    // the rotating waves, in closed form
    let (kappa, tau, ai, br, bi) = (-0.5f64, 1.0f64, 0.5, -1.0, 0.3);
    let mut w0 = 1.0f64;
    for _ in 0..200 {
        w0 = 1.0 - kappa * (w0 * tau).sin();
    }
    let (s, co) = ((w0 * tau).sin(), (w0 * tau).cos());
    let lambda1 = maglev::dynamics::model::C64::new(1.0, 0.0)
        / (maglev::dynamics::model::C64::new(1.0, 0.0)
            + maglev::dynamics::model::C64::new(0.0, -w0 * tau).exp() * (kappa * tau));
    let d = 1.0 + kappa * tau * co;
    let w1 = ai / d;
    let w2 = (bi + kappa * tau * tau / 2.0 * s * w1 * w1) / d;
    let a_b = kappa * tau * s * w1;
    let m2 = kappa * tau * s * w2 + kappa * tau * tau / 2.0 * co * w1 * w1 - br;
    let l2_closed = -4.0 * lambda1.re * m2 / w0;
    let m = load("rotating_waves.toml");
    let info = m.info();
    let h = Tracker::new(m, &info.default_params(), "mu").unwrap().crossings(-1.0, 1.0, 40).unwrap().remove(0);
    assert!((h.critical + kappa * co).abs() < 1e-12 && (h.omega - w0).abs() < 1e-12);
    // at a = 0.2 the r^2 coefficient of mu(r^2) gives l1 = -2 Re lambda' m1 / omega
    let m1 = kappa * tau * s * w1 - 0.2;
    let l1_closed = -2.0 * lambda1.re * m1 / w0;
    assert!((h.l1 - l1_closed).abs() < 1e-12 * l1_closed.abs(), "l1 = {} against {l1_closed}", h.l1);
    let c = from_hopf(m, &h, info.param("a").unwrap(), &Options::new((-1.0, 1.0))).unwrap();
    assert_eq!(c.bautin.len(), 1, "{:?}", c.bautin);
    let b = &c.bautin[0];
    let l2 = b.l2.unwrap();
    eprintln!("rotating waves: a = {:.16} ({a_b:.16}), l2 = {l2:.15} ({l2_closed:.15})", b.p2);
    assert!((b.p2 - a_b).abs() < 1e-12, "a_B = {}", b.p2);
    assert!((l2 - l2_closed).abs() < 1e-9 * l2_closed.abs(), "l2 = {l2}");
}

/// A change of sign of l1 through a pole is not a Bautin point: on
/// delayed_pd's Hopf curve in (tau, k_p) l1 grows without bound towards
/// k_p = A2 sqrt(g) / A3, where the stiffness of eq. (5)'s linearisation
/// (d f3 / d z_a = A2 g - A3 sqrt(g) k_p) vanishes and a real root reaches
/// 0 (h11 = Delta(0)^{-1} ... does not exist): a zero-Hopf point, named so,
/// without l2, at that k_p to 1e-9; the other sign change is a Bautin point
/// with l1 = 0 there.
#[test]
fn a_pole_of_l1_is_a_zero_hopf_point() {
    use maglev::analysis::hopf_curve::CodimTwo;
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let info = m.info();
    let p = info.default_params();
    let v = |n: &str| p[info.param(n).unwrap()];
    let a1 = v("N").powi(2) * v("mu0") * v("S");
    let (a2, a3) = (4.0 * v("r") / a1, 2.0 / (v("M") * a1).sqrt());
    let kp0 = a2 * v("g").sqrt() / a3;
    let h = Tracker::new(m, &p, "tau").unwrap().crossings(0.001, 0.2, 40).unwrap().remove(0);
    let c = from_hopf(m, &h, info.param("kp").unwrap(), &Options::new((0.001, 0.2))).unwrap();
    let kinds: Vec<CodimTwo> = c.bautin.iter().map(|b| b.kind).collect();
    eprintln!("{:?}; closed-form zero-Hopf k_p = {kp0}", c.bautin);
    let zh: Vec<_> = c.bautin.iter().filter(|b| b.kind == CodimTwo::ZeroHopf).collect();
    assert_eq!(zh.len(), 1, "{kinds:?}");
    assert!((zh[0].p2 - kp0).abs() < 1e-9 * kp0, "zero-Hopf at {} against {kp0}", zh[0].p2);
    assert!(zh[0].l2.is_none());
    assert!(kinds.contains(&CodimTwo::Bautin), "{kinds:?}");
}

//! Curves of cycle bifurcations in two parameters against closed forms.

use maglev::analysis::branch::{from_hopf, Options as BranchOptions};
use maglev::analysis::cycle_curve::{from_branch, Kind, Options};
use maglev::analysis::hopf::Tracker;
use maglev::dynamics::model::Model;

/// aero_lift's Hopf point in t_p at `t_d` (s) and the branch from it, without multipliers.
fn aero_lift_branch(t_d: f64) -> (maglev::analysis::hopf::HopfPoint, maglev::analysis::branch::Branch) {
    let m = maglev::dynamics::models::find("aero_lift", None).unwrap();
    let info = m.info();
    let p = maglev::dynamics::params::with(&info.default_params(), info.param("t_d").unwrap(), t_d);
    let h = Tracker::new(m, &p, "t_p").unwrap().crossings(0.002, 0.02, 40).unwrap().remove(0);
    let mut o = BranchOptions::new((0.002, 0.02));
    o.nodes = 0;
    let b = from_hopf(m, &h, &o, |_| {}).unwrap();
    (h, b)
}

fn load(file: &str) -> &'static maglev::dynamics::runtime::RuntimeModel {
    let path = format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR"));
    maglev::dynamics::runtime::load(std::path::Path::new(&path)).unwrap().remove(0)
}

/// The Bautin normal form's fold-of-cycles curve (tests/data/bautin_unfolding.toml):
/// b1 = -b2^2/4 with the cycle r^2 = b2/2 of period 2 pi and the multiplier +1
/// (Kuznetsov, sec. 8.3), from the fold on the branch in b1 at b2 = 1.
#[test]
fn fold_of_cycles_curve_of_the_bautin_normal_form() {
    let m = load("bautin_unfolding.toml");
    let p = m.info().default_params();
    let h = Tracker::new(m, &p, "b1").unwrap().crossings(-0.5, 0.5, 40).unwrap().remove(0);
    let b = from_hopf(m, &h, &BranchOptions::new((-0.5, 0.5)), |_| {}).unwrap();
    let i2 = m.info().param("b2").unwrap();
    let t = std::time::Instant::now();
    let c = from_branch(m, &b, Kind::Fold, i2, &Options::new((0.05, 2.0)), |_| {}).unwrap();
    eprintln!("{} points in {:?}; ends {:?}", c.points.len(), t.elapsed(), c.ends);
    assert!(c.points.len() > 10);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for q in &c.points {
        let b1 = -q.p2 * q.p2 / 4.0;
        assert!((q.p1 - b1).abs() < 1e-10, "b2 = {}: b1 = {} vs {b1}", q.p2, q.p1);
        assert!((q.period - 2.0 * std::f64::consts::PI).abs() < 1e-9, "period {}", q.period);
        let r = (q.p2 / 2.0).sqrt();
        assert!((q.amplitude[0] - r).abs() < 1e-9, "radius {} vs {r}", q.amplitude[0]);
        let mu = q.multiplier.unwrap();
        assert!((mu - 1.0).norm() < 1e-5, "multiplier {mu}");
        (lo, hi) = (lo.min(q.p2), hi.max(q.p2));
    }
    assert_eq!((lo, hi), (0.05, 2.0), "{:?}", c.ends);
    assert!(c.special.is_empty(), "a parabola has no cusp: {:?}", c.special);
}

/// The same curve through coordinates where nothing is linear
/// (tests/data/bautin_two_parameters.toml): the folds lie on
/// b1 = sin(b2) - (exp(b2) - 2)^2/4 for b2 > ln 2, with r^2 = (exp(b2) - 2)/2 and
/// the period 2 pi / (1 + b2^2/4); towards b2 = ln 2 the cycles shrink onto the
/// Bautin point of the Hopf curve, where the curve ends.
#[test]
fn fold_of_cycles_curve_ends_at_the_bautin_point() {
    let m = load("bautin_two_parameters.toml");
    let info = m.info();
    let mut p = info.default_params();
    let i2 = info.param("b2").unwrap();
    p[i2] = 1.0;
    let b1_fold = |b2: f64| b2.sin() - (b2.exp() - 2.0).powi(2) / 4.0;
    let h = Tracker::new(m, &p, "b1").unwrap().crossings(0.0, 1.5, 40).unwrap().remove(0);
    assert!((h.critical - 1f64.sin()).abs() < 1e-9, "{}", h.critical);
    let b = from_hopf(m, &h, &BranchOptions::new((0.0, 1.5)), |_| {}).unwrap();
    let c = from_branch(m, &b, Kind::Fold, i2, &Options::new((-0.5, 1.5)), |_| {}).unwrap();
    eprintln!("{} points; ends {:?}", c.points.len(), c.ends);
    let mut worst = (0.0f64, 0.0f64);
    for q in &c.points {
        worst.0 = worst.0.max((q.p1 - b1_fold(q.p2)).abs());
        let w = 1.0 + q.p2 * q.p2 / 4.0;
        worst.1 = worst.1.max((q.period - 2.0 * std::f64::consts::PI / w).abs());
        // the radius where it is well conditioned: near the Bautin point a
        // fold of cycles fixes r^2 only to the square root of the residual
        let r2 = (q.p2.exp() - 2.0) / 2.0;
        if r2 > 1e-2 {
            let r = r2.sqrt();
            assert!((q.amplitude[0] - r).abs() < 1e-9, "b2 = {}: radius {} vs {r}", q.p2, q.amplitude[0]);
        }
    }
    eprintln!("largest errors: b1 {:.1e}, period {:.1e}", worst.0, worst.1);
    assert!(worst.0 < 1e-10 && worst.1 < 1e-9, "{worst:?}");
    let first = &c.points[0];
    assert!(c.ends[0].contains("Bautin"), "{:?}", c.ends);
    assert!((first.p2 - 2f64.ln()).abs() < 1e-3, "ends at b2 = {}", first.p2);
    assert_eq!(c.points.last().unwrap().p2, 1.5, "{:?}", c.ends);
}

/// A period-doubling curve in closed form (tests/data/flip_normal_form.toml):
/// mu = (1 + sin(s)/2)^2 - 1 with the period 2 pi / (1 + s^2/4), from the
/// period doubling at mu = 0 of the branch in mu at s = 0; the critical
/// multiplier by collocation is -1.
#[test]
fn period_doubling_curve_in_closed_form() {
    let m = load("flip_normal_form.toml");
    let p = m.info().default_params();
    let h = Tracker::new(m, &p, "mu").unwrap().crossings(-1.5, 1.0, 40).unwrap().remove(0);
    assert!((h.critical + 1.0).abs() < 1e-9, "{}", h.critical);
    let b = from_hopf(m, &h, &BranchOptions::new((-1.5, 1.0)), |_| {}).unwrap();
    let i2 = m.info().param("s").unwrap();
    let t = std::time::Instant::now();
    let c = from_branch(m, &b, Kind::PeriodDoubling, i2, &Options::new((-1.0, 1.5)), |_| {}).unwrap();
    eprintln!("{} points in {:?}; ends {:?}; start {:?}", c.points.len(), t.elapsed(), c.ends, c.start);
    assert!(c.start.param.abs() < 1e-8, "{:?}", c.start);
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    for q in &c.points {
        let mu = (1.0 + q.p2.sin() / 2.0).powi(2) - 1.0;
        worst.0 = worst.0.max((q.p1 - mu).abs());
        worst.1 = worst.1.max((q.period - 2.0 * std::f64::consts::PI / (1.0 + q.p2 * q.p2 / 4.0)).abs());
        worst.2 = worst.2.max((q.multiplier.unwrap() + 1.0).norm());
    }
    eprintln!("largest errors: mu {:.1e}, period {:.1e}, multiplier {:.1e}", worst.0, worst.1, worst.2);
    assert!(worst.0 < 1e-10 && worst.1 < 1e-9 && worst.2 < 1e-6, "{worst:?}");
    assert_eq!((c.points[0].p2, c.points.last().unwrap().p2), (-1.0, 1.5), "{:?}", c.ends);
}

/// aero_lift (Wu et al. 2021; k_p = 2000 V/m, k_d = 20 V s/m) in (t_p, t_d):
/// the fold-of-cycles curve from the fold of the branch in t_p at
/// t_d = 36 ms. Checked against the other way of locating a fold (the
/// one-parameter branch at t_d = 34 ms, its fold by successive parabolic
/// interpolation on orbits of pinned amplitude), and its end against the
/// Bautin point of the Hopf curve (l1 = 0 refined along the characteristic
/// equation's curve): the fold curve is born there, at zero amplitude.
#[test]
fn fold_of_cycles_curve_of_aero_lift_meets_its_bautin_point() {
    let m = maglev::dynamics::models::find("aero_lift", None).unwrap();
    let info = m.info();
    let td = info.param("t_d").unwrap();
    let fold_at = aero_lift_branch;
    let (_, b36) = fold_at(0.036);
    let mut opts = Options::new((0.034, 0.0365));
    opts.nodes = 12;
    let c = from_branch(m, &b36, Kind::Fold, td, &opts, |_| {}).unwrap();
    // every point's multipliers trusted (the trivial one within 1e-4 of 1)
    // and the critical one at +1 (the double multiplier of a fold, split by
    // the discretisation as the square root of its error); before RK4's
    // steps were extrapolated none of these 64 points had its multipliers
    // trusted at 12 nodes (the trivial one more than 1e-4 from 1)
    for q in &c.points {
        let z = q.multiplier.unwrap_or_else(|| panic!("t_d = {}: no trusted multiplier", q.p2));
        assert!((z - 1.0).norm() < 1e-4, "t_d = {}: critical multiplier {z}", q.p2);
    }
    opts.nodes = 0;
    let first = &c.points[0];
    assert_eq!(first.p2, 0.034, "{:?}", c.ends);
    let (_, b34) = fold_at(0.034);
    let f34 = b34.special.iter().find(|s| s.kind == maglev::analysis::branch::SpecialKind::Fold).unwrap();
    eprintln!("t_d = 34 ms: fold t_p {} / {} (branch), period {} / {}", first.p1, f34.param, first.period, f34.period);
    assert!((first.p1 - f34.param).abs() < 1e-9 * f34.param, "{} vs {}", first.p1, f34.param);
    assert!((first.period - f34.period).abs() < 1e-8 * f34.period, "{} vs {}", first.period, f34.period);
    // down to where the cycles shrink onto the Hopf curve
    opts.range = (0.025, 0.0365);
    let c = from_branch(m, &b36, Kind::Fold, td, &opts, |_| {}).unwrap();
    assert!(c.ends[0].contains("Bautin"), "{:?}", c.ends);
    let end = &c.points[0];
    let p = maglev::dynamics::params::with(&info.default_params(), td, 0.032);
    let h = Tracker::new(m, &p, "t_p").unwrap().crossings(0.002, 0.02, 40).unwrap().remove(0);
    let hc =
        maglev::analysis::hopf_curve::from_hopf(m, &h, td, &maglev::analysis::hopf_curve::Options::new((0.002, 0.02)))
            .unwrap();
    let bautin = hc.bautin.iter().find(|b| b.kind == maglev::analysis::hopf_curve::CodimTwo::Bautin).unwrap();
    eprintln!("end ({}, {}) vs Bautin ({}, {}); {} points", end.p1, end.p2, bautin.p1, bautin.p2, c.points.len());
    // at the end the amplitude is 1e-3 of the start's: the distance to the
    // Bautin point, quadratic in the amplitude, is about 1e-6 of the range
    assert!((end.p1 - bautin.p1).abs() < 1e-5 * bautin.p1, "t_p {} vs {}", end.p1, bautin.p1);
    assert!((end.p2 - bautin.p2).abs() < 1e-5 * bautin.p2, "t_d {} vs {}", end.p2, bautin.p2);
}

/// delayed_pd (physical variant, Wang et al. 2007 with the physical
/// constants) in (tau, k_d): just above the Bautin point of the Hopf curve
/// (k_d = 206.836 V s/m) the Hopf point in tau is supercritical and its small
/// cycles fold before the gap closes. The branch at k_d = 208 V s/m starts
/// (it failed with "the Jacobian is singular": the normal form's first
/// amplitude was too large so near a degenerate Hopf point), and the fold
/// curve from it runs from the Bautin point (its cycles shrinking; the Hopf
/// curve's own Bautin point to 1e-5) to where the folding orbit reaches the
/// guideway (the constraint gap_open), at k_d between 210 and 211 V s/m.
#[test]
fn fold_of_cycles_curve_of_delayed_pd_between_its_bautin_point_and_the_guideway() {
    let m = maglev::dynamics::models::find("delayed_pd", Some("physical")).unwrap();
    let info = m.info();
    let kd = info.param("kd").unwrap();
    let p = maglev::dynamics::params::with(&info.default_params(), kd, 208.0);
    let h = Tracker::new(m, &p, "tau").unwrap().crossings(0.02, 0.08, 40).unwrap().remove(0);
    let mut o = BranchOptions::new((0.02, 0.08));
    o.nodes = 0;
    let b = from_hopf(m, &h, &o, |_| {}).unwrap();
    let mut opts = Options::new((206.0, 215.0));
    opts.nodes = 0;
    let c = from_branch(m, &b, Kind::Fold, kd, &opts, |_| {}).unwrap();
    eprintln!("{} points, ends {:?}", c.points.len(), c.ends);
    assert!(c.ends[0].contains("Bautin") && c.ends[1].contains("gap_open"), "{:?}", c.ends);
    let (first, last) = (&c.points[0], c.points.last().unwrap());
    assert!(last.p2 > 210.0 && last.p2 < 211.0, "the guideway at k_d = {}", last.p2);
    let base = info.default_params();
    let h0 = Tracker::new(m, &base, "tau").unwrap().crossings(0.001, 0.2, 40).unwrap().remove(0);
    let hc =
        maglev::analysis::hopf_curve::from_hopf(m, &h0, kd, &maglev::analysis::hopf_curve::Options::new((0.001, 0.2)))
            .unwrap();
    let bautin = hc.bautin.iter().find(|x| x.kind == maglev::analysis::hopf_curve::CodimTwo::Bautin).unwrap();
    eprintln!("end ({}, {}) vs Bautin ({}, {})", first.p1, first.p2, bautin.p1, bautin.p2);
    assert!((first.p1 - bautin.p1).abs() < 1e-5 * bautin.p1 && (first.p2 - bautin.p2).abs() < 1e-5 * bautin.p2);
}

/// aero_lift in (t_p, t_d) again: above t_d = 36 ms the fold-of-cycles curve
/// runs up to t_d = 37.0 ms, where both parameters turn back and it goes on
/// with longer periods: a cusp of cycles, reported as the curve's special
/// point. Checked the other way, by the one-parameter branches in t_p on
/// either side: at t_d = 36.9 ms the branch folds twice, the first fold on
/// the curve before the cusp (to 1e-9), the second the slower one past it
/// (tests/analysis/branch.rs checks that one on the curve at 36.7 ms); at
/// 37.1 ms it has no fold.
#[test]
fn fold_of_cycles_curve_of_aero_lift_has_a_cusp_where_the_branches_fold_no_more() {
    use maglev::analysis::branch::SpecialKind;
    use maglev::analysis::cycle_curve::CycleSpecialKind;
    let m = maglev::dynamics::models::find("aero_lift", None).unwrap();
    let info = m.info();
    let td = info.param("t_d").unwrap();
    let branch_at = |tdv: f64| aero_lift_branch(tdv).1;
    let mut opts = Options::new((0.0355, 0.0375));
    opts.nodes = 0;
    let c = from_branch(m, &branch_at(0.036), Kind::Fold, td, &opts, |_| {}).unwrap();
    let cusps: Vec<_> = c.special.iter().filter(|s| s.kind == CycleSpecialKind::Cusp).collect();
    eprintln!("{} points; special {:?}; ends {:?}", c.points.len(), c.special, c.ends);
    assert_eq!(cusps.len(), 1, "{:?}", c.special);
    let cusp = cusps[0];
    assert!(cusp.p2 > 0.0369 && cusp.p2 < 0.0371, "the cusp at t_d = {}", cusp.p2);
    // past the cusp the curve's orbits are slower than every orbit before it
    let before = c.points[..cusp.after].iter().map(|q| q.period).fold(0.0, f64::max);
    assert!(c.points[cusp.after + 1..].iter().all(|q| q.period > before), "periods past the cusp");
    let folds = |tdv: f64| -> Vec<f64> {
        branch_at(tdv).special.iter().filter(|s| s.kind == SpecialKind::Fold).map(|s| s.param).collect()
    };
    let below = folds(0.0369);
    assert_eq!(below.len(), 2, "t_d = 36.9 ms: {below:?}");
    assert!(folds(0.0371).is_empty(), "t_d = 37.1 ms: {:?}", folds(0.0371));
    // the fold below the cusp is the curve's point at t_d = 36.9 ms
    opts.range = (0.0355, 0.0369);
    let upto = from_branch(m, &branch_at(0.036), Kind::Fold, td, &opts, |_| {}).unwrap();
    let last = upto.points.last().unwrap();
    assert_eq!(last.p2, 0.0369, "{:?}", upto.ends);
    assert!((last.p1 - below[0]).abs() < 1e-9 * below[0], "t_p {} (curve) vs {} (branch)", last.p1, below[0]);
}

/// A curve of torus points in closed form (tests/data/torus_curve.toml): the
/// transverse pair exp(2 pi ((mu + 1)^2 - nu +- i w (mu + 1))) of the cycle
/// r^2 = mu + 1 is on the unit circle where nu = (mu + 1)^2, at the angle
/// theta = 2 pi w (mu + 1); with w = 0.3 the 1:4 resonance lies at
/// mu + 1 = 5/6 and the 1:3 resonance at mu + 1 = 10/9.
#[test]
fn torus_curve_in_closed_form() {
    use maglev::analysis::cycle_curve::CycleSpecialKind;
    use std::f64::consts::PI;
    let m = load("torus_curve.toml");
    let info = m.info();
    let p = info.default_params();
    let w = p[info.param("w").unwrap()];
    let h = Tracker::new(m, &p, "mu").unwrap().crossings(-1.5, 0.5, 40).unwrap().remove(0);
    assert!((h.critical + 1.0).abs() < 1e-9, "{}", h.critical);
    let b = from_hopf(m, &h, &BranchOptions::new((-1.5, 0.5)), |_| {}).unwrap();
    // the branch's torus point, on its defining system: nu = 0.49 at mu = -0.3
    let sp = b.special.iter().find(|s| s.kind == maglev::analysis::branch::SpecialKind::Torus).unwrap();
    assert!((sp.param + 0.3).abs() < 1e-10, "torus at mu = {}", sp.param);
    let i2 = info.param("nu").unwrap();
    let t = std::time::Instant::now();
    let c = from_branch(m, &b, Kind::Torus, i2, &Options::new((0.25, 2.25)), |_| {}).unwrap();
    eprintln!("{} points in {:?}; ends {:?}", c.points.len(), t.elapsed(), c.ends);
    assert!(c.points.len() > 20);
    let mut worst = [0.0f64; 4];
    for q in &c.points {
        let r2 = q.p2.sqrt();
        worst[0] = worst[0].max((q.p1 - (r2 - 1.0)).abs());
        worst[1] = worst[1].max((q.period - 2.0 * PI).abs());
        let theta = 2.0 * PI * w * r2;
        worst[2] = worst[2].max((q.angle.unwrap() - theta).abs());
        // the second method: the collocated multiplier
        worst[3] = worst[3].max((q.multiplier.unwrap() - num_complex::Complex64::from_polar(1.0, theta)).norm());
    }
    eprintln!(
        "worst: mu {:.1e}, period {:.1e}, angle {:.1e}, multiplier {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    assert!(worst[0] < 1e-10 && worst[1] < 1e-9 && worst[2] < 1e-9 && worst[3] < 1e-6, "{worst:?}");
    let (first, last) = (c.points.first().unwrap(), c.points.last().unwrap());
    assert_eq!((first.p2, last.p2), (0.25, 2.25), "{:?}", c.ends);
    let kinds: Vec<_> = c.special.iter().map(|s| s.kind).collect();
    assert_eq!(kinds, [CycleSpecialKind::Resonance4, CycleSpecialKind::Resonance3], "{:?}", c.special);
    for (s, r2) in c.special.iter().zip([5.0 / 6.0, 10.0 / 9.0]) {
        assert!((s.p2 - r2 * r2).abs() < 1e-9 && (s.p1 - (r2 - 1.0)).abs() < 1e-9, "{s:?}");
        let (a, b) = (&c.points[s.after], &c.points[s.after + 1]);
        assert!((a.p2 - s.p2) * (b.p2 - s.p2) < 0.0, "{s:?} not between {} and {}", a.p2, b.p2);
    }
}

/// A curve of torus points of a delay equation in closed form
/// (tests/data/torus_delay.toml): the transverse root i Omega with
/// Omega = w + b sin(Omega tau) makes a torus point at
/// mu = nu - 1 + b cos(Omega tau), the critical pair at theta = 2 pi Omega;
/// the 1:4 resonance at tau = 2 pi/3, the 1:3 resonance at tau = 3 asin(7/9).
/// Exercises the Hill matrix's delayed blocks, exp(-i theta tau / T).
#[test]
fn torus_curve_of_a_delay_equation_in_closed_form() {
    use maglev::analysis::cycle_curve::CycleSpecialKind;
    use std::f64::consts::PI;
    let m = load("torus_delay.toml");
    let info = m.info();
    let p = info.default_params();
    let [nu, w, b] = ["nu", "w", "b"].map(|n| p[info.param(n).unwrap()]);
    // Omega by its contraction, and the torus point's mu
    let omega = |tau: f64| (0..200).fold(w, |o, _| w + b * (o * tau).sin());
    let mu_at = |tau: f64| nu - 1.0 + b * (omega(tau) * tau).cos();
    let h = Tracker::new(m, &p, "mu").unwrap().crossings(-1.5, 0.5, 40).unwrap().remove(0);
    let mut bo = BranchOptions::new((-1.5, 0.5));
    bo.nodes = 16;
    let br = from_hopf(m, &h, &bo, |_| {}).unwrap();
    let sp = br.special.iter().find(|s| s.kind == maglev::analysis::branch::SpecialKind::Torus).unwrap();
    assert!((sp.param - mu_at(1.0)).abs() < 1e-10, "torus at mu = {} vs {}", sp.param, mu_at(1.0));
    let i2 = info.param("tau").unwrap();
    let mut o = Options::new((0.1, 3.0));
    o.nodes = 16;
    let t = std::time::Instant::now();
    let c = from_branch(m, &br, Kind::Torus, i2, &o, |_| {}).unwrap();
    eprintln!("{} points in {:?}; ends {:?}", c.points.len(), t.elapsed(), c.ends);
    assert!(c.points.len() > 20);
    let mut worst = [0.0f64; 3];
    for q in &c.points {
        worst[0] = worst[0].max((q.p1 - mu_at(q.p2)).abs());
        let theta = 2.0 * PI * omega(q.p2);
        worst[1] = worst[1].max((q.angle.unwrap() - theta).abs());
        worst[2] = worst[2].max((q.multiplier.unwrap() - num_complex::Complex64::from_polar(1.0, theta)).norm());
    }
    eprintln!("worst: mu {:.1e}, angle {:.1e}, multiplier {:.1e}", worst[0], worst[1], worst[2]);
    assert!(worst[0] < 1e-9 && worst[1] < 1e-9 && worst[2] < 1e-5, "{worst:?}");
    let (first, last) = (c.points.first().unwrap(), c.points.last().unwrap());
    assert_eq!((first.p2, last.p2), (0.1, 3.0), "{:?}", c.ends);
    let kinds: Vec<_> = c.special.iter().map(|s| s.kind).collect();
    assert_eq!(kinds, [CycleSpecialKind::Resonance4, CycleSpecialKind::Resonance3], "{:?}", c.special);
    for (s, tau) in c.special.iter().zip([2.0 * PI / 3.0, 3.0 * (7.0f64 / 9.0).asin()]) {
        assert!((s.p2 - tau).abs() < 1e-9 && (s.p1 - mu_at(tau)).abs() < 1e-9, "{s:?} vs tau = {tau}");
    }
}

/// A real multiplier through +1 besides the critical pair on a torus curve
/// (tests/data/torus_fold.toml: a fifth direction z with the multiplier
/// exp(2 pi (mu + 1 - c)), c = 1.2): a fold-torus point where mu + 1 = c,
/// at nu = c^2 on the curve, detected between the two points around it.
#[test]
fn a_real_multiplier_through_one_on_a_torus_curve_is_a_fold_torus_point() {
    use maglev::analysis::cycle_curve::CycleSpecialKind;
    let m = load("torus_fold.toml");
    let info = m.info();
    let p = info.default_params();
    let c0 = p[info.param("c").unwrap()];
    let h = Tracker::new(m, &p, "mu").unwrap().crossings(-1.5, 0.5, 40).unwrap().remove(0);
    let b = from_hopf(m, &h, &BranchOptions::new((-1.5, 0.5)), |_| {}).unwrap();
    let i2 = info.param("nu").unwrap();
    let c = from_branch(m, &b, Kind::Torus, i2, &Options::new((0.25, 2.25)), |_| {}).unwrap();
    let kinds: Vec<_> = c.special.iter().map(|s| s.kind).collect();
    assert_eq!(
        kinds,
        [CycleSpecialKind::Resonance4, CycleSpecialKind::Resonance3, CycleSpecialKind::FoldTorus],
        "{:?}",
        c.special
    );
    let s = &c.special[2];
    let (a, q) = (&c.points[s.after], &c.points[s.after + 1]);
    let nu = c0 * c0;
    assert!(a.p2 < nu && nu < q.p2, "nu = {nu} not between {} and {}", a.p2, q.p2);
    // the multiplier's exponent is linear in mu: the interpolated mu is c - 1
    assert!((s.p1 - (c0 - 1.0)).abs() < 1e-9, "{s:?}");
    assert!((s.p2 - nu).abs() < (q.p2 - a.p2), "{s:?}");
    // the crossing multiplier itself, by collocation, either side
    let (la, lq) = (a.leading.unwrap(), q.leading.unwrap());
    let expect = |mu: f64| (2.0 * std::f64::consts::PI * (mu + 1.0 - c0)).exp();
    assert!((la.re - expect(a.p1)).abs() < 1e-9 * expect(a.p1) && la.im == 0.0, "{la} vs {}", expect(a.p1));
    assert!((lq.re - expect(q.p1)).abs() < 1e-9 * expect(q.p1), "{lq} vs {}", expect(q.p1));
}

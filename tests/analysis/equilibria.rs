//! Branches of equilibria against closed forms: a fold and a Hopf point of
//! the Bogdanov-Takens normal form, a transcritical branch point, and the
//! Hopf points of delayed_pd against the one-parameter scans.

use maglev::analysis::equilibria::{follow, Kind, Options};
use maglev::analysis::hopf::Tracker;
use maglev::dynamics::model::Model;
use maglev::dynamics::models;
use maglev::dynamics::runtime::RuntimeModel;

fn load(file: &str) -> &'static RuntimeModel {
    let path = format!("{}/tests/data/{file}", env!("CARGO_MANIFEST_DIR"));
    let m = maglev::dynamics::runtime::load(std::path::Path::new(&path)).unwrap().remove(0);
    Box::leak(Box::new(m))
}

/// The Bogdanov-Takens normal form x' = y, y' = b1 + b2 x + x^2 - x y at
/// b2 = -1 (tests/data/bogdanov_takens.toml): equilibria x^2 - x + b1 = 0,
/// y = 0, i.e. x = (1 -+ sqrt(1 - 4 b1)) / 2, meeting in a fold at b1 = 1/4,
/// x = 1/2. At (x, 0) the Jacobian [[0, 1], [2x - 1, -x]] has trace -x and
/// determinant 1 - 2x: on the lower branch two unstable roots for x < 0, none
/// for 0 < x < 1/2, a Hopf point at x = 0 (b1 = 0, omega = 1, l1 = -1/4 as in
/// tests/analysis/hopf.rs); the upper branch is a saddle (one unstable root).
/// The model's closed form gives only the lower branch: the upper one comes
/// from the continuation alone.
#[test]
fn fold_and_hopf_of_the_bogdanov_takens_normal_form() {
    let m = load("bogdanov_takens.toml");
    let p = m.info().default_params();
    let b = follow(m, &p, 0, &Options::new((-0.5, 0.5))).unwrap();
    eprintln!("{} points, ends {:?}", b.points.len(), b.ends);
    for s in &b.special {
        eprintln!("{:?} at b1 = {:.16}, x = {:?}, omega {:?}, l1 {:?}", s.kind, s.param, s.x, s.omega, s.l1);
    }
    assert!(b.points.len() >= 50);
    for q in &b.points {
        let (b1, x, y) = (q.param, q.x[0], q.x[1]);
        assert!((x * x - x + b1).abs() < 1e-12 && y.abs() < 1e-12, "b1 = {b1}: x = {x}, y = {y}");
        let expected = if x > 0.5 {
            1
        } else if x < 0.0 {
            2
        } else {
            0
        };
        if (x - 0.5).abs() > 1e-6 && x.abs() > 1e-6 {
            assert_eq!(q.unstable, Some(expected), "b1 = {b1}, x = {x}");
        }
    }
    // both branches reach the lower end of the range: x = (1 -+ sqrt 3) / 2
    let xs: Vec<f64> = [b.points.first().unwrap(), b.points.last().unwrap()].iter().map(|q| q.x[0]).collect();
    assert!(xs.iter().any(|x| (x - (1.0 - 3f64.sqrt()) / 2.0).abs() < 0.05), "{xs:?}");
    assert!(xs.iter().any(|x| (x - (1.0 + 3f64.sqrt()) / 2.0).abs() < 0.05), "{xs:?}");
    assert_eq!(b.ends, ["b1 leaves its range".to_string(), "b1 leaves its range".to_string()]);
    let folds: Vec<_> = b.special.iter().filter(|s| s.kind == Kind::Fold).collect();
    assert_eq!(folds.len(), 1, "{:?}", b.special);
    assert!((folds[0].param - 0.25).abs() < 1e-12, "fold at {}", folds[0].param);
    assert!((folds[0].x[0] - 0.5).abs() < 1e-6, "fold at x = {}", folds[0].x[0]);
    let hopf: Vec<_> = b.special.iter().filter(|s| s.kind == Kind::Hopf).collect();
    assert_eq!(hopf.len(), 1, "{:?}", b.special);
    assert!(hopf[0].param.abs() < 1e-12 && hopf[0].x[0].abs() < 1e-12, "Hopf at {} {:?}", hopf[0].param, hopf[0].x);
    assert!((hopf[0].omega.unwrap() - 1.0).abs() < 1e-12);
    assert!((hopf[0].l1.unwrap() + 0.25).abs() < 1e-9, "l1 = {:?}", hopf[0].l1);
    assert!(!b.special.iter().any(|s| s.kind == Kind::BranchPoint), "{:?}", b.special);
    // started at the fold itself, the branch goes both ways from it and
    // reaches both ends (x = (1 -+ sqrt 3) / 2 at b1 = -1/2)
    let at = maglev::dynamics::params::with(&p, 0, 0.25);
    let b = follow(m, &at, 0, &Options::new((-0.5, 0.5))).unwrap();
    let (first, last) = (b.points.first().unwrap(), b.points.last().unwrap());
    assert!(first.param < -0.49 && last.param < -0.49, "{} {}", first.param, last.param);
    assert!((first.x[0] - last.x[0]).abs() > 1.5, "{} {}", first.x[0], last.x[0]);
}

/// x' = mu x - x^2, y' = -y (tests/data/transcritical.toml): the branch
/// x = 0 from mu = -1/2 crosses x = mu at the branch point mu = 0, stable
/// below it and with one unstable root above; no fold, no Hopf point.
#[test]
fn branch_point_of_a_transcritical_crossing() {
    let m = load("transcritical.toml");
    let p = m.info().default_params();
    let b = follow(m, &p, 0, &Options::new((-1.0, 1.0))).unwrap();
    for s in &b.special {
        eprintln!("{:?} at mu = {:e}, x = {:?}", s.kind, s.param, s.x);
    }
    assert_eq!(b.special.len(), 1, "{:?}", b.special);
    assert_eq!(b.special[0].kind, Kind::BranchPoint);
    assert!(b.special[0].param.abs() < 1e-9, "{}", b.special[0].param);
    // started at the branch point itself: refused, with what it is
    let at = maglev::dynamics::params::with(&p, 0, 0.0);
    let e = follow(m, &at, 0, &Options::new((-1.0, 1.0))).unwrap_err().to_string();
    assert!(e.contains("a branch point"), "{e}");
    for q in &b.points {
        assert!(q.x[0].abs() < 1e-12, "mu = {}: x = {}", q.param, q.x[0]);
        if q.param.abs() > 1e-9 {
            assert_eq!(q.unstable, Some(usize::from(q.param > 0.0)), "mu = {}", q.param);
        }
    }
}

/// delayed_pd (Wang et al. 2007) in the gains: every Hopf point of the
/// equilibrium branch (a root followed from point to point, located by
/// regula falsi along the branch) equals a crossing of the one-parameter scan
/// (Newton on Re lambda = 0 at fixed parameters, a different method) to 1e-9
/// relative, with the same frequency and l1; the unstable count (argument
/// principle) changes by two across each.
#[test]
fn hopf_points_of_delayed_pd_equal_the_scans() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let info = m.info();
    let p = info.default_params();
    for (param, range) in [("kp", (500.0, 6000.0)), ("kd", (10.0, 1000.0))] {
        let i = info.param(param).unwrap();
        let b = follow(m, &p, i, &Options::new(range)).unwrap();
        let scan = Tracker::new(m, &p, param).unwrap().crossings(range.0, range.1, 40).unwrap();
        let hopf: Vec<_> = b.special.iter().filter(|s| s.kind == Kind::Hopf).collect();
        eprintln!("{param}: {} points, {} Hopf points, scan {}", b.points.len(), hopf.len(), scan.len());
        assert_eq!(hopf.len(), scan.len(), "{param}: {:?}", b.special);
        assert!(!hopf.is_empty());
        for (h, s) in hopf.iter().zip(&scan) {
            eprintln!("  {param} = {:.12} / {:.12}, l1 {:?} / {:e}", h.param, s.critical, h.l1, s.l1);
            assert!((h.param - s.critical).abs() < 1e-9 * s.critical.abs(), "{} against {}", h.param, s.critical);
            assert!((h.omega.unwrap() - s.omega).abs() < 1e-8 * s.omega);
            assert!((h.l1.unwrap() - s.l1).abs() < 1e-6 * s.l1.abs(), "{:?} against {}", h.l1, s.l1);
            let (before, after) = (b.points[h.after].unstable.unwrap(), b.points[h.after + 1].unstable.unwrap());
            assert_eq!(before.abs_diff(after), 2, "{param} = {}: {before} -> {after}", h.param);
        }
    }
}

/// delayed_pd in the delay over three decades, [0.01, 20] s: the 79 Hopf
/// points are the scan's (the equilibrium does not move with a delay); what
/// the branch adds is the count of unstable roots at every point, by the
/// argument principle, which must follow them: by Wang et al. 2007, eqs.
/// (12)-(14), the family at the larger root beta (20.3 rad/s) crosses to the
/// right, the one at 4.44 rad/s back, so across the points that bracket
/// some Hopf points the count changes by 2 (fast - slow), and it is 0 up to the
/// first one.
#[test]
fn unstable_counts_along_a_delay_follow_the_crossings() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let info = m.info();
    let p = info.default_params();
    let b = follow(m, &p, info.param("tau").unwrap(), &Options::new((0.01, 20.0))).unwrap();
    let hopf: Vec<_> = b.special.iter().filter(|s| s.kind == Kind::Hopf).collect();
    eprintln!("{} points, {} Hopf points, ends {:?}", b.points.len(), hopf.len(), b.ends);
    assert_eq!(hopf.len(), 79);
    assert_eq!(b.points[0].unstable, Some(0));
    let mut checked = 0;
    for k in 0..b.points.len() - 1 {
        let here: Vec<_> = hopf.iter().filter(|h| h.after == k).collect();
        let fast = here.iter().filter(|h| h.omega.unwrap() > 10.0).count() as i64;
        let slow = here.len() as i64 - fast;
        let change = b.points[k + 1].unstable.unwrap() as i64 - b.points[k].unstable.unwrap() as i64;
        assert_eq!(change, 2 * (fast - slow), "tau {} -> {}", b.points[k].param, b.points[k + 1].param);
        checked += usize::from(!here.is_empty());
    }
    assert!(checked >= 70, "{checked}");
}

/// Every built-in model and variant in each of its parameters over the
/// default range (half to one and a half times the value, as the command
/// takes it): a branch or an error that names its cause, never a panic, and
/// on every branch point the equations hold, f(x*, ..., x*; P) = 0 to 1e-9
/// of their terms (checked here from the model's right-hand side), within
/// the point budget.
#[test]
fn every_model_and_parameter_gives_a_branch_or_a_reason() {
    use maglev::dynamics::model::At;
    use maglev::dynamics::params::with;
    let mut branches = 0;
    for m in maglev::dynamics::models::ALL.iter().copied() {
        let info = m.info();
        let p = info.default_params();
        for (i, q) in info.params.iter().enumerate() {
            let v = p[i];
            let (lo, hi) = if v > 0.0 { (0.5 * v, 1.5 * v) } else { (-1.0, 1.0) };
            let (lo, hi) = (lo.max(q.bounds().0), hi.min(q.bounds().1));
            if !(lo < hi && lo <= v && v <= hi) {
                continue;
            }
            let name = format!("{} in {}", info.full_name(), q.name);
            eprintln!("{name}");
            let b = match follow(m, &p, i, &Options::new((lo, hi))) {
                Err(e) => {
                    assert!(!e.to_string().is_empty(), "{name}");
                    continue;
                }
                Ok(b) => b,
            };
            branches += 1;
            assert!(b.points.len() <= 2 * 2000, "{name}: {} points", b.points.len());
            for pt in &b.points {
                let pv = with(&p, i, pt.param);
                let pd = m.pd(&pv);
                let xd = m.constant_history(&pt.x);
                let u = info.default_inputs(&pv);
                let (mut f, mut terms) = (vec![0.0; pt.x.len()], vec![0.0; pt.x.len()]);
                let at = At { t: 0.0, x: &pt.x, xd: &xd, u: &u, pd: &pd };
                m.rhs(at, &mut f);
                m.rhs_scale(at, &mut terms);
                for (k, (a, s)) in f.iter().zip(&terms).enumerate() {
                    assert!(
                        a.abs() <= 1e-9 * s.max(1e-300) || a.abs() < 1e-300,
                        "{name} at {}: equation {k}: {a:e} of {s:e}",
                        pt.param
                    );
                }
            }
        }
    }
    assert!(branches >= 40, "{branches} branches");
}

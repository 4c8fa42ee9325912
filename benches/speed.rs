//! The performance issue's table, measured in one run: every row's analysis
//! now, the previous method where the library still has it (timed in the
//! same process), and the ratios to the figures (measured when it
//! was filed, on this kind of machine) and to DDE-BIFTOOL's (Octave 7.3,
//! exact derivatives, same models, ranges and accuracy, start-up excluded;
//! quoted from the issue, not re-run here).
//!
//! `cargo bench --bench speed` prints the table; `-- --write docs/speed.md`
//! also writes it there.

use std::time::Instant;

use maglev::analysis::cycle_curve;
use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
use maglev::analysis::harmonic;
use maglev::analysis::hopf::Tracker;
use maglev::analysis::hopf_curve;
use maglev::analysis::region::{critical_delay_curve, linspace, stability_region};
use maglev::analysis::{branch, equilibria};
use maglev::api::critical::CriticalRequest;
use maglev::api::floquet::FloquetRequest;
use maglev::dynamics::model::Model;
use maglev::dynamics::models;
use maglev::dynamics::params::with;

/// DDE-BIFTOOL's time for the branch of equilibria row (s):
/// `benches/ddebiftool/equilibria_delayed_pd.m` (SetupStst, br_contn both
/// ways, LocateSpecialPoints with normal forms; finite-difference
/// derivatives), Octave 7.3, measured on this machine on 2026-12-23, the
/// warm second run, the machine otherwise idle (10.4-11.0 s while it built):
/// 55 points, the Hopf point at k_d = 215.222684365 with L1 = -1.599588e-4;
/// its correction of the other one (k_d = 38.218) failed.
const DDE_BIFTOOL_EQUILIBRIA: (f64, f64) = (6.6, 6.6);

/// DDE-BIFTOOL's time for the period-doubling switch row (s):
/// `benches/ddebiftool/period_doubling_rossler.m` (SetupPsol from the Hopf
/// point, 40 x 4 collocation, GetStability, DoublePsol, br_contn), Octave
/// 7.3, measured on this machine on 2026-12-23, the warm second run, the
/// machine otherwise idle (86 s while it built): 50 + 22 orbits, the period
/// doubling bracketed in [0.1078471, 0.1128799], the doubled branch from
/// a = 0.1096391.
const DDE_BIFTOOL_DOUBLING: (f64, f64) = (67.4, 67.4);

/// Best wall time of `runs` calls, s, and the last result.
fn best<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut t = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let s = Instant::now();
        let v = f();
        t = t.min(s.elapsed().as_secs_f64());
        out = Some(v);
    }
    (t, out.expect("at least one run"))
}

/// One row: what, the time now, the previous method's (if run), the issue's
/// figure, DDE-BIFTOOL's range (s), and what the row computed.
struct Row {
    work: &'static str,
    now: f64,
    previous: Option<(&'static str, f64)>,
    before: Option<f64>,
    reference: Option<(f64, f64)>,
    result: String,
}

fn ms(t: f64) -> String {
    if t >= 1.0 {
        format!("{t:.2} s")
    } else if t >= 0.01 {
        format!("{:.0} ms", t * 1e3)
    } else if t >= 0.001 {
        format!("{:.2} ms", t * 1e3)
    } else {
        format!("{:.3} ms", t * 1e3)
    }
}

fn ratio(a: f64, b: f64) -> String {
    let r = a / b;
    if r >= 100.0 {
        format!("{r:.0}x")
    } else {
        format!("{r:.1}x")
    }
}

fn main() {
    let mut rows = Vec::new();
    let dpd = models::find("delayed_pd", Some("paper")).expect("built in");
    let aero = models::find("aero_lift", Some("paper")).expect("built in");
    let beam = models::find("beam_mode", None).expect("built in");

    // Hopf scans of the delay models: followed roots against collocation at every sample
    for (model, param, lo, hi, before, reference, work) in [
        (
            dpd,
            "tau",
            0.001,
            1.0,
            0.115,
            (1.4, 1.6),
            "Hopf points + l1 of `delayed_pd` in tau on [0.001, 1] s, 41 samples",
        ),
        (
            aero,
            "t_p",
            0.001,
            0.1,
            0.057,
            (2.5, 2.5),
            "Hopf point + l1 of `aero_lift` in t_p on [0.001, 0.1] s, 41 samples",
        ),
    ] {
        let mut t = Tracker::new(model, &model.info().default_params(), param).expect("parameter");
        let (now, found) = best(5, || t.crossings(lo, hi, 40).expect("crossings"));
        t.tracking = false;
        let (old, again) = best(3, || t.crossings(lo, hi, 40).expect("crossings"));
        let same = found.len() == again.len()
            && found.iter().zip(&again).all(|(a, b)| (a.critical - b.critical).abs() <= 1e-9 * b.critical);
        rows.push(Row {
            work,
            now,
            previous: Some(("collocation at every sample", old)),
            before: Some(before),
            reference: Some(reference),
            result: format!(
                "{param}_c = {:.10} s, l1 = {:.4e} ({} crossing{}{})",
                found[0].critical,
                found[0].l1,
                found.len(),
                if found.len() == 1 { "" } else { "s" },
                if same { ", equal to the previous method's" } else { ", NOT equal to the previous method's" }
            ),
        });
    }
    // the ODE model's Hopf scan
    let bp = beam.info().default_params();
    let kp = bp[beam.info().param("kp").expect("kp")];
    let t = Tracker::new(beam, &bp, "kp").expect("kp");
    let (now, found) = best(20, || t.crossings(0.5 * kp, 2.0 * kp, 40).expect("crossing"));
    rows.push(Row {
        work: "Hopf point + l1 of `beam_mode` in k_p (ODE) on [825, 3300] V/m, 41 samples",
        now,
        previous: None,
        before: Some(0.0016),
        reference: Some((0.66, 0.66)),
        result: format!("k_p0 = {:.6} V/m, l1 = {:.4e}", found[0].critical, found[0].l1),
    });

    // a forced response and its multipliers
    let omega = 2.0 * std::f64::consts::PI * 10.0;
    let p = aero.info().params_with(&[("H", 25000.0), ("f", 10.0), ("t_p", 0.005)]).expect("parameters");
    let (now, rho) = best(10, || {
        let r = harmonic::converged(aero, &p, omega, 1e-9, 24).expect("the response exists");
        let sys = PeriodicSystem::of(aero, &p, &r);
        let m = sys.multipliers(Discretisation::Chebyshev { nodes: 12 }).expect("multipliers");
        m.spectral_radius()
    });
    rows.push(Row {
        work: "forced response + Floquet multipliers of `aero_lift` (H = 25 kN, f = 10 Hz, t_p = 5 ms)",
        now,
        previous: None,
        before: Some(0.016),
        reference: Some((0.15, 0.85)),
        result: format!("spectral radius {rho:.10}"),
    });

    // the forced critical delay
    let pf = aero.info().params_with(&[("H", 25000.0), ("f", 10.0)]).expect("parameters");
    let (now, c) = {
        let req = CriticalRequest { delay: "t_p".into(), ..Default::default() };
        best(3, || req.run(aero, &pf).expect("critical"))
    };
    rows.push(Row {
        work: "forced critical t_p of `aero_lift` on [1e-4, 0.1] s, 41 samples",
        now,
        previous: None,
        before: Some(1.36),
        reference: Some((1.3, 2.1)),
        result: format!("t_p,c = {:.8} s", c.critical.unwrap_or(f64::NAN)),
    });

    // analyze floquet's default against the previous default (with the cross-check)
    let pa = aero.info().default_params();
    let req = FloquetRequest::default();
    let (now, s) = best(3, || req.run(aero, &pa).expect("floquet"));
    let check = FloquetRequest { check: Some(50), ..Default::default() };
    let (old, _) = best(1, || check.run(aero, &pa).expect("floquet"));
    rows.push(Row {
        work: "`maglev analyze floquet aero_lift` (its default)",
        now,
        previous: Some(("with the finite-difference cross-check (now `--check`)", old)),
        before: Some(1.34),
        reference: Some((0.62, 0.62)),
        result: format!("spectral radius {:.10}", s.largest),
    });

    // Wang et al. 2007, Fig. 2a: tau_c against k_p, a Hopf curve against 41 scans
    let dbase = dpd.info().default_params();
    let h = Tracker::new(dpd, &dbase, "tau").expect("tau").crossings(0.001, 0.3, 40).expect("a crossing").remove(0);
    let mut o = hopf_curve::Options::new((0.001, 0.3));
    o.max_points = 100;
    let ikp = dpd.info().param("kp").expect("kp");
    let (now, curve) = best(5, || hopf_curve::from_hopf(dpd, &h, ikp, &o).expect("curve"));
    let (old, _) =
        best(1, || critical_delay_curve(dpd, &dbase, "kp", &linspace(1200.0, 4000.0, 41), "tau", 0.3).expect("scans"));
    rows.push(Row {
        work: "tau_c against k_p of `delayed_pd` (Wang et al. 2007, Fig. 2a)",
        now,
        previous: Some(("41 scans of tau_c", old)),
        before: Some(4.7),
        reference: Some((5.8, 7.2)),
        result: format!("a Hopf curve of {} points", curve.points.len()),
    });

    // Hu et al. 2020, Fig. 2: the (k_p, k_d) boundary, a Hopf curve against a grid
    let bkd = with(&bp, beam.info().param("kd").expect("kd"), 100.0);
    let h = Tracker::new(beam, &bkd, "kp").expect("kp").crossings(1300.0, 2500.0, 40).expect("a crossing").remove(0);
    let mut o = hopf_curve::Options::new((1300.0, 2500.0));
    o.max_points = 100;
    let ikd = beam.info().param("kd").expect("kd");
    let (now, curve) = best(5, || hopf_curve::from_hopf(beam, &h, ikd, &o).expect("curve"));
    let (xs, ys) = (linspace(1300.0, 2500.0, 100), linspace(0.0, 400.0, 100));
    let (old, _) = best(3, || stability_region(beam, &bp, "kp", &xs, "kd", &ys).expect("grid"));
    rows.push(Row {
        work: "(k_p, k_d) stability boundary of `beam_mode` (Hu et al. 2020, Fig. 2)",
        now,
        previous: Some(("100 x 100 grid", old)),
        before: Some(0.058),
        reference: None,
        result: format!("a Hopf curve of {} points", curve.points.len()),
    });

    // issue 26: a branch of equilibria with stability, Hopf points and l1
    let ikd = dpd.info().param("kd").expect("kd");
    let (now, eq) =
        best(5, || equilibria::follow(dpd, &dbase, ikd, &equilibria::Options::new((10.0, 1000.0))).expect("a branch"));
    let hopf: Vec<String> = eq
        .special
        .iter()
        .filter(|s| s.kind == equilibria::Kind::Hopf)
        .map(|s| format!("{:.6} (l1 {:.4e})", s.param, s.l1.unwrap_or(f64::NAN)))
        .collect();
    rows.push(Row {
        work: "branch of equilibria of `delayed_pd` in k_d on [10, 1000] V s/m, stability and Hopf points with l1",
        now,
        previous: None,
        before: None,
        reference: Some(DDE_BIFTOOL_EQUILIBRIA),
        result: format!("{} points; Hopf at k_d = {}", eq.points.len(), hopf.join(", ")),
    });

    // issue 26: a switch onto the period-doubled branch (Roessler's system)
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rossler.toml");
    let ross = maglev::dynamics::runtime::load(std::path::Path::new(path)).expect("tests/data/rossler.toml").remove(0);
    let ia = ross.info().param("a").expect("a");
    let rp = with(&with(&ross.info().default_params(), ross.info().param("c").expect("c"), 5.7), ia, 0.1);
    let h = Tracker::new(ross, &rp, "a").expect("a").crossings(-0.05, 0.135, 40).expect("a crossing").remove(0);
    let bopts = branch::Options::new((-0.05, 0.135));
    let (primary_t, primary) = best(2, || branch::from_hopf(ross, &h, &bopts, |_| {}).expect("a branch"));
    let (switch_t, doubled) = best(2, || branch::period_doubled(ross, &primary, &bopts, |_| {}).expect("switched"));
    rows.push(Row {
        work: "branch of Roessler's system (b = 0.2, c = 5.7) in a from the Hopf point, switched at its period \
               doubling onto the doubled branch, continued to a = 0.135 (`--from period-doubling`)",
        now: primary_t + switch_t,
        previous: None,
        before: None,
        reference: Some(DDE_BIFTOOL_DOUBLING),
        result: format!(
            "{} + {} orbits; period doubling at a = {:.7}",
            primary.points.len(),
            doubled.points.len(),
            doubled.switched.as_ref().map_or(f64::NAN, |s| s.param)
        ),
    });

    // issue 26: a fold-of-cycles curve in two parameters (aero_lift in (t_p, t_d))
    let itd = aero.info().param("t_d").expect("t_d");
    let fold_branch = |td: f64| {
        let p = with(&aero.info().default_params(), itd, td);
        let h = Tracker::new(aero, &p, "t_p").expect("t_p").crossings(0.002, 0.02, 40).expect("crossings").remove(0);
        let mut o = branch::Options::new((0.002, 0.02));
        o.nodes = 0;
        branch::from_hopf(aero, &h, &o, |_| {}).expect("a branch")
    };
    let fold_of = |b: &branch::Branch| {
        b.special.iter().find(|s| s.kind == branch::SpecialKind::Fold).map_or(f64::NAN, |s| s.param)
    };
    let mut copts = cycle_curve::Options::new((0.033, 0.036));
    copts.nodes = 0;
    let (curve_t, curve) = best(2, || {
        let b = fold_branch(0.036);
        cycle_curve::from_branch(aero, &b, cycle_curve::Kind::Fold, itd, &copts, |_| {}).expect("a fold curve")
    });
    // the previous way to the same curve: a branch and its fold at each of the curve's values of t_d
    let tds: Vec<f64> = curve.points.iter().map(|q| q.p2).collect();
    let (sweep_t, folds) = best(1, || tds.iter().map(|&td| fold_of(&fold_branch(td))).collect::<Vec<f64>>());
    let worst = curve.points.iter().zip(&folds).map(|(q, f)| ((q.p1 - f) / f).abs()).fold(0.0, f64::max);
    let end = &curve.points[0];
    rows.push(Row {
        work: "fold-of-cycles curve of `aero_lift` in (t_p, t_d) from the fold of the branch in t_p at t_d = 36 ms \
               down to t_d = 33 ms (`analyze cycle-curve --kind fold`)",
        now: curve_t,
        previous: Some(("a branch and its fold at each of the curve's values of t_d", sweep_t)),
        before: None,
        reference: None,
        result: format!(
            "{} points; at t_d = {} ms t_p = {:.9} ms; the branches' folds equal the curve's t_p to {:.0e}",
            curve.points.len(),
            end.p2 * 1e3,
            end.p1 * 1e3,
            worst
        ),
    });

    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let mut out = String::new();
    out.push_str("<!-- generated by `cargo bench --bench speed -- --write docs/speed.md`; do not edit -->\n");
    out.push_str("# Speed: the performance issue's table, measured\n\n");
    out.push_str(&format!(
        "One run of `cargo bench --bench speed` on {} ({} cores available), best of several calls each. \
         \"Before\" is the issue's figure for the same work when it was filed; DDE-BIFTOOL's (Octave 7.3, exact \
         derivatives, same models, ranges and accuracy, start-up excluded) was measured then on the same kind of \
         machine and is quoted, not re-run. Where the library still has the previous method, it is timed in this \
         run. The last three rows (issue 26) are new work without a \"before\"; DDE-BIFTOOL's times for the first \
         two are its scripts in `benches/ddebiftool/` (finite-difference derivatives), run on this machine on \
         2026-12-23 and quoted. For the fold-of-cycles curve DDE-BIFTOOL has SetupPOfold, but under Octave 7.3 it \
         stops in its own dde_sys_cond_collect (`cat: dimension mismatch`: it joins a 0x1 and a 1xk array of conditions; \
         `benches/ddebiftool/fold_curve_aero_lift.m` shows it), so that row is beside the previous method \
         only.\n\n",
        cpu,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    ));
    out.push_str("| work | now | previous method, this run | before | now vs before | DDE-BIFTOOL | now vs DDE-BIFTOOL | result |\n");
    out.push_str("|---|---|---|---|---|---|---|---|\n");
    for r in &rows {
        let previous = match r.previous {
            Some((what, t)) => format!("{} ({what}; {} slower)", ms(t), ratio(t, r.now)),
            None => "-".into(),
        };
        let (refs, vs) = match r.reference {
            Some((a, b)) if a == b => (ms(a), ratio(a, r.now)),
            Some((a, b)) => (format!("{}-{}", ms(a), ms(b)), format!("{}-{}", ratio(a, r.now), ratio(b, r.now))),
            None => ("-".into(), "-".into()),
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.work,
            ms(r.now),
            previous,
            r.before.map_or("-".into(), ms),
            r.before.map_or("-".into(), |b| ratio(b, r.now)),
            refs,
            vs,
            r.result
        ));
    }
    print!("{out}");
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--write") {
        let path = args.get(i + 1).expect("--write FILE");
        std::fs::write(path, &out).expect("the table is written");
        eprintln!("written to {path}");
    }
}

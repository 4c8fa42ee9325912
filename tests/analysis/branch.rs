//! Branches of periodic orbits far from their Hopf points, checked against
//! direct simulation (another method: Dormand-Prince on the model, no
//! harmonic balance), against the normal form near the Hopf point, and
//! their multipliers against the variational monodromy matrix.

use maglev::analysis::branch::{from_hopf, Branch, End, Options, SpecialKind};
use maglev::analysis::hopf::{HopfPoint, Tracker};
use maglev::analysis::orbit::monodromy_variational;
use maglev::dynamics::dde::{Options as SimOptions, Simulator};
use maglev::dynamics::model::Model;
use maglev::dynamics::models;
use maglev::dynamics::params::with;

fn model(name: &str, variant: Option<&str>) -> &'static dyn Model {
    models::find(name, variant).expect("a built-in model")
}

fn hopf(m: &dyn Model, p: &[f64], param: &str, lo: f64, hi: f64) -> HopfPoint {
    Tracker::new(m, p, param).unwrap().crossings(lo, hi, 40).unwrap().remove(0)
}

fn params(m: &dyn Model, sets: &[(&str, f64)]) -> Vec<f64> {
    let info = m.info();
    let mut p = info.default_params();
    for &(k, v) in sets {
        p[info.param(k).unwrap()] = v;
    }
    p
}

/// Period (mean over up-crossings of the mid level) and half peak-to-peak
/// amplitude of `state` over `periods` cycles of a simulation at rtol 1e-11,
/// after `settle` seconds; extremes refined by a parabola through three
/// samples, `samples_per_period` samples a cycle. Up-crossings are linearly
/// interpolated: their bias is the same on every cycle and cancels in the mean.
fn simulated_cycle(
    mut sim: Simulator,
    state: usize,
    settle: f64,
    period_guess: f64,
    periods: usize,
) -> Result<(f64, f64), String> {
    let spp = 4000;
    sim.advance(settle).map_err(|e| e.to_string())?;
    let dt = period_guess / spp as f64;
    let t0 = sim.time();
    let mut xs = Vec::with_capacity(spp * periods + 1);
    xs.push(sim.state()[state]);
    for k in 1..=spp * periods {
        sim.advance(t0 + k as f64 * dt).map_err(|e| e.to_string())?;
        xs.push(sim.state()[state]);
    }
    let peak = |sign: f64| {
        let mut best = f64::NEG_INFINITY;
        for k in 1..xs.len() - 1 {
            let (a, b, c) = (sign * xs[k - 1], sign * xs[k], sign * xs[k + 1]);
            if b >= a && b >= c {
                let den = a - 2.0 * b + c;
                let v = if den != 0.0 { b - (a - c) * (a - c) / (8.0 * den) } else { b };
                best = best.max(v);
            }
        }
        sign * best
    };
    let (hi, lo) = (peak(1.0), peak(-1.0));
    let mid = 0.5 * (hi + lo);
    let ups: Vec<f64> = (0..xs.len() - 1)
        .filter(|&k| xs[k] < mid && xs[k + 1] >= mid)
        .map(|k| t0 + (k as f64 + (mid - xs[k]) / (xs[k + 1] - xs[k])) * dt)
        .collect();
    assert!(ups.len() >= 2, "fewer than two cycles");
    let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
    Ok((period, 0.5 * (hi - lo)))
}

fn tight() -> SimOptions {
    SimOptions { rtol: 1e-11, atol: 1e-14, h_max: 1e-3, ..SimOptions::default() }
}

/// Hu 2020's beam_mode (k_d = 100 V s/m): the supercritical branch from
/// k_p0 = 1690.68 V/m to 1850 V/m, where the gap oscillates by about 13 mm
/// (past 1821 V/m the gap exceeds 3 working gaps, the model's default
/// gap_limit: the domain is widened to 10 here, for the branch and the
/// simulations alike).
/// At 1750, 1800 and 1850 V/m the orbit's period and the gap's amplitude
/// equal a simulation settled on the cycle from the disturbed equilibrium
/// (1e-6 and 1e-4 relative as the issue asks; measured 6e-13 and 3e-11), the nontrivial multipliers lie inside the unit
/// circle, the trivial one is 1 to 1e-8, and the multipliers equal the
/// eigenvalues of the variational monodromy matrix along the orbit.
#[test]
fn beam_mode_branch_equals_simulation_far_from_the_hopf_point() {
    let m = model("beam_mode", None);
    let p = params(m, &[("kd", 100.0), ("gap_limit", 10.0)]);
    let h = hopf(m, &p, "kp", 1000.0, 1850.0);
    assert!((h.critical - 1690.681).abs() < 1e-3, "{}", h.critical);
    let b = from_hopf(m, &h, &Options::new((1000.0, 1850.0)), |_| {}).unwrap();
    assert_eq!(b.end, End::Range, "{:?}", b.end);
    assert_eq!(b.points.last().unwrap().param, 1850.0);
    assert!(b.points.iter().all(|q| q.stable), "supercritical: every orbit stable");
    let kp = m.info().param("kp").unwrap();
    for value in [1750.0, 1800.0, 1850.0] {
        let o = b.at(m, value, 24).expect("an orbit at the value");
        let r = &o.response;
        assert!(o.largest < 1.0, "{value}: largest nontrivial |mu| = {}", o.largest);
        assert!((o.trivial - 1.0).norm() < 1e-8, "{value}: trivial {}", o.trivial);
        assert!(o.accuracy < 1e-10, "{value}: tail {}", o.accuracy);
        // direct simulation from 1 mm off the equilibrium, settled for 150 cycles
        let q = with(&p, kp, value);
        let mut x0 = maglev::dynamics::equilibrium::equilibrium(m, &q, &m.info().default_inputs(&q)).unwrap();
        x0[0] += 1e-3;
        let sim = Simulator::new(m, &q, &x0, 0.0, tight()).unwrap();
        let (period, amp) = simulated_cycle(sim, 0, 150.0 * r.period(), r.period(), 10).unwrap();
        let (dt, da) = ((period - r.period()).abs() / period, (amp - r.amplitude[0]).abs() / amp);
        eprintln!(
            "kp = {value}: T = {:.12} s (simulated {period:.12}, {dt:.1e}), gap amplitude {:.9e} m ({da:.1e}), |mu|max {:.6}, trivial {:.1e}",
            r.period(),
            r.amplitude[0],
            o.largest,
            (o.trivial - 1.0).norm()
        );
        assert!(dt < 1e-9, "{value}: period {} vs simulated {period}", r.period());
        assert!(da < 1e-8, "{value}: amplitude {} vs simulated {amp}", r.amplitude[0]);
        // a second way to the multipliers: the monodromy matrix of the variational ODE
        let mono = monodromy_variational(m, &q, &r.at(0.0), r.period(), 20000);
        let mut eig: Vec<_> = maglev::analysis::spectrum::eigenvalues(&mono);
        eig.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        let mut ours: Vec<_> = o.multipliers.iter().copied().chain([o.trivial]).collect();
        ours.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        for (a, z) in ours.iter().zip(&eig).take(3) {
            assert!((a - z).norm() < 1e-6, "{value}: multiplier {a} vs monodromy {z}");
        }
    }
}

/// Near the Hopf point the branch follows the normal form: period
/// `T_c + dT/dmu (mu - mu_c)`, amplitude `a sqrt|mu - mu_c|`.
fn near_hopf_agrees_with_normal_form(b: &Branch) {
    let h = &b.hopf;
    let first = &b.points[0];
    let dmu = first.param - h.critical;
    assert!((dmu > 0.0) == h.above, "the orbits lie on the side the normal form says");
    let t_nf = h.period + h.period_slope * dmu;
    assert!(((first.response.period() - t_nf) / t_nf).abs() < 1e-5, "{} vs {t_nf}", first.response.period());
    let s = b.phase_state;
    let a_nf = h.amplitude[s] * dmu.abs().sqrt();
    assert!(((first.response.amplitude[s] - a_nf) / a_nf).abs() < 2e-2, "{} vs {a_nf}", first.response.amplitude[s]);
}

/// Wang 2007's delayed_pd (paper variant): the supercritical branch leaves the
/// physical domain close to tau_c, where the orbit's gap first reaches zero;
/// simulated from the orbit just below that delay the gap stays open, just
/// above it closes. With constraints ignored the mathematical branch goes on
/// past tau_c + 2 ms.
#[test]
fn delayed_pd_paper_branch_leaves_the_domain_and_goes_on_when_asked() {
    let m = model("delayed_pd", Some("paper"));
    let p = m.info().default_params();
    let h = hopf(m, &p, "tau", 0.03, 0.06);
    let b = from_hopf(m, &h, &Options::new((0.03, 0.0495)), |_| {}).unwrap();
    near_hopf_agrees_with_normal_form(&b);
    let End::Constraint(why) = &b.end else { panic!("{:?}", b.end) };
    assert!(why.contains("gap"), "{why}");
    let sp = b.special.iter().find(|s| s.kind == SpecialKind::Constraint).expect("the constraint point");
    let tau_x = sp.param;
    assert!(tau_x > h.critical && tau_x < h.critical + 2e-4, "tau_x = {tau_x}");
    let tau = m.info().param("tau").unwrap();
    for (delta, closes) in [(-2e-7, false), (2e-7, true)] {
        // just past the last orbit kept: from the branch with constraints ignored
        let o = match b.at(m, tau_x + delta, 24) {
            Some(o) => o,
            None => {
                let mut opts = Options::new((0.03, tau_x + 1e-6));
                opts.ignore_constraints = true;
                from_hopf(m, &h, &opts, |_| {}).unwrap().at(m, tau_x + delta, 24).expect("the orbit")
            }
        };
        let q = with(&p, tau, tau_x + delta);
        let r = o.response.clone();
        let past = move |t: f64, out: &mut [f64]| out.copy_from_slice(&r.at(t));
        let sim = Simulator::with_past(m, &q, &past, 0.0, 400, tight()).unwrap();
        let result = simulated_cycle(sim, 0, 0.0, o.response.period(), 5);
        assert_eq!(result.is_err(), closes, "tau = tau_x {delta:+e}: {result:?}");
    }
    // the mathematical branch, constraints ignored
    let mut opts = Options::new((0.03, h.critical + 2.2e-3));
    opts.ignore_constraints = true;
    let all = from_hopf(m, &h, &opts, |_| {}).unwrap();
    assert_eq!(all.end, End::Range, "{:?}", all.end);
    assert!(all.points.last().unwrap().param >= h.critical + 2e-3);
    assert!(all.special.iter().any(|s| s.kind == SpecialKind::Constraint), "the failure is still reported");
    assert!(all.points.iter().all(|q| q.stable && q.accuracy < 1e-10));
}

/// The physical variant's Hopf point is subcritical: the orbits below tau_c
/// are unstable (a multiplier outside the unit circle) until the branch ends
/// where the gap closes on the orbit.
#[test]
fn delayed_pd_physical_subcritical_branch_is_unstable_until_it_ends() {
    let m = model("delayed_pd", Some("physical"));
    let p = m.info().default_params();
    let h = hopf(m, &p, "tau", 0.03, 0.06);
    assert!(!h.above && h.l1 > 0.0);
    let b = from_hopf(m, &h, &Options::new((0.03, 0.06)), |_| {}).unwrap();
    near_hopf_agrees_with_normal_form(&b);
    assert!(b.points.iter().all(|q| !q.stable && q.largest > 1.0 && q.param < h.critical));
    assert!(matches!(b.end, End::Constraint(_)), "{:?}", b.end);
}

/// Shi 2005's cascade_pid (k_p = 2000 V/m): subcritical in k_d, the unstable
/// branch continued until the orbit reaches the rail.
#[test]
fn cascade_pid_subcritical_branch_is_continued() {
    let m = model("cascade_pid", None);
    let p = params(m, &[("kp", 2000.0)]);
    let h = hopf(m, &p, "kd", 1.0, 2000.0);
    assert!(h.above && h.l1 > 0.0, "subcritical with the cycle above");
    let b = from_hopf(m, &h, &Options::new((1.0, 2000.0)), |_| {}).unwrap();
    near_hopf_agrees_with_normal_form(&b);
    assert!(b.points.iter().all(|q| !q.stable));
    assert!(matches!(b.end, End::Constraint(_)), "{:?}", b.end);
    assert!(b.points.len() > 10);
}

/// Past the rail (constraints ignored) cascade_pid's gap goes through zero on
/// the orbit, where the model is singular: the multipliers there are not
/// trusted (the trivial one is far from 1), those orbits are not called
/// stable, and no multiplier crossing is reported from them.
#[test]
fn untrusted_multipliers_report_no_stability_and_no_crossings() {
    let m = model("cascade_pid", None);
    let p = params(m, &[("kp", 2000.0)]);
    let h = hopf(m, &p, "kd", 1.0, 2000.0);
    let mut opts = Options::new((1.0, 2000.0));
    opts.ignore_constraints = true;
    opts.max_points = 320;
    let b = from_hopf(m, &h, &opts, |_| {}).unwrap();
    let untrusted: Vec<usize> = (0..b.points.len()).filter(|&i| !b.points[i].reliable).collect();
    assert!(!untrusted.is_empty(), "the singular stretch is reached");
    for &i in &untrusted {
        assert!(
            !b.points[i].stable && (b.points[i].trivial - 1.0).norm() > maglev::analysis::branch::TRIVIAL_TOLERANCE
        );
    }
    for s in b.special.iter().filter(|s| matches!(s.kind, SpecialKind::Torus | SpecialKind::PeriodDoubling)) {
        assert!(b.points[s.after].reliable && b.points[s.after + 1].reliable, "{s:?}");
    }
}

/// A branch with every number known in closed form (tests/data/bautin_normal_form.toml,
/// loaded at run time): from the subcritical Hopf point at mu = 0 the
/// unstable small cycles r^2 = (1 - sqrt(1 + 4 mu)) / 2 go down to the fold of
/// cycles at mu = -1/4 and come back as the stable large ones; the period is
/// 2 pi, the radius and the multiplier exp(2 pi (mu + 3 r^2 - 5 r^4)) follow.
#[test]
fn fold_of_cycles_of_the_bautin_normal_form() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bautin_normal_form.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let p = m.info().default_params();
    let h = hopf(m, &p, "mu", -0.5, 0.5);
    assert!(h.critical.abs() < 1e-9 && h.l1 > 0.0 && !h.above, "{} {}", h.critical, h.l1);
    let b = from_hopf(m, &h, &Options::new((-0.5, 0.5)), |_| {}).unwrap();
    assert_eq!(b.end, End::Range, "{:?}", b.end);
    let folds: Vec<_> = b.special.iter().filter(|s| s.kind == SpecialKind::Fold).collect();
    assert_eq!(folds.len(), 1, "{:?}", b.special);
    eprintln!("fold at mu = {:.15}, period {:.15}", folds[0].param, folds[0].period);
    assert!((folds[0].param + 0.25).abs() < 1e-9, "fold at {}", folds[0].param);
    assert!((folds[0].period - 2.0 * std::f64::consts::PI).abs() < 1e-9);
    for o in &b.points {
        let r = &o.response;
        assert!((r.period() - 2.0 * std::f64::consts::PI).abs() < 1e-9, "period {}", r.period());
        // half peak-to-peak of x is the radius
        let r2 = r.amplitude[0] * r.amplitude[0];
        let on_branch = (o.param + r2 - r2 * r2).abs();
        assert!(on_branch < 1e-6, "mu = {}: r^2 = {r2} is not a cycle ({on_branch:e})", o.param);
        let mu = (2.0 * std::f64::consts::PI * (o.param + 3.0 * r2 - 5.0 * r2 * r2)).exp();
        assert!(
            (o.multipliers[0].re - mu).abs() < 1e-6 * mu.max(1.0),
            "mu = {}: {} vs {mu}",
            o.param,
            o.multipliers[0]
        );
        assert_eq!(o.stable, r2 > 0.5, "mu = {}, r^2 = {r2}", o.param);
    }
}

/// Torus and period-doubling crossings in closed form
/// (tests/data/torus_normal_form.toml): the branch from the Hopf point at
/// mu = -1 is stable until the transverse pair exp(2 pi (mu +- i w)) reaches
/// the unit circle at mu = 0; with w = 0.3 that is a torus point with the
/// multiplier exp(0.6 pi i), with w = 1/2 a period doubling at -1.
#[test]
fn torus_and_period_doubling_points_of_a_normal_form() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/torus_normal_form.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let wi = m.info().param("w").unwrap();
    for (w, kind) in [(0.3, SpecialKind::Torus), (0.5, SpecialKind::PeriodDoubling)] {
        let p = with(&m.info().default_params(), wi, w);
        let h = hopf(m, &p, "mu", -1.5, -0.5);
        assert!((h.critical + 1.0).abs() < 1e-9, "{}", h.critical);
        let b = from_hopf(m, &h, &Options::new((-1.5, 0.5)), |_| {}).unwrap();
        assert_eq!(b.end, End::Range, "{:?}", b.end);
        let sp: Vec<_> = b.special.iter().filter(|s| s.kind != SpecialKind::Constraint).collect();
        assert_eq!(sp.len(), 1, "w = {w}: {sp:?}");
        assert_eq!(sp[0].kind, kind, "w = {w}");
        // on its defining system (the torus, the period doubling), to the orbits' accuracy
        assert!(sp[0].param.abs() < 1e-10, "w = {w}: at mu = {}", sp[0].param);
        let z = sp[0].multiplier.unwrap();
        let expect = num_complex::Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * w);
        // the pair's member with the sign of the computed one
        let expect = if z.im < 0.0 { expect.conj() } else { expect };
        assert!((z - expect).norm() < 1e-6, "w = {w}: multiplier {z} vs {expect}");
        for o in &b.points {
            assert_eq!(o.stable, o.param < 0.0, "w = {w}: mu = {}", o.param);
        }
    }
}

/// The Bogdanov-Takens normal form's cycles (tests/data/bogdanov_takens.toml,
/// b2 = -1) are born stable at the Hopf point b1 = 0 and grow, as b1
/// falls, into a homoclinic loop of the saddle. The branch stops there with
/// the reason "homoclinic", quickly and without the dozen spurious folds and
/// huge multipliers of an orbit of unbounded period it reported before
/// (then 157 orbits in 17 s and an end by harmonics). Where it stops is
/// checked by simulation with a classical Runge-Kutta integrator written
/// here: 2e-4 above the end a start near the equilibrium settles on a
/// bounded cycle, 2e-4 below it escapes (the loop has broken).
#[test]
fn a_branch_towards_a_homoclinic_orbit_ends_there() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bogdanov_takens.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let p = m.info().default_params();
    let h = hopf(m, &p, "b1", -0.5, 0.1);
    let t = std::time::Instant::now();
    let b = from_hopf(m, &h, &Options::new((-0.5, 0.1)), |_| {}).unwrap();
    let End::Homoclinic(end, period) = b.end else { panic!("{:?}", b.end) };
    assert!(t.elapsed().as_secs_f64() < 10.0, "{:?}", t.elapsed());
    assert!(b.points.len() < 150, "{} orbits", b.points.len());
    assert!(period > 3.0 * h.period, "period {period}");
    assert!(!b.special.iter().any(|s| s.kind == SpecialKind::Fold), "{:?}", b.special);
    // |x| after 600 s from near the equilibrium, or infinity once past 10
    let b2 = p[1];
    let settle = |b1: f64| -> f64 {
        let f = |x: f64, y: f64| (y, b1 + b2 * x + x * x - x * y);
        let x0 = (-b2 - (b2 * b2 - 4.0 * b1).sqrt()) / 2.0;
        let (mut x, mut y, dt) = (x0 + 0.01, 0.0, 1e-3);
        let mut top: f64 = 0.0;
        for k in 0..600_000 {
            let (k1x, k1y) = f(x, y);
            let (k2x, k2y) = f(x + 0.5 * dt * k1x, y + 0.5 * dt * k1y);
            let (k3x, k3y) = f(x + 0.5 * dt * k2x, y + 0.5 * dt * k2y);
            let (k4x, k4y) = f(x + dt * k3x, y + dt * k3y);
            x += dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            y += dt / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
            if x.abs() > 10.0 || !x.is_finite() {
                return f64::INFINITY;
            }
            if k > 300_000 {
                top = top.max(x.abs());
            }
        }
        top
    };
    let inside = settle(end + 2e-4);
    assert!(inside.is_finite() && inside > 0.1, "b1 = {}: {inside}", end + 2e-4);
    assert!(settle(end - 2e-4).is_infinite(), "b1 = {}: no escape", end - 2e-4);
}

/// Next to aero_lift's cusp of cycles (t_d = 36.8 ms, the cusp at 37.0 ms)
/// the branch in t_p folds twice within 8.5e-8 s of t_p, the second fold
/// giving back stable orbits (a window of stable, slow oscillations), and
/// only then does its period grow without bound. The homoclinic test ended
/// it before between the folds (at a period of 0.986 s), where the
/// parameter moves as little as towards a homoclinic orbit but turns and
/// does not converge. The second fold is checked a second way: the
/// fold-of-cycles curve started from it and followed down to t_d = 36.7 ms
/// is the second fold of the branch there. That fold is flatter than the
/// branch's steps (the sampled t_p does not turn), found by its multiplier
/// through +1 and solved on the fold's defining system: located by the
/// multiplier alone, its period was 3 % off (1.302 s against 1.342 s).
#[test]
fn a_branch_by_a_cusp_of_cycles_passes_both_folds_before_its_homoclinic_end() {
    let m = model("aero_lift", None);
    let info = m.info();
    let td = info.param("t_d").unwrap();
    let branch_at = |tdv: f64| {
        let p = with(&info.default_params(), td, tdv);
        let h = hopf(m, &p, "t_p", 0.0088, 0.0092);
        from_hopf(m, &h, &Options::new((0.0088, 0.0092)), |_| {}).unwrap()
    };
    let b = branch_at(0.0368);
    let folds: Vec<_> = b.special.iter().filter(|s| s.kind == SpecialKind::Fold).collect();
    assert_eq!(folds.len(), 2, "{:?}; ends {:?}", b.special, b.end);
    let (f1, f2) = (folds[0], folds[1]);
    assert!(f2.param < f1.param && f1.param - f2.param < 1e-7, "folds at {} and {}", f1.param, f2.param);
    assert!(f2.period > f1.period, "periods {} and {}", f1.period, f2.period);
    let End::Homoclinic(end, period) = b.end else { panic!("{:?}", b.end) };
    assert!(end > f2.param && end < f1.param && period > f2.period, "end {end} (period {period})");
    // beyond the second fold the orbits are stable again
    let after: Vec<_> = b.points.iter().filter(|o| o.response.period() > f2.period).collect();
    assert!(!after.is_empty() && after.iter().any(|o| o.stable), "no stable orbit past the second fold");
    // the second fold on the fold-of-cycles curve from it, down to t_d = 36.7 ms
    let mut second = b.clone();
    second.special.retain(|s| s.kind != SpecialKind::Fold || s.after == f2.after);
    let mut opts = maglev::analysis::cycle_curve::Options::new((0.0367, 0.0370));
    opts.nodes = 0;
    let c = maglev::analysis::cycle_curve::from_branch(
        m,
        &second,
        maglev::analysis::cycle_curve::Kind::Fold,
        td,
        &opts,
        |_| {},
    )
    .unwrap();
    let low = c.points.first().unwrap();
    assert_eq!(low.p2, 0.0367, "{:?}", c.ends);
    let b3 = branch_at(0.0367);
    let there: Vec<_> = b3.special.iter().filter(|s| s.kind == SpecialKind::Fold).collect();
    assert_eq!(there.len(), 2, "t_d = 36.7 ms: {there:?}");
    let f = there[1];
    assert!((low.p1 - f.param).abs() < 1e-9 * f.param, "t_p {} (curve) vs {} (branch)", low.p1, f.param);
    assert!((low.period - f.period).abs() < 1e-8 * f.period, "period {} (curve) vs {} (branch)", low.period, f.period);
}

/// Times at which `y` (state 1) crosses zero upwards, linearly interpolated
/// between samples `dt` apart, over `span` seconds after `settle`.
fn upward_crossings(mut sim: Simulator, settle: f64, span: f64, dt: f64) -> Vec<f64> {
    sim.advance(settle).unwrap();
    let t0 = sim.time();
    let mut prev = sim.state()[1];
    let mut out = Vec::new();
    let steps = (span / dt) as usize;
    for k in 1..=steps {
        let t = t0 + k as f64 * dt;
        sim.advance(t).unwrap();
        let y = sim.state()[1];
        if prev < 0.0 && y >= 0.0 {
            out.push(t - dt * y / (y - prev));
        }
        prev = y;
    }
    out
}

/// Roessler's system (tests/data/rossler.toml, b = 0.2, c = 5.7) in a: the
/// cycle born at the Hopf point period-doubles at a = 0.1096; switched there,
/// the new branch starts at that point with twice its period (and itself
/// period-doubles near a = 0.143), and at a = 0.13 its orbit is stable while
/// the primary one is not (a multiplier beyond -1): a simulation from the
/// unstable primary orbit settles on the
/// switched branch's orbit, whose period (the time between every second
/// upward crossing of y = 0) equals the branch's to 1e-7.
#[test]
fn period_doubled_branch_equals_a_settled_simulation() {
    use maglev::analysis::branch::period_doubled;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rossler.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let p = params(m, &[("c", 5.7), ("a", 0.1)]);
    let h = hopf(m, &p, "a", -0.05, 0.25);
    let opts = Options::new((-0.05, 0.135));
    let b = from_hopf(m, &h, &opts, |_| {}).unwrap();
    let pd = b.special.iter().find(|s| s.kind == SpecialKind::PeriodDoubling).expect("a period doubling").clone();
    let t = std::time::Instant::now();
    let d = period_doubled(m, &b, &opts, |_| {}).unwrap();
    eprintln!(
        "period doubling at a = {:.12} (T = {:.9}); switched branch: {} orbits in {:?}, {:?}, special {:?}",
        pd.param,
        pd.period,
        d.points.len(),
        t.elapsed(),
        d.end,
        d.special.iter().map(|s| (s.kind, s.param)).collect::<Vec<_>>()
    );
    assert_eq!(d.switched.as_ref().map(|s| s.param), Some(pd.param));
    let first = &d.points[0];
    assert!((first.param - pd.param).abs() < 1e-4, "starts at {}", first.param);
    assert!((first.response.period() - 2.0 * pd.period).abs() < 1e-3 * pd.period, "{}", first.response.period());
    // at a = 0.13: the doubled orbit stable, the primary one not
    let o2 = d.at(m, 0.13, 24).expect("the switched branch passes a = 0.13");
    let o1 = b.at(m, 0.13, 24).expect("the primary branch passes a = 0.13");
    eprintln!(
        "a = 0.13: primary T = {:.9}, |mu| {:.4}; doubled T = {:.9}, |mu| {:.4}",
        o1.response.period(),
        o1.largest,
        o2.response.period(),
        o2.largest
    );
    assert!(o2.stable && !o1.stable && o1.multipliers[0].re < -1.0);
    assert!((o2.response.period() / o1.response.period() - 2.0).abs() < 0.05);
    // a simulation from the primary orbit, disturbed, settles on the doubled one
    let q = with(&p, m.info().param("a").unwrap(), 0.13);
    let mut x0 = o1.response.at(0.0);
    x0[0] += 1e-3;
    let sim = Simulator::new(m, &q, &x0, 0.0, tight()).unwrap();
    let ups = upward_crossings(sim, 3000.0, 40.0 * o2.response.period(), o2.response.period() / 4000.0);
    let k = ups.len() - 1 - (ups.len() - 1) % 2;
    let period = (ups[k] - ups[0]) / (k / 2) as f64;
    // a period-2 orbit: its two loops take different times
    let (loop1, loop2) = (ups[k] - ups[k - 1], ups[k - 1] - ups[k - 2]);
    eprintln!("simulated period {period:.9} ({} crossings; loops {loop1:.9} + {loop2:.9})", ups.len());
    assert!((loop1 - loop2).abs() > 1e-3 * period, "{loop1} {loop2}");
    assert!((period - o2.response.period()).abs() < 1e-7 * period, "{period} against {}", o2.response.period());
}

/// A fold of cycles is not also called a torus: at a fold the critical
/// multiplier meets the trivial one at +1, and collocation splits the pair
/// into 1 +- i 1e-5, whose modulus passes 1 one orbit before the branch
/// turns. delayed_pd (physical variant, k_d = 212 V s/m, beyond the gap's
/// closing) reported "torus at tau = 0.0435450734816 s, multiplier
/// 0.999988 - 0.000009i" next to its fold.
#[test]
fn a_fold_is_not_also_a_torus() {
    let m = model("delayed_pd", Some("physical"));
    let p = params(m, &[("kd", 212.0)]);
    let h = hopf(m, &p, "tau", 0.02, 0.08);
    let mut o = Options::new((0.02, 0.08));
    (o.nodes, o.ignore_constraints) = (12, true);
    let b = from_hopf(m, &h, &o, |_| {}).unwrap();
    let kinds: Vec<SpecialKind> = b.special.iter().map(|s| s.kind).filter(|k| *k != SpecialKind::Constraint).collect();
    assert_eq!(kinds, [SpecialKind::Fold], "{:?}", b.special);
}

/// A period-doubling bubble in closed form (tests/data/flip_bubble.toml):
/// the multiplier -exp(2 pi (a + R)) of the cycle passes -1 where
/// sqrt(mu + 1) = (1 + mu^2)/2, at mu1 = -0.565 and mu2 = 1.462. The branch
/// switched onto at mu1 carries orbits of period 4 pi whose odd harmonics
/// have the amplitude sqrt(a + R), and it ends as `rejoined` at mu2, where
/// they vanish.
#[test]
fn a_period_doubled_branch_rejoins_at_the_other_end_of_its_bubble() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/flip_bubble.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let p = m.info().default_params();
    let rate = |mu: f64| (mu + 1.0).sqrt() - (1.0 + mu * mu) / 2.0;
    let root = |mut lo: f64, mut hi: f64| {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if rate(lo) * rate(mid) <= 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let (mu1, mu2) = (root(-0.9, -0.3), root(1.0, 1.6));
    let h = hopf(m, &p, "mu", -1.5, -0.95);
    assert!((h.critical + 1.0).abs() < 1e-9, "{}", h.critical);
    let o = Options::new((-1.5, 2.0));
    let primary = from_hopf(m, &h, &o, |_| {}).unwrap();
    let pds: Vec<f64> =
        primary.special.iter().filter(|s| s.kind == SpecialKind::PeriodDoubling).map(|s| s.param).collect();
    eprintln!("period doublings {pds:?} vs {mu1} {mu2}");
    assert_eq!(pds.len(), 2, "{:?}", primary.special);
    assert!((pds[0] - mu1).abs() < 1e-8 && (pds[1] - mu2).abs() < 1e-8, "{pds:?}");
    let doubled = maglev::analysis::branch::period_doubled(m, &primary, &o, |_| {}).unwrap();
    eprintln!("{} orbits, end {:?} at {}", doubled.points.len(), doubled.end, doubled.points.last().unwrap().param);
    assert_eq!(doubled.end, End::Rejoined, "{:?}", doubled.end);
    // the last orbit is the first whose odd harmonics fell below a tenth of
    // the start's: at the closing of the bubble, or just past it on the cycle
    let last = doubled.points.last().unwrap().param;
    assert!((last - mu2).abs() < 1e-3, "ends at mu = {last}, the bubble closes at {mu2}");
    for q in &doubled.points {
        let r = &q.response;
        assert!((r.period() - 4.0 * std::f64::consts::PI).abs() < 1e-8, "period {}", r.period());
        // the transverse amplitude: half peak-to-peak of u is sqrt(a + R)
        // inside the bubble, i.e. its square is the rate, compared so: the
        // balance's tolerance (1e-11 of terms of size 1) over u's amplitude
        // bounds the rate the orbit is solved at (1.5e-8 at an amplitude of
        // 7e-4), while the square root is steep at the ends
        let expect = rate(q.param).max(0.0);
        let got = r.amplitude[2] * r.amplitude[2];
        let bound = 3e-11 / r.amplitude[2].max(1e-6);
        assert!((got - expect).abs() < bound, "mu = {}: amplitude^2 {got} vs a + R = {expect}", q.param);
    }
}

/// aero_lift (Wu et al. 2021) at t_d = 34 ms: the cycles born stable at the
/// Hopf point in t_p grow and fold at t_p_F, where they meet the unstable
/// cycles of the branch's return (which run towards a homoclinic orbit).
/// Bracketed by simulation (Dormand-Prince on the model, no harmonic
/// balance): from the same start, a stable orbit of the branch at t_p_F - d
/// (d at least a tenth of the way back to the Hopf point, where orbits
/// attract by a few per cent a period) disturbed outwards by 2 %, a run at
/// t_p_F - d settles back on that orbit (its amplitude to 2e-5, a thousandth
/// of the disturbance; measured 2e-6), while a run at t_p_F + d, where no cycle is left
/// nearby, leaves it: the oscillation outgrows the fold's amplitude by half,
/// or the gap closes (measured: the magnet falls away after 106 s).
#[test]
fn a_fold_of_cycles_is_bracketed_by_simulations_that_stay_and_leave() {
    let m = model("aero_lift", Some("paper"));
    let p = params(m, &[("t_d", 0.034)]);
    let h = hopf(m, &p, "t_p", 0.005, 0.015);
    let b = from_hopf(m, &h, &Options::new((0.005, 0.015)), |_| {}).unwrap();
    let folds: Vec<_> = b.special.iter().filter(|s| s.kind == SpecialKind::Fold).collect();
    assert_eq!(folds.len(), 1, "{:?}", b.special);
    let (fold, after) = (folds[0].param, folds[0].after);
    // the last stable orbit a tenth of the way back to the Hopf point
    let o = b.points[..=after]
        .iter()
        .rev()
        .find(|q| q.stable && q.param < fold - 0.1 * (fold - h.critical))
        .expect("a stable orbit")
        .clone();
    let d = fold - o.param;
    assert!(d < 0.3 * (fold - h.critical), "d = {d:e} of {:e}", fold - h.critical);
    let fold_amp = b.points[after].response.amplitude[0].max(b.points[after + 1].response.amplitude[0]);
    let t_p = m.info().param("t_p").unwrap();
    let r = o.response.clone();
    let past = move |t: f64, out: &mut [f64]| {
        for (i, v) in r.at(t).into_iter().enumerate() {
            out[i] = r.mean[i] + 1.02 * (v - r.mean[i]);
        }
    };
    let period = o.response.period();
    // the amplitude of the gap over each period, for `periods` periods, or why the run stopped
    let run = |value: f64, periods: usize| -> Result<Vec<f64>, String> {
        let q = with(&p, t_p, value);
        let opts = SimOptions { rtol: 1e-10, atol: 1e-13, h_max: period / 200.0, ..SimOptions::default() };
        let mut sim = Simulator::with_past(m, &q, &past, 0.0, 400, opts).map_err(|e| e.to_string())?;
        let mut amps = Vec::with_capacity(periods);
        let spp = 400;
        for k in 0..periods {
            let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
            for j in 1..=spp {
                sim.advance((k * spp + j) as f64 * period / spp as f64).map_err(|e| e.to_string())?;
                hi = hi.max(sim.state()[0]);
                lo = lo.min(sim.state()[0]);
            }
            amps.push(0.5 * (hi - lo));
        }
        Ok(amps)
    };
    let periods = 600;
    let stay = run(o.param, periods).expect("below the fold the run goes on");
    let leave = run(fold + d, periods);
    eprintln!(
        "fold at t_p = {fold:.12} s (amplitude {fold_amp:.4e} m), d = {d:.3e} s; orbit amplitude {:.6e} m",
        o.response.amplitude[0]
    );
    eprintln!("below: last amplitudes {:?}", &stay[periods - 3..]);
    eprintln!("above: {:?}", leave.as_ref().map(|a| a.iter().step_by(20).collect::<Vec<_>>()));
    let settled = stay[periods - 1];
    assert!(
        (settled - o.response.amplitude[0]).abs() < 2e-5 * o.response.amplitude[0],
        "below the fold: settles at {settled:e} m, the orbit's amplitude {:e} m",
        o.response.amplitude[0]
    );
    match leave {
        Ok(a) => assert!(a.iter().any(|&v| v > 1.5 * fold_amp), "above the fold the run stays: {a:?}"),
        Err(why) => assert!(why.contains("gap"), "above the fold the run stops: {why}"),
    }
}

/// The multipliers of a rotating wave in closed form (tests/data/rotating_waves.toml):
/// with `z = (r + u) e^{i Omega t}` the variational equation is, in the
/// rotating frame, the constant-coefficient delay equation
/// `u' = E (u(t - tau) - u) + c (u + conj u)`, `E = kappa e^{-i Omega tau}`,
/// `c = r^2 (alpha + 2 beta r^2)`, so the multipliers are `e^{lambda T}` at
/// the roots of `D(lambda) = (lambda - G - c)(lambda - conj(E) (e^{-lambda tau} - 1) - conj c) - |c|^2`,
/// `G = E (e^{-lambda tau} - 1)`. At tau = 10 s the history holds two
/// periods and 24 nodes leave a multiplier more than 1e-8 off: the branch
/// raises its nodes until every reported multiplier equals a root's to 1e-9.
#[test]
fn a_branch_raises_its_nodes_until_its_multipliers_are_exact() {
    use num_complex::Complex64 as C;
    let path = format!("{}/tests/data/rotating_waves.toml", env!("CARGO_MANIFEST_DIR"));
    let m: &'static dyn Model = maglev::dynamics::runtime::load(std::path::Path::new(&path)).unwrap().remove(0);
    let tau = 10.0;
    let p = params(m, &[("tau", tau)]);
    let info = m.info();
    let get = |k: &str| p[info.param(k).unwrap()];
    let (kappa, alpha, beta) = (get("kappa"), C::new(get("a"), get("ai")), C::new(get("br"), get("bi")));
    let h = Tracker::new(m, &p, "mu")
        .unwrap()
        .crossings(-0.6, 0.6, 40)
        .unwrap()
        .into_iter()
        .min_by(|a, b| (a.critical - 0.3).abs().total_cmp(&(b.critical - 0.3).abs()))
        .unwrap();
    // the largest distance of a branch's reported multipliers from the closed form's
    let off = |b: &Branch| -> f64 {
        let mut worst: f64 = 0.0;
        for o in &b.points {
            let r = &o.response;
            let n = r.harmonics;
            let rad = r.coefficients[0][1].hypot(r.coefficients[0][n + 1]);
            let (omega, period) = (r.omega, r.period());
            let e = kappa * C::new(0.0, -omega * tau).exp();
            let c = rad * rad * (alpha + 2.0 * beta * rad * rad);
            let d = |l: C| {
                let w = (-l * tau).exp();
                let (g, gc) = (e * (w - 1.0), e.conj() * (w - 1.0));
                let (dg, dgc) = (-tau * e * w, -tau * e.conj() * w);
                let (f1, f2) = (l - g - c, l - gc - c.conj());
                (f1 * f2 - c.norm_sqr(), (1.0 - dg) * f2 + f1 * (1.0 - dgc))
            };
            for mu in o.multipliers.iter().take(6) {
                // Newton from every logarithm of mu; the nearest root's multiplier
                let mut best = f64::INFINITY;
                for k in -30..=30 {
                    let mut l = (mu.ln() + C::new(0.0, 2.0 * std::f64::consts::PI * k as f64)) / period;
                    for _ in 0..40 {
                        let (f, df) = d(l);
                        let step = f / df;
                        l -= step;
                        if step.norm() < 1e-15 * l.norm().max(1.0) {
                            break;
                        }
                    }
                    if d(l).0.norm() < 1e-10 {
                        best = best.min((mu - (l * period).exp()).norm() / mu.norm().max(1.0));
                    }
                }
                worst = worst.max(best);
            }
        }
        worst
    };
    let opts = Options::new((-0.6, 0.6));
    let b = from_hopf(m, &h, &opts, |_| {}).unwrap();
    let res = b.resolution;
    let worst = off(&b);
    eprintln!("rotating waves at tau = {tau}: {} nodes, estimate {:?}, off by {worst:.1e}", res.nodes, res.error);
    assert!(res.nodes > 24 && res.met, "{res:?}");
    assert!(worst < 1e-9, "a reported multiplier is {worst:e} from the closed form");
    assert!(res.error.unwrap() <= 1e-9 && worst < 100.0 * res.error.unwrap().max(1e-12), "{res:?}");
    // the same branch at a fixed 24 nodes: the estimate says, and it is so
    let fixed = from_hopf(m, &h, &Options { max_nodes: 24, ..opts }, |_| {}).unwrap();
    let worst24 = off(&fixed);
    assert!(fixed.resolution.error.is_none() && worst24 > 1e-8, "24 nodes: {worst24:e}");
}

//! Hopf points and normal forms against the papers, each checked a second way.

use maglev::analysis::hopf::{Direction, Tracker};
use maglev::analysis::spectrum::third_order_crossings;
use maglev::analysis::{hassard, hurwitz, spectrum};
use maglev::dynamics::dde::{Options, Simulator};
use maglev::dynamics::model::Model;
use maglev::dynamics::model::C64;
use maglev::dynamics::models;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

/// delayed_pd `paper` (Wang et al. 2007, sec. 5): beta_0 = 20.3126 rad/s,
/// tau_c = 0.0472784 s within 0.1 %, supercritical (the paper's Delta < 0).
/// Second way: eqs. (12) and (14) on the coefficients a1, b1, c1 of the
/// generated quasi-polynomial give the same crossing to 1e-9; the whole
/// sequence tau_n = tau_0 + 2 n pi / beta_0 of eq. (14) is found, every
/// crossing destabilising (no stability switch back).
#[test]
fn wang2007_paper_critical_delay_and_direction() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let p = m.info().default_params();
    let t = Tracker::new(m, &p, "tau").unwrap();
    let hs = t.crossings(0.001, 1.0, 100).unwrap();
    let h = &hs[0];
    assert!(rel(h.omega, 20.3126) < 1e-3, "beta_0 = {}", h.omega);
    assert!(rel(h.critical, 0.0472784) < 1e-3, "tau_c = {}", h.critical);
    assert_eq!(h.direction, Direction::Supercritical);
    assert!(h.above, "the stable cycle exists for tau > tau_c");
    let q = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(m, &p).unwrap());
    let c = |e: u32, i: usize| q.iter().find(|t| t.exponents == vec![e]).unwrap().coeffs[i];
    let (beta, tau0) = third_order_crossings(c(0, 2), c(0, 0), c(1, 1))[0];
    assert!(
        rel(h.omega, beta) < 1e-9 && rel(h.critical, tau0) < 1e-9,
        "tracker vs eq. (14): {} {} / {beta} {tau0}",
        h.critical,
        h.omega
    );
    assert_eq!(hs.len(), 4, "tau_0..tau_3 in (0, 1] s: {:?}", hs.iter().map(|h| h.critical).collect::<Vec<_>>());
    for (n, hn) in hs.iter().enumerate() {
        let want = tau0 + 2.0 * n as f64 * std::f64::consts::PI / beta;
        assert!(rel(hn.critical, want) < 1e-9, "tau_{n} = {} vs eq. (14) {want}", hn.critical);
        assert!(hn.dlambda.re > 0.0, "tau_{n}: a pair crosses to the right");
    }
}

/// The `physical` variant keeps v0 = r i0 in the square-root term: a1 drops
/// by A2 z_e / 2, the critical delay falls to 0.04529 s and the Hopf turns
/// subcritical. Second way for the crossing: eqs. (12)/(14).
#[test]
fn wang2007_physical_critical_delay_and_direction() {
    let m = models::find("delayed_pd", Some("physical")).unwrap();
    let p = m.info().default_params();
    let hs = Tracker::new(m, &p, "tau").unwrap().crossings(0.001, 1.0, 100).unwrap();
    let h = &hs[0];
    let q = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(m, &p).unwrap());
    let c = |e: u32, i: usize| q.iter().find(|t| t.exponents == vec![e]).unwrap().coeffs[i];
    let (beta, tau0) = third_order_crossings(c(0, 2), c(0, 0), c(1, 1))[0];
    assert!(rel(h.critical, tau0) < 1e-9 && rel(h.omega, beta) < 1e-9);
    assert_eq!(hs.len(), 4);
    for (n, hn) in hs.iter().enumerate() {
        assert!(rel(hn.critical, tau0 + 2.0 * n as f64 * std::f64::consts::PI / beta) < 1e-9);
    }
    assert!(h.critical < 0.0472784);
    assert_eq!(h.direction, Direction::Subcritical);
}

fn beam(kp: f64) -> Vec<f64> {
    models::find("beam_mode", None).unwrap().info().params_with(&[("kp", kp), ("kd", 100.0)]).unwrap()
}

/// Hu et al. 2020: k_p0 = 1690.681 and omega_0 = 20.044 within
/// 0.01 %, by the eigenvalue route and by the Hurwitz route (Delta_4 = 0,
/// eq. (20)), which agree; d lambda / d k_p = 0.0049 + 0.0006i (the paper's
/// UBV), checked against the tracked root by central differences;
/// supercritical with the period growing with k_p.
#[test]
fn hu2020_kp0_two_routes_transversality_direction() {
    let m = models::find("beam_mode", None).unwrap();
    let t = Tracker::new(m, &beam(1690.0), "kp").unwrap();
    let h = t.crossings(1500.0, 1900.0, 20).unwrap().remove(0);
    assert!(rel(h.critical, 1690.681) < 1e-4, "k_p0 = {}", h.critical);
    assert!(rel(h.omega, 20.044) < 1e-4, "omega_0 = {}", h.omega);
    // Hurwitz route: bisection on Delta_4(k_p) of the generated Jacobian's polynomial
    let delta4 = |kp: f64| {
        let lin = spectrum::Linearization::of(m, &beam(kp)).unwrap();
        hurwitz::determinants(&hurwitz::from_ascending(&spectrum::char_poly(&lin.undelayed())))[3]
    };
    let (mut lo, mut hi) = (1500.0, 1900.0);
    assert!(delta4(lo) > 0.0 && delta4(hi) < 0.0);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if delta4(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    assert!(rel(lo, h.critical) < 1e-9, "Hurwitz {lo} vs eigenvalues {}", h.critical);
    let a =
        hurwitz::from_ascending(&spectrum::char_poly(&spectrum::Linearization::of(m, &beam(lo)).unwrap().undelayed()));
    let w2 = hurwitz::hopf_omega2(&a);
    assert!(rel(w2, 401.766) < 2e-4, "omega^2 (eq. 20) = {w2}");
    assert!(rel(w2.sqrt(), h.omega) < 1e-7);
    // Table 2: Delta_2 = 1.000e4 and Delta_3 = 8.634e7 at k_p0
    let d = hurwitz::determinants(&a);
    assert!(rel(d[1], 1.000e4) < 5e-4 && rel(d[2], 8.634e7) < 5e-4, "{d:?}");
    // transversality, the paper's 0.0049 + 0.0006i, and by central differences of the root
    assert!((h.dlambda.re - 0.0049).abs() < 5e-5 && (h.dlambda.im - 0.0006).abs() < 5e-5, "{}", h.dlambda);
    let root = |kp: f64| spectrum::Linearization::of(m, &beam(kp)).unwrap().refine(C64::new(0.0, h.omega)).unwrap();
    let fd = (root(h.critical + 0.01) - root(h.critical - 0.01)) / 0.02;
    assert!((fd - h.dlambda).norm() < 1e-6 * h.dlambda.norm(), "{fd} vs {}", h.dlambda);
    assert_eq!(h.direction, Direction::Supercritical);
    assert!(h.above && h.period_slope > 0.0);
    // Hassard's route in the paper's basis P (eqs. (24)-(28)) gives the invariant c1 for q = V/2
    let hs = hassard::hassard(m, &h.params, &h.equilibrium, h.omega, h.dlambda);
    let s = 0.5 / h.q[4].norm(); // q scaled so that its current component is 1/2 (V_5 = -1)
    let c1_v2 = h.c1 * (s * s);
    assert!((hs.c1 - c1_v2).norm() < 1e-8 * c1_v2.norm(), "Hassard {} vs invariant {}", hs.c1, c1_v2);
    assert!(hs.mu2 > 0.0 && hs.beta2 < 0.0 && hs.tau2 > 0.0, "the paper's signs: {hs:?}");
}

fn half_p2p(sim: &mut Simulator, idx: usize, t0: f64, t1: f64) -> f64 {
    sim.advance(t0).unwrap();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let n = ((t1 - t0) / 1e-3).round() as usize;
    for k in 1..=n {
        sim.advance(t0 + k as f64 * 1e-3).unwrap();
        let v = sim.state()[idx];
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (hi - lo) / 2.0
}

/// Second way for beam_mode's Lyapunov coefficient: at k_p = 1700 the
/// simulated cycle's gap amplitude is within 5 % of the normal form's.
#[test]
fn hu2020_predicted_amplitude_matches_simulation() {
    let m = models::find("beam_mode", None).unwrap();
    let h = Tracker::new(m, &beam(1690.0), "kp").unwrap().crossings(1500.0, 1900.0, 20).unwrap().remove(0);
    let kp = 1700.0;
    let predicted = h.amplitude[2] * (kp - h.critical).sqrt();
    let p = beam(kp);
    let mut x0 = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
    x0[2] += 0.5 * predicted;
    let mut sim = Simulator::new(m, &p, &x0, 0.0, Options::default()).unwrap();
    let simulated = half_p2p(&mut sim, 2, 290.0, 300.0);
    assert!(rel(predicted, simulated) < 0.05, "predicted {predicted:.4e} m, simulated {simulated:.4e} m");
}

/// cascade_pid, rebuilt from eqs. (1)-(3): for every row of Table 1 the gain
/// K_p of eq. (6) is negative (k_p < (R/k_c1 + k_c2) sqrt(m g / k) =
/// 1380.5 V/m), so there is no Hopf point in k_d; where k_p exceeds that
/// bound (k_p = 2000 V/m) the Hopf point in k_d is subcritical, as the
/// paper concludes (a > 0), and a simulation shows the unstable cycle's
/// threshold: started inside it the motion decays, outside it grows.
#[test]
fn shi2005_table_rows_and_the_subcritical_threshold() {
    let m = models::find("cascade_pid", None).unwrap();
    let rows = [(10.0, 300.0), (110.0, 600.0), (510.0, 1800.0), (910.0, 3000.0)];
    for (kp, ki) in rows {
        let p = m.info().params_with(&[("kp", kp), ("ki", ki)]).unwrap();
        let err = Tracker::new(m, &p, "kd").unwrap().crossings(1.0, 5000.0, 40).err();
        assert!(err.is_some(), "kp = {kp}: no Hopf in kd");
    }
    let p = m.info().params_with(&[("kp", 2000.0)]).unwrap();
    let h = Tracker::new(m, &p, "kd").unwrap().crossings(1.0, 2000.0, 40).unwrap().remove(0);
    assert_eq!(h.direction, Direction::Subcritical);
    assert!(h.above && h.dlambda.re < 0.0, "the unstable cycle lies on the stable side, k_d > k_d,c");
    // 0.1 % above k_d,c; the state starts on the predicted cycle scaled by `scale`; its
    // amplitude after the fast modes have gone (10-12 s) is compared with the
    // prediction, and it decays or grows by 50-52 s.
    let kd = h.critical * 1.001;
    let predicted = h.amplitude[0] * (kd - h.critical).sqrt();
    let rho = (h.dlambda.re / h.c1.re).abs().sqrt() * (kd - h.critical).sqrt();
    let p = m.info().params_with(&[("kp", 2000.0), ("kd", kd)]).unwrap();
    let x_eq = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
    let run = |scale: f64| {
        let mut x0 = x_eq.clone();
        for i in 0..4 {
            x0[i] += scale * 2.0 * (h.q[i] * rho).re;
        }
        let mut sim =
            Simulator::new(m, &p, &x0, 0.0, Options { rtol: 1e-9, atol: 1e-12, ..Options::default() }).unwrap();
        let a10 = half_p2p(&mut sim, 0, 10.0, 12.0);
        let a50 = half_p2p(&mut sim, 0, 50.0, 52.0);
        (a10 / predicted, a50 / a10)
    };
    let (inside, fate_in) = run(1.1);
    let (outside, fate_out) = run(1.6);
    assert!(
        inside < 0.96 && fate_in < 1.0,
        "at {inside:.3} of the predicted amplitude the motion decays ({fate_in:.3})"
    );
    assert!(outside > 1.04 && fate_out > 1.0, "at {outside:.3} of the predicted amplitude it grows ({fate_out:.3})");
}

/// The stability charts agree with the closed forms: the critical-delay
/// curve of delayed_pd with eqs. (12)/(14) at every gain, and the boundary of
/// beam_mode's stable region at k_d = 100 with k_p0.
#[test]
fn stability_charts_agree_with_closed_forms() {
    use maglev::analysis::region::{critical_delay_curve, stability_region};
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let base = m.info().default_params();
    for gain in ["kp", "kd", "ka"] {
        let g0 = base[m.info().param_index(gain).unwrap()];
        let curve = critical_delay_curve(m, &base, gain, &[0.8 * g0, 1.2 * g0], "tau", 0.3).unwrap();
        for (g, tc) in curve {
            let p = m.info().params_with(&[(gain, g)]).unwrap();
            let q = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(m, &p).unwrap());
            let c = |e: u32, i: usize| q.iter().find(|t| t.exponents == vec![e]).unwrap().coeffs[i];
            let (_, tau0) = third_order_crossings(c(0, 2), c(0, 0), c(1, 1))[0];
            assert!(rel(tc.unwrap(), tau0) < 1e-8, "{gain} = {g}: chart {tc:?} vs eq. (14) {tau0}");
        }
    }
    let m = models::find("beam_mode", None).unwrap();
    let xs: Vec<f64> = vec![1680.0, 1690.0, 1691.0, 1700.0];
    let grid = stability_region(m, &m.info().default_params(), "kp", &xs, "kd", &[100.0]).unwrap();
    assert_eq!(
        grid[0],
        vec![true, true, false, false],
        "the boundary at k_d = 100 lies between 1690 and 1691 (k_p0 = 1690.681)"
    );
}

/// Peak-to-peak amplitude of state `idx` over [t0, t1] with parabolic
/// interpolation of the extrema between samples `dt` apart.
fn p2p_interpolated(sim: &mut Simulator, idx: usize, t0: f64, t1: f64, dt: f64) -> f64 {
    sim.advance(t0).unwrap();
    let n = ((t1 - t0) / dt).round() as usize;
    let mut v = Vec::with_capacity(n + 1);
    v.push(sim.state()[idx]);
    for k in 1..=n {
        sim.advance(t0 + k as f64 * dt).unwrap();
        v.push(sim.state()[idx]);
    }
    let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 1..v.len() - 1 {
        let (a, b, c) = (v[k - 1], v[k], v[k + 1]);
        let curv = a - 2.0 * b + c;
        if (b >= a && b >= c) || (b <= a && b <= c) {
            let ext = if curv != 0.0 { b - (c - a).powi(2) / (8.0 * curv) } else { b };
            hi = hi.max(ext);
            lo = lo.min(ext);
        }
    }
    (hi - lo) / 2.0
}

/// Second way for delayed_pd's Lyapunov coefficient, where a simulation cannot
/// wait for the cycle to settle: just above tau_c the normal form gives
/// d ln r / dt = sigma (1 - (r / r*)^2). Started on the predicted cycle
/// scaled by 0.5 and by 2 (a past on [-tau, 0]), the simulated amplitude
/// grows at 0.75 sigma and decays at -3 sigma (within 5 %).
#[test]
fn wang2007_growth_rates_around_the_predicted_cycle() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let base = m.info().default_params();
    let h = Tracker::new(m, &base, "tau").unwrap().crossings(0.001, 0.1, 20).unwrap().remove(0);
    let tau = h.critical + 4e-6;
    let p = m.info().params_with(&[("tau", tau)]).unwrap();
    let sigma = spectrum::Linearization::of(m, &p).unwrap().roots(spectrum::SpectrumOptions::default())[0].lambda.re;
    assert!(sigma > 0.0);
    let rho = (h.dlambda.re * (tau - h.critical) / -h.c1.re).sqrt();
    let omega = h.omega;
    let rate = |scale: f64| {
        let q = h.q.clone();
        let past = move |t: f64, out: &mut [f64]| {
            let e = C64::new(0.0, omega * t).exp();
            for i in 0..3 {
                out[i] = 2.0 * (q[i] * e * (scale * rho)).re;
            }
        };
        let mut sim = Simulator::with_past(
            m,
            &p,
            &past,
            0.0,
            400,
            Options { rtol: 1e-10, atol: 1e-13, h_max: 1e-3, ..Options::default() },
        )
        .unwrap();
        let a1 = p2p_interpolated(&mut sim, 0, 3.0, 5.0, 2e-4);
        let a2 = p2p_interpolated(&mut sim, 0, 23.0, 25.0, 2e-4);
        (a2 / a1).ln() / 20.0
    };
    let (inside, outside) = (rate(0.5), rate(2.0));
    println!("sigma = {sigma:.4e}: rate at r*/2 = {inside:.4e} (0.75 sigma = {:.4e}), at 2 r* = {outside:.4e} (-3 sigma = {:.4e})", 0.75 * sigma, -3.0 * sigma);
    assert!(
        (inside / (0.75 * sigma) - 1.0).abs() < 0.05,
        "r = r*/2: rate {inside:.4e} vs 0.75 sigma = {:.4e}",
        0.75 * sigma
    );
    assert!(
        (outside / (-3.0 * sigma) - 1.0).abs() < 0.05,
        "r = 2 r*: rate {outside:.4e} vs -3 sigma = {:.4e}",
        -3.0 * sigma
    );
}

/// Following the roots by Newton between collocations finds the same Hopf
/// points as collocation at every sample: delayed_pd (both variants) and
/// aero_lift at 24 pseudo-random gain sets each, over ranges with several
/// crossings.
#[test]
fn tracked_scan_equals_collocation_at_every_sample() {
    let mut seed = 0x1234_5678_9abc_def1u64;
    let mut rnd = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    // (model, variant, parameter, range, two gains with their ranges)
    type Case = (&'static str, Option<&'static str>, &'static str, f64, f64, [(&'static str, f64, f64); 2]);
    let cases: [Case; 3] = [
        ("delayed_pd", Some("paper"), "tau", 1e-3, 1.0, [("kp", 1500.0, 3500.0), ("kd", 120.0, 350.0)]),
        ("delayed_pd", Some("physical"), "tau", 1e-3, 1.0, [("kp", 1500.0, 3500.0), ("kd", 120.0, 350.0)]),
        ("aero_lift", Some("paper"), "t_p", 1e-3, 0.1, [("kp", 1500.0, 3500.0), ("kd", 10.0, 40.0)]),
    ];
    let mut compared = 0;
    for (name, variant, param, lo, hi, gains) in cases {
        let m = maglev::dynamics::models::find(name, variant).unwrap();
        for _ in 0..24 {
            let mut p = m.info().default_params();
            for (g, a, b) in gains {
                p[m.info().param(g).unwrap()] = a + (b - a) * rnd();
            }
            let mut t = Tracker::new(m, &p, param).unwrap();
            let tracked = t.crossings(lo, hi, 40);
            t.tracking = false;
            let full = t.crossings(lo, hi, 40);
            match (tracked, full) {
                (Ok(a), Ok(b)) => {
                    assert_eq!(a.len(), b.len(), "{name} {p:?}");
                    for (x, y) in a.iter().zip(&b) {
                        assert!(
                            (x.critical - y.critical).abs() <= 1e-9 * y.critical.abs(),
                            "{name}: {} vs {}",
                            x.critical,
                            y.critical
                        );
                    }
                    compared += a.len();
                }
                (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
                (a, b) => panic!("{name} {p:?}: tracked {a:?}, collocated {b:?}"),
            }
        }
    }
    assert!(compared > 100, "only {compared} crossings compared");
}

/// A closed-form equilibrium that computes a state near zero with
/// cancellation is accepted and the Hopf point where that state is zero
/// found (tests/data/bogdanov_takens.toml): at b1 = +-10^-k, k = 2..17, the
/// equilibrium equals the cancellation-free form `2 b1 / (-b2 + sqrt(b2^2 -
/// 4 b1))` to 1e-11 relative (Newton polishes residuals above 1e-12 of the terms, here about 2 |x|), and the
/// Hopf scan over [-0.5, 0.1] finds the crossing at b1 = 0 with omega = 1 and
/// l1 = -1/4 (closed forms). It used to refuse the closed form as "not an
/// equilibrium" (residual 4e-8 relative to the tiny terms) at the crossing
/// Newton's samples, and report no Hopf point at all.
#[test]
fn a_closed_form_with_cancellation_near_a_zero_state_is_an_equilibrium() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bogdanov_takens.toml");
    let m = maglev::dynamics::runtime::load(std::path::Path::new(path)).unwrap().remove(0);
    let mut p = m.info().default_params();
    let b2 = p[1];
    for k in 2..=17 {
        for sign in [1.0, -1.0] {
            let b1 = sign * 10f64.powi(-k);
            p[0] = b1;
            let x = maglev::dynamics::equilibrium::at_rest(m, &p).unwrap_or_else(|e| panic!("b1 = {b1:e}: {e}"));
            let want = 2.0 * b1 / (-b2 + (b2 * b2 - 4.0 * b1).sqrt());
            assert!((x[0] - want).abs() <= 1e-11 * want.abs(), "b1 = {b1:e}: x = {:e} vs {want:e}", x[0]);
            assert_eq!(x[1], 0.0);
        }
    }
    let p = m.info().default_params();
    let hs = Tracker::new(m, &p, "b1").unwrap().crossings(-0.5, 0.1, 40).unwrap();
    assert_eq!(hs.len(), 1, "{:?}", hs.iter().map(|h| h.critical).collect::<Vec<_>>());
    let h = &hs[0];
    assert!(h.critical.abs() < 1e-12, "critical {}", h.critical);
    assert!((h.omega - 1.0).abs() < 1e-12, "omega {}", h.omega);
    assert!((h.l1 + 0.25).abs() < 1e-9, "l1 {}", h.l1);
}

/// Every crossing of delayed_pd's tau over [0.01, 20] s (more than three
/// decades, 79 crossings of two frequencies, one family destabilising and
/// one stabilising), each where eqs. (12) and (14) of Wang et al. 2007 put
/// it, `tau_0 + 2 n pi / beta` for every positive root beta of eq. (12), to
/// 1e-9. The scan used to stop at tau = 2.99 ("all 8 computed roots are
/// unstable"): Newton on det Delta returned its 50th iterate as a root where
/// it had not converged (a "root" at 4.6 + 161i, beyond the root bound), the
/// argument principle then disagreed with the list, and the weaker
/// collocation fallback could not resolve roots of |Im| ~ 20 at long delays.
#[test]
fn every_crossing_of_delayed_pd_over_three_decades_of_delay() {
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let p = m.info().default_params();
    let q = spectrum::quasi_polynomial(&maglev::dynamics::equilibrium::linearization_at(m, &p).unwrap());
    let c = |e: u32, i: usize| q.iter().find(|t| t.exponents == vec![e]).unwrap().coeffs[i];
    let mut want: Vec<f64> = Vec::new();
    for (beta, tau0) in third_order_crossings(c(0, 2), c(0, 0), c(1, 1)) {
        let mut k = 0.0;
        while tau0 + 2.0 * k * std::f64::consts::PI / beta <= 20.0 {
            let tau = tau0 + 2.0 * k * std::f64::consts::PI / beta;
            if tau >= 0.01 {
                want.push(tau);
            }
            k += 1.0;
        }
    }
    want.sort_by(f64::total_cmp);
    assert!(want.len() > 70, "{} crossings in closed form", want.len());
    let hs = Tracker::new(m, &p, "tau").unwrap().crossings(0.01, 20.0, 40).unwrap();
    let got: Vec<f64> = hs.iter().map(|h| h.critical).collect();
    assert_eq!(got.len(), want.len(), "found {got:?}\nclosed form {want:?}");
    for (g, w) in got.iter().zip(&want) {
        assert!(rel(*g, *w) < 1e-9, "crossing {g} vs the closed form {w}");
    }
}

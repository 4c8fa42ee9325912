//! Periodic orbits of beam_mode continued from the Hopf point: amplitude
//! against the normal form and against simulation, Floquet multipliers by
//! two methods.

use maglev::analysis::hopf::Tracker;
use maglev::analysis::orbit::shoot;
use maglev::dynamics::model::C64;
use maglev::dynamics::models;

#[test]
fn hu2020_cycles_near_kp0_match_the_normal_form_and_are_stable() {
    let m = models::find("beam_mode", None).unwrap();
    let base = m.info().params_with(&[("kd", 100.0)]).unwrap();
    let h = Tracker::new(m, &base, "kp").unwrap().crossings(1500.0, 1900.0, 20).unwrap().remove(0);
    let section = (0..5).max_by(|&a, &b| h.q[a].norm().total_cmp(&h.q[b].norm())).unwrap();
    for kp in [1691.0, 1695.0, 1700.0] {
        let p = m.info().params_with(&[("kd", 100.0), ("kp", kp)]).unwrap();
        let x_eq = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
        let rho = (h.dlambda.re * (kp - h.critical) / -h.c1.re).sqrt();
        // a quarter period after the largest component's extreme: it crosses its equilibrium value there
        let guess: Vec<f64> = (0..5).map(|i| x_eq[i] + 2.0 * (h.q[i] * C64::new(0.0, rho)).re).collect();
        let o = shoot(m, &p, &guess, h.period, section).unwrap_or_else(|e| panic!("kp = {kp}: {e}"));
        let predicted = h.amplitude[2] * (kp - h.critical).sqrt();
        let rel = (o.amplitude[2] - predicted).abs() / predicted;
        println!(
            "kp = {kp}: orbit amplitude {:.6e}, normal form {predicted:.6e} ({rel:.2e}), T = {:.6}, multipliers {:?}",
            o.amplitude[2], o.period, o.multipliers
        );
        // the normal form's error grows like |mu - mu_c|
        assert!(rel < 0.01 + 0.003 * (kp - h.critical), "kp = {kp}: {rel}");
        // trivial multiplier 1, the others inside the unit circle, two methods agree
        let trivial = o.multipliers.iter().map(|z| (z - 1.0).norm()).fold(f64::INFINITY, f64::min);
        assert!(trivial < 1e-6, "kp = {kp}: trivial multiplier off by {trivial:.3e}");
        let nontrivial: Vec<&C64> = o.multipliers.iter().filter(|z| (*z - 1.0).norm() > 1e-6).collect();
        assert_eq!(nontrivial.len(), 4);
        assert!(nontrivial.iter().all(|z| z.norm() < 1.0), "kp = {kp}: stable cycle");
        for (a, b) in o.multipliers.iter().zip(&o.multipliers_fd) {
            assert!((a - b).norm() < 1e-5, "kp = {kp}: variational {a} vs flow differences {b}");
        }
        // the radial multiplier is exp(-2 Re(lambda') (mu - mu_c) T) to first order
        let radial = nontrivial[0].norm();
        let want = (-2.0 * h.dlambda.re * (kp - h.critical) * o.period).exp();
        assert!((radial - want).abs() < 0.2 * (1.0 - want), "kp = {kp}: radial multiplier {radial} vs {want}");
        if kp == 1700.0 {
            // a long simulation from a disturbed equilibrium settles on the same cycle
            let mut x0 = x_eq.clone();
            x0[2] += 1e-4;
            let (sim_amp, sim_period) = maglev::analysis::orbit::simulated_cycle(m, &p, &x0, 2, 290.0, 300.0).unwrap();
            assert!(
                (o.amplitude[2] - sim_amp).abs() < 2e-3 * sim_amp,
                "orbit {} vs simulation {sim_amp}",
                o.amplitude[2]
            );
            assert!((o.period - sim_period).abs() < 1e-4 * o.period, "period {} vs simulation {sim_period}", o.period);
        }
    }
}

/// delayed_pd (`paper` variant, a delay model): the branch of periodic orbits
/// from tau_c by harmonic balance with the frequency and tau unknown. Its
/// amplitude follows the normal form of the Hopf issue, a direct simulation
/// started on an orbit stays on it, the trivial Floquet multiplier is 1
/// within 1e-6 (Chebyshev collocation) and the others lie inside the unit
/// circle, the radial one at exp(-2 Re(dlambda/dtau) (tau - tau_c) T).
#[test]
fn wang2007_delay_cycles_match_the_normal_form_and_are_stable() {
    use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
    use maglev::dynamics::dde::{Options, Simulator};
    let m = models::find("delayed_pd", Some("paper")).unwrap();
    let p = m.info().default_params();
    let h = Tracker::new(m, &p, "tau").unwrap().crossings(0.001, 0.1, 20).unwrap().remove(0);
    let amps = [5e-5, 2e-4, 1e-3, 2e-3, 5e-3];
    let b = maglev::analysis::harmonic::branch(m, &h, 0, &amps, 7).unwrap();
    for pt in &b {
        let dmu = pt.param - h.critical;
        assert!(dmu > 0.0, "supercritical: the cycles exist above tau_c");
        let predicted = h.amplitude[0] * dmu.sqrt();
        let rel = (pt.response.amplitude[0] - predicted).abs() / predicted;
        let mut q = p.clone();
        q[h.param_index] = pt.param;
        let t = pt.response.period();
        let sys = PeriodicSystem::of(m, &q, &pt.response);
        let mu = sys.multipliers(Discretisation::Chebyshev { nodes: 16 }).unwrap();
        let (trivial, rest) = mu.nontrivial();
        let radial = rest[0].norm();
        let want = (-2.0 * h.dlambda.re * dmu * t).exp();
        println!(
            "tau - tau_c = {dmu:.3e} s: amplitude {:.6e} m, normal form {predicted:.6e} ({rel:.1e}); |trivial - 1| = {:.1e}, radial {radial:.9} (normal form {want:.9}), next {:.3e}",
            pt.response.amplitude[0],
            (trivial - 1.0).norm(),
            rest[1].norm()
        );
        // the normal form's relative error grows like the amplitude squared
        assert!(rel < 1e-3 + 0.1 * (pt.response.amplitude[0] / 1e-2).powi(2), "normal form off by {rel}");
        assert!((trivial - 1.0).norm() < 1e-6, "trivial multiplier {trivial}");
        assert!(rest.iter().all(|z| z.norm() < 1.0), "stable cycle");
        // (near the Hopf point the radial multiplier is as close to 1 as the trivial one's error)
        if 1.0 - want > 1e-5 {
            assert!((radial - want).abs() < 0.05 * (1.0 - want), "radial multiplier {radial} vs {want}");
        }
    }
    // the largest orbit is a solution of the delay equation: started on it, a
    // direct simulation stays on it for 20 periods
    let pt = b.last().unwrap();
    let mut q = p.clone();
    q[h.param_index] = pt.param;
    let r = &pt.response;
    let past = |s: f64, out: &mut [f64]| out.copy_from_slice(&r.at(s));
    let mut sim = Simulator::with_past(
        m,
        &q,
        &past,
        0.0,
        64,
        Options { rtol: 1e-11, atol: 1e-14, h_max: 1e-3, ..Options::default() },
    )
    .unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=2000 {
        let s = k as f64 * 20.0 * r.period() / 2000.0;
        sim.advance(s).unwrap();
        worst = worst.max((sim.state()[0] - r.at(s)[0]).abs());
    }
    println!("simulation stays within {worst:.2e} m of the orbit (amplitude {:.3e} m)", r.amplitude[0]);
    assert!(worst < 1e-5 * r.amplitude[0]);
}

/// beam_mode (an ODE): the harmonic-balance branch and single shooting are
/// two independent ways to the same periodic orbit.
#[test]
fn hu2020_harmonic_balance_branch_equals_shooting() {
    let m = models::find("beam_mode", None).unwrap();
    let base = m.info().params_with(&[("kd", 100.0)]).unwrap();
    let h = Tracker::new(m, &base, "kp").unwrap().crossings(1500.0, 1900.0, 20).unwrap().remove(0);
    let state = 2;
    // first-harmonic amplitude of the gap state for k_p - k_p0 of about 1 and 4
    let amps = [h.amplitude[state] * 1.0, h.amplitude[state] * 2.0];
    let b = maglev::analysis::harmonic::branch(m, &h, state, &amps, 9).unwrap();
    for pt in &b {
        let p = m.info().params_with(&[("kd", 100.0), ("kp", pt.param)]).unwrap();
        let x_eq = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
        let rho = (h.dlambda.re * (pt.param - h.critical) / -h.c1.re).sqrt();
        let guess: Vec<f64> = (0..5).map(|i| x_eq[i] + 2.0 * (h.q[i] * C64::new(0.0, rho)).re).collect();
        let o = shoot(m, &p, &guess, h.period, state).unwrap();
        let r = &pt.response;
        println!(
            "kp = {:.6}: harmonic balance amplitude {:.9e}, T {:.9}; shooting {:.9e}, T {:.9}",
            pt.param,
            r.amplitude[state],
            r.period(),
            o.amplitude[state],
            o.period
        );
        // the shooting amplitude comes from 400 samples of the period: it may
        // fall short of the peak by 1 - cos(pi / 400) = 3e-5
        assert!((r.amplitude[state] - o.amplitude[state]).abs() < 5e-5 * o.amplitude[state]);
        assert!((r.period() - o.period).abs() < 1e-8 * o.period);
    }
}

/// The branch's stability agrees with the Lyapunov coefficient's sign: the
/// `physical` variant of delayed_pd and cascade_pid are subcritical (l1 > 0), so
/// their cycles born at the Hopf point are unstable, a real multiplier above
/// 1 next to the trivial one, at exp(-2 Re(dlambda/dmu) (mu - mu_c) T).
#[test]
fn subcritical_branches_are_unstable() {
    use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
    use maglev::analysis::hopf::Direction;
    type Case<'a> = (&'a str, Option<&'a str>, &'a str, Vec<(&'a str, f64)>);
    let cases: [(Case, (f64, f64)); 2] = [
        (("delayed_pd", Some("physical"), "tau", vec![]), (0.001, 0.1)),
        (("cascade_pid", None, "kd", vec![("kp", 2000.0)]), (1.0, 2000.0)),
    ];
    for ((name, variant, param, set), (lo, hi)) in cases {
        let m = models::find(name, variant).unwrap();
        let p = m.info().params_with(&set).unwrap();
        let h = Tracker::new(m, &p, param).unwrap().crossings(lo, hi, 40).unwrap().remove(0);
        assert_eq!(h.direction, Direction::Subcritical, "{name}");
        let state = (0..h.q.len()).max_by(|&a, &b| h.q[a].norm().total_cmp(&h.q[b].norm())).unwrap();
        // far enough from the Hopf point that the radial multiplier stands 2e-4 clear of 1
        let dmu = 1e-4 / (h.dlambda.re.abs() * h.period);
        let amp = h.amplitude[state] * dmu.sqrt();
        let b = maglev::analysis::harmonic::branch(m, &h, state, &[amp / 8.0, amp], 7)
            .unwrap_or_else(|e| panic!("{name}: {e} (amplitude {amp}, state {state}, dmu {dmu})"));
        for pt in &b {
            let dmu = pt.param - h.critical;
            assert_eq!(
                dmu > 0.0,
                h.above,
                "{name}: the cycles lie on the side the normal form says (dmu {dmu}, amplitude {:?})",
                pt.response.amplitude
            );
            let tol = if pt.response.amplitude[state] < amp / 2.0 { 0.01 } else { 0.15 };
            assert!(
                (pt.response.amplitude[state] - h.amplitude[state] * dmu.abs().sqrt()).abs()
                    < tol * pt.response.amplitude[state],
                "{name}: amplitude {} vs normal form {}",
                pt.response.amplitude[state],
                h.amplitude[state] * dmu.abs().sqrt()
            );
            if pt.response.amplitude[state] < amp / 2.0 {
                // so close to the Hopf point the radial and trivial multipliers form a
                // near-double eigenvalue that rounding splits by ~1e-6: judged further out
                continue;
            }
            let mut q = h.params.clone();
            q[h.param_index] = pt.param;
            let t = pt.response.period();
            let mu =
                PeriodicSystem::of(m, &q, &pt.response).multipliers(Discretisation::Chebyshev { nodes: 16 }).unwrap();
            let (trivial, rest) = mu.nontrivial();
            let want = (-2.0 * h.dlambda.re * dmu * t).exp();
            println!("{name}: {param} - critical = {dmu:.3e}, |trivial - 1| = {:.1e}, largest other {:.9} (normal form {want:.9})", (trivial - 1.0).norm(), rest[0]);
            assert!((trivial - 1.0).norm() < 1e-6);
            assert!(rest[0].norm() > 1.0, "{name}: unstable cycle");
            assert!((rest[0].norm() - want).abs() < 0.2 * (want - 1.0), "{name}: radial multiplier");
        }
    }
}

/// The amplitude of a shot orbit is the orbit's own: (max - min) / 2 of
/// every state is at least that of 200 000 samples of a simulation of the
/// same orbit (from its x0 over one period, DOPRI5 at 1e-12) and above it by
/// no more than their sampling error, (pi / 200 000)^2 / 2 = 1.2e-10 of the
/// amplitude (the 400 samples it starts from are off by up to 3e-5).
#[test]
fn orbit_amplitude_is_the_solutions_not_its_samples() {
    use maglev::dynamics::dde::{Options, Simulator};
    let m = models::find("beam_mode", None).unwrap();
    let base = m.info().params_with(&[("kd", 100.0)]).unwrap();
    let h = Tracker::new(m, &base, "kp").unwrap().crossings(1500.0, 1900.0, 20).unwrap().remove(0);
    let section = (0..5).max_by(|&a, &b| h.q[a].norm().total_cmp(&h.q[b].norm())).unwrap();
    let kp = 1700.0;
    let p = m.info().params_with(&[("kd", 100.0), ("kp", kp)]).unwrap();
    let x_eq = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
    let rho = (h.dlambda.re * (kp - h.critical) / -h.c1.re).sqrt();
    let guess: Vec<f64> = (0..5).map(|i| x_eq[i] + 2.0 * (h.q[i] * C64::new(0.0, rho)).re).collect();
    let o = shoot(m, &p, &guess, h.period, section).unwrap();
    let opts = Options { rtol: 1e-12, atol: 1e-15, h_max: o.period / 2000.0, ..Options::default() };
    let mut sim = Simulator::new(m, &p, &o.x0, 0.0, opts).unwrap();
    let n = 200_000;
    let (mut lo, mut hi) = (o.x0.clone(), o.x0.clone());
    for k in 1..=n {
        sim.advance(o.period * k as f64 / n as f64).unwrap();
        for (i, &v) in sim.state().iter().enumerate() {
            (lo[i], hi[i]) = (lo[i].min(v), hi[i].max(v));
        }
    }
    for i in 0..5 {
        let dense = (hi[i] - lo[i]) / 2.0;
        println!("state {i}: amplitude {:.12e}, dense samples {dense:.12e}", o.amplitude[i]);
        let above = (o.amplitude[i] - dense) / dense;
        assert!(above > -1e-11 && above < 2e-10, "state {i}: {} vs {dense} ({above:.1e})", o.amplitude[i]);
    }
}

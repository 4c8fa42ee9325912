//! Harmonic balance of aero_lift against long direct simulation (Wu et al.
//! 2021, Fig. 2: k_p = 2000, k_d = 20, f = 10 Hz, a range of t_p, H = 25 kN).

use maglev::analysis::harmonic;
use maglev::dynamics::dde::{Options, Simulator};
use maglev::dynamics::models;

#[test]
fn gamma_shifts_the_basis() {
    // C(theta - phi) = C(theta) Gamma(phi) for N = 3
    let n = 3;
    let (theta, phi) = (0.7, 0.3);
    let c = |t: f64| {
        let mut v = vec![1.0];
        v.extend((1..=n).map(|k| (k as f64 * t).cos()));
        v.extend((1..=n).map(|k| (k as f64 * t).sin()));
        nalgebra::DMatrix::from_row_slice(1, 2 * n + 1, &v)
    };
    let lhs = c(theta - phi);
    let rhs = c(theta) * harmonic::gamma(n, phi);
    assert!((lhs - rhs).amax() < 1e-15);
}

#[test]
fn wu2021_ihb_amplitude_equals_simulation_within_1_percent() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let omega = 2.0 * std::f64::consts::PI * 10.0;
    for tp in [0.001, 0.004, 0.007] {
        let p =
            m.info().params_with(&[("H", 25000.0), ("f", 10.0), ("t_p", tp), ("kp", 2000.0), ("kd", 20.0)]).unwrap();
        let r = harmonic::converged(m, &p, omega, 1e-8, 12).unwrap_or_else(|e| panic!("t_p = {tp}: {e}"));
        let x0 = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
        let mut sim =
            Simulator::new(m, &p, &x0, 0.0, Options { rtol: 1e-9, atol: 1e-12, ..Options::default() }).unwrap();
        sim.advance(60.0).unwrap();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for k in 1..=2000 {
            sim.advance(60.0 + k as f64 * 1e-4).unwrap();
            lo = lo.min(sim.state()[0]);
            hi = hi.max(sim.state()[0]);
        }
        let a_sim = (hi - lo) / 2.0;
        println!(
            "t_p = {tp}: IHB amplitude {:.6e} m ({} harmonics), simulation {a_sim:.6e} m",
            r.amplitude[0], r.harmonics
        );
        assert!((r.amplitude[0] - a_sim).abs() < 0.01 * a_sim, "t_p = {tp}");
    }
}

/// Under 25 kN at t_p = 9 ms the second-order model (eq. (8)) started from the
/// equilibrium runs away. Within the physical domain the magnet falls away
/// (the clearance passes gap_limit working gaps): a physical fault. Without
/// that limit the integrator still stops with a clear error (a step budget)
/// instead of shrinking its steps for minutes.
#[test]
fn a_runaway_fails_fast() {
    use maglev::dynamics::dde::SimError;
    let m = models::find("aero_lift", Some("paper")).unwrap();
    for (limit, physical) in [(3.0, true), (1e12, false)] {
        let p = m.info().params_with(&[("H", 25000.0), ("t_p", 0.009), ("gap_limit", limit)]).unwrap();
        let x0 = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
        let mut sim = Simulator::new(m, &p, &x0, 0.0, Options::default()).unwrap();
        let err = sim.advance(2.0).unwrap_err();
        if physical {
            assert!(matches!(err, SimError::Constraint { name: "gap_held", .. }), "{err}");
            assert!(err.to_string().contains("fell away"), "{err}");
        } else {
            assert!(matches!(err, SimError::TooManySteps { .. }), "{err}");
            assert!(err.to_string().contains("blowing up"));
        }
    }
}

/// Arc-length continuation (eq. (25)) follows the amplitude-frequency curve
/// through its folds: at H = 900 N, t_p = 8 ms the softening resonance near
/// 0.6 Hz bends the curve back. Between the two turning points three
/// responses coexist; the middle one must have a real Floquet multiplier
/// above 1 (a saddle between two folds: at a fold a real multiplier passes
/// through +1), the lower one is stable, and a long direct simulation from
/// the equilibrium settles on the lower one.
#[test]
fn arc_length_goes_round_the_fold_of_the_resonance() {
    use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let fi = m.info().param_index("f").unwrap();
    let p = m.info().params_with(&[("H", 900.0), ("t_p", 0.008)]).unwrap();
    let tr =
        harmonic::trace(m, &p, fi, 0.5, 4.0, harmonic::TraceOptions { harmonics: 10, ..Default::default() }).unwrap();
    let turns: Vec<usize> = (1..tr.len() - 1)
        .filter(|&k| (tr[k].frequency - tr[k - 1].frequency) * (tr[k + 1].frequency - tr[k].frequency) < 0.0)
        .collect();
    println!(
        "{} points, turning points at {:?} Hz",
        tr.len(),
        turns.iter().map(|&k| tr[k].frequency).collect::<Vec<_>>()
    );
    assert!(turns.len() >= 2, "the curve folds back and forth");
    let (f_hi, f_lo) = (tr[turns[0]].frequency, tr[turns[1]].frequency);
    assert!(f_lo < 0.6 && 0.6 < f_hi, "0.6 Hz lies between the folds ({f_lo}, {f_hi})");
    assert!(tr.last().unwrap().frequency >= 4.0, "the curve reaches the end of the range");
    // the three responses at 0.6 Hz, each re-solved there from the nearest traced point
    let fs = 0.6;
    let mut q = p.clone();
    q[fi] = fs;
    let mut found = Vec::new();
    for w in tr.windows(2) {
        if (w[0].frequency - fs) * (w[1].frequency - fs) <= 0.0 {
            let r =
                harmonic::solve(m, &q, 2.0 * std::f64::consts::PI * fs, 10, Some(&w[0].response.coefficients)).unwrap();
            let mu = PeriodicSystem::of(m, &q, &r).multipliers(Discretisation::Chebyshev { nodes: 12 }).unwrap();
            println!("  amplitude {:.6e} m, multipliers {:.4} {:.4}", r.amplitude[0], mu.values[0], mu.values[1]);
            found.push((r, mu));
            if found.len() == 3 {
                break;
            }
        }
    }
    assert_eq!(found.len(), 3, "three coexisting responses");
    assert!(found[0].0.amplitude[0] < found[1].0.amplitude[0]);
    assert!(found[0].1.spectral_radius() < 1.0, "lower response stable");
    let top = found[1].1.values[0];
    assert!(top.im.abs() < 1e-9 && top.re > 1.0, "middle response is a saddle: {top}");
    // direct simulation from the equilibrium settles on the lower response
    let x0 = maglev::dynamics::equilibrium::equilibrium(m, &q, &m.info().default_inputs(&q)).unwrap();
    let mut sim = Simulator::new(m, &q, &x0, 0.0, Options { rtol: 1e-9, atol: 1e-12, ..Options::default() }).unwrap();
    sim.advance(30.0).unwrap();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for k in 1..=2000 {
        sim.advance(30.0 + k as f64 * 1e-3).unwrap();
        lo = lo.min(sim.state()[0]);
        hi = hi.max(sim.state()[0]);
    }
    let a_sim = (hi - lo) / 2.0;
    println!("  simulation settles at {a_sim:.6e} m");
    assert!((a_sim - found[0].0.amplitude[0]).abs() < 1e-3 * a_sim);
}

/// Where the curve does not fold (t_p = 2 ms, H = 25 kN, 5-25 Hz), the
/// arc-length continuation and the frequency-stepped natural continuation
/// give the same responses.
#[test]
fn arc_length_equals_natural_continuation_without_folds() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let fi = m.info().param_index("f").unwrap();
    let p = m.info().params_with(&[("H", 25000.0), ("t_p", 0.002)]).unwrap();
    let tr =
        harmonic::trace(m, &p, fi, 5.0, 25.0, harmonic::TraceOptions { harmonics: 6, ..Default::default() }).unwrap();
    assert!(tr.windows(2).all(|w| w[1].frequency > w[0].frequency));
    let fs: Vec<f64> = tr.iter().map(|s| s.frequency).filter(|&f| f <= 25.0).collect();
    let sw = harmonic::sweep(m, &p, fi, &fs, 6).unwrap();
    for (a, b) in tr.iter().zip(&sw) {
        assert!(
            (a.response.amplitude[0] - b.response.amplitude[0]).abs() < 1e-9 * b.response.amplitude[0],
            "f = {}",
            a.frequency
        );
    }
}

/// The harmonics of a traced curve come from a convergence check: at its
/// largest response (5 Hz) the curve agrees with the harmonic balance whose
/// harmonics were raised one by one until converged.
#[test]
fn traced_harmonics_are_converged() {
    let m = models::find("aero_lift", Some("paper")).unwrap();
    let fi = m.info().param_index("f").unwrap();
    let p = m.info().params_with(&[("H", 25000.0), ("t_p", 0.002)]).unwrap();
    let tr = harmonic::trace_converged(
        m,
        &p,
        fi,
        5.0,
        25.0,
        1e-7,
        24,
        harmonic::TraceOptions { harmonics: 1, ..Default::default() },
    )
    .unwrap();
    let q = m.info().params_with(&[("H", 25000.0), ("t_p", 0.002), ("f", 5.0)]).unwrap();
    let r = harmonic::converged(m, &q, 2.0 * std::f64::consts::PI * 5.0, 1e-10, 24).unwrap();
    println!(
        "trace: {} harmonics, {:.9e} m; converged: {} harmonics, {:.9e} m",
        tr[0].response.harmonics, tr[0].response.amplitude[0], r.harmonics, r.amplitude[0]
    );
    assert!(tr[0].response.harmonics > 1, "one harmonic is not enough at 3.7 mm");
    assert!((tr[0].response.amplitude[0] - r.amplitude[0]).abs() < 1e-6 * r.amplitude[0]);
}

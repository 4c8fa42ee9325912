//! What the FMUs compute: independent of the communication step, equal to
//! `maglev simulate` at a 1000x tighter tolerance and to an independent
//! fixed-step RK4 method of steps, and showing the papers' behaviour.

use crate::support::fmi::*;
use maglev::dynamics::model::At;

/// za of delayed_pd (paper) from 1 mm at tau = 0.045 s, sampled every `h` up to 2 s.
fn delayed_pd_run(h: f64, sets: &[(&str, f64)]) -> Vec<(f64, f64)> {
    let fmu = Fmu::load("delayed_pd_paper");
    let i = fmu.instantiate("run");
    let mut all = vec![("za", 0.001)];
    all.extend_from_slice(sets);
    i.init(&all);
    let (traj, s) = i.run(0.0, 2.0, h, "za");
    assert_eq!(s, OK, "{}", i.log.last());
    traj
}

#[test]
fn communication_step_does_not_change_the_trajectory() {
    let fine = delayed_pd_run(1e-3, &[]);
    let coarse = delayed_pd_run(1e-2, &[]);
    let scale = fine.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
    let mut worst = 0.0f64;
    for (t, x) in &coarse {
        let k = (t / 1e-3).round() as usize - 1;
        assert!((fine[k].0 - t).abs() < 1e-9);
        worst = worst.max((fine[k].1 - x).abs());
    }
    // rtol = 1e-6: the two runs take different internal steps and agree to the tolerance
    assert!(worst < 1e-5 * scale, "1 ms vs 10 ms: worst difference {worst:.3e} m of {scale:.3e} m");
}

#[test]
fn fmu_matches_maglev_simulate_at_a_1000x_tighter_tolerance() {
    let fmu = delayed_pd_run(1e-3, &[]);
    let csv = crate::support::scratch::root().join("maglev-ref.csv");
    let st = std::process::Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args([
            "simulate",
            "delayed_pd",
            "--variant",
            "paper",
            "--set",
            "za=0.001",
            "--stop",
            "2",
            "--dt",
            "0.001",
            "--rtol",
            "1e-9",
            "--atol",
            "1e-12",
            "--csv",
        ])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(st.status.success(), "{}", String::from_utf8_lossy(&st.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<Vec<f64>> =
        text.lines().skip(1).map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let scale = rows.iter().fold(0.0f64, |m, r| m.max(r[1].abs()));
    let mut worst = 0.0f64;
    for (t, x) in &fmu {
        let k = (t / 1e-3).round() as usize;
        assert!((rows[k][0] - t).abs() < 1e-9);
        worst = worst.max((rows[k][1] - x).abs());
    }
    assert!(worst < 1e-5 * scale, "FMU vs reference: {worst:.3e} m of {scale:.3e} m");
}

/// An independent integrator: classical RK4 on a grid h = tau / N, the
/// delayed velocity at the half steps from cubic Hermite interpolation of
/// the stored grid values, written here without the project's integrator.
fn rk4_method_of_steps(tau: f64, n_per_tau: usize, t_end: f64, za0: f64) -> Vec<(f64, f64)> {
    let m = maglev::dynamics::models::find("delayed_pd", Some("paper")).unwrap();
    let p = {
        let mut p = m.info().default_params();
        p[m.info().param_index("tau").unwrap()] = tau;
        p
    };
    let pd = m.pd(&p);
    let h = tau / n_per_tau as f64;
    let f = |x: &[f64], xd: &[f64], out: &mut [f64]| m.rhs(At { t: 0.0, x, xd, u: &[0.0], pd: &pd }, out);
    let x0 = vec![za0, 0.0, 0.0];
    let mut xs: Vec<Vec<f64>> = vec![x0.clone()];
    let mut fs: Vec<Vec<f64>> = Vec::new();
    let mut fx = vec![0.0; 3];
    f(&x0, &x0, &mut fx);
    fs.push(fx.clone());
    // delayed state at grid index j (integer) or half index j + 1/2, before start: x0
    let delayed = |xs: &Vec<Vec<f64>>, fs: &Vec<Vec<f64>>, j2: i64| -> Vec<f64> {
        if j2 <= 0 {
            return x0.clone();
        }
        if j2 % 2 == 0 {
            return xs[(j2 / 2) as usize].clone();
        }
        let j = (j2 / 2) as usize;
        (0..3).map(|i| 0.5 * (xs[j][i] + xs[j + 1][i]) + h / 8.0 * (fs[j][i] - fs[j + 1][i])).collect()
    };
    let steps = (t_end / h).round() as usize;
    let mut out = Vec::new();
    for k in 0..steps {
        let x = xs[k].clone();
        let back = 2 * n_per_tau as i64;
        let d0 = delayed(&xs, &fs, 2 * k as i64 - back);
        let dm = delayed(&xs, &fs, 2 * k as i64 + 1 - back);
        let d1 = delayed(&xs, &fs, 2 * k as i64 + 2 - back);
        let (mut k1, mut k2, mut k3, mut k4) = (vec![0.0; 3], vec![0.0; 3], vec![0.0; 3], vec![0.0; 3]);
        f(&x, &d0, &mut k1);
        let x2: Vec<f64> = (0..3).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        f(&x2, &dm, &mut k2);
        let x3: Vec<f64> = (0..3).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        f(&x3, &dm, &mut k3);
        let x4: Vec<f64> = (0..3).map(|i| x[i] + h * k3[i]).collect();
        f(&x4, &d1, &mut k4);
        let y: Vec<f64> = (0..3).map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])).collect();
        let mut fy = vec![0.0; 3];
        f(&y, &d1, &mut fy);
        xs.push(y.clone());
        fs.push(fy);
        out.push(((k + 1) as f64 * h, y[0]));
    }
    out
}

#[test]
fn fmu_matches_an_independent_rk4_method_of_steps() {
    let fmu = delayed_pd_run(1e-3, &[]);
    // 0.045 s / 450 = 1e-4 s: every FMU sample time is a grid point
    let rk = rk4_method_of_steps(0.045, 450, 2.0, 0.001);
    let scale = rk.iter().fold(0.0f64, |m, p| m.max(p.1.abs()));
    let mut worst = 0.0f64;
    for (t, x) in &fmu {
        let k = (t / 1e-4).round() as usize - 1;
        assert!((rk[k].0 - t).abs() < 1e-9);
        worst = worst.max((rk[k].1 - x).abs());
    }
    assert!(worst < 1e-5 * scale, "FMU vs independent RK4: {worst:.3e} m of {scale:.3e} m");
    // and the FMU's own RK4 option agrees as well
    let fmu_rk4 = {
        let f = Fmu::load("delayed_pd_paper");
        let i = f.instantiate("rk4");
        assert_eq!(i.setup(), OK);
        assert_eq!(i.enter_init(), OK);
        let (vr, m) = (0u32, 1i32);
        assert_eq!(unsafe { (f.api.fmi2SetInteger)(i.c, &vr, 1, &m) }, OK);
        assert_eq!(i.set("solver.rk4_step", 1e-4), OK);
        assert_eq!(i.set("za", 0.001), OK);
        assert_eq!(i.exit_init(), OK);
        i.run(0.0, 2.0, 1e-3, "za").0
    };
    let worst_rk4 = fmu_rk4.iter().zip(&fmu).fold(0.0f64, |m, (a, b)| m.max((a.1 - b.1).abs()));
    assert!(worst_rk4 < 1e-5 * scale, "FMU RK4 vs FMU Dormand-Prince: {worst_rk4:.3e}");
}

fn amplitude(traj: &[(f64, f64)], t0: f64, t1: f64) -> f64 {
    let seg: Vec<f64> = traj.iter().filter(|p| p.0 >= t0 && p.0 <= t1).map(|p| p.1).collect();
    let (lo, hi) = seg.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    (hi - lo) / 2.0
}

/// Wang et al. 2007 (sec. 5): from a 1 mm disturbance the motion
/// decays at tau = 0.045 s < tau_c = 0.0472784 s and grows at 0.048 s > tau_c.
#[test]
fn wang2007_decays_below_and_grows_above_the_critical_delay() {
    let fmu = Fmu::load("delayed_pd_paper");
    let below = fmu.instantiate("below");
    below.init(&[("tau", 0.045), ("za", 0.001)]);
    let (tb, s) = below.run(0.0, 10.0, 1e-3, "za");
    assert_eq!(s, OK);
    let (a0, a1) = (amplitude(&tb, 0.0, 1.0), amplitude(&tb, 9.0, 10.0));
    assert!(a1 < 0.05 * a0, "tau = 0.045 s decays: {a0:.3e} -> {a1:.3e}");
    let above = fmu.instantiate("above");
    above.init(&[("tau", 0.048), ("za", 1e-4)]);
    let (ta, s) = above.run(0.0, 20.0, 1e-3, "za");
    assert_eq!(s, OK, "{}", above.log.last());
    // after the damped modes have gone (5 s) the critical pair grows (e-folding ~ 8.6 s)
    let (a5, a19) = (amplitude(&ta, 5.0, 6.0), amplitude(&ta, 19.0, 20.0));
    assert!(a19 > 3.0 * a5, "tau = 0.048 s grows: {a5:.3e} -> {a19:.3e}");
}

fn period(traj: &[(f64, f64)], t0: f64) -> f64 {
    let seg: Vec<(f64, f64)> = traj.iter().copied().filter(|p| p.0 >= t0).collect();
    let mean = seg.iter().map(|p| p.1).sum::<f64>() / seg.len() as f64;
    let mut crossings = Vec::new();
    for w in seg.windows(2) {
        let ((a0, b0), (a1, b1)) = (w[0], w[1]);
        if b0 < mean && b1 >= mean {
            crossings.push(a0 + (mean - b0) / (b1 - b0) * (a1 - a0));
        }
    }
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

/// Hu et al. 2020 (Figs. 4-7, k_d = 100): k_p = 1650 decays;
/// k_p = 1700 and 1800 settle on limit cycles; the period at 1800 is longer.
#[test]
fn hu2020_limit_cycles_above_kp0_and_their_periods() {
    let fmu = Fmu::load("beam_mode");
    let mut periods = Vec::new();
    for kp in [1650.0, 1700.0, 1800.0] {
        let i = fmu.instantiate("kp");
        i.init(&[("kp", kp), ("kd", 100.0), ("delta", 0.0081)]);
        let (tr, s) = i.run(0.0, 200.0, 2e-3, "delta");
        assert_eq!(s, OK, "kp = {kp}: {}", i.log.last());
        let early = amplitude(&tr, 0.0, 5.0);
        let late = amplitude(&tr, 190.0, 200.0);
        let mid = amplitude(&tr, 170.0, 180.0);
        if kp < 1690.681 {
            assert!(late < 1e-6 * early, "kp = {kp} decays: {early:.3e} -> {late:.3e}");
        } else {
            assert!(late > 1e-4, "kp = {kp} oscillates with {late:.3e} m");
            assert!((late - mid).abs() < 1e-3 * late, "kp = {kp} has settled: {mid:.6e} vs {late:.6e}");
            periods.push(period(&tr, 180.0));
        }
    }
    assert!(periods[1] > periods[0], "period at k_p = 1800 ({}) exceeds that at 1700 ({})", periods[1], periods[0]);
}

/// `q'' = -k q(t - tau) - c q'` (k = 4, c = 0.5) from q = 1 mm at rest (and
/// that constant past), tau = `tau0` until `t_switch` and `tau1` after, by a
/// fixed-step RK4 method of steps that keeps its whole past (cubic Hermite
/// between grid points, from the stored derivatives); q at `t_end`.
fn oscillator_with_switched_delay(tau0: f64, tau1: f64, t_switch: f64, t_end: f64, h: f64) -> f64 {
    let (k, c) = (4.0, 0.5);
    let steps = (t_end / h).round() as usize;
    let mut xs: Vec<[f64; 2]> = vec![[1e-3, 0.0]];
    let mut fs: Vec<[f64; 2]> = Vec::new();
    // q at s from the past: constant before 0, Hermite on [jh, (j+1)h] (velocity as its slope)
    let q_at = |xs: &[[f64; 2]], s: f64| -> f64 {
        if s <= 0.0 {
            return 1e-3;
        }
        let j = ((s / h).floor() as usize).min(xs.len() - 2);
        let th = s / h - j as f64;
        let (q0, q1, d0, d1) = (xs[j][0], xs[j + 1][0], xs[j][1] * h, xs[j + 1][1] * h);
        let (h00, h10, h01, h11) = (
            2.0 * th.powi(3) - 3.0 * th * th + 1.0,
            th.powi(3) - 2.0 * th * th + th,
            -2.0 * th.powi(3) + 3.0 * th * th,
            th.powi(3) - th * th,
        );
        h00 * q0 + h10 * d0 + h01 * q1 + h11 * d1
    };
    for n in 0..steps {
        let t = n as f64 * h;
        let tau = if t < t_switch - 1e-12 { tau0 } else { tau1 };
        let x = xs[n];
        let f = |s: f64, x: [f64; 2], xs: &[[f64; 2]]| [x[1], -k * q_at(xs, s - tau) - c * x[1]];
        // a stage reads the past at s - tau <= t + h - tau <= t: stored (tau >= h)
        let k1 = f(t, x, &xs);
        let k2 = f(t + h / 2.0, [x[0] + h / 2.0 * k1[0], x[1] + h / 2.0 * k1[1]], &xs);
        let k3 = f(t + h / 2.0, [x[0] + h / 2.0 * k2[0], x[1] + h / 2.0 * k2[1]], &xs);
        let k4 = f(t + h, [x[0] + h * k3[0], x[1] + h * k3[1]], &xs);
        fs.push(k1);
        xs.push([
            x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ]);
    }
    xs[steps][0]
}

/// A tunable delay that grows during a run reads the past it had: the FMU
/// keeps the past the delay's declared maximum needs. tau 0.1 -> 1.5 s at
/// t = 1 s, and for several other switches, against the method of steps above.
#[test]
fn a_tunable_delay_that_grows_reads_the_past_it_had() {
    let text = include_str!("../data/delayed_oscillator.toml")
        .replace("value = 0.1\nunit = \"s\"", "value = 0.1\nunit = \"s\"\ntunable = true\nmax = 2.0");
    let (_tmp, fmu) = build_from_text("osc", &text);
    for (tau1, t_switch, t_end) in [(1.5f64, 1.0f64, 3.0f64), (2.0, 0.5, 4.0), (0.7, 2.0, 4.0), (0.05, 1.0, 2.0)] {
        let i = fmu.instantiate("switched");
        i.init(&[("q", 1e-3), ("solver.rtol", 1e-10), ("solver.atol", 1e-14)]);
        let h: f64 = 1e-3;
        let mut t = 0.0;
        let n_switch = (t_switch / h).round() as usize;
        for n in 0..(t_end / h).round() as usize {
            if n == n_switch {
                assert_eq!(i.set("tau", tau1), OK, "{}", i.log.last());
            }
            assert_eq!(i.step(t, h), OK, "{}", i.log.last());
            t = (n + 1) as f64 * h;
        }
        let fmu_q = i.get("q");
        let reference = oscillator_with_switched_delay(0.1, tau1, t_switch, t_end, 5e-4);
        assert!(
            (fmu_q - reference).abs() < 1e-6 * 1e-3,
            "tau 0.1 -> {tau1} s at {t_switch} s: q({t_end}) = {fmu_q} by the FMU, {reference} by the method of steps"
        );
    }
    // beyond the declared maximum: refused, with the range
    let i = fmu.instantiate("too long");
    i.init(&[]);
    assert_eq!(i.step(0.0, 0.1), OK);
    assert_ne!(i.set("tau", 2.5), OK);
    assert!(i.log.last().contains("outside [0, 2]"), "{}", i.log.last());
}

/// A delay written as a combination of declared delays, in an FMU:
/// `q(t - tau/2)` with tau = 2 T is the oscillator delayed by T, against the
/// method of steps, also when tau grows during the run (the FMU keeps the
/// past that the combination needs at tau's declared maximum); and
/// `stability.critical_delay.tau` of Hayes' equation written with
/// `x(t - 2*tau)` is half Hayes' closed form T_c = arccos(-a/b) /
/// sqrt(b^2 - a^2).
#[test]
fn a_combined_delay_runs_and_reports_its_margin_in_the_fmu() {
    let text = include_str!("../data/delayed_oscillator.toml")
        .replace("value = 0.1\nunit = \"s\"", "value = 0.2\nunit = \"s\"\ntunable = true\nmax = 4.0")
        .replace("q(t - tau)", "q(t - tau/2)");
    assert!(text.contains("q(t - tau/2)"), "the oscillator's delayed state");
    let (_tmp, fmu) = build_from_text("osc", &text);
    for (tau1, t_switch, t_end) in [(1.5f64, 1.0f64, 3.0f64), (2.0, 0.5, 4.0), (0.05, 1.0, 2.0)] {
        let i = fmu.instantiate("combined");
        i.init(&[("q", 1e-3), ("solver.rtol", 1e-10), ("solver.atol", 1e-14)]);
        let h: f64 = 1e-3;
        let mut t = 0.0;
        let n_switch = (t_switch / h).round() as usize;
        for n in 0..(t_end / h).round() as usize {
            if n == n_switch {
                assert_eq!(i.set("tau", 2.0 * tau1), OK, "{}", i.log.last());
            }
            assert_eq!(i.step(t, h), OK, "{}", i.log.last());
            t = (n + 1) as f64 * h;
        }
        let reference = oscillator_with_switched_delay(0.1, tau1, t_switch, t_end, 5e-4);
        let fmu_q = i.get("q");
        assert!(
            (fmu_q - reference).abs() < 1e-6 * 1e-3,
            "tau/2 0.1 -> {tau1} s at {t_switch} s: q({t_end}) = {fmu_q} by the FMU, {reference} by the method of steps"
        );
    }

    let hayes = include_str!("../data/hayes.toml").replace("x(t - tau)", "x(t - 2*tau)");
    let (_tmp2, fmu) = build_from_text("hayes", &hayes);
    for (a, b) in [(-1.0f64, -2.0f64), (0.5, -3.0)] {
        let i = fmu.instantiate("margin");
        i.init(&[("a", a), ("b", b)]);
        let exact = f64::acos(-a / b) / (b * b - a * a).sqrt() / 2.0;
        let got = i.get("stability.critical_delay.tau");
        assert!((got - exact).abs() < 1e-9 * exact, "a = {a}, b = {b}: {got} vs {exact}");
    }
}

//! Wu et al. 2021 (H = 25 kN, f = 10 Hz): the time for one
//! harmonic-balance solve and one Floquet verdict (Chebyshev collocation and
//! the paper's finite differences), against a direct simulation (method of
//! steps, DOPRI5) of a perturbation of the response that reaches the same
//! verdict from its growth per period, in one run. The verdicts are printed
//! beside each other; the ratios are to the Chebyshev verdict.
//!
//! `cargo bench --bench floquet`

use std::time::{Duration, Instant};

use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
use maglev::analysis::harmonic;
use maglev::dynamics::models;

fn best<T>(reps: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut out = None;
    let mut t = Duration::MAX;
    for _ in 0..reps {
        let s = Instant::now();
        let v = f();
        t = t.min(s.elapsed());
        out = Some(v);
    }
    (t, out.expect("at least one repetition"))
}

fn main() {
    let m = models::find("aero_lift", Some("paper")).expect("aero_lift is built in");
    let omega = 2.0 * std::f64::consts::PI * 10.0;
    println!("aero_lift, H = 25 kN, f = 10 Hz: times are the best of 5 runs");
    println!(
        "{:>8} {:>12} {:>34} {:>34} {:>34}",
        "t_p [s]",
        "IHB",
        "Floquet, Chebyshev 12 nodes",
        "Floquet, finite differences N=50",
        "simulated growth (40 periods)"
    );
    for tp in [0.009, 0.0105] {
        let p = m.info().params_with(&[("H", 25000.0), ("f", 10.0), ("t_p", tp)]).unwrap();
        let (t_ihb, r) = best(5, || harmonic::converged(m, &p, omega, 1e-9, 24).expect("the response exists"));
        let sys = PeriodicSystem::of(m, &p, &r);
        let (t_cheb, rho_c) = best(5, || {
            sys.multipliers(Discretisation::Chebyshev { nodes: 12 }).expect("multipliers").spectral_radius()
        });
        let (t_fd, rho_f) = best(5, || {
            sys.multipliers(Discretisation::FiniteDifference { stages: 50 }).expect("multipliers").spectral_radius()
        });
        let (t_sim, rho_s) = best(5, || {
            maglev::analysis::floquet::growth_by_simulation(m, &p, r.period(), &|s| r.at(s), 1e-6, 40)
                .expect("the perturbed motion stays bounded over 40 periods")
        });
        let show = |t: Duration, rho: f64| {
            format!(
                "{:.6} {}, {:>9.2?} ({:.1}x)",
                rho,
                if rho < 1.0 { "stable  " } else { "unstable" },
                t,
                t.as_secs_f64() / t_cheb.as_secs_f64()
            )
        };
        println!(
            "{tp:>8} {:>12.2?} {:>34} {:>34} {:>34}",
            t_ihb,
            show(t_cheb, rho_c),
            show(t_fd, rho_f),
            show(t_sim, rho_s)
        );
    }
    // a short delay: the history is stiff, RK4 needs steps far below the period's;
    // Radau IIA (Integrator::Auto picks it there) takes the smooth step
    use maglev::analysis::floquet::Integrator;
    println!("\nshort delays, Chebyshev 12 nodes: RK4 at its stable step against Radau IIA (what Auto picks)");
    for tp in [1e-4, 5e-4] {
        let p = m.info().params_with(&[("H", 25000.0), ("f", 10.0), ("t_p", tp)]).unwrap();
        let r = harmonic::converged(m, &p, omega, 1e-9, 24).expect("the response exists");
        let sys = PeriodicSystem::of(m, &p, &r);
        let d = Discretisation::Chebyshev { nodes: 12 };
        let (t_rk, a) = best(3, || sys.multipliers_by(d, Integrator::Rk4).expect("multipliers"));
        let (t_ra, b) = best(3, || sys.multipliers_by(d, Integrator::Radau).expect("multipliers"));
        let (t_auto, c) = best(3, || sys.multipliers(d).expect("multipliers"));
        println!(
            "  t_p = {tp:e} s: RK4 {t_rk:.2?} ({} steps), Radau {t_ra:.2?} ({} steps, {:.1}x), Auto {t_auto:.2?}; |mu|max {:.12} / {:.12} / {:.12}",
            a.steps,
            b.steps,
            t_rk.as_secs_f64() / t_ra.as_secs_f64(),
            a.spectral_radius(),
            b.spectral_radius(),
            c.spectral_radius()
        );
    }
    let p = m.info().params_with(&[("H", 25000.0), ("f", 10.0)]).unwrap();
    let (t_crit, c) = best(3, || {
        let req = maglev::api::critical::CriticalRequest { delay: "t_p".into(), ..Default::default() };
        req.run(m, &p).expect("critical delay")
    });
    println!(
        "\nforced critical t_p on [1e-4, 0.1], 40 samples: {t_crit:.2?} (the issue's table: 1.36 s), t_p = {:?} s",
        c.critical
    );
}

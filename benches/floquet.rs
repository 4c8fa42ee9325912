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
use maglev::analysis::ihb;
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
        let (t_ihb, r) = best(5, || ihb::converged(m, &p, omega, 1e-9, 24).expect("the response exists"));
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
}

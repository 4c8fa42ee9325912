//! Branches of periodic orbits and Hopf curves against the code they replace,
//! timed in one run, with the ratios printed:
//!
//! - 100 orbits of beam_mode (k_d = 100) and of delayed_pd (paper variant,
//!   constraints ignored) by `branch::from_hopf` (pseudo-arc-length, harmonics
//!   adapted), without and with Floquet multipliers, against
//!   `harmonic::branch` (the amplitude stepped in 100 equal increments to the same
//!   final amplitude, fixed harmonics, no multipliers), which is how orbits
//!   were continued before;
//! - a Hopf curve of about 200 points: beam_mode in (k_p, k_d) against the
//!   100 x 100 grid of Hu 2020 Fig. 2 (`region::stability_region`), and
//!   delayed_pd in (tau, k_p) against Wang 2007 Fig. 2a's 41 one-parameter
//!   scans of tau_c (`region::critical_delay_curve`).
//!
//! `cargo bench --bench branch`

use std::time::Instant;

use maglev::analysis::branch::{self, from_hopf};
use maglev::analysis::harmonic;
use maglev::analysis::hopf::{HopfPoint, Tracker};
use maglev::analysis::hopf_curve;
use maglev::analysis::region::{critical_delay_curve, linspace, stability_region};
use maglev::dynamics::model::Model;
use maglev::dynamics::models;
use maglev::dynamics::params::with;

fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..runs {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}

fn hopf(m: &dyn Model, p: &[f64], name: &str, lo: f64, hi: f64) -> HopfPoint {
    Tracker::new(m, p, name).unwrap().crossings(lo, hi, 40).unwrap().remove(0)
}

fn orbits(m: &'static dyn Model, p: &[f64], name: &str, range: (f64, f64), ignore: bool) {
    let h = hopf(m, p, name, range.0, range.1);
    let run = |nodes: usize| {
        let mut o = branch::Options::new(range);
        o.max_points = 100;
        o.nodes = nodes;
        o.ignore_constraints = ignore;
        from_hopf(m, &h, &o, |_| {}).unwrap()
    };
    let (t_plain, b) = best_of(3, || run(0));
    let (t_floq, _) = best_of(1, || run(24));
    let last = b.points.last().unwrap();
    let s = b.phase_state;
    let a_end = last.response.coefficients[s][1].hypot(last.response.coefficients[s][last.response.harmonics + 1]);
    let a0 = b.points[0].response.coefficients[s][1];
    let amps = linspace(a0, a_end, 100);
    let (t_old, old) = best_of(3, || harmonic::branch(m, &h, s, &amps, 7));
    let reached = match &old {
        Ok(v) => format!("all 100 orbits, last at {} = {:.6}", name, v.last().unwrap().param),
        Err(e) => format!("failed: {e}"),
    };
    println!(
        "{:<22} 100 orbits to {name} = {:.6} (N up to {}): arc-length {:>8.1} ms, with multipliers {:>8.1} ms; \
         amplitude stepping (harmonic::branch, N = 7) {:>8.1} ms ({reached}); ratio old/new {:.2}",
        m.info().full_name(),
        last.param,
        last.response.harmonics,
        1e3 * t_plain,
        1e3 * t_floq,
        1e3 * t_old,
        t_old / t_plain
    );
}

fn main() {
    let beam = models::find("beam_mode", None).unwrap();
    let bp = with(&beam.info().default_params(), beam.info().param("kd").unwrap(), 100.0);
    orbits(beam, &bp, "kp", (1000.0, 2500.0), false);
    let dpd = models::find("delayed_pd", Some("paper")).unwrap();
    orbits(dpd, &dpd.info().default_params(), "tau", (0.03, 0.06), true);

    // Hopf curves against grids
    let base = beam.info().default_params();
    let kd = beam.info().param("kd").unwrap();
    let h = hopf(beam, &bp, "kp", 1300.0, 2500.0);
    let mut o = hopf_curve::Options::new((1300.0, 2500.0));
    o.max_points = 100;
    let (t_curve, c) = best_of(5, || hopf_curve::from_hopf(beam, &h, kd, &o).unwrap());
    let (xs, ys) = (linspace(1300.0, 2500.0, 100), linspace(0.0, 400.0, 100));
    let (t_grid, _) = best_of(3, || stability_region(beam, &base, "kp", &xs, "kd", &ys).unwrap());
    println!(
        "beam_mode (kp, kd)     Hopf curve {} points {:>8.2} ms; 100 x 100 grid (Hu 2020 Fig. 2) {:>8.1} ms; ratio {:.1}",
        c.points.len(),
        1e3 * t_curve,
        1e3 * t_grid,
        t_grid / t_curve
    );
    let dbase = dpd.info().default_params();
    let kp = dpd.info().param("kp").unwrap();
    let h = hopf(dpd, &dbase, "tau", 0.001, 0.3);
    let mut o = hopf_curve::Options::new((0.001, 0.3));
    o.max_points = 100;
    let (t_curve, c) = best_of(3, || hopf_curve::from_hopf(dpd, &h, kp, &o).unwrap());
    let (t_scan, _) =
        best_of(1, || critical_delay_curve(dpd, &dbase, "kp", &linspace(1200.0, 4000.0, 41), "tau", 0.3).unwrap());
    println!(
        "delayed_pd (tau, kp)   Hopf curve {} points {:>8.2} ms; 41 scans of tau_c (Wang 2007 Fig. 2a) {:>8.1} ms; ratio {:.1}",
        c.points.len(),
        1e3 * t_curve,
        1e3 * t_scan,
        t_scan / t_curve
    );
}

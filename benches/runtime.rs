//! A model file loaded at run time (the generator's programs, interpreted)
//! against the compiled-in code of the same file: ns per rhs + Jacobian
//! evaluation, 10 s of simulation and one Hopf analysis, for `delayed_pd`
//! (Wang et al. 2007) and `beam_mode` (Hu et al. 2020), measured in one run
//! and printed as ratios (run-time speed / compiled speed; the goal is >= 0.5
//! for simulation and analysis).
//!
//! `cargo bench --bench runtime`

use std::hint::black_box;
use std::time::Instant;

use maglev::analysis::hopf::Tracker;
use maglev::dynamics::dde::{Options, Simulator};
use maglev::dynamics::model::{At, Model};
use maglev::dynamics::{models, runtime};

/// Seconds per call of `f`, the best of 5 runs of enough calls for ~0.2 s.
fn time<F: FnMut()>(mut f: F) -> f64 {
    f();
    let mut iters = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..iters {
            f();
        }
        if t.elapsed().as_secs_f64() > 0.2 {
            break;
        }
        iters *= 2;
    }
    (0..5)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..iters {
                f();
            }
            t.elapsed().as_secs_f64() / iters as f64
        })
        .fold(f64::INFINITY, f64::min)
}

struct Case {
    name: &'static str,
    param: &'static str,
    range: (f64, f64),
    set: Vec<(&'static str, f64)>,
    /// A disturbed start: state index and value.
    start: (usize, f64),
}

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let cases = [
        Case { name: "delayed_pd", param: "tau", range: (0.01, 0.2), set: vec![("tau", 0.045)], start: (0, 1e-3) },
        Case { name: "beam_mode", param: "kp", range: (1500.0, 1900.0), set: vec![("kd", 100.0)], start: (2, 0.0081) },
    ];
    println!("run-time model / compiled code, one run (ratio = compiled time / run-time time; >= 0.5 is the goal)");
    println!("{:<12} {:<22} {:>14} {:>14} {:>8}", "model", "work", "compiled", "run-time", "ratio");
    for c in cases {
        let compiled = models::find(c.name, None).unwrap();
        let loaded: &'static dyn Model = runtime::load(&dir.join(format!("{}.toml", c.name))).unwrap()[0];
        let info = compiled.info();
        let p = info.params_with(&c.set).unwrap();
        let pd = compiled.pd(&p);
        let x =
            maglev::dynamics::equilibrium::equilibrium_pd(compiled, &pd, &compiled.info().default_inputs(&p)).unwrap();
        let xd = compiled.constant_history(&x);
        let u = info.default_inputs(&p);
        let mut x0 = x.clone();
        x0[c.start.0] = c.start.1;
        let eval = |m: &dyn Model| {
            let mut dx = vec![0.0; x.len()];
            let mut jac = vec![0.0; info.jac_v_pattern.len()];
            time(|| {
                m.rhs(At { t: 0.0, x: black_box(&x), xd: &xd, u: &u, pd: &pd }, &mut dx);
                m.jac_v(At { t: 0.0, x: black_box(&x), xd: &xd, u: &u, pd: &pd }, &mut jac);
                black_box(&jac);
            })
        };
        let simulate = |m: &'static dyn Model| {
            time(|| {
                let mut sim = Simulator::new(m, &p, &x0, 0.0, Options::default()).unwrap();
                // a closing gap ends the run early; the same for both
                let _ = sim.advance(10.0);
                black_box(sim.time());
            })
        };
        let hopf = |m: &dyn Model| {
            time(|| {
                let t = Tracker::new(m, &p, c.param).unwrap();
                black_box(t.crossings(c.range.0, c.range.1, 40).unwrap());
            })
        };
        let rows = [
            ("rhs + Jacobian [ns]", eval(compiled) * 1e9, eval(loaded) * 1e9),
            ("10 s simulation [ms]", simulate(compiled) * 1e3, simulate(loaded) * 1e3),
            ("Hopf point + L1 [ms]", hopf(compiled) * 1e3, hopf(loaded) * 1e3),
        ];
        for (work, a, b) in rows {
            println!("{:<12} {:<22} {:>14.3} {:>14.3} {:>8.2}", c.name, work, a, b, a / b);
        }
    }
}

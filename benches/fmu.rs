//! Simulated seconds per wall second of every FMU through the raw C ABI at
//! the default tolerance, and the per-doStep overhead: 10 s in 1 ms
//! communication steps against the same 10 s in one doStep, in one run.
//!
//! Then the cost of the stability outputs at initialisation: the FMU's
//! instantiation and initialisation through the ABI (stability outputs
//! included) beside the library calls that compute those outputs
//! (`analysis::margin`), timed in the same process, and what the whole
//! initialisation costs in 1 ms communication steps.
//!
//! `cargo bench --bench fmu` (needs the workspace built: `cargo build --release --workspace`)

#[path = "../tests/support/fmi.rs"]
mod common;
#[allow(dead_code)]
#[path = "../tests/support/scratch.rs"]
mod scratch;

use std::time::Instant;

fn main() {
    let cases: [(&str, &[(&str, f64)]); 6] = [
        ("delayed_pd_paper", &[("za", 0.001)]),
        ("delayed_pd_physical", &[("za", 0.001)]),
        ("beam_mode", &[("delta", 0.0081)]),
        ("aero_lift_paper", &[]),
        ("aero_lift_full", &[]),
        ("cascade_pid", &[("kp", 2000.0), ("kd", 3000.0), ("z", 0.0101)]),
    ];
    println!("{:<22} {:>16} {:>16} {:>10}", "FMU", "1 ms steps [s/s]", "one step [s/s]", "overhead");
    // simulated seconds per wall second in 1 ms steps, per FMU
    let mut speed = std::collections::BTreeMap::new();
    for (id, sets) in cases {
        let fmu = common::Fmu::load(id);
        let run = |h: f64| -> f64 {
            let i = fmu.instantiate("bench");
            i.init(sets);
            let n = (10.0 / h).round() as usize;
            let t = Instant::now();
            for k in 0..n {
                let s = i.step(k as f64 * h, h);
                if s != common::OK {
                    panic!("{id}: step {k}: {}", i.log.last());
                }
            }
            10.0 / t.elapsed().as_secs_f64()
        };
        let fine = run(1e-3);
        let coarse = run(10.0);
        speed.insert(id, fine);
        println!("{id:<22} {fine:>16.1} {coarse:>16.1} {:>9.2}x", coarse / fine);
    }

    println!();
    println!("{:<22} {:>10} {:>16} {:>8} {:>14}", "FMU", "init [ms]", "stability [ms]", "share", "in 1 ms steps");
    for (id, sets) in cases {
        let fmu = common::Fmu::load(id);
        let best = |f: &mut dyn FnMut()| {
            (0..5)
                .map(|_| {
                    let t = Instant::now();
                    f();
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min)
        };
        let init = best(&mut || {
            let i = fmu.instantiate("bench");
            i.init(sets);
        });
        // the same outputs by the library calls the FMU makes
        let model = maglev::dynamics::models::ALL
            .iter()
            .copied()
            .find(|m| maglev::fmi::model_identifier(m.info()) == id)
            .expect("a built-in model");
        let info = model.info();
        let mut p = info.default_params();
        for (k, v) in sets.iter() {
            if let Some(j) = info.param_index(k) {
                p[j] = *v;
            }
        }
        let stability = best(&mut || {
            std::hint::black_box(maglev::analysis::margin::rightmost(model, &p));
            for d in info.delay_params() {
                std::hint::black_box(maglev::analysis::margin::delay_margin(model, &p, d));
            }
        });
        // one 1 ms communication step takes 1e-3 / speed s
        let steps = init / (1e-3 / speed[id]);
        println!(
            "{id:<22} {:>10.2} {:>16.2} {:>7.0}% {steps:>14.0}",
            init * 1e3,
            stability * 1e3,
            100.0 * stability / init
        );
    }
}

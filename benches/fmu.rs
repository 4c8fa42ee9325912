//! Simulated seconds per wall second of every FMU through the raw C ABI at
//! the default tolerance, and the per-doStep overhead: 10 s in 1 ms
//! communication steps against the same 10 s in one doStep, in one run.
//!
//! `cargo bench --bench fmu` (needs the workspace built: `cargo build --release --workspace`)

#[path = "../tests/support/fmi.rs"]
mod common;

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
        println!("{id:<22} {fine:>16.1} {coarse:>16.1} {:>9.2}x", coarse / fine);
    }
}

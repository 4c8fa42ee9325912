//! Part of `fmpy-checks/bench_dde.py`: the two scenarios through the raw C
//! ABI (1 ms communication steps, default tolerance) with wall time and the
//! error against a reference by another method (fixed-step RK4, h = 1e-5 s).
//! Prints one line per scenario: `name,seconds,max_error`.

#[path = "../tests/support/fmi.rs"]
mod common;
#[allow(dead_code)]
#[path = "../tests/support/scratch.rs"]
mod scratch;

use std::time::Instant;

use maglev::dynamics::dde::{Options, Simulator};

fn main() {
    type Settings<'a> = &'a [(&'a str, f64)];
    let scenarios: [(&str, &str, Settings, &str); 2] = [
        ("wang2007", "delayed_pd_paper", &[("tau", 0.045), ("za", 0.001)], "za"),
        ("wu2021", "aero_lift_paper", &[("H", 25000.0), ("f", 10.0), ("t_p", 0.005)], "s"),
    ];
    for (name, id, sets, var) in scenarios {
        let (model, variant) = id
            .split_once('_')
            .map(|(a, b)| if a == "delayed" { ("delayed_pd", &b[3..]) } else { ("aero_lift", &b[5..]) })
            .unwrap();
        let m = maglev::dynamics::models::find(model, Some(variant)).unwrap();
        let mut p = m.info().default_params();
        let mut x0 = maglev::dynamics::equilibrium::equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
        for (k, v) in sets.iter() {
            if let Some(i) = m.info().param_index(k) {
                p[i] = *v;
            } else {
                x0[m.info().state_index(k).unwrap()] = *v;
            }
        }
        let idx = m.info().state_index(var).unwrap();
        // another method as the reference: fixed-step RK4 with h = 1e-5 s
        let mut reference = Simulator::new(
            m,
            &p,
            &x0,
            0.0,
            Options { method: maglev::dynamics::dde::Method::Rk4 { step: 1e-5 }, ..Options::default() },
        )
        .unwrap();
        let refs: Vec<f64> = (1..=10000)
            .map(|k| {
                reference.advance(k as f64 * 1e-3).unwrap();
                reference.state()[idx]
            })
            .collect();
        let fmu = common::Fmu::load(id);
        let inst = fmu.instantiate("bench");
        inst.init(sets);
        let t = Instant::now();
        let (traj, status) = inst.run(0.0, 10.0, 1e-3, var);
        let secs = t.elapsed().as_secs_f64();
        assert_eq!(status, common::OK);
        let err = traj.iter().zip(&refs).fold(0.0f64, |e, (a, b)| e.max((a.1 - b).abs()));
        println!("{name},{secs},{err}");
    }
}

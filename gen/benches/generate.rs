//! Generation time against model size: a chain of N states
//! (`der(x_i) = x_{i+1} - k x_i + c x_{i-1}^2`, one delay on the first),
//! from 10 to 2000 states, timed per phase in one run (resolve, derivatives
//! and tape, Rust emission with formatting); the last column is the emission
//! time over the previous size's with the size ratio beside it (equal = linear).
//!
//! `cargo bench -p maglev-gen --bench generate`

use std::time::Instant;

fn chain(n: usize) -> String {
    let mut s = String::from(
        "[model]\nname = \"chain\"\ndescription = \"a chain of states\"\nsource = \"benchmark\"\n\n[[parameter]]\nname = \"k\"\nvalue = 2.0\nunit = \"1/s\"\n\n[[parameter]]\nname = \"c\"\nvalue = 0.1\nunit = \"1/(m s)\"\n\n[[delay]]\nname = \"tau\"\nvalue = 0.01\nunit = \"s\"\n\n",
    );
    for i in 0..n {
        s.push_str(&format!("[[state]]\nname = \"x{i}\"\nunit = \"m\"\n\n"));
    }
    s.push_str("[dynamics]\nequations = [\n");
    for i in 0..n {
        let next = if i + 1 < n { format!("x{}", i + 1) } else { "0".into() };
        let prev = if i == 0 { "x0(t - tau)".to_string() } else { format!("x{}", i - 1) };
        s.push_str(&format!("  \"der(x{i}) = {next} - k*x{i} + c*{prev}^2\",\n"));
    }
    s.push_str("]\n\n[equilibrium]\nvalues = { ");
    s.push_str(&(0..n).map(|i| format!("x{i} = \"0\"")).collect::<Vec<_>>().join(", "));
    s.push_str(" }\n");
    s
}

fn main() {
    println!("{:>6} {:>12} {:>12} {:>12} {:>14}", "states", "resolve [s]", "tape [s]", "emit [s]", "time / size x");
    let mut last: Option<(usize, f64)> = None;
    for n in [10, 20, 50, 100, 250, 500, 1000, 2000] {
        let text = chain(n);
        let t = Instant::now();
        let r = maglev_gen::spec::resolve_str("chain.toml", &text).unwrap();
        let resolve = t.elapsed().as_secs_f64();
        drop(r);
        let t = Instant::now();
        let tapes = maglev_gen::tape::tape_models("chain.toml", "chain.toml", &text).unwrap();
        let tape = t.elapsed().as_secs_f64();
        drop(tapes);
        let t = Instant::now();
        let g = maglev_gen::generate_str("chain.toml", &text).unwrap();
        let emit = t.elapsed().as_secs_f64();
        drop(g);
        let ratio = last.map(|(m, l)| format!("{:.2} / {:.1}", emit / l, n as f64 / m as f64)).unwrap_or_default();
        println!("{n:>6} {resolve:>12.4} {tape:>12.4} {emit:>12.4} {ratio:>14}");
        last = Some((n, emit));
    }
}

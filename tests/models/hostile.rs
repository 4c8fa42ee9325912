//! A red-team fuzz of model files: hostile numbers, names, units, strings
//! and expressions in every field of a model that uses every section,
//! through every stage a user's file meets (the generator, the run-time
//! loader, the equilibrium, a short simulation, the FMU's
//! modelDescription.xml read back by fmi-schema). Each case must either
//! work or be refused with one located message (`m.toml:LINE:COL: error:`
//! from the file stages, a typed error after): no panic, no invalid XML,
//! no NaN passed on as a result. Bounded: CASES cases (MAGLEV_FUZZ_CASES
//! raises it) within a few seconds; the seed is MAGLEV_FUZZ_SEED or fixed.

use maglev::dynamics::dde::{Options, Simulator};
use maglev::dynamics::equilibrium::equilibrium;
use maglev::dynamics::model::Model;
use maglev::dynamics::runtime;
use rand::{Rng, SeedableRng};

const CASES: usize = 3000;

/// Every section, each hostile slot a `{{name}}` placeholder.
const TEMPLATE: &str = r#"[model]
name = "{{model}}"
description = "{{text}}"
source = "{{text}}"

[[parameter]]
name = "{{p}}"
value = {{number}}
unit = "{{unit}}"
min = {{number}}
max = {{number}}

[[parameter]]
name = "c"
value = {{number}}
unit = "1/s"
tunable = true

[[delay]]
name = "tau"
value = {{number}}
unit = "s"

[[derived]]
name = "{{d}}"
expr = "{{expr}}"
unit = "{{unit}}"

[[state]]
name = "q"
unit = "{{unit}}"

[[state]]
name = "v"
unit = "m/s"

[[input]]
name = "u"
unit = "m"
default = {{number}}

[[output]]
name = "{{o}}"
expr = "{{expr}}"
unit = "{{unit}}"

[[constraint]]
name = "bounded"
expr = "{{expr}}"
message = "{{text}}"

[dynamics]
equations = ["der(q) = v", "der(v) = -{{p}}*q(t - tau) - c*v + {{expr}}"]

[equilibrium]
values = { q = "{{expr}}", v = "0" }
newton = true

[[variant]]
name = "{{variant}}"
description = "{{text}}"
parameters = { c = {{number}} }
"#;

const NUMBERS: &[&str] = &[
    "1.0",
    "0.5",
    "0",
    "-0.0",
    "-1",
    "1e308",
    "-1e308",
    "5e-324",
    "1e-300",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "-9223372036854775808",
    "1.7976931348623157e308",
    "2.5",
    "1e3",
    "0x10",
    "1_000",
];
const NAMES: &[&str] = &[
    "k", "x", "t", "der", "tau", "q", "v", "u", "c", "sqrt", "exp", "pi", "e", "", "_", "a_", "__x", "1a", "a-b",
    "a b", "ä", "λ", "if", "self", "fn", "Self", "crate", "super", "type", "r#x", "a__b", "K", "KP", "x1", "u0", "p_",
    "mod",
];
const UNITS: &[&str] = &[
    "m",
    "",
    "1",
    "m/s2",
    "V s/m",
    "1/(s m)",
    "m^99",
    "m^100",
    "m^-99",
    "furlong",
    "kg m2/(s3 A)",
    "m/",
    "/",
    "((m))",
    "m^2147483647 m",
    "\\u0000",
    "\\u001b[31m",
    "\\\"",
    "<&>",
    "]]>",
    "m\\nm",
];
const TEXTS: &[&str] = &[
    "",
    "a magnet",
    "\\u0000",
    "\\u0007",
    "tab\\there",
    "line\\nbreak",
    "<tag attr=\\\"x\\\">&amp;</tag>",
    "]]>",
    "\\u2028\\u2029",
    "\\u0085",
    "\\ud7ff",
    "\\uffff",
    "\\U0010FFFF",
    "é",
    "--",
    "*/",
    "/*",
    "\\\\",
    "{{}}",
];
const EXPRS: &[&str] = &[
    "1",
    "0",
    "k",
    "q",
    "v",
    "u",
    "q(t - tau)",
    "1/0",
    "0/0",
    "1/(k - k)",
    "sqrt(-1)",
    "ln(0)",
    "exp(1000)",
    "10^400",
    "10^-400",
    "k^k^k^k",
    "q^0.5",
    "(-1)^0.5",
    "abs(q)",
    "x",
    "t",
    "der(q)",
    "q(t - 1)",
    "q(t - tau - tau)",
    "sin(",
    ")",
    "",
    "1 +",
    "* 2",
    "1e999",
    "--1",
    "- - - 1",
    "pow(q)",
    "pow(q, 2, 3)",
    "sqrt(q, q)",
    "c/u",
    "q/v",
    "1e308*1e308",
    "tau",
    "atan(1e308)",
    "tanh(1e308)",
    "cosh(710)",
    "sign(q)",
    "u(t - tau)",
];

fn pick<'a>(rng: &mut impl Rng, pool: &[&'a str]) -> &'a str {
    pool[rng.random_range(0..pool.len())]
}

/// The template with every slot filled: most from the benign first
/// entries, one or a few from anywhere in the pools.
fn case(rng: &mut impl Rng) -> String {
    let hostile = rng.random_range(1..4);
    let mut text = TEMPLATE.to_string();
    let mut slots = 0;
    while let Some(at) = text.find("{{") {
        let Some(end) = text[at..].find("}}").map(|e| at + e + 2) else { break };
        let slot = &text[at + 2..end - 2];
        let wild = rng.random_range(0..12) < hostile;
        let benign = |pool: &[&'static str], k: usize| pool[k.min(pool.len() - 1)];
        let value = match slot {
            "number" if wild => pick(rng, NUMBERS).to_string(),
            "number" => benign(NUMBERS, rng.random_range(0..2)).to_string(),
            "unit" if wild => pick(rng, UNITS).to_string(),
            "unit" => "m".to_string(),
            "text" if wild => pick(rng, TEXTS).to_string(),
            "text" => "a magnet".to_string(),
            "expr" if wild => pick(rng, EXPRS).to_string(),
            "expr" => benign(EXPRS, rng.random_range(0..3)).to_string(),
            "model" if wild => pick(rng, NAMES).to_string(),
            "model" => "fuzz".to_string(),
            "variant" if wild => pick(rng, NAMES).to_string(),
            "variant" => "other".to_string(),
            // the parameter, the derived constant and the output may collide with each other
            "p" | "d" | "o" if wild => pick(rng, NAMES).to_string(),
            "p" => "k".to_string(),
            "d" => "w".to_string(),
            "o" => "y".to_string(),
            other => other.to_string(),
        };
        text.replace_range(at..end, &value);
        slots += 1;
        assert!(slots < 200, "template setup");
    }
    text
}

/// The stages a user's file meets; `Err` is a refusal (its message
/// checked here), a panic is the failure the fuzz looks for.
fn stages(text: &str) -> Result<(), String> {
    let located = |e: String| {
        let ok = e.starts_with("m.toml:") && e.contains(": error: ") && e.lines().count() == 1;
        assert!(ok, "a file error is one located line: {e:?}");
        e
    };
    maglev_gen::generate_str("m.toml", text).map_err(|e| located(e.to_string()))?;
    let models = runtime::load_str("m.toml", "m.toml", text).map_err(|e| located(e.to_string()))?;
    for m in models {
        let info = m.info();
        let p = info.default_params();
        let xml = maglev::fmi::description::model_description(m, maglev::fmi::Version::Fmi2);
        if let Ok(xml) = &xml {
            let md: Result<fmi_schema::fmi2::Fmi2ModelDescription, _> = fmi_schema::deserialize(xml);
            assert!(md.is_ok(), "modelDescription.xml does not read back: {:?}\n{xml}", md.err());
            assert!(!xml.chars().any(|c| c.is_control() && c != '\n' && c != '\t' && c != '\r'), "{xml}");
        }
        let x0 = match equilibrium(m, &p, &info.default_inputs(&p)) {
            Ok(x) => x,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                continue;
            }
        };
        assert!(x0.iter().all(|v| v.is_finite()), "an equilibrium with {x0:?}");
        if let Ok(mut sim) = Simulator::new(m, &p, &x0, 0.0, Options::default()) {
            if sim.advance(0.05).is_ok() {
                assert!(sim.state().iter().all(|v| v.is_finite()), "a run that ended with {:?}", sim.state());
            }
        }
    }
    Ok(())
}

#[test]
fn hostile_model_files_work_or_are_refused_with_one_located_line() {
    let seed = std::env::var("MAGLEV_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(24);
    let cases = std::env::var("MAGLEV_FUZZ_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(CASES);
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let (mut worked, mut refused) = (0, 0);
    for k in 0..cases {
        let text = case(&mut rng);
        let r = std::panic::catch_unwind(|| stages(&text));
        match r {
            Ok(Ok(())) => worked += 1,
            Ok(Err(_)) => refused += 1,
            Err(e) => {
                let why = e.downcast_ref::<String>().cloned().or(e.downcast_ref::<&str>().map(|s| s.to_string()));
                panic!("case {k} (seed {seed}) panicked: {why:?}\n--- m.toml ---\n{text}");
            }
        }
    }
    eprintln!("{cases} hostile model files: {worked} worked, {refused} refused with a located line");
    assert!(worked > cases / 20 && refused > cases / 4, "the fuzz exercises both: {worked} worked, {refused} refused");
}

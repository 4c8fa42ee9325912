//! Declared ranges of parameters and delays, over a grid of values of
//! `min`, `max`, `value` (NaN and infinities among them) and `tunable`: a
//! file is accepted exactly when the range is a range that holds the value
//! (a delay at least 0, a tunable delay with a finite `max`), and every
//! refusal is located on the line of the offending key.

use maglev_gen::generate_str;

const VALUES: [f64; 9] = [f64::NAN, f64::NEG_INFINITY, -1.0, -0.0, 0.0, 0.1, 2.0, 1e300, f64::INFINITY];

fn toml_number(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v == f64::INFINITY {
        "inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{v:?}")
    }
}

/// The oscillator with one declaration under test: `table` is `parameter` or `delay`.
fn model(table: &str, value: f64, min: Option<f64>, max: Option<f64>, tunable: bool) -> String {
    let mut decl = format!("[[{table}]]\nname = \"a\"\nvalue = {}\nunit = \"s\"\n", toml_number(value));
    if let Some(m) = min {
        decl += &format!("min = {}\n", toml_number(m));
    }
    if let Some(m) = max {
        decl += &format!("max = {}\n", toml_number(m));
    }
    if tunable {
        decl += "tunable = true\n";
    }
    format!(
        "[model]\nname = \"osc\"\ndescription = \"d\"\nsource = \"s\"\n\n\
         [[delay]]\nname = \"tau\"\nvalue = 0.1\nunit = \"s\"\n\n{decl}\n\
         [[state]]\nname = \"q\"\nunit = \"m\"\n\n\
         [dynamics]\nequations = [\"der(q) = -a*q(t - tau)\"]\n"
    )
}

/// What the declaration should be, by the rule in the module docs.
fn admissible(delay: bool, value: f64, min: Option<f64>, max: Option<f64>, tunable: bool) -> bool {
    let (lo, hi) = (min.unwrap_or(f64::NEG_INFINITY), max.unwrap_or(f64::INFINITY));
    let lo = if delay { lo.max(0.0) } else { lo };
    value.is_finite()
        && !min.is_some_and(f64::is_nan)
        && !max.is_some_and(f64::is_nan)
        && min.zip(max).is_none_or(|(a, b)| a <= b)
        && lo <= value
        && value <= hi
        && !(delay && tunable && !hi.is_finite())
}

#[test]
fn a_declared_range_is_accepted_exactly_when_it_holds_its_value() {
    let bounds: Vec<Option<f64>> = std::iter::once(None).chain(VALUES.iter().copied().map(Some)).collect();
    let (mut accepted, mut refused) = (0, 0);
    for table in ["parameter", "delay"] {
        for &value in &VALUES {
            for &min in &bounds {
                for &max in &bounds {
                    for tunable in [false, true] {
                        let text = model(table, value, min, max, tunable);
                        let expect = admissible(table == "delay", value, min, max, tunable);
                        let what = format!("[[{table}]] value {value} min {min:?} max {max:?} tunable {tunable}");
                        match generate_str("r.toml", &text) {
                            Ok(_) => {
                                assert!(expect, "{what}: accepted");
                                accepted += 1;
                            }
                            Err(e) => {
                                assert!(!expect, "{what}: refused: {e}");
                                // on the declaration's lines (11..=16), never elsewhere
                                assert!((11..=16).contains(&e.line), "{what}: {e}");
                                let m = e.to_string();
                                assert!(m.contains("parameter a") || m.contains("not finite"), "{what}: {m}");
                                refused += 1;
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(accepted > 100 && refused > 500, "accepted {accepted}, refused {refused}");
}

/// An input's default: a number, or the name of a parameter (not a delay),
/// whose value it takes; anything else is located on its line.
#[test]
fn an_inputs_default_is_a_number_or_a_parameter() {
    let with = |default: &str| {
        format!(
            "[model]\nname = \"osc\"\ndescription = \"d\"\nsource = \"s\"\n\n\
             [[parameter]]\nname = \"F0\"\nvalue = 2.5\nunit = \"N\"\n\n\
             [[delay]]\nname = \"tau\"\nvalue = 0.1\nunit = \"s\"\n\n\
             [[input]]\nname = \"F\"\nunit = \"N\"\ndefault = {default}\n\n\
             [[state]]\nname = \"q\"\nunit = \"m\"\n\n\
             [dynamics]\nequations = [\"der(q) = -q(t - tau) + F - F0\"]\n\n\
             [equilibrium]\nvalues = {{ q = \"F - F0\" }}\n"
        )
    };
    for ok in ["0.0", "-3", "\"F0\""] {
        let g = generate_str("i.toml", &with(ok)).unwrap_or_else(|e| panic!("{ok}: {e}"));
        assert!(g.code.contains("default_param"), "{ok}");
    }
    assert!(generate_str("i.toml", &with("\"F0\"")).unwrap().code.contains("default_param: Some(0)"));
    for bad in ["\"tau\"", "\"G\"", "\"q\"", "nan", "inf"] {
        let e = generate_str("i.toml", &with(bad)).expect_err(bad);
        assert_eq!(e.line, 19, "{bad}: {e}");
    }
}

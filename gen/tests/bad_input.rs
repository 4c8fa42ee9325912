//! Malformed model files: each error names the file, line and column and
//! says what is wrong; none panics.

use maglev_gen::{generate_str, ErrorKind};

/// A valid model to break in one place at a time.
const GOOD: &str = r#"[model]
name = "osc"
description = "delayed oscillator"
source = "test"

[[parameter]]
name = "k"
value = 4.0
unit = "1/s2"

[[delay]]
name = "tau"
value = 0.1
unit = "s"

[[derived]]
name = "w"
expr = "sqrt(k)"

[[state]]
name = "q"
unit = "m"

[[state]]
name = "v"
unit = "m/s"

[dynamics]
equations = [
  "der(q) = v",
  "der(v) = -w^2*q(t - tau)",
]
"#;

fn with(from: &str, to: &str) -> String {
    assert!(GOOD.contains(from), "test setup: {from:?} not in the model");
    GOOD.replacen(from, to, 1)
}

struct Case {
    what: &'static str,
    text: String,
    line: usize,
    col: usize,
    message: &'static str,
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            what: "syntax error",
            text: with("-w^2*q(t - tau)", "-w^2*/q(t - tau)"),
            line: 31,
            col: 18,
            message: "syntax error: expected a number, a name or `(`, found `/`",
        },
        Case {
            what: "unknown symbol",
            text: with("-w^2*q(t - tau)", "-omega^2*q(t - tau)"),
            line: 31,
            col: 14,
            message: "unknown symbol `omega`",
        },
        Case {
            what: "state without equation",
            text: with("  \"der(q) = v\",\n", ""),
            line: 21,
            col: 8,
            message: "state `q` has no equation `der(q) = ...`",
        },
        Case {
            what: "duplicate name",
            text: with("name = \"v\"", "name = \"k\""),
            line: 25,
            col: 8,
            message: "duplicate name `k` (first declared at line 7)",
        },
        Case {
            what: "delay of a non-state",
            text: with("q(t - tau)", "k(t - tau)"),
            line: 31,
            col: 18,
            message: "`k` is not a state: only states can be delayed",
        },
        Case {
            what: "delay that is not a declared delay",
            text: with("q(t - tau)", "q(t - k)"),
            line: 31,
            col: 24,
            message: "`k` is not a declared delay",
        },
        Case {
            what: "a delay with a constant",
            text: with("q(t - tau)", "q(t - tau - 0.01)"),
            line: 31,
            col: 20,
            message: "without a constant",
        },
        Case {
            what: "a delay whose terms cancel",
            text: with("q(t - tau)", "q(t - 2*tau + tau + tau)"),
            line: 31,
            col: 20,
            message: "a positive combination of declared delays",
        },
        Case {
            what: "a delay with a parameter as its factor",
            text: with("q(t - tau)", "q(t - k*tau)"),
            line: 31,
            col: 24,
            message: "`k` is not a declared delay",
        },
        Case {
            what: "a delay that is not linear",
            text: with("q(t - tau)", "q(t - tau*tau)"),
            line: 31,
            col: 24,
            message: "a positive combination of declared delays",
        },
        Case {
            what: "a delay into the future",
            text: with("q(t - tau)", "q(t - tau + 2*tau)"),
            line: 31,
            col: 20,
            message: "the delay `tau` enters with the factor -1; every factor must be positive",
        },
        Case {
            what: "non-finite literal in an expression",
            text: with("-w^2*q(t - tau)", "-1e400*q(t - tau)"),
            line: 31,
            col: 14,
            message: "syntax error: the number `1e400` is not finite",
        },
        Case {
            what: "NaN parameter value",
            text: with("value = 4.0", "value = nan"),
            line: 8,
            col: 9,
            message: "parameter k = NaN is not finite",
        },
        Case {
            what: "NaN in a variant's parameters",
            text: GOOD.to_string() + "\n[[variant]]\nname = \"x\"\nparameters = { k = nan }\n",
            line: 36,
            col: 16,
            message: "parameter k = NaN is not finite",
        },
        Case {
            what: "duplicate variant name",
            text: GOOD.to_string() + "\n[[variant]]\nname = \"x\"\n\n[[variant]]\nname = \"x\"\n",
            line: 38,
            col: 8,
            message: "duplicate name `x` (first declared at line 35)",
        },
        Case {
            what: "non-numeric value",
            text: with("value = 4.0", "value = \"four\""),
            line: 8,
            col: 9,
            message: "invalid type: string \"four\", expected f64",
        },
        Case {
            what: "cyclic derived constants",
            text: with("expr = \"sqrt(k)\"", "expr = \"sqrt(k*z)\"\n\n[[derived]]\nname = \"z\"\nexpr = \"w + 1\""),
            line: 17,
            col: 8,
            message: "derived constants depend on each other in a cycle: w -> z -> w",
        },
        Case {
            what: "constant division by zero",
            text: with("-w^2*q(t - tau)", "-w^2*q(t - tau)/(2 - 2)"),
            line: 31,
            col: 30,
            message: "division by zero",
        },
        Case {
            what: "unknown function",
            text: with("sqrt(k)", "cbrt(k)"),
            line: 18,
            col: 9,
            message: "unknown function `cbrt`",
        },
        Case {
            what: "wrong arity",
            text: with("sqrt(k)", "sqrt(k, 2)"),
            line: 18,
            col: 9,
            message: "function `sqrt` takes 1 argument(s), got 2",
        },
        Case { what: "empty file", text: String::new(), line: 1, col: 1, message: "the model file is empty" },
        Case {
            what: "equation of a non-state",
            text: with("der(q) = v", "der(k) = v"),
            line: 30,
            col: 8,
            message: "`der(k)` names something that is not a state",
        },
        Case {
            what: "malformed equation",
            text: with("der(q) = v", "dq = v"),
            line: 30,
            col: 4,
            message: "equation must read `der(state) = expression`",
        },
        Case {
            what: "unclosed parenthesis",
            text: with("sqrt(k)", "sqrt(k"),
            line: 18,
            col: 15,
            message: "expected `)`, found end of expression",
        },
        Case {
            what: "state in a derived constant",
            text: with("sqrt(k)", "sqrt(k*q)"),
            line: 18,
            col: 16,
            message: "a derived constant may use parameters and other derived constants only, not `q`",
        },
        Case {
            what: "unknown table",
            text: with("[dynamics]", "[dynamic]"),
            line: 28,
            col: 2,
            message: "unknown field `dynamic`",
        },
        Case {
            what: "duplicate equation",
            text: with("  \"der(v) = -w^2*q(t - tau)\",\n", "  \"der(v) = -w^2*q(t - tau)\",\n  \"der(q) = 0\",\n"),
            line: 32,
            col: 8,
            message: "duplicate name `der(q)`",
        },
    ]
}

#[test]
fn the_good_model_generates() {
    let g = generate_str("osc.toml", GOOD).expect("the base model is valid");
    assert!(g.code.contains("pub struct Osc"));
}

#[test]
fn every_malformed_file_gets_a_located_message() {
    let all = cases();
    assert!(all.len() >= 12);
    for c in all {
        let res = std::panic::catch_unwind(|| generate_str("bad.toml", &c.text));
        let res = res.unwrap_or_else(|_| panic!("{}: the generator panicked", c.what));
        let e = match res {
            Ok(_) => panic!("{}: accepted", c.what),
            Err(e) => e,
        };
        let shown = e.to_string();
        assert_eq!(e.file, "bad.toml", "{}", c.what);
        assert!(shown.contains(c.message), "{}: message {shown:?} lacks {:?}", c.what, c.message);
        assert_eq!((e.line, e.col), (c.line, c.col), "{}: {shown}", c.what);
        assert!(shown.starts_with(&format!("bad.toml:{}:{}: error: ", c.line, c.col)), "{shown}");
        assert!(!matches!(e.kind, ErrorKind::Io(_)));
    }
}

/// A constant expression that is not finite is refused with the operation
/// and its operands, whatever the operation: an overflow is not called a
/// division by zero (`10^400` once was), a pole is named as one, and a
/// value outside a function's domain is undefined. Over many operands of
/// each class, at the column of the offending operation.
#[test]
fn non_finite_constants_name_the_operation_that_made_them() {
    let mut cases: Vec<(String, String)> = Vec::new();
    // f64 overflows past 1.797e308: 10^309.., exp(710)..
    for k in (309..=400).step_by(7) {
        cases.push((format!("10^{k}"), format!("10 ^ {k} overflows")));
        cases.push((format!("pow(10, {k})"), format!("pow(10, {k}) overflows")));
    }
    for x in (711..=800).step_by(9) {
        cases.push((format!("exp({x})"), format!("exp({x}) overflows")));
        cases.push((format!("cosh({x})"), format!("cosh({x}) overflows")));
    }
    for m in [2.0, 5.0, 9.9] {
        cases.push((format!("{m}e307*100"), "* 100 overflows".into()));
        cases.push((format!("-{m}e307*100"), "overflows".into()));
    }
    cases.push(("ln(0)".into(), "ln(0) is infinite (a pole at 0)".into()));
    cases.push(("pow(0, -1)".into(), "pow(0, -1) is infinite (a pole at 0)".into()));
    cases.push(("0^(-2)".into(), "0 ^ (-2) is infinite (a pole at 0)".into()));
    for x in [1.0, 0.5, 3.0, 1e10] {
        cases.push((format!("ln(-{x})"), "is undefined (outside the operation's domain)".into()));
        cases.push((format!("sqrt(-{x})"), "is undefined".into()));
        cases.push((format!("(-{x})^0.5"), "^ 0.5 is undefined".into()));
    }
    for e in ["1/0", "k/0", "1/(2 - 2)", "0/0"] {
        cases.push((e.into(), "division by zero".into()));
    }
    for (expr, expected) in &cases {
        let text = with("expr = \"sqrt(k)\"", &format!("expr = \"{expr}\""));
        let e = generate_str("m.toml", &text).expect_err(expr);
        let shown = e.to_string();
        assert!(shown.starts_with("m.toml:18:"), "{expr}: {shown}");
        assert!(shown.contains(expected.as_str()), "{expr}: expected {expected:?} in {shown}");
        if !expr.contains('/') {
            assert!(!shown.contains("division"), "{expr}: {shown}");
        }
    }
    assert!(cases.len() > 60);
}

/// Control characters (C0 but tab, line feed and carriage return; DEL; C1),
/// written as TOML escapes in every kind of string of the file, are refused
/// at the string, naming the character; tab and line feed are text.
#[test]
fn control_characters_in_any_string_are_refused_where_they_are() {
    // (the string in GOOD, its line, its column)
    let fields = [
        ("\"osc\"", 2, 8),
        ("\"delayed oscillator\"", 3, 15),
        ("\"test\"", 4, 10),
        ("\"1/s2\"", 9, 8),
        ("\"sqrt(k)\"", 18, 8),
        ("\"m/s\"", 26, 8),
        ("\"der(q) = v\"", 30, 3),
    ];
    let controls: Vec<u32> = (0..0x20).filter(|c| ![9, 10, 13].contains(c)).chain(0x7f..0xa0).collect();
    let mut refused = 0;
    for (field, line, col) in fields {
        for &c in &controls {
            let inner = &field[1..field.len() - 1];
            let text = with(field, &format!("\"{inner}\\u{c:04X}\""));
            let e = generate_str("m.toml", &text).expect_err(&format!("{field} with U+{c:04X}"));
            assert_eq!((e.line, e.col), (line, col), "{field} U+{c:04X}: {e}");
            assert!(e.to_string().contains(&format!("control character U+{c:04X}")), "{e}");
            refused += 1;
        }
    }
    assert_eq!(refused, 7 * (29 + 33));
    // a description may hold tabs and line breaks
    let text = with("\"delayed oscillator\"", "\"delayed\\toscillator\\nof order 2\"");
    if let Err(e) = generate_str("m.toml", &text) {
        panic!("{e}");
    }
}

/// A unit's exponents have at most two digits: `m^2147483647 m` once
/// wrapped to -2147483648 in the FMU's unit definitions.
#[test]
fn unit_exponents_beyond_two_digits_are_refused() {
    for unit in ["m^100", "m^2147483647 m", "m^-2147483648", "s^99999999999999999999", "kg m123", "1/(s m^100)"] {
        let text = with("unit = \"m/s\"", &format!("unit = \"{unit}\""));
        let e = generate_str("m.toml", &text).expect_err(unit);
        assert_eq!((e.line, e.col), (26, 8), "{unit}: {e}");
        assert!(e.to_string().contains("has more than two digits"), "{unit}: {e}");
    }
    for unit in ["m^99", "m^-12 s2", "1/(s m)", "V s2/m"] {
        assert!(generate_str("m.toml", &with("unit = \"m/s\"", &format!("unit = \"{unit}\""))).is_ok(), "{unit}");
    }
}

//! An equilibrium that is not one is refused, with its residual, by every
//! command that would use it: a closed form off by `e` (a parameter of the
//! file, so one file serves every size of error) is accepted exactly when
//! its residual relative to the terms of its equation is at rounding level
//! (at most 1e-9), and a Newton solve that cannot converge (`q' = 1 + q^2`
//! has no equilibrium) is refused the same way.

use std::path::Path;

use crate::support::run;

/// `q'' = -k (q(t - tau) - a) - c q'`, k = 4, a = 1: the equilibrium is q = a;
/// the file gives it as `a + e`. Its residual relative to the terms of the
/// `v` equation (|k q(t - tau)| + |k a|) is 4|e| / (4|1 + e| + 4).
const OFF: &str = r#"[model]
name = "off"
description = "a delayed oscillator about q = a, with a closed form off by e"
source = "test"

[[parameter]]
name = "k"
value = 4.0
unit = "1/s2"

[[parameter]]
name = "c"
value = 0.5
unit = "1/s"

[[parameter]]
name = "a"
value = 1.0
unit = "m"

[[parameter]]
name = "e"
value = 0.0
unit = "m"

[[delay]]
name = "tau"
value = 0.1
unit = "s"

[[state]]
name = "q"
unit = "m"

[[state]]
name = "v"
unit = "m/s"

[dynamics]
equations = ["der(q) = v", "der(v) = -k*q(t - tau) + k*a - c*v"]

[equilibrium]
values = { q = "a + e", v = "0" }
"#;

fn relative_residual(e: f64) -> f64 {
    4.0 * e.abs() / (4.0 * (1.0 + e).abs() + 4.0)
}

fn maglev(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    run::maglev_in(cwd, args)
}

#[test]
fn a_closed_form_that_is_not_an_equilibrium_is_refused_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    std::fs::write(cwd.join("off.toml"), OFF).unwrap();
    let mut refused = 0;
    for e in [1e-14, -3e-12, 1e-10, 1e-8, -1e-6, 1e-3, 0.5, 4.0, -3.0, 1e10] {
        let set = format!("e={e}");
        let expect_refused = relative_residual(e) > 1e-9;
        let commands: [Vec<&str>; 3] = [
            vec!["simulate", "off.toml", "--set", &set, "--stop", "0.5"],
            vec!["analyze", "stability", "off.toml", "--set", &set],
            vec!["analyze", "critical-delay", "off.toml", "--delay", "tau", "--set", &set],
        ];
        for args in &commands {
            let (ok, out, err) = maglev(cwd, args);
            if expect_refused {
                assert!(!ok, "e = {e}: {args:?} answered: {out}");
                assert!(
                    err.contains("is not an equilibrium") && err.contains("the equation of `v` has residual"),
                    "e = {e}: {args:?}: {err}"
                );
                let shown: f64 = err.split("has residual ").nth(1).unwrap().split(' ').next().unwrap().parse().unwrap();
                let r = relative_residual(e);
                assert!((shown - r).abs() <= 1e-3 * r, "e = {e}: residual shown {shown}, by hand {r}");
                refused += 1;
            } else {
                assert!(ok, "e = {e}: {args:?}: {err}");
            }
        }
    }
    assert_eq!(refused, 3 * 7);
    // the FMU and the SSP-free builders: a default that is not an equilibrium builds nothing
    std::fs::write(cwd.join("off.toml"), OFF.replace("value = 0.0\nunit = \"m\"", "value = 0.25\nunit = \"m\""))
        .unwrap();
    for args in [vec!["fmu", "build", "off.toml", "--out", "fmus"], vec!["check", "off.toml"]] {
        let (ok, _, err) = maglev(cwd, &args);
        assert!(!ok && err.contains("is not an equilibrium"), "{args:?}: {err}");
    }
    assert!(!cwd.join("fmus/off.fmu").exists(), "no FMU written");
    // states given in full need no equilibrium
    let (ok, _, err) = maglev(cwd, &["simulate", "off.toml", "--set", "q=1", "--set", "v=0", "--stop", "0.5"]);
    assert!(ok, "{err}");
}

#[test]
fn a_newton_solve_that_does_not_converge_is_refused_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let none = OFF
        .replace("\"der(q) = v\"", "\"der(q) = 1 + q^2\"")
        .replace("values = { q = \"a + e\", v = \"0\" }", "values = { q = \"a\", v = \"0\" }\nnewton = true");
    std::fs::write(cwd.join("none.toml"), none).unwrap();
    for args in [
        vec!["simulate", "none.toml", "--stop", "0.5"],
        vec!["analyze", "stability", "none.toml"],
        vec!["fmu", "build", "none.toml", "--out", "fmus"],
        vec!["check", "none.toml"],
    ] {
        let (ok, out, err) = maglev(cwd, &args);
        assert!(!ok, "{args:?} answered: {out}");
        assert!(err.contains("Newton found no equilibrium") || err.contains("singular"), "{args:?}: {err}");
    }
}

/// A derived constant that is not finite at the parameters given (a pole
/// of its expression at `k = 4`, an overflow at large `k`, a root of a
/// negative number below it) is named by every command, never reported as
/// a residual of the equilibrium or answered.
#[test]
fn a_derived_constant_that_is_not_finite_there_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path();
    let text = OFF
        .replace("[[delay]]", "[[derived]]\nname = \"w\"\nexpr = \"sqrt(k - 4)/(k - 4) + exp(k)\"\n\n[[delay]]")
        .replace("-c*v\"", "-c*v - 0*w*v\"");
    std::fs::write(cwd.join("w.toml"), text).unwrap();
    for (k, value) in [("4", "NaN"), ("3", "NaN"), ("1000", "inf"), ("2", "NaN")] {
        let set = format!("k={k}");
        for args in [
            vec!["simulate", "w.toml", "--set", &set, "--stop", "0.5"],
            vec!["analyze", "stability", "w.toml", "--set", &set],
            vec!["analyze", "hopf", "w.toml", "--param", "c", "--range", "0.1", "1", "--set", &set],
        ] {
            let (ok, out, err) = maglev(cwd, &args);
            assert!(!ok, "k = {k}: {args:?} answered: {out}");
            assert!(err.contains(&format!("the derived constant `w` is {value}")), "k = {k}: {args:?}: {err}");
        }
    }
    let (ok, _, err) = maglev(cwd, &["analyze", "stability", "w.toml", "--set", "k=5"]);
    assert!(ok, "{err}");
}

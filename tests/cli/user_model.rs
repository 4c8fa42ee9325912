//! A user's own model file, outside the repository, through the `maglev`
//! binary run from another folder: `check`, `simulate`, `analyze hopf`
//! against the analytic crossing, `fmu build`, errors for malformed, missing
//! and folder arguments, and a second call that is fast.

use std::path::Path;

/// A delayed oscillator `q'' = -k q(t - tau) - c q'` (k = 4, c = 0.5), a user's model file.
const OSC: &str = include_str!("../data/delayed_oscillator.toml");

use crate::support::run;

/// `maglev args...` in `cwd`, in a child process with a time limit.
fn maglev(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    run::maglev_in(cwd, args)
}

/// The first crossing of `lambda^2 + c lambda + k exp(-lambda tau) = 0` with
/// lambda = i omega: omega^2 = (-c^2 + sqrt(c^4 + 4 k^2)) / 2, tau = atan2(c omega, omega^2) / omega.
fn analytic(k: f64, c: f64) -> (f64, f64) {
    let w2 = (-c * c + (c.powi(4) + 4.0 * k * k).sqrt()) / 2.0;
    let w = w2.sqrt();
    ((c * w).atan2(w2) / w, w)
}

#[test]
fn a_model_file_anywhere_works_in_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let file = dir.path().join("osc.toml");
    std::fs::write(&file, OSC).unwrap();
    let f = file.to_str().unwrap();
    let cwd = elsewhere.path();

    let (ok, out, err) = maglev(cwd, &["check", f]);
    assert!(ok, "{err}");
    assert!(out.contains("states (2): q [m], v [m/s]") && out.contains("tau = 0.1 s"), "{out}");

    let (ok, out, err) = maglev(cwd, &["analyze", "hopf", f, "--param", "tau", "--range", "0.05", "0.5", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let (tau, w) = analytic(4.0, 0.5);
    let (crit, omega) = (v["critical"].as_f64().unwrap(), v["omega"].as_f64().unwrap());
    assert!((crit - tau).abs() < 1e-9, "tau_c {crit} vs analytic {tau}");
    assert!((omega - w).abs() < 1e-9, "omega {omega} vs analytic {w}");
    // a linear model: no cubic term, so the normal form predicts no cycle (and says so, no inf or NaN)
    assert_eq!(v["direction"], "degenerate");
    assert_eq!(v["side"], "none");
    assert!(v["amplitude"]["q"].is_null() && v["period_slope"].is_null(), "{v}");
    let (ok, _, err) = maglev(cwd, &["analyze", "floquet", f, "--param", "tau", "--set", "tau=0.13"]);
    assert!(!ok && err.contains("degenerate"), "{err}");
    // another damping through --set: the crossing moves as the formula says
    let (ok, out, _) =
        maglev(cwd, &["analyze", "hopf", f, "--param", "tau", "--range", "0.05", "0.9", "--set", "c=1.5", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["critical"].as_f64().unwrap() - analytic(4.0, 1.5).0).abs() < 1e-9);

    let (ok, out, err) = maglev(cwd, &["simulate", f, "--set", "tau=0.11", "--set", "q=0.001", "--stop", "5"]);
    assert!(ok, "{err}");
    assert!(out.starts_with("osc from t = 0 to 5 s"), "{out}");

    let fmus = dir.path().join("fmus");
    let (ok, out, err) = maglev(cwd, &["fmu", "build", f, "--out", fmus.to_str().unwrap()]);
    assert!(ok, "{err}");
    assert!(out.trim().ends_with("osc.fmu"), "{out}");
    let zip = std::fs::read(fmus.join("osc.fmu")).unwrap();
    assert!(zip.windows(18).any(|w| w == b"resources/osc.toml"), "the FMU carries the model file");
}

#[test]
fn bad_model_files_get_one_clear_line_from_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, OSC.replace("-k*q(t - tau)", "-k*/q(t - tau)")).unwrap();
    let b = bad.to_str().unwrap();
    let missing = dir.path().join("none.toml");
    let m = missing.to_str().unwrap();
    let folder = dir.path().to_str().unwrap().to_string() + "/";
    let commands: Vec<Vec<&str>> = vec![
        vec!["check"],
        vec!["simulate", "--stop", "1"],
        vec!["analyze", "hopf", "--param", "tau"],
        vec!["analyze", "floquet", "--param", "tau"],
        vec!["analyze", "critical-delay", "--delay", "tau"],
        vec!["analyze", "ihb", "--range", "1", "2"],
        vec!["fmu", "build", "--out", "x"],
    ];
    for cmd in &commands {
        for (path, expect) in [
            (b, "bad.toml:".to_string()),
            (m, format!("cannot read the model file {m}")),
            (folder.as_str(), "it is a folder, not a model file".to_string()),
        ] {
            // the model argument right after the subcommand's words
            let words = if cmd[0] == "analyze" || cmd[0] == "fmu" { 2 } else { 1 };
            let mut args: Vec<&str> = cmd[..words].to_vec();
            args.push(path);
            args.extend_from_slice(&cmd[words..]);
            let (ok, _, err) = maglev(dir.path(), &args);
            assert!(!ok, "{args:?} succeeded");
            assert!(err.contains(&expect), "{args:?}: {err}");
            // `error:` once: a located model-file error in the compiler's form, others prefixed
            let located = path == b;
            assert_eq!(err.starts_with("error: "), !located, "{args:?}: {err}");
            assert!(!(err.starts_with("error: ") && err.contains(": error: ")), "{args:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line, got {err}");
            assert!(!err.contains("panicked"), "{err}");
        }
    }
    // the generator's position: line and column of the `/` after `*`
    let (_, _, err) = maglev(dir.path(), &["check", b]);
    let line = OSC.lines().position(|l| l.contains("-k*q(t - tau)")).unwrap() + 1;
    assert!(err.contains(&format!("bad.toml:{line}:")), "{err}");
}

/// A second call on an unchanged file is fast (the whole run, `check` then
/// `analyze hopf`, well under the 2 s the issue allows), and a changed file is
/// picked up.
#[test]
fn calls_are_fast_and_see_changes() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("osc.toml");
    std::fs::write(&file, OSC).unwrap();
    let f = file.to_str().unwrap();
    let run = || {
        let t = std::time::Instant::now();
        assert!(maglev(dir.path(), &["check", f]).0);
        let (ok, out, _) =
            maglev(dir.path(), &["analyze", "hopf", f, "--param", "tau", "--range", "0.05", "0.5", "--json"]);
        assert!(ok);
        (
            t.elapsed().as_secs_f64(),
            serde_json::from_str::<serde_json::Value>(&out).unwrap()["critical"].as_f64().unwrap(),
        )
    };
    let _ = run();
    let (secs, crit) = run();
    assert!(secs < 2.0, "check + analyze hopf took {secs} s");
    std::fs::write(&file, OSC.replace("value = 4.0", "value = 9.0")).unwrap();
    let (_, changed) = run();
    assert!((changed - analytic(9.0, 0.5).0).abs() < 1e-9, "the changed stiffness is used: {changed} vs {crit}");
}

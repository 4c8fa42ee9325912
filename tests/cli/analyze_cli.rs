//! `maglev analyze hopf` from the command line: JSON keys, and clear errors
//! with a non-zero exit for bad input.

use crate::support::run;

/// `maglev args...` in a child process with a time limit.
fn maglev(args: &[&str]) -> (bool, String, String) {
    run::maglev_in(std::path::Path::new("."), args)
}

#[test]
fn hopf_json_has_the_documented_keys() {
    let (ok, out, err) = maglev(&[
        "analyze",
        "hopf",
        "beam_mode",
        "--param",
        "kp",
        "--range",
        "1500",
        "1900",
        "--set",
        "kd=100",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "model",
        "variant",
        "param",
        "critical",
        "omega",
        "period",
        "dlambda_dparam",
        "c1",
        "normalization",
        "l1",
        "direction",
        "side",
        "amplitude",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    assert_eq!(v["model"], "beam_mode");
    assert_eq!(v["direction"], "supercritical");
    assert_eq!(v["side"], "above");
    assert!((v["critical"].as_f64().unwrap() - 1690.681).abs() < 0.01);
    assert_eq!(v["amplitude"].as_object().unwrap().len(), 5);
    let (ok, table, _) =
        maglev(&["analyze", "hopf", "delayed_pd", "--variant", "paper", "--param", "tau", "--range", "0.01", "0.1"]);
    assert!(ok && table.contains("critical value") && table.contains("supercritical") && table.contains(" s"));
}

#[test]
fn bad_input_fails_with_a_message() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["analyze", "hopf", "beam_mode", "--param", "kq"],
            "`kq` is not a parameter of beam_mode; its parameters are: mu0,",
        ),
        (
            &["analyze", "hopf", "delayed_pd", "--param", "tau", "--range", "0.01", "0.04"],
            "no Hopf crossing of tau in [0.01, 0.04]: the rightmost root stays stable throughout",
        ),
        (
            &["analyze", "hopf", "cascade_pid", "--param", "kd", "--set", "ki=0"],
            "cascade_pid: the residual is not finite at the guess",
        ),
        (&["analyze", "hopf", "nosuch", "--param", "kp"], "unknown model `nosuch`"),
        (&["analyze", "hopf", "beam_mode", "--param", "kp", "--range", "2", "1"], "the range [2, 1] is empty"),
    ];
    for (args, msg) in cases {
        let (ok, _, err) = maglev(args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains(msg), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn ihb_sweep_json_and_agreement_with_the_library() {
    let (ok, out, err) = maglev(&[
        "analyze",
        "ihb",
        "aero_lift",
        "--range",
        "8",
        "12",
        "--points",
        "3",
        "--set",
        "H=25000",
        "--set",
        "t_p=0.004",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["model", "variant", "param", "points"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 3);
    assert_eq!(pts[1]["frequency"].as_f64().unwrap(), 10.0);
    // the 10 Hz point equals the converged harmonic balance of tests/analysis/ihb.rs
    let m = maglev::dynamics::models::find("aero_lift", Some("paper")).unwrap();
    let p = m.info().params_with(&[("H", 25000.0), ("t_p", 0.004)]).unwrap();
    let r = maglev::analysis::harmonic::converged(m, &p, 2.0 * std::f64::consts::PI * 10.0, 1e-8, 12).unwrap();
    let a = pts[1]["amplitude"]["s"].as_f64().unwrap();
    assert!((a - r.amplitude[0]).abs() < 1e-6 * a, "{a} vs {}", r.amplitude[0]);
    let (ok, _, err) = maglev(&["analyze", "ihb", "aero_lift", "--range", "12", "8"]);
    assert!(!ok && err.contains("needs 0 < LO < HI"), "{err}");
}

#[test]
fn floquet_json_for_a_forced_response_and_an_orbit() {
    let (ok, out, err) =
        maglev(&["analyze", "floquet", "aero_lift", "--set", "H=25000", "--set", "t_p=0.009", "--check", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "model",
        "variant",
        "kind",
        "period",
        "harmonics",
        "amplitude",
        "mean",
        "multipliers",
        "largest",
        "stable",
        "chebyshev",
        "finite_difference",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    // the library's verdict for the same response (tests/analysis/floquet.rs checks it against simulation)
    let m = maglev::dynamics::models::find("aero_lift", Some("paper")).unwrap();
    let p = m.info().params_with(&[("H", 25000.0), ("t_p", 0.009)]).unwrap();
    let fi = m.info().param_index("f").unwrap();
    let s = maglev::analysis::critical::stability(
        m,
        &p,
        fi,
        maglev::analysis::floquet::Discretisation::Chebyshev { nodes: 16 },
    )
    .unwrap();
    assert!((v["largest"].as_f64().unwrap() - s.multipliers.spectral_radius()).abs() < 1e-9);
    assert!(v["stable"].as_bool().unwrap());
    let mods: Vec<f64> = v["multipliers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|z| z[0].as_f64().unwrap().hypot(z[1].as_f64().unwrap()))
        .collect();
    assert!(mods.windows(2).all(|w| w[0] >= w[1]), "largest modulus first");
    let ex = v["finite_difference"]["extrapolated"].as_f64().unwrap();
    assert!((ex - s.multipliers.spectral_radius()).abs() < 1e-5);

    // an autonomous delay model: the orbit near its Hopf point, trivial multiplier 1
    let (ok, out, err) =
        maglev(&["analyze", "floquet", "delayed_pd", "--param", "tau", "--set", "tau=0.04731", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "orbit");
    assert!(v["trivial_error"].as_f64().unwrap() < 1e-6);
    assert!(v["stable"].as_bool().unwrap(), "supercritical: the cycle is stable");
    // below tau_c there is no cycle
    let (ok, _, err) = maglev(&["analyze", "floquet", "delayed_pd", "--param", "tau", "--set", "tau=0.047"]);
    assert!(!ok && err.contains("without cycles"), "{err}");
    let (ok, _, err) = maglev(&["analyze", "floquet", "delayed_pd"]);
    assert!(!ok && err.contains("--param"), "{err}");
}

/// `analyze floquet --param P --range LO HI`: the Hopf point is sought in
/// the range given, not only within half and one and a half times P. The
/// Bautin normal form (tests/data/bautin_normal_form.toml) at mu = 0.1 has
/// its Hopf point at mu = 0, outside [0.05, 0.15]; over [-0.5, 0.5] the
/// branch runs from it through the fold of cycles at mu = -1/4 to the large
/// cycle at 0.1, r^2 = (1 + sqrt(1 + 4 mu)) / 2: period 2 pi and nontrivial
/// multiplier exp(2 pi (mu + 3 r^2 - 5 r^4)) in closed form. A range that
/// does not hold the value, or one for a forced response, is refused by name.
#[test]
fn floquet_range_reaches_a_hopf_point_far_from_the_value() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bautin_normal_form.toml");
    let (ok, _, err) = maglev(&["analyze", "floquet", file, "--param", "mu"]);
    assert!(!ok && err.contains("no Hopf crossing of mu in [0.05"), "{err}");
    let (ok, out, err) = maglev(&["analyze", "floquet", file, "--param", "mu", "--range", "-0.5", "0.5", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mu = 0.1f64;
    let r2 = (1.0 + (1.0 + 4.0 * mu).sqrt()) / 2.0;
    let want = (2.0 * std::f64::consts::PI * (mu + 3.0 * r2 - 5.0 * r2 * r2)).exp();
    let period = v["period"].as_f64().unwrap();
    assert!((period - 2.0 * std::f64::consts::PI).abs() < 1e-9, "period {period}");
    let got = v["largest"].as_f64().unwrap();
    assert!((got - want).abs() < 1e-6 * want, "multiplier {got} vs the closed form {want}");
    let (ok, _, err) = maglev(&["analyze", "floquet", file, "--param", "mu", "--range", "-0.5", "0.05"]);
    assert!(!ok && err.contains("--range") && err.contains("must hold mu = 0.1"), "{err}");
    let (ok, _, err) = maglev(&["analyze", "floquet", "aero_lift", "--range", "0.01", "0.2"]);
    assert!(!ok && err.contains("--range is the range of `param`"), "{err}");
}

/// `analyze branch --hopf N` starts from the N-th Hopf point of the range.
/// A delay's Hopf points recur where `exp(-i omega tau)` repeats: delayed_pd's
/// crossings in tau over [0.01, 1] are tau_1 + (k - 1) 2 pi / omega with the
/// same omega, so the branch from the second starts one Hopf period above
/// the first (to 1e-9). N = 0 or beyond the count is refused with the list.
#[test]
fn branch_from_the_nth_hopf_point_of_the_range() {
    let json = |args: &[&str]| -> serde_json::Value {
        let (ok, out, err) = maglev(args);
        assert!(ok, "{args:?}: {err}");
        serde_json::from_str(&out).unwrap()
    };
    let base = ["analyze", "branch", "delayed_pd", "--param", "tau", "--range", "0.01", "1", "--json"];
    let first = json(&base);
    let second = json(&[&base[..], &["--hopf", "2"]].concat());
    let (t1, t2) = (first["hopf"]["critical"].as_f64().unwrap(), second["hopf"]["critical"].as_f64().unwrap());
    let period = first["hopf"]["period"].as_f64().unwrap();
    assert!((t2 - t1 - period).abs() < 1e-9, "second Hopf point {t2}, first {t1} + period {period}");
    for bad in ["0", "9"] {
        let (ok, _, err) =
            maglev(&["analyze", "branch", "delayed_pd", "--param", "tau", "--range", "0.01", "1", "--hopf", bad]);
        assert!(!ok && err.contains("has 4 Hopf point(s) in tau (0.047290615, 0.356608347"), "{bad}: {err}");
    }
}

#[test]
fn critical_delay_json_and_errors() {
    let (ok, out, err) = maglev(&[
        "analyze",
        "critical-delay",
        "aero_lift",
        "--delay",
        "t_p",
        "--set",
        "H=25000",
        "--range",
        "0.001",
        "0.03",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in [
        "model",
        "variant",
        "delay",
        "range",
        "kind",
        "method",
        "critical",
        "multiplier",
        "amplitude",
        "equilibrium_critical",
        "equilibrium_omega",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let c = v["critical"].as_f64().unwrap();
    let e = v["equilibrium_critical"].as_f64().unwrap();
    // tests/analysis/critical.rs: the forced response moves the equilibrium's 10.0095 ms by less than 0.1 %
    assert!((c - e).abs() < 1e-3 * e, "{c} vs {e}");
    let z = &v["multiplier"];
    assert!((z[0].as_f64().unwrap().hypot(z[1].as_f64().unwrap()) - 1.0).abs() < 1e-8);
    let (ok, _, err) = maglev(&["analyze", "critical-delay", "aero_lift", "--delay", "kp"]);
    assert!(!ok && err.contains("is not a delay") && err.contains("t_p, t_d"), "{err}");
    let (ok, _, err) = maglev(&["analyze", "critical-delay", "aero_lift", "--delay", "t_p", "--range", "0.02", "0.01"]);
    assert!(!ok && err.contains("0 <= LO < HI"), "{err}");
    // an autonomous model: the equilibrium's Hopf point (delayed_pd: 0.0472906 s)
    let (ok, out, err) = maglev(&["analyze", "critical-delay", "delayed_pd", "--delay", "tau", "--json"]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["kind"], "equilibrium");
    assert!((v["critical"].as_f64().unwrap() - 0.0472784).abs() < 1e-3 * 0.0472784);
}

#[test]
fn ihb_arc_length_by_default_with_stability() {
    let (ok, out, err) = maglev(&[
        "analyze",
        "ihb",
        "aero_lift",
        "--range",
        "5",
        "25",
        "--set",
        "H=25000",
        "--set",
        "t_p=0.002",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["continuation"], "arc-length");
    let pts = v["points"].as_array().unwrap();
    assert!(pts.len() > 10);
    assert_eq!(pts[0]["frequency"].as_f64().unwrap(), 5.0);
    assert!(pts.last().unwrap()["frequency"].as_f64().unwrap() >= 25.0);
    // t_p = 2 ms is far below the critical 10 ms: every response stable
    assert!(pts.iter().all(|p| p["stable"].as_bool().unwrap() && p["spectral_radius"].as_f64().unwrap() < 1.0));
}

#[test]
fn parameters_outside_their_declared_range_are_refused() {
    // aero_lift.toml declares t_p with min = 0
    let (ok, _, err) = maglev(&["analyze", "floquet", "aero_lift", "--set", "t_p=-0.001"]);
    assert!(!ok && err.contains("t_p = -0.001 s is outside its range"), "{err}");
    let (ok, _, err) = maglev(&["simulate", "aero_lift", "--set", "t_p=-0.001", "--stop", "0.1"]);
    assert!(!ok && err.contains("outside its range"), "{err}");
}

/// Resource arguments are bounded (issue: 100000 nodes allocated 80 GB): each
/// one beyond its limit is refused at once with its name and the limits.
#[test]
fn resource_arguments_beyond_their_limits_are_refused_at_once() {
    let cases: [&[&str]; 7] = [
        &["analyze", "floquet", "aero_lift", "--set", "H=1000", "--nodes", "100000"],
        &["analyze", "floquet", "aero_lift", "--set", "H=1000", "--check", "10000000"],
        &["analyze", "critical-delay", "aero_lift", "--delay", "t_p", "--samples", "100000000"],
        &["analyze", "critical-delay", "aero_lift", "--delay", "t_p", "--nodes", "100000"],
        &["analyze", "ihb", "aero_lift", "--range", "1", "2", "--points", "100000000"],
        &["analyze", "ihb", "aero_lift", "--range", "1", "2", "--harmonics", "100000"],
        &["analyze", "hopf", "delayed_pd", "--param", "tau", "--samples", "100000000"],
    ];
    for args in cases {
        let t = std::time::Instant::now();
        let (ok, _, err) = maglev(args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains("must lie in ["), "{args:?}: {err}");
        assert!(t.elapsed().as_secs_f64() < 5.0, "{args:?} took {:?}", t.elapsed());
    }
}

/// A chain of `n` first-order lags behind one delayed loop, as a model file.
fn chain(n: usize) -> String {
    chain_with(n, "k")
}

/// A chain whose feedback is `gain * x_{n-1}(t - tau)` (`"k"`: positive, a
/// real root crosses at k = 1; `"-k"`: negative, pairs cross).
fn chain_with(n: usize, gain: &str) -> String {
    let mut t = String::from("[model]\nname = \"chain\"\ndescription = \"lags\"\nsource = \"test\"\n\n");
    t += "[[parameter]]\nname = \"k\"\nvalue = 0.5\nunit = \"1/s\"\n\n[[delay]]\nname = \"tau\"\nvalue = 0.1\nunit = \"s\"\n\n";
    let mut eqs = Vec::new();
    for i in 0..n {
        t += &format!("[[state]]\nname = \"x{i}\"\nunit = \"m\"\n\n");
        let from = if i == 0 { format!("{gain}*x{}(t - tau)", n - 1) } else { format!("x{}", i - 1) };
        eqs.push(format!("\"der(x{i}) = {from} - x{i}\""));
    }
    t += &format!("[dynamics]\nequations = [{}]\n", eqs.join(", "));
    t
}

/// Floquet sizes of a model too large for any discretisation (1000 states
/// leave no room for 2 nodes under the 2000-unknown limit; 2500 once
/// wrapped the limit's arithmetic) are refused by the model's size, not by
/// an empty range such as `[2, 1]`.
#[test]
fn floquet_sizes_of_a_model_too_large_say_its_size() {
    let dir = tempfile::tempdir().unwrap();
    for n in [1000, 2500] {
        std::fs::write(dir.path().join("chain.toml"), chain(n)).unwrap();
        for args in [
            vec!["analyze", "floquet", "chain.toml", "--param", "k"],
            vec!["analyze", "branch", "chain.toml", "--param", "k", "--range", "0.5", "2"],
            vec!["analyze", "critical-delay", "chain.toml", "--delay", "tau"],
        ] {
            let (ok, _, err) = run::maglev_in(dir.path(), &args);
            assert!(!ok, "{n}: {args:?} succeeded");
            assert!(
                err.contains(&format!("its {n} states make even the smallest Floquet discretisation")),
                "{n}: {args:?}: {err}"
            );
            assert!(!err.contains("must lie in"), "{err}");
        }
    }
}

/// `simulate` refuses runs whose output cannot exist or would not fit: a
/// --dt longer than --stop, and a row count beyond --max-rows.
#[test]
fn simulate_refuses_empty_and_unbounded_outputs() {
    for (args, msg) in [
        (&["simulate", "delayed_pd", "--stop", "1", "--dt", "2"][..], "longer than stop"),
        (&["simulate", "delayed_pd", "--stop", "1e12"][..], "more than max_rows"),
        (&["simulate", "delayed_pd", "--stop", "1", "--dt", "1e-300"][..], "more than max_rows"),
    ] {
        let (ok, _, err) = maglev(args);
        assert!(!ok && err.contains(msg), "{args:?}: {err}");
    }
    let (ok, out, _) = maglev(&["simulate", "delayed_pd", "--stop", "0.2", "--dt", "0.1", "--max-rows", "2"]);
    assert!(ok && out.contains("to 0.2 s"), "{out}");
}

/// The examples docs/cli.md prints are what the commands print.
#[test]
fn documented_examples_are_true() {
    let doc = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/cli.md")).unwrap();
    let line = doc.lines().find(|l| l.contains("(which ends with \"")).expect("the simulate example");
    let said = line.split("(which ends with \"").nth(1).unwrap().split('"').next().unwrap();
    let (_, _, err) = maglev(&["simulate", "delayed_pd", "--set", "tau=0.05", "--set", "za=0.001", "--stop", "20"]);
    assert!(err.contains(said), "docs/cli.md says `{said}`, the command prints: {err}");
}

/// Wide ranges (issue: `--range 0.01 1e6` said "no Hopf crossing" though
/// tau_c = 0.0473 s is inside): a delay over decades is sampled in its
/// logarithm, and where the spectral method cannot resolve the roots (long
/// delays, every computed root unstable) the command says so, with the
/// crossings found below that point, instead of "none".
#[test]
fn wide_ranges_find_the_first_crossing_or_say_why_they_cannot() {
    for range in [["0.01", "1e6"], ["0.01", "100"]] {
        let (ok, _, err) = maglev(&["analyze", "hopf", "delayed_pd", "--param", "tau", "--range", range[0], range[1]]);
        assert!(!ok, "{range:?}");
        assert!(err.contains("cannot resolve the characteristic roots"), "{range:?}: {err}");
        assert!(err.contains("0.047290615"), "{range:?}: the first crossing is listed: {err}");
        assert!(!err.contains("no Hopf crossing"), "{err}");
    }
    // a critical delay is the first crossing, which needs no root beyond it:
    // the equilibrium's (its spectral scan stops there) and the forced
    // response's (a geometric grid over nine decades), 0.01 s both, as over
    // the narrow range
    let wide =
        ["analyze", "critical-delay", "aero_lift", "--delay", "t_p", "--range", "0.001", "1e6", "--set", "H=25000"];
    let (ok, out, err) = maglev(&wide);
    assert!(ok, "{err}");
    assert!(out.contains("t_p = 0.010009471 s") && out.contains("t_p = 0.010009754 s"), "{out}");
    let mut narrow = wide;
    narrow[7] = "0.1";
    assert_eq!(maglev(&narrow).1, out);
    // a resolvable range over three decades still answers as before
    let (ok, out, _) = maglev(&["analyze", "hopf", "delayed_pd", "--param", "tau", "--range", "0.001", "1", "--json"]);
    assert!(ok);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["critical"].as_f64().unwrap() - 0.0472906).abs() < 1e-6);
}

/// `maglev analyze branch`: the documented JSON keys, the branch to the end
/// of its range, the orbit far from the Hopf point through `floquet`, and the
/// reason where the branch leaves the model's domain.
#[test]
fn branch_json_and_floquet_along_the_branch() {
    let (ok, out, err) = maglev(&[
        "analyze",
        "branch",
        "beam_mode",
        "--param",
        "kp",
        "--set",
        "kd=100",
        "--range",
        "1000",
        "1850",
        "--ignore-constraints",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["model", "variant", "param", "range", "hopf", "points", "special", "end"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let points = v["points"].as_array().unwrap();
    for k in ["param", "period", "amplitude", "multipliers", "stable", "largest", "trivial_error", "accuracy"] {
        assert!(points[0].get(k).is_some(), "points[0] misses {k}");
    }
    assert!(points[0]["amplitude"].get("delta").is_some(), "amplitude per state");
    assert_eq!(v["end"]["reason"], "range");
    assert_eq!(v["end"]["param"].as_f64(), Some(1850.0));
    // the case: the orbit at 1800 V/m, reached along the branch
    let (ok, out, err) =
        maglev(&["analyze", "floquet", "beam_mode", "--param", "kp", "--set", "kp=1800", "--set", "kd=100", "--json"]);
    assert!(ok, "{err}");
    let f: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(f["stable"].as_bool().unwrap() && f["trivial_error"].as_f64().unwrap() < 1e-8);
    // equal to the branch's orbit at the same value (same library call under both commands)
    let near = points.iter().min_by(|a, b| {
        let d = |p: &serde_json::Value| (p["param"].as_f64().unwrap() - 1800.0).abs();
        d(a).total_cmp(&d(b))
    });
    let t_branch = near.unwrap()["period"].as_f64().unwrap();
    assert!((f["period"].as_f64().unwrap() - t_branch).abs() < 2e-3 * t_branch, "{} vs {t_branch}", f["period"]);
    // delayed_pd (paper): the orbit leaves the domain just above tau_c
    let (ok, _, err) = maglev(&["analyze", "floquet", "delayed_pd", "--param", "tau", "--set", "tau=0.048"]);
    assert!(!ok && err.contains("air gap closed") && err.contains("--ignore-constraints"), "{err}");
    let (ok, out, err) = maglev(&[
        "analyze",
        "floquet",
        "delayed_pd",
        "--param",
        "tau",
        "--set",
        "tau=0.048",
        "--ignore-constraints",
        "--json",
    ]);
    assert!(ok, "{err}");
    let f: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(f["trivial_error"].as_f64().unwrap() < 1e-7, "{}", f["trivial_error"]);
    // bad input: named, at once
    for (args, says) in [
        (vec!["analyze", "branch", "beam_mode", "--param", "kq"], "kq"),
        (vec!["analyze", "branch", "beam_mode", "--param", "kp", "--range", "1850", "1000"], "LO < HI"),
        (vec!["analyze", "branch", "beam_mode", "--param", "kp", "--nodes", "0"], "--nodes"),
        (vec!["analyze", "branch", "beam_mode", "--param", "kp", "--range", "1", "2"], "no Hopf"),
    ] {
        let (ok, _, err) = maglev(&args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
    }
}

/// `maglev analyze hopf-curve`: the parameters by name in every point, the
/// ends, and errors for bad input.
#[test]
fn hopf_curve_json() {
    let (ok, out, err) = maglev(&[
        "analyze",
        "hopf-curve",
        "beam_mode",
        "--params",
        "kp",
        "kd",
        "--range",
        "1300",
        "2500",
        "--set",
        "kd=100",
        "--json",
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["model", "params", "range", "points", "special", "ends"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let pts = v["points"].as_array().unwrap();
    assert!(pts.len() > 100);
    for k in ["kp", "kd", "omega", "l1", "others_unstable"] {
        assert!(pts[0].get(k).is_some(), "points[0] misses {k}");
    }
    // the curve passes through the one-parameter Hopf point at k_d = 100 (k_p = 1690.681)
    let near = pts.iter().map(|p| (p["kd"].as_f64().unwrap() - 100.0).abs()).fold(f64::INFINITY, f64::min);
    assert!(near < 1e-9, "{near}");
    for (args, says) in [
        (vec!["analyze", "hopf-curve", "beam_mode", "--params", "kp", "kp"], "must differ"),
        (vec!["analyze", "hopf-curve", "beam_mode", "--params", "kp", "kz"], "kz"),
        (vec!["analyze", "hopf-curve", "beam_mode", "--params", "kp", "kd", "--range", "3", "1"], "LO < HI"),
    ] {
        let (ok, _, err) = maglev(&args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
    }
}

/// A delay is never negative, and a value beyond a parameter's range is
/// refused wherever it enters (issue 24: `--set tau=-0.1` was analysed as
/// tau = 0 and called stable): `--set`, and the range of every analysis of
/// that parameter.
#[test]
fn values_outside_a_parameters_range_are_refused_at_every_entry() {
    let cases: [&[&str]; 7] = [
        &["analyze", "stability", "delayed_pd", "--set", "tau=-0.1"],
        &["simulate", "delayed_pd", "--set", "tau=-0.1", "--stop", "1"],
        &["analyze", "hopf", "delayed_pd", "--param", "tau", "--range", "-1", "1"],
        &["analyze", "floquet", "delayed_pd", "--param", "tau", "--set", "tau=-0.05"],
        &["analyze", "branch", "delayed_pd", "--param", "tau", "--range", "-0.5", "0.06"],
        &["analyze", "hopf-curve", "delayed_pd", "--params", "tau", "kp", "--range", "-1", "0.1"],
        &["analyze", "hopf", "beam_mode", "--param", "gap_limit", "--range", "0.1", "2"],
    ];
    for args in cases {
        let (ok, _, err) = maglev(args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains("outside its range") || err.contains("leaves the values of"), "{args:?}: {err}");
    }
}

/// Large delayed models answer in seconds (shift-invert Arnoldi on the
/// collocation operator): the Hopf scan of a 100-lag chain with negative
/// delayed feedback, `(lambda + 1)^n = -k exp(-lambda tau)`, finds its first
/// two crossings where the closed form has them, `n atan(omega) + omega tau =
/// (2 m + 1) pi`, `k = (1 + omega^2)^(n / 2)`, to 1e-8.
#[test]
fn a_hundred_lag_chain_hopf_points_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let (n, tau) = (100usize, 0.1);
    std::fs::write(dir.path().join("chain.toml"), chain_with(n, "-k")).unwrap();
    let (ok, out, err) = run::maglev_in(
        dir.path(),
        &["analyze", "hopf", "chain.toml", "--param", "k", "--range", "0.5", "1.7", "--json"],
    );
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let mut got = vec![v["critical"].as_f64().unwrap()];
    got.extend(v["others"].as_array().into_iter().flatten().map(|o| o["critical"].as_f64().unwrap()));
    for (m, got) in got.iter().enumerate().take(2) {
        // bisection on n atan(w) + w tau = (2 m + 1) pi
        let target = (2 * m + 1) as f64 * std::f64::consts::PI;
        let (mut lo, mut hi) = (0.0f64, 10.0f64);
        for _ in 0..200 {
            let w = 0.5 * (lo + hi);
            if n as f64 * w.atan() + w * tau < target {
                lo = w;
            } else {
                hi = w;
            }
        }
        let w = 0.5 * (lo + hi);
        let k = (1.0 + w * w).powf(n as f64 / 2.0);
        assert!((got - k).abs() < 1e-8 * k, "crossing {m}: {got} vs the closed form {k}");
    }
    assert!(got.len() >= 2, "{got:?}");
}

/// Beyond the spectrum's 1000 states a model is refused by its size, at
/// once: stability, Hopf and Hopf-curve say the model's state count.
#[test]
fn stability_of_a_model_too_large_says_its_size() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("chain.toml"), chain(1001)).unwrap();
    for args in [
        vec!["analyze", "stability", "chain.toml"],
        vec!["analyze", "hopf", "chain.toml", "--param", "k", "--range", "0.5", "2"],
        vec!["analyze", "hopf-curve", "chain.toml", "--params", "k", "tau", "--range", "0.5", "2"],
    ] {
        let (ok, _, err) = run::maglev_in(dir.path(), &args);
        assert!(!ok, "{args:?} succeeded");
        assert!(err.contains("chain has 1001 states") && err.contains("beyond the 1000 states"), "{args:?}: {err}");
    }
}

/// `maglev analyze equilibria`: the documented keys, the states by name,
/// the special points of the Bogdanov-Takens normal form as the library
/// finds them (tests/analysis/equilibria.rs checks the values), the CSV's
/// rows, and errors for bad input.
#[test]
fn equilibria_json_csv_and_errors() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bogdanov_takens.toml");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("eq.csv");
    let (ok, out, err) = maglev(&[
        "analyze",
        "equilibria",
        file,
        "--param",
        "b1",
        "--range",
        "-0.5",
        "0.5",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["model", "variant", "param", "range", "points", "special", "ends"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    let pts = v["points"].as_array().unwrap();
    for k in ["param", "state", "unstable", "stable", "rightmost"] {
        assert!(pts[0].get(k).is_some(), "points[0] misses {k}");
    }
    assert!(pts[0]["state"].get("x").is_some() && pts[0]["state"].get("y").is_some());
    let kinds: Vec<&str> = v["special"].as_array().unwrap().iter().map(|s| s["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["hopf", "fold"]);
    let hopf = &v["special"][0];
    assert!((hopf["omega"].as_f64().unwrap() - 1.0).abs() < 1e-9 && hopf["l1"].as_f64().unwrap() < 0.0);
    assert!(v["special"][1]["omega"].is_null());
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], "b1,x,y,unstable,stable,rightmost_re,rightmost_im");
    assert_eq!(rows.len(), pts.len() + 1);
    // the table names each special point with its state
    let (ok, out, err) = maglev(&["analyze", "equilibria", file, "--param", "b1", "--range", "-0.5", "0.5"]);
    assert!(ok, "{err}");
    assert!(out.contains("fold at b1 = 0.25 (x = 0.5, y = 0)"), "{out}");
    for (args, says) in [
        (vec!["analyze", "equilibria", file, "--param", "b3"], "b3"),
        (
            vec!["analyze", "equilibria", file, "--param", "b1", "--range", "0.1", "0.5"],
            "must hold the value b1 = -0.05",
        ),
        (vec!["analyze", "equilibria", file, "--param", "b1", "--range", "0.5", "-0.5"], "LO < HI"),
        (
            vec!["analyze", "equilibria", file, "--param", "b1", "--state", "z", "--svg", "-"],
            "--state = z is not a state",
        ),
    ] {
        let (ok, _, err) = maglev(&args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
    }
}

/// `maglev analyze branch --from period-doubling`: the switched point in the
/// JSON and the table, and refusals for a branch without one and a bad value.
#[test]
fn branch_switched_at_a_period_doubling() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rossler.toml");
    let args = ["analyze", "branch", file, "--param", "a", "--range", "-0.05", "0.135", "--set", "c=5.7"];
    let mut json = args.to_vec();
    json.extend(["--from", "period-doubling", "--json"]);
    let (ok, out, err) = maglev(&json);
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let sw = v["switched"]["param"].as_f64().expect("switched.param");
    let first = &v["points"][0];
    assert!((first["param"].as_f64().unwrap() - sw).abs() < 1e-4);
    assert!((first["period"].as_f64().unwrap() / v["switched"]["period"].as_f64().unwrap() - 2.0).abs() < 1e-3);
    // the branch from the Hopf point carries no `switched`
    let (ok, out, err) = maglev(&[&args[..], &["--json"]].concat());
    assert!(ok, "{err}");
    assert!(serde_json::from_str::<serde_json::Value>(&out).unwrap().get("switched").is_none());
    for (args, says) in [
        (
            vec![
                "analyze",
                "branch",
                "beam_mode",
                "--param",
                "kp",
                "--range",
                "1000",
                "1850",
                "--from",
                "period-doubling",
            ],
            "no period doubling to switch at",
        ),
        (vec!["analyze", "branch", "beam_mode", "--param", "kp", "--from", "torus"], "hopf or period-doubling"),
    ] {
        let (ok, _, err) = maglev(&args);
        assert!(!ok && err.contains(says), "{args:?}: {err}");
    }
}

/// `analyze cycle-curve`: JSON fields, CSV rows, the table, and errors
/// naming their flag, on the Bautin normal form (fold curve b1 = -b2^2/4,
/// the period-doubling one refused: its branch has none).
#[test]
fn cycle_curve_json_csv_and_errors() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/bautin_unfolding.toml");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("fold.csv");
    let base = ["analyze", "cycle-curve", file, "--params", "b1", "b2", "--start-range", "-0.5", "0.5"];
    let with = |extra: &[&str]| -> Vec<String> { base.iter().chain(extra).map(|s| s.to_string()).collect() };
    let args = with(&["--kind", "fold", "--range", "0.05", "2", "--json", "--csv", csv.to_str().unwrap()]);
    let (ok, out, err) = maglev(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(ok, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["model", "variant", "kind", "params", "range", "start_range", "start", "points", "special", "ends"] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    assert_eq!(v["kind"], "fold");
    assert_eq!(v["special"], serde_json::json!([]), "the parabola b1 = -b2^2/4 has no cusp");
    let pts = v["points"].as_array().unwrap();
    for q in pts {
        let (b1, b2) = (q["b1"].as_f64().unwrap(), q["b2"].as_f64().unwrap());
        assert!((b1 + b2 * b2 / 4.0).abs() < 1e-9, "{q}");
        assert!(q["multiplier"][0].as_f64().is_some() && q["amplitude"]["x"].as_f64().is_some());
    }
    assert!((v["start"]["param"].as_f64().unwrap() + 0.25).abs() < 1e-9, "{}", v["start"]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], "b1,b2,period,harmonics,accuracy,amplitude.x,amplitude.y,multiplier.re,multiplier.im,angle");
    assert_eq!(rows.len(), pts.len() + 1);
    let args = with(&["--kind", "fold", "--range", "0.05", "2"]);
    let (ok, out, err) = maglev(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(ok, "{err}");
    assert!(out.starts_with("fold-of-cycles curve of bautin_unfolding in (b1, b2)"), "{out}");
    assert!(out.contains("the curve ends: b2 leaves its range; b2 leaves its range"), "{out}");
    for (extra, says) in [
        (vec!["--kind", "torus", "--range", "0.05", "2"], "has no torus to start from"),
        (vec!["--kind", "flip"], "`flip` is not a curve of cycle bifurcations: fold, period-doubling or torus"),
        (vec!["--kind", "period-doubling", "--range", "0.05", "2"], "has no period-doubling to start from"),
        (vec!["--kind", "fold", "--range", "2", "3"], "--range LO HI = (2, 3) must contain b2's value 1"),
        (vec!["--kind", "fold", "--range", "3", "2"], "LO < HI"),
        (vec!["--kind", "fold", "--nodes", "1"], "--nodes = 1 must lie in"),
    ] {
        let args = with(&extra);
        let (ok, _, err) = maglev(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(!ok && err.contains(says), "{extra:?}: {err}");
    }
    let (ok, _, err) = maglev(&[
        "analyze",
        "cycle-curve",
        file,
        "--kind",
        "fold",
        "--params",
        "b1",
        "b1",
        "--start-range",
        "-0.5",
        "0.5",
    ]);
    assert!(!ok && err.contains("--params must be two different parameters"), "{err}");
    // a torus point has no branch of periodic orbits to switch onto, and says so
    let (ok, _, err) = maglev(&["analyze", "branch", file, "--param", "b1", "--from", "torus"]);
    assert!(!ok && err.contains("gives birth to an invariant torus"), "{err}");
}

/// `analyze cycle-curve --kind torus`: the angle column of the table and the
/// CSV, and the strong resonances, on tests/data/torus_curve.toml (tori where
/// nu = (mu + 1)^2, the critical pair at theta = 2 pi w (mu + 1), w = 0.3).
#[test]
fn torus_curve_table_csv_and_resonances() {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/torus_curve.toml");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("torus.csv");
    let (ok, out, err) = maglev(&[
        "analyze",
        "cycle-curve",
        file,
        "--kind",
        "torus",
        "--params",
        "mu",
        "nu",
        "--range",
        "0.25",
        "2.25",
        "--start-range",
        "-1.5",
        "0.5",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(out.starts_with("torus (Neimark-Sacker) curve of torus_curve in (mu, nu)"), "{out}");
    assert!(out.contains("angle [rad]") && out.contains("angle: theta of the critical pair"), "{out}");
    // the 1:4 resonance at mu + 1 = 5/6, the 1:3 at mu + 1 = 10/9
    assert!(out.contains("resonance-1:4 at mu = -0.16666666"), "{out}");
    assert!(out.contains("resonance-1:3 at mu = 0.11111111"), "{out}");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut rows = text.lines();
    let head: Vec<&str> = rows.next().unwrap().split(',').collect();
    let (inu, iangle) =
        (head.iter().position(|h| *h == "nu").unwrap(), head.iter().position(|h| *h == "angle").unwrap());
    let mut n = 0;
    for row in rows {
        let f: Vec<f64> = row.split(',').map(|x| x.parse().unwrap()).collect();
        let theta = 2.0 * std::f64::consts::PI * 0.3 * f[inu].sqrt();
        assert!((f[iangle] - theta).abs() < 1e-9, "{row}");
        n += 1;
    }
    assert!(n > 20, "{text}");
}

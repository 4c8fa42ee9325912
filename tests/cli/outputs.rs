//! Where the commands write, run from a scratch folder outside the
//! repository as a user would: missing output folders are created, `-` is
//! standard output (which then carries nothing else, and two outputs may
//! not share it), and the built-in models' files are embedded (`gen`,
//! `check`, `models --export` take a built-in name).

use std::path::Path;

use crate::support::run;

fn repo(path: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).unwrap()
}

#[test]
fn output_folders_are_created_and_dash_is_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let m = |args: &[&str]| run::maglev_in(dir.path(), args);
    let branch = ["analyze", "branch", "beam_mode", "--param", "kp", "--range", "1000", "1850", "--set", "kd=100"];
    // nested folders that do not exist yet
    let mut args = branch.to_vec();
    args.extend(["--svg", "a/b/branch.svg", "--csv", "c/branch.csv"]);
    let (ok, out, err) = m(&args);
    assert!(ok, "{err}");
    assert!(out.contains("orbits; the branch ends at kp"), "the table is printed: {out}");
    let svg = std::fs::read_to_string(dir.path().join("a/b/branch.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    let csv = std::fs::read_to_string(dir.path().join("c/branch.csv")).unwrap();
    assert!(csv.starts_with("kp,period,harmonics"));
    // `--csv -`: the same rows on standard output and nothing else there
    let mut args = branch.to_vec();
    args.extend(["--csv", "-"]);
    let (ok, out, err) = m(&args);
    assert!(ok, "{err}");
    assert_eq!(out, csv);
    assert!(!dir.path().join("-").exists());
    // `--svg -` of a Hopf curve
    let (ok, out, err) = m(&[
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
        "--svg",
        "-",
    ]);
    assert!(ok, "{err}");
    assert!(out.starts_with("<svg") && out.trim_end().ends_with("</svg>"), "{}", &out[..out.len().min(200)]);
    // simulate's rows on standard output, its summary on standard error
    let (ok, out, err) = m(&["simulate", "delayed_pd", "--stop", "0.05", "--dt", "0.01", "--csv", "-"]);
    assert!(ok, "{err}");
    let rows: Vec<&str> = out.lines().collect();
    assert!(rows[0].starts_with("time [s],za [m]") && rows.len() == 7, "{out}");
    assert!(err.contains("delayed_pd/paper from t = 0 to 0.05 s"), "{err}");
    // two outputs on standard output are refused before any work
    let mut args = branch.to_vec();
    args.extend(["--csv", "-", "--json"]);
    let (ok, out, err) = m(&args);
    assert!(!ok && out.is_empty());
    assert!(err.contains("--csv and --json cannot both write to standard output"), "{err}");
}

#[test]
fn built_in_names_work_where_model_files_do() {
    let dir = tempfile::tempdir().unwrap();
    let m = |args: &[&str]| run::maglev_in(dir.path(), args);
    // gen of a built-in name: the generated code the repository keeps as its snapshot
    let (ok, out, err) = m(&["gen", "delayed_pd"]);
    assert!(ok, "{err}");
    assert_eq!(out, repo("tests/snapshots/delayed_pd.rs"));
    // the model file itself, the start of one's own
    let (ok, out, err) = m(&["models", "--export", "beam_mode"]);
    assert!(ok, "{err}");
    assert_eq!(out, repo("models/beam_mode.toml"));
    // which loads, checks and analyses as a file outside the repository
    std::fs::write(dir.path().join("mine.toml"), &out).unwrap();
    let (ok, out, err) = m(&["check", "beam_mode"]);
    assert!(ok && out.starts_with("beam_mode: "), "{err}");
    let (ok, out2, err) = m(&["check", "mine.toml"]);
    assert!(ok, "{err}");
    assert_eq!(out.lines().nth(2), out2.lines().nth(2), "the same states");
    for args in [&["gen", "nosuch"][..], &["check", "nosuch"], &["models", "--export", "nosuch"]] {
        let (ok, _, err) = m(args);
        assert!(!ok && err.contains("unknown model `nosuch`; the models are: "), "{args:?}: {err}");
    }
}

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

/// `models --json` names no path that exists only in the repository: a
/// built-in model has `file` null and `export` the command that prints its
/// file, and that command, run outside the repository, gives a file that
/// checks as the same model.
#[test]
fn models_json_points_to_what_works_outside_the_repository() {
    let dir = tempfile::tempdir().unwrap();
    let m = |args: &[&str]| run::maglev_in(dir.path(), args);
    let (ok, out, err) = m(&["models", "--json"]);
    assert!(ok, "{err}");
    let all: Vec<serde_json::Value> = serde_json::from_str(&out).unwrap();
    assert!(all.len() >= 8, "{}", all.len());
    for v in &all {
        let name = v["name"].as_str().unwrap();
        assert!(v["file"].is_null(), "{name}: {}", v["file"]);
        let export = v["export"].as_str().unwrap();
        assert_eq!(export, format!("maglev models --export {name}"));
        let args: Vec<&str> = export.split(' ').skip(1).collect();
        let (ok, text, err) = m(&args);
        assert!(ok && text.contains(&format!("name = \"{name}\"")), "{export}: {err}");
        let file = format!("{name}_mine.toml");
        std::fs::write(dir.path().join(&file), &text).unwrap();
        let (ok, checked, err) = m(&["check", &file]);
        assert!(ok && checked.contains(name), "{file}: {err}");
    }
}

/// No output may be an input: for every command that writes a file and
/// reads a model file, the output named by the same path, by another
/// spelling (`./`, `sub/../`), a symbolic link or a hard link is refused
/// before any work, and the model file is left as it was.
#[test]
fn an_output_that_is_an_input_is_refused_by_every_spelling() {
    let dir = tempfile::tempdir().unwrap();
    let text = repo("models/delayed_pd.toml");
    std::fs::write(dir.path().join("m.toml"), &text).unwrap();
    std::fs::create_dir(dir.path().join("sub")).unwrap();
    std::os::unix::fs::symlink("m.toml", dir.path().join("link.toml")).unwrap();
    std::fs::hard_link(dir.path().join("m.toml"), dir.path().join("hard.toml")).unwrap();
    let spellings = ["m.toml", "./m.toml", "sub/../m.toml", "link.toml", "hard.toml"];
    let commands: Vec<(Vec<&str>, &str)> = vec![
        (vec!["simulate", "m.toml", "--variant", "paper", "--stop", "0.01"], "--csv"),
        (
            vec!["analyze", "branch", "m.toml", "--variant", "paper", "--param", "tau", "--range", "0.05", "0.06"],
            "--csv",
        ),
        (
            vec!["analyze", "branch", "m.toml", "--variant", "paper", "--param", "tau", "--range", "0.05", "0.06"],
            "--svg",
        ),
        (
            vec![
                "analyze",
                "hopf-curve",
                "m.toml",
                "--variant",
                "paper",
                "--params",
                "tau",
                "kp",
                "--range",
                "0.04",
                "0.06",
            ],
            "--svg",
        ),
    ];
    for (args, flag) in &commands {
        for out in spellings {
            let mut a = args.clone();
            a.extend([*flag, out]);
            let (ok, _, err) = run::maglev_in(dir.path(), &a);
            assert!(!ok, "{a:?} succeeded");
            assert!(err.contains(&format!("{flag} {out} is the input file")), "{a:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{a:?}: one line: {err}");
            assert_eq!(std::fs::read_to_string(dir.path().join("m.toml")).unwrap(), text, "{a:?} changed the model");
        }
    }
    // an SSP written over the magnet's model file
    let magnet = repo("models/beam_mode.toml");
    std::fs::write(dir.path().join("magnet.toml"), &magnet).unwrap();
    let (ok, _, err) =
        run::maglev_in(dir.path(), &["ssp", "build", "--magnet", "magnet.toml", "--out", "./magnet.toml"]);
    assert!(!ok && err.contains("--out ./magnet.toml is the input file"), "{err}");
    assert_eq!(std::fs::read_to_string(dir.path().join("magnet.toml")).unwrap(), magnet);
    // a different file of the same name elsewhere is not the input
    let (ok, _, err) = run::maglev_in(
        dir.path(),
        &["simulate", "m.toml", "--variant", "paper", "--stop", "0.01", "--csv", "sub/m.toml"],
    );
    assert!(ok, "{err}");
}

/// A model file is a regular file of bounded size: a FIFO (which would
/// block the read forever), a character device that never ends and a file
/// over the 64 MiB limit get one line each, promptly, from every command
/// that reads a model file.
#[test]
fn model_files_that_are_not_regular_files_are_refused_promptly() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.toml");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status().map(|s| s.success()).unwrap_or(false);
    assert!(made, "mkfifo");
    let big = dir.path().join("big.toml");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(65 << 20).unwrap();
    let cases = [
        (fifo.to_str().unwrap(), "not a regular file"),
        ("/dev/zero", "not a regular file"),
        (big.to_str().unwrap(), "more than the"),
    ];
    for (file, why) in cases {
        for args in [
            vec!["check", file],
            vec!["gen", file],
            vec!["simulate", file, "--stop", "1"],
            vec!["fmu", "build", file, "--out", "x"],
        ] {
            let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_maglev"));
            cmd.args(&args).current_dir(dir.path());
            let (ok, _, err) = run::limited(cmd, 20);
            assert!(!ok, "{args:?} succeeded");
            assert!(err.contains(why), "{args:?}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{args:?}: one line: {err}");
        }
    }
}

/// `fmu build --fmi`: 2 (the default) or 3 (also written 2.0, 3.0), into
/// FMI 3.0's platform folder; anything else is one line naming both.
#[test]
fn fmu_build_takes_the_fmi_version() {
    let dir = tempfile::tempdir().unwrap();
    let m = |args: &[&str]| run::maglev_in(dir.path(), args);
    for (v, fmi, folder) in [("3", "3.0", "x86_64-linux"), ("3.0", "3.0", "x86_64-linux"), ("2", "2.0", "linux64")] {
        let out_dir = format!("v{v}");
        let (ok, out, err) = m(&["fmu", "build", "beam_mode", "--fmi", v, "--platforms", "linux64", "--out", &out_dir]);
        assert!(ok, "{v}: {err}");
        let file = std::fs::File::open(dir.path().join(out.trim())).unwrap();
        let mut zip = zip::ZipArchive::new(file).unwrap();
        assert!(zip.by_name(&format!("binaries/{folder}/beam_mode.so")).is_ok(), "{v}");
        let mut xml = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml).unwrap();
        assert!(xml.contains(&format!("fmiVersion=\"{fmi}\"")), "{v}");
    }
    for bad in ["4", "1.0", "three"] {
        let (ok, _, err) = m(&["fmu", "build", "beam_mode", "--fmi", bad, "--out", "x"]);
        assert!(
            !ok && err.contains(&format!("unknown FMI version `{bad}` (known: 2 for FMI 2.0, 3 for FMI 3.0)")),
            "{err}"
        );
    }
}

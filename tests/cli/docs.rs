//! Every shell example of README.md and docs/*.md works as written, run as
//! a user would from a scratch folder outside the repository with the
//! built `maglev` (a `my.toml` of their own in it: the delayed oscillator
//! of tests/data). Lines in a pseudo-syntax (`floquet|ihb`, `...`) are
//! templates, not commands; `cargo run --release -- reproduce` is the
//! reproduction, which tests/cli/reproduction.rs runs.

use std::path::Path;

use crate::support::run;

/// `(file, command line)` of every `maglev ...` line in a sh block.
fn examples() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<_> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    let mut out = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(&f).unwrap();
        let mut in_sh = false;
        for line in text.lines() {
            if line.starts_with("```") {
                in_sh = !in_sh && (line == "```sh" || line == "```bash");
                continue;
            }
            if in_sh && line.starts_with("maglev ") {
                let cmd = line.split(" #").next().unwrap().trim().to_string();
                out.push((f.file_name().unwrap().to_string_lossy().to_string(), cmd));
            }
        }
    }
    out
}

#[test]
fn every_shell_example_of_the_docs_works_outside_the_repository() {
    let dir = tempfile::tempdir().unwrap();
    let osc = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/delayed_oscillator.toml");
    std::fs::copy(osc, dir.path().join("my.toml")).unwrap();
    let all = examples();
    assert!(all.len() >= 20, "the docs' examples were found: {all:?}");
    let mut ran = 0;
    for (file, cmd) in &all {
        if cmd.contains('|') || cmd.contains("...") {
            continue;
        }
        let args: Vec<&str> = cmd.split_whitespace().skip(1).collect();
        let (ok, _, err) = run::maglev_in(dir.path(), &args);
        assert!(ok, "{file}: `{cmd}` failed:\n{err}");
        ran += 1;
    }
    assert!(ran >= 20, "{ran} examples ran");
    // what they wrote is there
    for out in ["out/branch.svg", "out/fmus/beam_mode.fmu", "out/train.ssp", "fmus/osc.fmu"] {
        assert!(dir.path().join(out).exists(), "{out} was not written");
    }
}

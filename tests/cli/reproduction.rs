//! `docs/reproduction.md` is what the code computes: `maglev reproduce
//! --markdown` run now must give the committed file, so that the findings in
//! the docs cannot drift from the code. After a change that moves a number,
//! regenerate it with `cargo run --release -- reproduce --markdown docs/reproduction.md`.

use std::path::Path;
use std::process::Command;

#[test]
fn docs_reproduction_md_is_what_the_code_computes() {
    let dir = tempfile::tempdir().unwrap();
    let md = dir.path().join("reproduction.md");
    let out = Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(["reproduce", "--figures"])
        .arg(dir.path().join("figures"))
        .arg("--markdown")
        .arg(&md)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let now = std::fs::read_to_string(&md).unwrap();
    let committed = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/reproduction.md"))
        .expect("docs/reproduction.md is committed");
    let differ: Vec<String> = now
        .lines()
        .zip(committed.lines())
        .enumerate()
        .filter(|(_, (a, b))| a != b)
        .take(10)
        .map(|(k, (a, b))| format!("line {}:\n  now:       {a}\n  committed: {b}", k + 1))
        .collect();
    assert!(
        differ.is_empty() && now.lines().count() == committed.lines().count(),
        "docs/reproduction.md differs from what the code computes ({} vs {} lines); regenerate it with \
         `cargo run --release -- reproduce --markdown docs/reproduction.md`:\n{}",
        now.lines().count(),
        committed.lines().count(),
        differ.join("\n")
    );
}

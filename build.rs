//! Runs the generator over every `models/*.toml` and writes the result to
//! `$OUT_DIR/models.rs`, which `src/dynamics/models.rs` includes.

/// The commit this is built from: `MAGLEV_COMMIT` if set (a build from an
/// archive without `.git`), else git's, else "unknown"; the files that move
/// with it are watched where they exist (a missing one would rerun this
/// script on every build).
fn commit() -> String {
    println!("cargo:rerun-if-env-changed=MAGLEV_COMMIT");
    if let Ok(c) = std::env::var("MAGLEV_COMMIT") {
        return c;
    }
    let watch = |p: &str| {
        if std::path::Path::new(p).exists() {
            println!("cargo:rerun-if-changed={p}");
        }
    };
    watch(".git/HEAD");
    watch(".git/packed-refs");
    if let Some(r) =
        std::fs::read_to_string(".git/HEAD").ok().and_then(|h| h.strip_prefix("ref: ").map(|r| r.trim().to_string()))
    {
        watch(&format!(".git/{r}"));
    }
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

fn main() {
    println!("cargo:rustc-env=MAGLEV_COMMIT={}", commit());
    println!("cargo:rerun-if-changed=models");
    let mut files: Vec<_> = std::fs::read_dir("models")
        .expect("the models/ folder exists")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    let mut generated = Vec::new();
    let mut code = String::new();
    for f in &files {
        let path = f.to_string_lossy().replace('\\', "/");
        println!("cargo:rerun-if-changed={path}");
        match maglev_gen::generate_file(&path) {
            Ok(g) => {
                code.push_str(&g.code);
                code.push('\n');
                generated.push(g);
            }
            Err(e) => {
                eprintln!("{e}");
                panic!("model file {path} does not generate: {e}");
            }
        }
    }
    code.push_str(&maglev_gen::registry(&generated));
    // the model files themselves, so that an installed binary can show them
    // (`maglev models --export`, `gen` and `check` of a built-in name)
    code.push_str("\n/// The model file of every built-in model: `(model name, path in the repository, text)`.\n");
    code.push_str("pub const FILES: &[(&str, &str, &str)] = &[\n");
    for (f, g) in files.iter().zip(&generated) {
        let path = f.to_string_lossy().replace('\\', "/");
        code.push_str(&format!(
            "    ({:?}, {path:?}, include_str!(concat!(env!(\"CARGO_MANIFEST_DIR\"), \"/{path}\"))),\n",
            g.module
        ));
    }
    code.push_str("];\n");
    let out = std::path::Path::new(&std::env::var("OUT_DIR").expect("cargo sets OUT_DIR")).join("models.rs");
    std::fs::write(out, code).expect("OUT_DIR is writable");
}

//! One scratch folder per test binary, under Cargo's `target/tmp`: every
//! FMU, unzipped folder and Wine prefix a test makes lives there, not in the
//! system's temporary folder. The folder is emptied when a test process first
//! asks for it, so a run leaves at most its own files behind, which the next
//! run of the same binary removes; tests that make much (the Wine prefix)
//! remove theirs when they end. A test binary run as a child of itself
//! (`fmi::isolated`) is handed its parent's folder (`MAGLEV_TEST_SCRATCH`)
//! and leaves it as it is.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The variable that hands a child test process its parent's folder.
pub const INHERITED: &str = "MAGLEV_TEST_SCRATCH";

/// `target/tmp/<test binary>/`, emptied once per process (not in a child
/// handed its parent's folder).
pub fn root() -> &'static Path {
    static ROOT: OnceLock<PathBuf> = OnceLock::new();
    ROOT.get_or_init(|| {
        if let Some(parent) = std::env::var_os(INHERITED) {
            return PathBuf::from(parent);
        }
        let binary = module_path!().split("::").next().unwrap_or("tests");
        let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join(binary);
        if root.exists() {
            std::fs::remove_dir_all(&root)
                .unwrap_or_else(|e| panic!("emptying the scratch folder {}: {e}", root.display()));
        }
        std::fs::create_dir_all(&root).unwrap_or_else(|e| panic!("making the scratch folder {}: {e}", root.display()));
        root
    })
}

/// A fresh folder in the scratch folder, named `<prefix>XXXXXX`, removed
/// when the returned guard drops.
pub fn dir(prefix: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(prefix)
        .tempdir_in(root())
        .unwrap_or_else(|e| panic!("a scratch folder in {}: {e}", root().display()))
}

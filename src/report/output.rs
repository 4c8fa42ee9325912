//! Where a command's files go: a path, whose folders are created, or `-`
//! for standard output. Every chart, table and report any command writes
//! goes through here, so a missing folder or `-` means the same everywhere.
//!
//! ```
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("new/folder/branch.csv");
//! maglev::report::output::write(&path, "kp,amplitude\n").unwrap();
//! assert_eq!(std::fs::read_to_string(&path).unwrap(), "kp,amplitude\n");
//! ```

use std::io::Write;
use std::path::Path;

/// Whether `path` means standard output.
pub fn is_stdout(path: &Path) -> bool {
    path == Path::new("-")
}

/// A writer for `path` (buffered): standard output for `-`, else the file,
/// its folders created first.
pub fn open(path: &Path) -> std::io::Result<Box<dyn Write>> {
    if is_stdout(path) {
        return Ok(Box::new(std::io::BufWriter::new(std::io::stdout())));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    Ok(Box::new(std::io::BufWriter::new(std::fs::File::create(path)?)))
}

/// Writes `text` to `path` (see [`open`]).
pub fn write(path: &Path, text: &str) -> std::io::Result<()> {
    let mut w = open(path)?;
    w.write_all(text.as_bytes())?;
    w.flush()
}

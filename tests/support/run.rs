//! Runs the `maglev` binary with a time limit: a hang fails the test (the
//! child is killed) instead of blocking the run.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Seconds any one command may take in the tests.
pub const LIMIT_S: u64 = 300;

/// `maglev args...` in `cwd`: (success, stdout, stderr).
pub fn maglev_in(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    let dir = tempfile::tempdir().expect("a temp dir");
    let (o, e) = (dir.path().join("out"), dir.path().join("err"));
    let mut child = Command::new(env!("CARGO_BIN_EXE_maglev"))
        .args(args)
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&o).expect("stdout file"))
        .stderr(std::fs::File::create(&e).expect("stderr file"))
        .spawn()
        .expect("maglev runs");
    let deadline = Instant::now() + Duration::from_secs(LIMIT_S);
    let status = loop {
        if let Some(st) = child.try_wait().expect("waiting for maglev") {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("maglev {args:?} did not finish within {LIMIT_S} s");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).to_string();
    (status.success(), read(&o), read(&e))
}

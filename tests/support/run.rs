//! Runs the `maglev` binary with a time limit: a hang fails the test (the
//! child is killed) instead of blocking the run.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Seconds any one command may take in the tests.
pub const LIMIT_S: u64 = 300;

/// `maglev args...` in `cwd`: (success, stdout, stderr).
pub fn maglev_in(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_maglev"));
    cmd.args(args).current_dir(cwd);
    limited(cmd, LIMIT_S)
}

/// Runs `cmd` (stdin closed) and kills it after `limit_s` seconds, which
/// fails the test: (success, stdout, stderr). A failure that printed nothing
/// (a signal, or a full disk that took the message with it) is described in
/// the stderr returned: the exit status and the space left where the test
/// writes.
pub fn limited(mut cmd: Command, limit_s: u64) -> (bool, String, String) {
    let dir = tempfile::tempdir().expect("a temp dir");
    let (o, e) = (dir.path().join("out"), dir.path().join("err"));
    let what = format!("{cmd:?}");
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&o).expect("stdout file"))
        .stderr(std::fs::File::create(&e).expect("stderr file"))
        .spawn()
        .unwrap_or_else(|err| panic!("{what} does not start: {err}"));
    let deadline = Instant::now() + Duration::from_secs(limit_s);
    let status = loop {
        if let Some(st) = child.try_wait().expect("waiting for the child") {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} did not finish within {limit_s} s");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let read = |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).to_string();
    let mut err = read(&e);
    if !status.success() && err.trim().is_empty() {
        err = format!("(nothing on stderr; {status}; space left: {})", space_left(dir.path()));
    }
    (status.success(), read(&o), err)
}

/// `df`'s line for the file system of `dir` (where the test writes), or why
/// there is none.
pub fn space_left(dir: &Path) -> String {
    match Command::new("df").arg("-h").arg(dir).output() {
        Ok(out) => String::from_utf8_lossy(&out.stdout).lines().last().unwrap_or("").to_string(),
        Err(e) => format!("df does not run: {e}"),
    }
}

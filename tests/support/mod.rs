//! What the test binaries share: `fmi`, a small FMI 2.0 importer over the
//! raw C ABI (libloading), `run`, the `maglev` binary run with a time
//! limit, and `scratch`, the folder their files go to. Each binary uses part
//! of it.
#![allow(dead_code)]

pub mod fmi;
pub mod run;
pub mod scratch;

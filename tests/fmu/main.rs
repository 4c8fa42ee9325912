//! The FMUs: the C ABI driven directly (faults, states, fuzzing), their
//! physics against the library's integrator, a second importer (the `fmi`
//! crate), the win64 binaries under Wine, and the vehicle SSP.

#[path = "../support/mod.rs"]
mod support;

mod fmi3_abi;
mod fmi_crate;
mod fmu_abi;
mod fmu_physics;
mod glibc;
mod ssp;
mod windows;

//! The model layer: generated derivatives against dual numbers, run-time
//! models against the compiled-in ones, the generated code's snapshots,
//! the delay integrator against exact solutions, linear stability in
//! closed form.

#[path = "../support/mod.rs"]
mod support;

mod dde_exact;
mod derivatives;
mod hostile;
mod identity;
mod linear;
mod profile;
mod runtime;
mod snapshots;

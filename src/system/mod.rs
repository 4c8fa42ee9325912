//! Systems of models: a vehicle of car bodies on levitation points over a
//! track ([`vehicle`]), written as an SSP 1.0 archive of FMUs ([`ssd`]) for
//! system tools (libcosim, fmpy.ssp). Above the FMI layer: it packages the
//! FMUs that layer builds.

pub mod ssd;
pub mod vehicle;

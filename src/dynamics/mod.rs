//! The dynamical systems themselves: the [`Model`](model::Model) trait and the
//! models generated from `models/*.toml`, parameter sets, the delay integrator
//! (method of steps) with its history, and the byte format of saved states.
//! Nothing here knows of analysis, reports, FMI or the command line.

pub mod bytes;
pub mod dde;
pub mod equilibrium;
pub mod history;
pub mod interrupt;
pub mod math;
pub mod model;
pub mod models;
pub mod number;
pub mod params;
pub mod profile;
pub mod runtime;
pub mod scenario;

//! The analyses against independent computations: spectra, root counts,
//! Hopf points and normal forms, Hopf curves, harmonic balance, shot
//! orbits, Floquet multipliers, critical delays and branches of orbits.

#[path = "../support/mod.rs"]
mod support;

mod branch;
mod critical;
mod cycle_curve;
mod delays;
mod equilibria;
mod floquet;
mod hopf;
mod hopf_curve;
mod ihb;
mod margin;
mod orbit;
mod spectrum;
mod winding;

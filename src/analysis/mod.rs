//! Stability and bifurcation analysis on the exact derivatives of a
//! [`Model`](crate::dynamics::model::Model): equilibria, characteristic roots,
//! Hopf points with their normal forms, periodic responses and orbits,
//! Floquet multipliers and critical delays.

pub mod branch;
pub mod continuation;
pub mod critical;
pub mod cycle_curve;
pub mod equilibria;
pub mod floquet;
pub mod harmonic;
pub mod hassard;
pub mod hopf;
pub mod hopf_curve;
pub mod hurwitz;
pub mod lu;
pub mod margin;
pub mod orbit;
pub mod region;
pub mod ride;
pub mod spectrum;
pub mod winding;

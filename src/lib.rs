//! Nonlinear levitation dynamics of maglev vehicles: the generated models of
//! four papers and the analysis built on their exact derivatives.

pub mod bytes;
pub mod dde;
pub mod fmi;
pub mod history;
pub mod model;
pub mod models;
pub mod reproduce;
pub mod spectrum;
pub mod scenario;
pub mod equilibrium;
pub mod hopf;
pub mod hassard;
pub mod hurwitz;
pub mod charts;
pub mod orbit;
pub mod ihb;
pub mod floquet;
pub mod critical;

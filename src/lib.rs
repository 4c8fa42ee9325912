//! Nonlinear levitation dynamics of maglev vehicles: models generated from
//! model files with exact derivatives, their analysis, and FMI 2.0 export.
//!
//! Layers, each knowing only the ones above it in this list:
//! - [`dynamics`]: the `Model` trait, the generated models, the delay integrator;
//! - [`analysis`]: equilibria, spectra, Hopf points, harmonic balance, Floquet multipliers;
//! - [`api`]: each analysis as a typed request and its serialisable result;
//! - [`fmi`]: the FMI 2.0 model description and FMU packaging, generic over `Model`;
//! - [`system`]: a vehicle of car bodies on levitation FMUs, as an SSP 1.0 archive;
//! - [`report`]: the reproduction of the four papers and the stability charts.
//!
//! The command line (`src/cli`) is a thin shell over these. Without the
//! default feature `tools`, and with the feature `analysis`, only
//! `dynamics`, `analysis` and the FMI variable layout are built: what the
//! FMU runtime (`maglev-fmu`) needs, its stability outputs included.

#[cfg(feature = "analysis")]
pub mod analysis;
#[cfg(feature = "tools")]
pub mod api;
pub mod dynamics;
pub mod fmi;
#[cfg(feature = "tools")]
pub mod report;
#[cfg(feature = "tools")]
pub mod system;

pub use dynamics::model::Model;

/// The version and the commit this is built from, `0.1.0 (commit 1a2b3c4d5e6f)`:
/// what `maglev --version` prints and every generated file's tool names.
pub const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("MAGLEV_COMMIT"), ")");

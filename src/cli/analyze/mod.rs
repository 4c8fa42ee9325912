//! `maglev analyze ...`: bifurcation analysis, one module per analysis.

pub mod branch;
pub mod critical;
pub mod cycle_curve;
pub mod equilibria;
pub mod floquet;
pub mod hopf;
pub mod hopf_curve;
pub mod ihb;
pub mod stability;

use super::CliError;

/// Bifurcation analysis.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Whether the equilibrium is asymptotically stable, by its rightmost characteristic root.
    Stability(stability::Args),
    /// Periodic responses of a forced model by harmonic balance along the forcing frequency.
    Ihb(ihb::Args),
    /// Floquet multipliers of the periodic response of a forced model, or of the periodic orbit
    /// of an autonomous one near a Hopf point in --param, by two discretisations.
    Floquet(floquet::Args),
    /// The delay at which the periodic response of a forced model loses stability (Floquet), or
    /// at which the equilibrium of an autonomous model does (Hopf).
    CriticalDelay(critical::Args),
    /// Hopf points of the equilibrium in one parameter, with the normal form of the cycle.
    Hopf(hopf::Args),
    /// The branch of equilibria in one parameter through folds: each equilibrium's unstable
    /// roots and rightmost root, its folds, Hopf points (frequency, l1) and branch points.
    Equilibria(equilibria::Args),
    /// The branch of periodic orbits from a Hopf point, continued in its parameter: period,
    /// amplitudes, Floquet multipliers, stability, folds, period doublings, tori, where the
    /// orbit leaves the model's domain and why the branch ends.
    Branch(branch::Args),
    /// A Hopf curve in two parameters by continuation of the characteristic equation, with the
    /// first Lyapunov coefficient along it and its Bautin (generalised Hopf) points.
    HopfCurve(hopf_curve::Args),
    /// A curve of folds of cycles or period doublings in two parameters: the first such point
    /// of the branch in P1 continued in (P1, P2), with each point's period and critical
    /// Floquet multiplier.
    CycleCurve(cycle_curve::Args),
}

impl Command {
    pub fn run(&self) -> Result<(), CliError> {
        match self {
            Command::Stability(a) => a.run(),
            Command::Ihb(a) => a.run(),
            Command::Floquet(a) => a.run(),
            Command::CriticalDelay(a) => a.run(),
            Command::Hopf(a) => a.run(),
            Command::Equilibria(a) => a.run(),
            Command::Branch(a) => a.run(),
            Command::HopfCurve(a) => a.run(),
            Command::CycleCurve(a) => a.run(),
        }
    }
}

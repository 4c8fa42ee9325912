//! The `maglev` command line: parses the arguments and hands each subcommand
//! to its module in `cli/`, a thin shell over the library.

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "maglev", version, about = "Maglev levitation dynamics: generated models, analysis, FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check a model file: parse, resolve, differentiate; errors with file:line:col.
    Check(cli::check::Args),
    /// Print the Rust code generated for a model file.
    Gen(cli::gen::Args),
    /// Recompute the papers' numbers from the generated models, and write the stability charts.
    Reproduce(cli::reproduce::Args),
    /// List the built-in models and their variants.
    Models(cli::models::Args),
    /// Build FMI 2.0 Co-Simulation FMUs.
    #[command(subcommand)]
    Fmu(cli::fmu::Command),
    /// A vehicle as an SSP 1.0 system of FMUs.
    #[command(subcommand)]
    Ssp(cli::ssp::Command),
    /// Bifurcation analysis.
    #[command(subcommand)]
    Analyze(cli::analyze::Command),
    /// Simulate a model from its equilibrium (or a state set with --set) by the method of steps.
    Simulate(cli::simulate::Args),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Check(a) => a.run(),
        Command::Gen(a) => a.run(),
        Command::Reproduce(a) => a.run(),
        Command::Models(a) => a.run(),
        Command::Fmu(c) => c.run(),
        Command::Ssp(c) => c.run(),
        Command::Analyze(c) => c.run(),
        Command::Simulate(a) => a.run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", e.message());
            ExitCode::FAILURE
        }
    }
}

//! The command line: every analysis' JSON and errors, where outputs go,
//! every shell example of the docs run outside the repository, a user's
//! own model file through every command, and docs/reproduction.md equal to
//! what `maglev reproduce` computes now.

#[path = "../support/mod.rs"]
mod support;

mod analyze_cli;
mod docs;
mod equilibrium;
mod outputs;
mod reproduction;
mod user_model;

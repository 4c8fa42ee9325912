//! `maglev models`: the built-in models and their variants.

use super::{sayln, CliError};

/// List the built-in models and their variants.
#[derive(clap::Args, Debug)]
pub struct Args {}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        for m in maglev::dynamics::models::ALL {
            let i = m.info();
            sayln!(
                "{:<24} {} states, {} delays, {} inputs  {}",
                i.full_name(),
                i.n_states(),
                i.n_delays(),
                i.inputs.len(),
                i.description
            );
        }
        Ok(())
    }
}

//! `maglev models`: the built-in models and their variants.

use maglev::api::models::ModelSummary;

use super::{print_json, sayln, CliError};

/// List the built-in models and their variants.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print every model's parameters, states, inputs and outputs (with units) as JSON.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        if self.json {
            let all: Vec<ModelSummary> =
                maglev::dynamics::models::ALL.iter().map(|m| ModelSummary::of(m.info())).collect();
            print_json(&all);
            return Ok(());
        }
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

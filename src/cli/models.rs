//! `maglev models`: the built-in models and their variants.

use maglev::api::models::ModelSummary;

use super::{print_json, sayln, CliError};

/// List the built-in models and their variants.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Print every model's parameters, states, inputs and outputs (with units) as JSON.
    #[arg(long)]
    pub json: bool,
    /// Print the model file of this built-in model (every variant is in it): the start of a
    /// model of one's own (`maglev models --export beam_mode > my_magnet.toml`).
    #[arg(long, value_name = "NAME")]
    pub export: Option<String>,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        if let Some(name) = &self.export {
            if maglev::dynamics::scenario::is_path(name) {
                return Err(CliError::Usage(format!("--export takes a built-in model's name, not the path {name}")));
            }
            let (_, text) = super::model_file(name)?;
            super::say!("{text}");
            return Ok(());
        }
        if self.json {
            let all: Vec<ModelSummary> = maglev::dynamics::models::ALL.iter().map(|m| ModelSummary::of(*m)).collect();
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

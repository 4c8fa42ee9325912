//! `maglev analyze stability`: the rightmost characteristic root of the equilibrium.

use crate::cli::{print_json, sayln, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON instead of a sentence.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let sc = self.model.scenario()?;
        let s = maglev::api::stability::run(sc.model, &sc.params)?;
        if self.json {
            print_json(&s);
            return Ok(());
        }
        let name = sc.model.info().full_name();
        match s.rightmost {
            Some([re, im]) => sayln!(
                "The equilibrium of {name} is {}: rightmost characteristic root {re:.9e} {im:+.9e}i (1/s, rad/s)",
                if s.stable { "asymptotically stable" } else { "unstable" }
            ),
            None => sayln!("{name} has no equilibrium at these parameters"),
        }
        Ok(())
    }
}

//! `maglev reproduce`: the papers' numbers recomputed, and the charts.

use super::{say, CliError};

/// Recompute the papers' numbers from the generated models, and write the stability charts.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder for the charts (CSV and SVG).
    #[arg(long, default_value = "out/figures")]
    pub figures: String,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        say!("{}", maglev::report::report());
        say!("{}", maglev::report::figures(std::path::Path::new(&self.figures))?);
        Ok(())
    }
}

//! `maglev gen FILE.toml`: the Rust code generated for a model file.

use super::{say, CliError};

/// Print the Rust code generated for a model file.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Path to a model description (TOML).
    pub file: String,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let g = maglev_gen::generate_file(&self.file)?;
        say!("{}", g.code);
        Ok(())
    }
}

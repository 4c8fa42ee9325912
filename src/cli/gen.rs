//! `maglev gen FILE.toml`: the Rust code generated for a model file.

use super::{say, CliError};

/// Print the Rust code generated for a model file.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A model file (TOML), or a built-in model's name (its embedded model file).
    pub file: String,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let g = if maglev::dynamics::scenario::is_path(&self.file) {
            // the generator's own messages (file:line:col) for a file
            maglev_gen::generate_file(&self.file)?
        } else {
            let (path, text) = super::model_file(&self.file)?;
            maglev_gen::generate_str(&path, &text)?
        };
        say!("{}", g.code);
        Ok(())
    }
}

//! `maglev reproduce`: the papers' numbers recomputed, and the charts.

use super::{say, CliError};

/// Recompute the papers' numbers from the generated models, and write the stability charts.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Folder for the charts (CSV and SVG).
    #[arg(long, default_value = "out/figures")]
    pub figures: String,
    /// Also write the report with the charts' findings as Markdown to this file
    /// (the project keeps it as docs/reproduction.md).
    #[arg(long, value_name = "FILE")]
    pub markdown: Option<String>,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let mut report = maglev::report::report();
        say!("{}", report.text());
        let figures = maglev::report::figures(std::path::Path::new(&self.figures))?;
        say!("{}", figures.text());
        if let Some(path) = &self.markdown {
            report.append(figures);
            super::write_output(path, &report.markdown())?;
            eprintln!("wrote {path}");
        }
        Ok(())
    }
}

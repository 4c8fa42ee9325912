//! `maglev fmu build | cross-check`: FMI 2.0 Co-Simulation FMUs.

use std::path::{Path, PathBuf};

use maglev::dynamics::model::Model;
use maglev::fmi::package::{build_fmu, default_binary};

use super::{sayln, CliError};

/// Build FMI 2.0 Co-Simulation FMUs.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Write a cross-check tree (fmi-cross-check layout) with reference results for every FMU.
    CrossCheck(CrossCheck),
    /// Write DIR/<modelIdentifier>.fmu for a model file (every variant) or for every model (--all).
    Build(Build),
}

impl Command {
    pub fn run(&self) -> Result<(), CliError> {
        match self {
            Command::CrossCheck(a) => a.run(),
            Command::Build(a) => a.run(),
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct CrossCheck {
    /// Root of the vendor tree.
    #[arg(long, default_value = "out/cross-check")]
    pub out: String,
    /// The maglev-fmu shared library (default: libmaglev_fmu.so next to this executable).
    #[arg(long)]
    pub binary: Option<String>,
}

impl CrossCheck {
    pub fn run(&self) -> Result<(), CliError> {
        let binary = self.binary.as_ref().map(PathBuf::from).unwrap_or_else(default_binary);
        let dirs = maglev::fmi::crosscheck::write_tree(maglev::dynamics::models::ALL, &binary, Path::new(&self.out))?;
        for d in dirs {
            sayln!("{}", d.display());
        }
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct Build {
    /// A built-in model's name, or the path of a model file (its FMU carries the file).
    pub model: Option<String>,
    /// Build every model and variant.
    #[arg(long)]
    pub all: bool,
    /// Output folder.
    #[arg(long, default_value = "out/fmus")]
    pub out: String,
    /// The maglev-fmu shared library (default: libmaglev_fmu.so next to this executable).
    #[arg(long)]
    pub binary: Option<String>,
}

impl Build {
    pub fn run(&self) -> Result<(), CliError> {
        let binary = self.binary.as_ref().map(PathBuf::from).unwrap_or_else(default_binary);
        let selected: Vec<&'static dyn Model> = match (&self.model, self.all) {
            (None, true) => maglev::dynamics::models::ALL.to_vec(),
            (Some(m), false) if maglev::dynamics::scenario::is_path(m) => maglev::dynamics::runtime::load(Path::new(m))
                .map_err(|e| CliError::Usage(e.to_string()))?
                .into_iter()
                .map(|m| m as &'static dyn Model)
                .collect(),
            (Some(m), false) => {
                let name = maglev::dynamics::scenario::find_model(m, None)?.info().name;
                maglev::dynamics::models::ALL.iter().copied().filter(|x| x.info().name == name).collect()
            }
            _ => return Err(CliError::Usage("give a model file or --all".into())),
        };
        for m in selected {
            sayln!("{}", build_fmu(m, &binary, Path::new(&self.out))?.display());
        }
        Ok(())
    }
}

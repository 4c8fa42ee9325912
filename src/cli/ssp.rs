//! `maglev ssp build`: a vehicle as an SSP 1.0 archive of FMUs.

use std::path::Path;

use maglev::dynamics::scenario::{find_model, parse_assignment};
use maglev::system::vehicle::{self, Class, Options, VehicleError};

use super::fmu::BinaryArgs;
use super::{flag, sayln, CliError};

/// Systems of FMUs as SSP 1.0 archives.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Write a train of N cars, each a car body on four levitation-point FMUs over a track
    /// input, as an SSP 1.0 archive (SystemStructure.ssd and the FMUs in resources/).
    Build(Build),
}

impl Command {
    pub fn run(&self) -> Result<(), CliError> {
        match self {
            Command::Build(a) => a.run(),
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct Build {
    /// The magnet model of every levitation point (needs states z, dz; inputs z_h, dz_h, F_ext;
    /// parameter F_ext0): a built-in name or a model file.
    #[arg(long, default_value = "beam_mode")]
    pub magnet: String,
    /// The car-body model (inputs z_m1..4, dz_m1..4; outputs F1..4; parameters M, g, x1..4, z_ref1..4).
    #[arg(long, default_value = "car_body")]
    pub vehicle: String,
    /// The track input (outputs z_h1..4, dz_h1..4).
    #[arg(long, default_value = "rail_step")]
    pub track: String,
    /// Cars in the train.
    #[arg(long, default_value_t = 1)]
    pub cars: usize,
    /// [magnet.|body.|track.]NAME=VALUE for a parameter or an input's start (repeatable); a bare
    /// NAME goes to the first of magnet, body, track that has it. The magnets' F_ext0 follows the
    /// body's mass unless set.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Speed of the train, m/s (the delays between the levitation points' track inputs).
    #[arg(long, default_value_t = 100.0)]
    pub speed: f64,
    /// Distance between the centres of neighbouring cars, m.
    #[arg(long, default_value_t = 25.0)]
    pub car_length: f64,
    /// Stop time of the default experiment, s.
    #[arg(long, default_value_t = 3.0)]
    pub stop: f64,
    /// The SSP file to write.
    #[arg(long)]
    pub out: String,
    #[command(flatten)]
    pub binaries: BinaryArgs,
}

fn class(prefix: &str) -> Option<Class> {
    [Class::Magnet, Class::Body, Class::Track].into_iter().find(|c| c.name() == prefix)
}

impl Build {
    pub fn run(&self) -> Result<(), CliError> {
        crate::cli::distinct_from_inputs(&[("--out", Some(&self.out))], &[&self.magnet, &self.vehicle, &self.track])?;
        let mut sets = Vec::new();
        for s in &self.set {
            let (name, value) = parse_assignment(s)?;
            let (c, n) = match name.split_once('.') {
                Some((p, n)) if class(p).is_some() => (class(p), n.to_string()),
                _ => (None, name),
            };
            sets.push((c, n, value));
        }
        let opts = Options {
            magnet: find_model(&self.magnet, None)?,
            body: find_model(&self.vehicle, None)?,
            track: find_model(&self.track, None)?,
            cars: self.cars,
            sets,
            speed: self.speed,
            car_length: self.car_length,
            stop: self.stop,
        };
        let sys = vehicle::vehicle(&opts).map_err(|e| match e {
            VehicleError::Invalid { field, message } => CliError::Usage(format!("{} {message}", flag(field))),
            e => CliError::Usage(e.to_string()),
        })?;
        let path = maglev::system::ssd::write_ssp(&sys, &self.binaries.binaries(), Path::new(&self.out))?;
        sayln!("{}", path.display());
        eprintln!("{}: {} components, {} connections", sys.name, sys.components.len(), sys.connections.len());
        Ok(())
    }
}

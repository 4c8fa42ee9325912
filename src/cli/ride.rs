//! `maglev ride RUN.csv`: the gaps and the ride comfort of a recorded run
//! (a thin shell over [`maglev::api::ride`]).

use maglev::api::ride::{RideRequest, Run};

use super::{print_json, sayln, CliError};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// A run as CSV: a header, the time (s) in the first column, signals named
    /// `component.variable` (a vehicle SSP's `car1_magnet1.gap`, `car1_body.a_c`).
    pub file: String,
    /// A gap column (m) to measure (repeatable); default every `car<k>_magnet<j>.gap`.
    #[arg(long = "gap", value_name = "COLUMN")]
    pub gaps: Vec<String>,
    /// A vertical acceleration column (m/s^2) to judge (repeatable); default every `car<k>_body.a_c`.
    #[arg(long = "acceleration", value_name = "COLUMN")]
    pub accelerations: Vec<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let text = std::fs::read_to_string(&self.file)
            .map_err(|e| CliError::Usage(format!("cannot read the run {}: {e}", self.file)))?;
        let run = Run::from_csv(&self.file, &text).map_err(|e| CliError::Usage(e.to_string()))?;
        let req = RideRequest { gaps: self.gaps.clone(), accelerations: self.accelerations.clone() };
        let r = req.run(&run).map_err(|e| CliError::Usage(e.to_string()))?;
        if self.json {
            print_json(&r);
            return Ok(());
        }
        sayln!("{}: {} samples over {} s", r.file, r.samples, r.duration_s);
        for car in &r.cars {
            sayln!("{}", car.car);
            for g in &car.gaps {
                let s = &g.stats;
                sayln!(
                    "  {:<24} gap mean {:.4} mm  RMS {:.4} mm  min {:.4} mm at {:.3} s",
                    g.column,
                    1e3 * s.mean_m,
                    1e3 * s.rms_m,
                    1e3 * s.min_m,
                    s.t_min_s
                );
            }
            for c in &car.comfort {
                sayln!(
                    "  {:<24} RMS {:.4} m/s^2  W_k-weighted RMS {:.4} m/s^2  Sperling Wz {:.3}",
                    c.column,
                    c.rms_m_s2,
                    c.weighted_rms_m_s2,
                    c.sperling_wz
                );
            }
        }
        Ok(())
    }
}

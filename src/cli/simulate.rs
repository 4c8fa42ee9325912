//! `maglev simulate`: a model integrated by the method of steps.

use maglev::api::simulate::{SimulateRequest, MAX_ROWS};
use maglev::dynamics::dde::Simulator;

use super::{distinct_from_inputs, say, CliError, ModelArgs};

/// Simulate a model from its equilibrium (or a state set with --set) by the method of steps.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// End time, s.
    #[arg(long)]
    pub stop: f64,
    /// Output interval, s.
    #[arg(long, default_value_t = SimulateRequest::default().dt)]
    pub dt: f64,
    /// Relative tolerance of the adaptive Dormand-Prince method.
    #[arg(long, default_value_t = SimulateRequest::default().rtol)]
    pub rtol: f64,
    /// Absolute tolerance (SI units of the states).
    #[arg(long, default_value_t = SimulateRequest::default().atol)]
    pub atol: f64,
    /// Use fixed-step RK4 with this step (s) instead.
    #[arg(long)]
    pub rk4: Option<f64>,
    /// Write the trajectory (time, states, outputs) to this CSV file (streamed row by row).
    #[arg(long)]
    pub csv: Option<String>,
    /// The most output rows (stop / dt) a run may have.
    #[arg(long, default_value_t = MAX_ROWS)]
    pub max_rows: u64,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        use std::io::Write;
        distinct_from_inputs(&[("--csv", self.csv.as_deref())], &[&self.model.model])?;
        let sc = self.model.scenario()?;
        let req = SimulateRequest {
            stop: self.stop,
            dt: self.dt,
            rtol: self.rtol,
            atol: self.atol,
            rk4: self.rk4,
            max_rows: self.max_rows,
            // the rows are streamed, not kept
            max_bytes: u64::MAX,
        };
        let steps = req.grid()?.steps;
        let info = sc.model.info();
        let mut header = vec!["time [s]".to_string()];
        header.extend(info.states.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
        header.extend(info.outputs.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
        // rows are streamed to the CSV file; only the last quarter's range is kept
        let mut csv = match &self.csv {
            Some(path) => {
                let mut w = maglev::report::output::open(std::path::Path::new(path))
                    .map_err(|e| CliError::Write(path.clone(), e))?;
                writeln!(w, "{}", header.join(",")).map_err(|e| CliError::Write(path.clone(), e))?;
                Some((w, path.clone()))
            }
            None => None,
        };
        // the range of every column over the last quarter of the rows: kept per block of
        // `block` rows (exact up to 4096 rows, else to a block of the run's 1/4096)
        let block = (steps + 1).div_ceil(4096).max(1);
        let mut blocks: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut last = Vec::new();
        let mut rows = 0usize;
        let mut record = |sim: &mut Simulator, k: usize| -> Result<(), CliError> {
            let mut r = vec![sim.time()];
            r.extend_from_slice(sim.state());
            r.extend(sim.outputs());
            if let Some((w, path)) = csv.as_mut() {
                let line = r.iter().map(|v| format!("{v:.12e}")).collect::<Vec<_>>().join(",");
                writeln!(w, "{line}").map_err(|e| CliError::Write(path.clone(), e))?;
            }
            if k.is_multiple_of(block) {
                blocks.push(vec![(f64::INFINITY, f64::NEG_INFINITY); r.len()]);
            }
            if let Some(b) = blocks.last_mut() {
                for (m, v) in b.iter_mut().zip(&r) {
                    *m = (m.0.min(*v), m.1.max(*v));
                }
            }
            rows += 1;
            last = r;
            Ok(())
        };
        let run = req.run(&sc, &mut record)?;
        let sim = run.sim;
        // with the rows on standard output (`--csv -`) the summary goes to standard error
        let piped = self.csv.as_deref() == Some("-");
        if let Some((mut w, path)) = csv {
            w.flush().map_err(|e| CliError::Write(path.clone(), e))?;
            if !piped {
                eprintln!("wrote {rows} rows to {path}");
            }
        }
        let mut summary = format!(
            "{} from t = 0 to {} s ({} accepted steps, {} rejected)\n",
            info.full_name(),
            maglev::dynamics::number::shown(sim.time()),
            sim.stats.accepted,
            sim.stats.rejected
        );
        let tail = &blocks[(rows * 3 / 4) / block..];
        for (j, h) in header.iter().enumerate().skip(1) {
            let (lo, hi) =
                tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r[j].0), b.max(r[j].1)));
            summary.push_str(&format!(
                "  {h:<28} final {:>14.6e}   last quarter: min {:>14.6e} max {:>14.6e}\n",
                last[j], lo, hi
            ));
        }
        if piped {
            eprint!("{summary}");
        } else {
            say!("{summary}");
        }
        match run.failure {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }
}

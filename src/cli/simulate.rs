//! `maglev simulate`: a model integrated by the method of steps.

use maglev::dynamics::dde::{Method, Options, Simulator};

use super::{sayln, CliError, ModelArgs};

/// Simulate a model from its equilibrium (or a state set with --set) by the method of steps.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// End time, s.
    #[arg(long)]
    pub stop: f64,
    /// Output interval, s.
    #[arg(long, default_value_t = 1e-3)]
    pub dt: f64,
    /// Relative tolerance of the adaptive Dormand-Prince method.
    #[arg(long, default_value_t = 1e-6)]
    pub rtol: f64,
    /// Absolute tolerance (SI units of the states).
    #[arg(long, default_value_t = 1e-9)]
    pub atol: f64,
    /// Use fixed-step RK4 with this step (s) instead.
    #[arg(long)]
    pub rk4: Option<f64>,
    /// Write the trajectory (time, states, outputs) to this CSV file.
    #[arg(long)]
    pub csv: Option<String>,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        use std::io::Write;
        let sc = self.model.scenario()?;
        let model = sc.model;
        let positive = |v: f64| v > 0.0 && v.is_finite();
        if !positive(self.stop) || !positive(self.dt) {
            return Err(CliError::Usage(format!("--stop ({}) and --dt ({}) must be positive", self.stop, self.dt)));
        }
        let method = match self.rk4 {
            Some(step) => Method::Rk4 { step },
            None => Method::Dopri5,
        };
        let opts = Options { method, rtol: self.rtol, atol: self.atol, ..Options::default() };
        let mut sim = Simulator::new(model, &sc.params, &sc.x0, 0.0, opts)?;
        sim.set_inputs(&sc.inputs)?;
        let info = model.info();
        let mut rows = Vec::new();
        let record = |sim: &mut Simulator, rows: &mut Vec<Vec<f64>>| {
            let mut r = vec![sim.time()];
            r.extend_from_slice(sim.state());
            r.extend(sim.outputs());
            rows.push(r);
        };
        record(&mut sim, &mut rows);
        let steps = (self.stop / self.dt).round() as usize;
        let mut failure = None;
        for k in 1..=steps {
            let t = (k as f64 * self.dt).min(self.stop);
            if let Err(e) = sim.advance(t) {
                failure = Some(e);
                break;
            }
            record(&mut sim, &mut rows);
        }
        let mut header = vec!["time [s]".to_string()];
        header.extend(info.states.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
        header.extend(info.outputs.iter().map(|s| format!("{} [{}]", s.name, s.unit)));
        if let Some(path) = &self.csv {
            let mut f = std::fs::File::create(path).map_err(|e| CliError::Write(path.clone(), e))?;
            let mut text = header.join(",") + "\n";
            for r in &rows {
                text.push_str(&r.iter().map(|v| format!("{v:.12e}")).collect::<Vec<_>>().join(","));
                text.push('\n');
            }
            f.write_all(text.as_bytes()).map_err(|e| CliError::Write(path.clone(), e))?;
            eprintln!("wrote {} rows to {path}", rows.len());
        }
        sayln!(
            "{} from t = 0 to {} s ({} accepted steps, {} rejected)",
            info.full_name(),
            sim.time(),
            sim.stats.accepted,
            sim.stats.rejected
        );
        let last = rows.last().cloned().unwrap_or_default();
        let tail_from = rows.len() * 3 / 4;
        for (j, h) in header.iter().enumerate().skip(1) {
            let tail: Vec<f64> = rows[tail_from..].iter().map(|r| r[j]).collect();
            let (lo, hi) = tail.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            sayln!("  {h:<28} final {:>14.6e}   last quarter: min {:>14.6e} max {:>14.6e}", last[j], lo, hi);
        }
        match failure {
            Some(e) => Err(e.into()),
            None => Ok(()),
        }
    }
}

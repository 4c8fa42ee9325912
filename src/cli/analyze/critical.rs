//! `maglev analyze critical-delay`: the delay at which a response loses stability.

use maglev::api::critical::CriticalRequest;
use maglev::api::Solution;

use crate::cli::{print_json, range, sayln, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The delay parameter.
    #[arg(long)]
    pub delay: String,
    /// Search range, s (default: 0 to 0.1 s, starting just above 0).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"])]
    pub range: Option<Vec<f64>>,
    /// The forcing-frequency parameter (Hz) of a forced model.
    #[arg(long, default_value_t = CriticalRequest::default().forcing)]
    pub forcing: String,
    /// Grid steps that bracket the crossing.
    #[arg(long, default_value_t = CriticalRequest::default().samples)]
    pub samples: usize,
    /// Chebyshev nodes of the collocation.
    #[arg(long, default_value_t = CriticalRequest::default().nodes)]
    pub nodes: usize,
    /// Also find it with the paper's finite differences (N and 2N stages, extrapolated).
    #[arg(long, value_name = "N")]
    pub check: Option<usize>,
    /// Print JSON instead of a sentence.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let sc = self.model.scenario()?;
        let info = sc.model.info();
        if let Some(n) = self.check {
            eprintln!(
                "with --check: the critical delay is also found with finite differences, N = {n} and {} stages",
                2 * n
            );
        }
        let req = CriticalRequest {
            delay: self.delay.clone(),
            range: range(&self.range),
            forcing: self.forcing.clone(),
            samples: self.samples,
            nodes: self.nodes,
            check: self.check,
        };
        let s = req.run(sc.model, &sc.params)?;
        if self.json {
            print_json(&s);
            return Ok(());
        }
        let (delay, [lo, hi]) = (&self.delay, s.range);
        if s.kind == Solution::ForcedResponse {
            match (s.critical, s.multiplier, &s.amplitude) {
                (Some(c), Some(mu), Some(amp)) => {
                    let first = &info.states[0];
                    sayln!("The periodic response of {} loses stability at {delay} = {c:.9} s", info.full_name());
                    sayln!(
                        "  (largest Floquet multiplier {:.6} {:+.6}i crosses the unit circle; response amplitude {:.6e} {})",
                        mu[0],
                        mu[1],
                        amp[first.name],
                        first.unit
                    );
                    if let Some(fd) = &s.finite_difference {
                        let show = |v: Option<f64>| v.map_or("none in +-2 %".to_string(), |x| format!("{x:.9}"));
                        sayln!(
                            "  finite differences (Wu et al. eqs. 29-32): N = {}: {}, N = {}: {}, extrapolated {} s",
                            fd.stages[0],
                            show(fd.critical[0]),
                            fd.stages[1],
                            show(fd.critical[1]),
                            show(fd.extrapolated)
                        );
                    }
                }
                _ => sayln!(
                    "The periodic response of {} does not lose stability for {delay} in [{lo}, {hi}] s (stable throughout, or unstable from the start)",
                    info.full_name()
                ),
            }
        } else {
            sayln!("{} has no forcing `{}`: its equilibrium is the response.", info.full_name(), self.forcing);
        }
        match (s.equilibrium_critical, s.equilibrium_omega) {
            (Some(c), Some(w)) => sayln!(
                "The equilibrium alone (spectral method) loses stability at {delay} = {c:.9} s, omega = {w:.6} rad/s."
            ),
            _ => sayln!("The equilibrium has no Hopf point for {delay} in [{lo}, {hi}] s."),
        }
        Ok(())
    }
}

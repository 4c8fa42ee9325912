//! `maglev analyze floquet`: Floquet multipliers of a periodic solution, two ways.

use maglev::api::floquet::FloquetRequest;
use maglev::api::Solution;

use crate::cli::{print_json, range, sayln, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The forcing-frequency parameter (Hz) of a forced model.
    #[arg(long, default_value_t = FloquetRequest::default().forcing)]
    pub forcing: String,
    /// For an autonomous model: the parameter of the Hopf point the orbit is born at; the orbit
    /// is reached along its branch (see `maglev analyze branch`).
    #[arg(long)]
    pub param: Option<String>,
    /// With --param: the range in which the Hopf point is sought and the branch runs to the
    /// parameter's value (default: half to one and a half times the value).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// Continue the branch past orbits that violate a constraint of the model (the mathematical
    /// branch outside the physical domain).
    #[arg(long)]
    pub ignore_constraints: bool,
    /// Chebyshev nodes the collocation starts from (raised by half until the printed multipliers
    /// agree to 1e-9 between two counts, at most 64 unless more are given).
    #[arg(long, default_value_t = FloquetRequest::default().nodes)]
    pub nodes: usize,
    /// Cross-check by the paper's finite-difference approximation with this many stages per
    /// delay (also run with twice as many, and extrapolated); most of the run time, so opt-in.
    #[arg(long, value_name = "STAGES", num_args = 0..=1, default_missing_value = "50")]
    pub check: Option<usize>,
    /// How many multipliers to print.
    #[arg(long, default_value_t = FloquetRequest::default().count)]
    pub count: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let sc = self.model.scenario()?;
        let req = FloquetRequest {
            forcing: self.forcing.clone(),
            param: self.param.clone(),
            range: range(&self.range),
            ignore_constraints: self.ignore_constraints,
            nodes: self.nodes,
            check: self.check,
            count: self.count,
        };
        let s = req.run(sc.model, &sc.params)?;
        if self.json {
            print_json(&s);
            return Ok(());
        }
        let info = sc.model.info();
        let what = if s.kind == Solution::Orbit { "periodic orbit" } else { "periodic response" };
        sayln!(
            "Floquet multipliers of the {what} of {} (period {:.6} s, {} harmonics):",
            info.full_name(),
            s.period,
            s.harmonics
        );
        for q in info.states {
            sayln!(
                "  {:<10} amplitude {:.6e} {u}, mean {:.6e} {u}",
                q.name,
                s.amplitude[q.name],
                s.mean[q.name],
                u = q.unit
            );
        }
        sayln!("  {:>4} {:>28} {:>14}", "", "multiplier (Chebyshev)", "modulus");
        for (k, z) in s.multipliers.iter().enumerate() {
            sayln!("  {:>4} {:>28} {:>14.9}", k + 1, format!("{:.9} {:+.9}i", z[0], z[1]), z[0].hypot(z[1]));
        }
        match s.trivial_error {
            Some(e) => sayln!("  trivial multiplier |mu - 1| = {e:.2e}; largest of the others:"),
            None => sayln!("  largest modulus:"),
        }
        sayln!(
            "    Chebyshev collocation, {} nodes:          {:.9} (multipliers to {:.0e}, estimated)",
            s.chebyshev.nodes,
            s.chebyshev.largest,
            s.chebyshev.error.max(1e-16)
        );
        match &s.finite_difference {
            Some(fd) => sayln!(
                "    finite differences (Wu et al. eqs. 29-32), N = {}: {:.9}, N = {}: {:.9}, extrapolated {:.9}",
                fd.stages[0],
                fd.largest[0],
                fd.stages[1],
                fd.largest[1],
                fd.extrapolated
            ),
            None => sayln!("    (cross-check by finite differences: --check [STAGES])"),
        }
        sayln!("  {}", if s.stable { "stable" } else { "unstable" });
        Ok(())
    }
}

//! `maglev analyze hopf`: Hopf points of the equilibrium with their normal forms.

use maglev::api::hopf::{HopfRequest, HopfSummary, Side};
use maglev::api::AnalysisError;

use crate::cli::{print_json, range, sayln, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The bifurcation parameter.
    #[arg(long)]
    pub param: String,
    /// Search range (default: half to twice the parameter's value).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// Parameter samples used to bracket crossings.
    #[arg(long, default_value_t = HopfRequest::default().samples)]
    pub samples: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let sc = self.model.scenario()?;
        let req = HopfRequest { param: self.param.clone(), range: range(&self.range), samples: self.samples };
        let first = req.run(sc.model, &sc.params)?;
        if self.json {
            print_json(&first);
            return Ok(());
        }
        let info = sc.model.info();
        let unit = info.params[info.param(&self.param).map_err(AnalysisError::from)?].unit;
        for h in std::iter::once(&first).chain(&first.others) {
            table(h, info, unit);
        }
        Ok(())
    }
}

fn table(h: &HopfSummary, info: &maglev::dynamics::model::ModelInfo, unit: &str) {
    sayln!("Hopf point of {} in {} [{}]", info.full_name(), h.param, unit);
    sayln!("  {:<28} {:.9} {unit}", "critical value", h.critical);
    sayln!(
        "  {:<28} {:.6} rad/s ({:.6} Hz)",
        "crossing frequency omega",
        h.omega,
        h.omega / (2.0 * std::f64::consts::PI)
    );
    sayln!("  {:<28} {:.6} s", "period at the crossing", h.period);
    sayln!("  {:<28} {:.6e} {:+.6e}i per {unit}", "d lambda / d param", h.dlambda_dparam[0], h.dlambda_dparam[1]);
    sayln!("  {:<28} {:.6e} {:+.6e}i", "c1", h.c1[0], h.c1[1]);
    sayln!("  {:<28} {:.6e} s", "l1 = Re c1 / omega", h.l1);
    if h.side == Side::None {
        sayln!("  {:<28} {} (l1 = 0: the cubic normal form predicts no cycle)", "direction", h.direction.name());
    } else {
        sayln!("  {:<28} {} (cycle {} the critical value)", "direction", h.direction.name(), h.side);
        sayln!("  {:<28} {:.6e} s per {unit}", "dT / d param on the cycle", h.period_slope);
        sayln!("  half peak-to-peak amplitude ~ coefficient * sqrt(|{} - {:.6}|):", h.param, h.critical);
        for s in info.states {
            sayln!("    {:<26} {:.6e} {} per sqrt({unit})", s.name, h.amplitude[s.name], s.unit);
        }
    }
    sayln!("  normalisation: {}", h.normalization);
}

//! `maglev analyze branch`: the branch of periodic orbits from a Hopf point.

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::Path;

use maglev::api::branch::{BranchRequest, BranchSummary, Origin};
use maglev::api::AnalysisError;
use maglev::dynamics::number::shown;
use maglev::report::charts::{self, Mark};

use crate::cli::{distinct_from_inputs, print_json, range, sayln, stdout_taken, write_output, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The continuation parameter (its Hopf point nearest to the current value starts the branch).
    #[arg(long)]
    pub param: String,
    /// The parameter's range: the Hopf point is sought in it and the branch ends at its ends
    /// (default: half to one and a half times the parameter's value).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// Start from the N-th Hopf point of the range (1: the lowest) instead of the one nearest the
    /// parameter's value.
    #[arg(long, value_name = "N")]
    pub hopf: Option<usize>,
    /// Continue past orbits that violate a constraint of the model (the mathematical branch
    /// outside the physical domain); the first violation is still reported.
    #[arg(long)]
    pub ignore_constraints: bool,
    /// Chebyshev nodes the Floquet collocation (delay models) starts from;
    /// raised until the multipliers' estimated error is within 1e-9.
    #[arg(long, default_value_t = BranchRequest::default().nodes)]
    pub nodes: usize,
    /// Where the branch is born: `hopf`, or `period-doubling` (the branch of doubled period
    /// switched onto at the first period doubling of the branch from the Hopf point).
    #[arg(long = "from", value_name = "hopf|period-doubling", default_value = "hopf", value_parser = origin)]
    pub origin: Origin,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the branch as CSV (one row per orbit).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Also draw the amplitude of the first state against the parameter as SVG.
    #[arg(long, value_name = "FILE")]
    pub svg: Option<String>,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let outputs = [("--csv", self.csv.as_ref()), ("--svg", self.svg.as_ref())];
        let piped = stdout_taken(&outputs, self.json)?;
        distinct_from_inputs(&outputs.map(|(f, p)| (f, p.map(String::as_str))), &[&self.model.model])?;
        let sc = self.model.scenario()?;
        let tty = std::io::stderr().is_terminal();
        let req = BranchRequest {
            param: self.param.clone(),
            range: range(&self.range),
            hopf: self.hopf,
            ignore_constraints: self.ignore_constraints,
            nodes: self.nodes,
            origin: self.origin,
        };
        let (s, _) = req.run(sc.model, &sc.params, |n| {
            if tty && n % 10 == 0 {
                eprint!("\r  {n} orbits");
            }
        })?;
        if tty {
            eprint!("\r");
        }
        let info = sc.model.info();
        let unit = info.params[info.param(&self.param).map_err(AnalysisError::from)?].unit;
        if let Some(path) = &self.csv {
            write_csv(path, &s)?;
        }
        if let Some(path) = &self.svg {
            let state = &info.states[0];
            let series: charts::Branch =
                s.points.iter().map(|o| (o.param, Some(o.amplitude[state.name]), o.stable)).collect();
            // special points on the curve, at the amplitude interpolated there
            let marks: Vec<Mark> = s
                .special
                .iter()
                .filter_map(|sp| {
                    let near = s
                        .points
                        .iter()
                        .min_by(|a, b| (a.param - sp.param).abs().total_cmp(&(b.param - sp.param).abs()))?;
                    Some((sp.param, near.amplitude[state.name], format!(" {}", sp.kind)))
                })
                .collect();
            charts::branches_svg_marked(
                Path::new(path),
                &format!("periodic orbits of {} from the Hopf point in {}", info.full_name(), s.param),
                &format!("{} [{unit}]", s.param),
                &format!("half peak-to-peak amplitude of {} [{}]", state.name, state.unit),
                &[(state.name.to_string(), series)],
                &marks,
            )?;
        }
        if self.json {
            print_json(&s);
        } else if !piped {
            table(&s, info, unit);
        }
        Ok(())
    }
}

/// `--from`'s value by its serialised name.
fn origin(text: &str) -> Result<Origin, String> {
    serde_json::from_value(serde_json::Value::String(text.into())).map_err(|_| match text {
        "torus" => "`torus`: a torus (Neimark-Sacker) point gives birth to an invariant torus, quasi-periodic \
                    motion, not to a branch of periodic orbits, so there is none to switch onto (hopf or \
                    period-doubling)"
            .to_string(),
        _ => format!("`{text}` is not a place a branch is born: hopf or period-doubling"),
    })
}

fn write_csv(path: &str, s: &BranchSummary) -> Result<(), CliError> {
    let states: Vec<&String> = s.points.first().map(|o| o.amplitude.keys().collect()).unwrap_or_default();
    let mut text = format!("{},period,harmonics,accuracy", s.param);
    for st in &states {
        let _ = write!(text, ",amplitude.{st}");
    }
    text.push_str(",largest,trivial_error,stable,reliable,margin\n");
    for o in &s.points {
        let _ = write!(text, "{},{},{},{:e}", o.param, o.period, o.harmonics, o.accuracy);
        for st in &states {
            let _ = write!(text, ",{}", o.amplitude[*st]);
        }
        let margin = o.margin.map(|m| m.to_string()).unwrap_or_default();
        let _ = writeln!(text, ",{},{:e},{},{},{margin}", o.largest, o.trivial_error, o.stable as u8, o.reliable as u8);
    }
    write_output(path, &text)
}

fn table(s: &BranchSummary, info: &maglev::dynamics::model::ModelInfo, unit: &str) {
    sayln!(
        "Periodic orbits of {} from the Hopf point at {} = {:.9} {unit} ({}, period {:.6} s):",
        info.full_name(),
        s.param,
        s.hopf.critical,
        s.hopf.direction,
        s.hopf.period
    );
    if let Some(sw) = &s.switched {
        sayln!(
            "  switched at the period doubling at {} = {} {unit} (period {:.6} s): orbits of twice its period",
            s.param,
            shown(sw.param),
            sw.period
        );
    }
    let mut head = format!("  {:>16} {:>14} {:>3}", format!("{} [{unit}]", s.param), "period [s]", "N");
    for q in info.states {
        let _ = write!(head, " {:>13}", format!("{} [{}]", q.name, q.unit));
    }
    sayln!("{head} {:>10} {:>9} {:>7}", "|mu|max", "|mu1-1|", "stable");
    // at most about 40 rows: every k-th orbit and the last
    let k = s.points.len().div_ceil(40).max(1);
    for (i, o) in s.points.iter().enumerate() {
        if i % k != 0 && i + 1 != s.points.len() {
            continue;
        }
        let mut row = format!("  {:>16.9} {:>14.9} {:>3}", o.param, o.period, o.harmonics);
        for q in info.states {
            let _ = write!(row, " {:>13.6e}", o.amplitude[q.name]);
        }
        let stable = match (o.reliable, o.stable) {
            (false, _) => "?",
            (true, true) => "yes",
            (true, false) => "no",
        };
        sayln!("{row} {:>10.6} {:>9.1e} {:>7}", o.largest, o.trivial_error, stable);
    }
    sayln!("  amplitudes: half peak-to-peak; N: harmonics; |mu|max: largest nontrivial Floquet multiplier");
    if let Some(c) = &s.collocation {
        let verdict = if c.met {
            "within 1e-9".to_string()
        } else if c.error <= c.floor {
            format!(
                "NOT within 1e-9: the trivial multiplier is {:.1e} from 1, an error of the orbit and the time stepping that more nodes do not remove",
                c.floor
            )
        } else {
            "NOT within 1e-9 at the most nodes allowed".to_string()
        };
        sayln!(
            "  multipliers by Chebyshev collocation at {} nodes, estimated error {:.1e} ({verdict}; from {} to {} nodes at {} orbits)",
            c.nodes,
            c.error,
            c.nodes / 2,
            c.nodes,
            c.checked
        );
    }
    if s.points.iter().any(|o| !o.reliable) {
        sayln!("  ?: multipliers not trusted (trivial multiplier more than 1e-4 from 1: the model is nearly singular on the orbit)");
    }
    for sp in &s.special {
        let mu = sp.multiplier.map(|z| format!(", multiplier {:.6} {:+.6}i", z[0], z[1])).unwrap_or_default();
        sayln!(
            "  {} at {} = {} {unit} (period {:.6} s{mu}): {}",
            sp.kind,
            s.param,
            shown(sp.param),
            sp.period,
            sp.detail
        );
    }
    sayln!(
        "  {} orbits; the branch ends at {} = {} {unit}: {}",
        s.points.len(),
        s.param,
        shown(s.end.param),
        s.end.message
    );
}

//! `maglev analyze equilibria`: the branch of equilibria in one parameter.

use std::fmt::Write as _;
use std::path::Path;

use maglev::api::equilibria::{EquilibriaRequest, EquilibriaSummary};
use maglev::api::AnalysisError;
use maglev::dynamics::model::ModelInfo;
use maglev::dynamics::number::shown;
use maglev::report::charts::{self, Mark};

use crate::cli::{distinct_from_inputs, print_json, range, sayln, stdout_taken, write_output, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The continuation parameter; the branch starts at the equilibrium at its value.
    #[arg(long)]
    pub param: String,
    /// The parameter's range, which must hold its value (default: half to one and a half times
    /// the value).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// The state the SVG draws (default: the first).
    #[arg(long, value_name = "NAME")]
    pub state: Option<String>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the branch as CSV (one row per equilibrium).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Also draw a state against the parameter as SVG (thick where stable, special points marked).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<String>,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let outputs = [("--csv", self.csv.as_ref()), ("--svg", self.svg.as_ref())];
        let piped = stdout_taken(&outputs, self.json)?;
        distinct_from_inputs(&outputs.map(|(f, p)| (f, p.map(String::as_str))), &[&self.model.model])?;
        let sc = self.model.scenario()?;
        let info = sc.model.info();
        let state = match &self.state {
            Some(name) => info.state_index(name).ok_or_else(|| {
                AnalysisError::invalid(
                    "state",
                    format!(
                        "= {name} is not a state of {} (its states: {})",
                        info.full_name(),
                        info.states.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
                    ),
                )
            })?,
            None => 0,
        };
        let req = EquilibriaRequest { param: self.param.clone(), range: range(&self.range) };
        let s = req.run(sc.model, &sc.params)?;
        let unit = info.params[info.param(&self.param).map_err(AnalysisError::from)?].unit;
        // a value's unit after it, where it has one
        let after = if unit.is_empty() || unit == "1" { String::new() } else { format!(" {unit}") };
        if let Some(path) = &self.csv {
            write_csv(path, &s, info)?;
        }
        if let Some(path) = &self.svg {
            let st = &info.states[state];
            let series: charts::Branch = s.points.iter().map(|q| (q.param, Some(q.state[st.name]), q.stable)).collect();
            let marks: Vec<Mark> =
                s.special.iter().map(|sp| (sp.param, sp.state[st.name], format!(" {}", sp.kind))).collect();
            charts::equilibria_svg(
                Path::new(path),
                &format!("equilibria of {} in {}", info.full_name(), s.param),
                &format!("{} [{unit}]", s.param),
                &format!("{} [{}]", st.name, st.unit),
                &[(st.name.to_string(), series)],
                &marks,
            )?;
        }
        if self.json {
            print_json(&s);
        } else if !piped {
            table(&s, info, unit, &after);
        }
        Ok(())
    }
}

fn write_csv(path: &str, s: &EquilibriaSummary, info: &ModelInfo) -> Result<(), CliError> {
    let mut text = s.param.clone();
    for st in info.states {
        let _ = write!(text, ",{}", st.name);
    }
    text.push_str(",unstable,stable,rightmost_re,rightmost_im\n");
    for q in &s.points {
        let _ = write!(text, "{}", q.param);
        for st in info.states {
            let _ = write!(text, ",{}", q.state[st.name]);
        }
        let unstable = q.unstable.map(|u| u.to_string()).unwrap_or_default();
        let (re, im) = q.rightmost.map_or((String::new(), String::new()), |z| (z[0].to_string(), z[1].to_string()));
        let _ = writeln!(text, ",{unstable},{},{re},{im}", q.stable as u8);
    }
    write_output(path, &text)
}

fn table(s: &EquilibriaSummary, info: &ModelInfo, unit: &str, after: &str) {
    sayln!(
        "Equilibria of {} in {}, {} in [{}, {}]{after}:",
        info.full_name(),
        s.param,
        s.param,
        s.range[0],
        s.range[1]
    );
    let mut head = format!("  {:>16}", format!("{} [{unit}]", s.param));
    for q in info.states {
        let _ = write!(head, " {:>14}", format!("{} [{}]", q.name, q.unit));
    }
    sayln!("{head} {:>8} {:>26}", "unstable", "rightmost root [1/s]");
    // at most about 40 rows: every k-th point and the last
    let k = s.points.len().div_ceil(40).max(1);
    for (i, q) in s.points.iter().enumerate() {
        if i % k != 0 && i + 1 != s.points.len() {
            continue;
        }
        let mut row = format!("  {:>16.9e}", q.param);
        for st in info.states {
            let _ = write!(row, " {:>14.6e}", q.state[st.name]);
        }
        let unstable = q.unstable.map_or("?".to_string(), |u| u.to_string());
        let root = q.rightmost.map_or("-".to_string(), |z| format!("{:.6e} {:+.6e}i", z[0], z[1]));
        sayln!("{row} {unstable:>8} {root:>26}");
    }
    sayln!("  unstable: characteristic roots with positive real part (?: not counted)");
    for sp in &s.special {
        let states: Vec<String> =
            info.states.iter().map(|st| format!("{} = {}", st.name, shown(sp.state[st.name]))).collect();
        let hopf = match (sp.omega, sp.l1) {
            (Some(w), Some(l1)) => format!(", omega {w:.6} rad/s, l1 {l1:.6e} s"),
            (Some(w), None) => format!(", omega {w:.6} rad/s"),
            _ => String::new(),
        };
        sayln!("  {} at {} = {}{after} ({}{hopf})", sp.kind, s.param, shown(sp.param), states.join(", "));
    }
    sayln!("  {} points; the branch ends: {}; {}", s.points.len(), s.ends[0], s.ends[1]);
}

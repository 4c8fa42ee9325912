//! `maglev analyze cycle-curve`: a curve of folds of cycles, period
//! doublings or torus (Neimark-Sacker) points in two parameters.

use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::Path;

use maglev::analysis::cycle_curve::Kind;
use maglev::api::cycle_curve::{CycleCurveRequest, CycleCurveSummary};
use maglev::dynamics::number::shown;
use maglev::report::charts;

use crate::cli::{distinct_from_inputs, print_json, range, sayln, stdout_taken, write_output, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The bifurcation: `fold` (of cycles), `period-doubling` or `torus`.
    #[arg(long, value_name = "fold|period-doubling|torus", value_parser = kind)]
    pub kind: Kind,
    /// The two parameters P1 P2: the first such point of the branch in P1 is continued in both.
    #[arg(long, num_args = 2, value_names = ["P1", "P2"])]
    pub params: Vec<String>,
    /// The range of P2 (default: half to one and a half times its value).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// The range of P1 for the branch the curve starts on (its Hopf point is sought in it;
    /// default: half to one and a half times P1's value).
    #[arg(long, num_args = 2, value_names = ["A", "B"], allow_negative_numbers = true)]
    pub start_range: Option<Vec<f64>>,
    /// Start from the N-th Hopf point of the start range (1: the lowest).
    #[arg(long, value_name = "N")]
    pub hopf: Option<usize>,
    /// Continue the start branch and the curve past orbits that violate a constraint of the model.
    #[arg(long)]
    pub ignore_constraints: bool,
    /// Chebyshev nodes of the Floquet collocation that checks each point's critical multiplier.
    #[arg(long, default_value_t = CycleCurveRequest::default().nodes)]
    pub nodes: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also write the curve as CSV (one row per point).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<String>,
    /// Also draw the curve as SVG (P2 against P1).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<String>,
}

/// `--kind`'s value by its serialised name.
fn kind(text: &str) -> Result<Kind, String> {
    serde_json::from_value(serde_json::Value::String(text.into()))
        .map_err(|_| format!("`{text}` is not a curve of cycle bifurcations: fold, period-doubling or torus"))
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let outputs = [("--csv", self.csv.as_ref()), ("--svg", self.svg.as_ref())];
        let piped = stdout_taken(&outputs, self.json)?;
        distinct_from_inputs(&outputs.map(|(f, p)| (f, p.map(String::as_str))), &[&self.model.model])?;
        let sc = self.model.scenario()?;
        let tty = std::io::stderr().is_terminal();
        let req = CycleCurveRequest {
            kind: self.kind,
            params: (self.params[0].clone(), self.params[1].clone()),
            range: range(&self.range),
            start_range: range(&self.start_range),
            hopf: self.hopf,
            ignore_constraints: self.ignore_constraints,
            nodes: self.nodes,
        };
        let s = req.run(sc.model, &sc.params, |n| {
            if tty && n % 10 == 0 {
                eprint!("\r  {n} points");
            }
        })?;
        if tty {
            eprint!("\r");
        }
        let info = sc.model.info();
        let unit = |name: &str| info.param(name).map(|i| info.params[i].unit).unwrap_or("");
        let [p1, p2] = &s.params;
        if let Some(path) = &self.csv {
            write_csv(path, &s)?;
        }
        if let Some(path) = &self.svg {
            let series: charts::Branch = s.points.iter().map(|q| (q.params[p1], Some(q.params[p2]), true)).collect();
            charts::branches_svg(
                Path::new(path),
                &format!("{} curve of {} in ({p1}, {p2})", title(s.kind), info.full_name()),
                &format!("{p1} [{}]", unit(p1)),
                &format!("{p2} [{}]", unit(p2)),
                &[(s.kind.name().to_string(), series)],
            )?;
        }
        if self.json {
            print_json(&s);
        } else if !piped {
            table(&s, &unit);
        }
        Ok(())
    }
}

fn title(k: Kind) -> &'static str {
    match k {
        Kind::Fold => "fold-of-cycles",
        Kind::PeriodDoubling => "period-doubling",
        Kind::Torus => "torus (Neimark-Sacker)",
    }
}

fn write_csv(path: &str, s: &CycleCurveSummary) -> Result<(), CliError> {
    let [p1, p2] = &s.params;
    let states: Vec<&String> = s.points.first().map(|q| q.amplitude.keys().collect()).unwrap_or_default();
    let mut text = format!("{p1},{p2},period,harmonics,accuracy");
    for st in &states {
        let _ = write!(text, ",amplitude.{st}");
    }
    text.push_str(",multiplier.re,multiplier.im,angle\n");
    for q in &s.points {
        let _ = write!(text, "{},{},{},{},{:e}", q.params[p1], q.params[p2], q.period, q.harmonics, q.accuracy);
        for st in &states {
            let _ = write!(text, ",{}", q.amplitude[*st]);
        }
        let (re, im) = q.multiplier.map_or((String::new(), String::new()), |z| (z[0].to_string(), z[1].to_string()));
        let angle = q.angle.map_or(String::new(), |a| a.to_string());
        let _ = writeln!(text, ",{re},{im},{angle}");
    }
    write_output(path, &text)
}

fn table(s: &CycleCurveSummary, unit: &dyn Fn(&str) -> &'static str) {
    let [p1, p2] = &s.params;
    let variant = if s.variant.is_empty() { String::new() } else { format!("/{}", s.variant) };
    sayln!(
        "{} curve of {}{variant} in ({p1}, {p2}), {p2} in [{}, {}], from the {} at {p1} = {} {} (period {:.6} s) of the branch from the Hopf point at {}:",
        title(s.kind),
        s.model,
        s.range[0],
        s.range[1],
        s.kind.name(),
        shown(s.start.param),
        unit(p1),
        s.start.period,
        shown(s.start.hopf)
    );
    let torus = s.kind == Kind::Torus;
    sayln!(
        "  {:>18} {:>18} {:>14} {:>4} {:>24}{}",
        format!("{p1} [{}]", unit(p1)),
        format!("{p2} [{}]", unit(p2)),
        "period [s]",
        "N",
        "critical multiplier",
        if torus { format!(" {:>14}", "angle [rad]") } else { String::new() }
    );
    let k = s.points.len().div_ceil(40).max(1);
    for (i, q) in s.points.iter().enumerate() {
        if i % k != 0 && i + 1 != s.points.len() {
            continue;
        }
        let mu = q.multiplier.map_or("-".to_string(), |z| format!("{:.9} {:+.1e}i", z[0], z[1]));
        let angle = q.angle.map_or(String::new(), |a| format!(" {a:>14.10}"));
        sayln!(
            "  {:>18.10e} {:>18.10e} {:>14.9} {:>4} {:>24}{angle}",
            q.params[p1],
            q.params[p2],
            q.period,
            q.harmonics,
            mu
        );
    }
    sayln!("  N: harmonics; critical multiplier: by collocation of the variational equation (-: not trusted)");
    if torus {
        sayln!("  angle: theta of the critical pair exp(+-i theta), by the defining system");
    }
    for sp in &s.special {
        sayln!(
            "  {} at {p1} = {}, {p2} = {} (period {:.6} s): {}",
            sp.kind.name(),
            shown(sp.params[p1]),
            shown(sp.params[p2]),
            sp.period,
            sp.detail
        );
    }
    sayln!("  {} points; the curve ends: {}; {}", s.points.len(), s.ends[0], s.ends[1]);
}

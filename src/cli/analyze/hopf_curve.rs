//! `maglev analyze hopf-curve`: a Hopf curve in two parameters.

use std::path::Path;

use maglev::api::hopf_curve::{HopfCurveRequest, HopfCurveSummary};
use maglev::dynamics::number::shown;
use maglev::report::charts;

use crate::cli::{distinct_from_inputs, print_json, range, sayln, stdout_taken, CliError, ModelArgs};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub model: ModelArgs,
    /// The two parameters P1 P2; the curve starts at the Hopf point in P1 nearest to its value.
    #[arg(long, num_args = 2, value_names = ["P1", "P2"])]
    pub params: Vec<String>,
    /// The range of P1 (default: half to one and a half times its value).
    #[arg(long, num_args = 2, value_names = ["LO", "HI"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Also draw the curve as SVG (P2 against P1; thick where it bounds the stable region).
    #[arg(long, value_name = "FILE")]
    pub svg: Option<String>,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let piped = stdout_taken(&[("--svg", self.svg.as_ref())], self.json)?;
        distinct_from_inputs(&[("--svg", self.svg.as_deref())], &[&self.model.model])?;
        let sc = self.model.scenario()?;
        let req =
            HopfCurveRequest { params: (self.params[0].clone(), self.params[1].clone()), range: range(&self.range) };
        let s = req.run(sc.model, &sc.params)?;
        let info = sc.model.info();
        let unit = |name: &str| info.param(name).map(|i| info.params[i].unit).unwrap_or("");
        if let Some(path) = &self.svg {
            let [p1, p2] = &s.params;
            let series: charts::Branch =
                s.points.iter().map(|q| (q.params[p1], Some(q.params[p2]), q.others_unstable == 0)).collect();
            charts::branches_svg(
                Path::new(path),
                &format!("Hopf curve of {} in ({p1}, {p2})", info.full_name()),
                &format!("{p1} [{}]", unit(p1)),
                &format!("{p2} [{}]", unit(p2)),
                &[("Hopf".to_string(), series)],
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

fn table(s: &HopfCurveSummary, unit: &dyn Fn(&str) -> &'static str) {
    let [p1, p2] = &s.params;
    sayln!(
        "Hopf curve of {}{} in ({p1}, {p2}), {p1} in [{}, {}]:",
        s.model,
        variant(&s.variant),
        s.range[0],
        s.range[1]
    );
    sayln!(
        "  {:>18} {:>18} {:>14} {:>14} {:>8}",
        format!("{p1} [{}]", unit(p1)),
        format!("{p2} [{}]", unit(p2)),
        "omega [rad/s]",
        "l1 [s]",
        "others"
    );
    let k = s.points.len().div_ceil(40).max(1);
    for (i, q) in s.points.iter().enumerate() {
        if i % k != 0 && i + 1 != s.points.len() {
            continue;
        }
        let l1 = q.l1.map_or("-".to_string(), |v| format!("{v:.6e}"));
        sayln!(
            "  {:>18.9e} {:>18.9e} {:>14.6} {:>14} {:>8}",
            q.params[p1],
            q.params[p2],
            q.omega,
            l1,
            q.others_unstable
        );
    }
    sayln!("  others: characteristic roots with positive real part besides +-i omega (0: a stability boundary)");
    for b in &s.special {
        let l2 = b.l2.map_or(String::new(), |v| format!(", l2 {v:.6e}"));
        sayln!(
            "  {} point at {p1} = {}, {p2} = {} (omega {:.6} rad/s{l2})",
            b.kind,
            shown(b.params[p1]),
            shown(b.params[p2]),
            b.omega
        );
    }
    sayln!("  {} points; the curve ends: {}; {}", s.points.len(), s.ends[0], s.ends[1]);
}

fn variant(v: &str) -> String {
    if v.is_empty() {
        String::new()
    } else {
        format!("/{v}")
    }
}

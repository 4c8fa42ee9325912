//! `maglev check FILE.toml`: parse, resolve and differentiate a model file.

use std::path::Path;

use maglev::dynamics::model::{At, Model};

use super::{sayln, CliError};

/// Check a model file: errors with file:line:col, or a summary of every variant.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// A model file (TOML), or a built-in model's name (its embedded model file).
    pub file: String,
}

impl Args {
    pub fn run(&self) -> Result<(), CliError> {
        let models = if maglev::dynamics::scenario::is_path(&self.file) {
            maglev::dynamics::runtime::load(Path::new(&self.file))
        } else {
            let (path, text) = super::model_file(&self.file)?;
            let recorded = Path::new(&path).file_name().map_or(path.clone(), |n| n.to_string_lossy().to_string());
            maglev::dynamics::runtime::load_str(&path, &recorded, &text)
        }
        .map_err(|e| CliError::Usage(e.to_string()))?;
        for m in models {
            let i = m.info();
            let names = |v: &mut dyn Iterator<Item = String>| v.collect::<Vec<_>>().join(", ");
            sayln!("{}: {}", i.full_name(), i.description);
            sayln!("  guid {}", i.guid);
            let states = names(&mut i.states.iter().map(|q| format!("{} [{}]", q.name, q.unit)));
            sayln!("  states ({}): {states}", i.n_states());
            let p = i.default_params();
            let delays =
                names(&mut (0..i.n_delays()).map(|k| format!("{} = {} s", i.delay_label(k), i.delays[k].value(&p))));
            sayln!("  delays ({}): {}", i.n_delays(), if delays.is_empty() { "none".into() } else { delays });
            let params = names(
                &mut i.params.iter().filter(|p| !p.is_delay).map(|p| format!("{} = {} {}", p.name, p.value, p.unit)),
            );
            sayln!("  parameters: {params}");
            if !i.inputs.is_empty() {
                sayln!("  inputs: {}", names(&mut i.inputs.iter().map(|q| format!("{} [{}]", q.name, q.unit))));
            }
            if !i.outputs.is_empty() {
                sayln!("  outputs: {}", names(&mut i.outputs.iter().map(|q| format!("{} [{}]", q.name, q.unit))));
            }
            sayln!(
                "  derivatives: {} nonzeros in df/dv, {} in d2f/dv2, {} in d3f/dv3; equilibrium {}",
                i.jac_v_pattern.len(),
                i.hess_v_pattern.len(),
                i.third_v_pattern.len(),
                if i.equilibrium_exact { "in closed form" } else { "by Newton from a guess" }
            );
            let pd = m.pd(&i.default_params());
            let x = maglev::dynamics::equilibrium::equilibrium_pd(m, &pd, &i.default_inputs(&pd))
                .map_err(|e| CliError::Usage(e.to_string()))?;
            let mut f = vec![0.0; x.len()];
            m.rhs(At { t: 0.0, x: &x, xd: &m.constant_history(&x), u: &i.default_inputs(&pd), pd: &pd }, &mut f);
            let worst = f.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            sayln!(
                "  at the defaults: |f(x*)|max = {worst:.3e}{}",
                if worst.is_finite() { "" } else { " (not finite!)" }
            );
        }
        Ok(())
    }
}

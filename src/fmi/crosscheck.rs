//! A cross-check tree in the fmi-cross-check layout,
//! `fmus/2.0/cs/linux64/maglev/<version>/<Model>/` with `<Model>.fmu`,
//! `<Model>_ref.csv` (the Rust simulator at rtol 1e-10), `<Model>_ref.opt`,
//! `<Model>_in.csv` and a README, for `python -m fmpy.cross_check.validate_vendor_repo`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::package::{build_fmu, Binaries, PackageError};
use super::{model_identifier, Version};
use crate::dynamics::dde::{Options, Simulator};
use crate::dynamics::model::Model;

const START: f64 = 0.0;
const STOP: f64 = 2.0;
const STEP: f64 = 1e-3;
const REL_TOL: f64 = 1e-6;
/// Inputs step at this time (a communication point).
const T_STEP: f64 = 0.5;

/// The input scenario: a 0.5 mm rail step for the magnets with a track
/// input, a 500 N lift gust for aero_lift, defaults before `T_STEP`.
fn step_inputs(model: &dyn Model) -> Vec<f64> {
    let info = model.info();
    info.inputs
        .iter()
        .map(|i| match i.name {
            "z_h" => i.default + 5e-4,
            "F_lift" => i.default + 500.0,
            _ => i.default,
        })
        .collect()
}

fn io(p: &Path, e: std::io::Error) -> PackageError {
    PackageError::Io(p.to_path_buf(), e)
}

/// Writes the tree for every model under `root`; returns the model folders.
pub fn write_tree(models: &[&dyn Model], binary: &Path, root: &Path) -> Result<Vec<PathBuf>, PackageError> {
    let mut dirs = Vec::new();
    for &m in models {
        let info = m.info();
        let id = model_identifier(info);
        let dir = root.join("fmus/2.0/cs/linux64/maglev").join(env!("CARGO_PKG_VERSION")).join(&id);
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        build_fmu(m, Version::Fmi2, &Binaries::linux(binary), &dir)?;
        let opt = format!("StepSize,{STEP}\nStartTime,{START}\nStopTime,{STOP}\nRelTol,{REL_TOL}\n");
        std::fs::write(dir.join(format!("{id}_ref.opt")), opt).map_err(|e| io(&dir, e))?;
        let u0 = info.default_inputs(&info.default_params());
        let u1 = step_inputs(m);
        if !info.inputs.is_empty() {
            let names: Vec<&str> = info.inputs.iter().map(|i| i.name).collect();
            let row =
                |t: f64, u: &[f64]| format!("{t},{}\n", u.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","));
            let text = format!("\"time\",{}\n", names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(","))
                + &row(START, &u0)
                + &row(T_STEP, &u0)
                + &row(T_STEP, &u1)
                + &row(STOP, &u1);
            std::fs::write(dir.join(format!("{id}_in.csv")), text).map_err(|e| io(&dir, e))?;
        }
        // reference: the states and outputs, inputs held piecewise constant
        let p = info.default_params();
        let x0 = super::description::default_start_states(m)?;
        let mut sim = Simulator::new(m, &p, &x0, START, Options { rtol: 1e-10, atol: 1e-13, ..Options::default() })
            .map_err(|e| PackageError::Zip(e.to_string()))?;
        let mut header = vec!["\"time\"".to_string()];
        header.extend(info.states.iter().map(|s| format!("\"{}\"", s.name)));
        header.extend(info.outputs.iter().map(|s| format!("\"{}\"", s.name)));
        let mut text = header.join(",") + "\n";
        let n = ((STOP - START) / STEP).round() as usize;
        for k in 0..=n {
            let t = START + k as f64 * STEP;
            if k > 0 {
                sim.advance(t).map_err(|e| PackageError::Zip(format!("{id}: {e}")))?;
            }
            let mut row: Vec<f64> = vec![t];
            row.extend_from_slice(sim.state());
            row.extend(sim.outputs());
            let _ = writeln!(text, "{}", row.iter().map(|v| format!("{v:.12e}")).collect::<Vec<_>>().join(","));
            // as an importer does: the sample at T_STEP still sees the old inputs,
            // the new ones hold from the step that starts there
            if (t - T_STEP).abs() < 0.5 * STEP {
                sim.set_inputs(&u1).map_err(|e| PackageError::Zip(e.to_string()))?;
            }
        }
        std::fs::write(dir.join(format!("{id}_ref.csv")), text).map_err(|e| io(&dir, e))?;
        let readme = format!(
            "# {id}\n\n{}\n\nSource: {}\n\nExported by maglev {} (maglev-gen). Reference: the project's delay integrator (method of steps, \
             Dormand-Prince 5(4), rtol 1e-10) from the equilibrium, with the inputs of `{id}_in.csv` held constant between rows \
             (a step at {T_STEP} s).\n",
            info.description,
            info.source,
            env!("CARGO_PKG_VERSION")
        );
        std::fs::write(dir.join("README.md"), readme).map_err(|e| io(&dir, e))?;
        dirs.push(dir);
    }
    Ok(dirs)
}

//! Packaging: `DIR/<modelIdentifier>.fmu` with the model description, the
//! shared library of `maglev-fmu` under `binaries/linux64/`, an HTML page
//! under `documentation/` and the equations under `resources/`.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::description::{default_start_states, model_description, DescriptionError};
use super::{model_identifier, Layout, Role};
use crate::dynamics::model::Model;

/// Errors of `maglev fmu build`.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error(transparent)]
    Description(#[from] DescriptionError),
    #[error(
        "the FMU library {0} does not exist; build it with `cargo build --release -p maglev-fmu` and pass --binary (or set MAGLEV_FMU_LIBRARY)"
    )]
    NoBinary(PathBuf),
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("cannot write the zip archive: {0}")]
    Zip(String),
}

/// The `maglev-fmu` shared library: `$MAGLEV_FMU_LIBRARY` if set (for an
/// installed `maglev`), else the newest one next to the running executable
/// (cargo's `target/<profile>/` or its `deps/`).
pub fn default_binary() -> PathBuf {
    if let Some(p) = std::env::var_os("MAGLEV_FMU_LIBRARY") {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().unwrap_or_default();
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    let newest = [dir.join("libmaglev_fmu.so"), dir.join("deps/libmaglev_fmu.so"), dir.join("../libmaglev_fmu.so")]
        .into_iter()
        .filter_map(|p| Some((std::fs::metadata(&p).ok()?.modified().ok()?, p)))
        .max_by_key(|(t, _)| *t);
    newest.map(|(_, p)| p).unwrap_or_else(|| dir.join("libmaglev_fmu.so"))
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The documentation page of an FMU.
pub fn documentation(model: &dyn Model) -> String {
    let info = model.info();
    let layout = Layout::new(model);
    let x0 = default_start_states(model);
    let mut h = String::new();
    h.push_str(&format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{0}</title></head><body>\n<h1>{0}</h1>\n<p>{1}</p>\n",
        esc(&info.full_name()),
        esc(info.description)
    ));
    if !info.variant_description.is_empty() {
        h.push_str(&format!("<p>Variant <code>{}</code>: {}</p>\n", esc(info.variant), esc(info.variant_description)));
    }
    h.push_str(&format!(
        "<p>Source: {}</p>\n<p>Generated from <code>{}</code> by maglev-gen.</p>\n",
        esc(info.source),
        esc(info.file)
    ));
    h.push_str("<h2>Equations</h2>\n<pre>\n");
    for e in info.equations {
        h.push_str(&esc(e));
        h.push('\n');
    }
    h.push_str("</pre>\n<p>A delayed state is written <code>x(t - tau)</code>; before the start time the past is constant (the initial state).</p>\n");
    h.push_str("<h2>Variables</h2>\n<table border=\"1\"><tr><th>vr</th><th>name</th><th>causality</th><th>unit</th><th>start</th><th>description</th></tr>\n");
    for (vr, &r) in layout.roles.iter().enumerate() {
        let (caus, start, desc) = match r {
            Role::Param(k) => {
                let p = &info.params[k];
                let kind = if p.is_delay {
                    "parameter (delay)"
                } else if p.tunable {
                    "parameter (tunable)"
                } else {
                    "parameter"
                };
                (kind.to_string(), format!("{}", p.value), format!("{} [{}]", p.description, p.symbol))
            }
            Role::Solver(s) => ("parameter".into(), format!("{}", s.default_value()), s.description().to_string()),
            Role::State(k) => ("output (state)".into(), format!("{}", x0[k]), info.states[k].description.to_string()),
            Role::Output(k) => ("output".into(), String::new(), info.outputs[k].description.to_string()),
            Role::Input(k) => {
                ("input".into(), format!("{}", info.inputs[k].default), info.inputs[k].description.to_string())
            }
        };
        h.push_str(&format!(
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(layout.name(r)),
            caus,
            esc(layout.unit(r)),
            esc(&start),
            esc(&desc)
        ));
    }
    h.push_str("<tr><td>0 (Integer)</td><td><code>solver.method</code></td><td>parameter</td><td></td><td>0</td><td>0 = Dormand-Prince 5(4), 1 = RK4</td></tr>\n</table>\n");
    h.push_str(
        "<h2>Behaviour</h2>\n<ul>\n\
<li>States are outputs with <code>initial=\"exact\"</code>. Their start values are the equilibrium at the default parameters; a state that is not set before <code>fmi2ExitInitializationMode</code> starts at the equilibrium of the parameters in force.</li>\n\
<li>Inputs are held constant over a communication step. Their start values are the equilibrium inputs.</li>\n\
<li>Integration: method of steps, steps no longer than the shortest positive delay, adaptive Dormand-Prince 5(4) with dense output (solver.rtol, solver.atol) or fixed-step RK4 (solver.method = 1). The internal step does not depend on the communication step. The whole past needed by the delays is part of the FMU state (fmi2GetFMUstate, fmi2SerializeFMUstate).</li>\n\
<li>A step in which a constraint is violated",
    );
    if !info.constraints.is_empty() {
        h.push_str(" (");
        h.push_str(&info.constraints.iter().map(|c| esc(c.message)).collect::<Vec<_>>().join("; "));
        h.push(')');
    }
    h.push_str(
        " ends with fmi2Discard and a log message naming the time and the reason; fmi2GetBooleanStatus(fmi2Terminated) is then true and fmi2GetRealStatus(fmi2LastSuccessfulTime) gives the last valid time.</li>\n\
<li>Directional derivatives of the outputs with respect to the inputs come from the generated analytic Jacobians.</li>\n</ul>\n</body></html>\n",
    );
    h
}

/// Builds `out_dir/<modelIdentifier>.fmu` and returns its path.
pub fn build_fmu(model: &dyn Model, binary: &Path, out_dir: &Path) -> Result<PathBuf, PackageError> {
    if !binary.exists() {
        return Err(PackageError::NoBinary(binary.to_path_buf()));
    }
    let info = model.info();
    let id = model_identifier(info);
    let xml = model_description(model)?;
    let so = std::fs::read(binary).map_err(|e| PackageError::Io(binary.to_path_buf(), e))?;
    std::fs::create_dir_all(out_dir).map_err(|e| PackageError::Io(out_dir.to_path_buf(), e))?;
    let path = out_dir.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path).map_err(|e| PackageError::Io(path.clone(), e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let zerr = |e: zip::result::ZipError| PackageError::Zip(e.to_string());
    let ioerr = |e: std::io::Error| PackageError::Zip(e.to_string());
    let mut equations = format!("{}\n{}\n\n", info.full_name(), info.source);
    for e in info.equations {
        equations.push_str(e);
        equations.push('\n');
    }
    let so_opts = opts.unix_permissions(0o755);
    let doc = documentation(model);
    let mut entries: Vec<(String, &[u8], zip::write::SimpleFileOptions)> = vec![
        ("modelDescription.xml".into(), xml.as_bytes(), opts),
        (format!("binaries/linux64/{id}.so"), &so, so_opts),
        ("documentation/index.html".into(), doc.as_bytes(), opts),
        ("resources/equations.txt".into(), equations.as_bytes(), opts),
    ];
    // a model loaded from a file at run time travels with the FMU: the one
    // generic library loads it from resources/ by its GUID (see maglev-fmu)
    if let Some(text) = model.model_file_text() {
        entries.push((format!("resources/{}", info.file), text.as_bytes(), opts));
    }
    for (name, data, o) in entries {
        zip.start_file(name, o).map_err(zerr)?;
        zip.write_all(data).map_err(ioerr)?;
    }
    zip.finish().map_err(zerr)?;
    Ok(path)
}

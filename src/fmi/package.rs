//! Packaging: `DIR/<modelIdentifier>.fmu` with the model description, the
//! shared library of `maglev-fmu` for each platform (FMI 2.0:
//! `binaries/linux64/`, `binaries/win64/`; FMI 3.0: `binaries/x86_64-linux/`,
//! `binaries/x86_64-windows/`), an HTML page under `documentation/` and the
//! equations under `resources/`. Every platform's binary is the same source
//! built for it, and one library serves both FMI versions; the model
//! description and the GUIDs do not depend on the platform.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::description::{default_start_states, model_description, DescriptionError};
use super::{model_identifier, Layout, Role, Version};
use crate::dynamics::model::Model;

/// A platform an FMU carries a binary for (FMI 2.0, sec. 2.2.2, and FMI 3.0,
/// sec. 2.5.1.1: the folder under `binaries/` and the extension of the
/// shared library). Named on the command line by its FMI 2.0 folder.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    Linux64,
    Win64,
}

impl Platform {
    pub const ALL: [Platform; 2] = [Platform::Linux64, Platform::Win64];

    /// The FMI 2.0 folder name under `binaries/`, the platform's name here.
    pub fn folder(self) -> &'static str {
        self.folder_in(Version::Fmi2)
    }

    /// The folder name under `binaries/` in an FMU of `version` (FMI 3.0
    /// names platforms by architecture and system).
    pub fn folder_in(self, version: Version) -> &'static str {
        match (self, version) {
            (Platform::Linux64, Version::Fmi2) => "linux64",
            (Platform::Win64, Version::Fmi2) => "win64",
            (Platform::Linux64, Version::Fmi3) => "x86_64-linux",
            (Platform::Win64, Version::Fmi3) => "x86_64-windows",
        }
    }

    /// The extension of the shared library.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
        }
    }

    /// The platform of a folder name (`linux64`, `win64`).
    pub fn from_folder(name: &str) -> Option<Platform> {
        Platform::ALL.into_iter().find(|p| p.folder() == name)
    }

    /// The environment variable naming this platform's `maglev-fmu` library.
    pub fn env_var(self) -> &'static str {
        match self {
            Platform::Linux64 => "MAGLEV_FMU_LIBRARY",
            Platform::Win64 => "MAGLEV_FMU_LIBRARY_WIN64",
        }
    }

    /// How to build the library when it is missing.
    pub fn how_to_build(self) -> &'static str {
        match self {
            Platform::Linux64 => "build it with `cargo build --release -p maglev-fmu`",
            Platform::Win64 => {
                "build it with `bash scripts/build-win64` (Debian's rustc-web and mingw-w64), or with rustup: `rustup target add x86_64-pc-windows-gnu` and `cargo build --release --target x86_64-pc-windows-gnu -p maglev-fmu` (mingw-w64 as the linker)"
            }
        }
    }
}

impl std::fmt::Display for Platform {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.folder())
    }
}

/// Errors of `maglev fmu build`.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error(transparent)]
    Description(#[from] DescriptionError),
    #[error("the {0} FMU library {1} does not exist; {how} and pass its path (or set {var})", how = .0.how_to_build(), var = .0.env_var())]
    NoBinary(Platform, PathBuf),
    #[error("no platform chosen: an FMU needs at least one binary")]
    NoPlatform,
    #[error("{0}: {1}")]
    Io(PathBuf, std::io::Error),
    #[error("cannot write the zip archive: {0}")]
    Zip(String),
}

/// The shared libraries an FMU carries, one per platform.
#[derive(Debug, Clone, Default)]
pub struct Binaries(Vec<(Platform, PathBuf)>);

impl Binaries {
    /// The Linux library only.
    pub fn linux(path: impl Into<PathBuf>) -> Self {
        Binaries(vec![(Platform::Linux64, path.into())])
    }

    /// Adds (or replaces) the library of `platform`.
    pub fn with(mut self, platform: Platform, path: impl Into<PathBuf>) -> Self {
        self.0.retain(|(p, _)| *p != platform);
        self.0.push((platform, path.into()));
        self.0.sort();
        self
    }

    /// The platforms and their libraries.
    pub fn iter(&self) -> impl Iterator<Item = (Platform, &Path)> {
        self.0.iter().map(|(p, b)| (*p, b.as_path()))
    }

    /// Every library exists (checked before anything is written).
    pub fn check(&self) -> Result<(), PackageError> {
        if self.0.is_empty() {
            return Err(PackageError::NoPlatform);
        }
        match self.0.iter().find(|(_, b)| !b.is_file()) {
            Some((p, b)) => Err(PackageError::NoBinary(*p, b.clone())),
            None => Ok(()),
        }
    }
}

/// The `maglev-fmu` library of `platform`: the path in its environment
/// variable if set (for an installed `maglev`), else the newest one where
/// cargo puts it relative to the running executable: `target/<profile>/` (or
/// its `deps/`) or cargo-zigbuild's `target/x86_64-unknown-linux-gnu/<profile>/`
/// for Linux, `target/win64/x86_64-pc-windows-gnu/<profile>/` for Windows
/// (`scripts/build-win64`).
pub fn default_binary(platform: Platform) -> PathBuf {
    if let Some(p) = std::env::var_os(platform.env_var()) {
        return PathBuf::from(p);
    }
    let exe = std::env::current_exe().unwrap_or_default();
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    let candidates: Vec<PathBuf> = match platform {
        Platform::Linux64 => {
            let mut c: Vec<PathBuf> = ["", "deps", ".."].iter().map(|d| dir.join(d).join("libmaglev_fmu.so")).collect();
            // `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17` (for old glibc)
            // writes to target/x86_64-unknown-linux-gnu/<profile>/
            let zig = |up: &str, profile: &Path| dir.join(up).join(ZIG_TRIPLE).join(profile).join("libmaglev_fmu.so");
            match dir.file_name().filter(|n| *n != "deps") {
                Some(p) => c.push(zig("..", Path::new(p))),
                None => {
                    if let Some(p) = dir.parent().and_then(Path::file_name) {
                        c.push(zig("../..", Path::new(p)));
                    }
                }
            }
            c
        }
        Platform::Win64 => {
            let profile = dir.file_name().filter(|n| *n != "deps").map(PathBuf::from);
            let cargo = |up: &str, profile: &Path| {
                dir.join(up).join("win64/x86_64-pc-windows-gnu").join(profile).join("maglev_fmu.dll")
            };
            let mut c = vec![dir.join("maglev_fmu.dll")];
            match profile {
                Some(p) => c.push(cargo("..", &p)),
                // target/<profile>/deps/
                None => {
                    if let Some(p) = dir.parent().and_then(Path::file_name) {
                        c.push(cargo("../..", Path::new(p)));
                    }
                }
            }
            c
        }
    };
    let newest = candidates
        .iter()
        .filter_map(|p| Some((std::fs::metadata(p).ok()?.modified().ok()?, p.clone())))
        .max_by_key(|(t, _)| *t);
    newest.map(|(_, p)| p).unwrap_or_else(|| candidates[0].clone())
}

/// The target under which cargo-zigbuild puts a Linux build for an old glibc.
pub const ZIG_TRIPLE: &str = "x86_64-unknown-linux-gnu";

/// Text for XML or HTML, in elements or double-quoted attributes.
pub(crate) fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The documentation page of an FMU of `version`.
pub fn documentation(model: &dyn Model, version: Version) -> Result<String, DescriptionError> {
    let v = match version {
        Version::Fmi2 => "fmi2",
        Version::Fmi3 => "fmi3",
    };
    let info = model.info();
    let layout = Layout::new(model);
    let x0 = default_start_states(model)?;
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
            Role::StartOffset(k) => (
                "parameter".into(),
                "0".into(),
                format!(
                    "offset of the start of {} from the equilibrium (the initial disturbance)",
                    info.states[k].name
                ),
            ),
            Role::Stability(v) => {
                ("output (stability)".into(), String::new(), super::description::stability_description(info, v))
            }
        };
        h.push_str(&format!(
            "<tr><td>{vr}</td><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(&layout.name(r)),
            caus,
            esc(layout.unit(r)),
            esc(&start),
            esc(&desc)
        ));
    }
    if let Some(t) = layout.time_vr(version) {
        h.push_str(&format!(
            "<tr><td>{t}</td><td><code>time</code></td><td>independent</td><td>s</td><td></td><td>simulation time</td></tr>\n"
        ));
    }
    let (mvr, kind) = match version {
        Version::Fmi2 => (layout.method_vr(version), "Integer"),
        Version::Fmi3 => (layout.method_vr(version), "Int32"),
    };
    h.push_str(&format!("<tr><td>{mvr} ({kind})</td><td><code>solver.method</code></td><td>parameter</td><td></td><td>0</td><td>0 = Dormand-Prince 5(4), 1 = RK4</td></tr>\n</table>\n"));
    let state_calls = match version {
        Version::Fmi2 => "fmi2GetFMUstate, fmi2SerializeFMUstate",
        Version::Fmi3 => "fmi3GetFMUState, fmi3SerializeFMUState",
    };
    h.push_str(&format!(
        "<h2>Behaviour</h2>\n<ul>\n\
<li>States are outputs with <code>initial=\"exact\"</code>. Their start values are the equilibrium at the default parameters; a state that is not set before <code>{v}ExitInitializationMode</code> starts at the equilibrium of the parameters in force. The parameter <code>start_offset.&lt;state&gt;</code> (default 0) is added to the start: the initial disturbance, settable where only parameters can be set (SSP files).</li>\n\
<li>Inputs are held constant over a communication step. Their start values are the equilibrium inputs.</li>\n\
<li>Integration: method of steps, steps no longer than the shortest positive delay, adaptive Dormand-Prince 5(4) with dense output (solver.rtol, solver.atol) or fixed-step RK4 (solver.method = 1). The internal step does not depend on the communication step. The whole past needed by the delays is part of the FMU state ({state_calls}).</li>\n\
<li>A step in which a constraint is violated",
    ));
    if !info.constraints.is_empty() {
        h.push_str(" (");
        h.push_str(&info.constraints.iter().map(|c| esc(c.message)).collect::<Vec<_>>().join("; "));
        h.push(')');
    }
    h.push_str(match version {
        Version::Fmi2 => " ends with fmi2Discard and a log message naming the time and the reason; fmi2GetBooleanStatus(fmi2Terminated) is then true and fmi2GetRealStatus(fmi2LastSuccessfulTime) gives the last valid time.</li>\n",
        Version::Fmi3 => " ends with fmi3Discard, terminateSimulation = true and lastSuccessfulTime the last valid time, and a log message naming the time and the reason.</li>\n",
    });
    h.push_str(
        "\
<li>Directional derivatives of the outputs with respect to the inputs come from the generated analytic Jacobians.</li>\n</ul>\n</body></html>\n",
    );
    Ok(h)
}

/// Builds the FMU of `version`, `out_dir/<modelIdentifier>.fmu`, and returns its path.
pub fn build_fmu(
    model: &dyn Model,
    version: Version,
    binaries: &Binaries,
    out_dir: &Path,
) -> Result<PathBuf, PackageError> {
    binaries.check()?;
    let info = model.info();
    let id = model_identifier(info);
    let xml = model_description(model, version)?;
    let libraries = binaries
        .iter()
        .map(|(p, b)| Ok((p, std::fs::read(b).map_err(|e| PackageError::Io(b.to_path_buf(), e))?)))
        .collect::<Result<Vec<_>, PackageError>>()?;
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
    let doc = documentation(model, version)?;
    let mut entries: Vec<(String, &[u8], zip::write::SimpleFileOptions)> = vec![
        ("modelDescription.xml".into(), xml.as_bytes(), opts),
        ("documentation/index.html".into(), doc.as_bytes(), opts),
        ("resources/equations.txt".into(), equations.as_bytes(), opts),
    ];
    for (p, bytes) in &libraries {
        entries.push((format!("binaries/{}/{id}.{}", p.folder_in(version), p.extension()), bytes.as_slice(), so_opts));
    }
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

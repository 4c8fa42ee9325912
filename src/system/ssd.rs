//! SSP 1.0 archives (Modelica Association, *System Structure and
//! Parameterization* 1.0, 2019): `SystemStructure.ssd` describing a
//! [`System`] (components, their connectors, inline parameter bindings,
//! connections, units) and the FMUs it refers to under `resources/`.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::fmi::package::{build_fmu, esc, Binaries, PackageError};
use crate::fmi::units;
use crate::fmi::{model_identifier, Layout, Role, Version};
use crate::system::vehicle::System;

/// The SSD's path of a component's FMU.
pub fn source(c: &crate::system::vehicle::Component) -> String {
    format!("resources/{}.fmu", model_identifier(c.model.info()))
}

/// The connector kind and unit of each FMU variable a component exposes:
/// its inputs and outputs (states included), and the parameters it binds.
fn connectors(c: &crate::system::vehicle::Component) -> Vec<(String, &'static str, &'static str)> {
    let layout = Layout::new(c.model);
    let bound: BTreeSet<&str> = c.values.iter().map(|(n, _)| n.as_str()).collect();
    let mut out = Vec::new();
    for &r in &layout.roles {
        let name = layout.name(r).to_string();
        let kind = match r {
            Role::Input(_) => "input",
            Role::State(_) | Role::Output(_) | Role::Stability(_) => "output",
            Role::Param(_) | Role::StartOffset(_) if bound.contains(name.as_str()) => "parameter",
            _ => continue,
        };
        out.push((name, kind, layout.unit(r)));
    }
    out
}

/// `SystemStructure.ssd` of a system.
pub fn system_structure(sys: &System) -> String {
    let mut x = String::new();
    let mut used_units = BTreeSet::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x.push_str("<!-- written by maglev ssp build: a vehicle of car bodies on levitation FMUs -->\n");
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"{}\" \
generationTool=\"maglev {}\">",
        esc(&sys.name),
        crate::VERSION
    );
    let _ = writeln!(x, "  <ssd:System name=\"vehicle\" description=\"{}\">", esc(&sys.name));
    x.push_str("    <ssd:Elements>\n");
    for c in &sys.components {
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\" description=\"{}\">",
            esc(&c.name),
            esc(&source(c)),
            esc(c.model.info().description)
        );
        x.push_str("        <ssd:Connectors>\n");
        for (name, kind, unit) in connectors(c) {
            let unit_attr = if unit.is_empty() || units::parse(unit).is_none() {
                String::new()
            } else {
                used_units.insert(unit);
                format!(" unit=\"{}\"", esc(unit))
            };
            let _ = writeln!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><ssc:Real{unit_attr}/></ssd:Connector>",
                esc(&name)
            );
        }
        x.push_str("        </ssd:Connectors>\n");
        if !c.values.is_empty() {
            x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
            let _ = writeln!(x, "              <ssv:ParameterSet version=\"1.0\" name=\"{}\">", esc(&c.name));
            x.push_str("                <ssv:Parameters>\n");
            for (n, v) in &c.values {
                let _ = writeln!(
                    x,
                    "                  <ssv:Parameter name=\"{}\"><ssv:Real value=\"{v:?}\"/></ssv:Parameter>",
                    esc(n)
                );
            }
            x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
            x.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for k in &sys.connections {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
            esc(&k.from.0),
            esc(&k.from.1),
            esc(&k.to.0),
            esc(&k.to.1)
        );
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    if !used_units.is_empty() {
        x.push_str("  <ssd:Units>\n");
        const BASE: [&str; 8] = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
        for u in used_units {
            let dim = units::parse(u).expect("kept only parsable units");
            let attrs: String =
                BASE.iter().zip(dim.0).filter(|(_, e)| *e != 0).map(|(b, e)| format!(" {b}=\"{e}\"")).collect();
            let _ = writeln!(x, "    <ssc:Unit name=\"{}\"><ssc:BaseUnit{attrs}/></ssc:Unit>", esc(u));
        }
        x.push_str("  </ssd:Units>\n");
    }
    let _ = writeln!(x, "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\"/>", sys.stop_time);
    x.push_str("</ssd:SystemStructureDescription>\n");
    x
}

/// Writes the SSP archive `path`: `SystemStructure.ssd` and one FMU per
/// distinct model under `resources/`.
pub fn write_ssp(sys: &System, binaries: &Binaries, path: &Path) -> Result<PathBuf, PackageError> {
    let tmp = Scratch(std::env::temp_dir().join(format!("maglev-ssp-{}-{}", std::process::id(), unique())));
    let tmp = &tmp.0;
    let mut fmus = BTreeMap::new();
    for c in &sys.components {
        if let std::collections::btree_map::Entry::Vacant(e) = fmus.entry(source(c)) {
            e.insert(build_fmu(c.model, Version::Fmi2, binaries, tmp)?);
        }
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| PackageError::Io(dir.to_path_buf(), e))?;
    }
    let file = std::fs::File::create(path).map_err(|e| PackageError::Io(path.to_path_buf(), e))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // an FMU is already compressed: stored as it is
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let zerr = |e: zip::result::ZipError| PackageError::Zip(e.to_string());
    let ioerr = |e: std::io::Error| PackageError::Zip(e.to_string());
    zip.start_file("SystemStructure.ssd", opts).map_err(zerr)?;
    std::io::Write::write_all(&mut zip, system_structure(sys).as_bytes()).map_err(ioerr)?;
    for (src, fmu) in &fmus {
        let bytes = std::fs::read(fmu).map_err(|e| PackageError::Io(fmu.clone(), e))?;
        zip.start_file(src.as_str(), stored).map_err(zerr)?;
        std::io::Write::write_all(&mut zip, &bytes).map_err(ioerr)?;
    }
    zip.finish().map_err(zerr)?;
    Ok(path.to_path_buf())
}

/// A folder of intermediate files, removed when it drops: on success and on
/// every early return with an error alike.
struct Scratch(PathBuf);

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn unique() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    N.fetch_add(1, Ordering::Relaxed)
}

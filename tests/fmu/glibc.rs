//! The linux64 library inside every FMU `maglev fmu build` writes needs at
//! most glibc 2.17 (`maglev::fmi::glibc::PORTABLE`), so that FMI tools on old
//! Linux (RHEL 8: 2.28, Ubuntu 20.04: 2.31) load it. Required where
//! `scripts/test-all` has built the library with cargo-zigbuild
//! (`MAGLEV_OLD_GLIBC_REQUIRED`); elsewhere the versions are only read.
//! The ELF reader is checked against `objdump -T` on the same files.

use std::path::Path;

use maglev::fmi::glibc::{newest_needed, PORTABLE};

use crate::support::fmi::fmu_dir;

/// The newest `GLIBC_x.y` in `objdump -T`'s symbol table of `lib`, None
/// where objdump is not installed.
fn objdump_newest(lib: &Path) -> Option<Option<(u32, u32)>> {
    let out = std::process::Command::new("objdump").arg("-T").arg(lib).output().ok()?;
    assert!(out.status.success(), "objdump -T {}: {}", lib.display(), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let newest = text
        .split(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .filter_map(|w| w.strip_prefix("GLIBC_"))
        .filter_map(|v| {
            let mut p = v.split('.');
            Some((p.next()?.parse().ok()?, p.next()?.parse().ok()?))
        })
        .max();
    Some(newest)
}

#[test]
fn every_fmus_linux64_library_needs_at_most_glibc_2_17() {
    let required = std::env::var_os("MAGLEV_OLD_GLIBC_REQUIRED").is_some();
    let mut fmus: Vec<_> = std::fs::read_dir(fmu_dir())
        .expect("the FMUs")
        .map(|e| e.expect("an entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "fmu"))
        .collect();
    fmus.sort();
    assert!(fmus.len() >= 4, "{fmus:?}");
    let tmp = tempfile::tempdir().expect("a temporary folder");
    let mut checked_by_objdump = 0;
    for fmu in &fmus {
        let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).expect("the FMU")).expect("a zip");
        let name = (0..zip.len())
            .map(|i| zip.by_index(i).expect("an entry").name().to_string())
            .find(|n| n.starts_with("binaries/linux64/") && n.ends_with(".so"))
            .unwrap_or_else(|| panic!("{} has no binaries/linux64/*.so", fmu.display()));
        let lib = tmp.path().join(fmu.file_stem().expect("a name")).with_extension("so");
        std::io::copy(&mut zip.by_name(&name).expect("the library"), &mut std::fs::File::create(&lib).expect("a file"))
            .expect("unzipped");
        let ours = newest_needed(&lib).expect("an ELF64 library");
        if let Some(theirs) = objdump_newest(&lib) {
            assert_eq!(ours, theirs, "{name} in {}: our ELF reader against objdump -T", fmu.display());
            checked_by_objdump += 1;
        }
        let v = ours.expect("an FMU library needs some versioned glibc symbol");
        if required {
            assert!(v <= PORTABLE, "{name} in {} needs GLIBC_{}.{} > 2.17", fmu.display(), v.0, v.1);
        } else if v > PORTABLE {
            eprintln!("note: {} needs GLIBC_{}.{} (MAGLEV_OLD_GLIBC_REQUIRED is not set)", fmu.display(), v.0, v.1);
        }
    }
    if required {
        assert_eq!(checked_by_objdump, fmus.len(), "objdump (binutils, scripts/setup) checks every library");
    }
}

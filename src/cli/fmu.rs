//! `maglev fmu build | cross-check`: FMI 2.0 and 3.0 Co-Simulation FMUs.

use std::path::{Path, PathBuf};

use maglev::dynamics::model::Model;
use maglev::fmi::package::{build_fmu, default_binary, Binaries, Platform, ZIG_TRIPLE};
use maglev::fmi::{glibc, Version};

use super::{sayln, CliError};

/// Build FMI 2.0 and 3.0 Co-Simulation FMUs.
#[derive(clap::Subcommand, Debug)]
pub enum Command {
    /// Write a cross-check tree (fmi-cross-check layout) with reference results for every FMU.
    CrossCheck(CrossCheck),
    /// Write DIR/<modelIdentifier>.fmu for a model file (every variant) or for every model (--all).
    Build(Build),
}

impl Command {
    pub fn run(&self) -> Result<(), CliError> {
        match self {
            Command::CrossCheck(a) => a.run(),
            Command::Build(a) => a.run(),
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct CrossCheck {
    /// Root of the vendor tree.
    #[arg(long, default_value = "out/cross-check")]
    pub out: String,
    /// The maglev-fmu shared library (default: libmaglev_fmu.so next to this executable).
    #[arg(long)]
    pub binary: Option<String>,
}

impl CrossCheck {
    pub fn run(&self) -> Result<(), CliError> {
        let binary = self.binary.as_ref().map(PathBuf::from).unwrap_or_else(|| default_binary(Platform::Linux64));
        let dirs = maglev::fmi::crosscheck::write_tree(maglev::dynamics::models::ALL, &binary, Path::new(&self.out))?;
        for d in dirs {
            sayln!("{}", d.display());
        }
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
pub struct Build {
    /// A built-in model's name, or the path of a model file (its FMU carries the file).
    pub model: Option<String>,
    /// Build every model and variant.
    #[arg(long)]
    pub all: bool,
    /// Output folder.
    #[arg(long, default_value = "out/fmus")]
    pub out: String,
    /// The FMI version: 2 (FMI 2.0) or 3 (FMI 3.0), Co-Simulation.
    #[arg(long, default_value = "2", value_parser = parse_version)]
    pub fmi: Version,
    #[command(flatten)]
    pub binaries: BinaryArgs,
}

fn parse_version(s: &str) -> Result<Version, String> {
    let known = "known: 2 for FMI 2.0, 3 for FMI 3.0";
    let major = s.strip_suffix(".0").unwrap_or(s);
    major.parse().ok().and_then(Version::from_major).ok_or_else(|| format!("unknown FMI version `{s}` ({known})"))
}

/// The libraries an FMU carries.
#[derive(clap::Args, Debug)]
pub struct BinaryArgs {
    /// The platforms whose binaries the FMUs carry, comma-separated: linux64, win64.
    /// Default: linux64, and win64 when its library has been built (a note says when it has not).
    #[arg(long, value_delimiter = ',', value_parser = parse_platform)]
    pub platforms: Vec<Platform>,
    /// The linux64 maglev-fmu library (default: libmaglev_fmu.so next to this executable, or $MAGLEV_FMU_LIBRARY).
    #[arg(long)]
    pub binary: Option<String>,
    /// The win64 maglev-fmu library (default: scripts/build-win64's maglev_fmu.dll, or $MAGLEV_FMU_LIBRARY_WIN64).
    #[arg(long)]
    pub binary_win64: Option<String>,
}

fn parse_platform(s: &str) -> Result<Platform, String> {
    Platform::from_folder(s).ok_or_else(|| format!("unknown platform `{s}` (known: linux64, win64)"))
}

/// The linux64 FMU library of a `maglev` that has none where it looks
/// ([`default_binary`]): one installed by `cargo install --path DIR` carries
/// only itself, so the library is built once from the sources it was built
/// from (DIR, recorded at compile time, while they are there), with a note on
/// stderr: by `cargo zigbuild` for glibc 2.17 where cargo-zigbuild is on the
/// PATH (an FMU that loads on old Linux), else by `cargo build` for this
/// machine's glibc. None where that cannot be.
fn from_sources() -> Option<PathBuf> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !src.join("fmu/Cargo.toml").is_file() {
        return None;
    }
    let zig_lib = src.join("target").join(ZIG_TRIPLE).join("release/libmaglev_fmu.so");
    let plain_lib = src.join("target/release/libmaglev_fmu.so");
    if let Some(lib) = [&zig_lib, &plain_lib].into_iter().find(|l| l.is_file()) {
        return Some(lib.clone());
    }
    let zig = std::process::Command::new("cargo-zigbuild").arg("--version").output().is_ok_and(|o| o.status.success());
    let (how, lib) = if zig { ("cargo zigbuild, for glibc 2.17", zig_lib) } else { ("cargo build", plain_lib) };
    eprintln!(
        "note: no linux64 FMU library beside this maglev; building it once from {} ({how}, about a minute)",
        src.display()
    );
    let mut cargo = std::process::Command::new("cargo");
    if zig {
        cargo.args(["zigbuild", "--target", &format!("{ZIG_TRIPLE}.2.17")]);
    } else {
        cargo.arg("build");
    }
    let ok = cargo
        .args(["--release", "--quiet", "-p", "maglev-fmu", "--manifest-path"])
        .arg(src.join("Cargo.toml"))
        .env_remove("CARGO_TARGET_DIR")
        .status()
        .is_ok_and(|s| s.success());
    (ok && lib.is_file()).then_some(lib)
}

/// A note where the linux64 library needs a newer glibc than
/// [`glibc::PORTABLE`]: its FMUs do not load in FMI tools on older Linux.
fn note_glibc(lib: &Path) {
    if let Ok(Some(v)) = glibc::newest_needed(lib) {
        if v > glibc::PORTABLE {
            let (a, b) = glibc::PORTABLE;
            eprintln!(
                "note: {} needs GLIBC_{}.{} (this machine's): its FMUs do not load on older Linux (RHEL 8 has 2.28). \
                 `cargo zigbuild --release --target {ZIG_TRIPLE}.{a}.{b} -p maglev-fmu` (pip install ziglang cargo-zigbuild) builds one for glibc {a}.{b}.",
                lib.display(),
                v.0,
                v.1
            );
        }
    }
}

impl BinaryArgs {
    /// The chosen platforms' libraries; by default win64 only when it exists.
    pub fn binaries(&self) -> Binaries {
        let path = |p: Platform| {
            let given = match p {
                Platform::Linux64 => &self.binary,
                Platform::Win64 => &self.binary_win64,
            };
            given.as_ref().map(PathBuf::from).unwrap_or_else(|| {
                let found = default_binary(p);
                let unset = std::env::var_os(p.env_var()).is_none();
                match p {
                    Platform::Linux64 if unset && !found.is_file() => from_sources().unwrap_or(found),
                    _ => found,
                }
            })
        };
        let mut b = Binaries::default();
        if self.platforms.is_empty() {
            b = b.with(Platform::Linux64, path(Platform::Linux64));
            let win = path(Platform::Win64);
            if win.is_file() {
                b = b.with(Platform::Win64, win);
            } else {
                // on stderr: stdout lists the FMUs written
                eprintln!(
                    "note: no win64 library at {}; the FMUs carry linux64 only. To add Windows, {}.",
                    win.display(),
                    Platform::Win64.how_to_build()
                );
            }
        }
        for &p in &self.platforms {
            b = b.with(p, path(p));
        }
        if let Some((_, lib)) = b.iter().find(|(p, _)| *p == Platform::Linux64) {
            note_glibc(lib);
        }
        b
    }
}

impl Build {
    pub fn run(&self) -> Result<(), CliError> {
        let selected: Vec<&'static dyn Model> = match (&self.model, self.all) {
            (None, true) => maglev::dynamics::models::ALL.to_vec(),
            (Some(m), false) if maglev::dynamics::scenario::is_path(m) => {
                maglev::dynamics::scenario::variants(m).map_err(|e| CliError::Usage(e.to_string()))?
            }
            (Some(m), false) => maglev::dynamics::scenario::variants(m)?,
            _ => return Err(CliError::Usage("give a model file or --all".into())),
        };
        // after the models: a bad model file gets its one line, not a note first
        let binaries = self.binaries.binaries();
        for m in selected {
            sayln!("{}", build_fmu(m, self.fmi, &binaries, Path::new(&self.out))?.display());
        }
        Ok(())
    }
}

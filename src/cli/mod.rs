//! The subcommands of `maglev`, one module each: a clap `Args` struct with a
//! `run()` that calls the library and prints its result. No analysis lives
//! here: a command converts its flags into a request of
//! [`maglev::api`], runs it, and prints its serialisable result as a table
//! or, with `--json`, as JSON. A request field is the flag's name without
//! `--` (`nodes` for `--nodes`): messages naming a field are shown with
//! the flag ([`flag`]).

pub mod analyze;
pub mod check;
pub mod fmu;
pub mod gen;
pub mod models;
pub mod reproduce;
pub mod ride;
pub mod simulate;
pub mod ssp;

/// `print!` that ends the program quietly when stdout is closed (`maglev ... | head`).
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if write!(out, $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `println!` with the same behaviour.
macro_rules! sayln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if writeln!(out, $($arg)*).is_err() {
            std::process::exit(0);
        }
    }};
}

pub(crate) use {say, sayln};

/// Everything a command can fail with; each names the offending input.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The generator's message, already `file:line:col: error: ...`.
    #[error(transparent)]
    Gen(#[from] maglev_gen::GenError),
    #[error(transparent)]
    Scenario(#[from] maglev::dynamics::scenario::ScenarioError),
    #[error(transparent)]
    Sim(#[from] maglev::dynamics::dde::SimError),
    #[error("cannot write {0}: {1}")]
    Write(String, std::io::Error),
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    Package(#[from] maglev::fmi::package::PackageError),
    #[error(transparent)]
    Analysis(#[from] maglev::api::AnalysisError),
    #[error(transparent)]
    Chart(#[from] maglev::report::charts::ChartError),
}

impl CliError {
    /// The line printed on stderr.
    pub fn message(&self) -> String {
        let text = match self {
            CliError::Analysis(e) => e.spelt(flag),
            e => e.to_string(),
        };
        // a model file's error is already `FILE:LINE:COL: error: ...` (the compiler's form),
        // wherever it passed through: it says `error:` once
        if located(&text) {
            text
        } else {
            format!("error: {text}")
        }
    }
}

/// Whether `text` starts `FILE:LINE:COL: error: ` (a located model-file error).
fn located(text: &str) -> bool {
    let Some((place, _)) = text.split_once(": error: ") else { return false };
    let mut parts = place.rsplitn(3, ':');
    let (col, line) = (parts.next(), parts.next());
    let digits = |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
    digits(col) && digits(line) && parts.next().is_some_and(|f| !f.is_empty())
}

/// The flag of a request field: `--ignore-constraints` for `ignore_constraints`.
pub fn flag(field: &str) -> String {
    format!("--{}", field.replace('_', "-"))
}

/// A model file named as every command names a model: a path is read, a bare
/// name is a built-in model's file (`delayed_pd`: `models/delayed_pd.toml`,
/// embedded in the binary). `(path shown, text)`.
pub fn model_file(model: &str) -> Result<(String, String), CliError> {
    use maglev::dynamics::scenario::{is_path, ScenarioError};
    if is_path(model) {
        let text = maglev_gen::read_model_text(std::path::Path::new(model))
            .map_err(|e| CliError::Usage(format!("cannot read the model file {model}: {e}")))?;
        return Ok((model.to_string(), text));
    }
    match maglev::dynamics::models::file_of(model) {
        Some((path, text)) => Ok((path.to_string(), text.to_string())),
        None => Err(ScenarioError::UnknownModel(model.to_string(), maglev::dynamics::models::catalogue()).into()),
    }
}

/// Prints a result as pretty JSON.
pub fn print_json(value: &impl serde::Serialize) {
    match serde_json::to_string_pretty(value) {
        Ok(s) => sayln!("{s}"),
        Err(e) => eprintln!("error: the result does not serialise: {e}"),
    }
}

/// The model and its parameters, states and inputs from `MODEL [--variant V] [--set NAME=VALUE]...`.
pub fn scenario(
    model: &str,
    variant: Option<&str>,
    set: &[String],
) -> Result<maglev::dynamics::scenario::Scenario, CliError> {
    let m = maglev::dynamics::scenario::find_model(model, variant)?;
    Ok(maglev::dynamics::scenario::Scenario::new(m, set)?)
}

/// The arguments every analysis takes to name its model.
#[derive(clap::Args, Debug)]
pub struct ModelArgs {
    /// Model name (see `maglev models`) or its model file.
    pub model: String,
    /// Variant (default: the model's first).
    #[arg(long)]
    pub variant: Option<String>,
    /// NAME=VALUE for a parameter, an initial state or an input (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
}

impl ModelArgs {
    pub fn scenario(&self) -> Result<maglev::dynamics::scenario::Scenario, CliError> {
        scenario(&self.model, self.variant.as_deref(), &self.set)
    }
}

/// Checks a command's output files before any work: none may be one of its
/// input files (`--csv` pointed at the model file would overwrite it), by
/// the file itself (symbolic and hard links too), not by how it is spelt.
pub fn distinct_from_inputs(outputs: &[(&str, Option<&str>)], inputs: &[&str]) -> Result<(), CliError> {
    for (flag, out) in outputs {
        let Some(out) = out.filter(|o| *o != "-") else { continue };
        // an output that does not exist yet cannot be an input
        let Ok(o) = std::fs::metadata(out) else { continue };
        for input in inputs.iter().filter(|i| maglev::dynamics::scenario::is_path(i)) {
            if std::fs::metadata(input).is_ok_and(|i| same_file(&o, &i, out, input)) {
                return Err(CliError::Usage(format!(
                    "{flag} {out} is the input file {input}: writing it would destroy the input; give another file"
                )));
            }
        }
    }
    Ok(())
}

/// Whether two paths' metadata name one file.
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata, pa: &str, pb: &str) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let _ = (pa, pb);
        a.dev() == b.dev() && a.ino() == b.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (a, b);
        matches!((std::fs::canonicalize(pa), std::fs::canonicalize(pb)), (Ok(x), Ok(y)) if x == y)
    }
}

/// Whether one of a command's outputs (`--csv -`, `--svg -`, `--json`)
/// takes standard output, which then carries nothing else; two of them
/// cannot share it.
pub fn stdout_taken(outputs: &[(&str, Option<&String>)], json: bool) -> Result<bool, CliError> {
    let mut takers: Vec<&str> = outputs.iter().filter(|(_, p)| p.is_some_and(|p| p == "-")).map(|(f, _)| *f).collect();
    if json {
        takers.push("--json");
    }
    if takers.len() > 1 {
        let both = if takers.len() == 2 { "both" } else { "all" };
        return Err(CliError::Usage(format!(
            "{} cannot {both} write to standard output; give all but one of them a file",
            takers.join(" and ")
        )));
    }
    Ok(takers.iter().any(|t| *t != "--json"))
}

/// Writes `text` to an output path (its folders created, `-` for standard output).
pub fn write_output(path: &str, text: &str) -> Result<(), CliError> {
    maglev::report::output::write(std::path::Path::new(path), text).map_err(|e| CliError::Write(path.to_string(), e))
}

/// `--range LO HI` as the request's `(LO, HI)` (clap gives exactly two values).
pub fn range(r: &Option<Vec<f64>>) -> Option<(f64, f64)> {
    r.as_ref().map(|r| (r[0], r[1]))
}

//! `maglev-gen`: reads model description files (TOML) and emits Rust source
//! with the right-hand side, outputs, equilibrium, sparse Jacobians with
//! respect to states, delayed states, inputs and parameters, and the second-
//! and third-order Taylor coefficients of every model variant.
//!
//! ```
//! let src = r#"
//! [model]
//! name = "spring"
//! description = "a linear oscillator"
//! source = "textbook"
//!
//! [[parameter]]
//! name = "k"
//! value = 4.0
//! unit = "1/s^2"
//!
//! [[state]]
//! name = "q"
//! unit = "m"
//!
//! [[state]]
//! name = "v"
//! unit = "m/s"
//!
//! [dynamics]
//! equations = ["der(q) = v", "der(v) = -k*q"]
//! "#;
//! let out = maglev_gen::generate_str("spring.toml", src).unwrap();
//! assert!(out.code.contains("pub struct Spring"));
//! ```

pub mod derivs;
pub mod emit;
pub mod error;
pub mod identity;
pub mod parse;
pub mod rust;
pub mod spec;
pub mod sym;
pub mod tape;

pub use error::{ErrorKind, GenError};

/// The generated source of one model file.
#[derive(Clone, Debug)]
pub struct Generated {
    /// Module name (the model's `name`).
    pub module: String,
    /// Formatted Rust source, with a header naming the model file.
    pub code: String,
    /// Type names of the variants, in file order.
    pub types: Vec<String>,
}

/// The longest model file read, bytes (64 MiB: a 10^4-state model is
/// about 2 MiB).
pub const MAX_FILE_BYTES: u64 = 64 << 20;

/// The text of a model file: a regular file (a FIFO, a device or a folder
/// would block or never end), at most [`MAX_FILE_BYTES`], in UTF-8. The
/// error is the reason, for the caller to put after the path.
pub fn read_model_text(path: &std::path::Path) -> Result<String, String> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(|e| e.to_string())?;
    if meta.is_dir() {
        return Err("it is a folder, not a model file".into());
    }
    if !meta.is_file() {
        return Err("it is not a regular file (a pipe, socket or device): give the model file itself".into());
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!("it has {} bytes, more than the {MAX_FILE_BYTES} a model file may have", meta.len()));
    }
    let mut text = String::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(MAX_FILE_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| e.to_string())?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(format!("it grew past the {MAX_FILE_BYTES} bytes a model file may have while being read"));
    }
    Ok(text)
}

/// Generates code for a model file on disk.
pub fn generate_file(path: &str) -> Result<Generated, GenError> {
    let text = read_model_text(std::path::Path::new(path)).map_err(|e| GenError {
        file: path.to_string(),
        line: 1,
        col: 1,
        kind: ErrorKind::Io(e),
    })?;
    generate_str(path, &text)
}

/// Generates code for model text; `file` names it in messages and in the header.
pub fn generate_str(file: &str, text: &str) -> Result<Generated, GenError> {
    let mut models = spec::resolve_str(file, text)?;
    let module = models[0].name.clone();
    let (code, types) = emit::emit_file(&module, &mut models).map_err(|e| GenError {
        file: file.to_string(),
        line: 1,
        col: 1,
        kind: ErrorKind::Toml(format!("internal generator error: {e}")),
    })?;
    Ok(Generated { module, code, types })
}

/// Source of the registry listing every generated model variant.
pub fn registry(files: &[Generated]) -> String {
    let mut s = String::from("/// Every generated model variant, in file order.\npub static ALL: &[&dyn crate::dynamics::model::Model] = &[\n");
    for g in files {
        for t in &g.types {
            s.push_str(&format!("    &{}::{},\n", g.module, t));
        }
    }
    s.push_str("];\n");
    s
}

/// Evaluates one expression of the model language with the given variable
/// values, through the generator's own parser, lowering (with its checks),
/// symbolic graph and simplifier (functions as in model files; no delays).
///
/// ```
/// assert_eq!(maglev_gen::evaluate("-2^2 + x", &[("x", 1.0)]).unwrap(), -3.0);
/// assert!(maglev_gen::evaluate("y", &[("x", 1.0)]).unwrap_err().contains("unknown symbol"));
/// ```
pub fn evaluate(text: &str, vars: &[(&str, f64)]) -> Result<f64, String> {
    let mut g = sym::Graph::new();
    let names: Vec<&str> = vars.iter().map(|(n, _)| *n).collect();
    let id = spec::lower_expression("expression", text, &names, &mut g).map_err(|e| e.to_string())?;
    Ok(g.eval(id, &|v| match v {
        sym::Var::Param(i) => vars[i].1,
        _ => f64::NAN,
    }))
}

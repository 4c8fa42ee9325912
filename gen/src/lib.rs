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

pub mod emit;
pub mod error;
pub mod parse;
pub mod spec;
pub mod sym;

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

/// Generates code for a model file on disk.
pub fn generate_file(path: &str) -> Result<Generated, GenError> {
    let text = std::fs::read_to_string(path).map_err(|e| GenError {
        file: path.to_string(),
        line: 1,
        col: 1,
        kind: ErrorKind::Io(e.to_string()),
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
/// values, through the same parser, symbolic graph and simplifier the
/// generator uses (functions as in model files; no delays).
pub fn evaluate(text: &str, vars: &[(&str, f64)]) -> Result<f64, String> {
    let ast = parse::parse_expr(text).map_err(|e| format!("{} at byte {}", e.message, e.offset))?;
    let mut g = sym::Graph::new();
    let id = lower_simple(&ast, vars, &mut g)?;
    Ok(g.eval(id, &|v| match v {
        sym::Var::Param(i) => vars[i].1,
        _ => f64::NAN,
    }))
}

fn lower_simple(a: &parse::Ast, vars: &[(&str, f64)], g: &mut sym::Graph) -> Result<sym::Id, String> {
    use parse::{AstKind, BinOp};
    Ok(match &a.kind {
        AstKind::Num(v) => g.cst(*v),
        AstKind::Ident(n) if n == "pi" => g.cst(std::f64::consts::PI),
        AstKind::Ident(n) => {
            let i = vars.iter().position(|(k, _)| k == n).ok_or_else(|| format!("unknown symbol `{n}`"))?;
            g.var(sym::Var::Param(i))
        }
        AstKind::Neg(x) => {
            let x = lower_simple(x, vars, g)?;
            g.neg(x)
        }
        AstKind::Bin(op, l, r) => {
            let (l, r) = (lower_simple(l, vars, g)?, lower_simple(r, vars, g)?);
            match op {
                BinOp::Add => g.add(l, r),
                BinOp::Sub => g.sub(l, r),
                BinOp::Mul => g.mul(l, r),
                BinOp::Div => g.div(l, r),
                BinOp::Pow => g.pow(l, r),
            }
        }
        AstKind::Call(n, _, args) => {
            let f = sym::Fun::from_name(n).ok_or_else(|| format!("unknown function `{n}`"))?;
            if args.len() != 1 {
                return Err(format!("function `{n}` takes 1 argument"));
            }
            let x = lower_simple(&args[0], vars, g)?;
            g.fun(f, x)
        }
    })
}

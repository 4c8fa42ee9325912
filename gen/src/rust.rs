//! Small typed builders for the generated Rust: values (the `INFO` literal),
//! functions and impl blocks. The emitter fills them; they render to source
//! text that `prettyplease` formats. Expressions stay strings built with
//! precedence by the emitter's `Body`.

use std::fmt::Write;

/// A constant value in generated code.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Str(String),
    F64(f64),
    Bool(bool),
    Usize(usize),
    OptF64(Option<f64>),
    OptUsize(Option<usize>),
    /// `(a, b, ...)`.
    Tuple(Vec<Value>),
    /// `&[a, b]`: a borrowed slice, elements joined by `, `.
    Slice(Vec<Value>),
    /// `&[a,b,]`: a borrowed slice, every element followed by `,`.
    SliceTrailing(Vec<Value>),
    /// `Name { field: value, ... }`.
    Struct(&'static str, Vec<(&'static str, Value)>),
}

impl Value {
    pub fn str(s: &str) -> Value {
        Value::Str(s.to_string())
    }

    /// The source text. The text of a model's `INFO` is also what its GUID is
    /// hashed from, so this rendering is part of the GUID's definition.
    pub fn render(&self) -> String {
        match self {
            Value::Str(s) => format!("{s:?}"),
            Value::F64(v) => format!("{v:?}"),
            Value::Bool(b) => b.to_string(),
            Value::Usize(n) => n.to_string(),
            Value::OptF64(Some(v)) => format!("Some({v:?})"),
            Value::OptF64(None) => "None".to_string(),
            Value::OptUsize(Some(v)) => format!("Some({v})"),
            Value::OptUsize(None) => "None".to_string(),
            Value::Tuple(vs) => format!("({})", join(vs)),
            Value::Slice(vs) => format!("&[{}]", join(vs)),
            Value::SliceTrailing(vs) => format!("&[{}]", vs.iter().map(|v| v.render() + ",").collect::<String>()),
            Value::Struct(name, fields) => {
                let body = fields.iter().map(|(k, v)| format!("{k}: {}", v.render())).collect::<Vec<_>>().join(", ");
                format!("{name} {{ {body} }}")
            }
        }
    }
}

fn join(vs: &[Value]) -> String {
    vs.iter().map(Value::render).collect::<Vec<_>>().join(", ")
}

/// A function of the generated code.
#[derive(Clone, Debug, Default)]
pub struct Function {
    /// Doc comment lines (without `///`).
    pub doc: Vec<String>,
    /// `#[allow(unused_variables)]`: the body need not use every argument.
    pub allow_unused: bool,
    pub public: bool,
    pub name: String,
    /// Generic parameters, e.g. `T: Scalar`.
    pub generics: Option<String>,
    /// `self` by reference as the first argument.
    pub by_ref_self: bool,
    /// `(name, type)` pairs.
    pub args: Vec<(String, String)>,
    pub returns: Option<String>,
    /// Statements, one per line.
    pub body: Vec<String>,
}

impl Function {
    pub fn new(name: &str) -> Self {
        Function { name: name.to_string(), ..Default::default() }
    }

    /// Arguments from `name: type` pairs written as one string each.
    pub fn args(mut self, args: &[&str]) -> Self {
        self.args = args
            .iter()
            .map(|a| {
                let (n, t) = a.split_once(':').unwrap_or((a, ""));
                (n.trim().to_string(), t.trim().to_string())
            })
            .collect();
        self
    }

    /// A forwarding body: `Self::target(arg, ...)` with the same arguments.
    pub fn forward(mut self, target: &str) -> Self {
        let names: Vec<&str> = self.args.iter().map(|(n, _)| n.as_str()).collect();
        self.body = vec![format!("Self::{target}({})", names.join(", "))];
        self
    }

    pub fn render(&self, out: &mut String) {
        for line in &self.doc {
            let _ = writeln!(out, "///{}{line}", if line.is_empty() { "" } else { " " });
        }
        if self.allow_unused {
            out.push_str("#[allow(unused_variables)] ");
        }
        if self.public {
            out.push_str("pub ");
        }
        let generics = self.generics.as_ref().map(|g| format!("<{g}>")).unwrap_or_default();
        let mut args: Vec<String> = self.args.iter().map(|(n, t)| format!("{n}: {t}")).collect();
        if self.by_ref_self {
            args.insert(0, "&self".to_string());
        }
        let ret = self.returns.as_ref().map(|r| format!(" -> {r}")).unwrap_or_default();
        let _ = writeln!(out, "fn {}{generics}({}){ret} {{", self.name, args.join(", "));
        for line in &self.body {
            out.push_str(line);
            if !line.ends_with('\n') {
                out.push('\n');
            }
        }
        out.push_str("}\n");
    }
}

/// An item inside an impl block.
#[derive(Clone, Debug)]
pub enum Item {
    Const { doc: String, name: String, ty: String, value: String },
    Function(Function),
}

/// `impl Type { ... }` or `impl Trait for Type { ... }`.
#[derive(Clone, Debug)]
pub struct Impl {
    pub trait_name: Option<String>,
    pub ty: String,
    pub items: Vec<Item>,
}

impl Impl {
    pub fn render(&self, out: &mut String) {
        match &self.trait_name {
            Some(t) => {
                let _ = writeln!(out, "impl {t} for {} {{", self.ty);
            }
            None => {
                let _ = writeln!(out, "impl {} {{", self.ty);
            }
        }
        for item in &self.items {
            match item {
                Item::Const { doc, name, ty, value } => {
                    let _ = writeln!(out, "/// {doc}\npub const {name}: {ty} = {value};");
                }
                Item::Function(f) => f.render(out),
            }
        }
        out.push_str("}\n");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_render_as_rust() {
        let v = Value::Struct(
            "P",
            vec![
                ("a", Value::str("x")),
                ("b", Value::OptF64(Some(1.0))),
                ("c", Value::Slice(vec![Value::Usize(1), Value::Usize(2)])),
            ],
        );
        assert_eq!(v.render(), r#"P { a: "x", b: Some(1.0), c: &[1, 2] }"#);
        assert_eq!(Value::SliceTrailing(vec![Value::Bool(true)]).render(), "&[true,]");
    }

    #[test]
    fn functions_render_and_parse() {
        let f = Function { public: true, generics: Some("T: Copy".into()), ..Function::new("id") }
            .args(&["x: T"])
            .forward("inner");
        let mut s = String::new();
        f.render(&mut s);
        assert_eq!(s, "pub fn id<T: Copy>(x: T) {\nSelf::inner(x)\n}\n");
    }
}

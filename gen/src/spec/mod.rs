//! Model files: the TOML schema (read with serde) and its resolution into a
//! checked model whose expressions live in one symbolic [`Graph`].
//!
//! The format is documented in docs/model-files.md; every error names the
//! file, line and column.

//!
//! This module: the resolved model and its resolution (names, variants,
//! equations, equilibrium, derived constants in order); `schema`: the TOML
//! as read; `lower`: expressions into the graph.

mod lower;
mod schema;

pub(crate) use lower::lower_expression;
use lower::{Ctx, Lowerer, Scope, Sym};
use schema::{DerivedSpec, FileSpec, VariantSpec, S};

use std::collections::{HashMap, HashSet};

use crate::error::{ErrorKind, GenError, Locator};
use crate::parse::{parse_expr, Ast, AstKind};
use crate::sym::{Graph, Id};

/// A parameter (delays included) of a resolved model.
#[derive(Clone, Debug)]
pub struct Param {
    pub name: String,
    pub value: f64,
    pub unit: String,
    pub symbol: String,
    pub description: String,
    pub tunable: bool,
    pub is_delay: bool,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// A named quantity with a unit (state, derived constant, output).
#[derive(Clone, Debug)]
pub struct Quantity {
    pub name: String,
    pub unit: String,
    pub description: String,
    pub symbol: String,
}

/// An input with its default (equilibrium) value.
#[derive(Clone, Debug)]
pub struct Input {
    pub name: String,
    pub unit: String,
    pub description: String,
    /// The default value (of the parameter below, at its default, where one is named).
    pub default: f64,
    /// The parameter whose value the default takes, if one is named.
    pub default_param: Option<usize>,
}

/// A random profile of the model (`[[profile]]`): the harmonic
/// superposition of a spectrum that the maglev crate's
/// `dynamics::profile::build` tabulates from the parameters (in `pd`, after
/// the derived constants, three numbers per harmonic).
#[derive(Clone, Debug)]
pub struct Profile {
    pub name: String,
    pub unit: String,
    pub description: String,
    /// The spectrum's family: `german`.
    pub spectrum: String,
    /// The spectrum's constants (`A`, `Omega_c`, `Omega_r` for `german`; 0
    /// for a table), then `Omega_min`, `Omega_max` and `seed`: expressions of
    /// the parameters, six per profile.
    pub args: Vec<Id>,
    /// The points `(Omega, S)` of a `table` spectrum (empty for `german`).
    pub points: Vec<(f64, f64)>,
    pub harmonics: usize,
}

/// The numbers a profile's table holds per harmonic (`Omega_k`, `a_k`, `phi_k`).
pub const PER_HARMONIC: usize = 3;

impl Resolved {
    /// Where profile `k`'s table lies in `pd`: after the parameters, the
    /// derived constants and the tables before it.
    pub fn profile_range(&self, k: usize) -> (usize, usize) {
        let from = self.params.len()
            + self.derived.len()
            + self.profiles[..k].iter().map(|p| PER_HARMONIC * p.harmonics).sum::<usize>();
        (from, from + PER_HARMONIC * self.profiles[k].harmonics)
    }
}

/// The spectrum families a `[[profile]]` may name.
pub const SPECTRA: &[&str] = &["german", "table"];

/// A model with one variant applied, all names resolved and all expressions
/// in `graph`.
pub struct Resolved {
    /// The file path as given to the generator.
    pub file: String,
    pub name: String,
    /// Variant name (`None`: the model has no variants).
    pub variant: Option<String>,
    pub variant_description: String,
    pub description: String,
    pub source: String,
    pub params: Vec<Param>,
    /// Derived constants in evaluation order; definitions in `graph.derived`.
    pub derived: Vec<Quantity>,
    pub states: Vec<Quantity>,
    pub inputs: Vec<Input>,
    pub outputs: Vec<Quantity>,
    pub output_exprs: Vec<Id>,
    /// Random profiles, in declaration order (`Node::Profile(k, ..)`).
    pub profiles: Vec<Profile>,
    /// Constraints `expr > 0`: (name, message, expression).
    pub constraints: Vec<(String, String, Id)>,
    /// Each delay of `Var::Delayed`: `(parameter index, factor)` terms
    /// (`graph.delays`), in the order the equations first write them.
    pub delays: Vec<Vec<(usize, f64)>>,
    /// Source text of each equation, in state order.
    pub equation_src: Vec<String>,
    pub rhs: Vec<Id>,
    pub equilibrium: Vec<Id>,
    pub equilibrium_exact: bool,
    pub graph: Graph,
}

const RESERVED: &[&str] =
    &["t", "pi", "der", "sqrt", "exp", "ln", "sin", "cos", "tan", "atan", "sinh", "cosh", "tanh", "abs", "pow"];

const RUST_KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "crate", "else", "enum", "extern", "false", "fn", "for", "if", "impl", "in",
    "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "self", "Self", "static", "struct", "super",
    "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn", "abstract", "become", "box",
    "do", "final", "macro", "override", "priv", "typeof", "unsized", "virtual", "yield", "try", "gen",
];

/// Resolves every variant of a model given as text; `file` is used in messages.
pub fn resolve_str(file: &str, text: &str) -> Result<Vec<Resolved>, GenError> {
    let loc = Locator { file, text };
    if text.trim().is_empty() || text.lines().all(|l| l.trim().is_empty() || l.trim_start().starts_with('#')) {
        return Err(loc.err(0, ErrorKind::Empty));
    }
    let spec: FileSpec = toml::from_str(text).map_err(|e| {
        let off = e.span().map(|s| s.start).unwrap_or(0);
        loc.err(off, ErrorKind::Toml(e.message().trim().to_string()))
    })?;
    if let Ok(table) = toml::de::DeTable::parse(text) {
        let value = toml::de::DeValue::Table(table.get_ref().clone());
        check_text(&loc, None, &toml::Spanned::new(table.span(), value))?;
    }
    let mut out = Vec::new();
    if spec.variant.is_empty() {
        out.push(resolve_variant(&loc, &spec, None)?);
    } else {
        out.push(resolve_variant(&loc, &spec, None)?);
        let base = spec.model.base_variant.as_deref().unwrap_or("base");
        let mut seen: Vec<(&str, usize)> = vec![(base, loc.line_of(spec.model.name.span().start))];
        if let Some(b) = &spec.model.base_variant {
            // not spanned by serde: located at its key
            let at = text.find("base_variant").unwrap_or(0);
            check_name(&loc, &toml::Spanned::new(at..at + b.len(), b.clone()))?;
        }
        for v in &spec.variant {
            check_name(&loc, &v.name)?;
            let name = v.name.get_ref().as_str();
            if let Some(&(_, line)) = seen.iter().find(|(n, _)| *n == name) {
                return Err(loc.err(v.name.span().start, ErrorKind::Duplicate(name.to_string(), line)));
            }
            seen.push((name, loc.line_of(v.name.span().start)));
        }
        for v in &spec.variant {
            out.push(resolve_variant(&loc, &spec, Some(v))?);
        }
    }
    Ok(out)
}

/// Free text (a description, a source) on one line, its runs of white
/// space (tabs, line breaks of a multi-line string) one space: as an XML
/// attribute and a doc comment take it.
fn prose(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Every string of the file (keys too) is text that an FMU's XML and a
/// terminal can carry: no control character but tab, line feed and
/// carriage return in free text (a NUL makes modelDescription.xml
/// invalid; a line break in a unit broke the generated code), nor U+FFFE
/// and U+FFFF (not XML characters); and every
/// number in a unit is an exponent of at most two digits (`m^2147483647`
/// once wrapped to -2147483648 in the FMU's unit definitions).
fn check_text(loc: &Locator, key: Option<&str>, v: &toml::Spanned<toml::de::DeValue<'_>>) -> Result<(), GenError> {
    use toml::de::DeValue;
    let at = v.span().start;
    match v.get_ref() {
        DeValue::String(text) => {
            let not_xml = |c: char| matches!(c, '\u{FFFE}' | '\u{FFFF}');
            // free text may span lines (folded to one by `prose`); a name, unit or expression may not
            let prose = matches!(key, Some("description" | "source" | "base_description"));
            let spacing = |c: char| prose && matches!(c, '\t' | '\n' | '\r');
            if let Some((i, c)) = text.chars().enumerate().find(|&(_, c)| (c.is_control() && !spacing(c)) || not_xml(c))
            {
                let what = if not_xml(c) {
                    "the character"
                } else if matches!(c, '\t' | '\n' | '\r') {
                    "a tab or line break (only descriptions and sources may have them), the character"
                } else {
                    "the control character"
                };
                return Err(loc.err(
                    at,
                    ErrorKind::BadText(format!(
                        "the string has {what} U+{:04X} at character {}, which an FMU's XML cannot carry: write text without it",
                        c as u32,
                        i + 1
                    )),
                ));
            }
            if key == Some("unit") {
                let digits = text.split(|c: char| !c.is_ascii_digit()).find(|d| d.len() > 2);
                if let Some(d) = digits {
                    return Err(loc.err(
                        at,
                        ErrorKind::BadText(format!("unit `{text}`: the exponent {d} has more than two digits")),
                    ));
                }
            }
            Ok(())
        }
        DeValue::Array(items) => items.iter().try_for_each(|x| check_text(loc, key, x)),
        DeValue::Table(t) => t.iter().try_for_each(|(k, x)| {
            let name = k.get_ref();
            if name.chars().any(|c| c.is_control()) {
                return Err(loc.err(k.span().start, ErrorKind::BadText("a key has a control character".into())));
            }
            check_text(loc, Some(name), x)
        }),
        _ => Ok(()),
    }
}

/// A parameter's declared range is a range (`min`, `max` numbers, `min <=
/// max`, at least 0 for a delay) that holds its value; a tunable delay
/// declares `max`, the longest past an FMU keeps for it.
fn check_range(loc: &Locator, p: &Param, value_at: usize, d: &schema::ParamSpec) -> Result<(), GenError> {
    let bad = |at: usize, why: String| Err(loc.err(at, ErrorKind::Range(format!("parameter {}: {why}", p.name))));
    for (key, bound) in [("min", &d.min), ("max", &d.max)] {
        if let Some(b) = bound {
            if b.get_ref().is_nan() {
                return bad(b.span().start, format!("{key} = NaN is not a number"));
            }
        }
    }
    let lo = p.min.unwrap_or(f64::NEG_INFINITY).max(if p.is_delay { 0.0 } else { f64::NEG_INFINITY });
    let hi = p.max.unwrap_or(f64::INFINITY);
    if let (Some(min), Some(max)) = (&d.min, &d.max) {
        if min.get_ref() > max.get_ref() {
            return bad(min.span().start, format!("min = {} exceeds max = {}", min.get_ref(), max.get_ref()));
        }
    }
    if p.is_delay && hi < 0.0 {
        return bad(
            d.max.as_ref().map_or(value_at, |m| m.span().start),
            format!("max = {hi} s: a delay is at least 0 s"),
        );
    }
    if !(p.value >= lo && p.value <= hi) {
        let why = if p.is_delay && p.value < 0.0 {
            format!("{} = {} s: a delay is at least 0 s (a negative delay would read the future)", p.name, p.value)
        } else {
            format!("{} = {} lies outside its declared range [{lo}, {hi}]", p.name, p.value)
        };
        return bad(value_at, why);
    }
    if p.is_delay && p.tunable && !hi.is_finite() {
        return bad(
            d.name.span().start,
            "a tunable delay declares `max` (s): an FMU keeps the past that the longest value needs".into(),
        );
    }
    Ok(())
}

fn check_name(loc: &Locator, name: &S<String>) -> Result<(), GenError> {
    let n = name.get_ref();
    let ok = n.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !n.contains("__")
        && !n.ends_with('_');
    if !ok {
        return Err(loc.err(name.span().start, ErrorKind::BadName(n.clone())));
    }
    if RESERVED.contains(&n.as_str()) || RUST_KEYWORDS.contains(&n.as_str()) {
        return Err(loc.err(name.span().start, ErrorKind::Reserved(n.clone())));
    }
    Ok(())
}

/// Byte offset of the first character of a TOML string's content.
fn content_offset(text: &str, span_start: usize) -> usize {
    let rest = &text[span_start.min(text.len())..];
    if rest.starts_with("\"\"\"") || rest.starts_with("'''") {
        let after = span_start + 3;
        if text[after..].starts_with('\n') {
            after + 1
        } else if text[after..].starts_with("\r\n") {
            after + 2
        } else {
            after
        }
    } else {
        span_start + 1
    }
}

/// Splits `der(x) = expr` into the state name (with offset) and the expression (with offset).
fn split_equation<'t>(loc: &Locator, src: &'t str, base: usize) -> Result<(&'t str, usize, &'t str, usize), GenError> {
    let bad = |off: usize| loc.err(base + off, ErrorKind::BadEquation);
    let lead = src.len() - src.trim_start().len();
    let s = &src[lead..];
    if !s.starts_with("der") {
        return Err(bad(lead));
    }
    let rest = &s[3..];
    let rest_trim = rest.trim_start();
    if !rest_trim.starts_with('(') {
        return Err(bad(lead + 3));
    }
    let open = lead + 3 + (rest.len() - rest_trim.len());
    let close = src[open..].find(')').map(|i| open + i).ok_or_else(|| bad(open))?;
    let inner = &src[open + 1..close];
    let name = inner.trim();
    let name_off = open + 1 + (inner.len() - inner.trim_start().len());
    let after = &src[close + 1..];
    let after_trim = after.trim_start();
    if !after_trim.starts_with('=') {
        return Err(bad(close + 1 + (after.len() - after_trim.len())));
    }
    let eq = close + 1 + (after.len() - after_trim.len());
    let expr = &src[eq + 1..];
    Ok((name, name_off, expr, eq + 1))
}

fn resolve_variant(loc: &Locator, spec: &FileSpec, variant: Option<&VariantSpec>) -> Result<Resolved, GenError> {
    let text = loc.text;
    check_name(loc, &spec.model.name)?;
    // ---- names and duplicates
    let mut first_line: HashMap<String, usize> = HashMap::new();
    let mut declare = |n: &S<String>| -> Result<(), GenError> {
        check_name(loc, n)?;
        let line = loc.line_of(n.span().start);
        if let Some(&l) = first_line.get(n.get_ref()) {
            return Err(loc.err(n.span().start, ErrorKind::Duplicate(n.get_ref().clone(), l)));
        }
        first_line.insert(n.get_ref().clone(), line);
        Ok(())
    };
    let mut derived_specs: Vec<DerivedSpec> = spec.derived.clone();
    if let Some(v) = variant {
        for d in &v.derived {
            if let Some(existing) = derived_specs.iter_mut().find(|e| e.name.get_ref() == d.name.get_ref()) {
                *existing = d.clone();
            } else {
                derived_specs.push(d.clone());
            }
        }
    }
    for p in spec.parameter.iter().chain(spec.delay.iter()) {
        declare(&p.name)?;
    }
    for d in &derived_specs {
        declare(&d.name)?;
    }
    for s in &spec.state {
        declare(&s.name)?;
    }
    for i in &spec.input {
        declare(&i.name)?;
    }
    for p in &spec.profile {
        declare(&p.name)?;
    }
    let mut out_names = HashMap::new();
    for o in &spec.output {
        check_name(loc, &o.name)?;
        if let Some(&l) = out_names.get(o.name.get_ref()) {
            return Err(loc.err(o.name.span().start, ErrorKind::Duplicate(o.name.get_ref().clone(), l)));
        }
        out_names.insert(o.name.get_ref().clone(), loc.line_of(o.name.span().start));
    }
    if spec.state.is_empty() {
        return Err(loc.err(spec.model.name.span().start, ErrorKind::NoStates));
    }

    // ---- parameters (variant overrides)
    let mut params: Vec<Param> = spec
        .parameter
        .iter()
        .map(|p| (p, false))
        .chain(spec.delay.iter().map(|p| (p, true)))
        .map(|(p, is_delay)| Param {
            name: p.name.get_ref().clone(),
            value: *p.value.get_ref(),
            unit: if is_delay && p.unit.is_empty() { "s".into() } else { p.unit.clone() },
            symbol: p.symbol.clone().unwrap_or_else(|| p.name.get_ref().clone()),
            description: prose(&p.description),
            tunable: p.tunable,
            is_delay,
            min: p.min.as_ref().map(|m| *m.get_ref()),
            max: p.max.as_ref().map(|m| *m.get_ref()),
        })
        .collect();
    // where each value was given, for messages: the declaration's value, or a variant's key
    let mut given: Vec<usize> = spec.parameter.iter().chain(spec.delay.iter()).map(|p| p.value.span().start).collect();
    if let Some(v) = variant {
        for (k, val) in &v.parameters {
            match params.iter().position(|p| &p.name == k.get_ref()) {
                Some(i) => {
                    params[i].value = *val;
                    given[i] = k.span().start;
                }
                None => return Err(loc.err(k.span().start, ErrorKind::UnknownParameter(k.get_ref().clone()))),
            }
        }
    }
    let declared: Vec<_> = spec.parameter.iter().chain(spec.delay.iter()).collect();
    for ((p, &at), d) in params.iter().zip(&given).zip(&declared) {
        if !p.value.is_finite() {
            return Err(loc.err(at, ErrorKind::NonFiniteValue(format!("parameter {} = {}", p.name, p.value))));
        }
        check_range(loc, p, at, d)?;
    }
    let mut scope = Scope { names: HashMap::new(), delays: HashMap::new() };
    for (i, p) in params.iter().enumerate() {
        scope.names.insert(p.name.clone(), Sym::Param(i));
    }
    for (k, p) in spec.delay.iter().enumerate() {
        scope.delays.insert(p.name.get_ref().clone(), spec.parameter.len() + k);
    }
    for d in &derived_specs {
        scope.names.insert(d.name.get_ref().clone(), Sym::Derived);
    }
    for (i, s) in spec.state.iter().enumerate() {
        scope.names.insert(s.name.get_ref().clone(), Sym::State(i));
    }
    for (i, s) in spec.input.iter().enumerate() {
        scope.names.insert(s.name.get_ref().clone(), Sym::Input(i));
    }
    for (k, p) in spec.profile.iter().enumerate() {
        scope.names.insert(p.name.get_ref().clone(), Sym::Profile(k));
    }

    // ---- derived constants: parse, order by dependency, lower
    let mut derived_ast = Vec::new();
    for d in &derived_specs {
        let base = content_offset(text, d.expr.span().start);
        let ast = parse_expr(d.expr.get_ref()).map_err(|e| loc.err(base + e.offset, ErrorKind::Syntax(e.message)))?;
        derived_ast.push((ast, base));
    }
    let derived_names: Vec<String> = derived_specs.iter().map(|d| d.name.get_ref().clone()).collect();
    let order = derived_order(loc, &derived_specs, &derived_ast, &derived_names)?;
    let mut derived_index = HashMap::new();
    for (pos, &j) in order.iter().enumerate() {
        derived_index.insert(derived_names[j].clone(), pos);
    }
    let mut graph = Graph::new();
    let mut derived_defs = vec![None; order.len()];
    for &j in &order {
        let (ast, base) = &derived_ast[j];
        let mut lw = Lowerer {
            loc,
            scope: &scope,
            graph: &mut graph,
            derived_index: &derived_index,
            base: *base,
            ctx: Ctx::Derived,
        };
        let id = lw.lower(ast)?;
        derived_defs[derived_index[&derived_names[j]]] = Some(id);
    }
    graph.derived = derived_defs.into_iter().map(|d| d.expect("every derived constant lowered")).collect();
    let derived: Vec<Quantity> = order
        .iter()
        .map(|&j| Quantity {
            name: derived_names[j].clone(),
            unit: derived_specs[j].unit.clone(),
            description: prose(&derived_specs[j].description),
            symbol: derived_names[j].clone(),
        })
        .collect();

    // ---- random profiles: their arguments are expressions of the parameters
    let mut profiles = Vec::new();
    for p in &spec.profile {
        let family = p.spectrum.get_ref();
        if !SPECTRA.contains(&family.as_str()) {
            return Err(loc.err(
                p.spectrum.span().start,
                ErrorKind::Profile(format!("unknown spectrum `{family}` (known: {})", SPECTRA.join(", "))),
            ));
        }
        let n = *p.harmonics.get_ref();
        if !(1..=100_000).contains(&n) {
            return Err(loc.err(
                p.harmonics.span().start,
                ErrorKind::Profile(format!("profile {}: harmonics = {n} must lie in [1, 100000]", p.name.get_ref())),
            ));
        }
        let perr =
            |at: usize, why: String| loc.err(at, ErrorKind::Profile(format!("profile {}: {why}", p.name.get_ref())));
        let constants = [("A", &p.a), ("Omega_c", &p.omega_c), ("Omega_r", &p.omega_r)];
        let table = family == "table";
        for (key, v) in constants {
            match (v, table) {
                (None, false) => {
                    return Err(perr(p.spectrum.span().start, format!("the `german` spectrum needs `{key}`")))
                }
                (Some(v), true) => {
                    return Err(perr(v.span().start, format!("a `table` spectrum takes its points, not `{key}`")))
                }
                _ => {}
            }
        }
        let points: Vec<(f64, f64)> = match (&p.table, table) {
            (None, true) => {
                return Err(perr(
                    p.spectrum.span().start,
                    "a `table` spectrum needs `table = [[Omega, S], ...]`".into(),
                ))
            }
            (Some(t), false) => return Err(perr(t.span().start, "`table` belongs to `spectrum = \"table\"`".into())),
            (None, false) => vec![],
            (Some(t), true) => {
                let pts: Vec<(f64, f64)> = t.get_ref().iter().map(|&[w, s]| (w, s)).collect();
                if pts.len() < 2 {
                    return Err(perr(
                        t.span().start,
                        format!("the table has {} point(s); it needs at least two", pts.len()),
                    ));
                }
                for (k, &(w, s)) in pts.iter().enumerate() {
                    if !(w > 0.0 && w.is_finite() && s > 0.0 && s.is_finite()) {
                        return Err(perr(
                            t.span().start,
                            format!("point {} = [{w}, {s}]: Omega and S must be positive and finite", k + 1),
                        ));
                    }
                    if k > 0 && !(w > pts[k - 1].0) {
                        return Err(perr(
                            t.span().start,
                            format!("point {} has Omega = {w} after {}: Omega must increase", k + 1, pts[k - 1].0),
                        ));
                    }
                }
                pts
            }
        };
        let given: Vec<Option<&S<String>>> = constants
            .iter()
            .map(|(_, v)| v.as_ref())
            .chain([Some(&p.omega_min), Some(&p.omega_max), Some(&p.seed)])
            .collect();
        let mut args = Vec::new();
        for e in given {
            let Some(e) = e else {
                // a table's unused constants
                args.push(graph.cst(0.0));
                continue;
            };
            let base = content_offset(text, e.span().start);
            let ast = parse_expr(e.get_ref()).map_err(|er| loc.err(base + er.offset, ErrorKind::Syntax(er.message)))?;
            let mut lw = Lowerer {
                loc,
                scope: &scope,
                graph: &mut graph,
                derived_index: &derived_index,
                base,
                ctx: Ctx::Derived,
            };
            args.push(lw.lower(&ast)?);
        }
        profiles.push(Profile {
            name: p.name.get_ref().clone(),
            unit: p.unit.clone(),
            description: prose(&p.description),
            spectrum: family.clone(),
            args,
            points,
            harmonics: n as usize,
        });
    }

    // ---- equations (variant replaces by state)
    let mut eq_by_state: HashMap<String, (String, usize, Id)> = HashMap::new();
    // the states whose equations the variant replaces: the delays only their
    // base equations write (`x(t - 2*tau)`) are not delays of the variant
    // (the nodes those equations leave in the graph are reached from no root)
    let replaced: HashSet<String> = variant
        .map(|v| {
            v.equations
                .iter()
                .filter_map(|e| split_equation(loc, e.get_ref(), 0).ok().map(|(name, ..)| name.to_string()))
                .collect()
        })
        .unwrap_or_default();
    let mut lower_equations = |eqs: &[S<String>], graph: &mut Graph, replace: bool| -> Result<(), GenError> {
        let mut seen_here = HashSet::new();
        for e in eqs {
            let base = content_offset(text, e.span().start);
            let (name, name_off, expr, expr_off) = split_equation(loc, e.get_ref(), base)?;
            match scope.names.get(name) {
                Some(Sym::State(_)) => {}
                _ => return Err(loc.err(base + name_off, ErrorKind::EquationOfNonState(name.to_string()))),
            }
            if !seen_here.insert(name.to_string()) || (!replace && eq_by_state.contains_key(name)) {
                let l = eq_by_state.get(name).map(|x| loc.line_of(x.1)).unwrap_or(loc.line_of(base));
                return Err(loc.err(base + name_off, ErrorKind::Duplicate(format!("der({name})"), l)));
            }
            let ast =
                parse_expr(expr).map_err(|er| loc.err(base + expr_off + er.offset, ErrorKind::Syntax(er.message)))?;
            let delays_before = graph.delays.len();
            let mut lw = Lowerer {
                loc,
                scope: &scope,
                graph: &mut *graph,
                derived_index: &derived_index,
                base: base + expr_off,
                ctx: Ctx::Dynamic,
            };
            let id = lw.lower(&ast)?;
            if !replace && replaced.contains(name) {
                graph.delays.truncate(delays_before);
            }
            eq_by_state.insert(name.to_string(), (e.get_ref().trim().to_string(), base, id));
        }
        Ok(())
    };
    let no_equations = Vec::new();
    let base_equations = spec.dynamics.as_ref().map(|d| &d.equations).unwrap_or(&no_equations);
    lower_equations(base_equations, &mut graph, false)?;
    if let Some(v) = variant {
        lower_equations(&v.equations, &mut graph, true)?;
    }
    let mut rhs = Vec::new();
    let mut equation_src = Vec::new();
    for s in &spec.state {
        match eq_by_state.get(s.name.get_ref()) {
            Some((src, _, id)) => {
                rhs.push(*id);
                equation_src.push(src.clone());
            }
            None => return Err(loc.err(s.name.span().start, ErrorKind::MissingEquation(s.name.get_ref().clone()))),
        }
    }

    // ---- outputs
    let mut output_exprs = Vec::new();
    for o in &spec.output {
        let base = content_offset(text, o.expr.span().start);
        let ast = parse_expr(o.expr.get_ref()).map_err(|e| loc.err(base + e.offset, ErrorKind::Syntax(e.message)))?;
        let mut lw =
            Lowerer { loc, scope: &scope, graph: &mut graph, derived_index: &derived_index, base, ctx: Ctx::Output };
        output_exprs.push(lw.lower(&ast)?);
    }

    // ---- constraints
    let mut constraints = Vec::new();
    for c in &spec.constraint {
        check_name(loc, &c.name)?;
        let base = content_offset(text, c.expr.span().start);
        let ast = parse_expr(c.expr.get_ref()).map_err(|e| loc.err(base + e.offset, ErrorKind::Syntax(e.message)))?;
        let mut lw =
            Lowerer { loc, scope: &scope, graph: &mut graph, derived_index: &derived_index, base, ctx: Ctx::Dynamic };
        constraints.push((c.name.get_ref().clone(), c.message.clone(), lw.lower(&ast)?));
    }

    // ---- equilibrium
    let eq_spec = variant.and_then(|v| v.equilibrium.clone()).or_else(|| spec.equilibrium.clone());
    let (equilibrium, equilibrium_exact) = match eq_spec {
        None => {
            // Default: a guess of zero for Newton.
            let z = graph.cst(0.0);
            (vec![z; spec.state.len()], false)
        }
        Some(es) => {
            let mut vals: Vec<Option<Id>> = vec![None; spec.state.len()];
            for (k, v) in &es.values {
                let Some(Sym::State(i)) = scope.names.get(k.get_ref()) else {
                    return Err(loc.err(k.span().start, ErrorKind::EquilibriumOfNonState(k.get_ref().clone())));
                };
                let base = content_offset(text, v.span().start);
                let ast =
                    parse_expr(v.get_ref()).map_err(|e| loc.err(base + e.offset, ErrorKind::Syntax(e.message)))?;
                let mut lw = Lowerer {
                    loc,
                    scope: &scope,
                    graph: &mut graph,
                    derived_index: &derived_index,
                    base,
                    ctx: Ctx::Equilibrium,
                };
                vals[*i] = Some(lw.lower(&ast)?);
            }
            let mut out = Vec::new();
            for (i, v) in vals.into_iter().enumerate() {
                match v {
                    Some(id) => out.push(id),
                    None => {
                        let at = spec.equilibrium.as_ref().map(|_| 0).unwrap_or(0);
                        let name = spec.state[i].name.get_ref().clone();
                        let off = text.find("[equilibrium").unwrap_or(at);
                        return Err(loc.err(off, ErrorKind::MissingEquilibrium(name)));
                    }
                }
            }
            (out, !es.newton)
        }
    };

    // ---- inputs: a default is a number or a parameter's name
    let mut inputs = Vec::new();
    for i in &spec.input {
        let (default, default_param) = match i.default.as_ref().map(|d| (d.get_ref(), d.span().start)) {
            None => (0.0, None),
            Some((schema::InputDefault::Number(v), at)) => {
                if !v.is_finite() {
                    return Err(
                        loc.err(at, ErrorKind::NonFiniteValue(format!("input {} default = {v}", i.name.get_ref())))
                    );
                }
                (*v, None)
            }
            Some((schema::InputDefault::Parameter(name), at)) => match params.iter().position(|p| &p.name == name) {
                Some(k) if !params[k].is_delay => (params[k].value, Some(k)),
                _ => {
                    return Err(loc.err(
                        at,
                        ErrorKind::Range(format!(
                            "input {}: default `{name}` is neither a number nor a parameter",
                            i.name.get_ref()
                        )),
                    ))
                }
            },
        };
        inputs.push(Input {
            name: i.name.get_ref().clone(),
            unit: i.unit.clone(),
            description: prose(&i.description),
            default,
            default_param,
        });
    }

    let base_variant = spec.model.base_variant.clone();
    let (variant_name, variant_description) = match variant {
        Some(v) => (Some(v.name.get_ref().clone()), prose(&v.description)),
        None => (
            if spec.variant.is_empty() { None } else { Some(base_variant.unwrap_or_else(|| "base".to_string())) },
            prose(spec.model.base_description.as_deref().unwrap_or_default()),
        ),
    };

    Ok(Resolved {
        file: loc.file.to_string(),
        name: spec.model.name.get_ref().clone(),
        variant: variant_name,
        variant_description,
        description: prose(&spec.model.description),
        source: prose(&spec.model.source),
        params,
        derived,
        states: spec
            .state
            .iter()
            .map(|s| Quantity {
                name: s.name.get_ref().clone(),
                unit: s.unit.clone(),
                description: prose(&s.description),
                symbol: s.symbol.clone().unwrap_or_else(|| s.name.get_ref().clone()),
            })
            .collect(),
        inputs,
        outputs: spec
            .output
            .iter()
            .map(|o| Quantity {
                name: o.name.get_ref().clone(),
                unit: o.unit.clone(),
                description: prose(&o.description),
                symbol: o.name.get_ref().clone(),
            })
            .collect(),
        output_exprs,
        profiles,
        constraints,
        delays: graph.delays.clone(),
        equation_src,
        rhs,
        equilibrium,
        equilibrium_exact,
        graph,
    })
}

/// Orders derived constants so that each comes after those it uses; a cycle is an error.
fn derived_order(
    loc: &Locator,
    specs: &[DerivedSpec],
    asts: &[(Ast, usize)],
    names: &[String],
) -> Result<Vec<usize>, GenError> {
    let index: HashMap<&str, usize> = names.iter().enumerate().map(|(i, n)| (n.as_str(), i)).collect();
    let deps: Vec<Vec<usize>> = asts
        .iter()
        .map(|(a, _)| {
            let mut v = Vec::new();
            collect_idents(a, &mut |n| {
                if let Some(&j) = index.get(n) {
                    v.push(j);
                }
            });
            v
        })
        .collect();
    // 0 = unvisited, 1 = on stack, 2 = done
    let mut state = vec![0u8; names.len()];
    let mut order = Vec::new();
    fn visit(
        j: usize,
        deps: &[Vec<usize>],
        state: &mut [u8],
        order: &mut Vec<usize>,
        path: &mut Vec<usize>,
    ) -> Result<(), Vec<usize>> {
        match state[j] {
            2 => return Ok(()),
            1 => {
                let start = path.iter().position(|&p| p == j).unwrap_or(0);
                let mut cyc = path[start..].to_vec();
                cyc.push(j);
                return Err(cyc);
            }
            _ => {}
        }
        state[j] = 1;
        path.push(j);
        for &d in &deps[j] {
            visit(d, deps, state, order, path)?;
        }
        path.pop();
        state[j] = 2;
        order.push(j);
        Ok(())
    }
    for j in 0..names.len() {
        let mut path = Vec::new();
        if let Err(cyc) = visit(j, &deps, &mut state, &mut order, &mut path) {
            let text: Vec<&str> = cyc.iter().map(|&k| names[k].as_str()).collect();
            let first = cyc[0];
            return Err(loc.err(specs[first].name.span().start, ErrorKind::CyclicDerived(text.join(" -> "))));
        }
    }
    Ok(order)
}

fn collect_idents(a: &Ast, f: &mut dyn FnMut(&str)) {
    match &a.kind {
        AstKind::Num(_) => {}
        AstKind::Ident(n) => f(n),
        AstKind::Neg(x) => collect_idents(x, f),
        AstKind::Bin(_, l, r) => {
            collect_idents(l, f);
            collect_idents(r, f);
        }
        AstKind::Call(n, _, args) => {
            f(n);
            for x in args {
                collect_idents(x, f);
            }
        }
    }
}

//! Emission of Rust source from a resolved model: right-hand side, outputs,
//! equilibrium, sparse Jacobians, second/third derivative tensors and the
//! multilinear forms `B(a, b)`, `C(a, b, c)` over the stacked argument
//! `v = [x, x(t - tau_1), ..., x(t - tau_K)]`.
//!
//! Shared subexpressions (nodes used more than once) become `let` bindings;
//! everything else is inlined, with sums and products flattened.
//!
//! This module: the model's items (info, inherent functions, the `Model` and
//! `GenericModel` impls) and the file; `body`: one function body.

mod body;

use std::collections::HashMap;
use std::fmt::Write;

use crate::derivs::{derivatives, distinct_perms, Derivs};
use crate::rust::{Function, Impl, Item, Value};
use crate::spec::Resolved;
use crate::sym::{Graph, Id, Var};
use body::{Body, Leaves, Mode};

/// CamelCase type name of a model variant.
pub fn type_name(r: &Resolved) -> String {
    let mut s = camel(&r.name);
    if let Some(v) = &r.variant {
        s.push_str(&camel(v));
    }
    s
}

fn camel(s: &str) -> String {
    s.split('_')
        .filter(|p| !p.is_empty())
        .map(|p| {
            let mut c = p.chars();
            match c.next() {
                Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                None => String::new(),
            }
        })
        .collect()
}

/// Emits the items for one resolved model variant (unformatted).
/// The code of one model variant: the unit struct with its documentation,
/// the inherent impl (INFO, sizes, the functions generic over the scalar),
/// and the `Model` and `GenericModel` impls forwarding to them.
fn emit_model(r: &mut Resolved) -> String {
    let d = derivatives(r);
    let r: &Resolved = r;
    let ty = type_name(r);
    let mut s = String::new();
    s.push_str(&doc_lines(&struct_doc(r)));
    let _ = writeln!(s, "#[derive(Clone, Copy, Debug, Default)] pub struct {ty};");
    inherent_impl(r, &d, &ty).render(&mut s);
    model_impl(r, &d, &ty).render(&mut s);
    generic_impl(&ty).render(&mut s);
    s
}

fn doc_lines(lines: &[String]) -> String {
    lines.iter().map(|l| if l.is_empty() { "///\n".to_string() } else { format!("/// {l}\n") }).collect()
}

/// The struct's documentation: name, variant, source, equations, model file.
fn struct_doc(r: &Resolved) -> Vec<String> {
    let mut doc = vec![match &r.variant {
        Some(v) => format!("`{}`, variant `{v}`: {}", r.name, r.description),
        None => format!("`{}`: {}", r.name, r.description),
    }];
    doc.push(String::new());
    if !r.variant_description.is_empty() {
        doc.extend(r.variant_description.lines().map(str::to_string));
        doc.push(String::new());
    }
    doc.push(format!("Source: {}", r.source));
    doc.push(String::new());
    doc.push("Equations:".to_string());
    doc.extend(r.equation_src.iter().map(|e| format!("- `{e}`")));
    doc.push(String::new());
    doc.push(format!("Generated from `{}` by maglev-gen.", r.file));
    doc
}

fn quantity(q: &crate::spec::Quantity) -> Value {
    Value::Struct(
        "QuantityInfo",
        vec![
            ("name", Value::str(&q.name)),
            ("symbol", Value::str(&q.symbol)),
            ("unit", Value::str(&q.unit)),
            ("description", Value::str(&q.description)),
        ],
    )
}

fn pattern2(v: &[((usize, usize), Id)]) -> Value {
    Value::Slice(v.iter().map(|((a, b), _)| Value::Tuple(vec![Value::Usize(*a), Value::Usize(*b)])).collect())
}

/// `ModelInfo` without its GUID: names, units, defaults, sparsity patterns.
fn model_info(r: &Resolved, d: &Derivs, ty: &str) -> Vec<(&'static str, Value)> {
    let params = r
        .params
        .iter()
        .map(|p| {
            Value::Struct(
                "ParamInfo",
                vec![
                    ("name", Value::str(&p.name)),
                    ("symbol", Value::str(&p.symbol)),
                    ("unit", Value::str(&p.unit)),
                    ("description", Value::str(&p.description)),
                    ("value", Value::F64(p.value)),
                    ("tunable", Value::Bool(p.tunable)),
                    ("is_delay", Value::Bool(p.is_delay)),
                    ("min", Value::OptF64(p.min)),
                    ("max", Value::OptF64(p.max)),
                ],
            )
        })
        .collect();
    let inputs = r
        .inputs
        .iter()
        .map(|q| {
            Value::Struct(
                "InputInfo",
                vec![
                    ("name", Value::str(&q.name)),
                    ("unit", Value::str(&q.unit)),
                    ("description", Value::str(&q.description)),
                    ("default", Value::F64(q.default)),
                    ("default_param", Value::OptUsize(q.default_param)),
                ],
            )
        })
        .collect();
    let constraints = r
        .constraints
        .iter()
        .map(|(name, msg, _)| {
            Value::Struct("ConstraintInfo", vec![("name", Value::str(name)), ("message", Value::str(msg))])
        })
        .collect();
    let triples = d
        .hess
        .iter()
        .map(|((a, b, c), _)| Value::Tuple(vec![Value::Usize(*a), Value::Usize(*b), Value::Usize(*c)]))
        .collect();
    let quads = d
        .third
        .iter()
        .map(|((a, b, c, e), _)| {
            Value::Tuple(vec![Value::Usize(*a), Value::Usize(*b), Value::Usize(*c), Value::Usize(*e)])
        })
        .collect();
    vec![
        ("name", Value::str(&r.name)),
        ("variant", Value::str(&r.variant.clone().unwrap_or_default())),
        ("type_name", Value::str(ty)),
        ("description", Value::str(&r.description)),
        ("variant_description", Value::str(&r.variant_description)),
        ("source", Value::str(&r.source)),
        ("file", Value::str(&r.file)),
        ("params", Value::SliceTrailing(params)),
        ("derived", Value::SliceTrailing(r.derived.iter().map(quantity).collect())),
        (
            "profiles",
            Value::SliceTrailing(
                r.profiles
                    .iter()
                    .map(|p| {
                        Value::Struct(
                            "ProfileInfo",
                            vec![
                                ("name", Value::str(&p.name)),
                                ("unit", Value::str(&p.unit)),
                                ("description", Value::str(&p.description)),
                                ("spectrum", Value::str(&p.spectrum)),
                                ("harmonics", Value::Usize(p.harmonics)),
                            ],
                        )
                    })
                    .collect(),
            ),
        ),
        ("states", Value::SliceTrailing(r.states.iter().map(quantity).collect())),
        ("inputs", Value::SliceTrailing(inputs)),
        ("outputs", Value::SliceTrailing(r.outputs.iter().map(quantity).collect())),
        ("constraints", Value::SliceTrailing(constraints)),
        (
            "delays",
            Value::Slice(
                r.delays
                    .iter()
                    .map(|d| {
                        let terms =
                            d.iter().map(|&(i, c)| Value::Tuple(vec![Value::Usize(i), Value::F64(c)])).collect();
                        Value::Struct("Delay", vec![("terms", Value::Slice(terms))])
                    })
                    .collect(),
            ),
        ),
        ("equations", Value::SliceTrailing(r.equation_src.iter().map(|e| Value::str(e)).collect())),
        ("equilibrium_exact", Value::Bool(r.equilibrium_exact)),
        ("jac_v_pattern", pattern2(&d.jac_v)),
        ("jac_u_pattern", pattern2(&d.jac_u)),
        ("jac_p_pattern", pattern2(&d.jac_p)),
        ("jac_yu_pattern", pattern2(&d.jac_yu)),
        ("hess_v_pattern", Value::Slice(triples)),
        ("third_v_pattern", Value::Slice(quads)),
    ]
}

/// A function `name(args) { <bindings> out[k] = <expr k>; }` of the roots.
#[allow(clippy::too_many_arguments)]
fn assign_fn(
    r: &Resolved,
    g: &Graph,
    params: &'static str,
    mode: Mode,
    name: &str,
    args: &[&str],
    out: &str,
    roots: &[Id],
    offset: usize,
) -> Function {
    let (body, exprs) = Body::new(g, Leaves { r, params }, mode, roots);
    let mut f = Function::new(name).args(args);
    f.body.push(body.text);
    f.body.extend(exprs.iter().enumerate().map(|(k, e)| format!("{out}[{}] = {e};", k + offset)));
    f
}

const STATE_ARGS_T: [&str; 5] = ["t_: f64", "x_: &[T]", "xd_: &[T]", "u_: &[T]", "pd_: &[T]"];
const POINT_ARGS: [&str; 5] = ["t_: f64", "x_: &[f64]", "xd_: &[f64]", "u_: &[f64]", "pd_: &[f64]"];

/// The evaluation point of the trait methods, taken apart into the names the bodies use.
const AT_ARG: &str = "at_: At<'_>";
const AT_ARG_T: &str = "at_: At<'_, T>";
const UNPACK_AT: &str = "let At { t: t_, x: x_, xd: xd_, u: u_, pd: pd_ } = at_;";

/// A trait method on the evaluation point that forwards to `target` with the point's parts.
fn forward_at(name: &str, at: &str, rest: &[&str], target: &str) -> Function {
    let mut args = vec![at];
    args.extend_from_slice(rest);
    let mut f = Function::new(name).args(&args);
    let names: Vec<&str> = rest.iter().map(|a| a.split(':').next().unwrap_or(a)).collect();
    f.body = vec![UNPACK_AT.to_string(), format!("Self::{target}(t_, x_, xd_, u_, pd_, {})", names.join(", "))];
    f
}

fn with_last(base: &[&str], last: &[&str]) -> Vec<String> {
    base.iter().chain(last).map(|a| a.to_string()).collect()
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// `derive_t`: `pd_` from `p_`, each derived constant a function of the parameters only.
fn derive_fn(r: &Resolved) -> Function {
    let np = r.params.len();
    let mut gg = r.graph.clone();
    let defs = gg.derived.clone();
    let mut roots = Vec::new();
    let mut memo = HashMap::new();
    let mut expanded: Vec<Id> = Vec::new();
    for &def in &defs {
        let exp_now = expanded.clone();
        let map = move |v: Var| match v {
            Var::Derived(j) => Some(exp_now[j]),
            _ => None,
        };
        let e = gg.substitute(def, &map, &mut memo);
        memo.clear();
        expanded.push(e);
        roots.push(e);
    }
    // the profiles' arguments, derived constants expanded into parameters
    let map = |v: Var| match v {
        Var::Derived(j) => Some(expanded[j]),
        _ => None,
    };
    let arg_roots: Vec<Id> =
        r.profiles.iter().flat_map(|p| p.args.clone()).map(|a| gg.substitute(a, &map, &mut memo)).collect();
    let mut f = assign_fn(r, &gg, "p_", Mode::Generic, "derive_t", &["p_: &[T]", "pd_: &mut [T]"], "pd_", &roots, np);
    f.body.insert(0, format!("pd_[..{np}].copy_from_slice(&p_[..{np}]);"));
    if !r.profiles.is_empty() {
        let args = assign_fn(r, &gg, "p_", Mode::Generic, "args", &[], "args_", &arg_roots, 0);
        f.body.push(format!("let mut args_ = [T::zero(); {}];", arg_roots.len()));
        f.body.push("{".into());
        f.body.extend(args.body);
        f.body.push("}".into());
        f.body.push("// the profiles' tables of harmonics, from their arguments (dynamics::profile)".into());
        for (k, p) in r.profiles.iter().enumerate() {
            let (from, to) = r.profile_range(k);
            let a = 6 * k;
            let points: Vec<String> = p.points.iter().map(|(w, s)| format!("({w:?}, {s:?})")).collect();
            f.body.push(format!(
                "crate::dynamics::profile::build_t({:?}, &[{}], &args_[{a}..{}], &mut pd_[{from}..{to}]);",
                p.spectrum,
                points.join(", "),
                a + 6
            ));
        }
    }
    f.doc = vec!["Fills `pd_` with the parameters followed by the derived constants:".to_string()];
    f.doc.extend(r.derived.iter().map(|q| format!("- `{}` [{}] {}", q.name, q.unit, q.description)));
    f.public = true;
    f.generics = Some("T: Scalar".into());
    f
}

/// The form `B(a, b)` (`rank` 2) or `C(a, b, c)` (3) from the nonzero derivative tensor entries.
/// `entries` are `([i, j, k], id)` for `B` (`trilinear` false) or `([i, j, k, l], id)` for `C`.
fn multilinear_fn(r: &Resolved, entries: &[(Vec<usize>, Id)], trilinear: bool, name: &str, doc: &[&str]) -> Function {
    let n = r.states.len();
    let roots: Vec<Id> = entries.iter().map(|(_, id)| *id).collect();
    let (body, exprs) = Body::new(&r.graph, Leaves { r, params: "pd_" }, Mode::F64, &roots);
    let mut rows: Vec<Vec<String>> = vec![Vec::new(); n];
    for ((ix, _), e) in entries.iter().zip(&exprs) {
        let term = if trilinear {
            let perms = distinct_perms(ix[1], ix[2], ix[3]);
            let terms: Vec<String> = perms.iter().map(|(p, q, r)| format!("a_[{p}] * b_[{q}] * c_[{r}]")).collect();
            if terms.len() == 1 {
                terms[0].clone()
            } else {
                format!("({})", terms.join(" + "))
            }
        } else {
            let (j, k) = (ix[1], ix[2]);
            if j == k {
                format!("a_[{j}] * b_[{j}]")
            } else {
                format!("(a_[{j}] * b_[{k}] + a_[{k}] * b_[{j}])")
            }
        };
        rows[ix[0]].push(format!("{term} * {}", paren_coef(e)));
    }
    let last: &[&str] = if trilinear {
        &["a_: &[F]", "b_: &[F]", "c_: &[F]", "out_: &mut [F]"]
    } else {
        &["a_: &[F]", "b_: &[F]", "out_: &mut [F]"]
    };
    let mut f = Function::new(name).args(&strs(&with_last(&POINT_ARGS, last)));
    f.doc = doc.iter().map(|l| l.to_string()).collect();
    f.allow_unused = true;
    f.public = true;
    f.generics = Some("F: Field".into());
    f.body.push(body.text);
    for (i, row) in rows.iter().enumerate() {
        if row.is_empty() {
            f.body.push(format!("out_[{i}] = F::zero();"));
        } else {
            f.body.push(format!("out_[{i}] = {};", row.join(" + ")));
        }
    }
    f
}

/// The model's description as rendered in `INFO` (without its GUID): part
/// of the model's canonical form ([`crate::identity`]).
/// The description the GUID hashes; a model without profiles leaves out the
/// empty `profiles` (its identity is the one it had before profiles existed).
pub(crate) fn model_info_text(r: &Resolved, d: &Derivs, ty: &str) -> String {
    let fields = model_info(r, d, ty).into_iter().filter(|(k, _)| *k != "profiles" || !r.profiles.is_empty()).collect();
    Value::Struct("ModelInfo", fields).render()
}

/// `impl Type`: INFO with its GUID, the sizes, and the generic functions.
fn inherent_impl(r: &Resolved, d: &Derivs, ty: &str) -> Impl {
    let (n, np, nd) = (r.states.len(), r.params.len(), r.derived.len());
    let mut fields = model_info(r, d, ty);
    fields.insert(0, ("guid", Value::Str(crate::identity::guid(r, d))));
    let info = Value::Struct("ModelInfo", fields).render();
    let cst = |doc: &str, name: &str, ty: &str, value: String| Item::Const {
        doc: doc.to_string(),
        name: name.to_string(),
        ty: ty.to_string(),
        value,
    };
    let g = &r.graph;
    let generic = |mut f: Function, doc: Vec<String>| {
        f.doc = doc;
        f.allow_unused = true;
        f.public = true;
        f.generics = Some("T: Scalar".into());
        Item::Function(f)
    };
    let mut rhs_doc = vec!["Right-hand side `dx_ = f(t_, x_, xd_, u_, pd_)`:".to_string()];
    rhs_doc.extend(r.equation_src.iter().map(|e| format!("- `{e}`")));
    rhs_doc.extend([String::new(), "`xd_` holds the delayed states, delay after delay.".to_string()]);
    let mut out_doc = vec!["Outputs:".to_string()];
    out_doc.extend(r.outputs.iter().map(|q| format!("- `{}` [{}] {}", q.name, q.unit, q.description)));
    let eq_doc = if r.equilibrium_exact {
        "The equilibrium in closed form."
    } else {
        "An initial guess of the equilibrium, to be refined by Newton."
    };
    let hess: Vec<(Vec<usize>, Id)> = d.hess.iter().map(|((i, j, k), id)| (vec![*i, *j, *k], *id)).collect();
    let third: Vec<(Vec<usize>, Id)> = d.third.iter().map(|((i, j, k, l), id)| (vec![*i, *j, *k, *l], *id)).collect();
    Impl {
        trait_name: None,
        ty: ty.to_string(),
        items: vec![
            cst("Names, units, defaults and sparsity patterns.", "INFO", "ModelInfo", info),
            cst("Number of states.", "N_STATES", "usize", n.to_string()),
            cst("Number of parameters (delays included).", "N_PARAMS", "usize", np.to_string()),
            cst("Number of derived constants.", "N_DERIVED", "usize", nd.to_string()),
            Item::Function(derive_fn(r)),
            generic(
                assign_fn(
                    r,
                    g,
                    "pd_",
                    Mode::Generic,
                    "rhs_t",
                    &strs(&with_last(&STATE_ARGS_T, &["dx_: &mut [T]"])),
                    "dx_",
                    &r.rhs,
                    0,
                ),
                rhs_doc,
            ),
            generic(
                assign_fn(
                    r,
                    g,
                    "pd_",
                    Mode::Generic,
                    "outputs_t",
                    &strs(&with_last(&STATE_ARGS_T, &["y_: &mut [T]"])),
                    "y_",
                    &r.output_exprs,
                    0,
                ),
                out_doc,
            ),
            generic(
                assign_fn(
                    r,
                    g,
                    "pd_",
                    Mode::Generic,
                    "equilibrium_t",
                    &["pd_: &[T]", "u_: &[T]", "x_: &mut [T]"],
                    "x_",
                    &r.equilibrium,
                    0,
                ),
                vec![eq_doc.to_string()],
            ),
            Item::Function(multilinear_fn(
                r,
                &hess,
                false,
                "bilinear_t",
                &[
                    "The bilinear form `B(a, b)_i = sum_jk d2f_i/dv_j dv_k a_j b_k` at the point `(x_, xd_)`,",
                    "over the stacked argument `v = [x, x(t - tau_1), ...]`.",
                ],
            )),
            Item::Function(multilinear_fn(
                r,
                &third,
                true,
                "trilinear_t",
                &["The trilinear form `C(a, b, c)_i = sum_jkl d3f_i/dv_j dv_k dv_l a_j b_k c_l` at the point."],
            )),
        ],
    }
}

/// `impl Model for Type`: the f64 entry points, the sparse derivatives.
fn model_impl(r: &Resolved, d: &Derivs, ty: &str) -> Impl {
    let method = |f: Function| Function { by_ref_self: true, ..f };
    let sparse = |name: &str, doc: &str, roots: Vec<Id>| {
        let mut f = assign_fn(r, &r.graph, "pd_", Mode::F64, name, &[AT_ARG, "out_: &mut [f64]"], "out_", &roots, 0);
        f.body.insert(0, UNPACK_AT.to_string());
        f.doc = vec![doc.to_string()];
        f.allow_unused = true;
        Item::Function(method(f))
    };
    let ids2 = |v: &[((usize, usize), Id)]| v.iter().map(|x| x.1).collect::<Vec<_>>();
    let info = Function {
        returns: Some("&'static ModelInfo".into()),
        body: vec!["&Self::INFO".into()],
        ..Function::new("info")
    };
    Impl {
        trait_name: Some("Model".into()),
        ty: ty.to_string(),
        items: vec![
            Item::Function(method(info)),
            Item::Function(method(Function::new("derive").args(&["p_: &[f64]", "pd_: &mut [f64]"]).forward("derive_t"))),
            Item::Function(method(forward_at("rhs", AT_ARG, &["dx_: &mut [f64]"], "rhs_t"))),
            Item::Function(method(forward_at("outputs", AT_ARG, &["y_: &mut [f64]"], "outputs_t"))),
            Item::Function(method(
                Function::new("equilibrium").args(&["pd_: &[f64]", "u_: &[f64]", "x_: &mut [f64]"]).forward("equilibrium_t"),
            )),
            sparse("jac_v", "Nonzeros of df/dv in the order of `INFO.jac_v_pattern`.", ids2(&d.jac_v)),
            sparse("jac_u", "Nonzeros of df/du in the order of `INFO.jac_u_pattern`.", ids2(&d.jac_u)),
            sparse(
                "jac_p",
                "Nonzeros of df/dp (through the derived constants) in the order of `INFO.jac_p_pattern`.",
                ids2(&d.jac_p),
            ),
            sparse("jac_yu", "Nonzeros of dy/du (outputs by inputs) in the order of `INFO.jac_yu_pattern`.", ids2(&d.jac_yu)),
            sparse(
                "constraints",
                "Values that must stay positive, in the order of `INFO.constraints`.",
                r.constraints.iter().map(|c| c.2).collect(),
            ),
            sparse(
                "hess_v",
                "Nonzeros of d2f/dv_j dv_k (j <= k) in the order of `INFO.hess_v_pattern`.",
                d.hess.iter().map(|x| x.1).collect(),
            ),
            sparse(
                "third_v",
                "Nonzeros of d3f/dv_j dv_k dv_l (j <= k <= l) in the order of `INFO.third_v_pattern`.",
                d.third.iter().map(|x| x.1).collect(),
            ),
            sparse(
                "rhs_scale",
                "Each equation evaluated with every sum replaced by the sum of its terms' magnitudes (the scale of a residual).",
                d.scale.clone(),
            ),
            Item::Function(method(forward_at(
                "bilinear",
                AT_ARG,
                &["a_: &[C64]", "b_: &[C64]", "out_: &mut [C64]"],
                "bilinear_t",
            ))),
            Item::Function(method(forward_at(
                "trilinear",
                AT_ARG,
                &["a_: &[C64]", "b_: &[C64]", "c_: &[C64]", "out_: &mut [C64]"],
                "trilinear_t",
            ))),
        ],
    }
}

/// `impl GenericModel for Type`: the functions over any scalar or field.
fn generic_impl(ty: &str) -> Impl {
    let g = |generics: &str, f: Function| Item::Function(Function { generics: Some(generics.into()), ..f });
    Impl {
        trait_name: Some("GenericModel".into()),
        ty: ty.to_string(),
        items: vec![
            g("T: Scalar", Function::new("derive_g").args(&["p_: &[T]", "pd_: &mut [T]"]).forward("derive_t")),
            g("T: Scalar", forward_at("rhs_g", AT_ARG_T, &["dx_: &mut [T]"], "rhs_t")),
            g("T: Scalar", forward_at("outputs_g", AT_ARG_T, &["y_: &mut [T]"], "outputs_t")),
            g("F: Field", forward_at("bilinear_g", AT_ARG, &["a_: &[F]", "b_: &[F]", "out_: &mut [F]"], "bilinear_t")),
            g(
                "F: Field",
                forward_at(
                    "trilinear_g",
                    AT_ARG,
                    &["a_: &[F]", "b_: &[F]", "c_: &[F]", "out_: &mut [F]"],
                    "trilinear_t",
                ),
            ),
        ],
    }
}

fn paren_coef(e: &str) -> String {
    let simple = e.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
    if simple {
        e.to_string()
    } else {
        format!("({e})")
    }
}

/// Generated source of one model file: a module holding a type per variant.
pub fn emit_file(mod_name: &str, models: &mut [Resolved]) -> Result<(String, Vec<String>), String> {
    let mut items = String::new();
    let (first_file, first_doc) = {
        let first = &models[0];
        (first.file.clone(), format!(" `{}`: {} ({})", first.name, first.description, first.source))
    };
    let _ = writeln!(
        items,
        "#[doc = {first_doc:?}] #[allow(non_snake_case, clippy::all)] pub mod {mod_name} {{ use crate::dynamics::model::*;"
    );
    let mut types = Vec::new();
    for r in models.iter_mut() {
        types.push(type_name(r));
        items.push_str(&emit_model(r));
    }
    items.push_str("}\n");
    let file: syn::File = syn::parse_str(&items).map_err(|e| format!("generated code does not parse: {e}\n{items}"))?;
    let pretty = prettyplease::unparse(&file);
    let header = format!(
        "// Generated by maglev-gen from `{}`. Do not edit by hand:\n// change the model file and rebuild (or run `maglev gen {}`).\n\n",
        first_file, first_file
    );
    Ok((header + &pretty, types))
}

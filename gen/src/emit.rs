//! Emission of Rust source from a resolved model: right-hand side, outputs,
//! equilibrium, sparse Jacobians, second/third derivative tensors and the
//! multilinear forms `B(a, b)`, `C(a, b, c)` over the stacked argument
//! `v = [x, x(t - tau_1), ..., x(t - tau_K)]`.
//!
//! Shared subexpressions (nodes used more than once) become `let` bindings;
//! everything else is inlined, with sums and products flattened.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write;

use crate::spec::Resolved;
use crate::sym::{Fun, Graph, Id, Node, Var};

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    /// Generic over `T: Scalar`: literals are `T::cst(..)`.
    Generic,
    /// Plain `f64`.
    F64,
}

#[derive(Clone, Copy, PartialEq, PartialOrd)]
enum Prec {
    Add = 1,
    Mul = 2,
    Unary = 3,
    Atom = 4,
}

/// Where the leaves of an expression come from inside an emitted function.
struct Leaves<'a> {
    r: &'a Resolved,
    /// Name of the parameter slice (`pd_` or `p_`).
    params: &'static str,
}

impl Leaves<'_> {
    fn name(&self, v: Var) -> String {
        let r = self.r;
        match v {
            Var::Time => "t".into(),
            Var::State(i) => r.states[i].name.clone(),
            Var::Delayed { delay, state } => format!("{}__{}", r.states[state].name, r.params[r.delays[delay]].name),
            Var::Input(i) => r.inputs[i].name.clone(),
            Var::Param(i) => r.params[i].name.clone(),
            Var::Derived(j) => r.derived[j].name.clone(),
        }
    }

    fn source(&self, v: Var, mode: Mode) -> String {
        let r = self.r;
        let n = r.states.len();
        match v {
            Var::Time => match mode {
                Mode::Generic => "T::cst(t_)".into(),
                Mode::F64 => "t_".into(),
            },
            Var::State(i) => format!("x_[{i}]"),
            Var::Delayed { delay, state } => format!("xd_[{}]", delay * n + state),
            Var::Input(i) => format!("u_[{i}]"),
            Var::Param(i) => format!("{}[{i}]", self.params),
            Var::Derived(j) => format!("{}[{}]", self.params, r.params.len() + j),
        }
    }
}

struct Body<'a> {
    g: &'a Graph,
    leaves: Leaves<'a>,
    mode: Mode,
    bound: HashMap<Id, String>,
    text: String,
}

fn lit(c: f64, mode: Mode) -> (String, Prec) {
    let s = format!("{c:?}");
    match mode {
        Mode::Generic => (format!("T::cst({s})"), Prec::Atom),
        Mode::F64 => {
            if c < 0.0 {
                (s, Prec::Unary)
            } else {
                (s, Prec::Atom)
            }
        }
    }
}

impl<'a> Body<'a> {
    /// Binds leaves and shared subexpressions of `roots`; returns the
    /// expressions of the roots.
    fn new(g: &'a Graph, leaves: Leaves<'a>, mode: Mode, roots: &[Id]) -> (Self, Vec<String>) {
        let mut refs: HashMap<Id, usize> = HashMap::new();
        let mut order = Vec::new();
        let mut leaf_set = BTreeSet::new();
        // iterative post-order
        let mut visited = std::collections::HashSet::new();
        for &r in roots {
            *refs.entry(r).or_default() += 1;
            let mut stack = vec![(r, false)];
            while let Some((n, done)) = stack.pop() {
                if done {
                    order.push(n);
                    continue;
                }
                if !visited.insert(n) {
                    continue;
                }
                match g.node(n) {
                    Node::Var(v) => {
                        leaf_set.insert(v);
                    }
                    Node::Const(_) => {}
                    _ => {
                        stack.push((n, true));
                        for c in g.children(n) {
                            *refs.entry(c).or_default() += 1;
                            stack.push((c, false));
                        }
                    }
                }
            }
        }
        let mut body = Body { g, leaves, mode, bound: HashMap::new(), text: String::new() };
        for v in &leaf_set {
            let name = body.leaves.name(*v);
            let src = body.leaves.source(*v, mode);
            let _ = writeln!(body.text, "let {name} = {src};");
            body.bound.insert(g_var_id(g, *v), name);
        }
        let mut k = 0;
        for n in order {
            let shared = refs.get(&n).copied().unwrap_or(0) >= 2;
            if shared && !matches!(g.node(n), Node::Var(_) | Node::Const(_)) {
                let (e, _) = body.expr(n);
                let name = format!("_{k}");
                k += 1;
                let _ = writeln!(body.text, "let {name} = {e};");
                body.bound.insert(n, name);
            }
        }
        let exprs = roots.iter().map(|&r| body.expr(r).0).collect();
        (body, exprs)
    }

    fn wrap(&self, (s, p): (String, Prec), min: Prec) -> String {
        if p < min {
            format!("({s})")
        } else {
            s
        }
    }

    fn unbound(&self, id: Id) -> bool {
        !self.bound.contains_key(&id)
    }

    fn expr(&self, id: Id) -> (String, Prec) {
        if let Some(n) = self.bound.get(&id) {
            return (n.clone(), Prec::Atom);
        }
        let g = self.g;
        match g.node(id) {
            Node::Const(b) => lit(f64::from_bits(b), self.mode),
            Node::Var(v) => (self.leaves.name(v), Prec::Atom),
            Node::Add(..) => {
                let mut terms = Vec::new();
                self.flatten(id, |n| matches!(n, Node::Add(..)), &mut terms);
                let mut s = String::new();
                for (i, t) in terms.iter().enumerate() {
                    let (neg, inner) = match g.node(*t) {
                        Node::Neg(x) if self.unbound(*t) => (true, x),
                        _ => (false, *t),
                    };
                    let e = self.wrap(self.expr(inner), Prec::Mul);
                    match (i, neg) {
                        (0, false) => s.push_str(&e),
                        (0, true) => {
                            s.push('-');
                            s.push_str(&self.wrap(self.expr(inner), Prec::Unary));
                        }
                        (_, false) => {
                            s.push_str(" + ");
                            s.push_str(&e);
                        }
                        (_, true) => {
                            s.push_str(" - ");
                            s.push_str(&e);
                        }
                    }
                }
                (s, Prec::Add)
            }
            Node::Mul(..) => {
                let mut factors = Vec::new();
                self.flatten(id, |n| matches!(n, Node::Mul(..)), &mut factors);
                let mut num = Vec::new();
                let mut den = Vec::new();
                for f in factors {
                    match g.node(f) {
                        Node::Recip(x) if self.unbound(f) => den.push(x),
                        _ => num.push(f),
                    }
                }
                let mut s = String::new();
                if num.is_empty() {
                    s.push_str(&lit(1.0, self.mode).0);
                }
                for (i, f) in num.iter().enumerate() {
                    if i > 0 {
                        s.push_str(" * ");
                    }
                    s.push_str(&self.wrap(self.expr(*f), Prec::Mul));
                }
                for d in den {
                    s.push_str(" / ");
                    s.push_str(&self.wrap(self.expr(d), Prec::Unary));
                }
                (s, Prec::Mul)
            }
            Node::Neg(x) => {
                let (e, p) = self.expr(x);
                if p >= Prec::Mul {
                    (format!("-{e}"), if p == Prec::Mul { Prec::Mul } else { Prec::Unary })
                } else {
                    (format!("-({e})"), Prec::Unary)
                }
            }
            Node::Recip(x) => {
                let e = self.wrap(self.expr(x), Prec::Unary);
                (format!("{} / {e}", lit(1.0, self.mode).0), Prec::Mul)
            }
            Node::PowI(x, n) => (format!("{}.powi({n})", self.wrap(self.expr(x), Prec::Atom)), Prec::Atom),
            Node::PowF(x, b) => {
                (format!("{}.powf({:?})", self.wrap(self.expr(x), Prec::Atom), f64::from_bits(b)), Prec::Atom)
            }
            Node::Pow(a, b) => {
                let a = self.wrap(self.expr(a), Prec::Atom);
                let b = self.expr(b).0;
                match self.mode {
                    Mode::Generic => (format!("{a}.pow({b})"), Prec::Atom),
                    Mode::F64 => (format!("{a}.powf({b})"), Prec::Atom),
                }
            }
            Node::Fun(f, x) => {
                let e = self.wrap(self.expr(x), Prec::Atom);
                let m = if f == Fun::Sign { "signum" } else { f.method() };
                (format!("{e}.{m}()"), Prec::Atom)
            }
        }
    }

    /// The operands of a chain of the same binary node (`Add` or `Mul`),
    /// stopping at shared (bound) subexpressions.
    fn flatten(&self, id: Id, same: fn(Node) -> bool, out: &mut Vec<Id>) {
        for c in self.g.children(id) {
            if self.unbound(c) && same(self.g.node(c)) {
                self.flatten(c, same, out);
            } else {
                out.push(c);
            }
        }
    }
}

fn g_var_id(g: &Graph, v: Var) -> Id {
    g.find(Node::Var(v)).expect("a leaf met while walking the graph is interned")
}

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

/// Sparsity patterns and derivative nodes of one model.
struct Derivs {
    jac_v: Vec<((usize, usize), Id)>,
    jac_u: Vec<((usize, usize), Id)>,
    jac_p: Vec<((usize, usize), Id)>,
    jac_yu: Vec<((usize, usize), Id)>,
    hess: Vec<((usize, usize, usize), Id)>,
    third: Vec<((usize, usize, usize, usize), Id)>,
    scale: Vec<Id>,
}

fn derivatives(r: &mut Resolved) -> Derivs {
    let n = r.states.len();
    let m = n * (1 + r.delays.len());
    let g = &mut r.graph;
    let mut jac_v = Vec::new();
    let mut hess = Vec::new();
    let mut third = Vec::new();
    let vars: Vec<Var> = (0..m).map(|j| stacked_var_n(n, j)).collect();
    for i in 0..n {
        let f = r.rhs[i];
        for j in 0..m {
            let d1 = g.diff(f, vars[j]);
            if g.as_const(d1) == Some(0.0) {
                continue;
            }
            jac_v.push(((i, j), d1));
            for k in j..m {
                let d2 = g.diff(d1, vars[k]);
                if g.as_const(d2) == Some(0.0) {
                    continue;
                }
                hess.push(((i, j, k), d2));
                for l in k..m {
                    let d3 = g.diff(d2, vars[l]);
                    if g.as_const(d3) == Some(0.0) {
                        continue;
                    }
                    third.push(((i, j, k, l), d3));
                }
            }
        }
    }
    let mut jac_u = Vec::new();
    let mut jac_p = Vec::new();
    for i in 0..n {
        let f = r.rhs[i];
        for j in 0..r.inputs.len() {
            let d = g.diff(f, Var::Input(j));
            if g.as_const(d) != Some(0.0) {
                jac_u.push(((i, j), d));
            }
        }
        for j in 0..r.params.len() {
            let d = g.diff(f, Var::Param(j));
            if g.as_const(d) != Some(0.0) {
                jac_p.push(((i, j), d));
            }
        }
    }
    let mut jac_yu = Vec::new();
    for (o, &y) in r.output_exprs.iter().enumerate() {
        for j in 0..r.inputs.len() {
            let d = g.diff(y, Var::Input(j));
            if g.as_const(d) != Some(0.0) {
                jac_yu.push(((o, j), d));
            }
        }
    }
    let mut scale = Vec::new();
    let mut memo = HashMap::new();
    for i in 0..n {
        scale.push(magnitude(g, r.rhs[i], &mut memo));
    }
    Derivs { jac_v, jac_u, jac_p, jac_yu, hess, third, scale }
}

/// The magnitude of an expression with every sum replaced by the sum of the
/// magnitudes of its terms: the scale against which a cancelling residual is
/// judged.
fn magnitude(g: &mut Graph, e: Id, memo: &mut HashMap<Id, Id>) -> Id {
    if let Some(&m) = memo.get(&e) {
        return m;
    }
    let m = match g.node(e) {
        Node::Const(b) => g.cst(f64::from_bits(b).abs()),
        Node::Add(a, b) => {
            let (a, b) = (magnitude(g, a, memo), magnitude(g, b, memo));
            g.add(a, b)
        }
        Node::Mul(a, b) => {
            let (a, b) = (magnitude(g, a, memo), magnitude(g, b, memo));
            g.mul(a, b)
        }
        Node::Neg(a) => magnitude(g, a, memo),
        Node::PowI(a, k) => {
            let a = magnitude(g, a, memo);
            g.powi(a, k)
        }
        _ => g.fun(Fun::Abs, e),
    };
    memo.insert(e, m);
    m
}

fn stacked_var_n(n: usize, j: usize) -> Var {
    if j < n {
        Var::State(j)
    } else {
        Var::Delayed { delay: j / n - 1, state: j % n }
    }
}

fn doc(s: &str) -> String {
    let mut out = String::new();
    if s.is_empty() {
        return "#[doc = \"\"]\n".to_string();
    }
    for line in s.lines() {
        let _ = writeln!(out, "#[doc = {:?}]", format!(" {line}"));
    }
    out
}

fn opt(v: Option<f64>) -> String {
    match v {
        Some(x) => format!("Some({x:?})"),
        None => "None".into(),
    }
}

/// Emits the items for one resolved model variant (unformatted).
fn emit_model(r: &mut Resolved) -> String {
    let d = derivatives(r);
    let r: &Resolved = r;
    let ty = type_name(r);
    let n = r.states.len();
    let np = r.params.len();
    let nd = r.derived.len();
    let g = &r.graph;
    let mut s = String::new();

    // ---- the type and its metadata
    let title = match &r.variant {
        Some(v) => format!("`{}`, variant `{v}`: {}", r.name, r.description),
        None => format!("`{}`: {}", r.name, r.description),
    };
    s.push_str(&doc(&title));
    s.push_str(&doc(""));
    if !r.variant_description.is_empty() {
        s.push_str(&doc(&r.variant_description));
        s.push_str(&doc(""));
    }
    s.push_str(&doc(&format!("Source: {}", r.source)));
    s.push_str(&doc(""));
    s.push_str(&doc("Equations:"));
    for e in &r.equation_src {
        s.push_str(&doc(&format!("- `{e}`")));
    }
    s.push_str(&doc(""));
    s.push_str(&doc(&format!("Generated from `{}` by maglev-gen.", r.file)));
    let _ = writeln!(s, "#[derive(Clone, Copy, Debug, Default)] pub struct {ty};");

    let mut info = String::new();
    let _ = write!(
        info,
        "ModelInfo {{ name: {:?}, variant: {:?}, type_name: {:?}, description: {:?}, variant_description: {:?}, source: {:?}, file: {:?}, ",
        r.name,
        r.variant.clone().unwrap_or_default(),
        ty,
        r.description,
        r.variant_description,
        r.source,
        r.file
    );
    info.push_str("params: &[");
    for p in &r.params {
        let _ = write!(
            info,
            "ParamInfo {{ name: {:?}, symbol: {:?}, unit: {:?}, description: {:?}, value: {:?}, tunable: {}, is_delay: {}, min: {}, max: {} }},",
            p.name, p.symbol, p.unit, p.description, p.value, p.tunable, p.is_delay, opt(p.min), opt(p.max)
        );
    }
    info.push_str("], derived: &[");
    for q in &r.derived {
        let _ = write!(
            info,
            "QuantityInfo {{ name: {:?}, symbol: {:?}, unit: {:?}, description: {:?} }},",
            q.name, q.symbol, q.unit, q.description
        );
    }
    info.push_str("], states: &[");
    for q in &r.states {
        let _ = write!(
            info,
            "QuantityInfo {{ name: {:?}, symbol: {:?}, unit: {:?}, description: {:?} }},",
            q.name, q.symbol, q.unit, q.description
        );
    }
    info.push_str("], inputs: &[");
    for q in &r.inputs {
        let _ = write!(
            info,
            "InputInfo {{ name: {:?}, unit: {:?}, description: {:?}, default: {:?} }},",
            q.name, q.unit, q.description, q.default
        );
    }
    info.push_str("], outputs: &[");
    for q in &r.outputs {
        let _ = write!(
            info,
            "QuantityInfo {{ name: {:?}, symbol: {:?}, unit: {:?}, description: {:?} }},",
            q.name, q.symbol, q.unit, q.description
        );
    }
    info.push_str("], constraints: &[");
    for (name, msg, _) in &r.constraints {
        let _ = write!(info, "ConstraintInfo {{ name: {name:?}, message: {msg:?} }},");
    }
    let _ = write!(info, "], delays: &{:?}, equations: &[", r.delays);
    for e in &r.equation_src {
        let _ = write!(info, "{e:?},");
    }
    let _ = write!(info, "], equilibrium_exact: {}, ", r.equilibrium_exact);
    let pat2 =
        |v: &[((usize, usize), Id)]| v.iter().map(|((a, b), _)| format!("({a}, {b})")).collect::<Vec<_>>().join(", ");
    let _ = write!(info, "jac_v_pattern: &[{}], ", pat2(&d.jac_v));
    let _ = write!(info, "jac_u_pattern: &[{}], ", pat2(&d.jac_u));
    let _ = write!(info, "jac_p_pattern: &[{}], ", pat2(&d.jac_p));
    let _ = write!(info, "jac_yu_pattern: &[{}], ", pat2(&d.jac_yu));
    let _ = write!(
        info,
        "hess_v_pattern: &[{}], ",
        d.hess.iter().map(|((a, b, c), _)| format!("({a}, {b}, {c})")).collect::<Vec<_>>().join(", ")
    );
    let _ = write!(
        info,
        "third_v_pattern: &[{}] }}",
        d.third.iter().map(|((a, b, c, e), _)| format!("({a}, {b}, {c}, {e})")).collect::<Vec<_>>().join(", ")
    );

    let pd_leaves = || Leaves { r, params: "pd_" };

    // ---- generic functions
    let guid = guid_of(&format!("{info}{}", r.equation_src.join("\n")));
    let info = info.replacen("ModelInfo {", &format!("ModelInfo {{ guid: {guid:?},"), 1);
    let _ = writeln!(s, "impl {ty} {{");
    let _ = writeln!(s, "/// Names, units, defaults and sparsity patterns.");
    let _ = writeln!(s, "pub const INFO: ModelInfo = {info};");
    let _ = writeln!(s, "/// Number of states.\npub const N_STATES: usize = {n};");
    let _ = writeln!(s, "/// Number of parameters (delays included).\npub const N_PARAMS: usize = {np};");
    let _ = writeln!(s, "/// Number of derived constants.\npub const N_DERIVED: usize = {nd};");

    // derive: substitute derived definitions so that each is a function of p only.
    {
        let mut gg = g.clone();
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
        let (body, exprs) = Body::new(&gg, Leaves { r, params: "p_" }, Mode::Generic, &roots);
        s.push_str("/// Fills `pd_` with the parameters followed by the derived constants:\n");
        for q in &r.derived {
            let _ = writeln!(s, "/// - `{}` [{}] {}", q.name, q.unit, q.description);
        }
        let _ = writeln!(s, "pub fn derive_t<T: Scalar>(p_: &[T], pd_: &mut [T]) {{");
        let _ = writeln!(s, "pd_[..{np}].copy_from_slice(&p_[..{np}]);");
        s.push_str(&body.text);
        for (j, e) in exprs.iter().enumerate() {
            let _ = writeln!(s, "pd_[{}] = {e};", np + j);
        }
        s.push_str("}\n");
    }

    // rhs
    {
        let (body, exprs) = Body::new(g, pd_leaves(), Mode::Generic, &r.rhs);
        s.push_str("/// Right-hand side `dx_ = f(t_, x_, xd_, u_, pd_)`:\n");
        for e in &r.equation_src {
            let _ = writeln!(s, "/// - `{e}`");
        }
        s.push_str("///\n/// `xd_` holds the delayed states, delay after delay.\n");
        let _ = writeln!(s, "#[allow(unused_variables)] pub fn rhs_t<T: Scalar>(t_: f64, x_: &[T], xd_: &[T], u_: &[T], pd_: &[T], dx_: &mut [T]) {{");
        s.push_str(&body.text);
        for (i, e) in exprs.iter().enumerate() {
            let _ = writeln!(s, "dx_[{i}] = {e};");
        }
        s.push_str("}\n");
    }
    // outputs
    {
        let (body, exprs) = Body::new(g, pd_leaves(), Mode::Generic, &r.output_exprs);
        s.push_str("/// Outputs:\n");
        for q in &r.outputs {
            let _ = writeln!(s, "/// - `{}` [{}] {}", q.name, q.unit, q.description);
        }
        let _ = writeln!(s, "#[allow(unused_variables)] pub fn outputs_t<T: Scalar>(t_: f64, x_: &[T], xd_: &[T], u_: &[T], pd_: &[T], y_: &mut [T]) {{");
        s.push_str(&body.text);
        for (i, e) in exprs.iter().enumerate() {
            let _ = writeln!(s, "y_[{i}] = {e};");
        }
        s.push_str("}\n");
    }
    // equilibrium
    {
        let (body, exprs) = Body::new(g, pd_leaves(), Mode::Generic, &r.equilibrium);
        if r.equilibrium_exact {
            s.push_str("/// The equilibrium in closed form.\n");
        } else {
            s.push_str("/// An initial guess of the equilibrium, to be refined by Newton.\n");
        }
        let _ = writeln!(
            s,
            "#[allow(unused_variables)] pub fn equilibrium_t<T: Scalar>(pd_: &[T], u_: &[T], x_: &mut [T]) {{"
        );
        s.push_str(&body.text);
        for (i, e) in exprs.iter().enumerate() {
            let _ = writeln!(s, "x_[{i}] = {e};");
        }
        s.push_str("}\n");
    }
    // bilinear and trilinear forms, generic over the field of the arguments
    {
        let roots: Vec<Id> = d.hess.iter().map(|(_, id)| *id).collect();
        let (body, exprs) = Body::new(g, pd_leaves(), Mode::F64, &roots);
        s.push_str("/// The bilinear form `B(a, b)_i = sum_jk d2f_i/dv_j dv_k a_j b_k` at the point `(x_, xd_)`,\n/// over the stacked argument `v = [x, x(t - tau_1), ...]`.\n");
        let _ = writeln!(s, "#[allow(unused_variables)] pub fn bilinear_t<F: Field>(t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], a_: &[F], b_: &[F], out_: &mut [F]) {{");
        s.push_str(&body.text);
        let mut rows: Vec<Vec<String>> = vec![Vec::new(); n];
        for (((i, j, k), _), e) in d.hess.iter().zip(&exprs) {
            let pair =
                if j == k { format!("a_[{j}] * b_[{j}]") } else { format!("(a_[{j}] * b_[{k}] + a_[{k}] * b_[{j}])") };
            rows[*i].push(format!("{pair} * {}", paren_coef(e)));
        }
        for (i, row) in rows.iter().enumerate() {
            if row.is_empty() {
                let _ = writeln!(s, "out_[{i}] = F::zero();");
            } else {
                let _ = writeln!(s, "out_[{i}] = {};", row.join(" + "));
            }
        }
        s.push_str("}\n");
    }
    {
        let roots: Vec<Id> = d.third.iter().map(|(_, id)| *id).collect();
        let (body, exprs) = Body::new(g, pd_leaves(), Mode::F64, &roots);
        s.push_str("/// The trilinear form `C(a, b, c)_i = sum_jkl d3f_i/dv_j dv_k dv_l a_j b_k c_l` at the point.\n");
        let _ = writeln!(s, "#[allow(unused_variables)] pub fn trilinear_t<F: Field>(t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], a_: &[F], b_: &[F], c_: &[F], out_: &mut [F]) {{");
        s.push_str(&body.text);
        let mut rows: Vec<Vec<String>> = vec![Vec::new(); n];
        for (((i, j, k, l), _), e) in d.third.iter().zip(&exprs) {
            let perms = distinct_perms(*j, *k, *l);
            let terms: Vec<String> = perms.iter().map(|(p, q, r)| format!("a_[{p}] * b_[{q}] * c_[{r}]")).collect();
            let sum = if terms.len() == 1 { terms[0].clone() } else { format!("({})", terms.join(" + ")) };
            rows[*i].push(format!("{sum} * {}", paren_coef(e)));
        }
        for (i, row) in rows.iter().enumerate() {
            if row.is_empty() {
                let _ = writeln!(s, "out_[{i}] = F::zero();");
            } else {
                let _ = writeln!(s, "out_[{i}] = {};", row.join(" + "));
            }
        }
        s.push_str("}\n");
    }
    s.push_str("}\n");

    // ---- the Model implementation
    let _ = writeln!(s, "impl Model for {ty} {{");
    s.push_str("fn info(&self) -> &'static ModelInfo { &Self::INFO }\n");
    s.push_str("fn derive(&self, p_: &[f64], pd_: &mut [f64]) { Self::derive_t(p_, pd_) }\n");
    s.push_str("fn rhs(&self, t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], dx_: &mut [f64]) { Self::rhs_t(t_, x_, xd_, u_, pd_, dx_) }\n");
    s.push_str("fn outputs(&self, t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], y_: &mut [f64]) { Self::outputs_t(t_, x_, xd_, u_, pd_, y_) }\n");
    s.push_str("fn equilibrium(&self, pd_: &[f64], u_: &[f64], x_: &mut [f64]) { Self::equilibrium_t(pd_, u_, x_) }\n");
    let sparse = |s: &mut String, fname: &str, doc_: &str, roots: Vec<Id>| {
        let (body, exprs) = Body::new(g, Leaves { r, params: "pd_" }, Mode::F64, &roots);
        let _ = writeln!(s, "/// {doc_}");
        let _ = writeln!(s, "#[allow(unused_variables)] fn {fname}(&self, t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], out_: &mut [f64]) {{");
        s.push_str(&body.text);
        for (k, e) in exprs.iter().enumerate() {
            let _ = writeln!(s, "out_[{k}] = {e};");
        }
        s.push_str("}\n");
    };
    sparse(
        &mut s,
        "jac_v",
        "Nonzeros of df/dv in the order of `INFO.jac_v_pattern`.",
        d.jac_v.iter().map(|x| x.1).collect(),
    );
    sparse(
        &mut s,
        "jac_u",
        "Nonzeros of df/du in the order of `INFO.jac_u_pattern`.",
        d.jac_u.iter().map(|x| x.1).collect(),
    );
    sparse(
        &mut s,
        "jac_p",
        "Nonzeros of df/dp (through the derived constants) in the order of `INFO.jac_p_pattern`.",
        d.jac_p.iter().map(|x| x.1).collect(),
    );
    sparse(
        &mut s,
        "jac_yu",
        "Nonzeros of dy/du (outputs by inputs) in the order of `INFO.jac_yu_pattern`.",
        d.jac_yu.iter().map(|x| x.1).collect(),
    );
    sparse(
        &mut s,
        "constraints",
        "Values that must stay positive, in the order of `INFO.constraints`.",
        r.constraints.iter().map(|c| c.2).collect(),
    );
    sparse(
        &mut s,
        "hess_v",
        "Nonzeros of d2f/dv_j dv_k (j <= k) in the order of `INFO.hess_v_pattern`.",
        d.hess.iter().map(|x| x.1).collect(),
    );
    sparse(
        &mut s,
        "third_v",
        "Nonzeros of d3f/dv_j dv_k dv_l (j <= k <= l) in the order of `INFO.third_v_pattern`.",
        d.third.iter().map(|x| x.1).collect(),
    );
    sparse(&mut s, "rhs_scale", "Each equation evaluated with every sum replaced by the sum of its terms' magnitudes (the scale of a residual).", d.scale.clone());
    s.push_str("fn bilinear(&self, t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], a_: &[C64], b_: &[C64], out_: &mut [C64]) { Self::bilinear_t(t_, x_, xd_, u_, pd_, a_, b_, out_) }\n");
    s.push_str("fn trilinear(&self, t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], a_: &[C64], b_: &[C64], c_: &[C64], out_: &mut [C64]) { Self::trilinear_t(t_, x_, xd_, u_, pd_, a_, b_, c_, out_) }\n");
    s.push_str("}\n");

    let _ = writeln!(s, "impl GenericModel for {ty} {{");
    s.push_str("fn derive_g<T: Scalar>(p_: &[T], pd_: &mut [T]) { Self::derive_t(p_, pd_) }\n");
    s.push_str("fn rhs_g<T: Scalar>(t_: f64, x_: &[T], xd_: &[T], u_: &[T], pd_: &[T], dx_: &mut [T]) { Self::rhs_t(t_, x_, xd_, u_, pd_, dx_) }\n");
    s.push_str("fn outputs_g<T: Scalar>(t_: f64, x_: &[T], xd_: &[T], u_: &[T], pd_: &[T], y_: &mut [T]) { Self::outputs_t(t_, x_, xd_, u_, pd_, y_) }\n");
    s.push_str("fn bilinear_g<F: Field>(t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], a_: &[F], b_: &[F], out_: &mut [F]) { Self::bilinear_t(t_, x_, xd_, u_, pd_, a_, b_, out_) }\n");
    s.push_str("fn trilinear_g<F: Field>(t_: f64, x_: &[f64], xd_: &[f64], u_: &[f64], pd_: &[f64], a_: &[F], b_: &[F], c_: &[F], out_: &mut [F]) { Self::trilinear_t(t_, x_, xd_, u_, pd_, a_, b_, c_, out_) }\n");
    s.push_str("}\n");
    s
}

/// A GUID from a 128-bit FNV-1a hash of the model's description: it changes
/// whenever the variables, patterns or equations do.
fn guid_of(text: &str) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let x = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}

fn paren_coef(e: &str) -> String {
    let simple = e.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.');
    if simple {
        e.to_string()
    } else {
        format!("({e})")
    }
}

/// The distinct orderings of the multiset `{j, k, l}`.
fn distinct_perms(j: usize, k: usize, l: usize) -> Vec<(usize, usize, usize)> {
    let all = [(j, k, l), (j, l, k), (k, j, l), (k, l, j), (l, j, k), (l, k, j)];
    let mut out: Vec<(usize, usize, usize)> = Vec::new();
    for p in all {
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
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

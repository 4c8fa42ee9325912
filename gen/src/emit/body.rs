//! One function body from the roots of the graph: the shared
//! subexpressions as `let` bindings, everything else inlined with sums and
//! products flattened, literals and leaves spelt for the f64 or the generic
//! code.

use std::collections::{BTreeSet, HashMap};
use std::fmt::Write;

use crate::spec::Resolved;
use crate::sym::{Fun, Graph, Id, Node, Var};

/// The module of the elementary functions the f64 code calls: the same bits
/// on every platform (`maglev::dynamics::math`, over the `libm` crate).
const MATH: &str = "crate::dynamics::math";

#[derive(Clone, Copy, PartialEq)]
pub(super) enum Mode {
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
pub(super) struct Leaves<'a> {
    pub(super) r: &'a Resolved,
    /// Name of the parameter slice (`pd_` or `p_`).
    pub(super) params: &'static str,
}

impl Leaves<'_> {
    fn name(&self, v: Var) -> String {
        let r = self.r;
        match v {
            Var::Time => "t".into(),
            Var::State(i) => r.states[i].name.clone(),
            // x(t - tau) is `x__tau`; another combination of delays `x__d<k>`
            Var::Delayed { delay, state } => match r.delays[delay].as_slice() {
                [(i, c)] if *c == 1.0 => format!("{}__{}", r.states[state].name, r.params[*i].name),
                _ => format!("{}__d{delay}", r.states[state].name),
            },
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

/// Sums and products longer than this are written in parenthesised groups.
const CHUNK: usize = 64;

/// `parts` joined by `sep`, in parenthesised groups of at most `CHUNK`, nested
/// until one group is left: the parsed expression stays a few levels deep.
fn group(mut parts: Vec<String>, sep: &str) -> String {
    let join = |c: &[String]| c.iter().map(|p| format!("({p})")).collect::<Vec<_>>().join(sep);
    while parts.len() > CHUNK {
        parts = parts.chunks(CHUNK).map(join).collect();
    }
    join(&parts)
}

pub(super) struct Body<'a> {
    g: &'a Graph,
    leaves: Leaves<'a>,
    mode: Mode,
    bound: HashMap<Id, String>,
    pub(super) text: String,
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
    pub(super) fn new(g: &'a Graph, leaves: Leaves<'a>, mode: Mode, roots: &[Id]) -> (Self, Vec<String>) {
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
                if terms.len() > CHUNK {
                    // a long sum in parenthesised groups, so that the parsed tree stays shallow
                    let parts: Vec<String> = terms.chunks(CHUNK).map(|c| self.sum(c)).collect();
                    return (group(parts, " + "), Prec::Add);
                }
                (self.sum(&terms), Prec::Add)
            }
            Node::Mul(..) => {
                let mut factors = Vec::new();
                self.flatten(id, |n| matches!(n, Node::Mul(..)), &mut factors);
                if factors.len() > CHUNK {
                    let parts: Vec<String> = factors.chunks(CHUNK).map(|c| self.product(c)).collect();
                    return (group(parts, " * "), Prec::Mul);
                }
                (self.product(&factors), Prec::Mul)
            }
            other => self.expr_other(other),
        }
    }

    /// `t1 + t2 - t3 ...` of the flattened terms of a sum.
    fn sum(&self, terms: &[Id]) -> String {
        let g = self.g;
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
        s
    }

    /// `f1 * f2 / d1 ...` of the flattened factors of a product.
    fn product(&self, factors: &[Id]) -> String {
        let g = self.g;
        let mut num = Vec::new();
        let mut den = Vec::new();
        for &f in factors {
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
        s
    }

    fn expr_other(&self, node: Node) -> (String, Prec) {
        match node {
            Node::Const(..) | Node::Var(..) | Node::Add(..) | Node::Mul(..) => unreachable!("handled in expr"),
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
            Node::PowF(x, b) => match self.mode {
                Mode::Generic => {
                    (format!("{}.powf({:?})", self.wrap(self.expr(x), Prec::Atom), f64::from_bits(b)), Prec::Atom)
                }
                Mode::F64 => (format!("{MATH}::powf({}, {:?})", self.expr(x).0, f64::from_bits(b)), Prec::Atom),
            },
            Node::Pow(a, b) => {
                let b = self.expr(b).0;
                match self.mode {
                    Mode::Generic => (format!("{}.pow({b})", self.wrap(self.expr(a), Prec::Atom)), Prec::Atom),
                    Mode::F64 => (format!("{MATH}::powf({}, {b})", self.expr(a).0), Prec::Atom),
                }
            }
            // in f64 the transcendental functions by path: an f64's own methods
            // are the platform C library's, whose last bits differ by platform
            Node::Fun(f, x) if self.mode == Mode::F64 && !matches!(f, Fun::Sqrt | Fun::Abs | Fun::Sign) => {
                (format!("{MATH}::{}({})", f.method(), self.expr(x).0), Prec::Atom)
            }
            Node::Fun(f, x) => {
                let e = self.wrap(self.expr(x), Prec::Atom);
                let m = if f == Fun::Sign { "signum" } else { f.method() };
                (format!("{e}.{m}()"), Prec::Atom)
            }
            Node::Profile(k, order, x) => {
                let (from, to) = self.leaves.r.profile_range(k as usize);
                let e = self.expr(x).0;
                let pd = self.leaves.params;
                (format!("crate::dynamics::profile::evaluate_t(&{pd}[{from}..{to}], {order}, {e})"), Prec::Atom)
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

//! The symbolic engine: a hash-consed expression DAG with simplifying
//! constructors and memoised differentiation.
//!
//! Every node is stored once (`Graph::intern`), so equal subexpressions share
//! one `Id`; common-subexpression elimination in the emitter is then a matter
//! of counting uses. Subtraction is `a + (-b)` and division `a * recip(b)`, so
//! a denominator used in several places becomes one shared reciprocal.
//! Only literals are folded: parameters stay run-time values.

//!
//! This module: the nodes and their constructors, substitution, evaluation
//! and traversal; `diff`: the derivative.

mod diff;

use std::collections::HashMap;

/// Handle of a node in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Id(pub u32);

/// Leaves of the DAG.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    Time,
    State(usize),
    /// `x_state(t - tau_delay)`.
    Delayed {
        delay: usize,
        state: usize,
    },
    Input(usize),
    Param(usize),
    Derived(usize),
}

/// Elementary functions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fun {
    Sqrt,
    Exp,
    Ln,
    Sin,
    Cos,
    Tan,
    Atan,
    Sinh,
    Cosh,
    Tanh,
    Abs,
    Sign,
}

impl Fun {
    /// The model-file name of a function, and its arity.
    pub fn from_name(name: &str) -> Option<Fun> {
        Some(match name {
            "sqrt" => Fun::Sqrt,
            "exp" => Fun::Exp,
            "ln" => Fun::Ln,
            "sin" => Fun::Sin,
            "cos" => Fun::Cos,
            "tan" => Fun::Tan,
            "atan" => Fun::Atan,
            "sinh" => Fun::Sinh,
            "cosh" => Fun::Cosh,
            "tanh" => Fun::Tanh,
            "abs" => Fun::Abs,
            _ => return None,
        })
    }

    /// Method name on `f64` and on the runtime `Scalar` trait.
    pub fn method(self) -> &'static str {
        match self {
            Fun::Sqrt => "sqrt",
            Fun::Exp => "exp",
            Fun::Ln => "ln",
            Fun::Sin => "sin",
            Fun::Cos => "cos",
            Fun::Tan => "tan",
            Fun::Atan => "atan",
            Fun::Sinh => "sinh",
            Fun::Cosh => "cosh",
            Fun::Tanh => "tanh",
            Fun::Abs => "abs",
            Fun::Sign => "signum",
        }
    }

    /// The function at `x`, by the `libm` crate (the same bits on every
    /// platform, as the generated code's `maglev::dynamics::math`); `sqrt`
    /// and `abs` are exact everywhere.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Fun::Sqrt => x.sqrt(),
            Fun::Exp => libm::exp(x),
            Fun::Ln => libm::log(x),
            Fun::Sin => libm::sin(x),
            Fun::Cos => libm::cos(x),
            Fun::Tan => libm::tan(x),
            Fun::Atan => libm::atan(x),
            Fun::Sinh => libm::sinh(x),
            Fun::Cosh => libm::cosh(x),
            Fun::Tanh => libm::tanh(x),
            Fun::Abs => x.abs(),
            Fun::Sign => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// A node. Floats are stored by their bits so that nodes hash.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    Const(u64),
    Var(Var),
    Add(Id, Id),
    Mul(Id, Id),
    Neg(Id),
    Recip(Id),
    /// Integer power, exponent >= 2.
    PowI(Id, i32),
    /// Constant real (non-integer) exponent.
    PowF(Id, u64),
    /// General power `a^b`.
    Pow(Id, Id),
    Fun(Fun, Id),
    /// `d^order z_k / dx^order` at the argument: the `k`-th random profile
    /// of the model (`[[profile]]`), evaluated from its table of harmonics.
    Profile(u32, u32, Id),
}

/// The expression DAG.
#[derive(Default, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, Id>,
    diff_memo: HashMap<(Id, Var), Id>,
    /// Definitions of derived constants, `Var::Derived(j)` = `derived[j]`.
    pub derived: Vec<Id>,
    /// The delay of `Var::Delayed { delay: k, .. }`: `delays[k]`, a positive
    /// combination `(parameter index, factor)` of delay parameters, by index.
    pub delays: Vec<Vec<(usize, f64)>>,
}

impl Graph {
    pub fn new() -> Self {
        Self::default()
    }

    /// The index of the delay `terms` (sorted by parameter, factors > 0),
    /// registered on first use: equal combinations share one delay.
    pub fn delay(&mut self, terms: Vec<(usize, f64)>) -> usize {
        match self.delays.iter().position(|d| *d == terms) {
            Some(k) => k,
            None => {
                self.delays.push(terms);
                self.delays.len() - 1
            }
        }
    }

    pub fn node(&self, id: Id) -> Node {
        self.nodes[id.0 as usize]
    }

    fn intern(&mut self, n: Node) -> Id {
        if let Some(&id) = self.index.get(&n) {
            return id;
        }
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(n);
        self.index.insert(n, id);
        id
    }

    /// The id of an already interned node.
    pub fn find(&self, n: Node) -> Option<Id> {
        self.index.get(&n).copied()
    }

    pub fn cst(&mut self, c: f64) -> Id {
        // -0.0 and 0.0 are one constant.
        let c = if c == 0.0 { 0.0 } else { c };
        self.intern(Node::Const(c.to_bits()))
    }

    pub fn var(&mut self, v: Var) -> Id {
        self.intern(Node::Var(v))
    }

    pub fn as_const(&self, id: Id) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    fn is(&self, id: Id, c: f64) -> bool {
        self.as_const(id) == Some(c)
    }

    pub fn add(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.cst(x + y);
        }
        if self.is(a, 0.0) {
            return b;
        }
        if self.is(b, 0.0) {
            return a;
        }
        if self.node(b) == Node::Neg(a) || self.node(a) == Node::Neg(b) {
            return self.cst(0.0);
        }
        if a == b {
            let two = self.cst(2.0);
            return self.mul(two, a);
        }
        // (-x) + (-y) = -(x + y): negations collect at the top of a sum.
        if let (Node::Neg(x), Node::Neg(y)) = (self.node(a), self.node(b)) {
            let s = self.add(x, y);
            return self.neg(s);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        let nb = self.neg(b);
        self.add(a, nb)
    }

    pub fn neg(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(b) => self.cst(-f64::from_bits(b)),
            Node::Neg(x) => x,
            _ => self.intern(Node::Neg(a)),
        }
    }

    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        if let (Some(x), Some(y)) = (self.as_const(a), self.as_const(b)) {
            return self.cst(x * y);
        }
        // Constants first.
        let (a, b) = if self.as_const(b).is_some() { (b, a) } else { (a, b) };
        if self.is(a, 0.0) {
            return self.cst(0.0);
        }
        if self.is(a, 1.0) {
            return b;
        }
        if self.is(a, -1.0) {
            return self.neg(b);
        }
        // Pull negations out so that `-x * y` and `x * -y` share `x * y`.
        if let Node::Neg(x) = self.node(a) {
            let p = self.mul(x, b);
            return self.neg(p);
        }
        if let Node::Neg(y) = self.node(b) {
            let p = self.mul(a, y);
            return self.neg(p);
        }
        // c1 * (c2 * x) = (c1 c2) * x
        if let (Some(c1), Node::Mul(c, x)) = (self.as_const(a), self.node(b)) {
            if let Some(c2) = self.as_const(c) {
                let k = self.cst(c1 * c2);
                return self.mul(k, x);
            }
        }
        if self.node(b) == Node::Recip(a) || self.node(a) == Node::Recip(b) {
            return self.cst(1.0);
        }
        if a == b {
            return self.powi(a, 2);
        }
        let (a, b) = if self.as_const(a).is_some() || a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    pub fn div(&mut self, a: Id, b: Id) -> Id {
        let r = self.recip(b);
        self.mul(a, r)
    }

    pub fn recip(&mut self, a: Id) -> Id {
        match self.node(a) {
            Node::Const(b) => self.cst(1.0 / f64::from_bits(b)),
            Node::Recip(x) => x,
            Node::Neg(x) => {
                let r = self.recip(x);
                self.neg(r)
            }
            _ => self.intern(Node::Recip(a)),
        }
    }

    pub fn powi(&mut self, a: Id, n: i32) -> Id {
        if n == 0 {
            return self.cst(1.0);
        }
        if n == 1 {
            return a;
        }
        if n < 0 {
            let p = self.powi(a, -n);
            return self.recip(p);
        }
        match self.node(a) {
            Node::Const(b) => self.cst(f64::from_bits(b).powi(n)),
            Node::PowI(x, m) => self.powi(x, m * n),
            Node::Recip(x) => {
                let p = self.powi(x, n);
                self.recip(p)
            }
            Node::Neg(x) => {
                let p = self.powi(x, n);
                if n % 2 == 0 {
                    p
                } else {
                    self.neg(p)
                }
            }
            // sqrt(x)^(2k) = x^k on the domain of sqrt.
            Node::Fun(Fun::Sqrt, x) if n % 2 == 0 => self.powi(x, n / 2),
            _ => self.intern(Node::PowI(a, n)),
        }
    }

    pub fn powf(&mut self, a: Id, e: f64) -> Id {
        if e == e.round() && e.abs() <= 64.0 {
            return self.powi(a, e as i32);
        }
        if e == 0.5 {
            return self.fun(Fun::Sqrt, a);
        }
        if e == -0.5 {
            let s = self.fun(Fun::Sqrt, a);
            return self.recip(s);
        }
        if let Some(c) = self.as_const(a) {
            return self.cst(libm::pow(c, e));
        }
        self.intern(Node::PowF(a, e.to_bits()))
    }

    pub fn pow(&mut self, a: Id, b: Id) -> Id {
        if let Some(e) = self.as_const(b) {
            return self.powf(a, e);
        }
        self.intern(Node::Pow(a, b))
    }

    pub fn fun(&mut self, f: Fun, a: Id) -> Id {
        if let Some(c) = self.as_const(a) {
            return self.cst(f.apply(c));
        }
        match (f, self.node(a)) {
            (Fun::Exp, Node::Fun(Fun::Ln, x)) => return x,
            (Fun::Abs, Node::Neg(x)) => return self.fun(Fun::Abs, x),
            _ => {}
        }
        self.intern(Node::Fun(f, a))
    }
    /// The `order`-th derivative of profile `k` at `arg` (no folding: the
    /// profile's harmonics are known only once the parameters are).
    pub fn profile(&mut self, k: u32, order: u32, arg: Id) -> Id {
        self.intern(Node::Profile(k, order, arg))
    }

    /// Replaces leaves by other expressions (used to substitute derived
    /// constants or to shift variables).
    pub fn substitute(&mut self, e: Id, map: &dyn Fn(Var) -> Option<Id>, memo: &mut HashMap<Id, Id>) -> Id {
        if let Some(&r) = memo.get(&e) {
            return r;
        }
        let r = match self.node(e) {
            Node::Const(_) => e,
            Node::Var(v) => map(v).unwrap_or(e),
            Node::Add(a, b) => {
                let (a, b) = (self.substitute(a, map, memo), self.substitute(b, map, memo));
                self.add(a, b)
            }
            Node::Mul(a, b) => {
                let (a, b) = (self.substitute(a, map, memo), self.substitute(b, map, memo));
                self.mul(a, b)
            }
            Node::Neg(a) => {
                let a = self.substitute(a, map, memo);
                self.neg(a)
            }
            Node::Recip(a) => {
                let a = self.substitute(a, map, memo);
                self.recip(a)
            }
            Node::PowI(a, n) => {
                let a = self.substitute(a, map, memo);
                self.powi(a, n)
            }
            Node::PowF(a, b) => {
                let a = self.substitute(a, map, memo);
                self.powf(a, f64::from_bits(b))
            }
            Node::Pow(a, b) => {
                let (a, b) = (self.substitute(a, map, memo), self.substitute(b, map, memo));
                self.pow(a, b)
            }
            Node::Fun(f, a) => {
                let a = self.substitute(a, map, memo);
                self.fun(f, a)
            }
            Node::Profile(k, order, a) => {
                let a = self.substitute(a, map, memo);
                self.profile(k, order, a)
            }
        };
        memo.insert(e, r);
        r
    }

    /// Numerical value, leaves looked up by `env`.
    pub fn eval(&self, e: Id, env: &dyn Fn(Var) -> f64) -> f64 {
        let mut memo = HashMap::new();
        self.eval_memo(e, env, &mut memo)
    }

    fn eval_memo(&self, e: Id, env: &dyn Fn(Var) -> f64, memo: &mut HashMap<Id, f64>) -> f64 {
        if let Some(&v) = memo.get(&e) {
            return v;
        }
        let v = match self.node(e) {
            Node::Const(b) => f64::from_bits(b),
            Node::Var(v) => env(v),
            Node::Add(a, b) => self.eval_memo(a, env, memo) + self.eval_memo(b, env, memo),
            Node::Mul(a, b) => self.eval_memo(a, env, memo) * self.eval_memo(b, env, memo),
            Node::Neg(a) => -self.eval_memo(a, env, memo),
            Node::Recip(a) => 1.0 / self.eval_memo(a, env, memo),
            Node::PowI(a, n) => self.eval_memo(a, env, memo).powi(n),
            Node::PowF(a, b) => libm::pow(self.eval_memo(a, env, memo), f64::from_bits(b)),
            Node::Pow(a, b) => libm::pow(self.eval_memo(a, env, memo), self.eval_memo(b, env, memo)),
            Node::Fun(f, a) => f.apply(self.eval_memo(a, env, memo)),
            // a profile's harmonics come from the parameters at run time; the
            // expressions evaluated here (of parameters only) cannot hold one
            Node::Profile(..) => f64::NAN,
        };
        memo.insert(e, v);
        v
    }

    /// Children of a node.
    pub fn children(&self, e: Id) -> Vec<Id> {
        match self.node(e) {
            Node::Const(_) | Node::Var(_) => vec![],
            Node::Add(a, b) | Node::Mul(a, b) | Node::Pow(a, b) => vec![a, b],
            Node::Neg(a)
            | Node::Recip(a)
            | Node::PowI(a, _)
            | Node::PowF(a, _)
            | Node::Fun(_, a)
            | Node::Profile(_, _, a) => vec![a],
        }
    }

    /// The leaves `e` is built of (derived constants as such, not expanded).
    pub fn leaves(&self, e: Id) -> std::collections::BTreeSet<Var> {
        let mut seen = std::collections::HashSet::new();
        let mut out = std::collections::BTreeSet::new();
        let mut stack = vec![e];
        while let Some(n) = stack.pop() {
            if !seen.insert(n) {
                continue;
            }
            match self.node(n) {
                Node::Var(v) => {
                    out.insert(v);
                }
                _ => stack.extend(self.children(n)),
            }
        }
        out
    }

    /// Whether `e` depends on any leaf satisfying `pred` (derived constants
    /// count as depending on the parameters in their definitions).
    pub fn depends(&self, e: Id, pred: &dyn Fn(Var) -> bool) -> bool {
        let mut seen = std::collections::HashSet::new();
        let mut stack = vec![e];
        while let Some(n) = stack.pop() {
            if !seen.insert(n) {
                continue;
            }
            match self.node(n) {
                Node::Var(v) => {
                    if pred(v) {
                        return true;
                    }
                    if let Var::Derived(j) = v {
                        stack.push(self.derived[j]);
                    }
                }
                _ => stack.extend(self.children(n)),
            }
        }
        false
    }

    /// The additive terms at the top of `e` (flattening `Add`).
    pub fn terms(&self, e: Id) -> Vec<Id> {
        match self.node(e) {
            Node::Add(a, b) => {
                let mut t = self.terms(a);
                t.extend(self.terms(b));
                t
            }
            _ => vec![e],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(v: Var) -> f64 {
        match v {
            Var::State(0) => 0.7,
            Var::State(1) => -1.3,
            Var::Param(0) => 2.5,
            _ => 0.0,
        }
    }

    #[test]
    fn hash_consing_shares_nodes() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let y = g.var(Var::State(1));
        let a = g.mul(x, y);
        let b = g.mul(y, x);
        assert_eq!(a, b);
        let s1 = g.sub(x, y);
        let s2 = g.sub(x, y);
        assert_eq!(s1, s2);
        let z = g.sub(a, b);
        assert_eq!(g.as_const(z), Some(0.0));
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let mut g = Graph::new();
        let x = g.var(Var::State(0));
        let y = g.var(Var::State(1));
        let p = g.var(Var::Param(0));
        // f = sqrt(p - y) * x^3 / (1 + x^2) + atan(x*y) + p^x
        let pm = g.sub(p, y);
        let s = g.fun(Fun::Sqrt, pm);
        let x3 = g.powi(x, 3);
        let one = g.cst(1.0);
        let x2 = g.powi(x, 2);
        let den = g.add(one, x2);
        let q = g.div(x3, den);
        let t1 = g.mul(s, q);
        let xy = g.mul(x, y);
        let t2 = g.fun(Fun::Atan, xy);
        let t3 = g.pow(p, x);
        let f0 = g.add(t1, t2);
        let f = g.add(f0, t3);
        for (v, i) in [(Var::State(0), 0usize), (Var::State(1), 1)] {
            let d = g.diff(f, v);
            let h = 1e-6;
            let shifted = |dv: f64| {
                move |w: Var| {
                    let base = env(w);
                    if w == v {
                        base + dv
                    } else {
                        base
                    }
                }
            };
            let fd = (g.eval(f, &shifted(h)) - g.eval(f, &shifted(-h))) / (2.0 * h);
            let an = g.eval(d, &env);
            assert!((fd - an).abs() < 1e-7 * an.abs().max(1.0), "var {i}: {fd} vs {an}");
        }
    }
}

//! Expressions of the model language lowered into the symbolic graph: names
//! resolved in their scope (parameters, derived constants, states, inputs,
//! delayed states where the context allows them), every error at its
//! file, line and column.

use std::collections::HashMap;

use crate::error::{ErrorKind, GenError, Locator};
use crate::parse::{parse_expr, Ast, AstKind, BinOp};
use crate::sym::{Fun, Graph, Id, Var};

/// What a name means inside expressions.
#[derive(Clone, Copy, Debug)]
pub(super) enum Sym {
    Param(usize),
    Derived,
    State(usize),
    Input(usize),
    /// A random profile, called as `name(x)` or `name(x, order)`.
    Profile(usize),
}

pub(super) struct Scope {
    pub(super) names: HashMap<String, Sym>,
    /// delay name -> its parameter index
    pub(super) delays: HashMap<String, usize>,
}

/// Where an expression may appear, which decides the allowed leaves.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Ctx {
    Derived,
    Equilibrium,
    Dynamic,
    /// An output: dynamic, and the one place a random profile may appear
    /// (outputs are differentiated by states and inputs only, never by the
    /// parameters its harmonics depend on).
    Output,
}

impl Ctx {
    fn dynamic(self) -> bool {
        matches!(self, Ctx::Dynamic | Ctx::Output)
    }
}

pub(super) struct Lowerer<'a> {
    pub(super) loc: &'a Locator<'a>,
    pub(super) scope: &'a Scope,
    pub(super) graph: &'a mut Graph,
    /// derived name -> final derived index (filled in evaluation order)
    pub(super) derived_index: &'a HashMap<String, usize>,
    pub(super) base: usize,
    pub(super) ctx: Ctx,
}

impl Lowerer<'_> {
    pub(super) fn err(&self, span_start: usize, kind: ErrorKind) -> GenError {
        self.loc.err(self.base + span_start, kind)
    }

    pub(super) fn lower(&mut self, a: &Ast) -> Result<Id, GenError> {
        match &a.kind {
            AstKind::Num(v) => Ok(self.graph.cst(*v)),
            AstKind::Ident(name) => {
                if name == "pi" {
                    return Ok(self.graph.cst(std::f64::consts::PI));
                }
                if name == "t" {
                    if !self.ctx.dynamic() {
                        return Err(self.err(a.span.start, self.leaf_error("t")));
                    }
                    return Ok(self.graph.var(Var::Time));
                }
                match self.scope.names.get(name) {
                    Some(Sym::Param(i)) => Ok(self.graph.var(Var::Param(*i))),
                    Some(Sym::Derived) => {
                        let j = self.derived_index[name];
                        Ok(self.graph.var(Var::Derived(j)))
                    }
                    Some(Sym::State(i)) => {
                        if !self.ctx.dynamic() {
                            return Err(self.err(a.span.start, self.leaf_error(name)));
                        }
                        Ok(self.graph.var(Var::State(*i)))
                    }
                    Some(Sym::Input(i)) => {
                        if self.ctx == Ctx::Derived {
                            return Err(self.err(a.span.start, self.leaf_error(name)));
                        }
                        Ok(self.graph.var(Var::Input(*i)))
                    }
                    Some(Sym::Profile(_)) => Err(self.err(
                        a.span.start,
                        ErrorKind::Profile(format!(
                            "`{name}` is a random profile: write it as a function of the distance, `{name}(x)` (m), or its slope `{name}(x, 1)`"
                        )),
                    )),
                    None => {
                        let hint = if self.scope.delays.contains_key(name) {
                            String::new()
                        } else {
                            suggest(name, self.scope.names.keys())
                        };
                        Err(self.err(a.span.start, ErrorKind::UnknownSymbol(name.clone(), hint)))
                    }
                }
            }
            AstKind::Neg(x) => {
                let x = self.lower(x)?;
                Ok(self.graph.neg(x))
            }
            AstKind::Bin(op, l, r) => {
                let (li, ri) = (self.lower(l)?, self.lower(r)?);
                let id = match op {
                    BinOp::Add => self.graph.add(li, ri),
                    BinOp::Sub => self.graph.sub(li, ri),
                    BinOp::Mul => self.graph.mul(li, ri),
                    BinOp::Div => {
                        if self.graph.as_const(ri) == Some(0.0) {
                            return Err(self.err(r.span.start, ErrorKind::DivisionByZero));
                        }
                        self.graph.div(li, ri)
                    }
                    BinOp::Pow => self.graph.pow(li, ri),
                };
                let sign = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                    BinOp::Pow => "^",
                };
                let operand = |v: &String| if v.starts_with('-') { format!("({v})") } else { v.clone() };
                self.check_const(id, a, |v| format!("{} {sign} {}", operand(&v[0]), operand(&v[1])), &[li, ri])?;
                Ok(id)
            }
            AstKind::Call(name, name_span, args) => {
                if let Some(Sym::State(i)) = self.scope.names.get(name) {
                    return self.delayed(*i, name, *name_span, args, a);
                }
                if let Some(Sym::Profile(k)) = self.scope.names.get(name) {
                    return self.profile(*k, name, *name_span, args);
                }
                if self.scope.names.contains_key(name) {
                    return Err(self.err(name_span.start, ErrorKind::DelayOfNonState(name.clone())));
                }
                if name == "pow" {
                    if args.len() != 2 {
                        return Err(self.err(
                            name_span.start,
                            ErrorKind::Arity { name: name.clone(), expected: 2, got: args.len() },
                        ));
                    }
                    let (b, e) = (self.lower(&args[0])?, self.lower(&args[1])?);
                    let id = self.graph.pow(b, e);
                    self.check_const(id, a, |v| format!("pow({}, {})", v[0], v[1]), &[b, e])?;
                    return Ok(id);
                }
                let Some(f) = Fun::from_name(name) else {
                    return Err(self.err(name_span.start, ErrorKind::UnknownFunction(name.clone())));
                };
                if args.len() != 1 {
                    return Err(self
                        .err(name_span.start, ErrorKind::Arity { name: name.clone(), expected: 1, got: args.len() }));
                }
                let x = self.lower(&args[0])?;
                let id = self.graph.fun(f, x);
                self.check_const(id, a, |v| format!("{name}({})", v[0]), &[x])?;
                Ok(id)
            }
        }
    }

    pub(super) fn leaf_error(&self, name: &str) -> ErrorKind {
        match self.ctx {
            Ctx::Derived => ErrorKind::DerivedUsesVariable(name.to_string()),
            _ => ErrorKind::EquilibriumUsesVariable(name.to_string()),
        }
    }

    /// Refuses a constant operation whose value is not finite, saying
    /// which operation on which values: `spelt` writes it from its
    /// operands' values (`10 ^ 400`, `ln(0)`).
    pub(super) fn check_const(
        &self,
        id: Id,
        a: &Ast,
        spelt: impl Fn(&[String]) -> String,
        operands: &[Id],
    ) -> Result<(), GenError> {
        if let Some(c) = self.graph.as_const(id) {
            if !c.is_finite() {
                let values: Vec<String> =
                    operands.iter().map(|&i| self.graph.as_const(i).map(plain).unwrap_or("(...)".into())).collect();
                let why = if c.is_nan() {
                    "is undefined (outside the operation's domain)"
                } else if operands.iter().any(|&i| self.graph.as_const(i) == Some(0.0)) {
                    "is infinite (a pole at 0)"
                } else {
                    "overflows: beyond the largest number, 1.8e308"
                };
                return Err(self.err(a.span.start, ErrorKind::NonFinite(format!("{c}: {} {why}", spelt(&values)))));
            }
        }
        Ok(())
    }

    pub(super) fn delayed(
        &mut self,
        state: usize,
        name: &str,
        name_span: crate::parse::Span,
        args: &[Ast],
        a: &Ast,
    ) -> Result<Id, GenError> {
        if !self.ctx.dynamic() {
            return Err(self.err(a.span.start, self.leaf_error(name)));
        }
        if args.len() != 1 {
            return Err(self.err(name_span.start, ErrorKind::BadDelayArgument(name.to_string())));
        }
        let arg = &args[0];
        let lin = self.linear(arg, name)?;
        let bad = |why: &str| self.err(arg.span.start, ErrorKind::BadDelay(format!("`{name}(t - ...)`: {why}")));
        if lin.t != 1.0 || lin.terms.is_empty() {
            return Err(self.err(arg.span.start, ErrorKind::BadDelayArgument(name.to_string())));
        }
        if lin.c != 0.0 {
            return Err(bad("a delay is a combination of declared delays, without a constant (declare it as a delay)"));
        }
        let mut terms = Vec::new();
        for (&i, &c) in &lin.terms {
            // x(t - c tau): the coefficient of tau in the argument is -c
            if !(-c > 0.0 && (-c).is_finite()) {
                return Err(bad(&format!(
                    "the delay `{}` enters with the factor {}; every factor must be positive, so that the delay is never negative",
                    self.param_name(i),
                    -c
                )));
            }
            terms.push((i, -c));
        }
        let delay = self.graph.delay(terms);
        Ok(self.graph.var(Var::Delayed { delay, state }))
    }

    /// The name of the delay parameter `i`.
    fn param_name(&self, i: usize) -> String {
        self.scope.delays.iter().find(|(_, &k)| k == i).map(|(n, _)| n.clone()).unwrap_or_default()
    }

    /// A delayed value's argument as `t_coef t + c + sum coef_i tau_i`:
    /// numbers, `t` and declared delays under `+ - * /`, a product or
    /// quotient with a number on one side.
    fn linear(&self, a: &Ast, state: &str) -> Result<Linear, GenError> {
        let not_linear = || self.err(a.span.start, ErrorKind::BadDelayArgument(state.to_string()));
        Ok(match &a.kind {
            AstKind::Num(v) => Linear { c: *v, ..Linear::default() },
            AstKind::Ident(n) if n == "t" => Linear { t: 1.0, ..Linear::default() },
            AstKind::Ident(n) => match self.scope.delays.get(n) {
                Some(&i) => Linear { terms: [(i, 1.0)].into(), ..Linear::default() },
                None => return Err(self.err(a.span.start, ErrorKind::NotADelay(n.clone()))),
            },
            AstKind::Neg(x) => self.linear(x, state)?.scaled(-1.0),
            AstKind::Bin(BinOp::Add, l, r) => self.linear(l, state)?.plus(self.linear(r, state)?, 1.0),
            AstKind::Bin(BinOp::Sub, l, r) => self.linear(l, state)?.plus(self.linear(r, state)?, -1.0),
            AstKind::Bin(BinOp::Mul, l, r) => {
                let (l, r) = (self.linear(l, state)?, self.linear(r, state)?);
                match (l.constant(), r.constant()) {
                    (Some(k), _) => r.scaled(k),
                    (_, Some(k)) => l.scaled(k),
                    _ => return Err(not_linear()),
                }
            }
            AstKind::Bin(BinOp::Div, l, r) => match self.linear(r, state)?.constant() {
                Some(k) if k != 0.0 => self.linear(l, state)?.scaled(1.0 / k),
                _ => return Err(not_linear()),
            },
            _ => return Err(not_linear()),
        })
    }
}

/// `t t_coef + c + sum_i terms[i] tau_i`, a delayed value's argument.
#[derive(Default)]
struct Linear {
    t: f64,
    c: f64,
    /// parameter index -> coefficient
    terms: std::collections::BTreeMap<usize, f64>,
}

impl Linear {
    fn constant(&self) -> Option<f64> {
        (self.t == 0.0 && self.terms.values().all(|&v| v == 0.0)).then_some(self.c)
    }
    fn scaled(mut self, k: f64) -> Linear {
        self.t *= k;
        self.c *= k;
        self.terms.values_mut().for_each(|v| *v *= k);
        self.terms.retain(|_, v| *v != 0.0);
        self
    }
    fn plus(mut self, o: Linear, sign: f64) -> Linear {
        self.t += sign * o.t;
        self.c += sign * o.c;
        for (i, v) in o.terms {
            *self.terms.entry(i).or_insert(0.0) += sign * v;
        }
        self.terms.retain(|_, v| *v != 0.0);
        self
    }
}

impl Lowerer<'_> {
    /// `name(x)` or `name(x, order)` of the `k`-th profile: in outputs only,
    /// with an argument of time and parameters (not of states or inputs, so
    /// that no Jacobian meets it) and an order that is a whole number 0..=3.
    fn profile(&mut self, k: usize, name: &str, name_span: crate::parse::Span, args: &[Ast]) -> Result<Id, GenError> {
        let bad = |why: String| ErrorKind::Profile(format!("profile `{name}`: {why}"));
        if self.ctx != Ctx::Output {
            return Err(self.err(
                name_span.start,
                bad("a random profile may appear in [[output]] expressions only (a track's outputs), not in equations, constraints, derived constants or the equilibrium".into()),
            ));
        }
        if args.is_empty() || args.len() > 2 {
            return Err(
                self.err(name_span.start, ErrorKind::Arity { name: name.to_string(), expected: 1, got: args.len() })
            );
        }
        let x = self.lower(&args[0])?;
        if self.graph.depends(x, &|v| matches!(v, Var::State(_) | Var::Delayed { .. } | Var::Input(_))) {
            return Err(self.err(
                args[0].span.start,
                bad("its argument may use `t` and the parameters only (a state or an input there would enter the Jacobians, which a profile's table does not)".into()),
            ));
        }
        let order = match args.get(1) {
            None => 0,
            Some(o) => {
                let id = self.lower(o)?;
                match self.graph.as_const(id) {
                    Some(v) if v == v.trunc() && (0.0..=3.0).contains(&v) => v as u32,
                    _ => {
                        return Err(self.err(
                            o.span.start,
                            bad("the order of the derivative is a whole number from 0 to 3".into()),
                        ))
                    }
                }
            }
        };
        Ok(self.graph.profile(k as u32, order, x))
    }
}

/// Lowers one expression of the model language whose names are the
/// parameters `vars` (index `i` becomes `Var::Param(i)`), with the same
/// checks as a derived constant: the one lowering the generator uses, also
/// behind [`crate::evaluate`].
pub(crate) fn lower_expression(file: &str, text: &str, vars: &[&str], graph: &mut Graph) -> Result<Id, GenError> {
    let loc = Locator { file, text };
    let ast = parse_expr(text).map_err(|e| loc.err(e.offset, ErrorKind::Syntax(e.message)))?;
    let scope = Scope {
        names: vars.iter().enumerate().map(|(i, n)| (n.to_string(), Sym::Param(i))).collect(),
        delays: HashMap::new(),
    };
    let derived_index = HashMap::new();
    let mut lw = Lowerer { loc: &loc, scope: &scope, graph, derived_index: &derived_index, base: 0, ctx: Ctx::Derived };
    lw.lower(&ast)
}

pub(super) fn suggest<'a>(name: &str, known: impl Iterator<Item = &'a String>) -> String {
    let lower = name.to_lowercase();
    let mut best: Option<&String> = None;
    for k in known {
        if k.to_lowercase() == lower || (k.len() > 2 && (k.starts_with(name) || name.starts_with(k.as_str()))) {
            best = Some(k);
            break;
        }
    }
    match best {
        Some(k) => format!(" (did you mean `{k}`?)"),
        None => String::new(),
    }
}

/// A constant as a message shows it: `10`, `0.5`, `1e308`.
fn plain(v: f64) -> String {
    if v == 0.0 || (1e-4..1e6).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

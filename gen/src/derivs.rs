//! The derivatives every generated model carries, computed once on the
//! expression graph: the sparse Jacobians with respect to the stacked
//! states `v = [x, x(t - tau_1), ...]`, the inputs and the parameters, the
//! second and third derivative tensors over `v`, and the residual scale of
//! each equation. The emitter writes them as Rust; the tape (run-time
//! models) evaluates them: one source of truth for differentiation.

use std::collections::HashMap;

use crate::spec::Resolved;
use crate::sym::{Fun, Graph, Id, Node, Var};

/// Sparsity patterns and derivative nodes of one model.
pub struct Derivs {
    pub jac_v: Vec<((usize, usize), Id)>,
    pub jac_u: Vec<((usize, usize), Id)>,
    pub jac_p: Vec<((usize, usize), Id)>,
    pub jac_yu: Vec<((usize, usize), Id)>,
    pub hess: Vec<((usize, usize, usize), Id)>,
    pub third: Vec<((usize, usize, usize, usize), Id)>,
    pub scale: Vec<Id>,
}

pub fn derivatives(r: &mut Resolved) -> Derivs {
    let n = r.states.len();
    let m = n * (1 + r.delays.len());
    let g = &mut r.graph;
    let mut jac_v = Vec::new();
    let mut hess = Vec::new();
    let mut third = Vec::new();
    let vars: Vec<Var> = (0..m).map(|j| stacked_var_n(n, j)).collect();
    // Only the stacked variables an expression is built of can have a nonzero
    // derivative: differentiating by those alone keeps the work proportional to
    // the nonzeros (O(n) for a sparse model) instead of O(n (K + 1) n).
    let among = |g: &Graph, e: Id, from: usize| -> Vec<usize> {
        let leaves = g.leaves(e);
        (from..m).filter(|&j| leaves.contains(&vars[j])).collect()
    };
    for i in 0..n {
        let f = r.rhs[i];
        for j in among(g, f, 0) {
            let d1 = g.diff(f, vars[j]);
            if g.as_const(d1) == Some(0.0) {
                continue;
            }
            jac_v.push(((i, j), d1));
            for k in among(g, d1, j) {
                let d2 = g.diff(d1, vars[k]);
                if g.as_const(d2) == Some(0.0) {
                    continue;
                }
                hess.push(((i, j, k), d2));
                for l in among(g, d2, k) {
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

pub fn stacked_var_n(n: usize, j: usize) -> Var {
    if j < n {
        Var::State(j)
    } else {
        Var::Delayed { delay: j / n - 1, state: j % n }
    }
}

/// The distinct orderings of the multiset `{j, k, l}`.
pub fn distinct_perms(j: usize, k: usize, l: usize) -> Vec<(usize, usize, usize)> {
    let all = [(j, k, l), (j, l, k), (k, j, l), (k, l, j), (l, j, k), (l, k, j)];
    let mut out: Vec<(usize, usize, usize)> = Vec::new();
    for p in all {
        if !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

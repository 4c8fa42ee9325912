//! Run-time models: the same resolved, differentiated expression graph the
//! emitter writes as Rust, flattened into straight-line programs (one
//! register per node, in topological order) that an interpreter evaluates.
//! A model file loaded at run time thus has the same exact derivatives as the
//! compiled-in one, without a Rust toolchain.

use std::collections::HashMap;

use crate::derivs::{derivatives, Derivs};
use crate::emit::type_name;
use crate::error::GenError;
use crate::identity::guid;
use crate::spec::{resolve_str, Input, Param, Profile, Quantity, Resolved};
use crate::sym::{Fun, Graph, Id, Node, Var};

/// Where a leaf's value comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Leaf {
    Time,
    /// `x[i]`.
    State(u32),
    /// `xd[k]`, the delayed states stacked delay after delay.
    Delayed(u32),
    /// `u[i]`.
    Input(u32),
    /// `p[i]` of the function's parameter slice (`pd`, or `p` for `derive`).
    Param(u32),
}

/// One instruction; its result is the register with the instruction's index.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Op {
    Const(f64),
    Leaf(Leaf),
    Add(u32, u32),
    Mul(u32, u32),
    Neg(u32),
    Recip(u32),
    PowI(u32, i32),
    PowF(u32, f64),
    Pow(u32, u32),
    Fun(Fun, u32),
    /// `Profile(from, to, order, x)`: the `order`-th derivative at `x` of the
    /// profile whose table is `pd[from..to]`.
    Profile(u32, u32, u32, u32),
}

/// A straight-line program computing `outputs` (register indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Program {
    pub ops: Vec<Op>,
    pub outputs: Vec<u32>,
}

impl Program {
    /// The program of `roots`; `Var::Derived(j)` reads `Param(n_params + j)`,
    /// profile `k`'s table `pd[tables[k].0..tables[k].1]`.
    fn of(g: &Graph, roots: &[Id], n_params: usize, n_states: usize, tables: &[(usize, usize)]) -> Program {
        let mut reg: HashMap<Id, u32> = HashMap::new();
        let mut ops = Vec::new();
        for &root in roots {
            // iterative post-order over the DAG
            let mut stack = vec![(root, false)];
            while let Some((id, done)) = stack.pop() {
                if reg.contains_key(&id) {
                    continue;
                }
                if !done {
                    stack.push((id, true));
                    for c in g.children(id) {
                        if !reg.contains_key(&c) {
                            stack.push((c, false));
                        }
                    }
                    continue;
                }
                let r = |c: Id| reg[&c];
                let op = match g.node(id) {
                    Node::Const(b) => Op::Const(f64::from_bits(b)),
                    Node::Var(v) => Op::Leaf(match v {
                        Var::Time => Leaf::Time,
                        Var::State(i) => Leaf::State(i as u32),
                        Var::Delayed { delay, state } => Leaf::Delayed((delay * n_states + state) as u32),
                        Var::Input(i) => Leaf::Input(i as u32),
                        Var::Param(i) => Leaf::Param(i as u32),
                        Var::Derived(j) => Leaf::Param((n_params + j) as u32),
                    }),
                    Node::Add(a, b) => Op::Add(r(a), r(b)),
                    Node::Mul(a, b) => Op::Mul(r(a), r(b)),
                    Node::Neg(a) => Op::Neg(r(a)),
                    Node::Recip(a) => Op::Recip(r(a)),
                    Node::PowI(a, n) => Op::PowI(r(a), n),
                    Node::PowF(a, e) => Op::PowF(r(a), f64::from_bits(e)),
                    Node::Pow(a, b) => Op::Pow(r(a), r(b)),
                    Node::Fun(f, a) => Op::Fun(f, r(a)),
                    Node::Profile(k, order, a) => {
                        let (from, to) = tables[k as usize];
                        Op::Profile(from as u32, to as u32, order, r(a))
                    }
                };
                reg.insert(id, ops.len() as u32);
                ops.push(op);
            }
        }
        let outputs = roots.iter().map(|r| reg[r]).collect();
        Program { ops, outputs }
    }
}

/// One model variant ready to be evaluated at run time: its description and
/// a program for every function a generated model has.
#[derive(Clone, Debug)]
pub struct TapeModel {
    pub guid: String,
    pub type_name: String,
    pub file: String,
    pub name: String,
    pub variant: Option<String>,
    pub variant_description: String,
    pub description: String,
    pub source: String,
    pub params: Vec<Param>,
    pub derived: Vec<Quantity>,
    pub states: Vec<Quantity>,
    pub inputs: Vec<Input>,
    pub outputs: Vec<Quantity>,
    /// `(name, message)` of every constraint.
    pub constraints: Vec<(String, String)>,
    /// Each delay's `(parameter index, factor)` terms.
    pub delays: Vec<Vec<(usize, f64)>>,
    pub equation_src: Vec<String>,
    pub equilibrium_exact: bool,
    pub jac_v_pattern: Vec<(usize, usize)>,
    pub jac_u_pattern: Vec<(usize, usize)>,
    pub jac_p_pattern: Vec<(usize, usize)>,
    pub jac_yu_pattern: Vec<(usize, usize)>,
    pub hess_v_pattern: Vec<(usize, usize, usize)>,
    pub third_v_pattern: Vec<(usize, usize, usize, usize)>,
    /// Random profiles, their tables in `pd` after the derived constants.
    pub profiles: Vec<Profile>,
    /// `pd` from `p` (reads `Param` from `p`): the parameters and the
    /// derived constants (the profiles' tables are built after it).
    pub derive: Program,
    /// The arguments of every profile's table from `p`, six per profile
    /// (`crate::spec::Profile::args`).
    pub profile_args: Program,
    pub rhs: Program,
    pub output_fn: Program,
    pub equilibrium: Program,
    pub jac_v: Program,
    pub jac_u: Program,
    pub jac_p: Program,
    pub jac_yu: Program,
    pub constraint_fn: Program,
    pub hess_v: Program,
    pub third_v: Program,
    pub rhs_scale: Program,
}

/// The derived constants each as a function of the parameters alone.
fn expanded_derived(g: &mut Graph) -> Vec<Id> {
    let defs = g.derived.clone();
    let mut memo = HashMap::new();
    let mut expanded: Vec<Id> = Vec::new();
    for &def in &defs {
        let now = expanded.clone();
        let map = move |v: Var| match v {
            Var::Derived(j) => Some(now[j]),
            _ => None,
        };
        let e = g.substitute(def, &map, &mut memo);
        memo.clear();
        expanded.push(e);
    }
    expanded
}

fn tape_of(mut r: Resolved, recorded_file: &str) -> TapeModel {
    r.file = recorded_file.to_string();
    let d: Derivs = derivatives(&mut r);
    let guid = guid(&r, &d);
    let type_name = type_name(&r);
    let (np, n) = (r.params.len(), r.states.len());
    let mut g = r.graph.clone();
    let expanded = expanded_derived(&mut g);
    // `derive`: the parameters, then the expanded derived constants
    let mut derive_roots: Vec<Id> = (0..np).map(|i| g.var(Var::Param(i))).collect();
    derive_roots.extend(expanded.iter().copied());
    let tables: Vec<(usize, usize)> = (0..r.profiles.len()).map(|k| r.profile_range(k)).collect();
    let derive = Program::of(&g, &derive_roots, np, n, &tables);
    // the profiles' arguments, derived constants expanded into parameters
    let mut memo = HashMap::new();
    let map = |v: Var| match v {
        Var::Derived(j) => Some(expanded[j]),
        _ => None,
    };
    let arg_roots: Vec<Id> =
        r.profiles.iter().flat_map(|p| p.args.clone()).map(|a| g.substitute(a, &map, &mut memo)).collect();
    let profile_args = Program::of(&g, &arg_roots, np, n, &tables);
    let g = &r.graph;
    let prog = |roots: &[Id]| Program::of(g, roots, np, n, &tables);
    let ids2 = |v: &[((usize, usize), Id)]| v.iter().map(|x| x.1).collect::<Vec<_>>();
    let pat2 = |v: &[((usize, usize), Id)]| v.iter().map(|x| x.0).collect::<Vec<_>>();
    TapeModel {
        profiles: r.profiles.clone(),
        derive,
        profile_args,
        rhs: prog(&r.rhs),
        output_fn: prog(&r.output_exprs),
        equilibrium: prog(&r.equilibrium),
        jac_v: prog(&ids2(&d.jac_v)),
        jac_u: prog(&ids2(&d.jac_u)),
        jac_p: prog(&ids2(&d.jac_p)),
        jac_yu: prog(&ids2(&d.jac_yu)),
        constraint_fn: prog(&r.constraints.iter().map(|c| c.2).collect::<Vec<_>>()),
        hess_v: prog(&d.hess.iter().map(|x| x.1).collect::<Vec<_>>()),
        third_v: prog(&d.third.iter().map(|x| x.1).collect::<Vec<_>>()),
        rhs_scale: prog(&d.scale),
        jac_v_pattern: pat2(&d.jac_v),
        jac_u_pattern: pat2(&d.jac_u),
        jac_p_pattern: pat2(&d.jac_p),
        jac_yu_pattern: pat2(&d.jac_yu),
        hess_v_pattern: d.hess.iter().map(|x| x.0).collect(),
        third_v_pattern: d.third.iter().map(|x| x.0).collect(),
        guid,
        type_name,
        file: r.file.clone(),
        name: r.name.clone(),
        variant: r.variant.clone(),
        variant_description: r.variant_description.clone(),
        description: r.description.clone(),
        source: r.source.clone(),
        params: r.params.clone(),
        derived: r.derived.clone(),
        states: r.states.clone(),
        inputs: r.inputs.clone(),
        outputs: r.outputs.clone(),
        constraints: r.constraints.iter().map(|c| (c.0.clone(), c.1.clone())).collect(),
        delays: r.delays.clone(),
        equation_src: r.equation_src.clone(),
        equilibrium_exact: r.equilibrium_exact,
    }
}

/// Every variant of a model file's text as run-time models. `file` names the
/// file in messages; `recorded_file` is what the models record as their file
/// (and what their GUIDs hash): the same for the same model, wherever the
/// file lies.
pub fn tape_models(file: &str, recorded_file: &str, text: &str) -> Result<Vec<TapeModel>, GenError> {
    Ok(resolve_str(file, text)?.into_iter().map(|r| tape_of(r, recorded_file)).collect())
}

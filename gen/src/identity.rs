//! A model's identity: the GUID is a hash of the model's canonical resolved
//! form, everything that defines what the model computes and how it is
//! described.
//!
//! The canonical form is the model's description (names, units, values,
//! ranges, messages, sparsity patterns, the file name as recorded) followed by
//! every expression the model evaluates (right-hand sides, derived constants,
//! outputs, constraints, equilibrium) written as the DAG the generator built:
//! the nodes reachable from those roots, numbered in the order a depth-first
//! walk meets them, constants by their bits. Two files that resolve to the
//! same model (comments, spacing, the order of TOML tables) have the same
//! identity; any change to a value or an expression, however small, changes
//! it.

use std::collections::HashMap;
use std::fmt::Write;

use crate::derivs::Derivs;
use crate::emit::{model_info_text, type_name};
use crate::spec::Resolved;
use crate::sym::{Graph, Id, Node, Var};

/// The model's GUID: `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}` from a 128-bit
/// FNV-1a hash of [`canonical`].
pub fn guid(r: &Resolved, d: &Derivs) -> String {
    guid_of(&canonical(r, d))
}

/// The canonical resolved form of one model variant (see the module docs).
pub fn canonical(r: &Resolved, d: &Derivs) -> String {
    let mut s = model_info_text(r, d, &type_name(r));
    let mut dag = Dag { graph: &r.graph, number: HashMap::new(), text: String::new() };
    let constraints: Vec<Id> = r.constraints.iter().map(|c| c.2).collect();
    let profile_args: Vec<Id> = r.profiles.iter().flat_map(|p| p.args.clone()).collect();
    let sections: [(&str, &[Id]); 6] = [
        ("rhs", &r.rhs),
        ("derived", &r.graph.derived),
        ("outputs", &r.output_exprs),
        ("constraints", &constraints),
        ("equilibrium", &r.equilibrium),
        ("profile arguments", &profile_args),
    ];
    for (name, roots) in sections {
        if roots.is_empty() && name == "profile arguments" {
            continue; // as for the description: no profiles, the identity of before
        }
        let ids: Vec<String> = roots.iter().map(|&id| dag.number_of(id).to_string()).collect();
        let _ = writeln!(s, "{name}: [{}]", ids.join(", "));
    }
    for p in r.profiles.iter().filter(|p| !p.points.is_empty()) {
        let bits: Vec<String> =
            p.points.iter().map(|(w, v)| format!("{:016x} {:016x}", w.to_bits(), v.to_bits())).collect();
        let _ = writeln!(s, "profile {} points: {}", p.name, bits.join(", "));
    }
    let _ = writeln!(s, "equilibrium_exact: {}", r.equilibrium_exact);
    // a declared delay as its parameter index (the form before delays were
    // combinations: their models keep their identity), any other by its
    // terms' bits
    let delays: Vec<String> = r
        .delays
        .iter()
        .map(|d| match d.as_slice() {
            [(i, c)] if *c == 1.0 => i.to_string(),
            _ => d.iter().map(|(i, c)| format!("{i}*{:016x}", c.to_bits())).collect::<Vec<_>>().join("+"),
        })
        .collect();
    let _ = writeln!(s, "delays: [{}]", delays.join(", "));
    for p in &r.params {
        // Values by their bits: the rendered description may round.
        let bits = |v: Option<f64>| v.map(|v| format!("{:016x}", v.to_bits())).unwrap_or_else(|| "-".into());
        let _ = writeln!(
            s,
            "param {}: {:016x} min {} max {} tunable {} delay {}",
            p.name,
            p.value.to_bits(),
            bits(p.min),
            bits(p.max),
            p.tunable,
            p.is_delay
        );
    }
    for u in &r.inputs {
        let _ = writeln!(s, "input {}: {:016x}", u.name, u.default.to_bits());
    }
    s.push_str("nodes:\n");
    s.push_str(&dag.text);
    s
}

/// The nodes reachable from the roots, numbered as first met.
struct Dag<'a> {
    graph: &'a Graph,
    number: HashMap<Id, usize>,
    text: String,
}

impl Dag<'_> {
    /// The number of a node, numbering (and writing) its children first.
    /// Iterative: a model's DAG may be deep.
    fn number_of(&mut self, root: Id) -> usize {
        let mut stack = vec![(root, false)];
        while let Some((id, expanded)) = stack.pop() {
            if self.number.contains_key(&id) {
                continue;
            }
            let children = self.graph.children(id);
            if !expanded {
                stack.push((id, true));
                for &c in children.iter().rev() {
                    if !self.number.contains_key(&c) {
                        stack.push((c, false));
                    }
                }
                continue;
            }
            let k = self.number.len();
            let n = |c: Id| self.number[&c];
            let line = match self.graph.node(id) {
                Node::Const(bits) => format!("const {bits:016x}"),
                Node::Var(v) => match v {
                    Var::Time => "t".to_string(),
                    Var::State(i) => format!("x{i}"),
                    Var::Delayed { delay, state } => format!("x{state}(t-d{delay})"),
                    Var::Input(i) => format!("u{i}"),
                    Var::Param(i) => format!("p{i}"),
                    Var::Derived(i) => format!("c{i}"),
                },
                Node::Add(a, b) => format!("add {} {}", n(a), n(b)),
                Node::Mul(a, b) => format!("mul {} {}", n(a), n(b)),
                Node::Neg(a) => format!("neg {}", n(a)),
                Node::Recip(a) => format!("recip {}", n(a)),
                Node::PowI(a, e) => format!("powi {} {e}", n(a)),
                Node::PowF(a, bits) => format!("powf {} {bits:016x}", n(a)),
                Node::Pow(a, b) => format!("pow {} {}", n(a), n(b)),
                Node::Fun(f, a) => format!("{f:?} {}", n(a)),
                Node::Profile(k, order, a) => format!("profile{k} d{order} {}", n(a)),
            };
            let _ = writeln!(self.text, "{k}: {line}");
            self.number.insert(id, k);
        }
        self.number[&root]
    }
}

/// A GUID from a 128-bit FNV-1a hash of a text.
fn guid_of(text: &str) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let x = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}

//! Models from model files at run time: the generator's differentiated
//! expression graph as straight-line programs ([`maglev_gen::tape`]),
//! evaluated by a small interpreter behind the same [`Model`] trait as the
//! compiled-in models, so every command and analysis takes a user's model
//! file without a Rust toolchain, with the same exact derivatives.
//!
//! ```
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("osc.toml");
//! std::fs::write(&path, r#"
//! [model]
//! name = "osc"
//! description = "delayed oscillator"
//! source = "textbook"
//! [[parameter]]
//! name = "k"
//! value = 4.0
//! unit = "1/s2"
//! [[delay]]
//! name = "tau"
//! value = 0.1
//! unit = "s"
//! [[state]]
//! name = "q"
//! unit = "m"
//! [[state]]
//! name = "v"
//! unit = "m/s"
//! [dynamics]
//! equations = ["der(q) = v", "der(v) = -k*q(t - tau)"]
//! [equilibrium]
//! values = { q = "0", v = "0" }
//! "#).unwrap();
//! use maglev::dynamics::model::{At, Model};
//! let models = maglev::dynamics::runtime::load(&path).unwrap();
//! let m = models[0];
//! let pd = m.pd(&m.info().default_params());
//! let mut dx = [0.0; 2];
//! m.rhs(At { t: 0.0, x: &[1.0, 2.0], xd: &[0.5, 0.0], u: &[], pd: &pd }, &mut dx);
//! assert_eq!(dx, [2.0, -2.0]);
//! ```

use std::collections::HashMap;
use std::path::Path;
use std::sync::Mutex;

use maglev_gen::tape::{Leaf, Op, Program, TapeModel};

use crate::dynamics::model::{
    At, ConstraintInfo, Delay, Field, InputInfo, Model, ModelInfo, ParamInfo, ProfileInfo, QuantityInfo, Scalar, C64,
};

/// Why a model file could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LoadError {
    #[error("cannot read the model file {path}: {reason}")]
    Read { path: String, reason: String },
    /// The generator's message, `file:line:col: error: ...`.
    #[error("{0}")]
    Model(String),
}

/// A model evaluated from its programs.
pub struct RuntimeModel {
    info: &'static ModelInfo,
    tape: TapeModel,
    /// The f64 programs with leaves and constants in fixed registers.
    fast: Fast,
    /// The model file's text.
    text: String,
}

/// One f64 instruction over registers; its result goes to the next register.
#[derive(Clone, Copy, Debug)]
enum Ins {
    Add(u32, u32),
    Mul(u32, u32),
    Neg(u32),
    Recip(u32),
    PowI(u32, i32),
    PowF(u32, f64),
    Pow(u32, u32),
    Fun(maglev_gen::sym::Fun, u32),
    /// A profile's derivative of an order at a register, its table `pd[from..to]`.
    Profile(u32, u32, u32, u32),
}

/// A [`Program`] for f64 with its leaves and constants in fixed registers:
/// `[t, x, xd, u, p, constants, results...]`, so that evaluating it is the
/// copy of the arguments and one arithmetic step per instruction.
#[derive(Clone, Debug, Default)]
struct Frame {
    consts: Vec<f64>,
    ins: Vec<Ins>,
    outputs: Vec<u32>,
}

/// Register offsets of the leaves, the same for every program of a model.
#[derive(Clone, Copy, Debug, Default)]
struct Layout {
    x: usize,
    xd: usize,
    u: usize,
    p: usize,
    consts: usize,
}

#[derive(Clone, Debug, Default)]
struct Fast {
    layout: Layout,
    derive: Frame,
    rhs: Frame,
    output_fn: Frame,
    equilibrium: Frame,
    jac_v: Frame,
    jac_u: Frame,
    jac_p: Frame,
    jac_yu: Frame,
    constraint_fn: Frame,
    hess_v: Frame,
    third_v: Frame,
    rhs_scale: Frame,
}

impl Layout {
    fn of(t: &TapeModel) -> Layout {
        let n = t.states.len();
        let x = 1;
        let xd = x + n;
        let u = xd + n * t.delays.len();
        let p = u + t.inputs.len();
        Layout { x, xd, u, p, consts: p + t.params.len() + t.derived.len() }
    }
}

impl Frame {
    fn of(prog: &Program, l: Layout) -> Frame {
        let mut consts = Vec::new();
        let mut ins = Vec::new();
        // register of each op of the program
        let mut reg: Vec<u32> = Vec::with_capacity(prog.ops.len());
        let n_consts = prog.ops.iter().filter(|o| matches!(o, Op::Const(_))).count();
        let first_result = l.consts + n_consts;
        for op in &prog.ops {
            let r = |k: u32| reg[k as usize];
            let at = match *op {
                Op::Const(c) => {
                    consts.push(c);
                    l.consts + consts.len() - 1
                }
                Op::Leaf(Leaf::Time) => 0,
                Op::Leaf(Leaf::State(i)) => l.x + i as usize,
                Op::Leaf(Leaf::Delayed(k)) => l.xd + k as usize,
                Op::Leaf(Leaf::Input(i)) => l.u + i as usize,
                Op::Leaf(Leaf::Param(i)) => l.p + i as usize,
                op => {
                    ins.push(match op {
                        Op::Add(a, b) => Ins::Add(r(a), r(b)),
                        Op::Mul(a, b) => Ins::Mul(r(a), r(b)),
                        Op::Neg(a) => Ins::Neg(r(a)),
                        Op::Recip(a) => Ins::Recip(r(a)),
                        Op::PowI(a, n) => Ins::PowI(r(a), n),
                        Op::PowF(a, e) => Ins::PowF(r(a), e),
                        Op::Pow(a, b) => Ins::Pow(r(a), r(b)),
                        Op::Fun(f, a) => Ins::Fun(f, r(a)),
                        Op::Profile(from, to, order, a) => Ins::Profile(from, to, order, r(a)),
                        Op::Const(_) | Op::Leaf(_) => unreachable!("handled above"),
                    });
                    first_result + ins.len() - 1
                }
            };
            reg.push(at as u32);
        }
        Frame { consts, ins, outputs: prog.outputs.iter().map(|&k| reg[k as usize]).collect() }
    }

    /// Evaluates into `out`, with `r` as the register file.
    fn eval(&self, l: Layout, a: &At<f64>, r: &mut Vec<f64>, out: &mut [f64]) {
        r.clear();
        r.resize(l.consts, 0.0);
        r[0] = a.t;
        r[l.x..l.x + a.x.len()].copy_from_slice(a.x);
        r[l.xd..l.xd + a.xd.len()].copy_from_slice(a.xd);
        r[l.u..l.u + a.u.len()].copy_from_slice(a.u);
        // the parameters and derived constants (the profiles' tables after them are read in place)
        // (`derive` reads the parameters alone)
        let n = (l.consts - l.p).min(a.pd.len());
        r[l.p..l.p + n].copy_from_slice(&a.pd[..n]);
        r.extend_from_slice(&self.consts);
        for ins in &self.ins {
            let v = match *ins {
                Ins::Add(x, y) => r[x as usize] + r[y as usize],
                Ins::Mul(x, y) => r[x as usize] * r[y as usize],
                Ins::Neg(x) => -r[x as usize],
                Ins::Recip(x) => 1.0 / r[x as usize],
                Ins::PowI(x, n) => r[x as usize].powi(n),
                Ins::PowF(x, e) => crate::dynamics::math::powf(r[x as usize], e),
                Ins::Pow(x, y) => crate::dynamics::math::powf(r[x as usize], r[y as usize]),
                // f64's own sign (as the generated code's `signum`), the rest as the generator evaluates
                Ins::Fun(maglev_gen::sym::Fun::Sign, x) => r[x as usize].signum(),
                Ins::Fun(f, x) => f.apply(r[x as usize]),
                Ins::Profile(from, to, order, x) => {
                    crate::dynamics::profile::evaluate(&a.pd[from as usize..to as usize], order, r[x as usize])
                }
            };
            r.push(v);
        }
        for (o, &k) in out.iter_mut().zip(&self.outputs) {
            *o = r[k as usize];
        }
    }
}

impl Fast {
    fn of(t: &TapeModel) -> Fast {
        let l = Layout::of(t);
        let f = |p: &Program| Frame::of(p, l);
        Fast {
            layout: l,
            derive: f(&t.derive),
            rhs: f(&t.rhs),
            output_fn: f(&t.output_fn),
            equilibrium: f(&t.equilibrium),
            jac_v: f(&t.jac_v),
            jac_u: f(&t.jac_u),
            jac_p: f(&t.jac_p),
            jac_yu: f(&t.jac_yu),
            constraint_fn: f(&t.constraint_fn),
            hess_v: f(&t.hess_v),
            third_v: f(&t.third_v),
            rhs_scale: f(&t.rhs_scale),
        }
    }
}

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

fn leak_str(s: &str) -> &'static str {
    Box::leak(s.to_string().into_boxed_str())
}

/// The static description of a run-time model (leaked once per distinct model: see [`load`]).
fn info_of(t: &TapeModel) -> &'static ModelInfo {
    let q = |v: &[maglev_gen::spec::Quantity]| {
        leak(
            v.iter()
                .map(|q| QuantityInfo {
                    name: leak_str(&q.name),
                    symbol: leak_str(&q.symbol),
                    unit: leak_str(&q.unit),
                    description: leak_str(&q.description),
                })
                .collect(),
        )
    };
    Box::leak(Box::new(ModelInfo {
        guid: leak_str(&t.guid),
        name: leak_str(&t.name),
        variant: leak_str(t.variant.as_deref().unwrap_or("")),
        type_name: leak_str(&t.type_name),
        description: leak_str(&t.description),
        variant_description: leak_str(&t.variant_description),
        source: leak_str(&t.source),
        file: leak_str(&t.file),
        params: leak(
            t.params
                .iter()
                .map(|p| ParamInfo {
                    name: leak_str(&p.name),
                    symbol: leak_str(&p.symbol),
                    unit: leak_str(&p.unit),
                    description: leak_str(&p.description),
                    value: p.value,
                    tunable: p.tunable,
                    is_delay: p.is_delay,
                    min: p.min,
                    max: p.max,
                })
                .collect(),
        ),
        derived: q(&t.derived),
        profiles: leak(
            t.profiles
                .iter()
                .map(|p| ProfileInfo {
                    name: leak_str(&p.name),
                    unit: leak_str(&p.unit),
                    description: leak_str(&p.description),
                    spectrum: leak_str(&p.spectrum),
                    harmonics: p.harmonics,
                })
                .collect(),
        ),
        states: q(&t.states),
        inputs: leak(
            t.inputs
                .iter()
                .map(|i| InputInfo {
                    name: leak_str(&i.name),
                    unit: leak_str(&i.unit),
                    description: leak_str(&i.description),
                    default: i.default,
                    default_param: i.default_param,
                })
                .collect(),
        ),
        outputs: q(&t.outputs),
        constraints: leak(
            t.constraints.iter().map(|(n, m)| ConstraintInfo { name: leak_str(n), message: leak_str(m) }).collect(),
        ),
        delays: leak(t.delays.iter().map(|d| Delay { terms: leak(d.clone()) }).collect()),
        equations: leak(t.equation_src.iter().map(|e| leak_str(e)).collect()),
        equilibrium_exact: t.equilibrium_exact,
        jac_v_pattern: leak(t.jac_v_pattern.clone()),
        jac_u_pattern: leak(t.jac_u_pattern.clone()),
        jac_p_pattern: leak(t.jac_p_pattern.clone()),
        jac_yu_pattern: leak(t.jac_yu_pattern.clone()),
        hess_v_pattern: leak(t.hess_v_pattern.clone()),
        third_v_pattern: leak(t.third_v_pattern.clone()),
    }))
}

/// Runs `prog`, writing its outputs to `out` (the registers in a fresh buffer).
fn run<T: Scalar>(prog: &Program, a: &At<T>, out: &mut [T]) {
    let mut r: Vec<T> = Vec::with_capacity(prog.ops.len());
    exec(prog, a, &mut r, out);
}

thread_local! {
    /// The registers of f64 evaluations, reused from call to call.
    static REGISTERS: std::cell::RefCell<Vec<f64>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A frame evaluated with the thread's register buffer (no allocation per call).
fn run_f64(frame: &Frame, l: Layout, a: &At<f64>, out: &mut [f64]) {
    REGISTERS.with(|r| match r.try_borrow_mut() {
        Ok(mut r) => frame.eval(l, a, &mut r, out),
        // re-entered on this thread (cannot happen today): a fresh buffer
        Err(_) => frame.eval(l, a, &mut Vec::new(), out),
    })
}

fn exec<T: Scalar>(prog: &Program, a: &At<T>, r: &mut Vec<T>, out: &mut [T]) {
    r.clear();
    for op in &prog.ops {
        let v = match *op {
            Op::Const(c) => T::cst(c),
            Op::Leaf(l) => match l {
                Leaf::Time => T::cst(a.t),
                Leaf::State(i) => a.x[i as usize],
                Leaf::Delayed(k) => a.xd[k as usize],
                Leaf::Input(i) => a.u[i as usize],
                Leaf::Param(i) => a.pd[i as usize],
            },
            Op::Add(x, y) => r[x as usize] + r[y as usize],
            Op::Mul(x, y) => r[x as usize] * r[y as usize],
            Op::Neg(x) => -r[x as usize],
            Op::Recip(x) => T::cst(1.0) / r[x as usize],
            Op::PowI(x, n) => r[x as usize].powi(n),
            Op::PowF(x, e) => r[x as usize].powf(e),
            Op::Pow(x, y) => r[x as usize].pow(r[y as usize]),
            Op::Fun(f, x) => {
                let x = r[x as usize];
                use maglev_gen::sym::Fun;
                match f {
                    Fun::Sqrt => x.sqrt(),
                    Fun::Exp => x.exp(),
                    Fun::Ln => x.ln(),
                    Fun::Sin => x.sin(),
                    Fun::Cos => x.cos(),
                    Fun::Tan => x.tan(),
                    Fun::Atan => x.atan(),
                    Fun::Sinh => x.sinh(),
                    Fun::Cosh => x.cosh(),
                    Fun::Tanh => x.tanh(),
                    Fun::Abs => x.abs(),
                    Fun::Sign => x.signum(),
                }
            }
            Op::Profile(from, to, order, x) => {
                crate::dynamics::profile::evaluate_t(&a.pd[from as usize..to as usize], order, r[x as usize])
            }
        };
        r.push(v);
    }
    for (o, &k) in out.iter_mut().zip(&prog.outputs) {
        *o = r[k as usize];
    }
}

impl RuntimeModel {
    /// The models' programs evaluated over any [`Scalar`] (e.g. dual numbers).
    pub fn rhs_generic<T: Scalar>(&self, at: At<T>, dx: &mut [T]) {
        run(&self.tape.rhs, &at, dx);
    }

    /// `pd` from `p` over any [`Scalar`].
    pub fn derive_generic<T: Scalar>(&self, p: &[T], pd: &mut [T]) {
        let at = At { t: 0.0, x: &[], xd: &[], u: &[], pd: p };
        let n = self.info.params.len() + self.info.derived.len();
        run(&self.tape.derive, &at, &mut pd[..n]);
        self.build_tables(&at, pd);
    }

    /// The profiles' tables in `pd` after the derived constants.
    fn build_tables<T: Scalar>(&self, at: &At<T>, pd: &mut [T]) {
        if self.tape.profiles.is_empty() {
            return;
        }
        let mut args = vec![T::zero(); self.tape.profile_args.outputs.len()];
        run(&self.tape.profile_args, at, &mut args);
        let mut from = self.info.params.len() + self.info.derived.len();
        for (k, p) in self.tape.profiles.iter().enumerate() {
            let to = from + crate::dynamics::profile::PER_HARMONIC * p.harmonics;
            crate::dynamics::profile::build_t(&p.spectrum, &p.points, &args[6 * k..6 * k + 6], &mut pd[from..to]);
            from = to;
        }
    }

    fn multilinear<F: Field>(&self, coef: &[f64], args: &[&[F]], out: &mut [F]) {
        out.iter_mut().for_each(|o| *o = F::zero());
        let mut started = vec![false; out.len()];
        let mut add = |i: usize, term: F| {
            if started[i] {
                out[i] = out[i] + term;
            } else {
                out[i] = term;
                started[i] = true;
            }
        };
        if args.len() == 2 {
            let (a, b) = (args[0], args[1]);
            for (&(i, j, k), &c) in self.info.hess_v_pattern.iter().zip(coef) {
                let pair = if j == k { a[j] * b[j] } else { a[j] * b[k] + a[k] * b[j] };
                add(i, pair * c);
            }
        } else {
            let (a, b, cc) = (args[0], args[1], args[2]);
            for (&(i, j, k, l), &c) in self.info.third_v_pattern.iter().zip(coef) {
                let perms = maglev_gen::derivs::distinct_perms(j, k, l);
                let mut sum = a[perms[0].0] * b[perms[0].1] * cc[perms[0].2];
                for &(p, q, r) in &perms[1..] {
                    sum = sum + a[p] * b[q] * cc[r];
                }
                add(i, sum * c);
            }
        }
    }
}

impl Model for RuntimeModel {
    fn info(&self) -> &'static ModelInfo {
        self.info
    }
    fn model_file_text(&self) -> Option<&str> {
        Some(&self.text)
    }
    fn derive(&self, p: &[f64], pd: &mut [f64]) {
        let at = At { t: 0.0, x: &[], xd: &[], u: &[], pd: p };
        let n = self.info.params.len() + self.info.derived.len();
        run_f64(&self.fast.derive, self.fast.layout, &at, &mut pd[..n]);
        self.build_tables(&at, pd);
    }
    fn rhs(&self, at: At, dx: &mut [f64]) {
        run_f64(&self.fast.rhs, self.fast.layout, &at, dx)
    }
    fn outputs(&self, at: At, y: &mut [f64]) {
        run_f64(&self.fast.output_fn, self.fast.layout, &at, y)
    }
    fn equilibrium(&self, pd: &[f64], u: &[f64], x: &mut [f64]) {
        run_f64(&self.fast.equilibrium, self.fast.layout, &At { t: 0.0, x: &[], xd: &[], u, pd }, x)
    }
    fn jac_v(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.jac_v, self.fast.layout, &at, out)
    }
    fn jac_u(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.jac_u, self.fast.layout, &at, out)
    }
    fn jac_p(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.jac_p, self.fast.layout, &at, out)
    }
    fn jac_yu(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.jac_yu, self.fast.layout, &at, out)
    }
    fn constraints(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.constraint_fn, self.fast.layout, &at, out)
    }
    fn hess_v(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.hess_v, self.fast.layout, &at, out)
    }
    fn third_v(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.third_v, self.fast.layout, &at, out)
    }
    fn rhs_scale(&self, at: At, out: &mut [f64]) {
        run_f64(&self.fast.rhs_scale, self.fast.layout, &at, out)
    }
    fn bilinear(&self, at: At, a: &[C64], b: &[C64], out: &mut [C64]) {
        let mut coef = vec![0.0; self.info.hess_v_pattern.len()];
        self.hess_v(at, &mut coef);
        self.multilinear(&coef, &[a, b], out);
    }
    fn trilinear(&self, at: At, a: &[C64], b: &[C64], c: &[C64], out: &mut [C64]) {
        let mut coef = vec![0.0; self.info.third_v_pattern.len()];
        self.third_v(at, &mut coef);
        self.multilinear(&coef, &[a, b, c], out);
    }
}

/// Loaded models by GUID: a file loaded again (or a second FMU instance of
/// it) reuses the same model, so the leaked descriptions stay bounded by the
/// number of distinct models in the process. The GUID hashes the model's
/// canonical resolved form (`maglev_gen::identity`), so two files that
/// differ in anything that defines the model are two models.
static LOADED: Mutex<Option<HashMap<String, &'static RuntimeModel>>> = Mutex::new(None);

/// Loaded files by their recorded name and text: the same text again (an FMU
/// instantiated again, a sweep's next point) is not parsed, resolved and
/// differentiated again.
type Texts = HashMap<(String, String), Vec<&'static RuntimeModel>>;
static TEXTS: Mutex<Option<Texts>> = Mutex::new(None);

/// Every variant of the model file at `path`, as run-time models.
pub fn load(path: &Path) -> Result<Vec<&'static RuntimeModel>, LoadError> {
    let shown = path.display().to_string();
    let text = maglev_gen::read_model_text(path).map_err(|reason| LoadError::Read { path: shown.clone(), reason })?;
    let recorded = path.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_else(|| shown.clone());
    load_str(&shown, &recorded, &text)
}

/// Every variant of a model file's text; `file` names it in messages,
/// `recorded` is the file name the models record (and their GUIDs hash).
pub fn load_str(file: &str, recorded: &str, text: &str) -> Result<Vec<&'static RuntimeModel>, LoadError> {
    let key = (recorded.to_string(), text.to_string());
    if let Some(models) = TEXTS.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert_with(HashMap::new).get(&key) {
        return Ok(models.clone());
    }
    let tapes = maglev_gen::tape::tape_models(file, recorded, text).map_err(|e| LoadError::Model(e.to_string()))?;
    let models: Vec<&'static RuntimeModel> = {
        let mut cache = LOADED.lock().unwrap_or_else(|e| e.into_inner());
        let cache = cache.get_or_insert_with(HashMap::new);
        tapes
            .into_iter()
            .map(|t| {
                *cache.entry(t.guid.clone()).or_insert_with(|| {
                    Box::leak(Box::new(RuntimeModel {
                        info: info_of(&t),
                        fast: Fast::of(&t),
                        tape: t,
                        text: text.to_string(),
                    }))
                })
            })
            .collect()
    };
    TEXTS.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert_with(HashMap::new).insert(key, models.clone());
    Ok(models)
}

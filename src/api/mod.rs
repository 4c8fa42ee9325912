//! The application layer: each analysis as a user asks for it, one module
//! each. A module holds a request (`Default` + `serde`, every field
//! documented, checked in one place by its `validate`), the serialisable
//! result, and the `run` that turns the one into the other with the
//! algorithms of [`analysis`](crate::analysis).
//!
//! Every way out speaks through these types: the command line converts its
//! flags into a request and prints the result (`--json` is its
//! serialisation), the Python package deserialises its keyword arguments
//! into the same request ([`from_json`]) and returns the same JSON, sweeps
//! build requests. A message names a request field by its name (`nodes`),
//! which is Python's keyword; the command line shows it as its flag
//! (`--nodes`), from [`AnalysisError::field`].
//!
//! ```
//! use maglev::api::hopf::HopfRequest;
//! let m = maglev::dynamics::models::find("beam_mode", None).unwrap();
//! let p = m.info().params_with(&[("kd", 100.0)]).unwrap();
//! let req = HopfRequest { param: "kp".into(), range: Some((1500.0, 1900.0)), ..Default::default() };
//! let h = req.run(m, &p).unwrap();
//! assert!((h.critical - 1690.681).abs() < 1e-2); // Hu et al. 2020, Table 1
//! let json = serde_json::to_value(&h).unwrap();
//! assert_eq!(json["direction"], "supercritical");
//! ```

pub mod branch;
pub mod critical;
pub mod cycle_curve;
pub mod equilibria;
pub mod floquet;
pub mod hopf;
pub mod hopf_curve;
pub mod ihb;
pub mod models;
pub mod ride;
pub mod simulate;
pub mod stability;

use std::collections::BTreeMap;
use std::fmt;

use serde::Serialize;

use crate::analysis::branch::BranchError;
use crate::analysis::critical::CriticalError;
use crate::analysis::cycle_curve::CycleCurveError;
use crate::analysis::equilibria::EquilibriaError;
use crate::analysis::floquet::FloquetError;
use crate::analysis::harmonic::IhbError;
use crate::analysis::hopf::{HopfError, HopfPoint, Tracker};
use crate::analysis::hopf_curve::HopfCurveError;
use crate::dynamics::model::{Model, ModelInfo, C64};
use crate::dynamics::params::UnknownName;

/// A request field and what to do about it, appended to a message that has
/// no field of its own (`... (ignore_constraints continues the branch)`).
#[derive(Debug, Clone, PartialEq)]
pub struct Hint {
    pub field: &'static str,
    pub text: &'static str,
}

/// Errors of an analysis: a request field out of its range, a request the
/// model cannot answer, a name the model lacks, or a method that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    /// `field` (a request field, e.g. `nodes`) followed by what is wrong
    /// with it (`= 100000 must lie in [2, 124]`).
    #[error("{field} {message}")]
    Invalid { field: String, message: String },
    /// The request is well formed but has no answer for this model.
    #[error("{message}{}", hint.as_ref().map(|h| format!(" ({} {})", h.field, h.text)).unwrap_or_default())]
    Unanswered { message: String, hint: Option<Hint> },
    #[error(transparent)]
    Name(#[from] UnknownName),
    #[error(transparent)]
    Hopf(#[from] HopfError),
    #[error(transparent)]
    Ihb(#[from] IhbError),
    #[error(transparent)]
    Floquet(#[from] FloquetError),
    #[error(transparent)]
    Critical(#[from] CriticalError),
    #[error(transparent)]
    Branch(#[from] BranchError),
    #[error(transparent)]
    HopfCurve(#[from] HopfCurveError),
    #[error(transparent)]
    Equilibria(#[from] EquilibriaError),
    #[error(transparent)]
    CycleCurve(#[from] CycleCurveError),
}

impl AnalysisError {
    /// An invalid field: `field` then `message`.
    pub fn invalid(field: &str, message: impl fmt::Display) -> Self {
        AnalysisError::Invalid { field: field.to_string(), message: message.to_string() }
    }

    /// A request without an answer.
    pub fn unanswered(message: impl fmt::Display) -> Self {
        AnalysisError::Unanswered { message: message.to_string(), hint: None }
    }

    /// The message with every request field it names spelt by `spell`
    /// (the command line passes `|f| format!("--{}", f.replace('_', "-"))`);
    /// `to_string()` is the same with the field names as they are.
    pub fn spelt(&self, spell: impl Fn(&str) -> String) -> String {
        match self {
            AnalysisError::Invalid { field, message } => format!("{} {message}", spell(field)),
            AnalysisError::Unanswered { message, hint: Some(h) } => {
                format!("{message} ({} {})", spell(h.field), h.text)
            }
            e => e.to_string(),
        }
    }
}

/// A request from its JSON text (the Python package's keyword arguments):
/// an unknown field, a value of the wrong type or a missing one is an
/// [`AnalysisError::Invalid`] naming the field.
pub fn from_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, AnalysisError> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner().to_string();
        // serde_json appends the position in the JSON text, which the user never wrote
        let inner = inner.split(" at line ").next().unwrap_or(&inner);
        // in the words of the caller's language, not Rust's types
        let inner = inner
            .replace("expected usize", "expected a whole number, at least 0")
            .replace("expected u64", "expected a whole number, at least 0")
            .replace("expected f64", "expected a number")
            .replace("number out of range", "a number beyond the largest, 1.8e308");
        if path == "." {
            AnalysisError::invalid("request", format!("is not valid: {inner}"))
        } else {
            AnalysisError::invalid(&path, format!("is not valid: {inner}"))
        }
    })
}

/// Values per state, keyed by the state's name, in the state's unit.
pub type StateValues = BTreeMap<String, f64>;

/// What a periodic-solution analysis was about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Solution {
    /// The periodic response of a forced model.
    #[serde(rename = "forced response")]
    ForcedResponse,
    /// A periodic orbit of an autonomous model.
    #[serde(rename = "orbit")]
    Orbit,
    /// The equilibrium (a critical delay found as a Hopf point).
    #[serde(rename = "equilibrium")]
    Equilibrium,
}

/// Bounds on the resolution fields: beyond them the work or the memory of
/// one call would run away (a 100000-node collocation needs 80 GB).
pub mod limits {
    /// Unknowns of a Floquet discretisation, `n (1 + nodes)` or `n (1 + K stages)`:
    /// the monodromy matrices are this square.
    pub const FLOQUET_DIMENSION: usize = 2000;
    /// Samples that bracket Hopf crossings.
    pub const HOPF_SAMPLES: usize = 10_000;
    /// Samples that bracket a critical delay (each a harmonic balance and a Floquet analysis).
    pub const CRITICAL_SAMPLES: usize = 1000;
    /// Points of a natural continuation.
    pub const IHB_POINTS: usize = 10_000;
    /// Harmonics per state.
    pub const HARMONICS: usize = 64;
}

/// A model whose characteristic roots the spectrum takes on: at most
/// [`crate::analysis::spectrum::arnoldi::MAX_STATES`] states (each root and
/// shift is an `n x n` complex factorisation), said by its size otherwise.
pub fn spectral_size(info: &ModelInfo) -> Result<(), AnalysisError> {
    let max = crate::analysis::spectrum::arnoldi::MAX_STATES;
    let n = info.n_states();
    if n > max {
        let bytes = 16.0 * (n as f64) * (n as f64);
        return Err(AnalysisError::Unanswered {
            message: format!(
                "{} has {n} states: its characteristic roots need {n} x {n} complex factorisations ({:.1} GB and about {:.0e} operations each), beyond the {max} states the spectrum takes on",
                info.full_name(),
                bytes / 1e9,
                (n as f64).powi(3) * 8.0 / 3.0
            ),
            hint: None,
        });
    }
    Ok(())
}

/// `value` of `field` within `[min, max]`.
fn bounded(field: &str, value: usize, min: usize, max: usize) -> Result<(), AnalysisError> {
    if value < min || value > max {
        return Err(AnalysisError::invalid(field, format!("= {value} must lie in [{min}, {max}]")));
    }
    Ok(())
}

/// The largest Chebyshev node count and finite-difference stage count (also
/// run at twice as many) a Floquet discretisation of this model may have
/// (0 when even the smallest would exceed [`limits::FLOQUET_DIMENSION`]).
fn floquet_limits(info: &ModelInfo) -> (usize, usize) {
    let n = info.n_states().max(1);
    let k = info.n_delays().max(1);
    let rows = (limits::FLOQUET_DIMENSION / n).saturating_sub(1);
    (rows, rows / (2 * k))
}

/// `nodes` (or `check`) of a Floquet discretisation within `[min, max]`;
/// a model too large for any says so by its size rather than by an empty
/// range.
fn floquet_bounded(info: &ModelInfo, field: &str, value: usize, min: usize, max: usize) -> Result<(), AnalysisError> {
    if max < min {
        return Err(AnalysisError::invalid(
            field,
            format!(
                "cannot be chosen for {}: its {} states make even the smallest Floquet discretisation ({min} {field}) larger than {} unknowns",
                info.full_name(),
                info.n_states(),
                limits::FLOQUET_DIMENSION
            ),
        ));
    }
    bounded(field, value, min, max)
}

/// The Floquet discretisation sizes `nodes` and `check` (stages) checked.
fn floquet_sizes(info: &ModelInfo, nodes: usize, check: Option<usize>) -> Result<(), AnalysisError> {
    let (max_nodes, max_stages) = floquet_limits(info);
    floquet_bounded(info, "nodes", nodes, 2, max_nodes)?;
    floquet_bounded(info, "check", check.unwrap_or(1), 1, max_stages)
}

/// A range `(lo, hi)` with both ends finite and `lo < hi`.
fn ordered(field: &str, (lo, hi): (f64, f64)) -> Result<(f64, f64), AnalysisError> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(AnalysisError::invalid(field, format!("LO HI needs LO < HI, both finite (got {lo}, {hi})")));
    }
    Ok((lo, hi))
}

/// A range `field` of the parameter `index` within the values it takes
/// ([`ParamInfo::bounds`](crate::dynamics::model::ParamInfo::bounds): a
/// delay is not negative, a declared min and max hold).
fn admitted(info: &ModelInfo, index: usize, field: &str, (lo, hi): (f64, f64)) -> Result<(), AnalysisError> {
    let q = &info.params[index];
    if !(q.admits(lo) && q.admits(hi)) {
        let (min, max) = q.bounds();
        return Err(AnalysisError::invalid(
            field,
            format!("LO HI = ({lo}, {hi}) leaves the values of {} [{min}, {max}] {}", q.name, q.unit),
        ));
    }
    Ok(())
}

/// A name field that must be given.
fn required(field: &str, value: &str) -> Result<(), AnalysisError> {
    if value.is_empty() {
        return Err(AnalysisError::invalid(field, "is required (a parameter name)"));
    }
    Ok(())
}

fn pair(z: C64) -> [f64; 2] {
    [z.re, z.im]
}

fn pairs(mu: &[C64], count: usize) -> Vec<[f64; 2]> {
    mu.iter().take(count).map(|&z| pair(z)).collect()
}

/// The Hopf point in `name` within `[lo, hi]` nearest to the parameter's current value.
fn nearest_hopf(model: &dyn Model, p: &[f64], name: &str, lo: f64, hi: f64) -> Result<HopfPoint, AnalysisError> {
    chosen_hopf(model, p, name, lo, hi, None)
}

/// The `nth` Hopf point in `name` within `[lo, hi]` (1: the lowest), or
/// without `nth` the one nearest the parameter's value.
fn chosen_hopf(
    model: &dyn Model,
    p: &[f64],
    name: &str,
    lo: f64,
    hi: f64,
    nth: Option<usize>,
) -> Result<HopfPoint, AnalysisError> {
    let t = Tracker::new(model, p, name)?;
    let v = p[t.index];
    let mut hs = t.crossings(lo, hi, 40)?;
    match nth {
        Some(k) => {
            let count = hs.len();
            if k == 0 || k > count {
                let list: Vec<String> = hs.iter().map(|h| format!("{:.9}", h.critical)).collect();
                return Err(AnalysisError::invalid(
                    "hopf",
                    format!(
                        "= {k}: the range [{lo}, {hi}] has {count} Hopf point(s) in {name} ({}), counted from 1",
                        list.join(", ")
                    ),
                ));
            }
            Ok(hs.swap_remove(k - 1))
        }
        None => hs
            .into_iter()
            .min_by(|a, b| (a.critical - v).abs().total_cmp(&(b.critical - v).abs()))
            .ok_or_else(|| AnalysisError::unanswered(format!("no Hopf point in {name} within [{lo}, {hi}]"))),
    }
}

/// The default search range around a parameter's value: half to one and a half times it.
fn around(v: f64) -> (f64, f64) {
    if v > 0.0 {
        (0.5 * v, 1.5 * v)
    } else {
        (-1.0, 1.0)
    }
}

/// `Display` for a unit enum as its serialised name (one spelling for
/// tables and JSON).
macro_rules! display_as_serialised {
    ($($t:ty),*) => {$(
        impl std::fmt::Display for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                match serde_json::to_value(self) {
                    Ok(serde_json::Value::String(s)) => f.write_str(&s),
                    _ => write!(f, "{self:?}"),
                }
            }
        }
    )*};
}

display_as_serialised!(Solution, hopf::Side, ihb::Continuation, branch::EndReason, hopf_curve::CurveSpecialKind);

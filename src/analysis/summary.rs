//! The analyses as a user runs them: each one library call that checks its
//! arguments, runs the methods of the modules beside this one and returns a
//! serialisable summary with the model's names and SI values. The command
//! line prints these summaries (`--json` is their serialisation) and the
//! Python package returns them, so both speak with one set of names.
//!
//! ```
//! use maglev::analysis::summary;
//! let m = maglev::dynamics::models::find("beam_mode", None).unwrap();
//! let p = m.info().params_with(&[("kd", 100.0)]).unwrap();
//! let h = summary::hopf(m, &p, "kp", Some((1500.0, 1900.0)), 40).unwrap();
//! assert!((h.critical - 1690.681).abs() < 1e-2); // Hu et al. 2020, Table 1
//! let json = serde_json::to_value(&h).unwrap();
//! assert_eq!(json["direction"], "supercritical");
//! ```

use std::collections::BTreeMap;
use std::f64::consts::PI;

use serde::Serialize;

use crate::analysis::branch::{self, Branch, BranchError, End, OrbitPoint};
use crate::analysis::critical::{self, CriticalError};
use crate::analysis::floquet::{Discretisation, FloquetError, Multipliers, PeriodicSystem};
use crate::analysis::hopf::{Direction, HopfError, HopfPoint, Tracker};
use crate::analysis::hopf_curve::{self, HopfCurveError};
use crate::analysis::ihb::{self, IhbError, TraceOptions};
use crate::dynamics::model::{Model, ModelInfo, C64};
use crate::dynamics::params::{with, UnknownName};

/// Errors of an analysis: a bad argument, a name the model lacks, or a
/// method that failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AnalysisError {
    #[error("{0}")]
    Argument(String),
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
}

/// Values per state, keyed by the state's name, in the state's unit.
pub type StateValues = BTreeMap<String, f64>;

/// Bounds on the resolution arguments: beyond them the work or the memory
/// of one call would run away (a 100000-node collocation needs 80 GB).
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

/// `value` within `[min, max]`, or an argument error naming it.
fn bounded(what: &str, value: usize, min: usize, max: usize) -> Result<(), AnalysisError> {
    if value < min || value > max {
        return Err(AnalysisError::Argument(format!("{what} = {value} must lie in [{min}, {max}]")));
    }
    Ok(())
}

/// The Floquet discretisation sizes `nodes` (Chebyshev) and `stages` (finite differences, also 2x) checked.
fn floquet_sizes(info: &ModelInfo, nodes: usize, stages: usize) -> Result<(), AnalysisError> {
    let n = info.n_states();
    let k = info.n_delays().max(1);
    let max_nodes = limits::FLOQUET_DIMENSION / n - 1;
    let max_stages = (limits::FLOQUET_DIMENSION / n - 1) / (2 * k);
    bounded("--nodes", nodes, 2, max_nodes)?;
    bounded("--stages", stages, 1, max_stages.max(1))
}

fn pair(z: C64) -> [f64; 2] {
    [z.re, z.im]
}

fn pairs(mu: &[C64], count: usize) -> Vec<[f64; 2]> {
    mu.iter().take(count).map(|&z| pair(z)).collect()
}

// ---------------------------------------------------------------- Hopf

/// A Hopf point of the equilibrium with the normal form of its cycle
/// (`maglev analyze hopf --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfSummary {
    pub model: String,
    pub variant: String,
    pub param: String,
    /// Critical value, in the parameter's unit.
    pub critical: f64,
    /// Crossing frequency, rad/s.
    pub omega: f64,
    /// `2 pi / omega`, s.
    pub period: f64,
    /// `d lambda / d param` at the crossing, `[re, im]`, 1/s per unit of the parameter.
    pub dlambda_dparam: [f64; 2],
    /// Poincare normal-form coefficient `[re, im]` in the normalisation `normalization`.
    pub c1: [f64; 2],
    pub normalization: String,
    /// First Lyapunov coefficient `Re c1 / omega`, s.
    pub l1: f64,
    /// "supercritical" or "subcritical".
    pub direction: String,
    /// "above" or "below": the side of the critical value the cycles lie on.
    pub side: String,
    /// Half peak-to-peak amplitude of each state is about `coefficient * sqrt(|mu - mu_c|)`.
    pub amplitude: StateValues,
    /// `dT / d param` on the cycle, s per unit of the parameter.
    pub period_slope: f64,
    /// Further crossings in the range, in the order found.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub others: Vec<HopfSummary>,
}

impl HopfSummary {
    pub fn of(info: &ModelInfo, h: &HopfPoint) -> Self {
        HopfSummary {
            model: info.name.to_string(),
            variant: info.variant.to_string(),
            param: h.param.clone(),
            critical: h.critical,
            omega: h.omega,
            period: h.period,
            dlambda_dparam: pair(h.dlambda),
            c1: pair(h.c1),
            normalization: HopfPoint::normalization().to_string(),
            l1: h.l1,
            direction: h.direction.name().to_string(),
            side: match (h.direction, h.above) {
                (Direction::Degenerate, _) => "none",
                (_, true) => "above",
                (_, false) => "below",
            }
            .to_string(),
            amplitude: info.state_map(&h.amplitude),
            period_slope: h.period_slope,
            others: Vec::new(),
        }
    }
}

/// Every Hopf point of the equilibrium in `param` over `range` (default: half
/// to twice the parameter's value), bracketed on `samples` steps; the first
/// found, with the others in [`HopfSummary::others`].
pub fn hopf(
    model: &dyn Model,
    p: &[f64],
    param: &str,
    range: Option<(f64, f64)>,
    samples: usize,
) -> Result<HopfSummary, AnalysisError> {
    let t = Tracker::new(model, p, param)?;
    let v = p[t.index];
    let (lo, hi) = match range {
        Some(r) => r,
        None if v != 0.0 => (0.5 * v.min(2.0 * v), 2.0 * v.max(0.5 * v)),
        None => (0.0, 1.0),
    };
    bounded("--samples", samples, 2, limits::HOPF_SAMPLES)?;
    let points = t.crossings(lo, hi, samples)?;
    let info = model.info();
    let mut first = HopfSummary::of(info, &points[0]);
    first.others = points[1..].iter().map(|h| HopfSummary::of(info, h)).collect();
    Ok(first)
}

// ---------------------------------------------------------------- frequency response

/// One periodic response on an amplitude-frequency curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResponsePoint {
    /// Forcing frequency, Hz.
    pub frequency: f64,
    /// Half peak-to-peak amplitude of every state.
    pub amplitude: StateValues,
    pub mean: StateValues,
    pub harmonics: usize,
    /// Largest Floquet multiplier modulus (Chebyshev collocation, 12 nodes).
    pub spectral_radius: f64,
    pub stable: bool,
}

/// The periodic response of a forced model along its forcing frequency
/// (`maglev analyze ihb --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrequencyResponse {
    pub model: String,
    pub variant: String,
    pub param: String,
    /// "arc-length" or "natural".
    pub continuation: String,
    pub points: Vec<ResponsePoint>,
}

/// The periodic response from `lo` to `hi` Hz in the frequency parameter
/// `param` by harmonic balance: arc-length continuation with the harmonics
/// raised from `harmonics` until the largest response changes by less than
/// 1e-6, or natural continuation on `points` equally spaced frequencies with
/// `harmonics` fixed; every point judged by its Floquet multipliers.
pub fn frequency_response(
    model: &dyn Model,
    p: &[f64],
    param: &str,
    (lo, hi): (f64, f64),
    points: Option<usize>,
    harmonics: usize,
) -> Result<FrequencyResponse, AnalysisError> {
    let info = model.info();
    let fi = info.param(param)?;
    if !(hi > lo && lo > 0.0 && hi.is_finite()) {
        return Err(AnalysisError::Argument(format!("--range LO HI needs 0 < LO < HI (got {lo}, {hi})")));
    }
    if let Some(n) = points {
        bounded("--points", n, 2, limits::IHB_POINTS)?;
    }
    bounded("--harmonics", harmonics, 1, limits::HARMONICS)?;
    let sweep = match points {
        Some(points) => {
            let fs: Vec<f64> = (0..points).map(|k| lo + (hi - lo) * k as f64 / (points - 1) as f64).collect();
            ihb::sweep(model, p, fi, &fs, harmonics)?
        }
        None => ihb::trace_converged(model, p, fi, lo, hi, 1e-6, 24, TraceOptions { harmonics, ..Default::default() })?,
    };
    let points_out = sweep
        .iter()
        .map(|s| {
            let q = with(p, fi, s.frequency);
            let rho = PeriodicSystem::of(model, &q, &s.response)
                .multipliers(Discretisation::Chebyshev { nodes: 12 })?
                .spectral_radius();
            Ok(ResponsePoint {
                frequency: s.frequency,
                amplitude: info.state_map(&s.response.amplitude),
                mean: info.state_map(&s.response.mean),
                harmonics: s.response.harmonics,
                spectral_radius: rho,
                stable: rho < 1.0,
            })
        })
        .collect::<Result<Vec<_>, AnalysisError>>()?;
    Ok(FrequencyResponse {
        model: info.name.to_string(),
        variant: info.variant.to_string(),
        param: param.to_string(),
        continuation: if points.is_some() { "natural" } else { "arc-length" }.to_string(),
        points: points_out,
    })
}

// ---------------------------------------------------------------- Floquet

/// The Chebyshev side of a Floquet summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChebyshevVerdict {
    pub nodes: usize,
    pub largest: f64,
}

/// The finite-difference side (Wu et al. 2021, eqs. (29)-(32)) at N and 2N stages.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FiniteDifferenceVerdict {
    pub stages: [usize; 2],
    pub largest: [f64; 2],
    /// Richardson extrapolation of the two (first-order method).
    pub extrapolated: f64,
    /// At 2N stages.
    pub multipliers: Vec<[f64; 2]>,
}

/// Floquet multipliers of a periodic solution (`maglev analyze floquet --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FloquetSummary {
    pub model: String,
    pub variant: String,
    /// "forced response" or "orbit".
    pub kind: String,
    /// s.
    pub period: f64,
    pub harmonics: usize,
    pub amplitude: StateValues,
    pub mean: StateValues,
    /// Chebyshev multipliers `[re, im]`, largest modulus first.
    pub multipliers: Vec<[f64; 2]>,
    /// Largest modulus (of an orbit: without the trivial multiplier).
    pub largest: f64,
    pub stable: bool,
    /// `|mu - 1|` of an orbit's trivial multiplier.
    pub trivial_error: Option<f64>,
    pub chebyshev: ChebyshevVerdict,
    /// The cross-check by the paper's finite differences (only when asked: `--check`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finite_difference: Option<FiniteDifferenceVerdict>,
}

/// Floquet multipliers of the periodic response of a forced model (forcing
/// frequency parameter `forcing`, Hz) or, with `param`, of the periodic orbit
/// of an autonomous model born at the Hopf point in `param` nearest to its
/// value; by Chebyshev collocation with `nodes` nodes and, with
/// `check = Some(stages)`, also by finite differences with `stages` and twice
/// as many stages (a cross-check by another method, most of the cost: opt-in);
/// `count` multipliers kept.
#[allow(clippy::too_many_arguments)]
pub fn floquet(
    model: &dyn Model,
    p: &[f64],
    forcing: &str,
    param: Option<&str>,
    ignore_constraints: bool,
    nodes: usize,
    check: Option<usize>,
    count: usize,
) -> Result<FloquetSummary, AnalysisError> {
    let info = model.info();
    floquet_sizes(info, nodes, check.unwrap_or(1))?;
    let (response, autonomous) = match (info.param_index(forcing), param) {
        (Some(fi), None) => {
            let f = p[fi];
            if !(f > 0.0 && f.is_finite()) {
                return Err(AnalysisError::Argument(format!("the forcing frequency {forcing} = {f} Hz must be positive")));
            }
            (ihb::converged(model, p, 2.0 * PI * f, 1e-9, 24)?, false)
        }
        (_, Some(name)) => (orbit_on_branch(model, p, name, ignore_constraints, nodes.max(16))?.response, true),
        (None, None) => {
            return Err(AnalysisError::Argument(format!(
                "{} has no forcing parameter `{forcing}`; for a periodic orbit name the parameter of its Hopf point with --param",
                info.full_name()
            )))
        }
    };
    let sys = PeriodicSystem::of(model, p, &response);
    let cheb = sys.multipliers(Discretisation::Chebyshev { nodes })?;
    let verdict = |mu: &Multipliers| {
        if autonomous {
            mu.nontrivial().1.first().map_or(0.0, |z| z.norm())
        } else {
            mu.spectral_radius()
        }
    };
    let rc = verdict(&cheb);
    let finite_difference = match check {
        Some(stages) => {
            let fd1 = sys.multipliers(Discretisation::FiniteDifference { stages })?;
            let fd2 = sys.multipliers(Discretisation::FiniteDifference { stages: 2 * stages })?;
            let (r1, r2) = (verdict(&fd1), verdict(&fd2));
            Some(FiniteDifferenceVerdict {
                stages: [stages, 2 * stages],
                largest: [r1, r2],
                extrapolated: critical::richardson(r1, r2),
                multipliers: pairs(&fd2.values, count),
            })
        }
        None => None,
    };
    Ok(FloquetSummary {
        model: info.name.to_string(),
        variant: info.variant.to_string(),
        kind: if autonomous { "orbit" } else { "forced response" }.to_string(),
        period: response.period(),
        harmonics: response.harmonics,
        amplitude: info.state_map(&response.amplitude),
        mean: info.state_map(&response.mean),
        multipliers: pairs(&cheb.values, count),
        largest: rc,
        stable: rc < 1.0,
        trivial_error: autonomous.then(|| (cheb.nontrivial().0 - 1.0).norm()),
        chebyshev: ChebyshevVerdict { nodes, largest: rc },
        finite_difference,
    })
}

/// The Hopf point in `name` within `[lo, hi]` nearest to the parameter's current value.
fn nearest_hopf(model: &dyn Model, p: &[f64], name: &str, lo: f64, hi: f64) -> Result<HopfPoint, AnalysisError> {
    let t = Tracker::new(model, p, name)?;
    let v = p[t.index];
    let hs = t.crossings(lo, hi, 40)?;
    hs.into_iter()
        .min_by(|a, b| (a.critical - v).abs().total_cmp(&(b.critical - v).abs()))
        .ok_or_else(|| AnalysisError::Argument(format!("no Hopf point in {name} within [{lo}, {hi}]")))
}

/// The default search range around a parameter's value: half to one and a half times it.
fn around(v: f64) -> (f64, f64) {
    if v > 0.0 {
        (0.5 * v, 1.5 * v)
    } else {
        (-1.0, 1.0)
    }
}

/// The periodic orbit of an autonomous model at the current value of `name`,
/// reached along the branch born at the Hopf point nearest to it
/// ([`branch::from_hopf`]) instead of jumping there from the normal form, so
/// that it is found wherever the branch reaches. Fails with the branch's
/// reason where it ends before the value (a constraint of the model fails on
/// the orbit, unless ignored).
pub fn orbit_on_branch(
    model: &dyn Model,
    p: &[f64],
    name: &str,
    ignore_constraints: bool,
    nodes: usize,
) -> Result<OrbitPoint, AnalysisError> {
    let index = model.info().param(name)?;
    let v = p[index];
    let (lo, hi) = around(v);
    let h = nearest_hopf(model, p, name, lo, hi)?;
    if h.direction == Direction::Degenerate {
        return Err(AnalysisError::Argument(format!(
            "the Hopf point in {name} at {} is degenerate (l1 = 0): the normal form predicts no cycle to start from",
            h.critical
        )));
    }
    // the cycle side: straight to the value; otherwise the whole search range
    // (the branch may fold back past the Hopf point)
    let cycle_side = (v > h.critical) == h.above && v != h.critical;
    let range = if cycle_side { (v.min(h.critical), v.max(h.critical)) } else { (lo, hi) };
    let mut opts = branch::Options::new(range);
    opts.ignore_constraints = ignore_constraints;
    // the orbits on the way need no multipliers
    opts.nodes = 0;
    let b = branch::from_hopf(model, &h, &opts, |_| {})?;
    match b.at(model, v, nodes) {
        Some(o) => Ok(o),
        None => {
            let hint = if matches!(b.end, End::Constraint(_)) {
                " (--ignore-constraints continues the mathematical branch)"
            } else {
                ""
            };
            let side = if h.above { "above" } else { "below" };
            Err(AnalysisError::Argument(if cycle_side {
                format!(
                    "the branch of orbits from the Hopf point at {name} = {} ({}, cycles {side}) ends before {name} = {v}: {}{hint}",
                    h.critical,
                    h.direction.name(),
                    b.end.reason(),
                )
            } else {
                format!(
                    "{name} = {v} is on the side of the Hopf point at {} without cycles ({}: they exist {side}), and the branch from it does not come back to {v}: it ends at {name} = {}: {}{hint}",
                    h.critical,
                    h.direction.name(),
                    b.points.last().map_or(h.critical, |o| o.param),
                    b.end.reason(),
                )
            }))
        }
    }
}

// ---------------------------------------------------------------- branches

/// One orbit of a branch (`maglev analyze branch --json`, `points`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchOrbit {
    pub param: f64,
    /// s.
    pub period: f64,
    pub harmonics: usize,
    /// Relative size of the highest two harmonics: the orbit's estimated relative error.
    pub accuracy: f64,
    /// Half peak-to-peak amplitude of every state.
    pub amplitude: StateValues,
    pub mean: StateValues,
    /// Nontrivial Floquet multipliers `[re, im]`, largest modulus first.
    pub multipliers: Vec<[f64; 2]>,
    pub largest: f64,
    /// `|mu - 1|` of the trivial multiplier.
    pub trivial_error: f64,
    pub stable: bool,
    /// Whether the multipliers are trusted (`trivial_error` <= 1e-4); `stable` is false when not.
    pub reliable: bool,
    /// Smallest value of the model's constraints on the orbit (positive: inside its domain).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub margin: Option<f64>,
}

/// A special point of a branch (`special`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSpecial {
    /// "fold", "period-doubling", "torus" or "constraint".
    pub kind: String,
    pub param: f64,
    /// s.
    pub period: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multiplier: Option<[f64; 2]>,
    pub detail: String,
}

/// Why and where a branch ends (`end`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchEnd {
    /// "range", "constraint", "period", "harmonics", "hopf", "singular", "continuation" or "max-points".
    pub reason: String,
    pub message: String,
    /// The parameter of the last orbit.
    pub param: f64,
}

/// The Hopf point a branch starts from (`hopf`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchStart {
    pub critical: f64,
    /// rad/s.
    pub omega: f64,
    /// s.
    pub period: f64,
    /// s.
    pub l1: f64,
    pub direction: String,
}

/// A branch of periodic orbits (`maglev analyze branch --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BranchSummary {
    pub model: String,
    pub variant: String,
    pub param: String,
    pub range: [f64; 2],
    pub hopf: BranchStart,
    pub points: Vec<BranchOrbit>,
    pub special: Vec<BranchSpecial>,
    pub end: BranchEnd,
}

/// The branch of periodic orbits in `name` from the Hopf point nearest to its
/// current value within `range` (default half to one and a half times the
/// value), continued within the range.
pub fn branch(
    model: &dyn Model,
    p: &[f64],
    name: &str,
    range: Option<(f64, f64)>,
    ignore_constraints: bool,
    nodes: usize,
    progress: impl FnMut(usize),
) -> Result<(BranchSummary, Branch), AnalysisError> {
    let info = model.info();
    let index = info.param(name)?;
    let (lo, hi) = range.unwrap_or_else(|| around(p[index]));
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(AnalysisError::Argument(format!("--range LO HI needs LO < HI, both finite (got {lo}, {hi})")));
    }
    bounded("--nodes", nodes, 2, limits::FLOQUET_DIMENSION / info.n_states() - 1)?;
    let h = nearest_hopf(model, p, name, lo, hi)?;
    let mut opts = branch::Options::new((lo, hi));
    opts.ignore_constraints = ignore_constraints;
    opts.nodes = nodes;
    let b = branch::from_hopf(model, &h, &opts, progress)?;
    let points = b
        .points
        .iter()
        .map(|o| BranchOrbit {
            param: o.param,
            period: o.response.period(),
            harmonics: o.response.harmonics,
            accuracy: o.accuracy,
            amplitude: info.state_map(&o.response.amplitude),
            mean: info.state_map(&o.response.mean),
            multipliers: pairs(&o.multipliers, o.multipliers.len()),
            largest: o.largest,
            trivial_error: (o.trivial - 1.0).norm(),
            stable: o.stable,
            reliable: o.reliable,
            margin: o.margin.map(|m| m.0),
        })
        .collect();
    let special = b
        .special
        .iter()
        .map(|s| BranchSpecial {
            kind: s.kind.name().to_string(),
            param: s.param,
            period: s.period,
            multiplier: s.multiplier.map(pair),
            detail: s.detail.clone(),
        })
        .collect();
    let summary = BranchSummary {
        model: info.name.to_string(),
        variant: info.variant.to_string(),
        param: name.to_string(),
        range: [lo, hi],
        hopf: BranchStart {
            critical: h.critical,
            omega: h.omega,
            period: h.period,
            l1: h.l1,
            direction: h.direction.name().to_string(),
        },
        points,
        special,
        end: BranchEnd {
            reason: b.end.key().to_string(),
            message: b.end.reason(),
            param: b.points.last().map_or(h.critical, |o| o.param),
        },
    };
    Ok((summary, b))
}

// ---------------------------------------------------------------- Hopf curves

/// One point of a Hopf curve (`maglev analyze hopf-curve --json`, `points`):
/// the two parameters by name, `omega` (rad/s), `l1` (s, null where the
/// normal form fails) and `others_unstable` (roots with positive real part
/// besides the pair; 0 where the curve bounds the stable region).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfCurvePoint {
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
    pub omega: f64,
    pub l1: Option<f64>,
    pub others_unstable: usize,
}

/// A special point of a Hopf curve (`special`): `kind` "bautin" (l1 changes sign).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfCurveSpecial {
    pub kind: String,
    #[serde(flatten)]
    pub params: BTreeMap<String, f64>,
    pub omega: f64,
}

/// A Hopf curve in two parameters (`maglev analyze hopf-curve --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HopfCurveSummary {
    pub model: String,
    pub variant: String,
    pub params: [String; 2],
    /// The range of the first parameter.
    pub range: [f64; 2],
    pub points: Vec<HopfCurvePoint>,
    pub special: Vec<HopfCurveSpecial>,
    /// Why the curve ends at its first and at its last point.
    pub ends: [String; 2],
}

/// The Hopf curve in `(p1, p2)` through the Hopf point in `p1` (within
/// `range`, default half to one and a half times its value) nearest to its
/// current value.
pub fn hopf_curve(
    model: &dyn Model,
    p: &[f64],
    p1: &str,
    p2: &str,
    range: Option<(f64, f64)>,
) -> Result<HopfCurveSummary, AnalysisError> {
    let info = model.info();
    let (i1, i2) = (info.param(p1)?, info.param(p2)?);
    let (lo, hi) = range.unwrap_or_else(|| around(p[i1]));
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err(AnalysisError::Argument(format!("--range LO HI needs LO < HI, both finite (got {lo}, {hi})")));
    }
    let h = nearest_hopf(model, p, p1, lo, hi)?;
    let c = hopf_curve::from_hopf(model, &h, i2, &hopf_curve::Options::new((lo, hi)))?;
    let named = |a: f64, b: f64| BTreeMap::from([(p1.to_string(), a), (p2.to_string(), b)]);
    Ok(HopfCurveSummary {
        model: info.name.to_string(),
        variant: info.variant.to_string(),
        params: [p1.to_string(), p2.to_string()],
        range: [lo, hi],
        points: c
            .points
            .iter()
            .map(|q| HopfCurvePoint {
                params: named(q.p1, q.p2),
                omega: q.omega,
                l1: q.l1,
                others_unstable: q.others_unstable,
            })
            .collect(),
        special: c
            .bautin
            .iter()
            .map(|b| HopfCurveSpecial { kind: "bautin".into(), params: named(b.p1, b.p2), omega: b.omega })
            .collect(),
        ends: c.ends,
    })
}

// ---------------------------------------------------------------- critical delay

/// The finite-difference check of a critical delay (N and 2N stages).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FiniteDifferenceCritical {
    pub stages: [usize; 2],
    /// s, `None` when not found within 2 % of the Chebyshev value.
    pub critical: [Option<f64>; 2],
    pub extrapolated: Option<f64>,
}

/// The delay at which a response loses stability (`maglev analyze critical-delay --json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CriticalSummary {
    pub model: String,
    pub variant: String,
    pub delay: String,
    /// Search range, s.
    pub range: [f64; 2],
    /// "forced response" or "equilibrium".
    pub kind: String,
    pub method: String,
    /// s; `None` when stability does not change in the range.
    pub critical: Option<f64>,
    /// The largest Floquet multiplier at the critical delay, `[re, im]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub multiplier: Option<[f64; 2]>,
    /// Half peak-to-peak amplitude of the response at the critical delay.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub amplitude: Option<StateValues>,
    /// The equilibrium's Hopf point in the same delay (spectral method), s.
    pub equilibrium_critical: Option<f64>,
    /// rad/s.
    pub equilibrium_omega: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finite_difference: Option<FiniteDifferenceCritical>,
}

/// The smallest delay `delay` in `range` (default 0.1 ms to 0.1 s) at which the
/// forced response (forcing frequency parameter `forcing`) loses stability,
/// by Floquet multipliers with Chebyshev collocation (`nodes`) bracketed on
/// `samples` steps; with `check = Some(n)` also by finite differences with n
/// and 2n stages. For a model without forcing, the equilibrium's Hopf point.
#[allow(clippy::too_many_arguments)]
pub fn critical_delay(
    model: &dyn Model,
    p: &[f64],
    delay: &str,
    range: Option<(f64, f64)>,
    forcing: &str,
    samples: usize,
    nodes: usize,
    check: Option<usize>,
) -> Result<CriticalSummary, AnalysisError> {
    let info = model.info();
    let di = info.delay(delay)?;
    bounded("--samples", samples, 1, limits::CRITICAL_SAMPLES)?;
    floquet_sizes(info, nodes, check.unwrap_or(1))?;
    let (lo, hi) = match range {
        Some((lo, hi)) if lo >= 0.0 && hi > lo => (lo, hi),
        Some(_) => return Err(AnalysisError::Argument("--range LO HI needs 0 <= LO < HI".into())),
        None => (1e-4, 0.1),
    };
    // the equilibrium's Hopf point: none in the range is an answer, a range the
    // sampling cannot resolve is an error
    let eq = match Tracker::new(model, p, delay)?.crossings(lo, hi, samples.max(10)) {
        Ok(v) => v.into_iter().next(),
        Err(e @ HopfError::Unresolved { .. }) => return Err(e.into()),
        Err(_) => None,
    };
    let mut out = CriticalSummary {
        model: info.name.to_string(),
        variant: info.variant.to_string(),
        delay: delay.to_string(),
        range: [lo, hi],
        kind: "equilibrium".to_string(),
        method: "hopf, spectral method".to_string(),
        critical: eq.as_ref().map(|h| h.critical),
        multiplier: None,
        amplitude: None,
        equilibrium_critical: eq.as_ref().map(|h| h.critical),
        equilibrium_omega: eq.as_ref().map(|h| h.omega),
        finite_difference: None,
    };
    let Some(fi) = info.param_index(forcing) else { return Ok(out) };
    let c = critical::critical_delay(model, p, fi, di, lo, hi, samples, 1e-10, Discretisation::Chebyshev { nodes })?;
    out.kind = "forced response".to_string();
    out.method = format!("floquet, chebyshev collocation with {nodes} nodes");
    out.critical = c.as_ref().map(|c| c.delay);
    if let Some(c) = &c {
        out.multiplier = Some(pair(c.multiplier));
        out.amplitude = Some(info.state_map(&c.response.amplitude));
        if let Some(n) = check {
            let (a, b) = (0.98 * c.delay, 1.02 * c.delay);
            let fd = |n| -> Result<Option<f64>, AnalysisError> {
                Ok(critical::critical_delay(
                    model,
                    p,
                    fi,
                    di,
                    a,
                    b,
                    1,
                    1e-10,
                    Discretisation::FiniteDifference { stages: n },
                )?
                .map(|c| c.delay))
            };
            let (f1, f2) = (fd(n)?, fd(2 * n)?);
            out.finite_difference = Some(FiniteDifferenceCritical {
                stages: [n, 2 * n],
                critical: [f1, f2],
                extrapolated: f1.zip(f2).map(|(x, y)| critical::richardson(x, y)),
            });
        }
    }
    Ok(out)
}

// ---------------------------------------------------------------- stability

/// The stability of the equilibrium at one set of parameters, by its
/// rightmost characteristic root ([`region::rightmost`](crate::analysis::region::rightmost),
/// the verdict of every stability chart).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StabilitySummary {
    /// The rightmost characteristic root `[re, im]`, 1/s and rad/s; `None`
    /// where the equilibrium does not exist.
    pub rightmost: Option<[f64; 2]>,
    /// Whether the rightmost root lies in the open left half-plane.
    pub stable: bool,
}

/// The stability of the equilibrium of `model` at parameters `p`.
pub fn stability(model: &dyn Model, p: &[f64]) -> StabilitySummary {
    let r = crate::analysis::region::rightmost(model, p);
    StabilitySummary { rightmost: r.as_ref().map(|r| pair(r.lambda)), stable: r.is_some_and(|r| r.lambda.re < 0.0) }
}

// ---------------------------------------------------------------- model

/// A parameter as a user sees it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterSummary {
    pub name: String,
    /// The paper's symbol.
    pub symbol: String,
    /// SI unit.
    pub unit: String,
    pub description: String,
    /// Default value, in `unit`.
    pub value: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Whether it is a delay of the model.
    pub delay: bool,
}

/// A state, output or input as a user sees it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VariableSummary {
    pub name: String,
    /// SI unit.
    pub unit: String,
    pub description: String,
}

/// A model's description: what `maglev models --json` lists.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSummary {
    pub name: String,
    /// Empty for a model without variants.
    pub variant: String,
    pub description: String,
    pub variant_description: String,
    /// Paper and equation numbers.
    pub source: String,
    /// The model file it was generated from.
    pub file: String,
    pub parameters: Vec<ParameterSummary>,
    pub states: Vec<VariableSummary>,
    pub inputs: Vec<VariableSummary>,
    pub outputs: Vec<VariableSummary>,
}

impl ModelSummary {
    pub fn of(info: &ModelInfo) -> Self {
        let var = |name: &str, unit: &str, description: &str| VariableSummary {
            name: name.into(),
            unit: unit.into(),
            description: description.into(),
        };
        ModelSummary {
            name: info.name.into(),
            variant: info.variant.into(),
            description: info.description.into(),
            variant_description: info.variant_description.into(),
            source: info.source.into(),
            file: info.file.into(),
            parameters: info
                .params
                .iter()
                .map(|p| ParameterSummary {
                    name: p.name.into(),
                    symbol: p.symbol.into(),
                    unit: p.unit.into(),
                    description: p.description.into(),
                    value: p.value,
                    min: p.min,
                    max: p.max,
                    delay: p.is_delay,
                })
                .collect(),
            states: info.states.iter().map(|q| var(q.name, q.unit, q.description)).collect(),
            inputs: info.inputs.iter().map(|q| var(q.name, q.unit, q.description)).collect(),
            outputs: info.outputs.iter().map(|q| var(q.name, q.unit, q.description)).collect(),
        }
    }
}

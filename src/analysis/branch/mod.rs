//! Branches of periodic orbits of autonomous models (ODE or delay) in one
//! parameter, from a Hopf point, far from it.
//!
//! Discretisation: harmonic balance ([`crate::analysis::harmonic`]), every state a
//! Fourier series of `N` harmonics, the frequency `omega` and the parameter
//! `mu` unknown, the phase fixed by a zero sine coefficient of the first
//! harmonic of one state. The curve `(A, omega, mu)` is followed by
//! pseudo-arc-length ([`crate::analysis::continuation`]), through folds of
//! cycles. `N` is raised (by half) whenever the highest two harmonics of an
//! orbit exceed `tail` times its amplitude: for an analytic orbit the
//! coefficients decay geometrically, so the truncation error of a point is
//! about its tail, which is reported with it as the accuracy estimate.
//!
//! Along the branch: Floquet multipliers of every orbit (Chebyshev
//! collocation of the variational equation, [`crate::analysis::floquet`]),
//! with the trivial one's distance from 1 as a check, stability, and the
//! special points where stability changes: a fold of cycles (the parameter
//! turns, a real multiplier through +1), period doubling (-1) and a torus
//! (Neimark-Sacker) bifurcation (a complex pair through the unit circle),
//! located by interpolation between the two orbits around the crossing.
//!
//! The branch ends with a reason ([`End`]): the end of the range, an orbit
//! that leaves the model's physical domain (a constraint of the model file is
//! not positive somewhere on it; with `ignore_constraints` this is recorded
//! and the mathematical branch continued), a period grown past
//! `max_period_ratio` times the Hopf period or growing without bound at a
//! nearly fixed parameter (towards a homoclinic orbit), harmonics beyond
//! `max_harmonics`, a return to the equilibrium (another Hopf point), or a
//! continuation that cannot go on. Never NaN: a non-finite orbit ends it.

//!
//! The rooms: `start` (the first orbit from the Hopf point), `curve` (the
//! orbits' equations and their continuation) and [`events`] (special points,
//! detected and located).

mod curve;
pub mod events;
pub mod resolution;
mod start;
mod switch;

pub use switch::period_doubled;

pub use events::{SpecialKind, SpecialPoint};
pub use resolution::Resolution;

use nalgebra::DVector;

use crate::analysis::floquet::{Discretisation, FloquetError, PeriodicSystem};
use crate::analysis::harmonic::{self, IhbError, Response};
use crate::analysis::hopf::HopfPoint;
use crate::dynamics::model::{Model, C64};

use crate::analysis::harmonic::series::tail;
use crate::dynamics::params::with;
use events::margin;

/// Largest `|mu - 1|` of the trivial multiplier for which an orbit's
/// multipliers (and its stability) are reported as reliable.
pub const TRIVIAL_TOLERANCE: f64 = 1e-4;

/// Settings of a branch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The parameter's range; the branch ends where it leaves it.
    pub range: (f64, f64),
    /// Harmonics at the start.
    pub harmonics: usize,
    /// The branch ends when an orbit needs more.
    pub max_harmonics: usize,
    /// Largest size of the highest two harmonics relative to the amplitude.
    pub tail: f64,
    /// Continuation steps in scaled arc length: first and largest.
    pub step: f64,
    pub max_step: f64,
    /// Orbits at most.
    pub max_points: usize,
    /// Chebyshev nodes the Floquet collocation (delay models) starts from;
    /// 0: no multipliers along the branch (when only its end is wanted).
    pub nodes: usize,
    /// The nodes are raised by half, up to this many, until the reported
    /// multipliers change by at most `tolerance` from one count to the next
    /// at the branch's witnesses ([`resolution`]); not above `nodes`: fixed.
    pub max_nodes: usize,
    /// Absolute.
    pub tolerance: f64,
    /// Continue past orbits that violate a constraint of the model.
    pub ignore_constraints: bool,
    /// The branch ends when the period exceeds this multiple of the Hopf period.
    pub max_period_ratio: f64,
}

impl Options {
    /// Defaults for a range.
    pub fn new(range: (f64, f64)) -> Self {
        Options {
            range,
            harmonics: 6,
            max_harmonics: 160,
            tail: 1e-11,
            step: 0.02,
            max_step: 0.2,
            max_points: 400,
            nodes: 24,
            max_nodes: 64,
            tolerance: 1e-9,
            ignore_constraints: false,
            max_period_ratio: 50.0,
        }
    }
}

/// Errors that prevent a branch from starting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BranchError {
    #[error("the Hopf point at {param} = {value} is degenerate (l1 = 0): no branch of small orbits to start from")]
    Degenerate { param: String, value: f64 },
    #[error("the range [{0}, {1}] is empty or not finite")]
    Range(f64, f64),
    #[error("the Hopf point at {param} = {value} lies outside the range [{lo}, {hi}]")]
    Outside { param: String, value: f64, lo: f64, hi: f64 },
    #[error("the first orbit next to the Hopf point was not found: {0}")]
    Start(IhbError),
    #[error("Floquet multipliers: {0}")]
    Floquet(#[from] FloquetError),
    #[error("the branch from the Hopf point has no period doubling to switch at (it ends at {param} = {end}: {why})")]
    NoPeriodDoubling { param: String, end: f64, why: String },
    #[error("no switch to the period-doubled branch: {0}")]
    Switch(String),
}

/// One orbit of the branch.
#[derive(Clone, Debug)]
pub struct OrbitPoint {
    /// The parameter's value.
    pub param: f64,
    pub response: Response,
    /// Floquet multipliers, largest modulus first, the trivial one removed.
    pub multipliers: Vec<C64>,
    /// The trivial multiplier (ideally 1).
    pub trivial: C64,
    /// Largest modulus of the nontrivial multipliers.
    pub largest: f64,
    /// All nontrivial multipliers inside the unit circle (false when not `reliable`).
    pub stable: bool,
    /// The multipliers can be trusted: the trivial one is within
    /// [`TRIVIAL_TOLERANCE`] of 1. Far outside a model's domain (a gap through
    /// zero) the variational equation is nearly singular and they cannot.
    pub reliable: bool,
    /// Size of the highest two harmonics relative to the amplitude: the
    /// estimated relative truncation error of the orbit.
    pub accuracy: f64,
    /// Smallest value of the model's constraints on the orbit (positive:
    /// inside the domain) and the index of that constraint.
    pub margin: Option<(f64, usize)>,
}

/// Why the branch ends.
#[derive(Clone, Debug, PartialEq)]
pub enum End {
    /// The parameter reached the end of the range.
    Range,
    /// The orbit left the model's domain (constraints not ignored).
    Constraint(String),
    /// The period grew past the limit (as towards a homoclinic orbit).
    Period(f64),
    /// The period grows without bound at a nearly fixed parameter, as it
    /// does towards a homoclinic orbit (the parameter, the last period).
    Homoclinic(f64, f64),
    /// The orbit needs more harmonics than allowed.
    Harmonics(usize),
    /// The amplitude returned to zero: another Hopf point.
    Hopf,
    /// The odd harmonics of a period-doubled branch vanished: it rejoins the
    /// branch of half its period (at another period doubling).
    Rejoined,
    /// The continuation could not go on.
    Continuation(String),
    /// The model is not finite on the orbit (a singularity, e.g. a closed gap).
    Singular(String),
    /// As many orbits as allowed.
    MaxPoints,
}

impl End {
    /// A short key (`range`, `constraint`, `period`, `homoclinic`, `harmonics`, `hopf`, `rejoined`, `continuation`,
    /// `singular`, `max-points`).
    pub fn key(&self) -> &'static str {
        match self {
            End::Range => "range",
            End::Constraint(_) => "constraint",
            End::Period(_) => "period",
            End::Homoclinic(..) => "homoclinic",
            End::Harmonics(_) => "harmonics",
            End::Hopf => "hopf",
            End::Rejoined => "rejoined",
            End::Continuation(_) => "continuation",
            End::Singular(_) => "singular",
            End::MaxPoints => "max-points",
        }
    }

    /// The reason in words.
    pub fn reason(&self) -> String {
        match self {
            End::Range => "the end of the range".into(),
            End::Constraint(m) => format!("the orbit leaves the model's domain: {m}"),
            End::Period(t) => format!("the period grew to {t:.6e} s (towards a homoclinic orbit?)"),
            End::Homoclinic(_, t) => format!(
                "the period grows without bound (to {t:.6} s, rising at each of the last {} orbits while the parameter moved by less than {:.0e} of the range): towards a homoclinic orbit",
                HOMOCLINIC_WINDOW, HOMOCLINIC_SPAN
            ),
            End::Harmonics(n) => format!("the orbit needs more than {n} harmonics"),
            End::Hopf => "the amplitude returned to zero (another Hopf point)".into(),
            End::Rejoined => {
                "the odd harmonics vanished: the branch rejoins the one of half its period (another period doubling)"
                    .into()
            }
            End::Continuation(m) => format!("the continuation cannot go on: {m}"),
            End::Singular(m) => m.clone(),
            End::MaxPoints => "the largest number of orbits was reached".into(),
        }
    }
}

/// Orbits in the window of [`End::Homoclinic`]'s test.
pub const HOMOCLINIC_WINDOW: usize = 5;

/// The growth of the period over the window at which the branch ends there.
pub const HOMOCLINIC_GROWTH: f64 = 1.05;

/// The most the parameter may move over the window, relative to the range.
pub const HOMOCLINIC_SPAN: f64 = 1e-4;

/// The least period, in Hopf periods, at which the test applies.
pub const HOMOCLINIC_PERIODS: f64 = 2.0;

/// Whether the orbits `(param, period)` (oldest first) end in a period
/// growing without bound at a nearly fixed parameter: over the last
/// [`HOMOCLINIC_WINDOW`] the period rises at every orbit and by at least
/// [`HOMOCLINIC_GROWTH`] in all, to [`HOMOCLINIC_PERIODS`] Hopf periods or
/// more, while the parameter stays within [`HOMOCLINIC_SPAN`] of the range
/// `width`. Near a homoclinic orbit to a saddle with unstable eigenvalue
/// `lambda_u` the period grows as `-ln|mu - mu_h| / lambda_u` (Kuznetsov,
/// *Elements of Applied Bifurcation Theory*, sec. 6.2): each further period
/// costs an exponentially smaller step in the parameter. At a fold of
/// cycles the parameter turns quadratically in the arc length, so over a
/// window of ordinary steps it moves by far more than the span. Nor does
/// the parameter turn within the window, and its steps shrink at every
/// orbit (it converges): near a cusp of cycles the two folds of a branch lie
/// so close that the parameter spans less than that between them, with the
/// period rising, and a test without these ended aero_lift's branch at
/// t_d = 36.8 ms between its two folds, 0.38 ms of the period short of the
/// second one and of the window of stable orbits beyond it (where the
/// period then does grow without bound, each step smaller).
pub fn unbounded_period(recent: &[(f64, f64)], width: f64, hopf_period: f64) -> bool {
    if recent.len() < HOMOCLINIC_WINDOW {
        return false;
    }
    let w = &recent[recent.len() - HOMOCLINIC_WINDOW..];
    let rising = w.windows(2).all(|p| p[1].1 > p[0].1);
    let (lo, hi) = w.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let steps: Vec<f64> = w.windows(2).map(|p| p[1].0 - p[0].0).collect();
    let one_way = steps.iter().all(|d| *d >= 0.0) || steps.iter().all(|d| *d <= 0.0);
    let shrinking = steps.windows(2).all(|d| d[1].abs() <= d[0].abs());
    let last = w[w.len() - 1].1;
    rising
        && one_way
        && shrinking
        && last >= HOMOCLINIC_GROWTH * w[0].1
        && last >= HOMOCLINIC_PERIODS * hopf_period
        && hi - lo <= HOMOCLINIC_SPAN * width
}

/// A branch of periodic orbits from a Hopf point.
#[derive(Clone, Debug)]
pub struct Branch {
    pub hopf: HopfPoint,
    /// The state whose first-harmonic sine coefficient is zero (the phase condition).
    pub phase_state: usize,
    pub points: Vec<OrbitPoint>,
    pub special: Vec<SpecialPoint>,
    pub end: End,
    /// For a branch switched onto at a period doubling of another, that point.
    pub switched: Option<SpecialPoint>,
    /// The collocation nodes of the multipliers and their estimated error.
    pub resolution: Resolution,
}

/// The family of orbits being continued: the model, its parameters, the
/// continuation parameter and the phase state.
struct Family<'a> {
    model: &'a dyn Model,
    p: &'a [f64],
    index: usize,
    state: usize,
}

/// A raw orbit of the continuation before its Floquet multipliers.
#[derive(Clone)]
struct Raw {
    mu: f64,
    a: Vec<DVector<f64>>,
    omega: f64,
    n: usize,
    /// The response and its constraint margin, when the continuation's
    /// checks have made them already.
    seen: Option<(Response, Option<(f64, usize)>)>,
}

/// The branch of periodic orbits born at the Hopf point `hopf` (its
/// parameter `hopf.param_index`, the other parameters `hopf.params`),
/// continued within `opts.range`. `progress` sees the number of orbits found.
pub fn from_hopf(
    model: &dyn Model,
    hopf: &HopfPoint,
    opts: &Options,
    mut progress: impl FnMut(usize),
) -> Result<Branch, BranchError> {
    let (lo, hi) = (opts.range.0.min(opts.range.1), opts.range.0.max(opts.range.1));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(BranchError::Range(opts.range.0, opts.range.1));
    }
    let index = hopf.param_index;
    if hopf.direction == crate::analysis::hopf::Direction::Degenerate {
        return Err(BranchError::Degenerate { param: hopf.param.clone(), value: hopf.critical });
    }
    if hopf.critical < lo || hopf.critical > hi {
        return Err(BranchError::Outside { param: hopf.param.clone(), value: hopf.critical, lo, hi });
    }
    let start = start::first_orbit(model, hopf, opts, hi - lo)?;
    let state = start::phase_state(hopf);
    let (raws, end) = curve::follow(model, hopf, state, opts, (lo, hi), start, &mut progress);
    let p = &hopf.params;
    let (mut points, end, resolution) = resolution::resolved(model, hopf, &raws, opts, end)?;
    let mut end = end.unwrap_or(End::MaxPoints);
    let mut special = events::special_points(model, &mut points, opts.ignore_constraints, &mut end);
    let fam = Family { model, p, index, state };
    events::locate(&fam, &raws, &mut special, resolution.nodes, &mut end);
    Ok(Branch { hopf: hopf.clone(), phase_state: state, points, special, end, switched: None, resolution })
}

/// The multipliers and constraint margins of every orbit (on every core);
/// a Jacobian that is not finite on an orbit ends the branch there.
fn analysed(
    model: &dyn Model,
    hopf: &HopfPoint,
    raws: &[Raw],
    nodes: usize,
    mut end: Option<End>,
) -> Result<(Vec<OrbitPoint>, Option<End>), BranchError> {
    let (p, index) = (&hopf.params, hopf.param_index);
    // multipliers and constraints of every orbit, on every core
    let analysed = analyse_all(model, p, index, raws, nodes);
    let mut points = Vec::with_capacity(raws.len());
    for (raw, result) in raws.iter().zip(analysed) {
        match result {
            Ok(pt) => points.push(pt),
            // the variational equation is not finite on the orbit: a singularity of the model
            Err(FloquetError::NonFinite(t)) if !points.is_empty() => {
                end = Some(End::Singular(format!(
                    "the model's Jacobian is not finite on the orbit at {} = {} (t = {t:.6} s of the period)",
                    hopf.param, raw.mu
                )));
                break;
            }
            Err(e) => return Err(e.into()),
        }
    }
    Ok((points, end))
}

impl Branch {
    /// The orbit at `value` of the parameter, corrected from the branch's
    /// orbit nearest to it (Newton at the fixed value), with its multipliers.
    /// None when no orbit of the branch lies within one step of `value` on
    /// both sides, or Newton fails.
    pub fn at(&self, model: &dyn Model, value: f64, nodes: usize) -> Option<OrbitPoint> {
        let (below, above) =
            (self.points.iter().any(|q| q.param <= value), self.points.iter().any(|q| q.param >= value));
        if !(below && above) {
            return None;
        }
        let near = self.points.iter().min_by(|a, b| (a.param - value).abs().total_cmp(&(b.param - value).abs()))?;
        let r = &near.response;
        let raw = Raw {
            mu: near.param,
            a: r.coefficients.iter().map(|c| DVector::from_column_slice(c)).collect(),
            omega: r.omega,
            n: r.harmonics,
            seen: None,
        };
        let p = &self.hopf.params;
        let fam = Family { model, p, index: self.hopf.param_index, state: self.phase_state };
        let at = fam.at_param(&raw, value)?;
        analyse_all(model, p, self.hopf.param_index, &[at], nodes).pop()?.ok()
    }
}

/// Floquet multipliers (Chebyshev collocation, `nodes`) and constraint
/// margins of every orbit, in parallel over the available cores.
fn analyse_all(
    model: &dyn Model,
    p: &[f64],
    index: usize,
    raws: &[Raw],
    nodes: usize,
) -> Vec<Result<OrbitPoint, FloquetError>> {
    let one = |raw: &Raw| -> Result<OrbitPoint, FloquetError> {
        let q = with(p, index, raw.mu);
        let (response, margin) = match &raw.seen {
            Some((r, g)) => (r.clone(), *g),
            None => {
                let r = harmonic::finish(model, raw.omega, raw.n, raw.a.clone());
                let g = margin(model, &q, &r);
                (r, g)
            }
        };
        let (trivial, rest) = if nodes == 0 {
            (C64::new(f64::NAN, 0.0), Vec::new())
        } else {
            PeriodicSystem::of(model, &q, &response).multipliers(Discretisation::Chebyshev { nodes })?.nontrivial()
        };
        let largest = rest.first().map_or(0.0, |z| z.norm());
        Ok(OrbitPoint {
            param: raw.mu,
            accuracy: tail(&response),
            margin,
            response,
            multipliers: rest,
            trivial,
            largest,
            stable: nodes > 0 && largest < 1.0 && (trivial - 1.0).norm() <= TRIVIAL_TOLERANCE,
            reliable: nodes > 0 && (trivial - 1.0).norm() <= TRIVIAL_TOLERANCE,
        })
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(raws.len());
    if threads <= 1 {
        return raws.iter().map(one).collect();
    }
    let chunk = raws.len().div_ceil(threads);
    std::thread::scope(|s| {
        let handles: Vec<_> =
            raws.chunks(chunk).map(|c| s.spawn(move || c.iter().map(one).collect::<Vec<_>>())).collect();
        // a worker's panic is the caller's: results stay aligned with `raws`
        handles.into_iter().flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))).collect()
    })
}

#[cfg(test)]
mod tests {
    use super::unbounded_period;
    use crate::analysis::harmonic::series::pad_to;
    use nalgebra::DVector;

    #[test]
    fn padding_keeps_the_harmonics() {
        // [a0, a1, a2, b1, b2] -> [a0, a1, a2, 0, b1, b2, 0]
        let a = vec![DVector::from_vec(vec![1.0, 2.0, 3.0, 4.0, 5.0])];
        let p = pad_to(&a, 2, 3);
        assert_eq!(p[0].as_slice(), &[1.0, 2.0, 3.0, 0.0, 4.0, 5.0, 0.0]);
        let back = pad_to(&p, 3, 2);
        assert_eq!(back[0].as_slice(), a[0].as_slice());
    }

    /// Towards a homoclinic orbit `|mu - mu_h| = exp(-lambda T)` (Kuznetsov,
    /// sec. 6.2): the period rises while the parameter converges, each step
    /// smaller; the test fires. Through a fold at the same tiny scale (the
    /// parameter turning within the window), or with steps that grow (just
    /// past a fold), it does not.
    #[test]
    fn unbounded_period_needs_a_parameter_that_converges() {
        let (mu_h, lambda, width, hopf) = (1.0, 2.0, 1.0, 1.0);
        let towards = |ts: &[f64]| -> Vec<(f64, f64)> { ts.iter().map(|&t| (mu_h + (-lambda * t).exp(), t)).collect() };
        let ts = [6.0, 6.4, 6.8, 7.2, 7.6];
        assert!(unbounded_period(&towards(&ts), width, hopf));
        // the same from below
        let below: Vec<(f64, f64)> = towards(&ts).into_iter().map(|(m, t)| (2.0 * mu_h - m, t)).collect();
        assert!(unbounded_period(&below, width, hopf));
        // a fold inside the window: the parameter turns
        let mut turned = towards(&ts);
        turned[4].0 = turned[3].0 + 0.5 * (turned[3].0 - turned[2].0).abs();
        assert!(!unbounded_period(&turned, width, hopf));
        // steps that grow, as just past a fold
        let grown: Vec<(f64, f64)> = ts.iter().enumerate().map(|(k, &t)| (mu_h + 1e-6 * (k * k) as f64, t)).collect();
        assert!(!unbounded_period(&grown, width, hopf));
        // and the old conditions still hold: a period that does not rise
        let flat: Vec<(f64, f64)> = towards(&ts).into_iter().map(|(m, _)| (m, 6.0)).collect();
        assert!(!unbounded_period(&flat, width, hopf));
    }
}

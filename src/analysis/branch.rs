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
//! `max_period_ratio` times the Hopf period, harmonics beyond
//! `max_harmonics`, a return to the equilibrium (another Hopf point), or a
//! continuation that cannot go on. Never NaN: a non-finite orbit ends it.

use nalgebra::{DMatrix, DVector};

use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as StepOptions};
use crate::analysis::floquet::{Discretisation, FloquetError, PeriodicSystem};
use crate::analysis::harmonic::{self, Balance, Extra, IhbError, Response};
use crate::analysis::hopf::HopfPoint;
use crate::dynamics::model::{Model, C64};
use crate::dynamics::params::with;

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
    /// Chebyshev nodes of the Floquet collocation (delay models); 0: no
    /// multipliers along the branch (when only its end is wanted).
    pub nodes: usize,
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

/// What happens at a special point (serialised by its [`name`](SpecialKind::name)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpecialKind {
    /// Fold (saddle-node) of cycles: the parameter turns, a real multiplier passes +1.
    Fold,
    /// A real multiplier passes -1.
    PeriodDoubling,
    /// A complex pair passes the unit circle (Neimark-Sacker).
    Torus,
    /// A constraint of the model first fails on the orbit.
    Constraint,
}

impl std::fmt::Display for SpecialKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl SpecialKind {
    pub fn name(self) -> &'static str {
        match self {
            SpecialKind::Fold => "fold",
            SpecialKind::PeriodDoubling => "period-doubling",
            SpecialKind::Torus => "torus",
            SpecialKind::Constraint => "constraint",
        }
    }
}

/// A special point, located between orbits `after` and `after + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct SpecialPoint {
    pub kind: SpecialKind,
    pub param: f64,
    /// s.
    pub period: f64,
    pub after: usize,
    /// The crossing multiplier (interpolated), for the multiplier kinds.
    pub multiplier: Option<C64>,
    pub detail: String,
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
    /// The orbit needs more harmonics than allowed.
    Harmonics(usize),
    /// The amplitude returned to zero: another Hopf point.
    Hopf,
    /// The continuation could not go on.
    Continuation(String),
    /// The model is not finite on the orbit (a singularity, e.g. a closed gap).
    Singular(String),
    /// As many orbits as allowed.
    MaxPoints,
}

impl End {
    /// A short key (`range`, `constraint`, `period`, `harmonics`, `hopf`, `continuation`, `max-points`).
    pub fn key(&self) -> &'static str {
        match self {
            End::Range => "range",
            End::Constraint(_) => "constraint",
            End::Period(_) => "period",
            End::Harmonics(_) => "harmonics",
            End::Hopf => "hopf",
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
            End::Harmonics(n) => format!("the orbit needs more than {n} harmonics"),
            End::Hopf => "the amplitude returned to zero (another Hopf point)".into(),
            End::Continuation(m) => format!("the continuation cannot go on: {m}"),
            End::Singular(m) => m.clone(),
            End::MaxPoints => "the largest number of orbits was reached".into(),
        }
    }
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
}

/// The orbit curve `F(A, omega, mu) = 0`: the harmonic balance and the phase
/// condition `b_1(state) = 0`, in `y = (A, omega, mu)`.
struct OrbitCurve<'a, 'm> {
    bal: Balance<'m>,
    p: &'a [f64],
    index: usize,
    state: usize,
    /// Scale of mu (the range).
    mu_scale: f64,
}

impl OrbitCurve<'_, '_> {
    fn unknowns(&self) -> usize {
        self.bal.model.info().n_states() * self.bal.nb()
    }

    fn pack(&self, a: &[DVector<f64>], omega: f64, mu: f64) -> DVector<f64> {
        let m = self.unknowns();
        let mut y = DVector::<f64>::zeros(m + 2);
        y.rows_mut(0, m).copy_from(&harmonic::flat(a));
        y[m] = omega;
        y[m + 1] = mu;
        y
    }

    fn unpack(&self, y: &DVector<f64>) -> (Vec<DVector<f64>>, f64, f64) {
        let m = self.unknowns();
        let nb = self.bal.nb();
        (harmonic::unflat(&y.rows(0, m).into_owned(), m / nb, nb), y[m], y[m + 1])
    }

    fn phase_index(&self) -> usize {
        self.state * self.bal.nb() + self.bal.n + 1
    }
}

impl Curve for OrbitCurve<'_, '_> {
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
        let (a, omega, mu) = self.unpack(y);
        if !(omega > 0.0) || !mu.is_finite() || y.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let q = with(self.p, self.index, mu);
        let e = self.bal.eval(&q, omega, &a, true);
        if e.r.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let m = self.unknowns();
        let mut residual = DVector::<f64>::zeros(m + 1);
        residual.rows_mut(0, m).copy_from(&e.r);
        residual[m] = y[self.phase_index()];
        let mut j = DMatrix::<f64>::zeros(m + 1, m + 2);
        j.view_mut((0, 0), (m, m)).copy_from(&e.jac);
        let hw = 1e-6 * omega.abs().max(1.0);
        j.set_column(m, &extend(harmonic::column(&self.bal, &q, omega, &a, Extra::Omega { forcing: None }, hw)));
        let hm = 1e-6 * mu.abs().max(1e-6 * self.mu_scale).max(1e-12);
        j.set_column(m + 1, &extend(harmonic::column(&self.bal, &q, omega, &a, Extra::Param(self.index), hm)));
        j[(m, self.phase_index())] = 1.0;
        Some(Evaluation { residual, jacobian: j, tolerance: 1e-11 * e.scale.max(1e-300) })
    }

    /// Each state's coefficients by their current size, omega by itself, mu by the range.
    fn scales(&self, y: &DVector<f64>) -> DVector<f64> {
        let (a, omega, _) = self.unpack(y);
        let mut sc = DVector::<f64>::zeros(y.len());
        harmonic::coefficient_scales(&a, &mut sc);
        let m = self.unknowns();
        sc[m] = omega.abs().max(1e-300);
        sc[m + 1] = self.mu_scale;
        sc
    }
}

/// A residual column with a zero for the phase row.
fn extend(c: DVector<f64>) -> DVector<f64> {
    let mut v = DVector::<f64>::zeros(c.len() + 1);
    v.rows_mut(0, c.len()).copy_from(&c);
    v
}

/// Relative size of the highest two harmonics of a response.
fn tail(r: &Response) -> f64 {
    let n = r.harmonics;
    let mut worst: f64 = 0.0;
    for (c, amp) in r.coefficients.iter().zip(&r.amplitude) {
        let top = (n.saturating_sub(1).max(1)..=n).map(|k| c[k].hypot(c[n + k])).fold(0.0, f64::max);
        worst = worst.max(top / amp.max(1e-300));
    }
    worst
}

/// Coefficients of `a` (with `from` harmonics) padded to `to` harmonics.
fn pad_to(a: &[DVector<f64>], from: usize, to: usize) -> Vec<DVector<f64>> {
    a.iter()
        .map(|c| {
            let mut g = DVector::<f64>::zeros(2 * to + 1);
            let m = from.min(to);
            g.rows_mut(0, m + 1).copy_from(&c.rows(0, m + 1));
            g.rows_mut(to + 1, m).copy_from(&c.rows(from + 1, m));
            g
        })
        .collect()
}

/// The smallest constraint value on the orbit and its index (None without constraints).
fn margin(model: &dyn Model, p: &[f64], r: &Response) -> Option<(f64, usize)> {
    let info = model.info();
    let nc = info.constraints.len();
    if nc == 0 {
        return None;
    }
    let pd = model.pd(p);
    let u = info.default_inputs();
    let taus: Vec<f64> = info.delays.iter().map(|&i| p[i]).collect();
    let samples = (16 * r.harmonics).max(256);
    let period = r.period();
    let mut out = vec![0.0; nc];
    let mut best = (f64::INFINITY, 0);
    for j in 0..samples {
        let t = period * j as f64 / samples as f64;
        let x = r.at(t);
        let xd: Vec<f64> = taus.iter().flat_map(|&tau| r.at(t - tau)).collect();
        model.constraints(t, &x, &xd, &u, &pd, &mut out);
        for (k, &v) in out.iter().enumerate() {
            let v = if v.is_nan() { f64::NEG_INFINITY } else { v };
            if v < best.0 {
                best = (v, k);
            }
        }
    }
    Some(best)
}

/// The smallest constraint value at a constant state `x` (an equilibrium).
fn margin_at(model: &dyn Model, p: &[f64], x: &[f64]) -> Option<(f64, usize)> {
    let info = model.info();
    if info.constraints.is_empty() {
        return None;
    }
    let xd: Vec<f64> = info.delays.iter().flat_map(|_| x.iter().copied()).collect();
    let mut out = vec![0.0; info.constraints.len()];
    model.constraints(0.0, x, &xd, &info.default_inputs(), &model.pd(p), &mut out);
    out.iter().copied().enumerate().map(|(k, v)| (v, k)).min_by(|a, b| a.0.total_cmp(&b.0))
}

/// The state whose first harmonic fixes the phase: the largest `|q_i|` relative to its amplitude law.
fn phase_state(h: &HopfPoint) -> usize {
    let ratio = |k: usize| h.q[k].norm() / h.amplitude[k].max(1e-300);
    (0..h.q.len()).max_by(|&a, &b| ratio(a).total_cmp(&ratio(b))).unwrap_or(0)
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
    let p = hopf.params.clone();
    let state = phase_state(hopf);
    let width = hi - lo;
    // the first orbit: a small amplitude from the normal form, solved with the
    // amplitude pinned and the parameter free
    let mut n = opts.harmonics.max(2);
    let solve_first = |n: usize, d: f64| -> Result<Raw, BranchError> {
        let bal = Balance::new(model, n);
        let nb = bal.nb();
        let amp = hopf.amplitude[state] * d.sqrt();
        let a: Vec<DVector<f64>> = harmonic::hopf_guess(hopf, state, amp, n)
            .coefficients
            .iter()
            .map(|c| DVector::from_column_slice(c))
            .collect();
        let mu = hopf.critical + if hopf.above { d } else { -d };
        let (a, omega, q) = harmonic::solve_free(
            &bal,
            &with(&p, index, mu),
            a,
            hopf.omega,
            &[state * nb + 1, state * nb + n + 1],
            Some(index),
        )
        .map_err(BranchError::Start)?;
        Ok(Raw { mu: q[index], a, omega, n, seen: None })
    };
    // a parameter offset of 1e-4 of the range, made smaller while the first
    // orbit moves a constraint of the model by more than a tenth of its value
    // at the equilibrium (a nearly degenerate Hopf point has large orbits
    // close to it)
    let at_rest = margin_at(model, &hopf.params, &hopf.equilibrium);
    let mut d = 1e-4 * width;
    let mut first = solve_first(n, d)?;
    for _ in 0..6 {
        let moved = match (
            at_rest,
            margin(model, &with(&p, index, first.mu), &harmonic::finish(model, first.omega, n, first.a.clone())),
        ) {
            (Some((g0, _)), Some((g, _))) => g < 0.9 * g0,
            _ => false,
        };
        if !moved {
            break;
        }
        d /= 100.0;
        first = solve_first(n, d)?;
    }
    while tail(&harmonic::finish(model, first.omega, n, first.a.clone())) > opts.tail && n < opts.max_harmonics {
        n = (n + n / 2).min(opts.max_harmonics);
        first = solve_first(n, d)?;
    }
    let amp0 = hopf.amplitude[state] * d.sqrt();
    let mut raws: Vec<Raw> = vec![first];
    let mut end: Option<End> = None;
    // the direction of growing amplitude, then the last secant
    let mut orientation: Option<DVector<f64>> = None;
    let mut step = opts.step;
    while end.is_none() {
        let bal = Balance::new(model, n);
        let curve = OrbitCurve { bal, p: &p, index, state, mu_scale: width };
        let last = raws.last().expect("the first orbit");
        let start = curve.pack(&pad_to(&last.a, last.n, n), last.omega, last.mu);
        let towards = match &orientation {
            Some(o) => o.clone(),
            None => {
                let mut t = DVector::<f64>::zeros(start.len());
                t[state * curve.bal.nb() + 1] = 1.0;
                t
            }
        };
        let mut more_harmonics = false;
        let mut stop: Option<End> = None;
        let found_before = raws.len();
        let copts = StepOptions {
            step,
            max_step: opts.max_step,
            max_points: opts.max_points.saturating_sub(raws.len()) + 1,
            ..StepOptions::default()
        };
        // the response and margin of every new point, made once for the checks and kept
        let mut seen: Vec<(Response, Option<(f64, usize)>)> = Vec::new();
        let (points, failed) = continuation::follow_partial(&curve, start, &towards, copts, |y| {
            let (a, omega, mu) = curve.unpack(y);
            let r = harmonic::finish(model, omega, n, a);
            let g = margin(model, &with(&p, index, mu), &r);
            let flow = if tail(&r) > opts.tail {
                more_harmonics = true;
                Flow::Stop
            } else if mu < lo || mu > hi {
                stop = Some(End::Range);
                Flow::Stop
            } else if r.period() > opts.max_period_ratio * hopf.period {
                stop = Some(End::Period(r.period()));
                Flow::Stop
            } else if r.amplitude[state] < 0.1 * amp0 {
                stop = Some(End::Hopf);
                Flow::Stop
            } else if !opts.ignore_constraints && g.is_some_and(|(g, _)| g <= 0.0) {
                // outside the domain: this orbit is kept as evidence, the branch ends
                stop = Some(End::Constraint(String::new()));
                Flow::Stop
            } else {
                progress(found_before + 1);
                Flow::Continue
            };
            seen.push((r, g));
            flow
        });
        let dim = points.first().map_or(0, |y| y.len());
        // the new points (the first is the start, already kept)
        for (y, made) in points.iter().skip(1).zip(seen) {
            let (a, omega, mu) = curve.unpack(y);
            raws.push(Raw { mu, a, omega, n, seen: Some(made) });
        }
        if points.len() >= 2 {
            orientation = Some(&points[points.len() - 1] - &points[points.len() - 2]);
        }
        if more_harmonics {
            // re-solve the last orbit at its parameter with more harmonics
            raws.pop();
            let n_new = (n + n / 2).max(n + 2);
            if n_new > opts.max_harmonics {
                end = Some(End::Harmonics(opts.max_harmonics));
                break;
            }
            // the secant at the old resolution, padded
            if let Some(o) = &orientation {
                let m_old = dim - 2;
                let ns = model.info().n_states();
                let a_o = harmonic::unflat(&o.rows(0, m_old).into_owned(), ns, 2 * n + 1);
                let mut y = DVector::<f64>::zeros(ns * (2 * n_new + 1) + 2);
                y.rows_mut(0, ns * (2 * n_new + 1)).copy_from(&harmonic::flat(&pad_to(&a_o, n, n_new)));
                let len = y.len();
                y[len - 2] = o[m_old];
                y[len - 1] = o[m_old + 1];
                orientation = Some(y);
            }
            n = n_new;
            step = (step / 2.0).max(1e-4);
            continue;
        }
        if let Some(s) = stop {
            end = Some(s);
        } else if let Some(e) = failed {
            end = Some(End::Continuation(e.to_string()));
        } else if raws.len() >= opts.max_points {
            end = Some(End::MaxPoints);
        } else if points.len() <= 1 {
            end = Some(End::Continuation("no step could be taken".into()));
        }
    }
    let fam = Family { model, p: &p, index, state };
    // the point past the end of the range is moved onto it
    if end == Some(End::Range) {
        if let Some(last) = raws.pop() {
            let target = if last.mu > hi { hi } else { lo };
            match fam.at_param(&last, target) {
                Some(r) => raws.push(r),
                None => raws.push(last),
            }
        }
    }
    // multipliers and constraints of every orbit, on every core
    let analysed = analyse_all(model, &p, index, &raws, opts.nodes);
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
    let mut end = end.unwrap_or(End::MaxPoints);
    let mut special = special_points(model, &mut points, opts.ignore_constraints, &mut end);
    // where a constraint first fails, to the accuracy of the orbits
    for sp in special.iter_mut().filter(|s| s.kind == SpecialKind::Constraint) {
        if let (Some(a), Some(b)) = (raws.get(sp.after), raws.get(sp.after + 1)) {
            if let Some((mu, period)) = fam.constraint_crossing(a, b) {
                sp.param = mu;
                sp.period = period;
            }
        }
    }
    // period doubling and tori: where the leading multiplier reaches the unit circle
    if opts.nodes > 0 {
        for sp in special.iter_mut().filter(|s| s.multiplier.is_some()) {
            if let (Some(a), Some(b)) = (raws.get(sp.after), raws.get(sp.after + 1)) {
                if let Some((mu, period, z)) = fam.multiplier_crossing(opts.nodes, [a, b]) {
                    sp.param = mu;
                    sp.period = period;
                    sp.multiplier = Some(z);
                }
            }
        }
    }
    // folds: the extremum of the parameter against the amplitude
    for sp in special.iter_mut().filter(|s| s.kind == SpecialKind::Fold && s.multiplier.is_none()) {
        if let (Some(a), Some(b), Some(c)) =
            (sp.after.checked_sub(1).and_then(|k| raws.get(k)), raws.get(sp.after), raws.get(sp.after + 1))
        {
            if let Some((mu, period)) = fam.fold_point([a, b, c]) {
                sp.param = mu;
                sp.period = period;
            }
        }
    }
    if let End::Constraint(why) = &mut end {
        if let Some(sp) = special.iter().find(|s| s.kind == SpecialKind::Constraint) {
            *why = format!("{} first at {} = {:.9e}", sp.detail, hopf.param, sp.param);
        }
    }
    Ok(Branch { hopf: hopf.clone(), phase_state: state, points, special, end })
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

impl Family<'_> {
    /// The fold of cycles near the turning orbit `b` (between `a` and `c`): the
    /// extremum of the parameter as a function of the first-harmonic amplitude
    /// of the phase state (monotone through a fold), by successive parabolic
    /// interpolation on orbits solved with that amplitude pinned and the
    /// parameter free. With the period there.
    fn fold_point(&self, abc: [&Raw; 3]) -> Option<(f64, f64)> {
        let (model, p, index, state) = (self.model, self.p, self.index, self.state);
        let n = abc.iter().map(|r| r.n).max()?;
        let bal = Balance::new(model, n);
        let nb = bal.nb();
        // mu (and the orbit) at the pinned amplitude `amp`, from the raw orbit `from`
        let solve = |amp: f64, from: &Raw| -> Option<Raw> {
            let mut a = pad_to(&from.a, from.n, n);
            let s = amp / a[state][1];
            for v in a.iter_mut() {
                for k in 1..nb {
                    v[k] *= s;
                }
            }
            a[state][1] = amp;
            a[state][n + 1] = 0.0;
            let (a, omega, q) = harmonic::solve_free(
                &bal,
                &with(p, index, from.mu),
                a,
                from.omega,
                &[state * nb + 1, state * nb + n + 1],
                Some(index),
            )
            .ok()?;
            Some(Raw { mu: q[index], a, omega, n, seen: None })
        };
        let mut pts: Vec<(f64, Raw)> =
            abc.iter().filter_map(|r| Some((r.a[state][1], solve(r.a[state][1], r)?))).collect();
        if pts.len() < 3 {
            return None;
        }
        let mut last = 1;
        for _ in 0..20 {
            let [(x0, r0), (x1, r1), (x2, r2)] = [&pts[0], &pts[1], &pts[2]];
            let (f0, f1, f2) = (r0.mu, r1.mu, r2.mu);
            // vertex of the parabola through the three points
            let num = (x1 - x0).powi(2) * (f1 - f2) - (x1 - x2).powi(2) * (f1 - f0);
            let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
            if den == 0.0 {
                break;
            }
            let x = x1 - 0.5 * num / den;
            if !x.is_finite() || (x - x1).abs() <= 1e-12 * x1.abs() {
                break;
            }
            let near = pts.iter().min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))?;
            let r = solve(x, &near.1)?;
            // keep the three amplitudes closest to the new one, in order
            pts.push((x, r));
            pts.sort_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()));
            pts.truncate(3);
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            last = pts.iter().position(|q| q.0 == x)?;
        }
        let r = &pts[last].1;
        Some((r.mu, 2.0 * std::f64::consts::PI / r.omega))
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

impl Family<'_> {
    /// The orbit between orbits `a` and `b` where `g` (of opposite signs at
    /// them) is zero, by Illinois regula falsi on orbits solved at fixed
    /// parameter values.
    fn zero_between(&self, a: &Raw, b: &Raw, g: impl Fn(&Raw) -> Option<f64>) -> Option<Raw> {
        let (mut lo, mut hi) = (
            Raw { mu: a.mu, a: a.a.clone(), omega: a.omega, n: a.n, seen: None },
            Raw { mu: b.mu, a: pad_to(&b.a, b.n, a.n), omega: b.omega, n: a.n, seen: None },
        );
        // g > 0 at lo, <= 0 at hi
        let sign = if g(&lo)? > 0.0 { 1.0 } else { -1.0 };
        let f = |r: &Raw| g(r).map(|v| sign * v);
        let (mut glo, mut ghi) = (f(&lo)?, f(&hi)?);
        if !(glo > 0.0 && ghi <= 0.0 && ghi.is_finite()) {
            return None;
        }
        // Illinois: the end kept twice in a row has its value halved
        let mut side = 0i8;
        let mut last_mu = f64::NAN;
        for _ in 0..40 {
            let mu = lo.mu + (hi.mu - lo.mu) * crossing(glo, ghi);
            let mid = self.at_param(&lo, mu)?;
            let gm = f(&mid)?;
            if gm == 0.0 || (mu - last_mu).abs() <= 1e-14 * mu.abs().max(1e-300) {
                return Some(mid);
            }
            last_mu = mu;
            if gm > 0.0 {
                (lo, glo) = (mid, gm);
                if side == 1 {
                    ghi /= 2.0;
                }
                side = 1;
            } else {
                (hi, ghi) = (mid, gm);
                if side == -1 {
                    glo /= 2.0;
                }
                side = -1;
            }
        }
        Some(lo)
    }
}

impl Family<'_> {
    /// Where the smallest constraint value reaches zero between orbits `a`
    /// (inside) and `b` (outside): the parameter and the period.
    fn constraint_crossing(&self, a: &Raw, b: &Raw) -> Option<(f64, f64)> {
        let (model, p, index) = (self.model, self.p, self.index);
        let g = |r: &Raw| {
            margin(model, &with(p, index, r.mu), &harmonic::finish(model, r.omega, r.n, r.a.clone())).map(|m| m.0)
        };
        let r = self.zero_between(a, b, g)?;
        Some((r.mu, 2.0 * std::f64::consts::PI / r.omega))
    }
}

impl Family<'_> {
    /// Where the largest nontrivial multiplier reaches the unit circle between
    /// orbits `a` and `b`: the parameter, the period and that multiplier.
    fn multiplier_crossing(&self, nodes: usize, ab: [&Raw; 2]) -> Option<(f64, f64, C64)> {
        let (model, p, index) = (self.model, self.p, self.index);
        let lead = |r: &Raw| -> Option<C64> {
            let o = analyse_all(model, p, index, std::slice::from_ref(r), nodes).pop()?.ok()?;
            o.reliable.then(|| o.multipliers.first().copied()).flatten()
        };
        let r = self.zero_between(ab[0], ab[1], |r| lead(r).map(|z| z.norm() - 1.0))?;
        Some((r.mu, 2.0 * std::f64::consts::PI / r.omega, lead(&r)?))
    }
}

impl Family<'_> {
    /// The orbit at `mu = target` from a nearby one: Newton with the parameter fixed.
    fn at_param(&self, near: &Raw, target: f64) -> Option<Raw> {
        let (model, p, index, state) = (self.model, self.p, self.index, self.state);
        let bal = Balance::new(model, near.n);
        let nb = bal.nb();
        let q = with(p, index, target);
        let (a, omega, _) =
            harmonic::solve_free(&bal, &q, near.a.clone(), near.omega, &[state * nb + near.n + 1], None).ok()?;
        Some(Raw { mu: target, a, omega, n: near.n, seen: None })
    }
}

/// Linear interpolation weight where `f` crosses zero between `f0` and `f1`.
fn crossing(f0: f64, f1: f64) -> f64 {
    if f0 == f1 {
        0.5
    } else {
        (f0 / (f0 - f1)).clamp(0.0, 1.0)
    }
}

/// Special points between consecutive orbits; a constraint failure ends the
/// branch there unless ignored (the orbits beyond it are dropped).
fn special_points(model: &dyn Model, points: &mut Vec<OrbitPoint>, ignore: bool, end: &mut End) -> Vec<SpecialPoint> {
    let info = model.info();
    let mut out = Vec::new();
    let mut constraint_seen = vec![false; info.constraints.len()];
    let mut cut = None;
    for i in 0..points.len().saturating_sub(1) {
        let (a, b) = (&points[i], &points[i + 1]);
        let lerp = |w: f64, x: f64, y: f64| x + w * (y - x);
        let period = |w: f64| lerp(w, a.response.period(), b.response.period());
        // a fold: the parameter turns (at b, between a and the next)
        if let Some(c) = points.get(i + 2) {
            let (d1, d2) = (b.param - a.param, c.param - b.param);
            if d1 * d2 < 0.0 {
                // vertex of the parabola through the three (index, param) pairs
                let curv = d2 - d1;
                let s = if curv != 0.0 { -d1 / curv + 0.5 } else { 1.0 };
                let param = b.param + d1 * (s - 1.0) + 0.5 * curv * (s - 1.0) * (s - 1.0);
                out.push(SpecialPoint {
                    kind: SpecialKind::Fold,
                    param,
                    period: b.response.period(),
                    after: i + 1,
                    multiplier: None,
                    detail: format!("the branch turns back (stable {} -> {})", a.stable, c.stable),
                });
            }
        }
        // the leading nontrivial multiplier crosses the unit circle (both orbits' multipliers trusted)
        let trusted = a.reliable && b.reliable;
        let (ma, mb) = if trusted { (a.multipliers.first(), b.multipliers.first()) } else { (None, None) };
        if let (Some(&za), Some(&zb)) = (ma, mb) {
            let (fa, fb) = (za.norm() - 1.0, zb.norm() - 1.0);
            if fa * fb < 0.0 {
                let w = crossing(fa, fb);
                let z = za + (zb - za) * w;
                let complex = za.im.abs() > 1e-6 * za.norm() && zb.im.abs() > 1e-6 * zb.norm();
                let kind = if complex {
                    SpecialKind::Torus
                } else if z.re < 0.0 {
                    SpecialKind::PeriodDoubling
                } else {
                    SpecialKind::Fold
                };
                // a fold already found by the turning parameter is not repeated
                let known = kind == SpecialKind::Fold
                    && out.iter().any(|s| s.kind == SpecialKind::Fold && s.after.abs_diff(i + 1) <= 1);
                if !known {
                    out.push(SpecialPoint {
                        kind,
                        param: lerp(w, a.param, b.param),
                        period: period(w),
                        after: i,
                        multiplier: Some(z),
                        detail: format!("|mu| {:.6} -> {:.6}", za.norm(), zb.norm()),
                    });
                }
            }
        }
        // a constraint first fails
        if let (Some((ga, _)), Some((gb, kb))) = (a.margin, b.margin) {
            if ga > 0.0 && gb <= 0.0 && !constraint_seen[kb] {
                constraint_seen[kb] = true;
                let w = if gb.is_finite() { crossing(ga, gb) } else { 1.0 };
                let c = &info.constraints[kb];
                out.push(SpecialPoint {
                    kind: SpecialKind::Constraint,
                    param: lerp(w, a.param, b.param),
                    period: period(w),
                    after: i,
                    multiplier: None,
                    detail: format!("{} ({})", c.message, c.name),
                });
                if !ignore && cut.is_none() {
                    cut =
                        Some((i + 1, format!("{} ({}) first at {:.9e}", c.message, c.name, lerp(w, a.param, b.param))));
                }
            }
        }
    }
    // an orbit outside the domain from the start
    if let Some((g, k)) = points.first().and_then(|p| p.margin) {
        if g <= 0.0 && !ignore {
            let c = &info.constraints[k];
            cut = Some((0, format!("{} ({}) already next to the Hopf point", c.message, c.name)));
        }
    }
    if let Some((keep, why)) = cut {
        // keep the first orbit outside the domain as evidence, drop the rest
        points.truncate(keep + 1);
        out.retain(|s| s.after < keep);
        *end = End::Constraint(why);
    }
    out.sort_by_key(|s| s.after);
    out
}

#[cfg(test)]
mod tests {
    use super::pad_to;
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
}

//! Branches of equilibria in one parameter `P` (DDE-BIFTOOL's steady-state
//! branches, MatCont's EP curves): the curve of `y = (x, P)` with
//!
//! ```text
//! f(x, x, ..., x; P) = 0      (every delayed state equal to the current one),
//! ```
//!
//! `n` equations in `n + 1` unknowns, followed by pseudo-arc-length
//! ([`crate::analysis::continuation`]) through folds, both ways from the
//! equilibrium at the parameter's value until `P` leaves its range. Every
//! point carries its stability: how many characteristic roots have positive
//! real part (the eigenvalues of an ODE; for a delay model the argument
//! principle, [`crate::analysis::winding`]) and the rightmost root.
//!
//! Special points, each detected by the sign of a test function between two
//! points and located on the curve by Illinois regula falsi on it, every
//! iterate corrected onto the curve across the chord of the two points
//! ([`continuation::correct`]):
//! - **fold** (limit point): the `P` component of the tangent `t` changes sign.
//!   There `t = (v, 0)` with `A v = 0`, `A = A_0 + sum_k A_k`: a real root of
//!   the characteristic equation at zero, and the branch turns back (Kuznetsov,
//!   *Elements of Applied Bifurcation Theory*, sec. 10.2).
//! - **branch point**: `det [J; w^T]` changes sign, `J = df/dy` and `w` the
//!   chord: `J` has a two-dimensional kernel there, one vector of which is
//!   orthogonal to `w` (MatCont's test function with the tangent replaced by
//!   the fixed chord, so that it stays smooth across the point; Govaerts,
//!   *Numerical Methods for Bifurcations of Dynamical Equilibria*, 2000, sec. 4.2).
//! - **Hopf**: a complex pair crosses the imaginary axis (each root of the
//!   first point followed by Newton to the second); with the frequency and
//!   the first Lyapunov coefficient of the normal form at this branch's
//!   equilibrium ([`crate::analysis::hopf::cubic_coefficient`]).

use nalgebra::{DMatrix, DVector};

use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as StepOptions};
use crate::analysis::hopf::{cubic_coefficient, eigenvectors};
use crate::analysis::spectrum::{Linearization, SpectrumOptions};
use crate::dynamics::equilibrium::{at_rest, EquilibriumError};
use crate::dynamics::model::{At, Model, C64};
use crate::dynamics::params::with;

/// Settings of a branch of equilibria.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The range of the parameter.
    pub range: (f64, f64),
    /// First and largest continuation step, scaled (the parameter by its
    /// range, each state by its size at the start).
    pub step: f64,
    pub max_step: f64,
    /// Points at most, each way.
    pub max_points: usize,
}

impl Options {
    pub fn new(range: (f64, f64)) -> Self {
        Options { range, step: 0.005, max_step: 0.02, max_points: 2000 }
    }
}

/// Errors that prevent a branch from starting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EquilibriaError {
    #[error("the range [{0}, {1}] of the parameter is empty or not finite")]
    Range(f64, f64),
    #[error("the branch starts at {name} = {value}, which lies outside the range [{lo}, {hi}]")]
    Outside { name: String, value: f64, lo: f64, hi: f64 },
    #[error(transparent)]
    Equilibrium(#[from] EquilibriumError),
    #[error("the branch cannot start at the equilibrium: {0}")]
    Start(String),
}

/// One equilibrium of the branch.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub param: f64,
    /// The equilibrium, in the states' units.
    pub x: Vec<f64>,
    /// Characteristic roots with positive real part (None where they
    /// cannot be counted: a delay model whose count exceeds its budget).
    pub unstable: Option<usize>,
    /// The rightmost characteristic root (None where the spectrum fails).
    pub rightmost: Option<C64>,
}

/// What happens at a special point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kind {
    /// The branch turns back; a real root passes zero.
    Fold,
    /// A complex pair passes the imaginary axis.
    Hopf,
    /// Two branches of equilibria cross.
    BranchPoint,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::Hopf => "hopf",
            Kind::BranchPoint => "branch-point",
        }
    }
}

impl std::fmt::Display for Kind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A special point, located between points `after` and `after + 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct Special {
    pub kind: Kind,
    pub param: f64,
    pub x: Vec<f64>,
    /// rad/s, for a Hopf point.
    pub omega: Option<f64>,
    /// First Lyapunov coefficient (s) for a Hopf point, where the normal form exists.
    pub l1: Option<f64>,
    pub after: usize,
}

/// A branch of equilibria, ordered along the parameter's direction at the start.
#[derive(Clone, Debug)]
pub struct Branch {
    pub index: usize,
    pub points: Vec<Point>,
    pub special: Vec<Special>,
    /// Why the branch ends at its first and at its last point.
    pub ends: [String; 2],
}

/// The equations `f(x, ..., x; P) = 0` in `y = (x, P)`, each row divided by
/// `sum_j |df_i/dx_j| s_j` at the start (`s` the states' scales): the
/// residual is what a relative change of the states would make of it.
struct Steady<'a> {
    model: &'a dyn Model,
    base: &'a [f64],
    index: usize,
    rows: Vec<f64>,
    scales: DVector<f64>,
}

impl Steady<'_> {
    fn n(&self) -> usize {
        self.scales.len() - 1
    }

    fn params(&self, y: &DVector<f64>) -> Vec<f64> {
        with(self.base, self.index, y[self.n()])
    }

    /// `f` at `y` (unscaled) and the point's `pd`, or None outside the domain.
    fn rhs(&self, y: &DVector<f64>) -> Option<(Vec<f64>, Vec<f64>)> {
        let info = self.model.info();
        let p = self.params(y);
        let v = p[self.index];
        if !info.params[self.index].admits(v) {
            return None;
        }
        let pd = self.model.pd(&p);
        if pd.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let x: Vec<f64> = y.iter().take(self.n()).copied().collect();
        let xd = self.model.constant_history(&x);
        let u = info.default_inputs(&p);
        let mut f = vec![0.0; self.n()];
        self.model.rhs(At { t: 0.0, x: &x, xd: &xd, u: &u, pd: &pd }, &mut f);
        f.iter().all(|v| v.is_finite()).then_some((f, pd))
    }

    /// `A = A_0 + sum_k A_k` at `y`.
    fn jacobian_x(&self, y: &DVector<f64>, pd: &[f64]) -> DMatrix<f64> {
        let x: Vec<f64> = y.iter().take(self.n()).copied().collect();
        self.model.jacobian_x(0.0, &x, pd)
    }
}

impl Curve for Steady<'_> {
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
        let n = self.n();
        let (f, pd) = self.rhs(y)?;
        let a = self.jacobian_x(y, &pd);
        // df/dP by central differences (P enters through derived constants and inputs)
        let h = 1e-7 * y[n].abs().max(self.scales[n]);
        let (mut up, mut down) = (y.clone(), y.clone());
        up[n] += h;
        down[n] -= h;
        let dp: Vec<f64> = match (self.rhs(&up), self.rhs(&down)) {
            (Some((fu, _)), Some((fd, _))) => fu.iter().zip(&fd).map(|(u, d)| (u - d) / (2.0 * h)).collect(),
            // at the edge of the domain: one-sided
            (Some((fu, _)), None) => fu.iter().zip(&f).map(|(u, c)| (u - c) / h).collect(),
            (None, Some((fd, _))) => f.iter().zip(&fd).map(|(c, d)| (c - d) / h).collect(),
            (None, None) => return None,
        };
        let mut j = DMatrix::<f64>::zeros(n, n + 1);
        j.view_mut((0, 0), (n, n)).copy_from(&a);
        for i in 0..n {
            j[(i, n)] = dp[i];
        }
        if j.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut r = DVector::from_vec(f);
        for i in 0..n {
            r[i] /= self.rows[i];
            for k in 0..=n {
                j[(i, k)] /= self.rows[i];
            }
        }
        Some(Evaluation { residual: r, jacobian: j, tolerance: 1e-12 })
    }

    /// The start's scales, or a state's size at `y` where it has grown past
    /// its scale (a state that starts at a zero of it).
    fn scales(&self, y: &DVector<f64>) -> DVector<f64> {
        let n = self.n();
        DVector::from_fn(n + 1, |i, _| if i < n { self.scales[i].max(y[i].abs()) } else { self.scales[i] })
    }
}

/// The spectrum at an equilibrium.
struct Stability {
    /// Roots with positive real part (None: not counted).
    unstable: Option<usize>,
    rightmost: C64,
    /// The roots a crossing is followed from.
    roots: Vec<C64>,
}

/// The stability at an equilibrium: the unstable count (None where the
/// argument principle cannot count within its budget), the rightmost root
/// and the roots a crossing is followed from (every eigenvalue of an ODE; the
/// rightmost of a delay model, at least four more than the unstable ones).
fn spectrum(lin: &Linearization) -> Option<Stability> {
    if lin.delays.iter().all(|&t| t == 0.0) {
        let ev = crate::analysis::spectrum::eigenvalues(&lin.undelayed());
        let top = ev.iter().copied().max_by(|a, b| a.re.total_cmp(&b.re))?;
        return Some(Stability { unstable: Some(ev.iter().filter(|z| z.re > 0.0).count()), rightmost: top, roots: ev });
    }
    let budget = crate::analysis::hopf::count_budget(lin.n());
    let unstable = crate::analysis::winding::roots_right_of(lin, 0.0, budget).ok().map(|c| c.roots);
    let want = (unstable.unwrap_or(0) + 4).max(8);
    let roots: Vec<C64> = lin.roots(SpectrumOptions { nodes: 24, count: want }).iter().map(|r| r.lambda).collect();
    let top = roots.first().copied()?;
    // where the argument principle cannot count (a large model), the
    // collocation's roots do if the leftmost of those wanted is stable
    let unstable =
        unstable.or_else(|| roots.last().filter(|z| z.re < 0.0).map(|_| roots.iter().filter(|z| z.re > 0.0).count()));
    Some(Stability { unstable, rightmost: top, roots })
}

/// The most a root near the imaginary axis may turn between two points of a
/// branch in a delay, `omega` times the step (rad).
const MAX_TURN: f64 = 1.0;

/// The most points a branch in a delay takes each way for its turn-limited steps.
const MAX_POINTS: usize = 20_000;

/// The branch of equilibria in the parameter `index` through the
/// equilibrium at `p` (its value must lie in the range).
pub fn follow(model: &dyn Model, p: &[f64], index: usize, opts: &Options) -> Result<Branch, EquilibriaError> {
    let (lo, hi) = (opts.range.0.min(opts.range.1), opts.range.0.max(opts.range.1));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(EquilibriaError::Range(opts.range.0, opts.range.1));
    }
    let info = model.info();
    let name = info.params[index].name;
    if !(p[index] >= lo && p[index] <= hi) {
        return Err(EquilibriaError::Outside { name: name.into(), value: p[index], lo, hi });
    }
    let x0 = at_rest(model, p)?;
    let n = x0.len();
    let pd = model.pd(p);
    let a0 = model.jacobian_x(0.0, &x0, &pd);
    // each state's scale: its size, or how far it moves over the range at the
    // start's slope dx/dP = -A^(-1) df/dP if that is more (a state that
    // starts at zero and grows along the branch), at least 1e-3 of the largest
    let slope = {
        let h = 1e-7 * p[index].abs().max(hi - lo);
        // f and the size of its terms at the start's states, at P = v
        let f = |v: f64| -> Option<(DVector<f64>, Vec<f64>)> {
            let q = with(p, index, v);
            let pd = model.pd(&q);
            let xd = model.constant_history(&x0);
            let (mut out, mut terms) = (vec![0.0; n], vec![0.0; n]);
            let at = At { t: 0.0, x: &x0, xd: &xd, u: &info.default_inputs(&q), pd: &pd };
            model.rhs(at, &mut out);
            model.rhs_scale(at, &mut terms);
            out.iter().all(|v| v.is_finite()).then(|| (DVector::from_vec(out), terms))
        };
        f(p[index] + h)
            .zip(f(p[index] - h))
            .and_then(|((u, tu), (d, td))| {
                // a difference within rounding of the terms is no change (an
                // equilibrium that P does not move, computed with cancellation)
                let diff = DVector::from_fn(n, |i, _| {
                    let change = u[i] - d[i];
                    if change.abs() <= 1e-12 * tu[i].max(td[i]) {
                        0.0
                    } else {
                        change / (2.0 * h)
                    }
                });
                a0.clone().lu().solve(&diff)
            })
            .filter(|v| v.iter().all(|c| c.is_finite()))
            .unwrap_or_else(|| DVector::zeros(n))
    };
    let mut scales: Vec<f64> = (0..n).map(|i| x0[i].abs().max(slope[i].abs() * (hi - lo))).collect();
    let big = scales.iter().fold(0.0f64, |m, v| m.max(*v));
    let floor = if big > 0.0 { 1e-3 * big } else { 1.0 };
    for v in scales.iter_mut() {
        *v = v.max(floor);
    }
    scales.push(hi - lo);
    let rows: Vec<f64> = (0..n)
        .map(|i| {
            let r: f64 = (0..n).map(|j| a0[(i, j)].abs() * scales[j]).sum();
            if r > 0.0 && r.is_finite() {
                r
            } else {
                1.0
            }
        })
        .collect();
    let curve = Steady { model, base: p, index, rows, scales: DVector::from_vec(scales) };
    let mut start = DVector::from_vec(x0.clone());
    start = start.push(p[index]);
    if curve.evaluate(&start).is_none() {
        return Err(EquilibriaError::Start("the equations or their Jacobian are not finite there".into()));
    }
    // in a delay, steps of at most MAX_TURN rad of the fastest root near the
    // axis (two crossings of one step would cancel in the count and the roots
    // could not be followed from point to point), with the points that needs
    let (mut max_step, mut max_points) = (opts.max_step, opts.max_points);
    if info.params[index].is_delay {
        let lin = Linearization::at(model, p, &x0).map_err(EquilibriaError::Equilibrium)?;
        if let Some(Stability { rightmost: top, roots, .. }) = spectrum(&lin) {
            // the roots within 1 / tau of the axis (tau at least a tenth of the
            // range's end: from tau = 0 every root would count)
            let near = top.re.min(0.0) - 1.0 / p[index].max(0.1 * hi).max(1e-300);
            let fastest = roots.iter().filter(|z| z.re >= near).map(|z| z.im.abs()).fold(0.0, f64::max);
            if fastest > 0.0 {
                let step = MAX_TURN / (fastest * (hi - lo));
                if step < max_step {
                    max_points = max_points.max((2.0 / step).ceil() as usize).min(MAX_POINTS);
                    max_step = step;
                }
            }
        }
    }
    let copts = StepOptions { step: opts.step.min(max_step), max_step, max_points, ..Default::default() };
    let mut halves: Vec<(Vec<DVector<f64>>, String)> = Vec::new();
    // the branch's direction at the start: the tangent closed by the
    // parameter's direction, or, where the start is a fold or a branch point
    // (that system singular), by a fixed generic vector, oriented towards
    // increasing P (or the first state that moves)
    let along = {
        let e = curve.evaluate(&start).ok_or_else(|| EquilibriaError::Start("the Jacobian is not finite".into()))?;
        let mut e_p = DVector::<f64>::zeros(n + 1);
        e_p[n] = 1.0;
        let generic = DVector::from_fn(n + 1, |i, _| 1.0 + (i as f64 * 0.618_034).fract());
        let t = continuation::tangent(&e.jacobian, &e_p, &curve.scales)
            .or_else(|_| continuation::tangent(&e.jacobian, &generic.component_mul(&curve.scales), &curve.scales))
            .map_err(|_| {
                EquilibriaError::Start(format!(
                    "df/d(x, {name}) has rank less than the states' number there, so the equilibrium is not \
                     isolated: a branch point (two branches of equilibria cross at it; start beside it) or a \
                     whole set of equilibria (a state that nothing restores, e.g. der(x) = 0)"
                ))
            })?;
        let k = if t[n].abs() >= 1e-9 * t.amax() { n } else { t.iamax() };
        if t[k] < 0.0 {
            -t
        } else {
            t
        }
    };
    for dir in [-1.0, 1.0] {
        let towards = &along * dir;
        let mut why = String::new();
        let (pts, failed) = continuation::follow_partial(&curve, start.clone(), &towards, copts, |y| {
            if y[n] < lo || y[n] > hi {
                why = format!("{name} leaves its range");
                return Flow::Stop;
            }
            if let Some((g, k)) = margin(model, &curve.params(y), &y.as_slice()[..n]) {
                if g <= 0.0 {
                    let c = &info.constraints[k];
                    why = format!("the equilibrium leaves the model's domain: {} ({})", c.message, c.name);
                    return Flow::Stop;
                }
            }
            Flow::Continue
        });
        if why.is_empty() {
            why = match failed {
                Some(e) => {
                    let (pmin, pmax) = info.params[index].bounds();
                    let last = pts.last().map_or(p[index], |y| y[n]);
                    if [pmin, pmax].iter().any(|b| (last - b).abs() <= 1e-3 * (hi - lo)) {
                        format!("{name} reaches the end of its domain")
                    } else {
                        format!("the continuation cannot go on ({e})")
                    }
                }
                None => "the largest number of points".into(),
            };
        }
        halves.push((pts, why));
    }
    let (back, back_why) = halves.remove(0);
    let (fwd, fwd_why) = halves.remove(0);
    let ys: Vec<DVector<f64>> = back.into_iter().skip(1).rev().chain(fwd).collect();
    let lins: Vec<Option<Linearization>> =
        ys.iter().map(|y| Linearization::at(model, &curve.params(y), &y.as_slice()[..n]).ok()).collect();
    let spectra: Vec<Option<Stability>> = lins.iter().map(|l| l.as_ref().and_then(spectrum)).collect();
    let points: Vec<Point> = ys
        .iter()
        .zip(&spectra)
        .map(|(y, s)| Point {
            param: y[n],
            x: y.as_slice()[..n].to_vec(),
            unstable: s.as_ref().and_then(|s| s.unstable),
            rightmost: s.as_ref().map(|s| s.rightmost),
        })
        .collect();
    // in a delay the equilibrium does not move: its Hopf points are the
    // one-parameter scan's, which follows every root near the axis at the
    // resolution the delay needs (to 1e-9 over three decades)
    let scanned = if info.params[index].is_delay {
        crate::analysis::hopf::Tracker::new(model, p, name).ok().and_then(|t| t.crossings(lo, hi, 40).ok())
    } else {
        None
    };
    let mut special = special_points(&curve, &ys, &lins, &spectra, scanned.is_none());
    for h in scanned.into_iter().flatten() {
        let after = points.iter().rposition(|q| q.param <= h.critical).unwrap_or(0).min(points.len().saturating_sub(2));
        special.push(Special {
            kind: Kind::Hopf,
            param: h.critical,
            x: h.equilibrium,
            omega: Some(h.omega),
            l1: Some(h.l1).filter(|v| v.is_finite()),
            after,
        });
    }
    special.sort_by_key(|s| s.after);
    Ok(Branch { index, points, special, ends: [back_why, fwd_why] })
}

/// The smallest constraint value at the equilibrium `x` and its index.
fn margin(model: &dyn Model, p: &[f64], x: &[f64]) -> Option<(f64, usize)> {
    crate::analysis::branch::events::margin_at(model, p, x)
}

/// The tangent at `y` oriented along `along` (unit length in the scaled norm).
fn tangent_at(curve: &Steady, y: &DVector<f64>, along: &DVector<f64>) -> Option<DVector<f64>> {
    let e = curve.evaluate(y)?;
    continuation::tangent(&e.jacobian, along, &curve.scales).ok()
}

/// `det [J; w^T]` at `y`, the branch points' test function for the chord `w`.
fn bp_test(curve: &Steady, y: &DVector<f64>, w: &DVector<f64>) -> Option<f64> {
    let e = curve.evaluate(y)?;
    let n = curve.n();
    let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
    m.rows_mut(0, n).copy_from(&e.jacobian);
    // the chord in scaled unknowns, so that the rows weigh alike
    let ws = w.component_mul(&curve.scales);
    let ws = &ws / ws.norm();
    let mut scaled = m.clone();
    for k in 0..=n {
        for i in 0..n {
            scaled[(i, k)] = m[(i, k)] * curve.scales[k];
        }
        scaled[(n, k)] = ws[k];
    }
    Some(scaled.determinant())
}

/// Folds, branch points and (with `hopf`) Hopf points between consecutive points.
fn special_points(
    curve: &Steady,
    ys: &[DVector<f64>],
    lins: &[Option<Linearization>],
    spectra: &[Option<Stability>],
    hopf: bool,
) -> Vec<Special> {
    let n = curve.n();
    let model = curve.model;
    let mut out = Vec::new();
    // tangents, each oriented along the one before (the first along the branch)
    let mut tangents: Vec<Option<DVector<f64>>> = Vec::with_capacity(ys.len());
    for k in 0..ys.len() {
        let along = match (k, tangents.last().cloned().flatten()) {
            (0, _) | (_, None) => match (ys.get(k + 1), k.checked_sub(1).map(|j| &ys[j])) {
                (Some(next), _) => next - &ys[k],
                (None, Some(before)) => &ys[k] - before,
                // a branch of one point: along the parameter
                (None, None) => DVector::from_fn(n + 1, |i, _| if i == n { 1.0 } else { 0.0 }),
            },
            (_, Some(t)) => t,
        };
        tangents.push(tangent_at(curve, &ys[k], &along));
    }
    let state = |y: &DVector<f64>| y.as_slice()[..n].to_vec();
    for k in 0..ys.len().saturating_sub(1) {
        let (a, b) = (&ys[k], &ys[k + 1]);
        let chord = b - a;
        // a fold: the tangent's parameter component changes sign
        if let (Some(ta), Some(tb)) = (&tangents[k], &tangents[k + 1]) {
            if ta[n] * tb[n] < 0.0 {
                let g = |y: &DVector<f64>, _: f64| tangent_at(curve, y, &chord).map(|t| t[n]);
                let y = g(a, 0.0)
                    .zip(g(b, 1.0))
                    .and_then(|(ga, gb)| continuation::zero_along(curve, &curve.scales, [a, b], (ga, gb), 80, g))
                    .map_or_else(|| a + &chord * 0.5, |z| z.0);
                out.push(Special { kind: Kind::Fold, param: y[n], x: state(&y), omega: None, l1: None, after: k });
            }
        }
        // a branch point: det [J; w^T] changes sign (w the chord, fixed across it)
        let w = chord.component_div(&curve.scales).component_div(&curve.scales);
        if let (Some(da), Some(db)) = (bp_test(curve, a, &w), bp_test(curve, b, &w)) {
            if da * db < 0.0 {
                let y =
                    continuation::zero_along(curve, &curve.scales, [a, b], (da, db), 80, |y, _| bp_test(curve, y, &w))
                        .map_or_else(|| a + &chord * 0.5, |z| z.0);
                out.push(Special {
                    kind: Kind::BranchPoint,
                    param: y[n],
                    x: state(&y),
                    omega: None,
                    l1: None,
                    after: k,
                });
            }
        }
        // Hopf: a complex root of a, followed to b (and back: the pairing is
        // mutual), changes the sign of its real part
        if !hopf {
            continue;
        }
        let (Some(la), Some(lb)) = (&lins[k], &lins[k + 1]) else { continue };
        let Some(Stability { roots, .. }) = &spectra[k] else { continue };
        let mut seen: Vec<C64> = Vec::new();
        for &ra in roots.iter().filter(|z| z.im > 1e-9 * z.norm()) {
            let Some(rb) = lb.refine(ra) else { continue };
            let back = la.refine(rb);
            if ra.re * rb.re >= 0.0
                || back.is_none_or(|z| (z - ra).norm() > 1e-6 * ra.norm())
                || seen.iter().any(|s| (s - rb).norm() <= 1e-9 * rb.norm())
            {
                continue;
            }
            seen.push(rb);
            let lambda_at = |y: &DVector<f64>, s: f64| -> Option<C64> {
                let lin = Linearization::at(model, &curve.params(y), &y.as_slice()[..n]).ok()?;
                lin.refine(ra + (rb - ra) * s)
            };
            let Some((y, s)) = continuation::zero_along(curve, &curve.scales, [a, b], (ra.re, rb.re), 80, |y, s| {
                lambda_at(y, s).map(|l| l.re)
            }) else {
                continue;
            };
            // the frequency and the normal form at the located point
            let (p, x) = (curve.params(&y), state(&y));
            let lin = Linearization::at(model, &p, &x).ok();
            let omega = lambda_at(&y, s).map(|l| l.im.abs()).filter(|w| *w > 1e-6 * ra.norm());
            if omega.is_none() {
                continue;
            }
            let l1 = match (&lin, omega) {
                (Some(lin), Some(w)) => eigenvectors(lin, C64::new(0.0, w))
                    .and_then(|(q, pv)| cubic_coefficient(model, &p, &x, lin, w, &q, &pv).ok())
                    .map(|c1| c1.re / w)
                    .filter(|v| v.is_finite()),
                _ => None,
            };
            out.push(Special { kind: Kind::Hopf, param: y[n], x, omega, l1, after: k });
        }
    }
    out
}

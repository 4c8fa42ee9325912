//! Hopf curves in two parameters: the set of `(P1, P2)` where the
//! equilibrium has a pair of roots `+-i omega`, continued by pseudo-arc-length
//! ([`crate::analysis::continuation`]) on the characteristic equation
//!
//! ```text
//! det Delta(i omega; P1, P2) = 0,   Delta(lambda) = lambda I - A_0 - sum_k A_k e^(-lambda tau_k),
//! ```
//!
//! two real equations in `(omega, P1, P2)`, the equilibrium and its
//! linearisation recomputed from the generated Jacobians at every evaluation
//! (a delay may be one of the parameters). The determinant is divided by the
//! product of the rows' norms (Hadamard's bound), so that the residual is
//! dimensionless; its derivatives are central differences.
//!
//! Along the curve: the first Lyapunov coefficient `l1` of the normal form
//! ([`crate::analysis::hopf::Tracker::normal_form`]) and the generalised-Hopf
//! (Bautin) points where it changes sign (refined along the curve onto
//! `l1 = 0`), and how many other roots are
//! unstable (where none is, the curve is a boundary of the stable region;
//! counted by the argument principle at every 8th point, and at every point
//! between two counts that differ: a change and its undoing within 8 points
//! is missed).
//! The curve is followed both ways from its start until `P1` leaves its range,
//! `P2` leaves its declared range, `omega` reaches zero (a zero-Hopf or
//! Bogdanov-Takens point) or the continuation cannot go on.

use nalgebra::{DMatrix, DVector};

use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as StepOptions};
use crate::analysis::hopf::{quintic_coefficient, HopfPoint, Tracker};
use crate::analysis::spectrum::{Linearization, SpectrumOptions};
use crate::dynamics::model::{Model, C64};
use crate::dynamics::params::with;

/// Settings of a Hopf curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// The range of P1.
    pub range: (f64, f64),
    /// First and largest continuation step, scaled (P1 by its range).
    pub step: f64,
    pub max_step: f64,
    /// Points at most, each way.
    pub max_points: usize,
}

impl Options {
    pub fn new(range: (f64, f64)) -> Self {
        Options { range, step: 0.002, max_step: 0.01, max_points: 2000 }
    }
}

/// Errors that prevent a curve from starting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HopfCurveError {
    #[error("the range [{0}, {1}] of the first parameter is empty or not finite")]
    Range(f64, f64),
    #[error("the two parameters must differ (both are {0})")]
    Same(String),
    #[error("the start is not a Hopf point: {0}")]
    Start(String),
}

/// One point of a Hopf curve.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvePoint {
    pub p1: f64,
    pub p2: f64,
    /// rad/s.
    pub omega: f64,
    /// First Lyapunov coefficient, s (None where the normal form fails).
    pub l1: Option<f64>,
    /// Characteristic roots with positive real part besides `+-i omega`.
    pub others_unstable: usize,
}

/// What a point where `l1` changes sign is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CodimTwo {
    /// Generalised Hopf: `l1` passes zero.
    Bautin,
    /// Zero-Hopf (fold-Hopf): a real root passes 0 as well; `l1` passes a pole.
    ZeroHopf,
    /// Another root reaches `2 i omega` (a 1:2 resonance): `l1` passes a pole.
    HopfHopf,
}

/// A point of the curve where `l1` changes sign: a generalised-Hopf
/// (Bautin) point, or a zero-Hopf or resonant Hopf-Hopf point where it
/// passes a pole.
#[derive(Clone, Debug, PartialEq)]
pub struct Bautin {
    pub kind: CodimTwo,
    pub p1: f64,
    pub p2: f64,
    pub omega: f64,
    /// Second Lyapunov coefficient `Re c2 / omega` (normalisation `|q| = 1`),
    /// None where it cannot be computed. The cycles fold (two of them, the
    /// bistable region between the fold-of-cycles curve and the Hopf curve)
    /// on the side where `l1 l2 < 0`: for `l2 < 0` the subcritical side (a
    /// stable large cycle around the unstable small one), for `l2 > 0` the
    /// supercritical side (an unstable cycle around the small stable one).
    pub l2: Option<f64>,
}

/// A Hopf curve, ordered along P1's direction at the start.
#[derive(Clone, Debug)]
pub struct HopfCurve {
    pub p1_index: usize,
    pub p2_index: usize,
    pub points: Vec<CurvePoint>,
    pub bautin: Vec<Bautin>,
    /// Why the curve ends at its first and at its last point.
    pub ends: [String; 2],
}

/// The characteristic equation in `y = (omega, P1, P2)`.
struct Characteristic<'a> {
    model: &'a dyn Model,
    base: &'a [f64],
    i1: usize,
    i2: usize,
    scales: [f64; 3],
}

impl Characteristic<'_> {
    fn params(&self, y: &DVector<f64>) -> Vec<f64> {
        with(&with(self.base, self.i1, y[1]), self.i2, y[2])
    }

    /// `det Delta(i omega) / prod |row|`, or None outside the model's domain.
    fn residual(&self, y: &DVector<f64>) -> Option<C64> {
        let info = self.model.info();
        let p = self.params(y);
        for &i in &[self.i1, self.i2] {
            let pi = &info.params[i];
            if !p[i].is_finite() || pi.min.is_some_and(|m| p[i] < m) || pi.max.is_some_and(|m| p[i] > m) {
                return None;
            }
            if pi.is_delay && p[i] < 0.0 {
                return None;
            }
        }
        let lin = Linearization::of(self.model, &p).ok()?;
        let d = lin.char_matrix(C64::new(0.0, y[0]));
        let norm: f64 = (0..d.nrows()).map(|r| d.row(r).iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt()).product();
        let det = d.determinant() / norm.max(1e-300);
        (det.re.is_finite() && det.im.is_finite()).then_some(det)
    }
}

impl Curve for Characteristic<'_> {
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
        if !(y[0] > 0.0) {
            return None;
        }
        let r = self.residual(y)?;
        let mut j = DMatrix::<f64>::zeros(2, 3);
        for k in 0..3 {
            let h = 1e-7 * y[k].abs().max(1e-3 * self.scales[k]);
            let (mut a, mut b) = (y.clone(), y.clone());
            a[k] += h;
            b[k] -= h;
            let d = (self.residual(&a)? - self.residual(&b)?) / (2.0 * h);
            j[(0, k)] = d.re;
            j[(1, k)] = d.im;
        }
        Some(Evaluation { residual: DVector::from_vec(vec![r.re, r.im]), jacobian: j, tolerance: 1e-13 })
    }

    fn scales(&self, _: &DVector<f64>) -> DVector<f64> {
        DVector::from_row_slice(&self.scales)
    }
}

/// Roots with positive real part besides the pair `+-i omega`: those right
/// of the line `Re lambda = 1e-7 max(omega, 1)` (the pair is on the axis) by
/// the argument principle ([`crate::analysis::winding`]) for a delay model,
/// where it is the cheaper way; the eigenvalues for an ODE, and collocation
/// where the count fails.
fn others_unstable(model: &dyn Model, p: &[f64], omega: f64) -> usize {
    let Ok(lin) = Linearization::of(model, p) else { return 0 };
    let delays = lin.delays.iter().any(|&t| t > 0.0);
    if delays {
        if let Ok(c) = crate::analysis::winding::roots_right_of(&lin, 1e-7 * omega.max(1.0), 4000) {
            return c.roots;
        }
    }
    let roots = lin.roots(SpectrumOptions { nodes: 24, count: 8 });
    roots
        .iter()
        .filter(|r| r.lambda.re > 1e-7 * r.lambda.norm().max(1.0) && (r.lambda.im.abs() - omega).abs() > 1e-6 * omega)
        .count()
}

/// `l1` at the point `y = (omega, P1, P2)` of the curve (None where the
/// normal form fails).
fn l1_on_curve(model: &dyn Model, char_eq: &Characteristic, y: &DVector<f64>) -> Option<f64> {
    tracker_at(model, char_eq, y).normal_form(y[1], y[0]).ok().map(|h| h.l1)
}

/// The one-parameter view (in P1) at the point `y` of the curve.
fn tracker_at<'m>(model: &'m dyn Model, char_eq: &Characteristic, y: &DVector<f64>) -> Tracker<'m> {
    Tracker {
        model,
        base: char_eq.params(y),
        index: char_eq.i1,
        opts: SpectrumOptions::default(),
        tracking: true,
        raised: Default::default(),
    }
}

/// Whether `Delta(lambda)` at the point `y` of the curve has a singular value
/// below 1e-6 of its largest (a root at `lambda` besides `+-i omega`).
fn nearly_singular(char_eq: &Characteristic, y: &DVector<f64>, lambda: f64) -> bool {
    let Ok(lin) = Linearization::of(char_eq.model, &char_eq.params(y)) else { return false };
    let sv = lin.char_matrix(C64::new(lambda, 0.0)).singular_values();
    let (lo, hi) = sv.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    lo <= 1e-6 * hi
}

/// `l2` at the point `y = (omega, P1, P2)` of the curve ([`quintic_coefficient`]).
fn l2_on_curve(model: &dyn Model, char_eq: &Characteristic, y: &DVector<f64>) -> Option<f64> {
    let h = tracker_at(model, char_eq, y).normal_form(y[1], y[0]).ok()?;
    let lin = Linearization::at(model, &h.params, &h.equilibrium).ok()?;
    let (q, p) = (DVector::from_vec(h.q.clone()), DVector::from_vec(h.p.clone()));
    let (_, c2) = quintic_coefficient(model, &h.params, &h.equilibrium, &lin, h.omega, &q, &p)?;
    Some(c2.re / h.omega).filter(|v| v.is_finite())
}

/// The Hopf curve in `(P1, P2)` through the Hopf point `hopf` in P1
/// (`hopf.param_index`), the other parameters `hopf.params`; `p2` is the
/// index of the second parameter.
pub fn from_hopf(model: &dyn Model, hopf: &HopfPoint, p2: usize, opts: &Options) -> Result<HopfCurve, HopfCurveError> {
    let (lo, hi) = (opts.range.0.min(opts.range.1), opts.range.0.max(opts.range.1));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Err(HopfCurveError::Range(opts.range.0, opts.range.1));
    }
    let i1 = hopf.param_index;
    let info = model.info();
    if p2 == i1 {
        return Err(HopfCurveError::Same(info.params[i1].name.into()));
    }
    let base = hopf.params.clone();
    let v2 = base[p2];
    let char_eq = Characteristic {
        model,
        base: &base,
        i1,
        i2: p2,
        scales: [hopf.omega, hi - lo, if v2 != 0.0 { v2.abs() } else { 1.0 }],
    };
    let start = DVector::from_vec(vec![hopf.omega, hopf.critical, v2]);
    if char_eq.residual(&start).is_none_or(|r| r.norm() > 1e-8) {
        return Err(HopfCurveError::Start(format!("the characteristic equation does not vanish at {start:?}")));
    }
    let copts =
        StepOptions { step: opts.step, max_step: opts.max_step, max_points: opts.max_points, ..Default::default() };
    let mut halves: Vec<(Vec<DVector<f64>>, String)> = Vec::new();
    // the curve's direction at the start: the null vector of the 2 x 3
    // Jacobian (the cross product of its rows), oriented along P1, or along P2
    // where the curve does not move in P1 (P1 fixed along it: a Hopf point
    // that P2 does not move)
    let along = char_eq
        .evaluate(&start)
        .map(|e| {
            let (a, b) = (e.jacobian.row(0).transpose(), e.jacobian.row(1).transpose());
            let t = a.cross(&b);
            let ts = t.component_div(&DVector::from_row_slice(&char_eq.scales));
            let k = if ts[1].abs() >= 1e-3 * ts.norm() { 1 } else { 2 };
            if ts[k] < 0.0 {
                -t
            } else {
                t
            }
        })
        .filter(|t| t.iter().all(|v| v.is_finite()) && t.norm() > 0.0)
        .unwrap_or_else(|| DVector::from_vec(vec![0.0, 1.0, 0.0]));
    for dir in [-1.0, 1.0] {
        let towards = &along * dir;
        let mut why = String::new();
        let (pts, failed) = continuation::follow_partial(&char_eq, start.clone(), &towards, copts, |y| {
            if y[1] < lo || y[1] > hi {
                why = format!("{} leaves its range", info.params[i1].name);
                return Flow::Stop;
            }
            if y[0] < 1e-6 * hopf.omega {
                why = "omega reaches zero (a zero-Hopf or Bogdanov-Takens point)".into();
                return Flow::Stop;
            }
            Flow::Continue
        });
        if why.is_empty() {
            let pi = &info.params[p2];
            let last = pts.last().map_or(v2, |y| y[2]);
            let edge = [pi.min, pi.max, pi.is_delay.then_some(0.0)]
                .into_iter()
                .flatten()
                .find(|&b| (last - b).abs() <= 1e-3 * char_eq.scales[2]);
            why = match (failed, edge) {
                (Some(_), Some(b)) => format!("{} reaches the end of its domain ({b})", pi.name),
                (Some(e), None) => format!("the continuation cannot go on ({e})"),
                (None, _) => "the largest number of points".into(),
            };
        }
        halves.push((pts, why));
    }
    let (back, back_why) = halves.remove(0);
    let (fwd, fwd_why) = halves.remove(0);
    let ys: Vec<DVector<f64>> = back.into_iter().skip(1).rev().chain(fwd).collect();
    let l1_at = |y: &DVector<f64>| l1_on_curve(model, &char_eq, y);
    let points: Vec<CurvePoint> =
        ys.iter().map(|y| CurvePoint { p1: y[1], p2: y[2], omega: y[0], l1: l1_at(y), others_unstable: 0 }).collect();
    // the other roots by the argument principle: at every STRIDE-th
    // point and the last, and at every point between two that differ
    const STRIDE: usize = 8;
    let count = |k: usize| others_unstable(model, &char_eq.params(&ys[k]), ys[k][0]);
    let mut counts: Vec<Option<usize>> = vec![None; ys.len()];
    let mut marks: Vec<usize> = (0..ys.len()).step_by(STRIDE).collect();
    if ys.len() > 1 && marks.last() != Some(&(ys.len() - 1)) {
        marks.push(ys.len() - 1);
    }
    for &k in &marks {
        counts[k] = Some(count(k));
    }
    for w in marks.windows(2) {
        if counts[w[0]] != counts[w[1]] {
            for k in w[0] + 1..w[1] {
                counts[k] = Some(count(k));
            }
        } else {
            for k in w[0] + 1..w[1] {
                counts[k] = counts[w[0]];
            }
        }
    }
    let mut points = points;
    for (q, c) in points.iter_mut().zip(counts) {
        q.others_unstable = c.unwrap_or(0);
    }
    let bautin = (0..points.len().saturating_sub(1))
        .filter_map(|k| {
            let (la, lb) = (points[k].l1?, points[k + 1].l1?);
            (la * lb < 0.0).then(|| {
                let y = continuation::zero_along(
                    &char_eq,
                    &char_eq.scales(&ys[k]),
                    [&ys[k], &ys[k + 1]],
                    (la, lb),
                    60,
                    |y, _| l1_at(y),
                )
                .map(|z| z.0)
                .unwrap_or_else(|| {
                    // not refined: the chord's zero of l1
                    let s = la / (la - lb);
                    &ys[k] + (&ys[k + 1] - &ys[k]) * s
                });
                // l1 changes sign through zero (a Bautin point) or through a
                // pole, where h11 or h20 does not exist: a real root at 0
                // (zero-Hopf) or a root at 2 i omega (a 1:2 Hopf-Hopf resonance)
                let ly = l1_at(&y);
                let zero = ly.is_some_and(|v| v.abs() <= 1e-6 * la.abs().max(lb.abs()));
                let kind = if zero {
                    CodimTwo::Bautin
                } else if nearly_singular(&char_eq, &y, 0.0) {
                    CodimTwo::ZeroHopf
                } else {
                    CodimTwo::HopfHopf
                };
                let l2 = if zero { l2_on_curve(model, &char_eq, &y) } else { None };
                Bautin { kind, p1: y[1], p2: y[2], omega: y[0], l2 }
            })
        })
        .collect();
    Ok(HopfCurve { p1_index: i1, p2_index: p2, points, bautin, ends: [back_why, fwd_why] })
}

impl HopfCurve {
    /// P1 on the curve where P2 equals `p2`, interpolated linearly between
    /// the two points that bracket it; of several such places the one nearest
    /// `near`.
    pub fn p1_where(&self, p2: f64, near: f64) -> Option<f64> {
        self.points
            .windows(2)
            .filter(|w| (w[0].p2 - p2) * (w[1].p2 - p2) <= 0.0 && w[0].p2 != w[1].p2)
            .map(|w| w[0].p1 + (p2 - w[0].p2) / (w[1].p2 - w[0].p2) * (w[1].p1 - w[0].p1))
            .min_by(|a, b| (a - near).abs().total_cmp(&(b - near).abs()))
    }

    /// P2 on the curve at `p1`, interpolated linearly between the two
    /// nearest points that bracket it (the first such pair along the curve).
    pub fn p2_at(&self, p1: f64) -> Option<f64> {
        self.points.windows(2).find_map(|w| {
            let (a, b) = (&w[0], &w[1]);
            ((a.p1 - p1) * (b.p1 - p1) <= 0.0 && a.p1 != b.p1)
                .then(|| a.p2 + (p1 - a.p1) / (b.p1 - a.p1) * (b.p2 - a.p2))
        })
    }
}

//! Hopf bifurcations of equilibria in one parameter, and the normal form of
//! the bifurcating oscillation.
//!
//! Crossings are found by following the rightmost characteristic roots along
//! the parameter and refined by Newton on `Re lambda(mu) = 0` with
//! `d lambda / d mu` from the eigenvector formula. For a delay model the roots
//! come from collocation at the first sample ([`crate::analysis::spectrum`]),
//! are followed from sample to sample by Newton on `det Delta(lambda) = 0`,
//! and at every sample are confirmed to be all the roots right of a line by
//! the argument principle ([`crate::analysis::winding`]); collocation again
//! only where that fails. At the crossing `lambda = i omega`:
//!
//! - right and left null vectors `Delta(i omega) q = 0`, `p^H Delta(i omega) = 0`,
//!   normalised by `p^H Delta'(i omega) q = 1` (for an ODE `Delta' = I`, so
//!   `p^H q = 1`: Kuznetsov, *Elements of Applied Bifurcation Theory*, sec. 3.5);
//! - `d lambda / d mu = -p^H (d Delta / d mu) q`;
//! - with `Q = [q, q e^{-i omega tau_1}, ...]` the eigenfunction on the stacked
//!   argument and the generated forms `B`, `C`:
//!   `h20 = Delta(2 i omega)^{-1} B(Q, Q)`, `h11 = Delta(0)^{-1} B(Q, Q̄)`,
//!   `c1 = p^H [C(Q, Q, Q̄) + B(Q̄, H20) + 2 B(Q, H11)] / 2`, the first Lyapunov
//!   coefficient `l1 = Re c1 / omega` (for ODEs Kuznetsov's eq. (3.20); for
//!   delay equations the same through the characteristic matrix);
//! - the cycle `x = x* + 2 Re(rho e^{i omega t} q)` with
//!   `rho^2 = -Re(lambda') (mu - mu_c) / Re c1`.
//!
//! This module: the Hopf points of a parameter scan and their normal
//! forms ([`Tracker`]); `roots`: the characteristic roots followed along
//! the scan; [`normal_form`]: `c1` of the Poincare normal form.

pub mod normal_form;
pub mod quintic;
mod roots;
pub(crate) use roots::count_budget;

pub use normal_form::{cubic_coefficient, stacked};
pub use quintic::quintic_coefficient;

use roots::{complete, partner, track, COARSE_NODES};

use nalgebra::{DMatrix, DVector};

use crate::analysis::spectrum::{Linearization, Root, SpectrumOptions};
use crate::dynamics::equilibrium::{at_rest, EquilibriumError};
use crate::dynamics::model::{Model, C64};
use crate::dynamics::params::{with, UnknownName};

/// Errors of the Hopf analysis.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HopfError {
    #[error(transparent)]
    UnknownParam(#[from] UnknownName),
    #[error("the range [{0}, {1}] is empty or not finite")]
    BadRange(f64, f64),
    #[error(
        "no Hopf crossing of {param} in [{lo}, {hi}]: the rightmost root {side} (at {lo}: {at_lo}; at {hi}: {at_hi})"
    )]
    NoCrossing { param: String, lo: f64, hi: f64, side: String, at_lo: String, at_hi: String },
    #[error(transparent)]
    Equilibrium(#[from] EquilibriumError),
    #[error("the crossing of {0} near {1} could not be refined")]
    Refinement(String, f64),
    #[error(
        "the spectral method ({nodes} nodes, {count} roots) cannot resolve the characteristic roots at {param} = {at}: {why}; crossings found below it (where roots crowd, not necessarily all): {found}; narrow the range to below {at}"
    )]
    Unresolved { param: String, at: f64, nodes: usize, count: usize, why: String, found: String },
}

/// Direction of the bifurcation (serialised by its [`name`](Direction::name)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// `l1 < 0`: a stable cycle on the unstable side.
    Supercritical,
    /// `l1 > 0`: an unstable cycle on the stable side.
    Subcritical,
    /// `l1 = 0` (to 1e-10 of |c1|, e.g. a linear model): the cubic normal form
    /// predicts no cycle; the amplitudes and the period slope are NaN.
    Degenerate,
}

impl std::fmt::Display for Direction {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl Direction {
    pub fn name(self) -> &'static str {
        match self {
            Direction::Supercritical => "supercritical",
            Direction::Subcritical => "subcritical",
            Direction::Degenerate => "degenerate",
        }
    }
}

/// A Hopf point with its normal form.
#[derive(Clone, Debug)]
pub struct HopfPoint {
    pub param: String,
    pub param_index: usize,
    /// Critical value of the parameter.
    pub critical: f64,
    /// Crossing frequency, rad/s.
    pub omega: f64,
    /// `d lambda / d mu` at the crossing.
    pub dlambda: C64,
    /// Poincare normal-form coefficient with `q` normalised to unit length and
    /// real, positive largest component (see [`HopfPoint::normalization`]).
    pub c1: C64,
    /// First Lyapunov coefficient `Re c1 / omega` (same normalisation), s.
    pub l1: f64,
    pub direction: Direction,
    /// Whether the cycle exists above (`true`) or below the critical value.
    pub above: bool,
    /// Half peak-to-peak amplitude of each state is about
    /// `amplitude[i] * sqrt(|mu - mu_c|)`, in the state's unit.
    pub amplitude: Vec<f64>,
    /// Period at the crossing, s.
    pub period: f64,
    /// `dT / d mu` along the bifurcating branch, s per unit of the parameter.
    pub period_slope: f64,
    /// Equilibrium at the crossing.
    pub equilibrium: Vec<f64>,
    pub q: Vec<C64>,
    pub p: Vec<C64>,
    /// Parameters at the crossing.
    pub params: Vec<f64>,
}

impl HopfPoint {
    pub fn normalization() -> &'static str {
        "q: |q| = 1 with its largest component real and positive; p: p^H Delta'(i omega) q = 1; c1 = p^H [C(Q,Q,Q̄) + B(Q̄,H20) + 2 B(Q,H11)] / 2 for x = x* + z q + z̄ q̄, z' = i omega z + c1 z|z|^2"
    }
}

/// States from which [`null_vectors`] takes inverse iteration instead of the
/// SVD (a 500 x 500 complex SVD takes seconds, an LU 0.05 s).
const INVERSE_ITERATION_FROM: usize = 64;

/// Right and left null vectors `q`, `p` (`M q = 0`, `M^H p = 0`) of a
/// (numerically) singular complex matrix: the singular vectors of the
/// smallest singular value; for a large matrix the limits of inverse
/// iteration `x <- M^{-1} x / |M^{-1} x|` and `y <- M^{-H} y / |M^{-H} y|`
/// from a fixed start on one LU, which converge to them at the rate
/// `sigma_min / sigma_2` per step (Golub and Van Loan, *Matrix
/// Computations*, 4th ed., sec. 7.6.1): at a root of `det Delta` that is
/// 1e-13 or less, so three steps are plenty.
fn null_vectors(m: &DMatrix<C64>) -> (DVector<C64>, DVector<C64>) {
    let n = m.nrows();
    if n >= INVERSE_ITERATION_FROM {
        if let Some(lu) = crate::analysis::lu::Lu::new(m) {
            let start = DVector::<C64>::from_fn(n, |i, _| C64::new(1.0 + (i as f64 * 0.618_034).fract(), 0.0));
            let iterate = |solve: &dyn Fn(&DVector<C64>) -> DVector<C64>| -> Option<DVector<C64>> {
                let mut x = &start / C64::new(start.norm(), 0.0);
                for _ in 0..3 {
                    let y = solve(&x);
                    let size = y.norm();
                    if !(size.is_finite() && size > 0.0) {
                        return None;
                    }
                    x = y / C64::new(size, 0.0);
                }
                Some(x)
            };
            if let (Some(q), Some(p)) = (iterate(&|x| lu.solve(x)), iterate(&|x| lu.solve_adjoint(x))) {
                return (q, p);
            }
        }
    }
    (smallest_singular_vector(m), smallest_singular_vector(&m.adjoint()))
}

/// The right singular vector of the smallest singular value.
fn smallest_singular_vector(m: &DMatrix<C64>) -> DVector<C64> {
    let svd = m.clone().svd(false, true);
    let vt = svd.v_t.expect("requested V^T");
    let (k, _) =
        svd.singular_values
            .iter()
            .enumerate()
            .fold((0, f64::INFINITY), |(bk, bv), (k, &v)| if v < bv { (k, v) } else { (bk, bv) });
    vt.row(k).adjoint().into_owned()
}

/// The right and left eigenvectors of a simple root `lambda`,
/// `Delta(lambda) q = 0` and `p^H Delta(lambda) = 0`, normalised as
/// [`HopfPoint::normalization`] says: `|q| = 1` with its largest component
/// real and positive, `p^H Delta'(lambda) q = 1`. None where that product
/// vanishes (a root that is not simple).
pub fn eigenvectors(lin: &Linearization, lambda: C64) -> Option<(DVector<C64>, DVector<C64>)> {
    let d = lin.char_matrix(lambda);
    let (mut q, mut p) = null_vectors(&d);
    let (imax, _) =
        q.iter().enumerate().fold((0, 0.0), |(bi, bv), (i, z)| if z.norm() > bv { (i, z.norm()) } else { (bi, bv) });
    let phase = q[imax] / C64::new(q[imax].norm(), 0.0);
    q /= phase;
    q /= C64::new(q.norm(), 0.0);
    let s = (p.adjoint() * lin.char_matrix_deriv(lambda) * &q)[(0, 0)];
    if !(s.norm() >= 1e-300) {
        return None;
    }
    p /= s.conj();
    Some((q, p))
}

/// The linearisation, characteristic roots and tracking in one parameter.
pub struct Tracker<'m> {
    pub model: &'m dyn Model,
    pub base: Vec<f64>,
    pub index: usize,
    pub opts: SpectrumOptions,
    /// Follow the roots of a delay model by Newton from sample to sample,
    /// each sample's set confirmed by the argument principle (the default),
    /// or collocate at every sample.
    pub tracking: bool,
    /// The resolution in use where it had to be raised above `opts` (more
    /// unstable roots than followed, or a leading root's collocation error
    /// too large), kept for the rest of the scan.
    pub(crate) raised: std::cell::Cell<Option<SpectrumOptions>>,
}

/// The most a root near the imaginary axis may turn, `omega` times the step
/// in a delay, between two samples of a scan in that delay (rad).
const MAX_TURN: f64 = 1.0;

/// The largest `|Im lambda|` of the roots within `1 / tau` of the
/// rightmost's real part or of the axis (whichever is further right): the
/// roots whose `exp(-lambda tau)` is within a factor e of the axis's.
fn fastest_near_axis(roots: &[Root], tau: f64) -> Option<f64> {
    let top = roots.iter().map(|r| r.lambda.re).fold(f64::NEG_INFINITY, f64::max).min(0.0);
    let floor = top - 1.0 / tau.max(1e-300);
    roots.iter().filter(|r| r.lambda.re >= floor).map(|r| r.lambda.im.abs()).filter(|w| *w > 0.0).reduce(f64::max)
}

/// The most samples a scan takes (the turn-limited steps in a delay
/// included): a range of delays long enough for more crossings than this
/// stops with the crossings found below.
const MAX_STEPS: usize = 1000;

/// The most roots and nodes a scan raises its resolution to.
const MAX_COUNT: usize = 512;
const MAX_NODES: usize = 512;

impl<'m> Tracker<'m> {
    pub fn new(model: &'m dyn Model, base: &[f64], param: &str) -> Result<Self, HopfError> {
        let index = model.info().param(param)?;
        Ok(Tracker {
            model,
            base: base.to_vec(),
            index,
            opts: SpectrumOptions::default(),
            tracking: true,
            raised: Default::default(),
        })
    }

    /// The resolution in use: `opts`, or what a scan raised it to.
    fn resolution(&self) -> SpectrumOptions {
        self.raised.get().unwrap_or(self.opts)
    }

    /// Raises the resolution for roots that could not be trusted: twice the
    /// roots (and at least twice the unstable ones and 8 more) and twice the
    /// nodes, within [`MAX_COUNT`], [`MAX_NODES`] and the spectrum's size
    /// limit; false where nothing can be raised.
    fn raise(&self, roots: &[Root]) -> bool {
        let r = self.resolution();
        let unstable = roots.iter().filter(|x| x.lambda.re > 0.0).count();
        let count = (2 * r.count).max(2 * unstable + 8).min(MAX_COUNT);
        let n = self.model.info().n_states().max(1);
        let fits = |nodes: usize| n * (nodes + 1) <= 2000.max(n * (r.nodes + 1));
        let nodes = if fits(2 * r.nodes) { (2 * r.nodes).min(MAX_NODES) } else { r.nodes };
        if count == r.count && nodes == r.nodes {
            return false;
        }
        self.raised.set(Some(SpectrumOptions { nodes, count }));
        true
    }

    pub fn lin(&self, mu: f64) -> Result<Linearization, HopfError> {
        Ok(Linearization::of(self.model, &with(&self.base, self.index, mu))?)
    }

    /// `d Delta / d mu` at `lambda` by central differences of the
    /// (exactly generated) characteristic matrix, equilibrium recomputed.
    fn d_delta(&self, mu: f64, lambda: C64) -> Result<DMatrix<C64>, HopfError> {
        let h = 1e-6 * mu.abs().max(1e-3);
        let a = self.lin(mu + h)?.char_matrix(lambda);
        let b = self.lin(mu - h)?.char_matrix(lambda);
        Ok((a - b) / C64::new(2.0 * h, 0.0))
    }

    /// Eigenvectors and `d lambda / d mu` for a simple root `lambda` at `mu`.
    fn eigen(&self, lin: &Linearization, mu: f64, lambda: C64) -> Result<(DVector<C64>, DVector<C64>, C64), HopfError> {
        let (q, p) = eigenvectors(lin, lambda)
            .ok_or_else(|| HopfError::Refinement(self.model.info().params[self.index].name.into(), mu))?;
        let dl = -(p.adjoint() * self.d_delta(mu, lambda)? * &q)[(0, 0)];
        Ok((q, p, dl))
    }

    /// All Hopf crossings in `[lo, hi]`, from `samples` points; an interval
    /// over which the number of unstable roots changes without a tracked
    /// crossing is subdivided.
    pub fn crossings(&self, lo: f64, hi: f64, samples: usize) -> Result<Vec<HopfPoint>, HopfError> {
        self.scan_range(lo, hi, samples, false)
    }

    /// The Hopf crossing of smallest parameter in `[lo, hi]` (`None` where
    /// there is none): the scan of [`Tracker::crossings`] stopped at the
    /// first sample interval with a crossing, so that a range holding many
    /// crossings (a delay over seconds) costs what its first one costs.
    pub fn first_crossing(&self, lo: f64, hi: f64, samples: usize) -> Result<Option<HopfPoint>, HopfError> {
        match self.scan_range(lo, hi, samples, true) {
            Ok(found) => Ok(found.into_iter().next()),
            Err(HopfError::NoCrossing { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }

    /// The crossings in `[lo, hi]` (sorted): all of them, or (`first_only`)
    /// those of the first sample interval that has any.
    fn scan_range(&self, lo: f64, hi: f64, samples: usize, first_only: bool) -> Result<Vec<HopfPoint>, HopfError> {
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(HopfError::BadRange(lo, hi));
        }
        let info = self.model.info();
        let name = info.params[self.index].name.to_string();
        // a delay over more than three decades is sampled in its logarithm: the
        // crossings of a delay recur at spacings 2 pi / omega, from the smallest up
        let geometric = info.params[self.index].is_delay && lo > 0.0 && hi / lo > 1e3;
        let mus: Vec<f64> = (0..=samples)
            .map(|k| {
                let s = k as f64 / samples as f64;
                if geometric {
                    lo * (hi / lo).powf(s)
                } else {
                    lo + (hi - lo) * s
                }
            })
            .collect();
        let mut found: Vec<HopfPoint> = Vec::new();
        self.raised.set(None);
        // the roots at a sample, the resolution raised until they can be
        // trusted or can be raised no more; with why not, if not
        let trusted = |mu: f64, prev_mu: f64, prev: &[Root]| -> Result<(Vec<Root>, Option<String>), HopfError> {
            loop {
                let (roots, confirmed) = self.roots_at(mu, prev_mu, prev)?;
                let why = if confirmed { None } else { self.unresolved(&roots) };
                if why.is_none() || !self.raise(&roots) {
                    return Ok((roots, why));
                }
            }
        };
        let (first, why) = trusted(mus[0], mus[0], &[])?;
        let mut prev = first.clone();
        // (the sample where the roots stop being trustworthy, and why)
        let mut stop = why.map(|why| (mus[0], why));
        // d(tau_k)/d(mu) at most: 1 for a delay written `t - tau`, 2 where `t - 2*tau`
        let rate = info.delay_rate(self.index);
        let mut steps = 0usize;
        'samples: for w in mus.windows(2) {
            // in a delay, steps of at most MAX_TURN radians of the fastest root
            // near the axis: its factor exp(-lambda tau) turns by omega * rate per
            // unit of the parameter, and two crossings of opposite sense inside one step
            // would cancel in the unstable count
            let mut a = w[0];
            while a < w[1] && stop.is_none() {
                let fastest = fastest_near_axis(&prev, a);
                let b = match fastest {
                    Some(omega) if rate > 0.0 && (w[1] - a) * omega * rate > MAX_TURN => a + MAX_TURN / (omega * rate),
                    _ => w[1],
                };
                steps += 1;
                if steps > MAX_STEPS {
                    let omega = fastest.unwrap_or(0.0);
                    stop = Some((
                        a,
                        format!(
                            "following every crossing (one each {:.4} of {name}: the fastest root near the axis turns at {omega:.4} rad/s) takes more than {MAX_STEPS} samples",
                            2.0 * std::f64::consts::PI / omega
                        ),
                    ));
                    break 'samples;
                }
                let (next, why) = trusted(b, a, &prev)?;
                stop = why.map(|why| (b, why));
                if stop.is_some() {
                    break 'samples;
                }
                self.scan(a, b, &prev, &next, 0, &mut found)?;
                if first_only && !found.is_empty() {
                    break 'samples;
                }
                prev = next;
                a = b;
            }
        }
        if let Some((at, why)) = stop {
            // beyond here the count of unstable roots cannot be trusted: say so
            found.sort_by(|a, b| a.critical.total_cmp(&b.critical));
            let mut list: Vec<String> = found.iter().take(12).map(|h| format!("{:.9}", h.critical)).collect();
            if found.len() > 12 {
                list.push(format!("... ({} in all, the highest {:.9})", found.len(), found[found.len() - 1].critical));
            }
            return Err(HopfError::Unresolved {
                param: name,
                at,
                nodes: self.resolution().nodes,
                count: self.resolution().count,
                why,
                found: if list.is_empty() { "none".into() } else { list.join(", ") },
            });
        }
        if found.is_empty() {
            let lead = |r: &[crate::analysis::spectrum::Root]| r.first().map(|r| r.lambda).unwrap_or_default();
            let (l0, l1) = (lead(&first), lead(&prev));
            let side = match (l0.re < 0.0, l1.re < 0.0) {
                (true, true) => "stays stable throughout".to_string(),
                (false, false) => "stays unstable throughout".to_string(),
                _ => "crosses the imaginary axis as a real root (no Hopf point)".to_string(),
            };
            return Err(HopfError::NoCrossing {
                param: name,
                lo,
                hi,
                side,
                at_lo: format!("{:.6} {:+.6}i", l0.re, l0.im),
                at_hi: format!("{:.6} {:+.6}i", l1.re, l1.im),
            });
        }
        found.sort_by(|a, b| a.critical.total_cmp(&b.critical));
        Ok(found)
    }

    /// The rightmost roots at `mu`: for a delay model those at a nearby
    /// parameter `(prev_mu, prev)` followed by Newton on the characteristic
    /// equation, in 1, 4 or 16 steps, or else those of a coarse collocation
    /// ([`COARSE_NODES`]) refined by Newton, confirmed complete to the right
    /// of a line by the argument principle ([`complete`]); where that fails
    /// (or without a positive delay, or with tracking off), the collocation
    /// eigenvalues at the full resolution. With whether they were confirmed.
    fn roots_at(&self, mu: f64, prev_mu: f64, prev: &[Root]) -> Result<(Vec<Root>, bool), HopfError> {
        let opts = self.resolution();
        let lin = self.lin(mu)?;
        if !(self.tracking && lin.delays.iter().any(|&t| t > 0.0)) {
            return Ok((lin.roots(opts), false));
        }
        if !roots::countable(&lin) {
            // too large to count: the coarse collocation where Newton moves its
            // roots by less than 1e-9 of their size, else the full one
            if opts.nodes > COARSE_NODES {
                let roots = lin.roots(SpectrumOptions { nodes: COARSE_NODES, count: opts.count });
                if roots.len() == opts.count && roots.iter().take(2).all(|r| r.error <= 1e-9 * r.lambda.norm().max(1.0))
                {
                    return Ok((roots, false));
                }
            }
            return Ok((lin.roots(opts), false));
        }
        if !prev.is_empty() {
            for pieces in [1usize, 4, 16] {
                let mut roots = Some(prev.to_vec());
                for k in 1..=pieces {
                    let Some(from) = roots.take() else { break };
                    roots = if k == pieces {
                        track(&lin, &from)
                    } else {
                        track(&self.lin(prev_mu + (mu - prev_mu) * k as f64 / pieces as f64)?, &from)
                    };
                }
                let Some(mut roots) = roots else { continue };
                if complete(&lin, &mut roots) {
                    return Ok((roots, true));
                }
                // shorter steps help a root Newton lost, not one never followed
                if roots.len() >= prev.len() {
                    break;
                }
            }
        }
        if opts.nodes > COARSE_NODES {
            let mut roots = lin.roots(SpectrumOptions { nodes: COARSE_NODES, count: opts.count });
            roots.retain(|r| r.error.is_finite());
            if complete(&lin, &mut roots) {
                return Ok((roots, true));
            }
        }
        Ok((lin.roots(opts), false))
    }

    /// Why the computed roots at a sample cannot be trusted for counting, if
    /// they cannot: a leading root whose collocation error estimate is large
    /// (the delay is too long for the nodes), or every computed root unstable
    /// (more may be).
    fn unresolved(&self, roots: &[crate::analysis::spectrum::Root]) -> Option<String> {
        let opts = self.resolution();
        for r in roots.iter().take(2) {
            let rel = r.error / r.lambda.norm().max(1.0);
            if rel.is_finite() && rel > 1e-6 {
                return Some(format!(
                    "the collocation error of the root {:.4} {:+.4}i is {rel:.1e}",
                    r.lambda.re, r.lambda.im
                ));
            }
        }
        if roots.len() == opts.count && roots.iter().all(|r| r.lambda.re > 0.0) {
            return Some(format!("all {} computed roots are unstable", roots.len()));
        }
        None
    }

    /// The crossings in `(a, b)` between the roots `ra` at `a` and `rb` at
    /// `b`: each complex root of either list followed by Newton to the other
    /// end (a root that crossed is in the list that saw it, whichever that
    /// is); the interval is halved where the unstable count changes by more
    /// than the crossings found explain.
    fn scan(
        &self,
        a: f64,
        b: f64,
        ra: &[Root],
        rb: &[Root],
        depth: usize,
        found: &mut Vec<HopfPoint>,
    ) -> Result<(), HopfError> {
        let unstable = |r: &[Root]| {
            r.iter().map(|x| if x.lambda.re > 0.0 { 1 + (x.lambda.im > 0.0) as i64 } else { 0 }).sum::<i64>()
        };
        let change = unstable(rb) - unstable(ra);
        let is_real = |l: C64| l.im.abs() <= 1e-6 * l.norm().max(1e-9);
        // (made only for a root without a clear partner at the other end)
        let (lin_a, lin_b) = (std::cell::OnceCell::new(), std::cell::OnceCell::new());
        // the crossings met here: Hopf (critical value, +-2 to the unstable
        // count) and real (the real root at b, +-1)
        let mut here: Vec<(f64, i64)> = Vec::new();
        let mut real: Vec<(f64, i64)> = Vec::new();
        let from_a = ra.iter().map(|r| (r.lambda, (&lin_b, b), ra, rb, true));
        let from_b = rb.iter().map(|r| (r.lambda, (&lin_a, a), rb, ra, false));
        for (l0, other, own, theirs, forward) in from_a.chain(from_b) {
            // the same root at the other end: its unambiguous nearest there,
            // else (and always for the one met from both ends) by Newton
            let paired = partner(l0, own, theirs);
            if paired.is_some() && !forward {
                continue;
            }
            let l1 = match paired {
                Some(l1) => Some(l1),
                None => {
                    let (cell, at) = other;
                    if cell.get().is_none() {
                        let _ = cell.set(self.lin(at)?);
                    }
                    cell.get().and_then(|lin: &Linearization| lin.refine(l0))
                }
            };
            let Some(l1) = l1.filter(|l1| l1.is_finite() && (l1 - l0).norm() <= 0.25 * l0.norm().max(1.0)) else {
                continue;
            };
            if l0.re.signum() == l1.re.signum() {
                continue;
            }
            let (la, lb) = if forward { (l0, l1) } else { (l1, l0) };
            if is_real(l0) && is_real(l1) {
                // a real root crossing: no Hopf point, but it explains a change of 1
                if !real.iter().any(|&(r, _)| (r - lb.re).abs() <= 1e-9 * lb.re.abs().max(1e-9)) {
                    real.push((lb.re, if lb.re > 0.0 { 1 } else { -1 }));
                }
                continue;
            }
            if is_real(l0) || l1.im <= 0.0 {
                continue;
            }
            // a bracket in which tracking switched roots does not converge: it is subdivided
            let Ok((mu, omega)) = self.crossing(a, b, la, lb) else { continue };
            let same = |c: f64| (c - mu).abs() < 1e-7 * mu.abs().max(1e-9);
            if here.iter().any(|&(c, _)| same(c)) {
                continue;
            }
            here.push((mu, if lb.re > 0.0 { 2 } else { -2 }));
            if !found.iter().any(|f| same(f.critical)) {
                found.push(self.normal_form(mu, omega)?);
            }
        }
        let explained: i64 = here.iter().chain(&real).map(|h| h.1).sum();
        // subdivided where the unstable count changes by other than the crossings found
        if depth < 14 && change != explained {
            let mid = 0.5 * (a + b);
            let (rm, _) = self.roots_at(mid, a, ra)?;
            self.scan(a, mid, ra, &rm, depth + 1, found)?;
            self.scan(mid, b, &rm, rb, depth + 1, found)?;
        }
        Ok(())
    }

    /// Newton on `Re lambda(mu) = 0` from a bracket: the critical value and
    /// the frequency.
    fn crossing(&self, a: f64, b: f64, la: C64, lb: C64) -> Result<(f64, f64), HopfError> {
        let name = self.model.info().params[self.index].name.to_string();
        // the step of d lambda / d mu's forward difference: 1e-7 of the bracket
        // or of mu (the difference is needed to 1e-7 only: Newton's rate is then
        // still 1e-7 per step once close)
        let h = 1e-7 * (b - a).abs().max(1e-7 * a.abs().max(b.abs()));
        let (mut a, mut b, mut la) = (a, b, la);
        let mut mu = a - la.re * (b - a) / (lb.re - la.re);
        let mut lambda = la + (lb - la) * ((mu - a) / (b - a));
        for _ in 0..60 {
            crate::dynamics::interrupt::check();
            // lambda from the previous iterate is the Newton guess at the new mu
            let lin = self.lin(mu)?;
            lambda = lin.refine(lambda).ok_or_else(|| HopfError::Refinement(name.clone(), mu))?;
            let ahead = self.lin(mu + h)?.refine(lambda).ok_or_else(|| HopfError::Refinement(name.clone(), mu))?;
            let dl = (ahead - lambda) / h;
            // keep the bracket
            if lambda.re.signum() == la.re.signum() {
                a = mu;
                la = lambda;
            } else {
                b = mu;
            }
            // mu is the crossing (also when it is a sample, e.g. exactly 0: the
            // safeguarded step below would move it to the bracket's middle)
            if lambda.re.abs() < 1e-13 * lambda.norm() {
                break;
            }
            let mut next = mu - lambda.re / dl.re;
            if !(next > a.min(b) && next < a.max(b) && next.is_finite()) {
                next = 0.5 * (a + b);
            }
            let done = (next - mu).abs() <= 1e-14 * mu.abs().max(1e-12);
            mu = next;
            if done {
                break;
            }
        }
        let lin = self.lin(mu)?;
        let lambda = lin.refine(lambda).ok_or_else(|| HopfError::Refinement(name.clone(), mu))?;
        if !(mu >= a.min(b) && mu <= a.max(b)) || lambda.re.abs() > 1e-9 * lambda.norm() {
            return Err(HopfError::Refinement(name, mu));
        }
        Ok((mu, lambda.im.abs()))
    }

    /// The normal form at a Hopf point `mu` with frequency `omega`.
    pub fn normal_form(&self, mu: f64, omega: f64) -> Result<HopfPoint, HopfError> {
        let model = self.model;
        let info = model.info();
        let p = with(&self.base, self.index, mu);
        let lin = self.lin(mu)?;
        let lambda = C64::new(0.0, omega);
        let (q, pv, dl) = self.eigen(&lin, mu, lambda)?;
        let x = at_rest(model, &p)?;
        let c1 = cubic_coefficient(model, &p, &x, &lin, omega, &q, &pv)?;
        let n = info.n_states();
        let degenerate = !(c1.re.abs() > 1e-10 * c1.norm());
        let amp_scale = if degenerate { f64::NAN } else { (dl.re / c1.re).abs().sqrt() };
        let amplitude: Vec<f64> = (0..n).map(|i| 2.0 * q[i].norm() * amp_scale).collect();
        let above = -c1.re / dl.re > 0.0;
        let omega1 = if degenerate { f64::NAN } else { dl.im - c1.im * dl.re / c1.re };
        let two_pi = 2.0 * std::f64::consts::PI;
        Ok(HopfPoint {
            param: info.params[self.index].name.to_string(),
            param_index: self.index,
            critical: mu,
            omega,
            dlambda: dl,
            c1,
            l1: c1.re / omega,
            direction: if degenerate {
                Direction::Degenerate
            } else if c1.re < 0.0 {
                Direction::Supercritical
            } else {
                Direction::Subcritical
            },
            above,
            amplitude,
            period: two_pi / omega,
            period_slope: -two_pi / (omega * omega) * omega1,
            equilibrium: x,
            q: q.iter().copied().collect(),
            p: pv.iter().copied().collect(),
            params: p,
        })
    }
}

//! The collocation nodes of a branch's Floquet multipliers, chosen by an
//! error estimate rather than fixed.
//!
//! Chebyshev collocation converges geometrically in the nodes, so from
//! the changes of the multipliers between `N/2`, `2N/3` and `N` nodes the
//! rate of convergence is estimated, and with it the error at `N`
//! ([`estimate`]); the two coarser runs cost about a quarter of the one at
//! `N` (the work grows as the third to fourth power of the nodes). How many
//! nodes an orbit needs depends on how fast its Floquet modes vary over the
//! delay interval, which changes slowly along a branch, so the branch is
//! checked at a few orbits, its *witnesses*: four spread evenly over it,
//! the orbit of the longest period, the one of most harmonics and the two
//! orbits on either side of every change of stability. Where a witness's
//! estimate exceeds the tolerance and [`FLOOR_RATIO`] times its trivial
//! multiplier's distance from 1, the whole branch is computed once more at
//! the nodes its rate predicts (where that is at most `max_nodes`) and
//! checked again.
//!
//! The collocation is not the only error: the orbit's own and the time
//! stepping's show in the trivial multiplier's distance from 1, which more
//! nodes do not remove. The reported error is the larger of the two. On
//! aero_lift's slow orbit (t_d = 34 ms, T = 1.6 s, 63 harmonics, the last
//! of its branch in t_p over [8.8, 9.5] ms) the trivial multiplier is
//! 3.4e-8 from 1 at 24 nodes and 7.6e-9 at 36, and the leading multiplier
//! changes by 2.8e-8 from 24 to 36 nodes and by 1.5e-8 from 36 to 54: there
//! the nodes are not what limits it.

use super::{analyse_all, analysed, BranchError, End, Options, OrbitPoint, Raw};
use crate::analysis::hopf::HopfPoint;
use crate::dynamics::model::{Model, C64};

/// The largest nontrivial multipliers of each orbit that are reported and
/// whose error is estimated (besides the trivial one).
pub const REPORTED: usize = 6;

/// Witnesses spread evenly over the branch (its first and last orbit among them).
const SPREAD: usize = 4;

/// How a branch's multipliers were resolved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Chebyshev nodes of every orbit's multipliers (0: none computed).
    pub nodes: usize,
    /// The estimated error of the trivial multiplier and the [`REPORTED`]
    /// largest others (absolute, relative above modulus 1) over the
    /// witnesses: the larger of the collocation's ([`estimate`]) and the
    /// trivial multiplier's distance from 1. None where nothing was
    /// compared (no multipliers, no delays, or `max_nodes` not above `nodes`).
    pub error: Option<f64>,
    /// Orbits compared (the witnesses).
    pub checked: usize,
    /// Whether `error` is within the tolerance (true where nothing was compared).
    pub met: bool,
    /// The largest distance of the trivial multiplier from 1 over the
    /// witnesses: an error more nodes do not remove (the orbit's own and
    /// the time stepping's).
    pub floor: f64,
}

/// A witness asks for more nodes only where its collocation error is above
/// this many times its trivial multiplier's distance from 1. On aero_lift's
/// branches by their homoclinic ends the trivial multiplier is up to 6e-6
/// from 1, and the changes between node counts shrink so slowly there that
/// they asked for 189 and 434 nodes: the error is the orbit's, not the
/// collocation's.
pub const FLOOR_RATIO: f64 = 10.0;

/// The largest distance from each of the [`REPORTED`] largest nontrivial
/// multipliers of `a` (and its trivial one) to the nearest of `b`'s, relative
/// to its modulus where that exceeds 1 (a multiplier of 1e3 near a homoclinic
/// orbit is as exact as its digits).
fn change(a: &OrbitPoint, b: &OrbitPoint) -> f64 {
    let nearest =
        |z: &C64| b.multipliers.iter().map(|w| (w - z).norm()).fold(f64::INFINITY, f64::min) / z.norm().max(1.0);
    a.multipliers.iter().take(REPORTED).map(nearest).fold((a.trivial - b.trivial).norm(), f64::max)
}

/// The witnesses of `points` (indices, ascending): spread evenly, the
/// longest period, the most harmonics, and both sides of every change in the
/// number of multipliers outside the unit circle. Orbits whose multipliers
/// are not reliable (a nearly singular variational equation) are left out.
fn witnesses(points: &[OrbitPoint]) -> Vec<usize> {
    let ok: Vec<usize> = (0..points.len()).filter(|&i| points[i].reliable).collect();
    let Some(&last) = ok.last() else {
        return Vec::new();
    };
    let mut w: Vec<usize> = (0..SPREAD).map(|k| ok[k * (ok.len() - 1) / (SPREAD - 1)]).collect();
    w.push(last);
    let by =
        |f: &dyn Fn(&OrbitPoint) -> f64| ok.iter().copied().max_by(|&i, &j| f(&points[i]).total_cmp(&f(&points[j])));
    w.extend(by(&|o| o.response.period()));
    w.extend(by(&|o| o.response.harmonics as f64));
    let outside = |o: &OrbitPoint| o.multipliers.iter().filter(|z| z.norm() > 1.0).count();
    for pair in ok.windows(2) {
        if outside(&points[pair[0]]) != outside(&points[pair[1]]) {
            w.extend_from_slice(pair);
        }
    }
    w.sort_unstable();
    w.dedup();
    w
}

/// The two coarser counts a count `n` is compared with: `n/2` and `2n/3`.
fn coarser(n: usize) -> [usize; 2] {
    [(n / 2).max(2), (2 * n / 3).max(3)]
}

/// A witness's collocation error at `n` nodes from its changes `d0` (from `n/2` to
/// `2n/3` nodes) and `d1` (from `2n/3` to `n`), and the nodes it needs for
/// `tol`: where the changes shrink, geometrically with the rate
/// `r = (d1/d0)^(1/(2n/3 - n/2))` a node, the error at `n` is about
/// `d1 r^(n - 2n/3)`; where they do not, the collocation is not what limits
/// the multipliers and `d1` is the estimate (and no more nodes are asked).
fn estimate(n: usize, d: [f64; 2], tol: f64) -> (f64, Option<usize>) {
    let [c0, c1] = coarser(n);
    let [d0, d1] = d;
    if !(d1 < d0 && d1 > 0.0 && c1 > c0 && n > c1) {
        return (d1, None);
    }
    let rate = (d1 / d0).powf(1.0 / (c1 - c0) as f64);
    let e = d1 * rate.powf((n - c1) as f64);
    if e <= tol {
        return (e, None);
    }
    let more = ((tol / e).ln() / rate.ln()).ceil().max(1.0) as usize;
    (e, Some(n + more))
}

/// The orbits of `raws` with their multipliers at the nodes the witnesses
/// need for `opts.tolerance`, from `opts.nodes` up to `opts.max_nodes`; the
/// end of the branch as [`analysed`] gives it.
pub(super) fn resolved(
    model: &dyn Model,
    hopf: &HopfPoint,
    raws: &[Raw],
    opts: &Options,
    end: Option<End>,
) -> Result<(Vec<OrbitPoint>, Option<End>, Resolution), BranchError> {
    let mut nodes = opts.nodes;
    let (mut points, mut last_end) = analysed(model, hopf, raws, nodes, end.clone())?;
    let unchecked = Resolution { nodes, error: None, checked: 0, met: true, floor: 0.0 };
    if nodes < 6 || model.info().delays.is_empty() || opts.max_nodes <= nodes {
        return Ok((points, last_end, unchecked));
    }
    let (p, index) = (&hopf.params, hopf.param_index);
    let mut raised = false;
    loop {
        let w = witnesses(&points);
        if w.is_empty() {
            return Ok((points, last_end, unchecked));
        }
        let sample: Vec<Raw> = w.iter().map(|&i| raws[i].clone()).collect();
        let [c0, c1] = coarser(nodes).map(|c| analyse_all(model, p, index, &sample, c));
        let (mut error, mut floor, mut needed) = (0.0f64, 0.0f64, nodes);
        for (k, &i) in w.iter().enumerate() {
            let o = &points[i];
            let (e, more) = match (&c0[k], &c1[k]) {
                (Ok(a), Ok(b)) => estimate(nodes, [change(b, a), change(o, b)], opts.tolerance),
                _ => (f64::INFINITY, None),
            };
            let defect = (o.trivial - 1.0).norm();
            (error, floor) = (error.max(e).max(defect), floor.max(defect));
            // more nodes only where the collocation's error stands out of the
            // orbit's own and the count it asks for is within reach (a rate
            // near 1 is the floor's noise, not a convergence)
            if let Some(m) = more.filter(|&m| e > FLOOR_RATIO * defect && m <= opts.max_nodes) {
                needed = needed.max(m);
            }
        }
        let checked = w.len();
        let met = error <= opts.tolerance;
        // raised once: the count predicted by the witnesses' rates, checked again
        if met || raised || needed <= nodes {
            return Ok((points, last_end, Resolution { nodes, error: Some(error), checked, met, floor }));
        }
        raised = true;
        nodes = needed;
        (points, last_end) = analysed(model, hopf, raws, nodes, end.clone())?;
    }
}

#[cfg(test)]
mod tests {
    use super::{coarser, estimate};

    /// Errors `e(n) = C rho^n` of a geometric convergence: the changes
    /// between `n/2`, `2n/3` and `n` give `e(n)` (from above, by at most 3
    /// for the slowest rate here), and the nodes asked for meet the
    /// tolerance; changes that do not shrink ask for none.
    #[test]
    fn the_estimate_follows_a_geometric_convergence() {
        for (c, rho) in [(1.0, 0.5), (3e-2, 0.7), (10.0, 0.3)] {
            let e = |n: usize| c * f64::powi(rho, n as i32);
            for n in [12usize, 24, 36] {
                let [c0, c1] = coarser(n);
                let d = [e(c0) - e(c1), e(c1) - e(n)];
                let (est, more) = estimate(n, d, 1e-9);
                // from above where the convergence is slow (the changes are not the errors)
                assert!(est >= e(n) && est <= 3.0 * e(n), "n = {n}: {est:e} against {:e}", e(n));
                match more {
                    Some(m) => assert!(e(m) <= 1e-9 && est > 1e-9, "{m} nodes: {:e}", e(m)),
                    None => assert!(e(n) <= 1e-9, "{n}: {:e}", e(n)),
                }
            }
        }
        assert_eq!(estimate(24, [1e-8, 2e-8], 1e-9), (2e-8, None));
    }
}

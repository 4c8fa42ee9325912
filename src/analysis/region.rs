//! Stability over parameter grids, in parallel (rayon): the stable region of
//! the equilibrium in a plane of two parameters (Hu et al. 2020, Fig. 2) and
//! the critical delay as a function of a gain (Wang et al. 2007, Fig. 2).

use rayon::prelude::*;

use crate::analysis::hopf::Tracker;
use crate::analysis::spectrum::{Linearization, Root, SpectrumOptions};
use crate::dynamics::model::Model;
use crate::dynamics::params::{with, UnknownName};

/// Points `(x, y)` of a curve, `None` where `y` does not exist.
pub type Curve = Vec<(f64, Option<f64>)>;

fn index(model: &dyn Model, name: &str) -> Result<usize, UnknownName> {
    model.info().param(name)
}

/// The first Hopf crossing of `delay` in `(0, tau_max]` for each value of
/// `gain` (None where the equilibrium has no such crossing).
pub fn critical_delay_curve(
    model: &dyn Model,
    base: &[f64],
    gain: &str,
    values: &[f64],
    delay: &str,
    tau_max: f64,
) -> Result<Curve, UnknownName> {
    let gi = index(model, gain)?;
    index(model, delay)?;
    Ok(values
        .par_iter()
        .map(|&g| {
            let p = with(base, gi, g);
            let tc = Tracker::new(model, &p, delay)
                .ok()
                .and_then(|t| t.crossings(tau_max * 1e-3, tau_max, 30).ok())
                .map(|hs| hs[0].critical);
            (g, tc)
        })
        .collect())
}

/// Whether the equilibrium is asymptotically stable on a grid of two
/// parameters (rows: `ys`, columns: `xs`), by the rightmost characteristic root.
pub fn stability_region(
    model: &dyn Model,
    base: &[f64],
    x: &str,
    xs: &[f64],
    y: &str,
    ys: &[f64],
) -> Result<Vec<Vec<bool>>, UnknownName> {
    let (xi, yi) = (index(model, x)?, index(model, y)?);
    Ok(ys
        .par_iter()
        .map(|&yv| {
            xs.iter()
                .map(|&xv| {
                    let p = with(&with(base, xi, xv), yi, yv);
                    rightmost(model, &p).is_some_and(|r| r.lambda.re < 0.0)
                })
                .collect()
        })
        .collect())
}

/// The rightmost characteristic root of the equilibrium at parameters `p`
/// (24 Chebyshev nodes, Newton-refined), `None` where the equilibrium or its
/// linearisation does not exist: the one verdict of every stability chart and
/// sweep, so that they agree point for point.
pub fn rightmost(model: &dyn Model, p: &[f64]) -> Option<Root> {
    Linearization::of(model, p).ok()?.roots(SpectrumOptions { nodes: 24, count: 2 }).into_iter().next()
}

/// `n` evenly spaced values in `[lo, hi]`.
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| lo + (hi - lo) * k as f64 / (n - 1).max(1) as f64).collect()
}

//! The stability of the equilibrium at one set of parameters (`maglev
//! analyze stability`, `maglev.stability`, every stability chart and sweep).

use serde::Serialize;

use super::{pair, AnalysisError};
use crate::analysis::region;
use crate::dynamics::model::Model;

/// The equilibrium's verdict by its rightmost characteristic root
/// ([`region::rightmost`]).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StabilitySummary {
    /// The rightmost characteristic root `[re, im]`, 1/s and rad/s; `None`
    /// where the equilibrium does not exist.
    pub rightmost: Option<[f64; 2]>,
    /// Whether the rightmost root lies in the open left half-plane.
    pub stable: bool,
}

/// Whether the equilibrium is stable on the grid `xs` x `ys` of the
/// parameters `x` and `y` (rows: `ys`), every core at once: the chart a
/// sweep of [`run`] over the same grid reproduces point for point.
pub fn region(
    model: &dyn Model,
    p: &[f64],
    (x, xs): (&str, &[f64]),
    (y, ys): (&str, &[f64]),
) -> Result<Vec<Vec<bool>>, AnalysisError> {
    let info = model.info();
    super::spectral_size(info)?;
    for (field, name, values) in [("xs", x, xs), ("ys", y, ys)] {
        let q = &info.params[info.param(name)?];
        if let Some((k, v)) = values.iter().enumerate().find(|(_, v)| !q.admits(**v)) {
            let (min, max) = q.bounds();
            return Err(AnalysisError::invalid(
                &format!("{field}[{k}]"),
                format!("= {v} is not a value of {name}: finite within [{min}, {max}] {}", q.unit),
            ));
        }
    }
    Ok(region::stability_region(model, p, x, xs, y, ys)?)
}

/// The stability of the equilibrium of `model` at parameters `p`; a model
/// too large for the spectrum is refused by its size ([`super::spectral_size`]).
pub fn run(model: &dyn Model, p: &[f64]) -> Result<StabilitySummary, AnalysisError> {
    super::spectral_size(model.info())?;
    let r = region::rightmost(model, p);
    Ok(StabilitySummary { rightmost: r.as_ref().map(|r| pair(r.lambda)), stable: r.is_some_and(|r| r.lambda.re < 0.0) })
}

//! The stability margins of an equilibrium at one set of parameters: the
//! real part of its rightmost characteristic root, and for each delay the
//! smallest value of that delay (the other parameters as set) at which the
//! equilibrium loses stability. The numbers of `maglev analyze stability`
//! ([`region::rightmost`]) and of `maglev analyze critical-delay` (the first
//! crossing of [`Tracker::first_crossing`]), and what an FMU reports as its
//! `stability.*` outputs.

use crate::analysis::hopf::{HopfError, Tracker};
use crate::analysis::region;
use crate::dynamics::dde::limits;
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// Where a delay makes the equilibrium lose stability.
#[derive(Clone, Debug, PartialEq)]
pub enum DelayMargin {
    /// It loses stability at this value of the delay, s (a Hopf crossing).
    At(f64),
    /// It stays stable over the whole range of the delay, or the delay does
    /// not enter the linearisation at these parameters.
    Never,
    /// It is unstable already at the lowest value of the delay (this value, s).
    Unstable(f64),
    /// It cannot be told: why (the spectral method cannot follow the roots
    /// that far, say).
    Unknown(String),
}

impl DelayMargin {
    /// The margin as one number, s: the critical value, `+inf` for
    /// [`Never`](DelayMargin::Never), the lowest value for
    /// [`Unstable`](DelayMargin::Unstable), NaN for
    /// [`Unknown`](DelayMargin::Unknown) (whose reason the caller reports).
    pub fn value(&self) -> f64 {
        match self {
            DelayMargin::At(d) | DelayMargin::Unstable(d) => *d,
            DelayMargin::Never => f64::INFINITY,
            DelayMargin::Unknown(_) => f64::NAN,
        }
    }
}

/// The samples of the scan (those of `maglev analyze critical-delay`).
pub const SAMPLES: usize = 40;

/// The range a delay's margin is sought in: its declared bounds, within the
/// delays the integrator takes ([`limits::DELAY`], 0 included).
pub fn delay_range(model: &dyn Model, param: usize) -> (f64, f64) {
    let q = &model.info().params[param];
    let (lo, hi) = q.bounds();
    (lo.max(0.0), hi.min(limits::DELAY.1))
}

/// The real part of the rightmost characteristic root of the equilibrium at
/// `p`, 1/s; `None` where the equilibrium or its linearisation does not exist.
pub fn rightmost(model: &dyn Model, p: &[f64]) -> Option<f64> {
    region::rightmost(model, p).map(|r| r.lambda.re)
}

/// The margin of the delay `param` (an index into the parameters) at `p`:
/// the smallest value in [`delay_range`] at which the equilibrium, stable at
/// the range's lowest value, loses stability.
pub fn delay_margin(model: &dyn Model, p: &[f64], param: usize) -> DelayMargin {
    let info = model.info();
    let name = info.params[param].name;
    let (lo, hi) = delay_range(model, param);
    let at_lo = with(p, param, lo);
    let Some(root) = region::rightmost(model, &at_lo) else {
        return DelayMargin::Unknown(format!("no equilibrium or linearisation at {name} = {lo} s"));
    };
    if root.lambda.re >= 0.0 {
        return DelayMargin::Unstable(lo);
    }
    // a delay that does not enter the linearisation changes no root
    let enters = match crate::analysis::spectrum::Linearization::of(model, &at_lo) {
        Ok(lin) => info
            .delays
            .iter()
            .enumerate()
            .any(|(k, d)| d.factor(param) > 0.0 && lin.a.get(k + 1).is_some_and(|a| a.iter().any(|v| *v != 0.0))),
        _ => true,
    };
    if !enters || hi <= lo {
        return DelayMargin::Never;
    }
    let tracker = match Tracker::new(model, p, name) {
        Ok(t) => t,
        Err(e) => return DelayMargin::Unknown(e.to_string()),
    };
    match tracker.first_crossing(lo, hi, SAMPLES) {
        Ok(Some(h)) => DelayMargin::At(h.critical),
        Ok(None) => DelayMargin::Never,
        Err(e @ HopfError::Unresolved { .. }) => DelayMargin::Unknown(e.to_string()),
        Err(e) => DelayMargin::Unknown(e.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::models;

    /// wang2007: the critical delay is the paper's 0.0472784 s (sec. 5, with
    /// g = 9.8; the model file's g = 9.81 gives 0.0472906 s) whatever the delay
    /// is set to; a zero derivative gain takes the delay out of the loop.
    #[test]
    fn delayed_pd_margin_is_its_hopf_point() {
        let m = models::ALL.iter().copied().find(|m| m.info().name == "delayed_pd").unwrap();
        let info = m.info();
        let tau = info.param_index("tau").unwrap();
        for set in [0.01, 0.04, 0.05] {
            let p = with(&info.default_params(), tau, set);
            let DelayMargin::At(d) = delay_margin(m, &p, tau) else { panic!("{set}") };
            assert!((d - 0.0472906).abs() < 5e-7, "{set}: {d}");
        }
        let kd = info.param_index("kd").unwrap();
        let p = with(&info.default_params(), kd, 0.0);
        assert!(!matches!(delay_margin(m, &p, tau), DelayMargin::At(_)));
    }
}

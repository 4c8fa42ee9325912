//! The critical delay of a periodically forced delay model: the delay at
//! which its periodic response loses stability, the largest Floquet
//! multiplier reaching the unit circle (Wu, Zeng, Gao 2021, sec. 4 and
//! Table 2).
//!
//! At every trial delay the response is recomputed by harmonic balance
//! ([`crate::analysis::ihb::converged`]) and its multipliers by [`crate::analysis::floquet`]; the
//! crossing of `|mu|_max = 1` is bracketed on a grid and then refined by the
//! Illinois variant of regula falsi.

use crate::analysis::floquet::{Discretisation, FloquetError, Multipliers, PeriodicSystem};
use crate::analysis::ihb::{self, IhbError, Response};
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// Errors of the critical-delay search.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CriticalError {
    #[error("at {name} = {value} s: {source}")]
    Response { name: String, value: f64, source: IhbError },
    #[error(transparent)]
    Floquet(#[from] FloquetError),
    #[error("the forcing frequency {0} Hz must be positive and finite")]
    Frequency(f64),
}

/// The periodic response at parameters `p` and its Floquet multipliers.
#[derive(Clone, Debug)]
pub struct Stability {
    pub response: Response,
    pub multipliers: Multipliers,
}

impl Stability {
    pub fn stable(&self) -> bool {
        self.multipliers.spectral_radius() < 1.0
    }
}

/// The forced response of `model` at `p` (forcing frequency `p[f_index]`,
/// Hz; harmonics raised until the amplitude changes by less than 1e-9) and
/// its multipliers with the discretisation `d`.
pub fn stability(model: &dyn Model, p: &[f64], f_index: usize, d: Discretisation) -> Result<Stability, CriticalError> {
    let f = p[f_index];
    if !(f.is_finite() && f > 0.0) {
        return Err(CriticalError::Frequency(f));
    }
    let omega = 2.0 * std::f64::consts::PI * f;
    let response = ihb::converged(model, p, omega, 1e-9, 24).map_err(|source| CriticalError::Response {
        name: model.info().params[f_index].name.to_string(),
        value: f,
        source,
    })?;
    let multipliers = PeriodicSystem::of(model, p, &response).multipliers(d)?;
    Ok(Stability { response, multipliers })
}

/// A critical delay.
#[derive(Clone, Debug)]
pub struct Critical {
    /// The delay, s.
    pub delay: f64,
    /// The largest multiplier there (on the unit circle to `tol`).
    pub multiplier: crate::dynamics::model::C64,
    /// The response at the critical delay.
    pub response: Response,
    /// Floquet evaluations spent.
    pub evaluations: usize,
}

/// The smallest delay in `[lo, hi]` (index `delay` into the parameters,
/// s) at which the response's largest multiplier reaches 1, bracketed on
/// `samples` equal steps and refined to `tol` (s). `None` when the response
/// is stable (or unstable) over the whole range.
#[allow(clippy::too_many_arguments)]
pub fn critical_delay(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    delay: usize,
    lo: f64,
    hi: f64,
    samples: usize,
    tol: f64,
    d: Discretisation,
) -> Result<Option<Critical>, CriticalError> {
    let mut evaluations = 0;
    let mut g = |tau: f64| -> Result<(f64, Stability), CriticalError> {
        let q = with(p, delay, tau);
        evaluations += 1;
        let s = stability(model, &q, f_index, d)?;
        Ok((s.multipliers.spectral_radius() - 1.0, s))
    };
    let samples = samples.max(1);
    let (mut a, mut fa) = (lo, g(lo)?.0);
    let mut bracket = None;
    for k in 1..=samples {
        let b = lo + (hi - lo) * k as f64 / samples as f64;
        let fb = g(b)?.0;
        if fa < 0.0 && fb >= 0.0 {
            bracket = Some((a, fa, b, fb));
            break;
        }
        (a, fa) = (b, fb);
    }
    let Some((mut a, mut fa, mut b, mut fb)) = bracket else { return Ok(None) };
    // Illinois regula falsi on |mu|_max - 1
    let mut side = 0;
    let mut last = None;
    for _ in 0..60 {
        let c = if fb != fa { b - fb * (b - a) / (fb - fa) } else { 0.5 * (a + b) };
        let c = if c > a && c < b { c } else { 0.5 * (a + b) };
        let (fc, s) = g(c)?;
        last = Some((c, s));
        if fc < 0.0 {
            (a, fa) = (c, fc);
            if side == -1 {
                fb /= 2.0;
            }
            side = -1;
        } else {
            (b, fb) = (c, fc);
            if side == 1 {
                fa /= 2.0;
            }
            side = 1;
        }
        if b - a < tol || fc.abs() < 1e-12 {
            break;
        }
    }
    let (c, s) = last.expect("at least one refinement step");
    Ok(Some(Critical { delay: c, multiplier: s.multipliers.values[0], response: s.response, evaluations }))
}

/// Richardson extrapolation of a first-order method's result from
/// resolutions `n` (`at_n`) and `2n` (`at_2n`): `2 at_2n - at_n`.
pub fn richardson(at_n: f64, at_2n: f64) -> f64 {
    2.0 * at_2n - at_n
}

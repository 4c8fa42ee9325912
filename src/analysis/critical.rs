//! The critical delay of a periodically forced delay model: the delay at
//! which its periodic response loses stability, the largest Floquet
//! multiplier reaching the unit circle (Wu, Zeng, Gao 2021, sec. 4 and
//! Table 2).
//!
//! At every trial delay the response is recomputed by harmonic balance
//! ([`crate::analysis::harmonic::converged`]) and its multipliers by [`crate::analysis::floquet`]; the
//! crossing of `|mu|_max = 1` is bracketed on a grid and then refined by the
//! Illinois variant of regula falsi. The grid's verdicts, which need only
//! their sign, come from a coarse collocation wherever two coarse
//! resolutions agree to a tenth of the distance from 1; the refinement is
//! the full discretisation's.

use crate::analysis::floquet::{Discretisation, FloquetError, Multipliers, PeriodicSystem};
use crate::analysis::harmonic::{self, IhbError, Response};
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
    let response = response(model, p, f_index)?;
    let multipliers = PeriodicSystem::of(model, p, &response).multipliers(d)?;
    Ok(Stability { response, multipliers })
}

/// The forced response at `p` (harmonics raised until the amplitude changes
/// by less than 1e-9), the forcing frequency `p[f_index]` (Hz).
fn response(model: &dyn Model, p: &[f64], f_index: usize) -> Result<Response, CriticalError> {
    let f = p[f_index];
    if !(f.is_finite() && f > 0.0) {
        return Err(CriticalError::Frequency(f));
    }
    let omega = 2.0 * std::f64::consts::PI * f;
    harmonic::converged(model, p, omega, 1e-9, 24).map_err(|source| CriticalError::Response {
        name: model.info().params[f_index].name.to_string(),
        value: f,
        source,
    })
}

/// `|mu|max - 1` at `p` when a coarse Chebyshev collocation settles its sign:
/// with `max(4, nodes / 3)` and two more nodes, when the two agree to `e`
/// and the value is further than `10 e` (and 1e-6) from 0. None where that
/// does not settle it, or `d` is not a Chebyshev collocation of more than 8
/// nodes. The history of a short delay needs few nodes (the error falls like
/// `(tau |lambda|)^nodes`), and few nodes make the system small and the
/// history less stiff; the verdict near the crossing is `d`'s own.
fn verdict(model: &dyn Model, p: &[f64], response: &Response, d: Discretisation) -> Result<Option<f64>, CriticalError> {
    let Discretisation::Chebyshev { nodes } = d else { return Ok(None) };
    if nodes <= 8 {
        return Ok(None);
    }
    let coarse = (nodes / 3).max(4);
    let sys = PeriodicSystem::of(model, p, response);
    let rough = sys.multipliers(Discretisation::Chebyshev { nodes: coarse })?.spectral_radius();
    let finer = sys.multipliers(Discretisation::Chebyshev { nodes: coarse + 2 })?.spectral_radius();
    let e = (finer - rough).abs();
    let v = finer - 1.0;
    Ok((v.abs() > 10.0 * e && v.abs() > 1e-6).then_some(v))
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

/// What a critical-delay search looks for: the smallest value of the delay
/// (index `delay` into the parameters, s) in `range` at which the response
/// to the forcing frequency (index `forcing`, Hz) loses stability, bracketed
/// on `samples` equal steps (equal ratios over more than three decades) and
/// refined to `tol` (s), with the multipliers of discretisation `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Search {
    pub forcing: usize,
    pub delay: usize,
    pub range: (f64, f64),
    pub samples: usize,
    pub tol: f64,
    pub d: Discretisation,
}

/// The smallest delay of `search` at which the response's largest
/// multiplier reaches 1; `None` when the response is stable (or unstable)
/// over the whole range.
pub fn critical_delay(model: &dyn Model, p: &[f64], search: &Search) -> Result<Option<Critical>, CriticalError> {
    let Search { forcing: f_index, delay, range: (lo, hi), samples, tol, d } = *search;
    let evaluations = std::cell::Cell::new(0);
    let g = |tau: f64| -> Result<(f64, Stability), CriticalError> {
        let q = with(p, delay, tau);
        evaluations.set(evaluations.get() + 1);
        let s = stability(model, &q, f_index, d)?;
        Ok((s.multipliers.spectral_radius() - 1.0, s))
    };
    // the grid's verdicts need only their sign: by a coarse collocation where
    // it is clearly right (see `verdict`), else by `d` itself
    let sign = |tau: f64| -> Result<f64, CriticalError> {
        let q = with(p, delay, tau);
        let r = response(model, &q, f_index)?;
        if let Some(v) = verdict(model, &q, &r, d)? {
            return Ok(v);
        }
        evaluations.set(evaluations.get() + 1);
        let full = PeriodicSystem::of(model, &q, &r).multipliers(d)?.spectral_radius();
        Ok(full - 1.0)
    };
    let samples = samples.max(1);
    // over more than three decades the grid is geometric, as the equilibrium's
    // scan (hopf::Tracker::crossings): its first bracket then holds the first
    // crossing rather than one of many a coarse linear step spans
    let geometric = lo > 0.0 && hi / lo > 1e3;
    let at = |k: usize| {
        let s = k as f64 / samples as f64;
        if geometric {
            lo * (hi / lo).powf(s)
        } else {
            lo + (hi - lo) * s
        }
    };
    let (mut a, mut fa) = (lo, sign(lo)?);
    let mut bracket = None;
    for k in 1..=samples {
        let b = at(k);
        let fb = sign(b)?;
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
        crate::dynamics::interrupt::check();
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
    Ok(Some(Critical {
        delay: c,
        multiplier: s.multipliers.values[0],
        response: s.response,
        evaluations: evaluations.get(),
    }))
}

/// Richardson extrapolation of a first-order method's result from
/// resolutions `n` (`at_n`) and `2n` (`at_2n`): `2 at_2n - at_n`.
pub fn richardson(at_n: f64, at_2n: f64) -> f64 {
    2.0 * at_2n - at_n
}

#[cfg(test)]
mod tests {
    use super::{response, stability, verdict};
    use crate::analysis::floquet::Discretisation;
    use crate::dynamics::models;

    /// Wherever the coarse verdict speaks, its sign is that of the full
    /// 12-node collocation's `|mu|max - 1`, and its value is within a tenth
    /// of it (what the rule "further than 10 e from 0" claims): aero_lift under two forcings over 30 delays in [1e-4, 0.03] s, on
    /// both sides of the crossings (the full value is computed independently).
    #[test]
    fn coarse_verdicts_have_the_full_collocations_sign() {
        let m = models::find("aero_lift", Some("paper")).unwrap();
        let fi = m.info().param("f").unwrap();
        let d = Discretisation::Chebyshev { nodes: 12 };
        let (mut spoke, mut signs, mut worst) = (0, [0, 0], 0.0f64);
        for h in [5000.0, 25000.0] {
            for k in 0..30 {
                let tp = 1e-4 + (0.03 - 1e-4) * k as f64 / 29.0;
                let p = m.info().params_with(&[("H", h), ("f", 10.0), ("t_p", tp)]).unwrap();
                let Ok(full) = stability(m, &p, fi, d) else { continue };
                let full = full.multipliers.spectral_radius() - 1.0;
                if let Some(v) = verdict(m, &p, &response(m, &p, fi).unwrap(), d).unwrap() {
                    assert_eq!(v > 0.0, full > 0.0, "H = {h}, t_p = {tp}: coarse {v}, full {full}");
                    assert!((v - full).abs() < 0.1 * full.abs(), "H = {h}, t_p = {tp}: coarse {v}, full {full}");
                    spoke += 1;
                    worst = worst.max((v - full).abs() / full.abs());
                    signs[(v > 0.0) as usize] += 1;
                }
            }
        }
        println!(
            "the coarse verdict spoke at {spoke} of 60 delays (stable {}, unstable {}), off by {worst:.1e} of the value at most",
            signs[0],
            signs[1]
        );
        assert!(spoke > 40 && signs[0] > 5 && signs[1] > 5, "{spoke} {signs:?}");
    }
}

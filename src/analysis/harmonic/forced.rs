//! Periodic responses of a forced model: the harmonics raised until they
//! converge, sweeps over forcing frequencies, and arc-length continuation
//! along the frequency through folds.

use nalgebra::{DMatrix, DVector};

use super::balance::{coefficient_scales, column, finish, flat, solve, unflat, Balance, Extra};
use super::series::pad;
use super::{IhbError, Response};
use crate::analysis::continuation::{self, Curve, Evaluation, Flow, Options as ContinuationOptions};
use crate::dynamics::model::Model;
use crate::dynamics::params::with;

/// `n` harmonics reached from one, each solve started from the last (more
/// robust than starting with all of them from rest).
fn ramp(model: &dyn Model, p: &[f64], omega: f64, n: usize) -> Result<Response, IhbError> {
    let mut r = solve(model, p, omega, 1, None)?;
    for k in 2..=n {
        r = solve(model, p, omega, k, Some(&pad(&r, k)))?;
    }
    Ok(r)
}

/// Raises the number of harmonics from 1 until the amplitude of every state
/// changes by less than `tol` (relative), continuing each solve from the last.
pub fn converged(
    model: &dyn Model,
    p: &[f64],
    omega: f64,
    tol: f64,
    max_harmonics: usize,
) -> Result<Response, IhbError> {
    let mut prev: Option<Response> = None;
    let mut change = f64::INFINITY;
    for n in 1..=max_harmonics {
        let guess = prev.as_ref().map(|r| pad(r, n));
        let r = solve(model, p, omega, n, guess.as_deref())?;
        if let Some(pr) = &prev {
            change = r
                .amplitude
                .iter()
                .zip(&pr.amplitude)
                .map(|(a, b)| (a - b).abs() / a.abs().max(1e-300))
                .fold(0.0, f64::max);
            if change < tol {
                return Ok(r);
            }
        }
        prev = Some(r);
    }
    Err(IhbError::Harmonics(max_harmonics, change))
}

/// One point of a frequency sweep.
#[derive(Clone, Debug)]
pub struct SweepPoint {
    /// Forcing frequency, Hz.
    pub frequency: f64,
    pub response: Response,
}

/// Periodic responses along the forcing frequency `f` (Hz) of a model whose
/// parameter `f_index` is that frequency, each solve started from the
/// previous one (natural continuation; turning points need the arc-length
/// method of eq. (25), not done here).
pub fn sweep(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    frequencies: &[f64],
    harmonics: usize,
) -> Result<Vec<SweepPoint>, IhbError> {
    let mut out: Vec<SweepPoint> = Vec::new();
    for &f in frequencies {
        let q = with(p, f_index, f);
        let omega = 2.0 * std::f64::consts::PI * f;
        let guess = out.last().map(|s| s.response.coefficients.clone());
        let r = solve(model, &q, omega, harmonics, guess.as_deref())?;
        out.push(SweepPoint { frequency: f, response: r });
    }
    Ok(out)
}

/// Settings of the arc-length continuation.
#[derive(Clone, Copy, Debug)]
pub struct TraceOptions {
    /// Harmonics (fixed along the branch).
    pub harmonics: usize,
    /// First and largest step in scaled arc length (frequency scaled by the
    /// range, coefficients by their size at the start).
    pub step: f64,
    pub max_step: f64,
    /// Stop after this many points.
    pub max_points: usize,
}

impl Default for TraceOptions {
    fn default() -> Self {
        TraceOptions { harmonics: 4, step: 0.01, max_step: 0.05, max_points: 2000 }
    }
}

/// Amplitude-frequency curve of the periodic response from `f_lo` to `f_hi`
/// (Hz, the model's parameter `f_index`) by pseudo-arc-length continuation:
/// eq. (25), `K_mc Delta A = R + R_mc Delta omega`, closed by the
/// arc-length condition `t . (y - y_pred) = 0` on `y = (A, omega)` so that
/// the curve is followed through turning points, where the frequency
/// alone cannot parameterise it. `R_mc` (the residual's derivative in
/// `omega`, which also moves the forcing) is a central difference of the
/// residual; `K_mc` is assembled from the generated Jacobian.
pub fn trace(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    f_lo: f64,
    f_hi: f64,
    opts: TraceOptions,
) -> Result<Vec<SweepPoint>, IhbError> {
    use std::f64::consts::PI;
    let n = opts.harmonics;
    let curve = FrequencyCurve {
        bal: Balance::new(model, n),
        p,
        f_index,
        omega_scale: 2.0 * PI * (f_hi - f_lo).abs().max(1e-9),
    };
    let first = ramp(model, &with(p, f_index, f_lo), 2.0 * PI * f_lo, n)?;
    let a: Vec<DVector<f64>> = first.coefficients.iter().map(|v| DVector::from_column_slice(v)).collect();
    let start = curve.pack(&a, 2.0 * PI * f_lo);
    let dim = start.len();
    let dir = (f_hi - f_lo).signum();
    // the first tangent points towards f_hi
    let mut towards = DVector::<f64>::zeros(dim);
    towards[dim - 1] = dir * curve.omega_scale * curve.omega_scale;
    let copts = ContinuationOptions {
        step: opts.step,
        max_step: opts.max_step,
        max_points: opts.max_points,
        ..Default::default()
    };
    let points = continuation::follow(&curve, start, &towards, copts, |y| {
        let f = y[dim - 1] / (2.0 * PI);
        if (f - f_hi) * dir >= 0.0 || (f - f_lo) * dir < -(f_hi - f_lo).abs() {
            Flow::Stop
        } else {
            Flow::Continue
        }
    })
    .map_err(|e| match e {
        continuation::ContinuationError::Singular => IhbError::Singular,
        _ => IhbError::NoConvergence(f64::NAN, copts.iterations),
    })?;
    Ok(points
        .iter()
        .enumerate()
        .map(|(k, y)| {
            let (a, omega) = curve.unpack(y);
            let frequency = if k == 0 { f_lo } else { omega / (2.0 * PI) };
            SweepPoint { frequency, response: finish(model, omega, n, a) }
        })
        .collect())
}

/// The amplitude-frequency curve as a [`Curve`] in `y = (A, omega)`:
/// eq. (25)'s `[K_mc, R_mc]` as the Jacobian.
struct FrequencyCurve<'a, 'm> {
    bal: Balance<'m>,
    p: &'a [f64],
    f_index: usize,
    /// Scale of omega: the range, rad/s.
    omega_scale: f64,
}

impl FrequencyCurve<'_, '_> {
    fn pack(&self, a: &[DVector<f64>], omega: f64) -> DVector<f64> {
        let m = a.len() * self.bal.nb();
        let mut y = DVector::<f64>::zeros(m + 1);
        y.rows_mut(0, m).copy_from(&flat(a));
        y[m] = omega;
        y
    }

    fn unpack(&self, y: &DVector<f64>) -> (Vec<DVector<f64>>, f64) {
        let m = y.len() - 1;
        let nb = self.bal.nb();
        (unflat(&y.rows(0, m).into_owned(), m / nb, nb), y[m])
    }
}

impl Curve for FrequencyCurve<'_, '_> {
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
        let (a, omega) = self.unpack(y);
        if !(omega > 0.0) {
            return None;
        }
        let q = with(self.p, self.f_index, omega / (2.0 * std::f64::consts::PI));
        let e = self.bal.eval(&q, omega, &a, true);
        let m = y.len() - 1;
        let mut j = DMatrix::<f64>::zeros(m, m + 1);
        j.columns_mut(0, m).copy_from(&e.jac);
        let h = 1e-6 * omega.abs().max(1.0);
        let col = column(&self.bal, &q, omega, &a, Extra::Omega { forcing: Some(self.f_index) }, h);
        j.set_column(m, &col);
        Some(Evaluation { residual: e.r, jacobian: j, tolerance: 1e-11 * e.scale.max(1e-300) })
    }

    /// Each state's coefficients by their current size, omega by the range.
    fn scales(&self, y: &DVector<f64>) -> DVector<f64> {
        let (a, _) = self.unpack(y);
        let mut sc = DVector::<f64>::zeros(y.len());
        coefficient_scales(&a, &mut sc);
        sc[y.len() - 1] = self.omega_scale;
        sc
    }
}

/// [`trace`] with the number of harmonics chosen by a convergence check:
/// starting from `opts.harmonics`, raised by two until the point of largest
/// amplitude, re-solved with two more harmonics, changes no state's
/// amplitude by more than `tol` (relative); at most `max_harmonics`.
#[allow(clippy::too_many_arguments)]
pub fn trace_converged(
    model: &dyn Model,
    p: &[f64],
    f_index: usize,
    f_lo: f64,
    f_hi: f64,
    tol: f64,
    max_harmonics: usize,
    opts: TraceOptions,
) -> Result<Vec<SweepPoint>, IhbError> {
    let mut n = opts.harmonics.max(1);
    let mut change = f64::INFINITY;
    while n <= max_harmonics {
        let tr = trace(model, p, f_index, f_lo, f_hi, TraceOptions { harmonics: n, ..opts })?;
        let Some(big) = tr.iter().max_by(|a, b| a.response.amplitude[0].total_cmp(&b.response.amplitude[0])) else {
            return Ok(tr);
        };
        let q = with(p, f_index, big.frequency);
        let finer = solve(model, &q, big.response.omega, n + 2, Some(&pad(&big.response, n + 2)))?;
        change = finer
            .amplitude
            .iter()
            .zip(&big.response.amplitude)
            .map(|(a, b)| (a - b).abs() / a.abs().max(1e-300))
            .fold(0.0, f64::max);
        if change < tol {
            return Ok(tr);
        }
        n += 2;
    }
    Err(IhbError::Harmonics(max_harmonics, change))
}

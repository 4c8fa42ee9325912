//! Periodic orbits of autonomous models (ODE or delay): the frequency, and
//! along a branch the parameter, among the unknowns, the phase fixed by a
//! pinned coefficient.

use nalgebra::{DMatrix, DVector};

use super::balance::{column, finish, Balance, Extra};
use super::{IhbError, Response};
use crate::dynamics::model::Model;

/// Rotates the time origin so that the first harmonic of `state` is a pure cosine.
pub(crate) fn phase_shift(r: &Response, state: usize) -> Vec<DVector<f64>> {
    let n = r.harmonics;
    let c = &r.coefficients[state];
    let phi = c[n + 1].atan2(c[1]);
    r.coefficients
        .iter()
        .map(|v| {
            let mut w = DVector::from_column_slice(v);
            for k in 1..=n {
                let (cs, sn) = ((k as f64 * phi).cos(), (k as f64 * phi).sin());
                w[k] = v[k] * cs + v[n + k] * sn;
                w[n + k] = -v[k] * sn + v[n + k] * cs;
            }
            w
        })
        .collect()
}

/// Coefficients, angular frequency (rad/s) and parameters of a solution with
/// the frequency (and possibly a parameter) among the unknowns.
pub(crate) type FreeSolution = (Vec<DVector<f64>>, f64, Vec<f64>);

/// Newton on the balance with some coefficients pinned and `omega` and
/// possibly one parameter free; `pinned` are indices into the flattened
/// coefficients. Returns coefficients, omega and the parameter vector.
pub(crate) fn solve_free(
    bal: &Balance,
    p: &[f64],
    mut a: Vec<DVector<f64>>,
    mut omega: f64,
    pinned: &[usize],
    param: Option<usize>,
) -> Result<FreeSolution, IhbError> {
    let ns = bal.model.info().n_states();
    let nb = bal.nb();
    let free: Vec<usize> = (0..ns * nb).filter(|k| !pinned.contains(k)).collect();
    let mut q = p.to_vec();
    let mut last = f64::INFINITY;
    for _ in 0..40 {
        let e = bal.eval(&q, omega, &a, true);
        last = e.r.amax();
        if last <= 1e-11 * e.scale.max(1e-300) {
            return Ok((a, omega, q));
        }
        let cols = free.len() + 1 + usize::from(param.is_some());
        let mut j = DMatrix::<f64>::zeros(ns * nb, cols);
        for (c, &k) in free.iter().enumerate() {
            j.set_column(c, &e.jac.column(k));
        }
        j.set_column(
            free.len(),
            &column(bal, &q, omega, &a, Extra::Omega { forcing: None }, 1e-6 * omega.abs().max(1.0)),
        );
        if let Some(pi) = param {
            j.set_column(free.len() + 1, &column(bal, &q, omega, &a, Extra::Param(pi), 1e-6 * q[pi].abs().max(1e-6)));
        }
        if j.nrows() != j.ncols() {
            return Err(IhbError::Singular);
        }
        let d = j.lu().solve(&(-&e.r)).ok_or(IhbError::Singular)?;
        for (c, &k) in free.iter().enumerate() {
            a[k / nb][k % nb] += d[c];
        }
        omega += d[free.len()];
        if let Some(pi) = param {
            q[pi] += d[free.len() + 1];
        }
        if !(omega > 0.0) || q.iter().any(|v| !v.is_finite()) {
            return Err(IhbError::NoConvergence(last, 40));
        }
    }
    Err(IhbError::NoConvergence(last, 40))
}

/// A periodic orbit of an autonomous model (ODE or delay) by harmonic
/// balance with the frequency unknown (the `R_mc Delta omega` term of
/// eq. (25)) and the phase fixed by a zero sine coefficient of the first
/// harmonic of `state`. `guess` is a nearby response, e.g. fitted to a
/// simulation.
pub fn orbit(model: &dyn Model, p: &[f64], guess: &Response, state: usize) -> Result<Response, IhbError> {
    let n = guess.harmonics;
    let bal = Balance::new(model, n);
    let nb = bal.nb();
    let a = phase_shift(guess, state);
    let (a, omega, _) = solve_free(&bal, p, a, guess.omega, &[state * nb + n + 1], None)?;
    Ok(finish(model, omega, n, a))
}

/// The first-harmonic guess of the orbit near a Hopf point: the equilibrium
/// plus `amplitude * Re(q / q_state e^(i theta))`, so that `state` has the
/// cosine coefficient `amplitude` and no sine part.
pub fn hopf_guess(hopf: &crate::analysis::hopf::HopfPoint, state: usize, amplitude: f64, harmonics: usize) -> Response {
    let n = harmonics;
    let coefficients: Vec<Vec<f64>> = (0..hopf.q.len())
        .map(|i| {
            let r = hopf.q[i] / hopf.q[state];
            let mut c = vec![0.0; 2 * n + 1];
            c[0] = hopf.equilibrium[i];
            c[1] = amplitude * r.re;
            c[n + 1] = -amplitude * r.im;
            c
        })
        .collect();
    Response { omega: hopf.omega, harmonics: n, coefficients, amplitude: vec![], mean: vec![] }
}

/// One point of a branch of periodic orbits.
#[derive(Clone, Debug)]
pub struct BranchPoint {
    /// Value of the continuation parameter.
    pub param: f64,
    pub response: Response,
}

/// The branch of periodic orbits born at a Hopf point, continued in its
/// parameter with the first-harmonic amplitude of `state` as the control
/// increment (sec. 3: "we could choose the amplitude of a certain harmonic
/// ... as the control increment"): for each value in `amplitudes` (the
/// cosine coefficient of `state`, in its unit) the coefficients, the
/// frequency and the parameter are solved for. Started from the Hopf
/// eigenvector and the normal form's amplitude law.
pub fn branch(
    model: &dyn Model,
    hopf: &crate::analysis::hopf::HopfPoint,
    state: usize,
    amplitudes: &[f64],
    harmonics: usize,
) -> Result<Vec<BranchPoint>, IhbError> {
    let n = harmonics;
    let bal = Balance::new(model, n);
    let nb = bal.nb();
    let mut out: Vec<BranchPoint> = Vec::new();
    let mut prev: Option<(Vec<DVector<f64>>, f64, f64)> = None;
    for &amp in amplitudes {
        let (mut a, omega, mu) = match &prev {
            Some((a, w, mu)) => (a.clone(), *w, *mu),
            None => {
                let a: Vec<DVector<f64>> = hopf_guess(hopf, state, amp, n)
                    .coefficients
                    .iter()
                    .map(|c| DVector::from_column_slice(c))
                    .collect();
                // half peak-to-peak of `state` ~ amplitude[state] sqrt|mu - mu_c|
                let d = (amp / hopf.amplitude[state].max(1e-300)).powi(2);
                let mu = hopf.critical + if hopf.above { d } else { -d };
                (a, hopf.omega, mu)
            }
        };
        // scale the first harmonic of the guess to the new amplitude
        let s = amp / a[state][1];
        if s.is_finite() && prev.is_some() {
            for v in a.iter_mut() {
                for k in 1..nb {
                    v[k] *= s;
                }
            }
        }
        a[state][1] = amp;
        a[state][n + 1] = 0.0;
        let mut p = hopf.params.clone();
        p[hopf.param_index] = mu;
        let (a, omega, q) =
            solve_free(&bal, &p, a, omega, &[state * nb + 1, state * nb + n + 1], Some(hopf.param_index))?;
        let mu = q[hopf.param_index];
        out.push(BranchPoint { param: mu, response: finish(model, omega, n, a.clone()) });
        prev = Some((a, omega, mu));
    }
    Ok(out)
}

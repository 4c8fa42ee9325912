//! Periodic orbits of autonomous ODE models by single shooting, with their
//! Floquet multipliers computed two ways: from the variational equation
//! `Y' = A(x(t)) Y` (classical RK4 along the orbit, generated Jacobians) and
//! from central differences of the flow map.
//!
//! Unknowns: the state on a section `x_j = c` (all components but `j`) and
//! the period `T`; equations: `phi_T(x0) - x0 = 0`.

use nalgebra::{DMatrix, DVector};

use crate::dynamics::dde::{Options, Simulator};
use crate::dynamics::model::{At, Model, C64};

/// Errors of the orbit computation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OrbitError {
    #[error("{0} has delays; periodic orbits by shooting are implemented for ODE models only")]
    Delayed(String),
    #[error("the flow could not be computed: {0}")]
    Flow(String),
    #[error("Newton did not converge to a periodic orbit (residual {0:.3e})")]
    NoConvergence(f64),
}

/// A periodic orbit.
#[derive(Clone, Debug)]
pub struct Orbit {
    /// A point on the orbit (on the section).
    pub x0: Vec<f64>,
    /// Period, s.
    pub period: f64,
    /// Half peak-to-peak amplitude of every state along the orbit.
    pub amplitude: Vec<f64>,
    /// Floquet multipliers from the variational equation, largest modulus first.
    pub multipliers: Vec<C64>,
    /// The same from central differences of the flow map.
    pub multipliers_fd: Vec<C64>,
}

fn flow(
    model: &dyn Model,
    p: &[f64],
    x0: &[f64],
    t: f64,
    samples: Option<&mut Vec<Vec<f64>>>,
) -> Result<Vec<f64>, OrbitError> {
    let mut sim =
        Simulator::new(model, p, x0, 0.0, Options { rtol: 1e-12, atol: 1e-15, h_max: t / 200.0, ..Options::default() })
            .map_err(|e| OrbitError::Flow(e.to_string()))?;
    if let Some(s) = samples {
        let n = 400;
        s.push(x0.to_vec());
        for k in 1..=n {
            sim.advance(t * k as f64 / n as f64).map_err(|e| OrbitError::Flow(e.to_string()))?;
            s.push(sim.state().to_vec());
        }
    } else {
        sim.advance(t).map_err(|e| OrbitError::Flow(e.to_string()))?;
    }
    Ok(sim.state().to_vec())
}

/// The largest (`sign` = 1) or smallest (-1) value of state `i` along the
/// orbit sampled every `dt` in `samples` (one period, the last sample the
/// first): the best sample, then Newton in time on `x_i'(t) = f_i(x(t)) = 0`
/// (`x_i'' = (J f)_i`), each iterate reached by the flow from the sample
/// before the best, so that the amplitude is the orbit's, not its samples'.
fn extremum(
    model: &dyn Model,
    p: &[f64],
    samples: &[Vec<f64>],
    dt: f64,
    i: usize,
    sign: f64,
) -> Result<f64, OrbitError> {
    let info = model.info();
    let (pd, u) = (model.pd(p), info.default_inputs(p));
    let m = samples.len() - 1;
    let k = (0..m).fold(0, |b, j| if sign * samples[j][i] > sign * samples[b][i] { j } else { b });
    let from = &samples[(k + m - 1) % m];
    // offset from `from`: the best sample is at dt
    let (mut at, mut best, mut x) = (dt, sign * samples[k][i], samples[k].clone());
    for _ in 0..6 {
        let mut f = vec![0.0; x.len()];
        let point = At { t: 0.0, x: &x, xd: &[], u: &u, pd: &pd };
        model.rhs(point, &mut f);
        let j = model.jacobian_v(point);
        let d2: f64 = (0..x.len()).map(|c| j[(i, c)] * f[c]).sum();
        if !(sign * d2 < 0.0) {
            break;
        }
        let next = at - f[i] / d2;
        if !(next.is_finite() && next > 0.0 && next < 2.0 * dt) {
            break;
        }
        let y = flow(model, p, from, next, None)?;
        if sign * y[i] < best {
            break;
        }
        let done = (next - at).abs() <= 1e-15 * dt.max(1e-300) * m as f64;
        (at, best, x) = (next, sign * y[i], y);
        if done {
            break;
        }
    }
    Ok(sign * best)
}

fn sorted_eigs(m: &DMatrix<f64>) -> Vec<C64> {
    let mut ev = crate::analysis::spectrum::eigenvalues(m);
    ev.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
    ev
}

/// Monodromy matrix by RK4 on `[x, Y]` with `steps` steps over one period.
pub fn monodromy_variational(model: &dyn Model, p: &[f64], x0: &[f64], period: f64, steps: usize) -> DMatrix<f64> {
    let info = model.info();
    let n = info.n_states();
    let pd = model.pd(p);
    let u = info.default_inputs(p);
    let rhs = |x: &[f64], y: &DMatrix<f64>| -> (Vec<f64>, DMatrix<f64>) {
        let mut dx = vec![0.0; n];
        let at = At { t: 0.0, x, xd: &[], u: &u, pd: &pd };
        model.rhs(at, &mut dx);
        let a = model.jacobian_v(at);
        (dx, a * y)
    };
    let h = period / steps as f64;
    let mut x = x0.to_vec();
    let mut y = DMatrix::<f64>::identity(n, n);
    for _ in 0..steps {
        let (k1x, k1y) = rhs(&x, &y);
        let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k1x[i]).collect();
        let (k2x, k2y) = rhs(&x2, &(&y + &k1y * (0.5 * h)));
        let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2x[i]).collect();
        let (k3x, k3y) = rhs(&x3, &(&y + &k2y * (0.5 * h)));
        let x4: Vec<f64> = (0..n).map(|i| x[i] + h * k3x[i]).collect();
        let (k4x, k4y) = rhs(&x4, &(&y + &k3y * h));
        for i in 0..n {
            x[i] += h / 6.0 * (k1x[i] + 2.0 * k2x[i] + 2.0 * k3x[i] + k4x[i]);
        }
        y += (k1y + k2y * 2.0 + k3y * 2.0 + k4y) * (h / 6.0);
    }
    y
}

/// Monodromy matrix by central differences of the flow map.
pub fn monodromy_fd(model: &dyn Model, p: &[f64], x0: &[f64], period: f64) -> Result<DMatrix<f64>, OrbitError> {
    let n = x0.len();
    let mut m = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        let h = 1e-6 * x0[j].abs().max(1e-6);
        let mut a = x0.to_vec();
        let mut b = x0.to_vec();
        a[j] += h;
        b[j] -= h;
        let (fa, fb) = (flow(model, p, &a, period, None)?, flow(model, p, &b, period, None)?);
        for i in 0..n {
            m[(i, j)] = (fa[i] - fb[i]) / (2.0 * h);
        }
    }
    Ok(m)
}

/// Newton shooting from a guess `(x0, period)`; the section fixes state `section`.
pub fn shoot(model: &dyn Model, p: &[f64], guess: &[f64], period: f64, section: usize) -> Result<Orbit, OrbitError> {
    let info = model.info();
    if info.n_delays() > 0 && info.delay_values(p).iter().any(|&tau| tau > 0.0) {
        return Err(OrbitError::Delayed(info.full_name()));
    }
    let n = info.n_states();
    let pd = model.pd(p);
    let u = info.default_inputs(p);
    let mut x = guess.to_vec();
    let mut t = period;
    let scale: Vec<f64> = guess.iter().map(|v| v.abs().max(1e-6)).collect();
    let mut res = f64::INFINITY;
    for _ in 0..30 {
        let end = flow(model, p, &x, t, None)?;
        let r: Vec<f64> = (0..n).map(|i| end[i] - x[i]).collect();
        res = r.iter().zip(&scale).map(|(a, s)| (a / s).abs()).fold(0.0, f64::max);
        if res < 1e-10 {
            break;
        }
        let m = monodromy_variational(model, p, &x, t, 2000);
        let mut f_end = vec![0.0; n];
        model.rhs(At { t: 0.0, x: &end, xd: &[], u: &u, pd: &pd }, &mut f_end);
        // columns: free state components of (M - I), then f at the end for T
        let mut jac = DMatrix::<f64>::zeros(n, n);
        for (c, j) in (0..n).filter(|&j| j != section).enumerate() {
            for i in 0..n {
                jac[(i, c)] = m[(i, j)] - if i == j { 1.0 } else { 0.0 };
            }
        }
        for i in 0..n {
            jac[(i, n - 1)] = f_end[i];
        }
        let dz = jac.lu().solve(&(-DVector::from_column_slice(&r))).ok_or(OrbitError::NoConvergence(res))?;
        for (c, j) in (0..n).filter(|&j| j != section).enumerate() {
            x[j] += dz[c];
        }
        t += dz[n - 1];
    }
    if res >= 1e-8 {
        return Err(OrbitError::NoConvergence(res));
    }
    let mut samples = Vec::new();
    flow(model, p, &x, t, Some(&mut samples))?;
    let dt = t / (samples.len() - 1) as f64;
    let amplitude = (0..n)
        .map(|i| Ok((extremum(model, p, &samples, dt, i, 1.0)? - extremum(model, p, &samples, dt, i, -1.0)?) / 2.0))
        .collect::<Result<_, OrbitError>>()?;
    let mv = monodromy_variational(model, p, &x, t, 4000);
    let mf = monodromy_fd(model, p, &x, t)?;
    Ok(Orbit { x0: x, period: t, amplitude, multipliers: sorted_eigs(&mv), multipliers_fd: sorted_eigs(&mf) })
}

/// Half peak-to-peak amplitude and mean period of state `idx` over `[t0, t1]`
/// of a simulation from `x0`, or the failure that stopped it.
pub fn simulated_cycle(
    m: &dyn Model,
    p: &[f64],
    x0: &[f64],
    idx: usize,
    t0: f64,
    t1: f64,
) -> Result<(f64, f64), crate::dynamics::dde::SimError> {
    use crate::dynamics::dde::{Options, Simulator};
    let mut sim = Simulator::new(m, p, x0, 0.0, Options::default())?;
    sim.advance(t0)?;
    let dt = 1e-3;
    let mut samples = Vec::new();
    let n = ((t1 - t0) / dt).round() as usize;
    for k in 1..=n {
        sim.advance(t0 + k as f64 * dt)?;
        samples.push((sim.time(), sim.state()[idx]));
    }
    let mean = samples.iter().map(|s| s.1).sum::<f64>() / samples.len() as f64;
    let (lo, hi) = samples.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(s.1), b.max(s.1)));
    let mut up = Vec::new();
    for w in samples.windows(2) {
        if w[0].1 < mean && w[1].1 >= mean {
            up.push(w[0].0 + (mean - w[0].1) / (w[1].1 - w[0].1) * dt);
        }
    }
    let period = if up.len() > 1 { (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64 } else { f64::NAN };
    Ok(((hi - lo) / 2.0, period))
}

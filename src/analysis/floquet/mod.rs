//! Floquet multipliers of linear delay systems with periodic coefficients,
//!
//! ```text
//! y'(t) = A_0(t) y(t) + sum_k A_k(t) y(t - tau_k),   A_k(t + T) = A_k(t),
//! ```
//!
//! the variational equation of a periodic solution (Wu, Zeng, Gao 2021,
//! eqs. (26)-(28)). The monodromy operator acts on the history segment; it is
//! replaced by a matrix in one of two independent ways, each turning the delay
//! system into an ODE `p' = Psi(t) p` whose state holds the history at a set of
//! points, and the fundamental matrix `Phi(T)` with `Phi(0) = I` is integrated
//! by classical RK4 (eqs. (33), (34)):
//!
//! - [`Discretisation::FiniteDifference`]: the paper's continuous-time
//!   approximation (eqs. (29)-(32)): each delay `tau_k` gets its own chain of
//!   `N` stages `q(t - i tau_k / N)` coupled by the backward difference of
//!   eq. (29). First order: the multipliers converge like `1/N`.
//! - [`Discretisation::Chebyshev`]: the history on `[-tau_max, 0]` at `N + 1`
//!   Chebyshev points, differentiated spectrally (Butcher & Bobrenkov's
//!   Chebyshev spectral continuous-time approximation; the same collocation
//!   as [`crate::analysis::spectrum`] for constant coefficients). Converges faster than
//!   any power of `1/N` for smooth periodic solutions.
//!
//! Delays equal to zero are folded into `A_0`. Without positive delays both
//! reduce to the ODE monodromy matrix.
//!
//! ```
//! use maglev::analysis::floquet::{Discretisation, PeriodicSystem};
//! use nalgebra::DMatrix;
//! // y' = -y(t - 1) has the root lambda = -0.318 + 1.337i (principal branch
//! // of the Lambert W function); with period 1 its Floquet multiplier is e^lambda.
//! let sys = PeriodicSystem::new(1.0, vec![1.0], 1, |_t: f64| {
//!     vec![DMatrix::zeros(1, 1), DMatrix::from_element(1, 1, -1.0)]
//! });
//! let m = sys.multipliers(Discretisation::Chebyshev { nodes: 16 }).unwrap();
//! let lambda = num_complex::Complex64::new(-0.3181315052, 1.3372357014);
//! assert!((m.values[0] - lambda.exp()).norm() < 1e-8);
//! ```

mod stepping;

use stepping::{rk4, DENSE_MAX, RADAU_FLOP_COST, RADAU_FROM, RADAU_STEPS_PER_RK4, RK4_FLOP_COST};

use nalgebra::DMatrix;

use crate::dynamics::model::{At, Model, C64};

/// Errors of the Floquet computation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FloquetError {
    #[error("the period must be positive and finite (got {0})")]
    Period(f64),
    #[error("delay {0} must be non-negative and finite (got {1})")]
    Delay(usize, f64),
    #[error("the discretisation needs at least {min} stages or nodes (got {got})")]
    Resolution { min: usize, got: usize },
    #[error("the coefficients are not finite at t = {0} s")]
    NonFinite(f64),
    #[error("the periodic solution has not been found: {0}")]
    Solution(String),
}

/// How the fundamental matrix is integrated over the period.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Integrator {
    /// RK4, or Radau IIA where the history is stiff (a short delay).
    Auto,
    /// Classical RK4 with steps within its stability limit.
    Rk4,
    /// 3-stage Radau IIA with the coefficients' step.
    Radau,
}

/// How the history segment is discretised.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Discretisation {
    /// Wu et al. 2021, eqs. (29)-(32): `stages` backward-difference stages per delay.
    FiniteDifference { stages: usize },
    /// Chebyshev collocation of the history on `nodes + 1` points of `[-tau_max, 0]`.
    Chebyshev { nodes: usize },
}

impl Discretisation {
    pub fn name(self) -> &'static str {
        match self {
            Discretisation::FiniteDifference { .. } => "finite-difference",
            Discretisation::Chebyshev { .. } => "chebyshev",
        }
    }

    pub fn resolution(self) -> usize {
        match self {
            Discretisation::FiniteDifference { stages } => stages,
            Discretisation::Chebyshev { nodes } => nodes,
        }
    }
}

/// Multipliers of one discretisation.
#[derive(Clone, Debug)]
pub struct Multipliers {
    /// Eigenvalues of `Phi(T)`, largest modulus first.
    pub values: Vec<C64>,
    pub discretisation: Discretisation,
    /// Dimension of the ODE approximation.
    pub dimension: usize,
    /// RK4 steps over the period.
    pub steps: usize,
}

impl Multipliers {
    /// Largest modulus.
    pub fn spectral_radius(&self) -> f64 {
        self.values.first().map_or(0.0, |v| v.norm())
    }

    /// The multipliers without the one closest to 1 (the trivial multiplier
    /// of an autonomous periodic orbit, the direction along the orbit).
    pub fn nontrivial(&self) -> (C64, Vec<C64>) {
        let k = self
            .values
            .iter()
            .enumerate()
            .min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm()))
            .map_or(0, |(k, _)| k);
        let mut rest = self.values.clone();
        let trivial = rest.remove(k);
        (trivial, rest)
    }
}

/// A periodic solution `x(t) = x(t + T)` of a model: all the linear theory
/// needs of whichever method found it (harmonic balance, shooting, collocation).
pub trait PeriodicSolution: Sync {
    /// The period `T`, s.
    fn period(&self) -> f64;
    /// The states at time `t` (s), in the model's state units.
    fn state_at(&self, t: f64) -> Vec<f64>;
}

type Coefficients<'a> = Box<dyn Fn(f64) -> Vec<DMatrix<f64>> + Sync + 'a>;

/// A linear delay system with `T`-periodic coefficients
/// `[A_0(t), A_1(t), ..., A_K(t)]`, each `n x n`.
pub struct PeriodicSystem<'a> {
    pub period: f64,
    pub delays: Vec<f64>,
    pub n: usize,
    coefficients: Coefficients<'a>,
}

/// Structure of `Psi(t)` below the first block row.
struct Chain {
    /// Node count after the current state (each node is an `n`-vector).
    nodes: usize,
    /// Rows of the constant part: for node `i >= 1`, `(j, weight)` pairs.
    rows: Vec<Vec<(usize, f64)>>,
    /// For every positive delay, the weights of the nodes that give `y(t - tau_k)`.
    taps: Vec<Vec<(usize, f64)>>,
    /// Index into the coefficient list of each positive delay.
    which: Vec<usize>,
    /// Largest modulus of the eigenvalues of the constant part.
    stiffness: f64,
}

impl<'a> PeriodicSystem<'a> {
    pub fn new(
        period: f64,
        delays: Vec<f64>,
        n: usize,
        coefficients: impl Fn(f64) -> Vec<DMatrix<f64>> + Sync + 'a,
    ) -> Self {
        PeriodicSystem { period, delays, n, coefficients: Box::new(coefficients) }
    }

    /// The variational equation of `model` along the periodic solution
    /// `x(t)` (a function of time with period `period`): `A_k(t)` are the
    /// generated Jacobians `df/dx(t - tau_k)` at `(t, x(t), x(t - tau_k))`.
    pub fn along(model: &'a dyn Model, p: &[f64], period: f64, x: impl Fn(f64) -> Vec<f64> + Sync + 'a) -> Self {
        let info = model.info();
        let n = info.n_states();
        let delays: Vec<f64> = info.delay_values(p);
        let pd = model.pd(p);
        let u = info.default_inputs(p);
        let taus = delays.clone();
        PeriodicSystem::new(period, delays, n, move |t| {
            let xt = x(t);
            let xd: Vec<f64> = taus.iter().flat_map(|&tau| x(t - tau)).collect();
            let j = model.jacobian_v(At { t, x: &xt, xd: &xd, u: &u, pd: &pd });
            (0..=taus.len()).map(|k| j.columns(k * n, n).into_owned()).collect()
        })
    }

    /// The variational equation along a periodic solution (a forced response
    /// or an orbit, from any method), borrowed for the system's lifetime.
    pub fn of(model: &'a dyn Model, p: &[f64], x: &'a dyn PeriodicSolution) -> Self {
        Self::along(model, p, x.period(), move |t| x.state_at(t))
    }

    fn check(&self) -> Result<(), FloquetError> {
        if !(self.period.is_finite() && self.period > 0.0) {
            return Err(FloquetError::Period(self.period));
        }
        for (k, &tau) in self.delays.iter().enumerate() {
            if !(tau.is_finite() && tau >= 0.0) {
                return Err(FloquetError::Delay(k, tau));
            }
        }
        Ok(())
    }

    fn chain(&self, d: Discretisation) -> Result<Chain, FloquetError> {
        let positive: Vec<usize> = (0..self.delays.len()).filter(|&k| self.delays[k] > 0.0).collect();
        match d {
            Discretisation::FiniteDifference { stages } => {
                if stages < 1 {
                    return Err(FloquetError::Resolution { min: 1, got: stages });
                }
                // eq. (30): p = [q, chain of delay 1 (N nodes), chain of delay 2, ...]
                let mut rows = Vec::new();
                let mut taps = Vec::new();
                let mut stiffness: f64 = 0.0;
                for (c, &k) in positive.iter().enumerate() {
                    let dt = self.delays[k] / stages as f64;
                    // the chain is a non-normal bidiagonal block: its
                    // pseudospectra fill the disc |z + 1/dt| <= 1/dt
                    stiffness = stiffness.max(2.0 / dt);
                    let first = 1 + c * stages;
                    for i in 0..stages {
                        let prev = if i == 0 { 0 } else { first + i - 1 };
                        // eq. (31): d/dt q(t - i dt) = (q(t - (i-1) dt) - q(t - i dt)) / dt
                        rows.push(vec![(prev, 1.0 / dt), (first + i, -1.0 / dt)]);
                    }
                    taps.push(vec![(first + stages - 1, 1.0)]);
                }
                Ok(Chain { nodes: rows.len(), rows, taps, which: positive.iter().map(|k| k + 1).collect(), stiffness })
            }
            Discretisation::Chebyshev { nodes } => {
                if positive.is_empty() {
                    return Ok(Chain { nodes: 0, rows: vec![], taps: vec![], which: vec![], stiffness: 0.0 });
                }
                if nodes < 2 {
                    return Err(FloquetError::Resolution { min: 2, got: nodes });
                }
                let tau_max = positive.iter().map(|&k| self.delays[k]).fold(0.0, f64::max);
                let (x, dm) = crate::analysis::spectrum::chebyshev(nodes);
                // theta = tau_max (x - 1) / 2; node 0 is theta = 0 (the current state)
                let scale = 2.0 / tau_max;
                let rows: Vec<Vec<(usize, f64)>> =
                    (1..=nodes).map(|i| (0..=nodes).map(|j| (j, scale * dm[(i, j)])).collect()).collect();
                let taps = positive
                    .iter()
                    .map(|&k| {
                        let s = 1.0 - 2.0 * self.delays[k] / tau_max;
                        crate::analysis::spectrum::lagrange_at(&x, s)
                            .into_iter()
                            .enumerate()
                            .filter(|(_, w)| *w != 0.0)
                            .collect()
                    })
                    .collect();
                // the constant part's spectrum: eigenvalues of the differentiation rows
                // with the first node held (scalar problem)
                let sub = DMatrix::from_fn(nodes, nodes, |i, j| scale * dm[(i + 1, j + 1)]);
                let stiffness =
                    crate::analysis::spectrum::eigenvalues(&sub).iter().map(|v| v.norm()).fold(0.0, f64::max);
                Ok(Chain { nodes, rows, taps, which: positive.iter().map(|k| k + 1).collect(), stiffness })
            }
        }
    }

    /// Coefficients with zero delays folded into `A_0`.
    fn coefficients_at(&self, t: f64) -> Result<Vec<DMatrix<f64>>, FloquetError> {
        let mut a = (self.coefficients)(t);
        if a.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
            return Err(FloquetError::NonFinite(t));
        }
        for k in 0..self.delays.len() {
            if self.delays[k] == 0.0 {
                let ak = a[k + 1].clone();
                a[0] += ak;
            }
        }
        Ok(a)
    }

    /// `(Psi(t) Phi)^T` from `x = Phi^T` for the block structure of `chain`:
    /// working on the transpose makes every block row of `Phi` a contiguous
    /// column block.
    fn apply(&self, chain: &Chain, at: &[DMatrix<f64>], x: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let n = self.n;
        out.fill(0.0);
        // first block row: A_0 y(t) + sum_k A_k y(t - tau_k); `at` holds A_k^T
        let mut top = x.columns(0, n) * &at[0];
        for (taps, &k) in chain.taps.iter().zip(&chain.which) {
            let mut yd = DMatrix::<f64>::zeros(x.nrows(), n);
            for &(j, w) in taps {
                for c in 0..n {
                    yd.column_mut(c).axpy(w, &x.column(j * n + c), 1.0);
                }
            }
            top += yd * &at[k];
        }
        out.columns_mut(0, n).copy_from(&top);
        for (i, row) in chain.rows.iter().enumerate() {
            for c in 0..n {
                let mut dst = out.column_mut((i + 1) * n + c);
                for &(j, w) in row {
                    dst.axpy(w, &x.column(j * n + c), 1.0);
                }
            }
        }
    }

    /// Floquet multipliers with the given discretisation, RK4 over one period
    /// with steps small enough for the chain's stiffness and the coefficients,
    /// or Radau IIA where a short delay makes the chain stiff.
    pub fn multipliers(&self, d: Discretisation) -> Result<Multipliers, FloquetError> {
        self.multipliers_by(d, Integrator::Auto)
    }

    /// The same with the integrator chosen (to compare the two).
    pub fn multipliers_by(&self, d: Discretisation, integrator: Integrator) -> Result<Multipliers, FloquetError> {
        self.check()?;
        let chain = self.chain(d)?;
        let dim = self.n * (1 + chain.nodes);
        let t_end = self.period;
        // step: RK4 is stable on the negative real axis up to |h lambda| = 2.78
        // and resolves the fastest motion of the frozen-delay system
        let mut rate: f64 = 0.0;
        for j in 0..16 {
            let a = self.coefficients_at(t_end * j as f64 / 16.0)?;
            let mut sum = a[0].clone();
            for ak in &a[1..] {
                sum += ak;
            }
            rate = rate.max(crate::analysis::spectrum::eigenvalues(&sum).iter().map(|v| v.norm()).fold(0.0, f64::max));
        }
        // at least STEPS_PER_HARMONIC steps on the coefficients' highest
        // harmonic that matters: an orbit with sharp features (many
        // harmonics) is not resolved by a fixed number of steps a period
        let mut h_smooth = (t_end / 256.0).min(t_end / (STEPS_PER_HARMONIC * self.bandwidth()? as f64));
        if rate > 0.0 {
            h_smooth = h_smooth.min(0.02 / rate);
        }
        // A short delay makes the history chain stiff (its eigenvalues grow like
        // nodes^2 / tau): RK4 would need steps far below the coefficients' time
        // scale. There the L-stable Radau IIA method takes the smooth step instead.
        let work = (chain.stiffness > 0.0 && 2.0 / chain.stiffness < h_smooth).then(|| {
            // estimated work in dense-product flops: RK4 multiplies by Psi 4 times a
            // step, up to DENSE_MAX as two dense products (`apply_dense`:
            // 2 dim n (dim + nodes (nodes + 1)) flops), above it block-sparse (dim nnz
            // flops at RK4_FLOP_COST each); Radau factors and solves the 3 dim stage
            // system once a step (36 dim^3 flops at RADAU_FLOP_COST each)
            let n = self.n as f64;
            let taps: usize = chain.taps.iter().map(|t| t.len()).sum();
            let nnz = n * n * (1 + taps) as f64 + n * chain.rows.iter().map(|r| r.len()).sum::<usize>() as f64;
            let d = dim as f64;
            let nodes = chain.nodes as f64;
            let rk4_steps = (self.period * chain.stiffness / 2.0).max(self.period / h_smooth);
            let rk4 = if dim <= DENSE_MAX {
                rk4_steps * 4.0 * 2.0 * d * n * (d + nodes * (nodes + 1.0))
            } else {
                rk4_steps * 4.0 * d * nnz * RK4_FLOP_COST
            };
            let radau = (self.period / (RADAU_STEPS_PER_RK4 * h_smooth)) * 36.0 * d.powi(3) * RADAU_FLOP_COST;
            (rk4, radau)
        });
        let stiff = work.is_some_and(|(rk4, radau)| rk4 > RADAU_FROM * radau);
        if integrator == Integrator::Radau {
            return self.radau(&chain, d, dim, RADAU_STEPS_PER_RK4 * h_smooth);
        }
        if let (Integrator::Auto, true, Some((rk4, mut radau))) = (integrator, stiff, work) {
            // Radau's step has no error estimate of its own: step doubling
            // gives one (order 5: the finer result's error is about the
            // difference over 31). Halved while that is cheaper than RK4,
            // else RK4. On aero_lift's orbit of 1.6 s (63 harmonics) at 36
            // nodes the first step left the trivial multiplier 4.4e-5 from 1
            // and every multiplier as far off.
            let mut h = RADAU_STEPS_PER_RK4 * h_smooth;
            let mut coarse = self.radau(&chain, d, dim, h)?;
            loop {
                (h, radau) = (h / 2.0, 2.0 * radau);
                if rk4 <= RADAU_FROM * 1.5 * radau {
                    break;
                }
                let fine = self.radau(&chain, d, dim, h)?;
                if leading_difference(&coarse, &fine, RADAU_COMPARED) / 31.0 <= RADAU_TOLERANCE {
                    return Ok(fine);
                }
                coarse = fine;
            }
        }
        let mut h_max = h_smooth;
        if chain.stiffness > 0.0 {
            h_max = h_max.min(2.0 / chain.stiffness);
        }
        let steps = (t_end / h_max).ceil() as usize;
        // Phi(T) with `s` steps
        let fundamental = |s: usize| -> Result<DMatrix<f64>, FloquetError> {
            let h = t_end / s as f64;
            Ok(if dim <= DENSE_MAX {
                // x = Phi^T, x' = x Psi^T as two dense products (see `apply_dense`)
                let w_t = self.chain_rows(&chain).transpose();
                let top_t = |t: f64| -> Result<DMatrix<f64>, FloquetError> {
                    Ok(self.first_row(&chain, &self.coefficients_at(t)?, dim).transpose())
                };
                rk4(dim, s, h, top_t, |top_t, x, out| self.apply_dense(&w_t, top_t, x, out))?.transpose()
            } else {
                // x = Phi^T, x' = x Psi^T by the block-sparse apply
                let transposed = |t: f64| -> Result<Vec<DMatrix<f64>>, FloquetError> {
                    Ok(self.coefficients_at(t)?.into_iter().map(|m| m.transpose()).collect())
                };
                rk4(dim, s, h, transposed, |at, x, out| self.apply(&chain, at, x, out))?.transpose()
            })
        };
        // Richardson's extrapolation of RK4's global error C h^4 + O(h^5):
        // (16 Phi(h/2) - Phi(h)) / 15. On aero_lift's orbit next to its fold
        // of cycles (T = 0.73 s, 28 harmonics) 1248 steps left the trivial
        // multiplier 4.8e-6 from 1, four times as many 4e-8 (RK4's h^4); the
        // extrapolation of 1248 and 2496 steps leaves it 1e-10.
        let phi = (fundamental(2 * steps)? * 16.0 - fundamental(steps)?) / 15.0;
        let steps = 3 * steps;
        let mut values = crate::analysis::spectrum::eigenvalues(&phi);
        values.sort_by(|a, b| b.norm().total_cmp(&a.norm()));
        Ok(Multipliers { values, discretisation: d, dimension: dim, steps })
    }
}

/// Multipliers whose collocation error is estimated, and the estimate.
#[derive(Clone, Debug)]
pub struct Converged {
    /// At the finer of the last two node counts.
    pub multipliers: Multipliers,
    /// The largest distance between the `count` largest multipliers at the
    /// last two node counts (each matched to the nearest): an upper estimate
    /// of the coarser one's error, so of the finer's (the collocation
    /// converges geometrically in the nodes).
    pub error: f64,
    /// Whether `error` met the tolerance within the largest node count.
    pub met: bool,
}

impl PeriodicSystem<'_> {
    /// Multipliers by Chebyshev collocation with the nodes raised by half,
    /// from `nodes` up to `max_nodes`, until the `count` largest (by
    /// modulus) agree between two counts to `tol` (absolute); without
    /// positive delays the collocation has no nodes and one run is exact to
    /// the time stepping. On `y' = a(t) y + b y(t - T)` with a pulse in
    /// `a` (multipliers `b T / W_k`, Lambert's function) the seven largest
    /// are off by 1e-4 at 16 nodes, 4e-8 at 24, 6e-11 at 32, 4e-14 at 48.
    pub fn multipliers_converged(
        &self,
        nodes: usize,
        count: usize,
        tol: f64,
        max_nodes: usize,
    ) -> Result<Converged, FloquetError> {
        let mut coarse = self.multipliers(Discretisation::Chebyshev { nodes })?;
        if !self.delays.iter().any(|&t| t > 0.0) {
            return Ok(Converged { multipliers: coarse, error: 0.0, met: true });
        }
        let mut n = nodes;
        loop {
            let next = (n + n / 2).max(n + 2).min(max_nodes.max(n + 1));
            let fine = self.multipliers(Discretisation::Chebyshev { nodes: next })?;
            let error = coarse
                .values
                .iter()
                .take(count.max(1))
                .map(|z| fine.values.iter().map(|w| (w - z).norm()).fold(f64::INFINITY, f64::min))
                .fold(0.0, f64::max);
            if error <= tol || next >= max_nodes {
                return Ok(Converged { multipliers: fine, error, met: error <= tol });
            }
            (coarse, n) = (fine, next);
        }
    }
}

/// Steps of the fundamental matrix's integration per period of the
/// coefficients' highest harmonic ([`PeriodicSystem::bandwidth`]). RK4's
/// error on a harmonic of `s` steps a period is about `(2 pi / s)^4 / 120`
/// a step; measured on aero_lift's orbit next to its fold of cycles
/// (28 harmonics, T = 0.73 s): 1054 steps gave a trivial multiplier 9e-6
/// from 1, 4096 steps 4e-8.
const STEPS_PER_HARMONIC: f64 = 96.0;

/// The estimated error (absolute) of the largest multipliers at which
/// Radau's are taken (see `multipliers_by`).
const RADAU_TOLERANCE: f64 = 1e-10;

/// How many of the largest multipliers Radau's step doubling compares.
const RADAU_COMPARED: usize = 8;

/// The largest distance from each of the `count` largest multipliers of `a`
/// to the nearest of `b`'s.
fn leading_difference(a: &Multipliers, b: &Multipliers, count: usize) -> f64 {
    a.values
        .iter()
        .take(count)
        .map(|z| b.values.iter().map(|w| (z - w).norm()).fold(f64::INFINITY, f64::min))
        .fold(0.0, f64::max)
}

impl PeriodicSystem<'_> {
    /// The highest harmonic of the coefficients `A_k(t)` above 1e-8 of each
    /// entry's variation (its largest of the first four harmonics) and 1e-13
    /// of the matrix's largest entry, from their discrete Fourier transform
    /// on 256 points of the period (1024 where the 256 do not resolve them).
    pub fn bandwidth(&self) -> Result<usize, FloquetError> {
        let mut highest = 1;
        for m in [256usize, 1024] {
            let samples: Vec<Vec<DMatrix<f64>>> =
                (0..m).map(|j| self.coefficients_at(self.period * j as f64 / m as f64)).collect::<Result<_, _>>()?;
            let (cos, sin): (Vec<f64>, Vec<f64>) = (0..m)
                .map(|j| (2.0 * std::f64::consts::PI * j as f64 / m as f64).sin_cos())
                .map(|(s, c)| (c, s))
                .unzip();
            highest = 1;
            for k in 0..samples[0].len() {
                let size = samples.iter().map(|a| a[k].amax()).fold(0.0, f64::max);
                if size == 0.0 {
                    continue;
                }
                for e in 0..samples[0][k].len() {
                    let v: Vec<f64> = samples.iter().map(|a| a[k][e]).collect();
                    let harmonic = |h: usize| {
                        let (mut re, mut im) = (0.0, 0.0);
                        for (j, &x) in v.iter().enumerate() {
                            let i = (h * j) % m;
                            re += x * cos[i];
                            im += x * sin[i];
                        }
                        (re * re + im * im).sqrt() * 2.0 / m as f64
                    };
                    // the entry's own variation sets its threshold, above
                    // rounding of the matrix's largest entry
                    let variation = (1..=4).map(harmonic).fold(0.0, f64::max);
                    let floor = (1e-8 * variation).max(1e-13 * size);
                    if variation <= floor {
                        continue;
                    }
                    // the highest harmonic of this entry above it
                    if let Some(h) = (highest + 1..m / 2).rev().find(|&h| harmonic(h) > floor) {
                        highest = h;
                    }
                }
            }
            if highest < m / 4 {
                break;
            }
        }
        Ok(highest)
    }
}

/// A third way to the largest multiplier, for checks: simulate the delay
/// model from the periodic solution `x(t)` (period `period`) with `x_0`
/// raised by `eps` on the whole initial history, and fit the deviation at
/// whole periods, `d_k = x(kT) - x_0(kT)`, to a complex pair (Prony):
/// `d_(k+2) = a d_(k+1) + b d_k`, so `|mu|^2 = -b`. Valid when one pair (or
/// a real multiplier) dominates after the first five periods.
pub fn growth_by_simulation(
    model: &dyn Model,
    p: &[f64],
    period: f64,
    x: &dyn Fn(f64) -> Vec<f64>,
    eps: f64,
    periods: usize,
) -> Result<f64, crate::dynamics::dde::SimError> {
    use crate::dynamics::dde::{Options, Simulator};
    let past = |s: f64, out: &mut [f64]| {
        out.copy_from_slice(&x(s));
        out[0] += eps;
    };
    let mut sim = Simulator::with_past(
        model,
        p,
        &past,
        0.0,
        64,
        Options { rtol: 1e-11, atol: 1e-15, h_max: period / 100.0, ..Options::default() },
    )?;
    let n = model.info().n_states();
    let mut d: Vec<Vec<f64>> = Vec::new();
    for k in 0..=periods {
        let s = k as f64 * period;
        sim.advance(s)?;
        let x0 = x(s);
        // states in comparable units: the k-th state scaled by T^k (s, s' T, ...)
        d.push((0..n).map(|i| (sim.state()[i] - x0[i]) * period.powi(i as i32)).collect());
    }
    let (mut ata, mut atb) = (nalgebra::Matrix2::<f64>::zeros(), nalgebra::Vector2::<f64>::zeros());
    for k in 5..periods.saturating_sub(1) {
        for c in 0..n {
            let row = nalgebra::Vector2::new(d[k + 1][c], d[k][c]);
            ata += row * row.transpose();
            atb += row * d[k + 2][c];
        }
    }
    let ab = ata.lu().solve(&atb).unwrap_or_else(nalgebra::Vector2::zeros);
    // a real dominant multiplier gives b ~ 0 and a ~ mu
    Ok(if ab[1] < 0.0 { (-ab[1]).sqrt() } else { ab[0].abs() })
}

//! Pseudo-arc-length continuation of a curve `F(y) = 0`, `F: R^(n+1) -> R^n`,
//! with step-size control: the predictor steps along the tangent `t`
//! (`J t = 0`, unit length in the scaled norm), the corrector solves
//!
//! ```text
//! F(y) = 0,   w . (y - y_pred) = 0,   w = t / s^2,
//! ```
//!
//! by Newton, so that the curve is followed through turning points, where no
//! single unknown parameterises it (Keller's pseudo-arc-length method). The
//! unknowns are scaled by `s`, renewed at every point by the problem, so that
//! unknowns of different units and sizes weigh alike. A step whose corrector
//! fails is halved; one that converges in three iterations or fewer lets the
//! next step grow by half, up to the largest step.
//!
//! ```
//! use maglev::analysis::continuation::{follow, Curve, Evaluation, Flow, Options};
//! use nalgebra::{DMatrix, DVector};
//! // the unit circle x^2 + y^2 = 1 from (1, 0), counter-clockwise, through
//! // its turning point at (0, 1) where y cannot parameterise it
//! struct Circle;
//! impl Curve for Circle {
//!     fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation> {
//!         Some(Evaluation {
//!             residual: DVector::from_element(1, y[0] * y[0] + y[1] * y[1] - 1.0),
//!             jacobian: DMatrix::from_row_slice(1, 2, &[2.0 * y[0], 2.0 * y[1]]),
//!             tolerance: 1e-12,
//!         })
//!     }
//!     fn scales(&self, _: &DVector<f64>) -> DVector<f64> {
//!         DVector::from_element(2, 1.0)
//!     }
//! }
//! let start = DVector::from_vec(vec![1.0, 0.0]);
//! let up = DVector::from_vec(vec![0.0, 1.0]);
//! let opts = Options { step: 0.1, max_step: 0.2, ..Options::default() };
//! let pts = follow(&Circle, start, &up, opts, |y| if y[0] < -0.5 { Flow::Stop } else { Flow::Continue }).unwrap();
//! assert!(pts.iter().all(|p| (p.norm() - 1.0).abs() < 1e-10));
//! assert!(pts.last().unwrap()[0] < -0.5 && pts.last().unwrap()[1] > 0.0);
//! ```

use nalgebra::{DMatrix, DVector};

/// Residual, Jacobian and the residual size that counts as solved.
#[derive(Clone, Debug)]
pub struct Evaluation {
    /// `F(y)`, length `n`.
    pub residual: DVector<f64>,
    /// `dF/dy`, `n x (n + 1)`.
    pub jacobian: DMatrix<f64>,
    /// The corrector has converged when `max |F| <= tolerance`.
    pub tolerance: f64,
}

/// A curve to follow.
pub trait Curve {
    /// `F` and `dF/dy` at `y`, or `None` where `y` is outside the problem's domain.
    fn evaluate(&self, y: &DVector<f64>) -> Option<Evaluation>;
    /// Scales of the unknowns at the point `y` (positive).
    fn scales(&self, y: &DVector<f64>) -> DVector<f64>;
}

/// Whether to go on after a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    Continue,
    Stop,
}

/// Step control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// First step, in scaled arc length.
    pub step: f64,
    pub max_step: f64,
    /// A step halved below this ends the continuation with an error.
    pub min_step: f64,
    /// Points at most (the start included).
    pub max_points: usize,
    /// Newton iterations of the corrector.
    pub iterations: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options { step: 0.01, max_step: 0.05, min_step: 1e-7, max_points: 2000, iterations: 12 }
    }
}

/// Why a continuation stopped early.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ContinuationError {
    #[error("the tangent of the curve is not defined (singular extended Jacobian)")]
    Singular,
    #[error("the corrector did not converge with steps down to {0:.1e}")]
    StepTooSmall(f64),
    #[error("the start is outside the problem's domain")]
    Start,
}

/// The tangent: `J t = 0`, oriented along `prev`, unit length in the scaled norm.
pub fn tangent(j: &DMatrix<f64>, prev: &DVector<f64>, sc: &DVector<f64>) -> Result<DVector<f64>, ContinuationError> {
    let dim = j.ncols();
    let mut m = DMatrix::<f64>::zeros(dim, dim);
    m.rows_mut(0, dim - 1).copy_from(j);
    m.row_mut(dim - 1).copy_from(&prev.component_div(sc).component_div(sc).transpose());
    let mut rhs = DVector::<f64>::zeros(dim);
    rhs[dim - 1] = 1.0;
    let t = m.lu().solve(&rhs).ok_or(ContinuationError::Singular)?;
    let len = t.component_div(sc).norm();
    Ok(t / len)
}

/// Follows the curve from `start` (a solution) with the first tangent
/// oriented along `orientation` (the row `orientation / s^2` closes the
/// tangent's system); `accept` sees every new point and says whether to go
/// on. Returns the points, the start first.
pub fn follow(
    curve: &impl Curve,
    start: DVector<f64>,
    orientation: &DVector<f64>,
    opts: Options,
    accept: impl FnMut(&DVector<f64>) -> Flow,
) -> Result<Vec<DVector<f64>>, ContinuationError> {
    let (points, stopped) = follow_partial(curve, start, orientation, opts, accept);
    match stopped {
        Some(e) => Err(e),
        None => Ok(points),
    }
}

/// [`follow`] that keeps the points found before a failure: the points and,
/// if the continuation could not go on, why.
pub fn follow_partial(
    curve: &impl Curve,
    start: DVector<f64>,
    orientation: &DVector<f64>,
    opts: Options,
    accept: impl FnMut(&DVector<f64>) -> Flow,
) -> (Vec<DVector<f64>>, Option<ContinuationError>) {
    let mut out = Vec::new();
    let stopped = run(curve, start, orientation, opts, accept, &mut out).err();
    (out, stopped)
}

/// Newton's corrector: the point `z` of the curve with `w . (z - pred) = 0`
/// (a hyperplane through `pred` across the curve), from `pred`, within
/// `iterations` steps (the unknowns scaled by `sc` for the step test). With
/// the Jacobian at `z` where the last evaluation was there, and the number of
/// iterations taken; None if Newton does not converge.
pub fn correct(
    curve: &impl Curve,
    pred: &DVector<f64>,
    w: &DVector<f64>,
    sc: &DVector<f64>,
    iterations: usize,
) -> Option<(DVector<f64>, Option<DMatrix<f64>>, usize)> {
    let dim = pred.len();
    let mut z = pred.clone();
    for it in 0..iterations {
        crate::dynamics::interrupt::check();
        let e = curve.evaluate(&z)?;
        let arc = w.dot(&(&z - pred));
        if e.residual.amax() <= e.tolerance && arc.abs() < 1e-12 {
            return Some((z, Some(e.jacobian), it + 1));
        }
        let mut m = DMatrix::<f64>::zeros(dim, dim);
        m.rows_mut(0, dim - 1).copy_from(&e.jacobian);
        m.row_mut(dim - 1).copy_from(&w.transpose());
        let mut rhs = DVector::<f64>::zeros(dim);
        rhs.rows_mut(0, dim - 1).copy_from(&(-&e.residual));
        rhs[dim - 1] = -arc;
        let dz = m.lu().solve(&rhs)?;
        z += &dz;
        if dz.component_div(sc).amax() < 1e-12 {
            return Some((z, None, it + 1));
        }
    }
    None
}

/// A zero of `g` on the curve between its points `a` and `b`, where `g` has
/// the opposite signs `ga`, `gb`: Illinois regula falsi in the fraction `s`
/// of the chord, each iterate the curve's point on the hyperplane across the
/// chord at `s` ([`correct`], the unknowns scaled by `sc`), `g` seeing that
/// point and its `s`; to `s` within 1e-14 or `iterations` steps. The point
/// and its `s`; None where a point cannot be corrected or `g` fails. This is
/// how special points between two points of a curve are located on it (a
/// Bautin point by l1, a fold by the tangent, a Hopf point by a root).
pub fn zero_along(
    curve: &impl Curve,
    sc: &DVector<f64>,
    [a, b]: [&DVector<f64>; 2],
    (ga, gb): (f64, f64),
    iterations: usize,
    g: impl Fn(&DVector<f64>, f64) -> Option<f64>,
) -> Option<(DVector<f64>, f64)> {
    let chord = b - a;
    let w = chord.component_div(sc).component_div(sc);
    let (mut lo, mut hi) = ((0.0, ga), (1.0, gb));
    let mut best = None;
    // Illinois: the end kept twice in a row has its value halved
    let mut side = 0i8;
    for _ in 0..iterations {
        let s = lo.0 - lo.1 * (hi.0 - lo.0) / (hi.1 - lo.1);
        let y = correct(curve, &(a + &chord * s), &w, sc, 12)?.0;
        let v = g(&y, s)?;
        best = Some((y, s));
        if v == 0.0 {
            break;
        }
        if (v < 0.0) == (lo.1 < 0.0) {
            lo = (s, v);
            if side == 1 {
                hi.1 /= 2.0;
            }
            side = 1;
        } else {
            hi = (s, v);
            if side == -1 {
                lo.1 /= 2.0;
            }
            side = -1;
        }
        if hi.0 - lo.0 <= 1e-14 {
            break;
        }
    }
    best
}

fn run(
    curve: &impl Curve,
    start: DVector<f64>,
    orientation: &DVector<f64>,
    opts: Options,
    mut accept: impl FnMut(&DVector<f64>) -> Flow,
    out: &mut Vec<DVector<f64>>,
) -> Result<(), ContinuationError> {
    let mut sc = curve.scales(&start);
    let j0 = curve.evaluate(&start).ok_or(ContinuationError::Start)?.jacobian;
    let mut t = tangent(&j0, orientation, &sc)?;
    let mut y = start;
    out.push(y.clone());
    let mut ds = opts.step;
    while out.len() < opts.max_points {
        let pred = &y + &t * ds;
        let w = t.component_div(&sc).component_div(&sc);
        let Some((z, at_z, iters)) = correct(curve, &pred, &w, &sc, opts.iterations) else {
            ds /= 2.0;
            if ds < opts.min_step {
                return Err(ContinuationError::StepTooSmall(opts.min_step));
            }
            continue;
        };
        let j = match at_z {
            Some(j) => j,
            None => curve.evaluate(&z).ok_or(ContinuationError::Singular)?.jacobian,
        };
        sc = curve.scales(&z);
        t = tangent(&j, &t, &sc)?;
        y = z;
        out.push(y.clone());
        if accept(&y) == Flow::Stop {
            break;
        }
        if iters <= 3 {
            ds = (ds * 1.5).min(opts.max_step);
        }
    }
    Ok(())
}

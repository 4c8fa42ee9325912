//! Equilibria: the model file's closed form, checked, or Newton's method
//! on the generated residual `f(x, x, ..., x, u, p) = 0` with the generated
//! Jacobian `A_0 + sum_k A_k`. Every entry that needs an equilibrium (a
//! simulation's start, an FMU's start values and initialisation, every
//! analysis, the vehicle builder) takes it from here, so a closed form that
//! does not solve the equations, or a Newton solve that does not converge,
//! is refused with its residual wherever it would be used.

use nalgebra::{DMatrix, DVector};

use crate::dynamics::model::{At, Model};

/// Why no equilibrium was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EquilibriumError {
    #[error(
        "{model}: Newton found no equilibrium near the guess (residual {residual:.3e} after {iterations} iterations)"
    )]
    NoConvergence { model: String, residual: f64, iterations: usize },
    #[error("{model}: the Jacobian is singular at the equilibrium guess")]
    Singular { model: String },
    #[error("{model}: the residual is not finite at the guess")]
    NonFinite { model: String },
    #[error("{model}: the derived constant `{name}` is {value} at these parameters (its expression divides by zero, overflows or leaves its domain there)")]
    DerivedNotFinite { model: String, name: String, value: f64 },
    #[error("{model}: {why}")]
    Profile { model: String, why: String },
    #[error(
        "{model}: the [equilibrium] given in closed form is not an equilibrium: the equation of `{state}` has residual {residual:.3e} relative to its terms (at most {CLOSED_FORM_TOLERANCE:e}); correct it, or set `newton = true` to take it as a guess"
    )]
    NotAnEquilibrium { model: String, state: String, residual: f64 },
}

/// The largest residual, relative to the terms of each equation, that a
/// closed-form equilibrium may leave: rounding in a long expression, well
/// below any error of a formula (Newton polishes what lies above 1e-12).
pub const CLOSED_FORM_TOLERANCE: f64 = 1e-9;

/// The error, relative to `max(|x|, 1)` in SI units, that a closed-form
/// equilibrium may have in each state by rounding ([`worst_equation`]).
pub const CLOSED_FORM_ROUNDING: f64 = 1e-12;

/// The equilibrium for parameters `p` and inputs `u`: at the inputs'
/// defaults, the model's closed form when its residual is at most
/// [`CLOSED_FORM_TOLERANCE`] (polished by Newton above 1e-12), else refused;
/// at other inputs (an FMU initialised under a load) Newton from the closed
/// form; or Newton from the model's guess.
///
/// ```
/// use maglev::dynamics::{equilibrium::equilibrium, models};
/// let m = models::find("delayed_pd", Some("paper")).unwrap();
/// let p = m.info().default_params();
/// let x = equilibrium(m, &p, &m.info().default_inputs(&p)).unwrap();
/// assert_eq!(x.len(), 3);
/// ```
pub fn equilibrium(model: &dyn Model, p: &[f64], u: &[f64]) -> Result<Vec<f64>, EquilibriumError> {
    equilibrium_pd(model, &model.pd(p), u)
}

/// [`equilibrium`] for the parameters followed by the derived constants `pd`.
pub fn equilibrium_pd(model: &dyn Model, pd: &[f64], u: &[f64]) -> Result<Vec<f64>, EquilibriumError> {
    let info = model.info();
    let derived = pd.iter().enumerate().skip(info.params.len()).find(|(_, v)| !v.is_finite());
    if let Some((j, &value)) = derived {
        let Some(d) = info.derived.get(j - info.params.len()) else {
            // past the derived constants: a random profile's table
            let why = info.non_finite(pd).unwrap_or_else(|| "a random profile cannot be built".into());
            return Err(EquilibriumError::Profile { model: info.full_name(), why });
        };
        return Err(EquilibriumError::DerivedNotFinite { model: info.full_name(), name: d.name.to_string(), value });
    }
    let mut x = vec![0.0; info.n_states()];
    model.equilibrium(pd, u, &mut x);
    // a closed form claims the equilibrium at the inputs' defaults (docs/model-files.md)
    if info.equilibrium_exact && u == info.default_inputs(pd).as_slice() {
        let (k, r) = worst_equation(model, pd, u, &x);
        if r.is_nan() {
            return Err(EquilibriumError::NonFinite { model: info.full_name() });
        }
        if r > CLOSED_FORM_TOLERANCE {
            return Err(EquilibriumError::NotAnEquilibrium {
                model: info.full_name(),
                state: info.states[k].name.to_string(),
                residual: r,
            });
        }
    }
    newton(model, pd, u, x)
}

/// The rest state of parameters `p`: the equilibrium at the inputs' defaults
/// (which may follow `p`), where an FMU, a scenario and every analysis start.
pub fn at_rest(model: &dyn Model, p: &[f64]) -> Result<Vec<f64>, EquilibriumError> {
    equilibrium(model, p, &model.info().default_inputs(p))
}

/// `[A_0, A_1, ..., A_K]` (see [`Model::linearization`]) at the equilibrium
/// of the parameters `p` and the default inputs.
pub fn linearization_at(model: &dyn Model, p: &[f64]) -> Result<Vec<DMatrix<f64>>, EquilibriumError> {
    let pd = model.pd(p);
    let x = equilibrium_pd(model, &pd, &model.info().default_inputs(p))?;
    Ok(model.linearization(&x, &pd))
}

/// The equation whose residual most exceeds what a closed form may leave, and
/// that residual relative to its terms (NaN wins). Equation `i` may leave
/// [`CLOSED_FORM_TOLERANCE`] of the sum of its terms' moduli, plus what an
/// error of [`CLOSED_FORM_ROUNDING`] times `max(|x_j|, 1)` in each state
/// (SI units) makes of it through the Jacobian, `sum_j |J_ij| ...`: a
/// closed form near a zero of its states computes them with cancellation
/// (`(-b - sqrt(b^2 - 4 c)) / 2` at small `c`), exact to rounding of its
/// intermediate terms but not to rounding of the tiny states themselves,
/// and the equation's terms are as tiny as the states.
fn worst_equation(model: &dyn Model, pd: &[f64], u: &[f64], x: &[f64]) -> (usize, f64) {
    let n = x.len();
    let (mut f, mut scale) = (vec![0.0; n], vec![0.0; n]);
    let xd = model.constant_history(x);
    let at = At { t: 0.0, x, xd: &xd, u, pd };
    model.rhs(at, &mut f);
    model.rhs_scale(at, &mut scale);
    // the Jacobian only for an equation beyond the tolerance (an equilibrium is
    // made for every linearisation: a closed form that holds needs none)
    let mut j: Option<nalgebra::DMatrix<f64>> = None;
    let mut worst = (0, 0.0f64);
    for (k, (a, s)) in f.iter().zip(&scale).enumerate() {
        let r = if *s > 0.0 { a.abs() / s } else { a.abs() };
        if r.is_nan() {
            return (k, f64::NAN);
        }
        if r > CLOSED_FORM_TOLERANCE {
            let j = j.get_or_insert_with(|| model.jacobian_v(at));
            // |J_kj| over the current and every delayed copy of state j
            let rounding: f64 =
                (0..j.ncols()).map(|c| j[(k, c)].abs() * x[c % n].abs().max(1.0)).sum::<f64>() * CLOSED_FORM_ROUNDING;
            if rounding.is_nan() {
                return (k, f64::NAN);
            }
            if a.abs() <= rounding {
                continue;
            }
        }
        if r > worst.1 {
            worst = (k, r);
        }
    }
    worst
}

/// Newton from a given guess.
pub fn newton(model: &dyn Model, pd: &[f64], u: &[f64], mut x: Vec<f64>) -> Result<Vec<f64>, EquilibriumError> {
    let info = model.info();
    let n = info.n_states();
    let name = info.full_name();
    let mut f = vec![0.0; n];
    let mut scale = vec![0.0; n];
    let residual =
        |x: &[f64], f: &mut [f64], scale: &mut [f64]| -> f64 {
            let xd = model.constant_history(x);
            let at = At { t: 0.0, x, xd: &xd, u, pd };
            model.rhs(at, f);
            model.rhs_scale(at, scale);
            // NaN must not vanish in the maximum: an unusable residual is infinite
            f.iter()
                .zip(scale.iter())
                .map(|(a, s)| if *s > 0.0 { a.abs() / s } else { a.abs() })
                .fold(0.0, |m: f64, v| if v.is_nan() || m.is_nan() { f64::NAN } else { m.max(v) })
        };
    let mut r = residual(&x, &mut f, &mut scale);
    for it in 0..50 {
        if !r.is_finite() {
            return Err(EquilibriumError::NonFinite { model: name });
        }
        if r < 1e-12 {
            return Ok(x);
        }
        let xd = model.constant_history(&x);
        let j = model.jacobian_v(At { t: 0.0, x: &x, xd: &xd, u, pd });
        let mut a = DMatrix::<f64>::zeros(n, n);
        for k in 0..=info.n_delays() {
            a += j.columns(k * n, n);
        }
        let rhs = -DVector::from_column_slice(&f);
        let dx = a.lu().solve(&rhs).ok_or_else(|| EquilibriumError::Singular { model: name.clone() })?;
        // damped step: halve until the residual decreases
        let mut lambda = 1.0;
        loop {
            let trial: Vec<f64> = x.iter().zip(dx.iter()).map(|(a, b)| a + lambda * b).collect();
            let rt = residual(&trial, &mut f, &mut scale);
            if rt.is_finite() && (rt < r || lambda < 1e-4) {
                x = trial;
                r = rt;
                break;
            }
            if lambda < 1e-10 {
                return Err(EquilibriumError::NoConvergence { model: name, residual: r, iterations: it + 1 });
            }
            lambda *= 0.5;
        }
        if it == 49 {
            break;
        }
    }
    if r < 1e-10 {
        return Ok(x);
    }
    Err(EquilibriumError::NoConvergence { model: name, residual: r, iterations: 50 })
}

//! Equilibria by Newton's method on the generated residual
//! `f(x, x, ..., x, u, p) = 0` with the generated Jacobian `A_0 + sum_k A_k`.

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
}

/// The equilibrium for parameters `p` and inputs `u`, starting from the
/// model's closed form (returned as is when it solves the residual to
/// 1e-12 relative to its terms) or its guess.
pub fn equilibrium(model: &dyn Model, p: &[f64], u: &[f64]) -> Result<Vec<f64>, EquilibriumError> {
    let info = model.info();
    let pd = model.pd(p);
    let mut x = vec![0.0; info.n_states()];
    model.equilibrium(&pd, u, &mut x);
    newton(model, &pd, u, x)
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

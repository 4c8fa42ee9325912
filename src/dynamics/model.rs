//! The `Model` trait that every generated model implements, and the scalar
//! types its generated functions are generic over.
//!
//! Conventions (all generated functions):
//! - `x`: states, `xd`: the delayed states stacked delay after delay
//!   (`xd[k * n + i] = x_i(t - tau_k)`), `u`: inputs, `pd`: the parameters
//!   followed by the derived constants (filled by [`Model::derive`]).
//! - The stacked argument of the derivative tensors is
//!   `v = [x, x(t - tau_1), ..., x(t - tau_K)]`, of length `n (K + 1)`.

use std::ops::{Add, Div, Mul, Neg, Sub};

use nalgebra::DMatrix;

use crate::dynamics::math;
pub use num_complex::Complex64 as C64;

/// A ring the multilinear forms can be evaluated over (f64, complex, dual numbers).
pub trait Field:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Mul<f64, Output = Self> + Neg<Output = Self>
{
    fn zero() -> Self;
}

/// A scalar the right-hand side can be evaluated with: real numbers and
/// the dual numbers used to check the generated derivatives.
pub trait Scalar: Field + Div<Output = Self> {
    fn cst(c: f64) -> Self;
    fn powi(self, n: i32) -> Self;
    fn powf(self, e: f64) -> Self;
    fn pow(self, e: Self) -> Self;
    fn sqrt(self) -> Self;
    fn exp(self) -> Self;
    fn ln(self) -> Self;
    fn sin(self) -> Self;
    fn cos(self) -> Self;
    fn tan(self) -> Self;
    fn atan(self) -> Self;
    fn sinh(self) -> Self;
    fn cosh(self) -> Self;
    fn tanh(self) -> Self;
    fn abs(self) -> Self;
    fn signum(self) -> Self;
    /// The real part (the value of a dual number).
    fn re(self) -> f64;
}

impl Field for f64 {
    fn zero() -> Self {
        0.0
    }
}

impl Field for C64 {
    fn zero() -> Self {
        C64::new(0.0, 0.0)
    }
}

/// The f64 functions are [`math`]'s: the same bits on every platform.
impl Scalar for f64 {
    fn cst(c: f64) -> Self {
        c
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    fn powf(self, e: f64) -> Self {
        math::powf(self, e)
    }
    fn pow(self, e: Self) -> Self {
        math::powf(self, e)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn exp(self) -> Self {
        math::exp(self)
    }
    fn ln(self) -> Self {
        math::ln(self)
    }
    fn sin(self) -> Self {
        math::sin(self)
    }
    fn cos(self) -> Self {
        math::cos(self)
    }
    fn tan(self) -> Self {
        math::tan(self)
    }
    fn atan(self) -> Self {
        math::atan(self)
    }
    fn sinh(self) -> Self {
        math::sinh(self)
    }
    fn cosh(self) -> Self {
        math::cosh(self)
    }
    fn tanh(self) -> Self {
        math::tanh(self)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
    fn signum(self) -> Self {
        f64::signum(self)
    }
    fn re(self) -> f64 {
        self
    }
}

macro_rules! dual_scalar {
    ($($t:ty),*) => {$(
        impl Field for $t {
            fn zero() -> Self {
                <$t as num_dual::DualNum>::from_re(0.0)
            }
        }
        impl Scalar for $t {
            fn cst(c: f64) -> Self { <$t as num_dual::DualNum>::from_re(c) }
            fn powi(self, n: i32) -> Self { num_dual::DualNum::powi(&self, n) }
            fn powf(self, e: f64) -> Self { num_dual::DualNum::powf(&self, e) }
            fn pow(self, e: Self) -> Self { (e * num_dual::DualNum::ln(&self)).exp() }
            fn sqrt(self) -> Self { num_dual::DualNum::sqrt(&self) }
            fn exp(self) -> Self { num_dual::DualNum::exp(&self) }
            fn ln(self) -> Self { num_dual::DualNum::ln(&self) }
            fn sin(self) -> Self { num_dual::DualNum::sin(&self) }
            fn cos(self) -> Self { num_dual::DualNum::cos(&self) }
            fn tan(self) -> Self { num_dual::DualNum::tan(&self) }
            fn atan(self) -> Self { num_dual::DualNum::atan(&self) }
            fn sinh(self) -> Self { num_dual::DualNum::sinh(&self) }
            fn cosh(self) -> Self { num_dual::DualNum::cosh(&self) }
            fn tanh(self) -> Self { num_dual::DualNum::tanh(&self) }
            fn abs(self) -> Self { num_traits_abs(self) }
            fn signum(self) -> Self {
                let r = num_dual::DualStruct::re(&self);
                Self::cst(if r > 0.0 { 1.0 } else if r < 0.0 { -1.0 } else { 0.0 })
            }
            fn re(self) -> f64 { num_dual::DualStruct::re(&self) }
        }
    )*};
}

fn num_traits_abs<T: Scalar>(x: T) -> T {
    if x.re() < 0.0 {
        -x
    } else {
        x
    }
}

dual_scalar!(num_dual::Dual64, num_dual::HyperDual64, num_dual::HyperHyperDual64);

/// A parameter (or delay) of a model.
#[derive(Clone, Copy, Debug)]
pub struct ParamInfo {
    pub name: &'static str,
    /// The paper's symbol.
    pub symbol: &'static str,
    /// SI unit.
    pub unit: &'static str,
    pub description: &'static str,
    /// Default value.
    pub value: f64,
    /// May change during a simulation (FMI `tunable`).
    pub tunable: bool,
    pub is_delay: bool,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl ParamInfo {
    /// The closed range of values the parameter takes: its declared `min`
    /// and `max`, and for a delay at least 0 (a negative delay is no delay
    /// of the past). Every entry (command line, Python, sweeps, requests,
    /// FMUs, the vehicle) checks against this; what the integrator can step
    /// (a delay within `dde::limits::DELAY`, or 0) it checks itself, since
    /// the analyses of the characteristic equation take any delay.
    pub fn bounds(&self) -> (f64, f64) {
        let (mut lo, hi) = (self.min.unwrap_or(f64::NEG_INFINITY), self.max.unwrap_or(f64::INFINITY));
        if self.is_delay {
            lo = lo.max(0.0);
        }
        (lo, hi)
    }

    /// Whether `v` is a value of the parameter: finite and within [`bounds`](Self::bounds).
    pub fn admits(&self, v: f64) -> bool {
        let (lo, hi) = self.bounds();
        v.is_finite() && v >= lo && v <= hi
    }
}

/// A delay of the equations, `x(t - tau)`: tau is a positive combination
/// `sum c_j p_j` of declared delay parameters (`x(t - tau)`, `x(t - 2*tau)`,
/// `x(t - (tau_s + tau_a))`), so it is never negative where they are not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delay {
    /// `(parameter index, factor > 0)`, by parameter index.
    pub terms: &'static [(usize, f64)],
}

impl Delay {
    /// The delay's value (s) at the parameters `p`.
    pub fn value(&self, p: &[f64]) -> f64 {
        self.terms.iter().map(|&(i, c)| c * p.get(i).copied().unwrap_or(0.0)).sum()
    }

    /// d(tau)/d(p_param): the factor of that parameter, 0 when it does not enter.
    pub fn factor(&self, param: usize) -> f64 {
        self.terms.iter().filter(|t| t.0 == param).map(|t| t.1).sum()
    }

    /// The delay is its parameter, written `x(t - tau)`: that parameter's index.
    pub fn plain(&self) -> Option<usize> {
        match self.terms {
            [(i, c)] if *c == 1.0 => Some(*i),
            _ => None,
        }
    }
}

/// A named quantity with a unit.
#[derive(Clone, Copy, Debug)]
pub struct QuantityInfo {
    pub name: &'static str,
    pub symbol: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
}

/// An input with its default (equilibrium) value.
#[derive(Clone, Copy, Debug)]
pub struct InputInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    /// The value at the equilibrium, for the default parameters.
    pub default: f64,
    /// The parameter whose value the default takes (a load the equilibrium
    /// is designed for), if the model file names one.
    pub default_param: Option<usize>,
}

/// A condition `value > 0` the state must keep.
#[derive(Clone, Copy, Debug)]
pub struct ConstraintInfo {
    pub name: &'static str,
    /// What it means when the value reaches zero.
    pub message: &'static str,
}

/// A random profile of a model (`[[profile]]`): its table of harmonics lies
/// in `pd` after the derived constants ([`crate::dynamics::profile`]).
#[derive(Clone, Copy, Debug)]
pub struct ProfileInfo {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    /// The spectrum's family (`german`).
    pub spectrum: &'static str,
    pub harmonics: usize,
}

/// Static description of a generated model.
#[derive(Clone, Copy, Debug)]
pub struct ModelInfo {
    /// Changes whenever the model's variables or equations do (FMI guid).
    pub guid: &'static str,
    /// Model name (the model file's `name`).
    pub name: &'static str,
    /// Variant name, empty for models without variants.
    pub variant: &'static str,
    pub type_name: &'static str,
    pub description: &'static str,
    pub variant_description: &'static str,
    /// Paper and equation numbers.
    pub source: &'static str,
    /// The model file the code was generated from.
    pub file: &'static str,
    pub params: &'static [ParamInfo],
    pub derived: &'static [QuantityInfo],
    pub profiles: &'static [ProfileInfo],
    pub states: &'static [QuantityInfo],
    pub inputs: &'static [InputInfo],
    pub outputs: &'static [QuantityInfo],
    pub constraints: &'static [ConstraintInfo],
    /// The distinct delays the model's expressions write (`x(t - tau)`,
    /// `x(t - 2*tau)`), in order of first appearance; a declared delay that
    /// no expression writes is none of them.
    pub delays: &'static [Delay],
    /// Source text of each equation.
    pub equations: &'static [&'static str],
    /// Whether [`Model::equilibrium`] is exact (else a Newton guess).
    pub equilibrium_exact: bool,
    pub jac_v_pattern: &'static [(usize, usize)],
    pub jac_u_pattern: &'static [(usize, usize)],
    pub jac_p_pattern: &'static [(usize, usize)],
    /// Nonzeros of d(outputs)/d(inputs).
    pub jac_yu_pattern: &'static [(usize, usize)],
    pub hess_v_pattern: &'static [(usize, usize, usize)],
    pub third_v_pattern: &'static [(usize, usize, usize, usize)],
}

impl ModelInfo {
    pub fn n_states(&self) -> usize {
        self.states.len()
    }
    pub fn n_delays(&self) -> usize {
        self.delays.len()
    }
    /// The value (s) of every delay at the parameters `p`.
    pub fn delay_values(&self, p: &[f64]) -> Vec<f64> {
        self.delays.iter().map(|d| d.value(p)).collect()
    }
    /// The `k`-th delay as the equations write it: `tau`, `2*tau`, `tau_s + tau_a`.
    pub fn delay_label(&self, k: usize) -> String {
        let term = |&(i, c): &(usize, f64)| {
            let name = self.params.get(i).map_or("?", |p| p.name);
            if c == 1.0 {
                name.to_string()
            } else {
                format!("{c}*{name}")
            }
        };
        self.delays.get(k).map_or_else(String::new, |d| d.terms.iter().map(term).collect::<Vec<_>>().join(" + "))
    }
    /// The indices of the declared delay parameters, in declaration order.
    pub fn delay_params(&self) -> Vec<usize> {
        (0..self.params.len()).filter(|&i| self.params[i].is_delay).collect()
    }
    /// The largest d(tau_k)/d(p_param) over the delays: how fast the delays
    /// move with the parameter (0: it is not in any delay).
    pub fn delay_rate(&self, param: usize) -> f64 {
        self.delays.iter().map(|d| d.factor(param)).fold(0.0, f64::max)
    }
    /// Length of the stacked argument `v`.
    pub fn n_stacked(&self) -> usize {
        self.states.len() * (1 + self.delays.len())
    }
    /// Length of the `pd` slice: parameters, derived constants and the
    /// profiles' tables.
    pub fn n_pd(&self) -> usize {
        self.params.len()
            + self.derived.len()
            + self.profiles.iter().map(|p| crate::dynamics::profile::PER_HARMONIC * p.harmonics).sum::<usize>()
    }
    /// What in `pd` is not finite, named: a derived constant, or a random
    /// profile whose table could not be built from the parameters. None
    /// where every entry is finite.
    pub fn non_finite(&self, pd: &[f64]) -> Option<String> {
        let np = self.params.len();
        if let Some(k) = pd.iter().take(np).position(|v| !v.is_finite()) {
            return Some(format!("parameter {} = {}", self.params[k].name, pd[k]));
        }
        let nd = self.derived.len();
        if let Some(j) = pd.iter().skip(np).take(nd).position(|v| !v.is_finite()) {
            return Some(format!("the derived constant {} = {} is not finite", self.derived[j].name, pd[np + j]));
        }
        let mut from = np + nd;
        for p in self.profiles {
            let to = from + crate::dynamics::profile::PER_HARMONIC * p.harmonics;
            if pd.get(from..to).is_none_or(|t| t.iter().any(|v| !v.is_finite())) {
                return Some(format!(
                    "the random profile `{}` cannot be built from these parameters: its spectrum's constants must be positive, its band's shortest wavelength shorter than its longest, its seed a whole number",
                    p.name
                ));
            }
            from = to;
        }
        None
    }

    /// `name` or `name/variant`.
    pub fn full_name(&self) -> String {
        if self.variant.is_empty() {
            self.name.to_string()
        } else {
            format!("{}/{}", self.name, self.variant)
        }
    }
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name == name)
    }
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|p| p.name == name)
    }
    /// Default parameter values.
    pub fn default_params(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.value).collect()
    }
    /// Default input values.
    pub fn default_inputs(&self, p: &[f64]) -> Vec<f64> {
        self.inputs.iter().map(|i| i.default_param.and_then(|k| p.get(k).copied()).unwrap_or(i.default)).collect()
    }
}

/// The point a model is evaluated at: the time `t` (s), the state `x`,
/// the delayed states `xd` (`x(t - tau_k)` for every delay `k`, stacked),
/// the inputs `u`, and the parameters followed by the derived constants
/// (`pd`, see [`Model::pd`]). Over `f64` for the model's entry points, over
/// any [`Scalar`] for the generic right-hand side.
#[derive(Clone, Copy, Debug)]
pub struct At<'a, T = f64> {
    pub t: f64,
    pub x: &'a [T],
    pub xd: &'a [T],
    pub u: &'a [T],
    pub pd: &'a [T],
}

/// A generated model: the right-hand side of
/// `dx/dt = f(t, x(t), x(t - tau_1), ..., u, p)` and its exact derivatives.
///
/// ```
/// use maglev::dynamics::{equilibrium::equilibrium_pd, model::Model};
/// let m = maglev::dynamics::models::find("beam_mode", None).unwrap();
/// let pd = m.pd(&m.info().default_params());
/// let x = equilibrium_pd(m, &pd, &m.info().default_inputs(&pd)).unwrap();
/// let a = m.jacobian_x(0.0, &x, &pd);
/// assert_eq!(a.nrows(), 5);
/// ```
pub trait Model: Send + Sync {
    fn info(&self) -> &'static ModelInfo;
    /// Fills `pd` (length `n_pd`) from the parameters `p`.
    fn derive(&self, p: &[f64], pd: &mut [f64]);
    fn rhs(&self, at: At, dx: &mut [f64]);
    fn outputs(&self, at: At, y: &mut [f64]);
    /// Closed-form equilibrium or a Newton guess (see `ModelInfo::equilibrium_exact`).
    fn equilibrium(&self, pd: &[f64], u: &[f64], x: &mut [f64]);
    /// Nonzeros of df/dv, in the order of `jac_v_pattern`.
    fn jac_v(&self, at: At, out: &mut [f64]);
    fn jac_u(&self, at: At, out: &mut [f64]);
    fn jac_p(&self, at: At, out: &mut [f64]);
    /// Nonzeros of d(outputs)/d(inputs), in the order of `jac_yu_pattern`.
    fn jac_yu(&self, at: At, out: &mut [f64]);
    /// Constraint values (each must stay positive), in the order of `constraints`.
    fn constraints(&self, at: At, out: &mut [f64]);
    fn hess_v(&self, at: At, out: &mut [f64]);
    fn third_v(&self, at: At, out: &mut [f64]);
    /// Per equation, its value with every sum replaced by the sum of the terms' magnitudes:
    /// the scale against which a residual that cancels is judged.
    fn rhs_scale(&self, at: At, out: &mut [f64]);
    /// The second derivative of `f` over `v` applied to `a` and `b`.
    fn bilinear(&self, at: At, a: &[C64], b: &[C64], out: &mut [C64]);
    /// The third derivative of `f` over `v` applied to `a`, `b` and `c`.
    fn trilinear(&self, at: At, a: &[C64], b: &[C64], c: &[C64], out: &mut [C64]);

    /// The text of the model file a run-time model was loaded from (an FMU of
    /// it carries the file in `resources/`); `None` for compiled-in models.
    fn model_file_text(&self) -> Option<&str> {
        None
    }

    // ---- provided conveniences

    /// Parameters followed by derived constants.
    fn pd(&self, p: &[f64]) -> Vec<f64> {
        let mut pd = vec![0.0; self.info().n_pd()];
        self.derive(p, &mut pd);
        pd
    }

    /// `x` repeated for every delay: the delayed arguments at an equilibrium.
    fn constant_history(&self, x: &[f64]) -> Vec<f64> {
        x.repeat(self.info().n_delays())
    }

    /// Dense df/dv (n x n(K+1)) at a point.
    fn jacobian_v(&self, at: At) -> DMatrix<f64> {
        let info = self.info();
        let mut vals = vec![0.0; info.jac_v_pattern.len()];
        self.jac_v(at, &mut vals);
        let mut m = DMatrix::zeros(info.n_states(), info.n_stacked());
        for (k, &(i, j)) in info.jac_v_pattern.iter().enumerate() {
            m[(i, j)] = vals[k];
        }
        m
    }

    /// `[A_0, A_1, ..., A_K]`: the Jacobians with respect to the current and each delayed state,
    /// at the equilibrium `x` with constant history and default inputs.
    fn linearization(&self, x: &[f64], pd: &[f64]) -> Vec<DMatrix<f64>> {
        let info = self.info();
        let n = info.n_states();
        let xd = self.constant_history(x);
        let j = self.jacobian_v(At { t: 0.0, x, xd: &xd, u: &info.default_inputs(pd), pd });
        (0..=info.n_delays()).map(|k| j.columns(k * n, n).into_owned()).collect()
    }

    /// The ODE Jacobian `A_0 + sum_k A_k` at an equilibrium (all delays set to zero).
    fn jacobian_x(&self, t: f64, x: &[f64], pd: &[f64]) -> DMatrix<f64> {
        let _ = t;
        let l = self.linearization(x, pd);
        let mut a = l[0].clone();
        for ak in &l[1..] {
            a += ak;
        }
        a
    }

    /// Dense second-derivative tensor `h[i][j][k]` over `v`.
    fn hessian_dense(&self, at: At) -> Vec<DMatrix<f64>> {
        let info = self.info();
        let m = info.n_stacked();
        let mut vals = vec![0.0; info.hess_v_pattern.len()];
        self.hess_v(at, &mut vals);
        let mut h = vec![DMatrix::zeros(m, m); info.n_states()];
        for (k, &(i, a, b)) in info.hess_v_pattern.iter().enumerate() {
            h[i][(a, b)] = vals[k];
            h[i][(b, a)] = vals[k];
        }
        h
    }

    /// Dense third-derivative tensor, `c[i][(j * m + k) * m + l]` over `v`.
    fn third_dense(&self, at: At) -> Vec<Vec<f64>> {
        let info = self.info();
        let m = info.n_stacked();
        let mut vals = vec![0.0; info.third_v_pattern.len()];
        self.third_v(at, &mut vals);
        let mut c = vec![vec![0.0; m * m * m]; info.n_states()];
        for (k, &(i, a, b, d)) in info.third_v_pattern.iter().enumerate() {
            for (p, q, r) in [(a, b, d), (a, d, b), (b, a, d), (b, d, a), (d, a, b), (d, b, a)] {
                c[i][(p * m + q) * m + r] = vals[k];
            }
        }
        c
    }
}

/// The generic (monomorphised) side of a generated model: the right-hand
/// side over any [`Scalar`], used with dual numbers to check derivatives.
pub trait GenericModel: Model {
    fn derive_g<T: Scalar>(p: &[T], pd: &mut [T]);
    fn rhs_g<T: Scalar>(at: At<T>, dx: &mut [T]);
    fn outputs_g<T: Scalar>(at: At<T>, y: &mut [T]);
    fn bilinear_g<F: Field>(at: At, a: &[F], b: &[F], out: &mut [F]);
    fn trilinear_g<F: Field>(at: At, a: &[F], b: &[F], c: &[F], out: &mut [F]);
}

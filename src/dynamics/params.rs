//! Parameter values by name: the one place for "these parameters with one
//! value changed" and for finding a parameter, delay, derived constant, state
//! or input of a model by its name, with one error for an unknown name that
//! lists the names a model has.
//!
//! ```
//! use maglev::dynamics::{models, params};
//! let m = models::find("beam_mode", None).unwrap();
//! let info = m.info();
//! let p = info.params_with(&[("kp", 1700.0), ("kd", 100.0)]).unwrap();
//! let kp = info.param("kp").unwrap();
//! assert_eq!(p[kp], 1700.0);
//! assert_eq!(params::with(&p, kp, 1800.0)[kp], 1800.0);
//! let e = info.param("k_p").unwrap_err();
//! assert!(e.to_string().contains("kp"));
//! ```

use std::fmt;

use crate::dynamics::model::ModelInfo;

/// What kind of name was looked up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NameKind {
    Parameter,
    Delay,
    Derived,
    State,
    Input,
}

impl fmt::Display for NameKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NameKind::Parameter => "parameter",
            NameKind::Delay => "delay",
            NameKind::Derived => "derived constant",
            NameKind::State => "state",
            NameKind::Input => "input",
        })
    }
}

/// A name the model does not have, with the names of that kind it has.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{name}` is not a {kind} of {model}; its {kind}s are: {known}")]
pub struct UnknownName {
    pub kind: NameKind,
    pub name: String,
    pub model: String,
    pub known: String,
}

/// `p` with `p[i]` replaced by `v`.
pub fn with(p: &[f64], i: usize, v: f64) -> Vec<f64> {
    let mut q = p.to_vec();
    q[i] = v;
    q
}

impl ModelInfo {
    fn unknown<'a>(&self, kind: NameKind, name: &str, known: impl Iterator<Item = &'a str>) -> UnknownName {
        let known: Vec<&str> = known.collect();
        UnknownName {
            kind,
            name: name.to_string(),
            model: self.full_name(),
            known: if known.is_empty() { "none".to_string() } else { known.join(", ") },
        }
    }

    /// Index of the parameter (or delay) `name` in the parameter vector.
    pub fn param(&self, name: &str) -> Result<usize, UnknownName> {
        self.param_index(name)
            .ok_or_else(|| self.unknown(NameKind::Parameter, name, self.params.iter().map(|p| p.name)))
    }

    /// Index, in the parameter vector, of the delay `name`.
    pub fn delay(&self, name: &str) -> Result<usize, UnknownName> {
        self.param_index(name).filter(|&i| self.params[i].is_delay).ok_or_else(|| {
            self.unknown(NameKind::Delay, name, self.delay_params().into_iter().map(|i| self.params[i].name))
        })
    }

    /// Index of the derived constant `name` in the `pd` slice (after the parameters).
    pub fn derived(&self, name: &str) -> Result<usize, UnknownName> {
        self.derived
            .iter()
            .position(|q| q.name == name)
            .map(|i| self.params.len() + i)
            .ok_or_else(|| self.unknown(NameKind::Derived, name, self.derived.iter().map(|q| q.name)))
    }

    /// Index of the state `name`.
    pub fn state(&self, name: &str) -> Result<usize, UnknownName> {
        self.state_index(name).ok_or_else(|| self.unknown(NameKind::State, name, self.states.iter().map(|q| q.name)))
    }

    /// Index of the input `name`.
    pub fn input(&self, name: &str) -> Result<usize, UnknownName> {
        self.inputs
            .iter()
            .position(|q| q.name == name)
            .ok_or_else(|| self.unknown(NameKind::Input, name, self.inputs.iter().map(|q| q.name)))
    }

    /// The default parameters with some replaced by name.
    pub fn params_with(&self, set: &[(&str, f64)]) -> Result<Vec<f64>, UnknownName> {
        let mut p = self.default_params();
        for (name, v) in set {
            p[self.param(name)?] = *v;
        }
        Ok(p)
    }

    /// Values per state, keyed by the state's name (for serialised results).
    pub fn state_map(&self, values: &[f64]) -> std::collections::BTreeMap<String, f64> {
        self.states.iter().zip(values).map(|(q, v)| (q.name.to_string(), *v)).collect()
    }
}

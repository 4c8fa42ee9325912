//! The model file's TOML schema as serde reads it: every section and key
//! with its source span, unknown keys refused.

use std::collections::BTreeMap;

use serde::Deserialize;
use toml::Spanned;

pub(super) type S<T> = Spanned<T>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileSpec {
    pub(super) model: ModelSection,
    #[serde(default)]
    pub(super) parameter: Vec<ParamSpec>,
    #[serde(default)]
    pub(super) delay: Vec<ParamSpec>,
    #[serde(default)]
    pub(super) derived: Vec<DerivedSpec>,
    #[serde(default)]
    pub(super) state: Vec<StateSpec>,
    #[serde(default)]
    pub(super) input: Vec<InputSpec>,
    #[serde(default)]
    pub(super) output: Vec<OutputSpec>,
    #[serde(default)]
    pub(super) constraint: Vec<ConstraintSpec>,
    #[serde(default)]
    pub(super) profile: Vec<ProfileSpec>,
    pub(super) dynamics: Option<Dynamics>,
    pub(super) equilibrium: Option<EquilibriumSpec>,
    #[serde(default)]
    pub(super) variant: Vec<VariantSpec>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub(super) struct Dynamics {
    #[serde(default)]
    pub(super) equations: Vec<S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ModelSection {
    pub(super) name: S<String>,
    pub(super) description: String,
    pub(super) source: String,
    /// Name under which the model without any variant applied is known.
    pub(super) base_variant: Option<String>,
    pub(super) base_description: Option<String>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct ParamSpec {
    pub(super) name: S<String>,
    pub(super) value: S<f64>,
    pub(super) unit: String,
    pub(super) symbol: Option<String>,
    #[serde(default)]
    pub(super) description: String,
    #[serde(default)]
    pub(super) tunable: bool,
    /// Lower bound a user may set (FMU `min`), optional.
    pub(super) min: Option<S<f64>>,
    pub(super) max: Option<S<f64>>,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct DerivedSpec {
    pub(super) name: S<String>,
    pub(super) expr: S<String>,
    #[serde(default)]
    pub(super) unit: String,
    #[serde(default)]
    pub(super) description: String,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct StateSpec {
    pub(super) name: S<String>,
    pub(super) unit: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) symbol: Option<String>,
}

#[derive(Deserialize, Clone)]
#[serde(untagged)]
pub(super) enum InputDefault {
    Number(f64),
    Parameter(String),
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct InputSpec {
    pub(super) name: S<String>,
    pub(super) unit: String,
    /// The value at the equilibrium: a number, or the name of a parameter
    /// whose value it takes (a load the equilibrium is designed for).
    pub(super) default: Option<S<InputDefault>>,
    #[serde(default)]
    pub(super) description: String,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct OutputSpec {
    pub(super) name: S<String>,
    pub(super) expr: S<String>,
    pub(super) unit: String,
    #[serde(default)]
    pub(super) description: String,
}

/// A condition the state must keep: `expr > 0` (the gap stays open, a
/// square-root argument stays positive). Simulators stop with `message`.
#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct ConstraintSpec {
    pub(super) name: S<String>,
    pub(super) expr: S<String>,
    pub(super) message: String,
}

#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct EquilibriumSpec {
    /// When true the values are an initial guess for Newton, not exact.
    #[serde(default)]
    pub(super) newton: bool,
    pub(super) values: BTreeMap<S<String>, S<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct VariantSpec {
    pub(super) name: S<String>,
    #[serde(default)]
    pub(super) description: String,
    #[serde(default)]
    pub(super) parameters: BTreeMap<S<String>, f64>,
    #[serde(default)]
    pub(super) derived: Vec<DerivedSpec>,
    #[serde(default)]
    pub(super) equations: Vec<S<String>>,
    pub(super) equilibrium: Option<EquilibriumSpec>,
}

/// A random profile `name(x)` (m) along a coordinate `x` (m): harmonic
/// superposition of a spectrum, its arguments expressions of the parameters.
#[derive(Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub(super) struct ProfileSpec {
    pub(super) name: S<String>,
    pub(super) unit: String,
    #[serde(default)]
    pub(super) description: String,
    /// The spectrum's family: `german` (the German high-speed spectrum, its
    /// constants `A`, `Omega_c`, `Omega_r`) or `table` (the points `table`).
    pub(super) spectrum: S<String>,
    #[serde(rename = "A")]
    pub(super) a: Option<S<String>>,
    #[serde(rename = "Omega_c")]
    pub(super) omega_c: Option<S<String>>,
    #[serde(rename = "Omega_r")]
    pub(super) omega_r: Option<S<String>>,
    /// `[[Omega, S], ...]` (rad/m, m^2/(rad/m)) of a measured spectrum.
    pub(super) table: Option<S<Vec<[f64; 2]>>>,
    #[serde(rename = "Omega_min")]
    pub(super) omega_min: S<String>,
    #[serde(rename = "Omega_max")]
    pub(super) omega_max: S<String>,
    pub(super) seed: S<String>,
    pub(super) harmonics: S<i64>,
}

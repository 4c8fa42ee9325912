//! A model with chosen parameter values, initial state and inputs, resolved
//! from the command line's `MODEL [--variant V] [--set NAME=VALUE]...`.

use crate::dynamics::model::Model;
use crate::dynamics::models;
use crate::dynamics::runtime;

/// Errors of user input naming models and variables.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    #[error("{0}")]
    Load(String),
    #[error("unknown model `{0}`; the models are: {1} (or give the path of a model file)")]
    UnknownModel(String, String),
    #[error("model `{0}` has no variant `{1}`; its variants are: {2}")]
    UnknownVariant(String, String, String),
    #[error("`{0}` is not NAME=VALUE")]
    BadAssignment(String),
    #[error("`{0}` in `{1}` is not a number")]
    BadNumber(String, String),
    #[error("`{0}` is not a parameter, state or input of {1}; known: {2}")]
    UnknownName(String, String, String),
    #[error("{0} = {1} is not finite")]
    NotFinite(String, f64),
    #[error("{name} = {value} {unit} is outside its range [{min}, {max}] (its model file's min and max; a delay is never negative)")]
    OutOfRange { name: String, value: f64, unit: String, min: f64, max: f64 },
    #[error(transparent)]
    Equilibrium(#[from] crate::dynamics::equilibrium::EquilibriumError),
}

/// A model with values for everything a simulation needs.
pub struct Scenario {
    pub model: &'static dyn Model,
    pub params: Vec<f64>,
    /// Initial state (default: the equilibrium for `params`).
    pub x0: Vec<f64>,
    pub inputs: Vec<f64>,
}

/// Whether a model argument names a file (a path or a `.toml` name) rather
/// than a built-in model: a path is a path, only a bare name is built in.
pub fn is_path(name: &str) -> bool {
    name.ends_with(".toml") || name.contains('/') || name.contains(std::path::MAIN_SEPARATOR)
}

/// Every variant of the model `name`, a built-in name or a model file (see
/// [`is_path`]): what `maglev fmu build NAME` and `maglev.fmu_build` build.
pub fn variants(name: &str) -> Result<Vec<&'static dyn Model>, ScenarioError> {
    if is_path(name) {
        let all = runtime::load(std::path::Path::new(name)).map_err(|e| ScenarioError::Load(e.to_string()))?;
        return Ok(all.into_iter().map(|m| m as &'static dyn Model).collect());
    }
    let base = find_model(name, None)?.info().name;
    Ok(models::ALL.iter().copied().filter(|x| x.info().name == base).collect())
}

/// Finds a built-in model by name, or loads the model file at a path (see
/// [`is_path`]), and picks the variant (default: the first).
pub fn find_model(name: &str, variant: Option<&str>) -> Result<&'static dyn Model, ScenarioError> {
    if is_path(name) {
        let all = runtime::load(std::path::Path::new(name)).map_err(|e| ScenarioError::Load(e.to_string()))?;
        let first = all.first().map(|m| m.info().name).unwrap_or_default().to_string();
        return match variant {
            None => all
                .first()
                .map(|&m| m as &'static dyn Model)
                .ok_or(ScenarioError::UnknownModel(name.into(), String::new())),
            Some(v) => all.iter().find(|m| m.info().variant == v).map(|&m| m as &'static dyn Model).ok_or_else(|| {
                let vs: Vec<&str> = all.iter().map(|m| m.info().variant).collect();
                ScenarioError::UnknownVariant(first, v.to_string(), vs.join(", "))
            }),
        };
    }
    if !models::ALL.iter().any(|m| m.info().name == name) {
        return Err(ScenarioError::UnknownModel(name.to_string(), models::catalogue()));
    }
    models::find(name, variant).ok_or_else(|| {
        let vs: Vec<&str> = models::ALL.iter().filter(|m| m.info().name == name).map(|m| m.info().variant).collect();
        ScenarioError::UnknownVariant(name.to_string(), variant.unwrap_or("").to_string(), vs.join(", "))
    })
}

/// Splits `NAME=VALUE`.
pub fn parse_assignment(s: &str) -> Result<(String, f64), ScenarioError> {
    let (k, v) = s.split_once('=').ok_or_else(|| ScenarioError::BadAssignment(s.to_string()))?;
    let val: f64 = v.trim().parse().map_err(|_| ScenarioError::BadNumber(v.to_string(), s.to_string()))?;
    if !val.is_finite() {
        return Err(ScenarioError::NotFinite(k.trim().to_string(), val));
    }
    Ok((k.trim().to_string(), val))
}

impl Scenario {
    /// Parameters first (so that the equilibrium follows them), then states and inputs.
    pub fn new(model: &'static dyn Model, sets: &[String]) -> Result<Self, ScenarioError> {
        let assigns: Vec<(String, f64)> = sets.iter().map(|s| parse_assignment(s)).collect::<Result<_, _>>()?;
        Self::with_values(model, &assigns)
    }

    /// The same from `(name, value)` pairs (the Python package's `set={...}`),
    /// checked the same way: known names, finite values within their ranges.
    pub fn with_values(model: &'static dyn Model, assigns: &[(String, f64)]) -> Result<Self, ScenarioError> {
        let info = model.info();
        if let Some((k, v)) = assigns.iter().find(|(_, v)| !v.is_finite()) {
            return Err(ScenarioError::NotFinite(k.clone(), *v));
        }
        let mut params = info.default_params();
        for (k, v) in assigns {
            if let Some(i) = info.param_index(k) {
                let q = &info.params[i];
                let (min, max) = q.bounds();
                if !q.admits(*v) {
                    return Err(ScenarioError::OutOfRange {
                        name: k.clone(),
                        value: *v,
                        unit: q.unit.to_string(),
                        min,
                        max,
                    });
                }
                params[i] = *v;
            }
        }
        // the inputs' defaults follow the parameters they name (a design load)
        let mut inputs = info.default_inputs(&params);
        for (k, v) in assigns {
            if info.param_index(k).is_some() {
                continue;
            } else if let Some(i) = info.inputs.iter().position(|q| q.name == k) {
                inputs[i] = *v;
            } else if info.state_index(k).is_none() {
                let mut known: Vec<&str> = info.params.iter().map(|p| p.name).collect();
                known.extend(info.states.iter().map(|s| s.name));
                known.extend(info.inputs.iter().map(|s| s.name));
                return Err(ScenarioError::UnknownName(k.clone(), info.full_name(), known.join(", ")));
            }
        }
        // the start: the equilibrium (checked), unless every state is given
        let every_state_given = info.states.iter().all(|s| assigns.iter().any(|(k, _)| k == s.name));
        let mut x0 = if every_state_given {
            vec![0.0; info.n_states()]
        } else {
            crate::dynamics::equilibrium::at_rest(model, &params)?
        };
        for (k, v) in assigns {
            if let Some(i) = info.state_index(k) {
                x0[i] = *v;
            }
        }
        Ok(Scenario { model, params, x0, inputs })
    }
}

//! A model's description as a user sees it (`maglev models --json`,
//! `maglev.models()`, `maglev.Model`).

use serde::Serialize;

use crate::dynamics::model::Model;

/// The equilibrium state of a model at parameters `p` and inputs `u`
/// (`maglev.Model.equilibrium`).
pub use crate::dynamics::equilibrium::equilibrium;

/// A parameter as a user sees it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ParameterSummary {
    pub name: String,
    /// The paper's symbol.
    pub symbol: String,
    /// SI unit.
    pub unit: String,
    pub description: String,
    /// Default value, in `unit`.
    pub value: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Whether it is a delay of the model.
    pub delay: bool,
}

/// A state, output or input as a user sees it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct VariableSummary {
    pub name: String,
    /// SI unit.
    pub unit: String,
    pub description: String,
}

/// A model's description: what `maglev models --json` lists.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ModelSummary {
    pub name: String,
    /// Empty for a model without variants.
    pub variant: String,
    pub description: String,
    pub variant_description: String,
    /// Paper and equation numbers.
    pub source: String,
    /// The model file it was read from; None for a built-in model (compiled
    /// in: [`ModelSummary::export`] prints its file).
    pub file: Option<String>,
    /// For a built-in model, the command that prints its model file (the
    /// start of a model of one's own): `maglev models --export NAME`.
    pub export: Option<String>,
    pub parameters: Vec<ParameterSummary>,
    pub states: Vec<VariableSummary>,
    pub inputs: Vec<VariableSummary>,
    pub outputs: Vec<VariableSummary>,
}

impl ModelSummary {
    pub fn of(model: &dyn Model) -> Self {
        let info = model.info();
        let built_in = model.model_file_text().is_none();
        let var = |name: &str, unit: &str, description: &str| VariableSummary {
            name: name.into(),
            unit: unit.into(),
            description: description.into(),
        };
        ModelSummary {
            name: info.name.into(),
            variant: info.variant.into(),
            description: info.description.into(),
            variant_description: info.variant_description.into(),
            source: info.source.into(),
            file: (!built_in).then(|| info.file.into()),
            export: built_in.then(|| format!("maglev models --export {}", info.name)),
            parameters: info
                .params
                .iter()
                .map(|p| ParameterSummary {
                    name: p.name.into(),
                    symbol: p.symbol.into(),
                    unit: p.unit.into(),
                    description: p.description.into(),
                    value: p.value,
                    min: p.min,
                    max: p.max,
                    delay: p.is_delay,
                })
                .collect(),
            states: info.states.iter().map(|q| var(q.name, q.unit, q.description)).collect(),
            inputs: info.inputs.iter().map(|q| var(q.name, q.unit, q.description)).collect(),
            outputs: info.outputs.iter().map(|q| var(q.name, q.unit, q.description)).collect(),
        }
    }
}

//! `modelDescription.xml` of an FMU, FMI 2.0 ([`fmi2`], written with
//! `fmi-schema`'s types) or FMI 3.0 ([`fmi3`]), from one table of the
//! variables ([`variables`]) and of their types ([`types`]) that both
//! versions write: the same names, value references, causalities, start
//! values, units, quantities and bounds.

mod fmi2;
mod fmi3;

use std::collections::BTreeMap;

use super::{units, Layout, Role, StabilityVar, Version};
use crate::dynamics::model::Model;

/// Errors building a model description.
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error("variable name `{0}` is used twice in {1}")]
    DuplicateName(String, String),
    #[error("cannot write the XML: {0}")]
    Xml(String),
    #[error("the start values: {0}")]
    Equilibrium(#[from] crate::dynamics::equilibrium::EquilibriumError),
}

/// Start value of each state: the equilibrium at the default parameters
/// and inputs (refused where it is not one).
pub fn default_start_states(model: &dyn Model) -> Result<Vec<f64>, DescriptionError> {
    Ok(crate::dynamics::equilibrium::at_rest(model, &model.info().default_params())?)
}

/// The modelDescription of a model variant in an FMI version.
pub fn model_description(model: &dyn Model, version: Version) -> Result<String, DescriptionError> {
    let layout = Layout::new(model);
    if let Some(n) = layout.duplicate_name() {
        return Err(DescriptionError::DuplicateName(n.to_string(), model.info().full_name()));
    }
    let vars = variables(model, &layout)?;
    match version {
        Version::Fmi2 => fmi2::write(model, &layout, &vars),
        Version::Fmi3 => Ok(fmi3::write(model, &layout, &vars)),
    }
}

/// A variable's causality (FMI 2.0 and 3.0 alike).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Causality {
    Parameter,
    Input,
    Output,
}

/// A variable's variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Variability {
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// A variable's `initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Initial {
    Exact,
    Calculated,
}

/// One Real (FMI 3.0: Float64) variable of the layout, as both versions declare it.
#[derive(Clone, Debug)]
pub(crate) struct Variable {
    pub role: Role,
    pub name: String,
    pub vr: u32,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Option<Initial>,
    pub start: Option<f64>,
    /// The name of its type definition ([`types`]).
    pub declared_type: String,
}

/// A type definition: unit (when it is an SI unit), quantity and bounds.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TypeDef {
    pub unit: String,
    pub quantity: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl TypeDef {
    /// Whether the unit is declared (one the unit grammar reads as SI).
    pub fn known_unit(&self) -> bool {
        units::parse(&self.unit).is_some()
    }

    /// The type's name: unit, quantity and bounds, so that variables alike share one type.
    pub fn key(&self) -> String {
        let mut k = self.unit.clone();
        if let Some(q) = self.quantity {
            k.push_str(&format!(" ({q})"));
        }
        if let Some(m) = self.min {
            k.push_str(&format!(" [>= {m}]"));
        }
        if let Some(m) = self.max {
            k.push_str(&format!(" [<= {m}]"));
        }
        k
    }
}

/// The type of a role: its unit, the quantity of that unit, and the bounds
/// the FMU enforces (parameters' ranges, delays within the integrator's
/// limits, the solver settings' ranges).
pub(crate) fn type_of(layout: &Layout, r: Role) -> TypeDef {
    let info = layout.info;
    let (min, max) = match r {
        Role::Param(k) if info.params[k].is_delay => {
            (Some(info.params[k].bounds().0), Some(info.params[k].max.unwrap_or(crate::dynamics::dde::limits::DELAY.1)))
        }
        Role::Param(k) => (info.params[k].min, info.params[k].max),
        Role::Solver(s) => (Some(s.range().0), Some(s.range().1)),
        _ => (None, None),
    };
    let unit = layout.unit(r).to_string();
    let quantity = match r {
        // the real part of a characteristic root: the rate at which a disturbance grows (1/s)
        Role::Stability(StabilityVar::Rightmost) => Some("GrowthRate"),
        _ => units::quantity(&unit),
    };
    TypeDef { quantity, unit, min, max }
}

/// Every type definition of the layout, by name.
pub(crate) fn types(layout: &Layout) -> BTreeMap<String, TypeDef> {
    layout.roles.iter().map(|&r| type_of(layout, r)).map(|t| (t.key(), t)).collect()
}

/// The units the type definitions use (those the unit grammar reads), sorted.
pub(crate) fn unit_names(types: &BTreeMap<String, TypeDef>) -> Vec<String> {
    let mut names: Vec<String> = types.values().filter(|t| t.known_unit()).map(|t| t.unit.clone()).collect();
    names.sort();
    names.dedup();
    names
}

/// The Real variables of the layout with their attributes, in value-reference order.
pub(crate) fn variables(model: &dyn Model, layout: &Layout) -> Result<Vec<Variable>, DescriptionError> {
    let info = model.info();
    let x0 = default_start_states(model)?;
    let mut vars = Vec::new();
    for (vr, &r) in layout.roles.iter().enumerate() {
        let (causality, variability, initial, start, description) = match r {
            Role::Param(k) => {
                let p = &info.params[k];
                let var = if p.tunable { Variability::Tunable } else { Variability::Fixed };
                let desc = if p.symbol != p.name {
                    format!("{} ({})", p.description, p.symbol)
                } else {
                    p.description.to_string()
                };
                (Causality::Parameter, var, Some(Initial::Exact), Some(p.value), desc)
            }
            Role::Solver(s) => (
                Causality::Parameter,
                Variability::Fixed,
                Some(Initial::Exact),
                Some(s.default_value()),
                s.description().to_string(),
            ),
            Role::State(k) => (
                Causality::Output,
                Variability::Continuous,
                Some(Initial::Exact),
                Some(x0[k]),
                format!("state: {}; start = equilibrium unless set before initialisation", info.states[k].description),
            ),
            Role::Output(k) => (
                Causality::Output,
                Variability::Continuous,
                Some(Initial::Calculated),
                None,
                info.outputs[k].description.to_string(),
            ),
            Role::Input(k) => (
                Causality::Input,
                Variability::Continuous,
                None,
                Some(info.inputs[k].default),
                info.inputs[k].description.to_string(),
            ),
            Role::StartOffset(k) => (
                Causality::Parameter,
                Variability::Fixed,
                Some(Initial::Exact),
                Some(0.0),
                format!(
                    "offset of {}'s start from the equilibrium (or from its start value, if set): the initial disturbance, settable from SSP",
                    info.states[k].name
                ),
            ),
            Role::Stability(v) => (
                Causality::Output,
                Variability::Discrete,
                Some(Initial::Calculated),
                None,
                stability_description(info, v),
            ),
        };
        vars.push(Variable {
            role: r,
            name: layout.name(r).to_string(),
            vr: vr as u32,
            description,
            causality,
            variability,
            initial,
            start,
            declared_type: type_of(layout, r).key(),
        });
    }
    Ok(vars)
}

/// What a stability output reports.
pub(crate) fn stability_description(info: &crate::dynamics::model::ModelInfo, v: StabilityVar) -> String {
    match v {
        StabilityVar::Rightmost => "linear stability of the equilibrium at the parameters in force: the real part of the rightmost characteristic root (negative: stable); recomputed at initialisation and when a parameter changes, never inside a step (as `maglev analyze stability`)".into(),
        StabilityVar::CriticalDelay(k) => {
            let d = info.params[info.delay_params()[k]].name;
            format!("the smallest value of the delay {d}, the other parameters as in force, at which the equilibrium loses stability (+inf: at none; the lowest value of {d}: unstable already there); recomputed at initialisation and when a parameter changes (as `maglev analyze critical-delay --delay {d}`)")
        }
    }
}

/// The description of `solver.method`.
pub(crate) const METHOD_DESCRIPTION: &str =
    "integrator: 0 = adaptive Dormand-Prince 5(4) with dense output, 1 = fixed-step RK4 (solver.rk4_step)";

/// The input value references each output depends on directly (none: no
/// feedthrough), from the generated Jacobian's pattern.
pub(crate) fn output_dependencies(layout: &Layout, output: usize) -> Vec<u32> {
    layout.info.jac_yu_pattern.iter().filter(|&&(o, _)| o == output).map(|&(_, j)| layout.vr(Role::Input(j))).collect()
}

/// `description` of the model in the model description.
pub(crate) fn model_text(model: &dyn Model) -> String {
    let info = model.info();
    if info.variant_description.is_empty() {
        format!("{} ({})", info.description, info.source)
    } else {
        format!("{}; variant {}: {} ({})", info.description, info.variant, info.variant_description, info.source)
    }
}

/// The default experiment both versions declare: 2 s, steps of 1 ms.
pub(crate) const DEFAULT_EXPERIMENT: (f64, f64, f64, f64) = (0.0, 2.0, 1e-6, 1e-3);

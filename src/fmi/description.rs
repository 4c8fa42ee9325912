//! `modelDescription.xml`, written with `fmi-schema`'s FMI 2.0 types.

use std::collections::BTreeMap;

use fmi_schema::fmi2::{
    BaseUnit, Category, Causality, CoSimulation, DefaultExperiment, DisplayUnit, Fmi2ModelDescription, Fmi2Unit,
    Fmi2VariableDependency, Initial, Integer, LogCategories, ModelStructure, ModelVariables, Outputs, Real,
    RealAttributes, ScalarVariable, ScalarVariableElement, SimpleType, SimpleTypeElement, TypeDefinitions,
    UnitDefinitions, Variability,
};

use super::{model_identifier, units, Layout, LogCategory, Role, METHOD_NAME, VR_METHOD};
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

/// Key of a SimpleType: unit and bounds.
fn type_key(unit: &str, min: Option<f64>, max: Option<f64>) -> String {
    let mut k = unit.to_string();
    if let Some(m) = min {
        k.push_str(&format!(" [>= {m}]"));
    }
    if let Some(m) = max {
        k.push_str(&format!(" [<= {m}]"));
    }
    k
}

/// Start value of each state: the equilibrium at the default parameters
/// and inputs (refused where it is not one).
pub fn default_start_states(model: &dyn Model) -> Result<Vec<f64>, DescriptionError> {
    Ok(crate::dynamics::equilibrium::at_rest(model, &model.info().default_params())?)
}

/// The modelDescription of a model variant.
pub fn model_description(model: &dyn Model) -> Result<String, DescriptionError> {
    let info = model.info();
    let layout = Layout::new(model);
    if let Some(n) = layout.duplicate_name() {
        return Err(DescriptionError::DuplicateName(n.to_string(), info.full_name()));
    }
    let x0 = default_start_states(model)?;

    // unit and type definitions
    let mut types: BTreeMap<String, (String, Option<f64>, Option<f64>)> = BTreeMap::new();
    let bounds = |r: Role| -> (Option<f64>, Option<f64>) {
        match r {
            Role::Param(k) if info.params[k].is_delay => (
                Some(info.params[k].bounds().0),
                Some(info.params[k].max.unwrap_or(crate::dynamics::dde::limits::DELAY.1)),
            ),
            Role::Param(k) => (info.params[k].min, info.params[k].max),
            Role::Solver(s) => (Some(s.range().0), Some(s.range().1)),
            _ => (None, None),
        }
    };
    for &r in &layout.roles {
        let (lo, hi) = bounds(r);
        let u = layout.unit(r);
        types.insert(type_key(u, lo, hi), (u.to_string(), lo, hi));
    }
    let mut unit_names: Vec<String> = types.values().map(|t| t.0.clone()).collect();
    unit_names.sort();
    unit_names.dedup();
    let unit_definitions = UnitDefinitions {
        units: unit_names
            .iter()
            .filter_map(|u| {
                let d = units::parse(u)?;
                let e = |v: i32| if v == 0 { None } else { Some(v) };
                Some(Fmi2Unit {
                    name: u.clone(),
                    base_unit: Some(BaseUnit {
                        kg: e(d.0[0]),
                        m: e(d.0[1]),
                        s: e(d.0[2]),
                        a: e(d.0[3]),
                        k: e(d.0[4]),
                        mol: e(d.0[5]),
                        cd: e(d.0[6]),
                        rad: e(d.0[7]),
                        factor: None,
                        offset: None,
                    }),
                    display_unit: units::display_unit(u)
                        .map(|(n, f)| {
                            vec![DisplayUnit { name: n.to_string(), factor: Some(f), offset: None, inverse: None }]
                        })
                        .unwrap_or_default(),
                })
            })
            .collect(),
    };
    let known_unit = |u: &str| units::parse(u).is_some();
    let type_definitions = TypeDefinitions {
        types: types
            .iter()
            .map(|(name, (u, lo, hi))| SimpleType {
                name: name.clone(),
                description: None,
                elem: SimpleTypeElement::Real(RealAttributes {
                    quantity: None,
                    unit: if known_unit(u) { Some(u.clone()) } else { None },
                    display_unit: if known_unit(u) { units::display_unit(u).map(|d| d.0.to_string()) } else { None },
                    relative_quantity: None,
                    min: *lo,
                    max: *hi,
                    nominal: None,
                    unbounded: None,
                }),
            })
            .collect(),
    };

    // variables
    let mut variables = Vec::new();
    for (vr, &r) in layout.roles.iter().enumerate() {
        let (lo, hi) = bounds(r);
        let declared = Some(type_key(layout.unit(r), lo, hi));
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
        };
        variables.push(ScalarVariable {
            name: layout.name(r).to_string(),
            value_reference: vr as u32,
            description: if description.is_empty() { None } else { Some(description) },
            causality,
            variability: Some(variability),
            initial,
            elem: ScalarVariableElement::Real(Real { declared_type: declared, start, derivative: None, reinit: None }),
        });
    }
    variables.push(ScalarVariable {
        name: METHOD_NAME.to_string(),
        value_reference: VR_METHOD,
        description: Some(
            "integrator: 0 = adaptive Dormand-Prince 5(4) with dense output, 1 = fixed-step RK4 (solver.rk4_step)"
                .into(),
        ),
        causality: Causality::Parameter,
        variability: Some(Variability::Fixed),
        initial: Some(Initial::Exact),
        elem: ScalarVariableElement::Integer(Integer { declared_type: None, start: Some(0) }),
    });

    // model structure (indices are 1-based positions in ModelVariables)
    let index_of = |r: Role| layout.vr(r) + 1;
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for &r in &layout.roles {
        match r {
            Role::State(_) => outputs.push(Fmi2VariableDependency {
                index: index_of(r),
                dependencies: vec![],
                dependencies_kind: vec![],
            }),
            Role::Output(k) => {
                let deps: Vec<u32> = info
                    .jac_yu_pattern
                    .iter()
                    .filter(|&&(o, _)| o == k)
                    .map(|&(_, j)| index_of(Role::Input(j)))
                    .collect();
                outputs.push(Fmi2VariableDependency {
                    index: index_of(r),
                    dependencies: deps,
                    dependencies_kind: vec![],
                });
                initial_unknowns.push(Fmi2VariableDependency {
                    index: index_of(r),
                    dependencies: vec![],
                    dependencies_kind: vec![],
                });
            }
            _ => {}
        }
    }
    let no_feedthrough: Vec<u32> = outputs.iter().filter(|u| u.dependencies.is_empty()).map(|u| u.index).collect();
    let id = model_identifier(info);
    let description = if info.variant_description.is_empty() {
        format!("{} ({})", info.description, info.source)
    } else {
        format!("{}; variant {}: {} ({})", info.description, info.variant, info.variant_description, info.source)
    };
    let md = Fmi2ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.full_name(),
        guid: info.guid.into(),
        description: Some(description),
        author: None,
        version: Some(env!("CARGO_PKG_VERSION").into()),
        copyright: None,
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some(format!("maglev {}", crate::VERSION)),
        generation_date_and_time: None,
        variable_naming_convention: Some("flat".into()),
        number_of_event_indicators: None,
        model_exchange: None,
        co_simulation: Some(CoSimulation {
            model_identifier: id,
            needs_execution_tool: Some(false),
            can_handle_variable_communication_step_size: Some(true),
            can_interpolate_inputs: Some(false),
            max_output_derivative_order: Some(0),
            can_run_asynchronuously: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivative: Some(true),
            source_files: None,
        }),
        // written separately below: fmi-schema 0.8 puts them before UnitDefinitions
        log_categories: None,
        default_experiment: None,
        unit_definitions: Some(unit_definitions),
        type_definitions: Some(type_definitions),
        model_variables: ModelVariables { variables },
        model_structure: ModelStructure {
            outputs: Outputs { unknowns: outputs },
            derivatives: Default::default(),
            initial_unknowns: fmi_schema::fmi2::InitialUnknowns { unknowns: initial_unknowns },
        },
    };
    let xml = fmi_schema::serialize(&md, false).map_err(|e| DescriptionError::Xml(e.to_string()))?;
    let categories = LogCategories {
        categories: LogCategory::ALL
            .iter()
            .map(|c| Category { name: c.name().to_string(), description: Some(c.description().to_string()) })
            .collect(),
    };
    let experiment =
        DefaultExperiment { start_time: Some(0.0), stop_time: Some(2.0), tolerance: Some(1e-6), step_size: Some(1e-3) };
    let xerr = |e: fmi_schema::Error| DescriptionError::Xml(e.to_string());
    let middle = fmi_schema::serialize(&categories, true).map_err(xerr)?
        + &fmi_schema::serialize(&experiment, true).map_err(xerr)?;
    // The FMI 2.0 schema orders ..., TypeDefinitions, LogCategories, DefaultExperiment, ModelVariables.
    let at = xml.find("<ModelVariables").ok_or_else(|| DescriptionError::Xml("no ModelVariables element".into()))?;
    let xml = format!("{}{}{}", &xml[..at], middle, &xml[at..]);
    // fmi-schema 0.8 always writes the (here empty) Derivatives list, which
    // the schema forbids for a Co-Simulation FMU without continuous states.
    let xml = xml.replace("<Derivatives/>", "").replace("<InitialUnknowns/>", "");
    Ok(mark_no_feedthrough(&xml, &no_feedthrough))
}

/// fmi-schema 0.8 drops an empty `dependencies` list, which FMI reads as
/// "depends on every input"; an output without direct feedthrough needs
/// `dependencies=""`. This adds it to those `Unknown`s of `<Outputs>`.
fn mark_no_feedthrough(xml: &str, indices: &[u32]) -> String {
    let (Some(start), Some(end)) = (xml.find("<Outputs>"), xml.find("</Outputs>")) else {
        return xml.to_string();
    };
    let mut block = xml[start..end].to_string();
    for i in indices {
        block =
            block.replace(&format!("<Unknown index=\"{i}\"/>"), &format!("<Unknown index=\"{i}\" dependencies=\"\"/>"));
    }
    format!("{}{}{}", &xml[..start], block, &xml[end..])
}

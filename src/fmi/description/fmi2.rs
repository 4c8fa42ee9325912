//! The FMI 2.0 model description, written with `fmi-schema`'s FMI 2.0 types
//! from the shared table of [`super::variables`].

use fmi_schema::fmi2::{
    BaseUnit, Category, Causality, CoSimulation, DefaultExperiment, DisplayUnit, Fmi2ModelDescription, Fmi2Unit,
    Fmi2VariableDependency, Initial, Integer, LogCategories, ModelStructure, ModelVariables, Outputs, Real,
    RealAttributes, ScalarVariable, ScalarVariableElement, SimpleType, SimpleTypeElement, TypeDefinitions,
    UnitDefinitions, Variability,
};

use super::{DescriptionError, Variable};
use crate::dynamics::model::Model;
use crate::fmi::{model_identifier, units, Layout, LogCategory, Role, Version, METHOD_NAME};

fn causality(c: super::Causality) -> Causality {
    match c {
        super::Causality::Parameter => Causality::Parameter,
        super::Causality::Input => Causality::Input,
        super::Causality::Output => Causality::Output,
    }
}

fn variability(v: super::Variability) -> Variability {
    match v {
        super::Variability::Fixed => Variability::Fixed,
        super::Variability::Tunable => Variability::Tunable,
        super::Variability::Discrete => Variability::Discrete,
        super::Variability::Continuous => Variability::Continuous,
    }
}

fn initial(i: super::Initial) -> Initial {
    match i {
        super::Initial::Exact => Initial::Exact,
        super::Initial::Calculated => Initial::Calculated,
    }
}

/// The FMI 2.0 modelDescription.xml.
pub(super) fn write(model: &dyn Model, layout: &Layout, vars: &[Variable]) -> Result<String, DescriptionError> {
    let info = model.info();
    let types = super::types(layout);
    let unit_definitions = UnitDefinitions {
        units: super::unit_names(&types)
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
    let type_definitions = TypeDefinitions {
        types: types
            .iter()
            .map(|(name, t)| SimpleType {
                name: name.clone(),
                description: None,
                elem: SimpleTypeElement::Real(RealAttributes {
                    quantity: t.quantity.map(str::to_string),
                    unit: t.known_unit().then(|| t.unit.clone()),
                    display_unit: if t.known_unit() {
                        units::display_unit(&t.unit).map(|d| d.0.to_string())
                    } else {
                        None
                    },
                    relative_quantity: None,
                    min: t.min,
                    max: t.max,
                    nominal: None,
                    unbounded: None,
                }),
            })
            .collect(),
    };

    let mut variables: Vec<ScalarVariable> = vars
        .iter()
        .map(|v| ScalarVariable {
            name: v.name.clone(),
            value_reference: v.vr,
            description: (!v.description.is_empty()).then(|| v.description.clone()),
            causality: causality(v.causality),
            variability: Some(variability(v.variability)),
            initial: v.initial.map(initial),
            elem: ScalarVariableElement::Real(Real {
                declared_type: Some(v.declared_type.clone()),
                start: v.start,
                derivative: None,
                reinit: None,
            }),
        })
        .collect();
    variables.push(ScalarVariable {
        name: METHOD_NAME.to_string(),
        value_reference: layout.method_vr(Version::Fmi2),
        description: Some(super::METHOD_DESCRIPTION.into()),
        causality: Causality::Parameter,
        variability: Some(Variability::Fixed),
        initial: Some(Initial::Exact),
        elem: ScalarVariableElement::Integer(Integer { declared_type: None, start: Some(0) }),
    });

    // model structure (indices are 1-based positions in ModelVariables)
    let index_of = |vr: u32| vr + 1;
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for v in vars {
        let unknown =
            |dependencies| Fmi2VariableDependency { index: index_of(v.vr), dependencies, dependencies_kind: vec![] };
        match v.role {
            Role::State(_) => outputs.push(unknown(vec![])),
            Role::Output(k) => {
                outputs.push(unknown(super::output_dependencies(layout, k).into_iter().map(index_of).collect()));
                initial_unknowns.push(unknown(vec![]));
            }
            Role::Stability(_) => {
                outputs.push(unknown(vec![]));
                initial_unknowns.push(unknown(vec![]));
            }
            _ => {}
        }
    }
    let no_feedthrough: Vec<u32> = outputs.iter().filter(|u| u.dependencies.is_empty()).map(|u| u.index).collect();
    let md = Fmi2ModelDescription {
        fmi_version: Version::Fmi2.number().into(),
        model_name: info.full_name(),
        guid: info.guid.into(),
        description: Some(super::model_text(model)),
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
            model_identifier: model_identifier(info),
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
            .map(|c| Category {
                name: c.name().to_string(),
                description: Some(c.description_in(Version::Fmi2).to_string()),
            })
            .collect(),
    };
    let (start, stop, tolerance, step) = super::DEFAULT_EXPERIMENT;
    let experiment = DefaultExperiment {
        start_time: Some(start),
        stop_time: Some(stop),
        tolerance: Some(tolerance),
        step_size: Some(step),
    };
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

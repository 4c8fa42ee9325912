//! The FMI 3.0 model description (FMI 3.0, sec. 2.4), written as text from
//! the shared table of [`super::variables`]: the elements in the schema's
//! order (CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories,
//! DefaultExperiment, ModelVariables, ModelStructure), the independent
//! variable `time` that FMI 3.0 requires, and value references unique across
//! types.

use std::fmt::Write;

use super::{Causality, Initial, Variability, Variable};
use crate::dynamics::model::Model;
use crate::fmi::package::esc;
use crate::fmi::{model_identifier, units, Layout, LogCategory, Role, Version, METHOD_NAME, TIME_NAME};

/// A number as an XML `double`: the shortest text that reads back as the same value.
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn causality(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn initial(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Calculated => "calculated",
    }
}

/// ` name="value"` for an attribute that is there.
fn attr(name: &str, value: Option<String>) -> String {
    value.map(|v| format!(" {name}=\"{}\"", esc(&v))).unwrap_or_default()
}

/// The FMI 3.0 modelDescription.xml.
pub(super) fn write(model: &dyn Model, layout: &Layout, vars: &[Variable]) -> String {
    let info = model.info();
    let mut types = super::types(layout);
    // `time`'s type (by declaredType, which more readers know than a unit on the variable)
    let time_type = super::TypeDef { unit: "s".into(), quantity: units::quantity("s"), min: None, max: None };
    let time_key = time_type.key();
    types.insert(time_key.clone(), time_type);
    let mut x = String::new();
    // writing into a String cannot fail
    let mut w = |s: String| x.push_str(&s);
    w("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n".into());
    w(format!(
        "<fmiModelDescription fmiVersion=\"{}\" modelName=\"{}\" instantiationToken=\"{}\" description=\"{}\" version=\"{}\" license=\"MIT OR Apache-2.0\" generationTool=\"{}\" variableNamingConvention=\"flat\">\n",
        Version::Fmi3.number(),
        esc(&info.full_name()),
        esc(info.guid),
        esc(&super::model_text(model)),
        env!("CARGO_PKG_VERSION"),
        esc(&format!("maglev {}", crate::VERSION)),
    ));
    w(format!(
        "  <CoSimulation modelIdentifier=\"{}\" needsExecutionTool=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" providesDirectionalDerivatives=\"true\" providesAdjointDerivatives=\"false\" providesPerElementDependencies=\"false\" canHandleVariableCommunicationStepSize=\"true\" maxOutputDerivativeOrder=\"0\" providesIntermediateUpdate=\"false\" mightReturnEarlyFromDoStep=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" hasEventMode=\"false\" providesEvaluateDiscreteStates=\"false\"/>\n",
        esc(&model_identifier(info))
    ));

    w("  <UnitDefinitions>\n".into());
    for u in super::unit_names(&types) {
        let Some(d) = units::parse(&u) else { continue };
        let names = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"];
        let base: String =
            names.iter().zip(d.0).filter(|(_, e)| *e != 0).map(|(n, e)| format!(" {n}=\"{e}\"")).collect();
        w(format!("    <Unit name=\"{}\">\n      <BaseUnit{base}/>\n", esc(&u)));
        if let Some((name, factor)) = units::display_unit(&u) {
            w(format!("      <DisplayUnit name=\"{}\" factor=\"{}\"/>\n", esc(name), num(factor)));
        }
        w("    </Unit>\n".into());
    }
    w("  </UnitDefinitions>\n".into());

    w("  <TypeDefinitions>\n".into());
    for (name, t) in &types {
        let unit = t.known_unit().then(|| t.unit.clone());
        let display = if t.known_unit() { units::display_unit(&t.unit).map(|d| d.0.to_string()) } else { None };
        w(format!(
            "    <Float64Type name=\"{}\"{}{}{}{}{}/>\n",
            esc(name),
            attr("quantity", t.quantity.map(str::to_string)),
            attr("unit", unit),
            attr("displayUnit", display),
            attr("min", t.min.map(num)),
            attr("max", t.max.map(num)),
        ));
    }
    w("  </TypeDefinitions>\n".into());

    w("  <LogCategories>\n".into());
    for c in LogCategory::ALL {
        w(format!("    <Category name=\"{}\" description=\"{}\"/>\n", c.name(), esc(c.description_in(Version::Fmi3))));
    }
    w("  </LogCategories>\n".into());
    let (start, stop, tolerance, step) = super::DEFAULT_EXPERIMENT;
    w(format!(
        "  <DefaultExperiment startTime=\"{}\" stopTime=\"{}\" tolerance=\"{}\" stepSize=\"{}\"/>\n",
        num(start),
        num(stop),
        num(tolerance),
        num(step)
    ));

    w("  <ModelVariables>\n".into());
    for v in vars {
        w(format!(
            "    <Float64 name=\"{}\" valueReference=\"{}\"{} causality=\"{}\" variability=\"{}\" declaredType=\"{}\"{}{}/>\n",
            esc(&v.name),
            v.vr,
            attr("description", (!v.description.is_empty()).then(|| v.description.clone())),
            causality(v.causality),
            variability(v.variability),
            esc(&v.declared_type),
            attr("initial", v.initial.map(|i| initial(i).to_string())),
            attr("start", v.start.map(num)),
        ));
    }
    if let Some(t) = layout.time_vr(Version::Fmi3) {
        w(format!(
            "    <Float64 name=\"{TIME_NAME}\" valueReference=\"{t}\" description=\"simulation time\" causality=\"independent\" variability=\"continuous\" declaredType=\"{}\"/>\n",
            esc(&time_key)
        ));
    }
    w(format!(
        "    <Int32 name=\"{METHOD_NAME}\" valueReference=\"{}\" description=\"{}\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\" min=\"0\" max=\"1\" start=\"0\"/>\n",
        layout.method_vr(Version::Fmi3),
        esc(super::METHOD_DESCRIPTION)
    ));
    w("  </ModelVariables>\n".into());

    // outputs: the states (no feedthrough) and the model's outputs (their
    // inputs by the Jacobian's pattern); initial unknowns: the calculated outputs
    let list = |vrs: &[u32]| vrs.iter().map(u32::to_string).collect::<Vec<_>>().join(" ");
    let mut outputs = String::new();
    let mut initial_unknowns = String::new();
    for v in vars {
        match v.role {
            Role::State(_) => {
                let _ = writeln!(outputs, "    <Output valueReference=\"{}\" dependencies=\"\"/>", v.vr);
            }
            Role::Output(k) => {
                let deps = super::output_dependencies(layout, k);
                let _ = writeln!(outputs, "    <Output valueReference=\"{}\" dependencies=\"{}\"/>", v.vr, list(&deps));
                let _ = writeln!(initial_unknowns, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
            }
            Role::Stability(_) => {
                let _ = writeln!(outputs, "    <Output valueReference=\"{}\" dependencies=\"\"/>", v.vr);
                let _ = writeln!(initial_unknowns, "    <InitialUnknown valueReference=\"{}\"/>", v.vr);
            }
            _ => {}
        }
    }
    w(format!("  <ModelStructure>\n{outputs}{initial_unknowns}  </ModelStructure>\n"));
    w("</fmiModelDescription>\n".into());
    x
}

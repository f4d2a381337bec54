//! modelDescription.xml for FMI 3.0: a second writer over the same variable table and the same
//! template as FMI 2.0's ([`crate::fmi::xml`]), whose units, log categories and default
//! experiment it writes unchanged. What differs: `fmiVersion="3.0"`, `instantiationToken` (the
//! FMI 2.0 GUID), the interface element(s) with FMI 3.0's capability flags, typed variable
//! elements (Float64, Int32, Boolean, String), and `<ModelStructure>` by value reference.

use super::structure::{is_unknown, knowns, Phase};
use crate::fmi::guid::guid;
use crate::fmi::model::{Access, FmuModel, Variable};
use crate::fmi::xml::{
    bound, default_experiment, escape, log_categories, start_value, unit_definitions, Template,
};
use std::fmt::Write as _;

/// The Co-Simulation capability flags (FMI 3.0.2, section 4.2.3). Each states what the code
/// does; change one only together with it.
pub const CO_SIMULATION_CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    // No global state: any number of instances, on any threads.
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    // fmi3Get/Set/FreeFMUState and the serialization functions (FMI 2.0's code and format).
    ("canGetAndSetFMUState", "true"),
    ("canSerializeFMUState", "true"),
    // fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative return fmi3Error.
    ("providesDirectionalDerivatives", "false"),
    ("providesAdjointDerivatives", "false"),
    ("canHandleVariableCommunicationStepSize", "true"),
    // fmi3GetOutputDerivatives returns fmi3Error.
    ("maxOutputDerivativeOrder", "0"),
    // fmi3DoStep never calls intermediateUpdate and never returns early.
    ("providesIntermediateUpdate", "false"),
    ("mightReturnEarlyFromDoStep", "false"),
    ("canReturnEarlyAfterIntermediateUpdate", "false"),
    // eventModeUsed = true is refused at instantiation; fmi3EnterStepMode returns fmi3Error.
    ("hasEventMode", "false"),
    ("providesEvaluateDiscreteStates", "false"),
];

/// The FMI 2.0 template made FMI 3.0's: each replaced text must be there exactly once.
fn template(t: &Template) -> Result<String, String> {
    let mut text = t.text.to_string();
    let cosim_start = text.find("  <CoSimulation").ok_or("no <CoSimulation in the template")?;
    let cosim_end = cosim_start
        + text[cosim_start..]
            .find("/>\n")
            .ok_or("<CoSimulation is not closed")?
        + 3;
    text.replace_range(cosim_start..cosim_end, "@FMI3_INTERFACES@\n");
    for (from, to) in [
        ("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\""),
        ("guid=\"@GUID@\"", "instantiationToken=\"@GUID@\""),
    ] {
        if text.matches(from).count() != 1 {
            return Err(format!("the template has not exactly one {from}"));
        }
        text = text.replace(from, to);
    }
    Ok(text)
}

fn interface(element: &str, id: &str, flags: &[(&str, &str)]) -> String {
    let mut s = format!("  <{element}\n    modelIdentifier=\"{}\"", escape(id));
    for (k, v) in flags {
        let _ = write!(s, "\n    {k}=\"{v}\"");
    }
    s.push_str("/>");
    s
}

/// The FMI 3.0 element and extra attributes of a variable of the table.
fn element<M: FmuModel>(v: &Variable<M>) -> &'static str {
    match v.access {
        Access::Real { .. } => "Float64",
        Access::Integer { .. } => "Int32",
        Access::Boolean { .. } => "Boolean",
        Access::String { .. } => "String",
    }
}

fn model_variables<M: FmuModel>() -> String {
    let model = M::instantiate(&Default::default());
    let outputs = model.calculate();
    let mut s = String::from("  <ModelVariables>\n");
    for v in M::variables() {
        let ty = element(v);
        let _ = write!(
            s,
            "    <{ty} name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"",
            escape(v.name),
            v.vr,
            escape(v.description),
            v.causality.as_str(),
            v.variability.as_str()
        );
        if let Some(initial) = v.initial {
            let _ = write!(s, " initial=\"{}\"", initial.as_str());
        }
        for (attr, x) in [("unit", v.unit), ("displayUnit", v.display_unit)] {
            if let Some(x) = x {
                let _ = write!(s, " {attr}=\"{}\"", escape(x));
            }
        }
        for (attr, x) in [("min", v.min), ("max", v.max), ("nominal", v.nominal)] {
            if let Some(x) = x {
                let _ = write!(s, " {attr}=\"{}\"", bound(v, x));
            }
        }
        let start = start_value(v, &model, &outputs);
        match (ty, start) {
            ("String", Some(start)) => {
                let _ = writeln!(s, ">\n      <Start value=\"{start}\"/>\n    </String>");
            }
            (_, Some(start)) => {
                let _ = writeln!(s, " start=\"{start}\"/>");
            }
            (_, None) => s.push_str("/>\n"),
        }
    }
    s.push_str("  </ModelVariables>");
    s
}

fn unknowns<M: FmuModel>(s: &mut String, element: &str, phase: Phase) {
    for v in M::variables().iter().filter(|v| is_unknown(v, phase)) {
        let deps: Vec<String> = knowns(v, phase).map(|k| k.vr.to_string()).collect();
        let _ = writeln!(
            s,
            "    <{element} valueReference=\"{}\" dependencies=\"{}\"/>",
            v.vr,
            deps.join(" ")
        );
    }
}

fn model_structure<M: FmuModel>() -> String {
    let mut s = String::from("  <ModelStructure>\n");
    unknowns::<M>(&mut s, "Output", Phase::Simulation);
    unknowns::<M>(&mut s, "InitialUnknown", Phase::Initialization);
    s.push_str("  </ModelStructure>");
    s
}

/// The complete FMI 3.0 modelDescription.xml of model `M`.
pub fn model_description<M: FmuModel>(t: &Template) -> String {
    let text = template(t).unwrap_or_else(|e| panic!("modelDescription.xml.in: {e}"));
    let text = text.replace("@GUID@", &guid::<M>());
    let interfaces = interface("CoSimulation", M::MODEL_IDENTIFIER, CO_SIMULATION_CAPABILITIES);
    let replacements: [(&str, String); 11] = [
        ("@MODEL_NAME@", escape(M::MODEL_IDENTIFIER)),
        ("@DESCRIPTION@", escape(M::DESCRIPTION)),
        ("@VERSION@", escape(t.version)),
        (
            "@GENERATION_DATE_AND_TIME@",
            escape(t.generation_date_and_time),
        ),
        ("@FMI3_INTERFACES@", interfaces),
        ("@UNIT_DEFINITIONS@", unit_definitions::<M>()),
        ("@LOG_CATEGORIES@", log_categories()),
        ("@DEFAULT_EXPERIMENT@", default_experiment::<M>()),
        ("@MODEL_VARIABLES@", model_variables::<M>()),
        ("@MODEL_STRUCTURE@", model_structure::<M>()),
        ("@MODEL_IDENTIFIER@", escape(M::MODEL_IDENTIFIER)),
    ];
    let mut text = text;
    for (key, value) in replacements {
        text = text.replace(key, &value);
    }
    text
}

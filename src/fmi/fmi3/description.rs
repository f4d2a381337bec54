//! FMI 3.0's modelDescription.xml (FMI 3.0.2, section 2.4), from the model's variable table and
//! `modelDescription.xml.in` (the template both standards fill, [`crate::fmi::xml`]):
//! `instantiationToken` (the model's GUID), the interface elements with FMI 3.0's capability
//! flags, typed variable elements (Float64, Int32, Boolean, String) with the independent variable
//! and the event indicators, and `<ModelStructure>` by value reference.

use super::FMI3;
use crate::fmi::core::structure::{event_indicator_vr, is_unknown, knowns, time_vr, Phase};
use crate::fmi::model::{Access, Causality, FmuModel, Variable};
use crate::fmi::xml::{
    escape, fill, flags, output_derivative_order, start_value, value_attributes,
    variable_attributes, Template,
};
use std::fmt::Write as _;

/// The Co-Simulation capability flags (FMI 3.0.2, section 4.2.3). Each states what the code
/// does; change one only together with it.
pub const CO_SIMULATION_CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    // No global state: any number of instances, on any threads.
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    // fmi3Get/Set/FreeFMUState and the serialization functions (the core's, one format).
    ("canGetAndSetFMUState", "true"),
    ("canSerializeFMUState", "true"),
    // providesDirectionalDerivatives, providesAdjointDerivatives: see `derivatives`.
    ("canHandleVariableCommunicationStepSize", "true"),
    // maxOutputDerivativeOrder and providesIntermediateUpdate follow the model
    // (fmi3GetOutputDerivatives, FmuModel::step_part): see `interface`. fmi3DoStep never returns
    // early, and its intermediate updates offer no early return.
    ("mightReturnEarlyFromDoStep", "false"),
    ("canReturnEarlyAfterIntermediateUpdate", "false"),
    // eventModeUsed = true is refused at instantiation; fmi3EnterStepMode returns fmi3Error.
    ("hasEventMode", "false"),
    ("providesEvaluateDiscreteStates", "false"),
];

/// The Model Exchange capability flags (section 3.2.3), for a model with a continuous side.
pub const MODEL_EXCHANGE_CAPABILITIES: &[(&str, &str)] = &[
    ("needsExecutionTool", "false"),
    ("canBeInstantiatedOnlyOncePerProcess", "false"),
    ("canGetAndSetFMUState", "true"),
    ("canSerializeFMUState", "true"),
    // fmi3CompletedIntegratorStep keeps nothing and never asks for an event: every switch of
    // the model has its event indicator.
    ("needsCompletedIntegratorStep", "false"),
    ("providesEvaluateDiscreteStates", "false"),
];

/// `providesDirectionalDerivatives` and `providesAdjointDerivatives`: both functions work in
/// both interfaces for a model with a continuous side, and return fmi3Error otherwise.
fn derivatives<M: FmuModel>() -> [(&'static str, &'static str); 2] {
    let provided = if M::continuous().is_some() {
        "true"
    } else {
        "false"
    };
    [
        ("providesDirectionalDerivatives", provided),
        ("providesAdjointDerivatives", provided),
    ]
}

fn interface<M: FmuModel>(element: &str, capabilities: &[(&str, &str)]) -> String {
    let id = escape(M::MODEL_IDENTIFIER);
    let derivatives = derivatives::<M>();
    // Co-Simulation only (FMI 3.0.2, section 4.2.3); FMI 3.0 has no input derivatives.
    let intermediate = if M::INTERMEDIATE_UPDATE {
        "true"
    } else {
        "false"
    };
    let outputs: &[(&str, &str)] = match element {
        "CoSimulation" => &[
            ("maxOutputDerivativeOrder", output_derivative_order::<M>()),
            ("providesIntermediateUpdate", intermediate),
        ],
        _ => &[],
    };
    let attributes = flags(capabilities.iter().chain(outputs).chain(&derivatives));
    format!("  <{element}\n    modelIdentifier=\"{id}\"{attributes}/>")
}

fn interfaces<M: FmuModel>() -> String {
    let cs = interface::<M>("CoSimulation", CO_SIMULATION_CAPABILITIES);
    match M::continuous() {
        Some(_) => {
            let me = interface::<M>("ModelExchange", MODEL_EXCHANGE_CAPABILITIES);
            format!("{me}\n{cs}")
        }
        None => cs,
    }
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
        let derivative = v
            .derivative_of
            .and_then(state_vr::<M>)
            .map(|vr| vr as usize);
        // Read and set in Intermediate Update Mode (Co-Simulation; ignored in Model Exchange).
        let intermediate = match v.intermediate_update() {
            true => " intermediateUpdate=\"true\"",
            false => "",
        };
        let _ = write!(
            s,
            "    <{ty}{}{intermediate}{}",
            variable_attributes(v),
            value_attributes(v, derivative)
        );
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
    let _ = writeln!(
        s,
        "    <Float64 name=\"time\" valueReference=\"{}\" description=\"Simulation time\" causality=\"independent\" variability=\"continuous\"/>",
        time_vr::<M>()
    );
    if let Some(c) = M::continuous() {
        for (i, doc) in c.event_indicators_doc.iter().enumerate() {
            let _ = writeln!(
                s,
                "    <Float64 name=\"eventIndicator{i}\" valueReference=\"{}\" description=\"Event indicator {i} (fmi3GetEventIndicators): {}\" causality=\"local\" variability=\"continuous\" initial=\"calculated\"/>",
                event_indicator_vr::<M>(i),
                escape(doc)
            );
        }
    }
    s.push_str("  </ModelVariables>");
    s
}

/// The value reference of continuous state `i`.
fn state_vr<M: FmuModel>(i: usize) -> Option<u32> {
    M::variables()
        .iter()
        .find(|v| v.state == Some(i))
        .map(|v| v.vr)
}

fn unknowns<'a, M: FmuModel>(
    s: &mut String,
    element: &str,
    phase: Phase,
    rows: impl Iterator<Item = &'a Variable<M>>,
) {
    for v in rows.filter(|v| is_unknown(v, phase)) {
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
    let vars = M::variables();
    let continuous = M::continuous();
    let after = Phase::Simulation(continuous.is_some());
    let mut s = String::from("  <ModelStructure>\n");
    let outputs = vars.iter().filter(|v| v.causality == Causality::Output);
    unknowns(&mut s, "Output", after, outputs);
    if let Some(c) = continuous {
        // In state order: the i-th is the derivative of the i-th state.
        let derivatives =
            (0..c.n_states).filter_map(|i| vars.iter().find(|v| v.derivative_of == Some(i)));
        unknowns(&mut s, "ContinuousStateDerivative", after, derivatives);
    }
    unknowns(&mut s, "InitialUnknown", Phase::Initialization, vars.iter());
    if let Some(c) = continuous {
        // No dependencies attribute: an indicator may depend on every known.
        for i in 0..c.n_event_indicators {
            let vr = event_indicator_vr::<M>(i);
            let _ = writeln!(s, "    <EventIndicator valueReference=\"{vr}\"/>");
        }
    }
    s.push_str("  </ModelStructure>");
    s
}

/// The complete FMI 3.0 modelDescription.xml of model `M`, with `guid` as its
/// instantiation token.
pub fn model_description<M: FmuModel>(t: &Template, guid: &str) -> String {
    let own = [
        ("@FMI_VERSION@", "3.0".to_string()),
        (
            "@GUID_ATTRIBUTE@",
            format!("instantiationToken=\"{}\"", escape(guid)),
        ),
        ("@NUMBER_OF_EVENT_INDICATORS@", String::new()),
        ("@INTERFACES@", interfaces::<M>()),
    ];
    fill::<M>(
        t,
        &FMI3,
        own,
        model_variables::<M>(),
        model_structure::<M>(),
    )
}

//! `modelDescription.xml` for FMI 3.0 and FMI 2.0 co-simulation.

use std::fmt::Write as _;

use super::variables::{Causality, Start, VarType, Variable, UNITS};
use super::{FmiVersion, MODEL_IDENTIFIER};
use crate::config::RunConfig;

/// Escapes text for an XML attribute.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&apos;"),
            c => o.push(c),
        }
    }
    o
}

/// A real in XML: shortest round-trip form.
fn real(x: f64) -> String {
    format!("{x:?}")
}

/// The start value as an attribute value.
fn start_text(s: &Start) -> String {
    match s {
        Start::Real(x) => real(*x),
        Start::Integer(i) => i.to_string(),
        Start::Boolean(b) => b.to_string(),
        Start::String(s) => esc(s),
    }
}

fn causality_text(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Independent => "independent",
    }
}

/// Variability: parameters fixed, reals continuous, the rest discrete.
fn variability(v: &Variable) -> &'static str {
    match v.causality {
        Causality::Parameter | Causality::CalculatedParameter => "fixed",
        _ if v.ty == VarType::Real => "continuous",
        _ => "discrete",
    }
}

/// `initial`, where the standard wants it said.
fn initial(v: &Variable) -> Option<&'static str> {
    match v.causality {
        Causality::CalculatedParameter | Causality::Output => Some("calculated"),
        _ => None,
    }
}

/// The model description of the FMU of `cfg`, with `token` as instantiation token / GUID.
pub fn model_description(
    cfg: &RunConfig,
    vars: &[Variable],
    version: FmiVersion,
    token: &str,
) -> String {
    let mut x = String::new();
    let h = cfg.coupling.communication_step;
    let desc = format!(
        "railvib track ({} model, case {}) as a co-simulation slave: one doStep is one communication step of the step protocol",
        match cfg.track.model {
            crate::config::TrackModelKind::Beam => "beam",
            _ => "plane",
        },
        cfg.name
    );
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let tool = format!("railvib {}", env!("CARGO_PKG_VERSION"));
    match version {
        FmiVersion::V3 => {
            let _ = writeln!(
                x,
                r#"<fmiModelDescription fmiVersion="3.0" modelName="{MODEL_IDENTIFIER}" instantiationToken="{token}" description="{}" generationTool="{tool}" variableNamingConvention="flat">"#,
                esc(&desc)
            );
            let _ = writeln!(
                x,
                r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="false" fixedInternalStepSize="{}" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>"#,
                real(h)
            );
        }
        FmiVersion::V2 => {
            let _ = writeln!(
                x,
                r#"<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_IDENTIFIER}" guid="{token}" description="{}" generationTool="{tool}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
                esc(&desc)
            );
            let _ = writeln!(
                x,
                r#"  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="false" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>"#
            );
        }
    }
    let _ = writeln!(x, "  <UnitDefinitions>");
    for (name, kg, m, s) in UNITS {
        let mut base = String::new();
        for (sym, e) in [("kg", kg), ("m", m), ("s", s)] {
            if *e != 0 {
                let _ = write!(base, r#" {sym}="{e}""#);
            }
        }
        let _ = writeln!(
            x,
            r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
            esc(name)
        );
    }
    let _ = writeln!(x, "  </UnitDefinitions>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="{}" stepSize="{}"/>"#,
        real(cfg.motion.end_time),
        real(h)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    let listed: Vec<&Variable> = vars
        .iter()
        .filter(|v| version == FmiVersion::V3 || v.causality != Causality::Independent)
        .collect();
    for v in &listed {
        let mut attrs = format!(
            r#"name="{}" valueReference="{}" causality="{}" variability="{}""#,
            esc(&v.name),
            v.vr,
            causality_text(v.causality),
            variability(v)
        );
        if let Some(i) = initial(v) {
            let _ = write!(attrs, r#" initial="{i}""#);
        }
        let _ = write!(attrs, r#" description="{}""#, esc(&v.description));
        match version {
            FmiVersion::V3 => {
                let tag = match v.ty {
                    VarType::Real => "Float64",
                    VarType::Integer => "Int32",
                    VarType::Boolean => "Boolean",
                    VarType::String => "String",
                };
                let mut extra = String::new();
                if let Some(u) = v.unit {
                    let _ = write!(extra, r#" unit="{}""#, esc(u));
                }
                match &v.start {
                    Some(Start::String(s)) => {
                        let _ = writeln!(
                            x,
                            r#"    <{tag} {attrs}{extra}><Start value="{}"/></{tag}>"#,
                            esc(s)
                        );
                    }
                    Some(s) => {
                        let _ = writeln!(
                            x,
                            r#"    <{tag} {attrs}{extra} start="{}"/>"#,
                            start_text(s)
                        );
                    }
                    None => {
                        let _ = writeln!(x, r#"    <{tag} {attrs}{extra}/>"#);
                    }
                }
            }
            FmiVersion::V2 => {
                let tag = match v.ty {
                    VarType::Real => "Real",
                    VarType::Integer => "Integer",
                    VarType::Boolean => "Boolean",
                    VarType::String => "String",
                };
                let mut inner = String::new();
                if let Some(s) = &v.start {
                    let _ = write!(inner, r#" start="{}""#, start_text(s));
                }
                if let Some(u) = v.unit {
                    let _ = write!(inner, r#" unit="{}""#, esc(u));
                }
                let _ = writeln!(
                    x,
                    r#"    <ScalarVariable {attrs}><{tag}{inner}/></ScalarVariable>"#
                );
            }
        }
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    match version {
        FmiVersion::V3 => {
            for v in listed.iter().filter(|v| v.causality == Causality::Output) {
                let _ = writeln!(x, r#"    <Output valueReference="{}"/>"#, v.vr);
            }
            for v in listed.iter().filter(|v| initial(v) == Some("calculated")) {
                let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr);
            }
        }
        FmiVersion::V2 => {
            let _ = writeln!(x, "    <Outputs>");
            for (i, v) in listed.iter().enumerate() {
                if v.causality == Causality::Output {
                    let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
                }
            }
            let _ = writeln!(x, "    </Outputs>");
            let _ = writeln!(x, "    <InitialUnknowns>");
            for (i, v) in listed.iter().enumerate() {
                if initial(v) == Some("calculated") {
                    let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
                }
            }
            let _ = writeln!(x, "    </InitialUnknowns>");
        }
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

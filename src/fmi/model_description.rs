//! Writes the FMI 2.0 modelDescription.xml of a model from its variable table.

use super::bytes::fnv1a;
use super::model::{Causality, Feedthrough, Kind, Model};
use std::collections::BTreeSet;
use std::fmt::Write;

/// The standard FMI 2.0 log categories, declared in the modelDescription and accepted by
/// fmi2SetDebugLogging.
pub const LOG_CATEGORIES: [(&str, &str); 6] = [
    ("logEvents", "Initialization, impulses and other events"),
    ("logStatusWarning", "Messages with status fmi2Warning"),
    ("logStatusDiscard", "Messages with status fmi2Discard"),
    ("logStatusError", "Messages with status fmi2Error"),
    ("logStatusFatal", "Messages with status fmi2Fatal"),
    ("logAll", "All messages"),
];

/// SI base-unit exponents (kg, m, s, A, rad) of every unit a model may use.
fn base_units(unit: &str) -> &'static str {
    match unit {
        "m" => r#"m="1""#,
        "s" => r#"s="1""#,
        "m/s" => r#"m="1" s="-1""#,
        "m/s2" => r#"m="1" s="-2""#,
        "m3/s2" => r#"m="3" s="-2""#,
        "rad" => r#"rad="1""#,
        "rad/s" => r#"rad="1" s="-1""#,
        "T" => r#"kg="1" s="-2" A="-1""#,
        "C/kg" => r#"kg="-1" s="1" A="1""#,
        "1" => "",
        other => panic!("unit {other} has no base-unit definition"),
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The model's GUID: a hash of its modelDescription, so it changes whenever the interface does.
pub fn guid<M: Model>() -> String {
    let body = body::<M>("{GUID}");
    let (a, b) = (fnv1a(body.as_bytes()), fnv1a(format!("{body}#").as_bytes()));
    format!(
        "{{{:08x}-{:04x}-{:04x}-{:04x}-{:012x}}}",
        a >> 32,
        (a >> 16) & 0xffff,
        a & 0xffff,
        b >> 48,
        b & 0xffff_ffff_ffff
    )
}

/// The complete modelDescription.xml of the model.
pub fn fmi2_xml<M: Model>() -> String {
    body::<M>(&guid::<M>())
}

fn body<M: Model>(guid: &str) -> String {
    let vars = M::variables();
    let defaults = M::new();
    let mut x = String::new();
    let e = M::EXPERIMENT;
    writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{guid}" description="{desc}" generationTool="lorentz_formation {ver}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        id = M::IDENTIFIER,
        desc = escape(M::DESCRIPTION),
        ver = env!("CARGO_PKG_VERSION"),
    )
    .unwrap();
    writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>"#,
        M::IDENTIFIER
    )
    .unwrap();
    let units: BTreeSet<&str> = vars
        .iter()
        .filter_map(|v| match v.kind {
            Kind::Real { unit, .. } => Some(unit),
            _ => None,
        })
        .collect();
    writeln!(x, "  <UnitDefinitions>").unwrap();
    for u in units {
        let b = base_units(u);
        if b.is_empty() {
            writeln!(x, r#"    <Unit name="{u}"/>"#).unwrap();
        } else {
            writeln!(x, r#"    <Unit name="{u}"><BaseUnit {b}/></Unit>"#).unwrap();
        }
    }
    writeln!(x, "  </UnitDefinitions>").unwrap();
    writeln!(x, "  <LogCategories>").unwrap();
    for (name, desc) in LOG_CATEGORIES {
        writeln!(x, r#"    <Category name="{name}" description="{desc}"/>"#).unwrap();
    }
    writeln!(x, "  </LogCategories>").unwrap();
    writeln!(
        x,
        r#"  <DefaultExperiment startTime="{:?}" stopTime="{:?}" stepSize="{:?}"/>"#,
        e.start, e.stop, e.step
    )
    .unwrap();
    writeln!(x, "  <ModelVariables>").unwrap();
    for (vr, v) in vars.iter().enumerate() {
        let (causality, variability, initial) = match v.causality {
            Causality::Parameter => ("parameter", "fixed", Some("exact")),
            Causality::Input => ("input", if v.discrete { "discrete" } else { "continuous" }, None),
            Causality::Output => {
                ("output", if v.discrete { "discrete" } else { "continuous" }, Some("calculated"))
            }
        };
        write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" description="{}" causality="{causality}" variability="{variability}""#,
            v.name,
            escape(&v.description)
        )
        .unwrap();
        if let Some(i) = initial {
            write!(x, r#" initial="{i}""#).unwrap();
        }
        writeln!(x, ">").unwrap();
        let has_start = v.causality != Causality::Output;
        match v.kind {
            Kind::Real { unit, min, max, get, index, .. } => {
                write!(x, r#"      <Real unit="{unit}""#).unwrap();
                if let Some(m) = min {
                    write!(x, r#" min="{m:?}""#).unwrap();
                }
                if let Some(m) = max {
                    write!(x, r#" max="{m:?}""#).unwrap();
                }
                if has_start {
                    // `+ 0.0` turns -0.0 into 0.0.
                    write!(x, r#" start="{:?}""#, get(&defaults, index) + 0.0).unwrap();
                }
            }
            Kind::Integer { min, max, get, .. } => {
                write!(x, "      <Integer").unwrap();
                if let Some(m) = min {
                    write!(x, r#" min="{m}""#).unwrap();
                }
                if let Some(m) = max {
                    write!(x, r#" max="{m}""#).unwrap();
                }
                if has_start {
                    write!(x, r#" start="{}""#, get(&defaults)).unwrap();
                }
            }
            Kind::Boolean { get, .. } => {
                write!(x, "      <Boolean").unwrap();
                if has_start {
                    write!(x, r#" start="{}""#, get(&defaults) != 0).unwrap();
                }
            }
        }
        writeln!(x, "/>").unwrap();
        writeln!(x, "    </ScalarVariable>").unwrap();
    }
    writeln!(x, "  </ModelVariables>").unwrap();
    // ModelStructure indices are 1-based positions in ModelVariables.
    let inputs: Vec<usize> = (0..vars.len()).filter(|&i| vars[i].causality == Causality::Input).collect();
    let index_of = |name: &str| {
        let i = vars
            .iter()
            .position(|v| v.name == name)
            .unwrap_or_else(|| panic!("feedthrough from unknown {name}"));
        assert_eq!(vars[i].causality, Causality::Input, "feedthrough from non-input {name}");
        i
    };
    writeln!(x, "  <ModelStructure>").unwrap();
    writeln!(x, "    <Outputs>").unwrap();
    for (i, v) in vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output) {
        let deps: Vec<usize> = match &v.feedthrough {
            Feedthrough::None => vec![],
            Feedthrough::All => inputs.clone(),
            Feedthrough::Inputs(names) => names.iter().map(|n| index_of(n)).collect(),
        };
        let deps: Vec<String> = deps.iter().map(|d| (d + 1).to_string()).collect();
        writeln!(x, r#"      <Unknown index="{}" dependencies="{}"/>"#, i + 1, deps.join(" ")).unwrap();
    }
    writeln!(x, "    </Outputs>").unwrap();
    writeln!(x, "    <InitialUnknowns>").unwrap();
    for (i, _) in vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output) {
        writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1).unwrap();
    }
    writeln!(x, "    </InitialUnknowns>").unwrap();
    writeln!(x, "  </ModelStructure>").unwrap();
    writeln!(x, "</fmiModelDescription>").unwrap();
    x
}

/// documentation/index.html of the FMU: the variable table with units and descriptions.
pub fn documentation_html<M: Model>() -> String {
    let defaults = M::new();
    let mut x = String::new();
    writeln!(
        x,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}</title></head><body>",
        id = M::IDENTIFIER
    )
    .unwrap();
    writeln!(x, "<h1>{}</h1>\n<p>{}</p>", M::IDENTIFIER, escape(M::DESCRIPTION)).unwrap();
    writeln!(
        x,
        "<p>FMI 2.0 co-simulation. SI units throughout. Generated from the model's variable table.</p>"
    )
    .unwrap();
    writeln!(x, "<table border=\"1\">\n<tr><th>vr</th><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>").unwrap();
    for (vr, v) in M::variables().iter().enumerate() {
        let (ty, unit, start) = match v.kind {
            Kind::Real { unit, get, index, .. } => ("Real", unit, format!("{:?}", get(&defaults, index))),
            Kind::Integer { get, .. } => ("Integer", "", get(&defaults).to_string()),
            Kind::Boolean { get, .. } => ("Boolean", "", (get(&defaults) != 0).to_string()),
        };
        let start = if v.causality == Causality::Output { String::new() } else { start };
        writeln!(
            x,
            "<tr><td>{vr}</td><td>{}</td><td>{:?}</td><td>{ty}</td><td>{unit}</td><td>{start}</td><td>{}</td></tr>",
            v.name,
            v.causality,
            escape(&v.description)
        )
        .unwrap();
    }
    writeln!(x, "</table>\n</body></html>").unwrap();
    x
}

//! Writes the FMI 2.0 and FMI 3.0 modelDescription.xml of a model from its one variable table,
//! and the documentation page. The GUID / instantiation token hashes both descriptions.

use super::bytes::fnv1a;
use super::log::LOG_CATEGORIES;
use super::model::{Causality, Feedthrough, Kind, Model, Variable};
use std::collections::BTreeSet;
use std::fmt::Write;

/// FMI major version of a description.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Version {
    Fmi2,
    Fmi3,
}

/// SI base-unit exponents (kg, m, s, A, rad) of every unit a model may use.
fn base_units(unit: &str) -> &'static str {
    match unit {
        "m" => r#"m="1""#,
        "s" => r#"s="1""#,
        // The day (a Julian date's unit): 86400 s.
        "d" => r#"s="1" factor="86400""#,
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

/// Display unit offered for a unit (angles are entered and shown in degrees, stored in rad).
fn display_unit(unit: &str) -> Option<(&'static str, f64)> {
    match unit {
        "rad" => Some(("deg", 180.0 / std::f64::consts::PI)),
        "rad/s" => Some(("deg/s", 180.0 / std::f64::consts::PI)),
        _ => None,
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// The model's GUID (FMI 2) and instantiationToken (FMI 3): a hash of both descriptions, so it
/// changes whenever either interface does.
pub fn guid<M: Model>() -> String {
    let body = format!("{}{}", body::<M>(Version::Fmi2, "{GUID}"), body::<M>(Version::Fmi3, "{GUID}"));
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

/// The complete FMI 2.0 modelDescription.xml of the model.
pub fn fmi2_xml<M: Model>() -> String {
    body::<M>(Version::Fmi2, &guid::<M>())
}

/// The complete FMI 3.0 modelDescription.xml of the model.
pub fn fmi3_xml<M: Model>() -> String {
    body::<M>(Version::Fmi3, &guid::<M>())
}

/// The continuous states (value references of the variables derivatives are declared for).
fn states<M>(vars: &[Variable<M>]) -> Vec<usize> {
    vars.iter().filter_map(|v| v.derivative_of).collect()
}

/// Value references an output or derivative depends on at a communication point or in
/// continuous-time mode: its feedthrough inputs and, in a model with states, every state.
fn dependencies<M>(vars: &[Variable<M>], v: &Variable<M>) -> Vec<usize> {
    let mut deps: BTreeSet<usize> = feedthrough(vars, v).into_iter().collect();
    deps.extend(states(vars));
    deps.into_iter().collect()
}

/// The feedthrough inputs of a variable.
fn feedthrough<M>(vars: &[Variable<M>], v: &Variable<M>) -> Vec<usize> {
    let input = |i: &usize| vars[*i].causality == Causality::Input;
    match &v.feedthrough {
        Feedthrough::None => vec![],
        Feedthrough::All => (0..vars.len()).filter(input).collect(),
        Feedthrough::Inputs(names) => names
            .iter()
            .map(|n| {
                let i = vars
                    .iter()
                    .position(|v| v.name == *n)
                    .unwrap_or_else(|| panic!("feedthrough from unknown {n}"));
                assert!(input(&i), "feedthrough from non-input {n}");
                i
            })
            .collect(),
    }
}

/// Value references an output depends on in initialization mode: every parameter (initial =
/// exact) and its feedthrough inputs, in ascending order.
fn initial_dependencies<M>(vars: &[Variable<M>], v: &Variable<M>) -> Vec<usize> {
    let mut deps: BTreeSet<usize> =
        (0..vars.len()).filter(|&i| vars[i].causality == Causality::Parameter).collect();
    deps.extend(feedthrough(vars, v));
    deps.into_iter().collect()
}

fn header<M: Model>(x: &mut String, version: Version, guid: &str) {
    let indicators = format!(r#" numberOfEventIndicators="{}""#, M::EVENT_INDICATORS);
    let (fmi, id_attr, extra) = match version {
        Version::Fmi2 => ("2.0", "guid", indicators.as_str()),
        Version::Fmi3 => ("3.0", "instantiationToken", ""),
    };
    let authors = env!("CARGO_PKG_AUTHORS").replace(':', ", ");
    writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#).unwrap();
    writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="{fmi}" modelName="{id}" {id_attr}="{guid}" description="{desc}" author="{author}" version="{ver}" copyright="Copyright (c) 2026 {author}" license="{license}" generationTool="lorentz_formation {ver}" variableNamingConvention="flat"{extra}>"#,
        id = M::IDENTIFIER,
        desc = escape(M::DESCRIPTION),
        author = escape(&authors),
        ver = env!("CARGO_PKG_VERSION"),
        license = env!("CARGO_PKG_LICENSE"),
    )
    .unwrap();
    if M::CONTINUOUS_STATES > 0 {
        match version {
            Version::Fmi2 => writeln!(
                x,
                r#"  <ModelExchange modelIdentifier="{}" completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>"#,
                M::IDENTIFIER
            ),
            Version::Fmi3 => writeln!(
                x,
                r#"  <ModelExchange modelIdentifier="{}" needsCompletedIntegratorStep="false" canGetAndSetFMUState="true" canSerializeFMUState="true"/>"#,
                M::IDENTIFIER
            ),
        }
        .unwrap();
    }
    match version {
        Version::Fmi2 => writeln!(
            x,
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>"#,
            M::IDENTIFIER
        ),
        Version::Fmi3 => writeln!(
            x,
            r#"  <CoSimulation modelIdentifier="{}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="true" mightReturnEarlyFromDoStep="true"/>"#,
            M::IDENTIFIER
        ),
    }
    .unwrap();
}

fn units<M>(x: &mut String, vars: &[Variable<M>], version: Version) {
    let mut units: BTreeSet<&str> = vars
        .iter()
        .filter_map(|v| match v.kind {
            Kind::Real { unit, .. } => Some(unit),
            _ => None,
        })
        .collect();
    if version == Version::Fmi3 {
        units.insert("s"); // the independent variable
    }
    writeln!(x, "  <UnitDefinitions>").unwrap();
    for u in units {
        let base = base_units(u);
        let base = if base.is_empty() { String::new() } else { format!("<BaseUnit {base}/>") };
        let display = display_unit(u)
            .map(|(name, factor)| format!(r#"<DisplayUnit name="{name}" factor="{factor:?}"/>"#))
            .unwrap_or_default();
        if base.is_empty() && display.is_empty() {
            writeln!(x, r#"    <Unit name="{u}"/>"#).unwrap();
        } else {
            writeln!(x, r#"    <Unit name="{u}">{base}{display}</Unit>"#).unwrap();
        }
    }
    writeln!(x, "  </UnitDefinitions>").unwrap();
    writeln!(x, "  <LogCategories>").unwrap();
    for (name, desc) in LOG_CATEGORIES {
        writeln!(x, r#"    <Category name="{name}" description="{desc}"/>"#).unwrap();
    }
    writeln!(x, "  </LogCategories>").unwrap();
}

/// causality, variability and initial of a variable.
fn roles<M>(v: &Variable<M>) -> (&'static str, &'static str, Option<&'static str>) {
    let variability = if v.discrete { "discrete" } else { "continuous" };
    match v.causality {
        Causality::Parameter => ("parameter", "fixed", Some("exact")),
        Causality::Input => ("input", variability, None),
        Causality::Output => ("output", variability, Some("calculated")),
        Causality::Local => ("local", variability, Some("calculated")),
    }
}

/// Type-specific attributes: unit, display unit, range, nominal, the state a derivative belongs
/// to (FMI 2: its 1-based index, FMI 3: its value reference) and start (not for computed ones).
fn type_attributes<M: Model>(v: &Variable<M>, defaults: &M, version: Version) -> String {
    let mut a = String::new();
    let has_start = v.causality.is_settable();
    match v.kind {
        Kind::Real { unit, min, max, get, index, .. } => {
            write!(a, r#" unit="{unit}""#).unwrap();
            if let Some((d, _)) = display_unit(unit) {
                write!(a, r#" displayUnit="{d}""#).unwrap();
            }
            if let Some(n) = v.nominal {
                write!(a, r#" nominal="{n:?}""#).unwrap();
            }
            if let Some(state) = v.derivative_of {
                let r = if version == Version::Fmi2 { state + 1 } else { state };
                write!(a, r#" derivative="{r}""#).unwrap();
            }
            if let Some(m) = min {
                write!(a, r#" min="{m:?}""#).unwrap();
            }
            if let Some(m) = max {
                write!(a, r#" max="{m:?}""#).unwrap();
            }
            if has_start {
                // `+ 0.0` turns -0.0 into 0.0.
                write!(a, r#" start="{:?}""#, get(defaults, index) + 0.0).unwrap();
            }
        }
        Kind::Integer { min, max, get, .. } => {
            if let Some(m) = min {
                write!(a, r#" min="{m}""#).unwrap();
            }
            if let Some(m) = max {
                write!(a, r#" max="{m}""#).unwrap();
            }
            if has_start {
                write!(a, r#" start="{}""#, get(defaults)).unwrap();
            }
        }
        Kind::Boolean { get, .. } => {
            if has_start {
                write!(a, r#" start="{}""#, get(defaults) != 0).unwrap();
            }
        }
    }
    a
}

fn list(deps: &[usize], offset: usize) -> String {
    deps.iter().map(|d| (d + offset).to_string()).collect::<Vec<_>>().join(" ")
}

fn body<M: Model>(version: Version, guid: &str) -> String {
    let vars = M::variables();
    let defaults = M::new();
    let mut x = String::new();
    header::<M>(&mut x, version, guid);
    units(&mut x, vars, version);
    let e = M::EXPERIMENT;
    writeln!(
        x,
        r#"  <DefaultExperiment startTime="{:?}" stopTime="{:?}" stepSize="{:?}"/>"#,
        e.start, e.stop, e.step
    )
    .unwrap();
    writeln!(x, "  <ModelVariables>").unwrap();
    if version == Version::Fmi3 {
        writeln!(
            x,
            r#"    <Float64 name="time" valueReference="{}" description="Simulation time" causality="independent" variability="continuous" unit="s"/>"#,
            vars.len()
        )
        .unwrap();
    }
    for (vr, v) in vars.iter().enumerate() {
        let (causality, variability, initial) = roles(v);
        let initial = initial.map(|i| format!(r#" initial="{i}""#)).unwrap_or_default();
        let common = format!(
            r#"name="{}" valueReference="{vr}" description="{}" causality="{causality}" variability="{variability}"{initial}"#,
            v.name,
            escape(&v.description)
        );
        let attrs = type_attributes(v, &defaults, version);
        match version {
            Version::Fmi2 => {
                let ty = match v.kind {
                    Kind::Real { .. } => "Real",
                    Kind::Integer { .. } => "Integer",
                    Kind::Boolean { .. } => "Boolean",
                };
                writeln!(x, "    <ScalarVariable {common}>\n      <{ty}{attrs}/>\n    </ScalarVariable>")
                    .unwrap();
            }
            Version::Fmi3 => {
                let ty = match v.kind {
                    Kind::Real { .. } => "Float64",
                    Kind::Integer { .. } => "Int64",
                    Kind::Boolean { .. } => "Boolean",
                };
                writeln!(x, "    <{ty} {common}{attrs}/>").unwrap();
            }
        }
    }
    writeln!(x, "  </ModelVariables>").unwrap();
    let outputs: Vec<(usize, &Variable<M>)> =
        vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output).collect();
    let derivatives: Vec<(usize, &Variable<M>)> =
        vars.iter().enumerate().filter(|(_, v)| v.derivative_of.is_some()).collect();
    // Calculated in initialization mode: outputs, continuous states and their derivatives.
    let state_set: BTreeSet<usize> = states(vars).into_iter().collect();
    let initial: Vec<(usize, &Variable<M>)> = vars
        .iter()
        .enumerate()
        .filter(|(i, v)| {
            v.causality == Causality::Output || v.derivative_of.is_some() || state_set.contains(i)
        })
        .collect();
    writeln!(x, "  <ModelStructure>").unwrap();
    match version {
        Version::Fmi2 => {
            // Indices are 1-based positions in ModelVariables.
            let section = |x: &mut String,
                           tag: &str,
                           list_of: &[(usize, &Variable<M>)],
                           deps: &dyn Fn(&Variable<M>) -> Vec<usize>| {
                if list_of.is_empty() {
                    return;
                }
                writeln!(x, "    <{tag}>").unwrap();
                for (i, v) in list_of {
                    writeln!(x, r#"      <Unknown index="{}" dependencies="{}"/>"#, i + 1, list(&deps(v), 1))
                        .unwrap();
                }
                writeln!(x, "    </{tag}>").unwrap();
            };
            section(&mut x, "Outputs", &outputs, &|v| dependencies(vars, v));
            section(&mut x, "Derivatives", &derivatives, &|v| dependencies(vars, v));
            section(&mut x, "InitialUnknowns", &initial, &|v| initial_dependencies(vars, v));
        }
        Version::Fmi3 => {
            for (vr, v) in &outputs {
                writeln!(
                    x,
                    r#"    <Output valueReference="{vr}" dependencies="{}"/>"#,
                    list(&dependencies(vars, v), 0)
                )
                .unwrap();
            }
            for (vr, v) in &derivatives {
                let deps = list(&dependencies(vars, v), 0);
                writeln!(
                    x,
                    r#"    <ContinuousStateDerivative valueReference="{vr}" dependencies="{deps}"/>"#
                )
                .unwrap();
            }
            for (vr, v) in &initial {
                let deps = list(&initial_dependencies(vars, v), 0);
                writeln!(x, r#"    <InitialUnknown valueReference="{vr}" dependencies="{deps}"/>"#).unwrap();
            }
            for name in M::event_indicator_variables() {
                let vr = vars
                    .iter()
                    .position(|v| v.name == *name)
                    .unwrap_or_else(|| panic!("no event indicator {name}"));
                writeln!(x, r#"    <EventIndicator valueReference="{vr}"/>"#).unwrap();
            }
        }
    }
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
        "<p>FMI 2.0 and FMI 3.0 (the same value references in both; FMI 3 adds the independent variable <code>time</code> and event mode for impulses); co-simulation, and model exchange for models with continuous states. SI units throughout; angles in rad, displayed in deg. Generated from the model's variable table.</p>"
    )
    .unwrap();
    writeln!(x, "<table border=\"1\">\n<tr><th>vr</th><th>name</th><th>causality</th><th>type</th><th>unit</th><th>start</th><th>description</th></tr>").unwrap();
    for (vr, v) in M::variables().iter().enumerate() {
        let (ty, unit, start) = match v.kind {
            Kind::Real { unit, get, index, .. } => ("Real", unit, format!("{:?}", get(&defaults, index))),
            Kind::Integer { get, .. } => ("Integer", "", get(&defaults).to_string()),
            Kind::Boolean { get, .. } => ("Boolean", "", (get(&defaults) != 0).to_string()),
        };
        let start = if v.causality.is_settable() { start } else { String::new() };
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

//! The dependencies both modelDescriptions declare are what the models do: an output does not
//! change when an input (or parameter) it is declared independent of is perturbed, in
//! initialization mode (InitialUnknowns) and at a communication point (Outputs); and the
//! declared input dependencies are real (perturbing them does change the output).
//!
//! Runs the models through the same version-neutral `Slave` interface both C ABIs use.

use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::BaseType;
use lorentz_formation::fmi::registry::{self, GeneratedFiles};
use lorentz_formation::fmi::slave::{SetScope, Slave};
use std::collections::{BTreeMap, BTreeSet};

/// One variable of the FMI 2 description: value reference, name, causality, base type.
#[derive(Clone, Debug)]
struct Var {
    vr: u32,
    name: String,
    causality: String,
    ty: BaseType,
}

fn attr(line: &str, a: &str) -> Option<String> {
    let key = format!(" {a}=\"");
    let s = line.find(&key)? + key.len();
    Some(line[s..s + line[s..].find('"')?].to_string())
}

fn variables(xml2: &str) -> Vec<Var> {
    let lines: Vec<&str> = xml2.lines().collect();
    let mut out = Vec::new();
    for (k, l) in lines.iter().enumerate() {
        if !l.trim_start().starts_with("<ScalarVariable ") {
            continue;
        }
        let ty = match lines[k + 1].trim_start() {
            t if t.starts_with("<Real") => BaseType::Real,
            t if t.starts_with("<Integer") => BaseType::Integer,
            _ => BaseType::Boolean,
        };
        out.push(Var {
            vr: attr(l, "valueReference").unwrap().parse().unwrap(),
            name: attr(l, "name").unwrap(),
            causality: attr(l, "causality").unwrap(),
            ty,
        });
    }
    out
}

/// Declared dependencies per output value reference, from one section of either version.
fn declared(xml: &str, fmi3: bool, initial: bool) -> BTreeMap<u32, BTreeSet<u32>> {
    let mut map = BTreeMap::new();
    let (tag, key, offset) = match (fmi3, initial) {
        (false, _) => ("<Unknown ", "index", 1),
        (true, false) => ("<Output ", "valueReference", 0),
        (true, true) => ("<InitialUnknown ", "valueReference", 0),
    };
    let section = if fmi3 {
        xml
    } else if initial {
        &xml[xml.find("<InitialUnknowns>").unwrap()..]
    } else {
        &xml[xml.find("<Outputs>").unwrap()..xml.find("</Outputs>").unwrap()]
    };
    for l in section.lines().filter(|l| l.trim_start().starts_with(tag)) {
        let vr = attr(l, key).unwrap().parse::<u32>().unwrap() - offset;
        let deps = attr(l, "dependencies").expect("dependencies declared");
        let deps = deps.split_whitespace().map(|d| d.parse::<u32>().unwrap() - offset).collect();
        map.insert(vr, deps);
    }
    map
}

fn model(id: &str) -> (GeneratedFiles, Box<dyn Slave>) {
    let files = registry::generated_files().into_iter().find(|f| f.identifier == id).unwrap();
    let guid = attr(&files.fmi2_xml, "guid").unwrap();
    (files, registry::instantiate(&guid).unwrap())
}

/// Sets every variable named in `values` (the rest keep their start values).
fn set_values(s: &mut dyn Slave, vars: &[Var], values: &BTreeMap<String, f64>) {
    for v in vars.iter().filter(|v| v.causality != "output") {
        let Some(x) = values.get(&v.name) else { continue };
        match v.ty {
            BaseType::Real => s.set_reals(&[v.vr], &[*x], SetScope::ParametersAndInputs).unwrap(),
            ty => s.set_ints(&[v.vr], &[*x as i64], ty, SetScope::ParametersAndInputs).unwrap(),
        }
    }
}

/// Every computed variable's value (outputs and locals), as bits (Reals) or integers.
fn outputs(s: &mut dyn Slave, vars: &[Var]) -> BTreeMap<u32, u64> {
    vars.iter()
        .filter(|v| v.causality == "output" || v.causality == "local")
        .map(|v| {
            let bits = match v.ty {
                BaseType::Real => {
                    let mut x = [0.0];
                    s.get_reals(&[v.vr], &mut x).unwrap();
                    x[0].to_bits()
                }
                ty => {
                    let mut x = [0];
                    s.get_ints(&[v.vr], &mut x, ty).unwrap();
                    x[0] as u64
                }
            };
            (v.vr, bits)
        })
        .collect()
}

/// A perturbed value of an input that keeps the measurement usable.
fn perturbed(v: &Var, base: f64) -> f64 {
    match v.ty {
        BaseType::Real => base + 1e-2 * base.abs().max(100.0),
        _ => base + 1.0,
    }
}

/// The plant's outputs at t = 0 with these parameters (a realistic controller input).
fn plant_measurement(params: &BTreeMap<String, f64>) -> BTreeMap<String, f64> {
    let (files, mut s) = model("FormationPlant");
    let vars = variables(&files.fmi2_xml);
    set_values(s.as_mut(), &vars, params);
    s.initialize(0.0, None, &NoLog).unwrap();
    let out = outputs(s.as_mut(), &vars);
    vars.iter()
        .filter(|v| v.causality == "output" && v.ty == BaseType::Real)
        .map(|v| (v.name.clone(), f64::from_bits(out[&v.vr])))
        .collect()
}

/// Checks one model in each configuration (parameters and inputs by name): for each section
/// (initialization, communication point) and each input, the outputs declared independent of it
/// do not move when it is perturbed; and, over the configurations, some output declared
/// dependent on it is seen to move.
fn check(id: &str, configs: &[BTreeMap<String, f64>]) {
    let (files, _) = model(id);
    let vars = variables(&files.fmi2_xml);
    let mut seen: BTreeSet<(bool, u32)> = BTreeSet::new();
    let mut declared_any: BTreeSet<(bool, u32)> = BTreeSet::new();
    for (initial, base_inputs) in [true, false].into_iter().flat_map(|i| configs.iter().map(move |c| (i, c)))
    {
        let deps2 = declared(&files.fmi2_xml, false, initial);
        let deps3 = declared(&files.fmi3_xml, true, initial);
        assert_eq!(
            deps2, deps3,
            "{id}: FMI 2 and FMI 3 declare different dependencies (initial = {initial})"
        );
        let run = |perturb: Option<&Var>| {
            let (_, mut s) = model(id);
            let mut values = base_inputs.clone();
            if let Some(v) = perturb {
                let base = values.get(&v.name).copied().unwrap_or(0.0);
                values.insert(v.name.clone(), perturbed(v, base));
            }
            if !initial {
                // Step once with the base inputs, then set the (perturbed) inputs of this point.
                set_values(s.as_mut(), &vars, base_inputs);
                s.initialize(0.0, None, &NoLog).unwrap();
                s.do_step(0.0, 1.0, &NoLog).unwrap();
            }
            set_values(s.as_mut(), &vars, &values);
            s.initialize(0.0, None, &NoLog).unwrap();
            outputs(s.as_mut(), &vars)
        };
        let base = run(None);
        for input in vars.iter().filter(|v| v.causality == "input") {
            let moved = run(Some(input));
            for (out, deps) in &deps2 {
                let changed = base[out] != moved[out];
                if deps.contains(&input.vr) {
                    declared_any.insert((initial, input.vr));
                    if changed {
                        seen.insert((initial, input.vr));
                    }
                } else {
                    let name = &vars[*out as usize].name;
                    assert!(
                        !changed,
                        "{id}: {name} changed with {} but is declared independent of it (initial = {initial})",
                        input.name
                    );
                }
            }
        }
    }
    let unseen: Vec<String> = declared_any
        .difference(&seen)
        .map(|(initial, vr)| format!("{} (initial = {initial})", vars[*vr as usize].name))
        .collect();
    assert!(
        unseen.is_empty(),
        "{id}: outputs declared dependent on these inputs never change with them: {unseen:?}"
    );
}

#[test]
fn plant_declares_the_dependencies_it_has() {
    let inputs = BTreeMap::from([("q_m".to_string(), 1e-4)]);
    check("FormationPlant", &[inputs]);
}

/// Both formulations: the ECI deputy inputs r_d, v_d are used by formulation 1 only.
#[test]
fn controller_declares_the_dependencies_it_has() {
    let inclined = BTreeMap::from([("chief_i".to_string(), 1f64.to_radians())]);
    let mut paper1 = plant_measurement(&inclined);
    paper1.extend([("formulation".to_string(), 1.0), ("chief_i".to_string(), 1f64.to_radians())]);
    check("HybridLqrController", &[plant_measurement(&BTreeMap::new()), paper1]);
}

/// Every declared range is inclusive (FMI): each variable set to its declared min and to its
/// declared max, with the other parameters at values that allow it, passes initialization.
#[test]
fn declared_bounds_are_accepted() {
    // What makes a bound reachable: an eccentricity just below 1 needs a perigee above the Earth
    // (and, for the controller, a Riccati grid for that enormous period); formulation 1 needs an
    // inclined orbit; the circular reference allows e = 0.
    let context = |id: &str, name: &str, at_max: bool| -> Vec<(&str, f64)> {
        match (name, at_max) {
            ("chief_e", true) if id == "FormationPlant" => vec![("chief_a", 1e23)],
            // IGRF-14 needs an absolute epoch, and its degree applies only with it.
            ("field_model", true) => vec![("start_epoch_jd", 2_461_041.5)],
            ("igrf_degree", _) => vec![("field_model", 1.0), ("start_epoch_jd", 2_461_041.5)],
            // The controller's largest eccentricity (0.99): perigee above R_e, a Riccati step that
            // resolves the 830 s perigee passage, within the design budget.
            ("chief_e", true) => vec![
                ("chief_a", 7e8),
                ("horizon_orbits", 1.0),
                ("riccati_step", 20.0),
                ("impulses_per_orbit", 0.0),
            ],
            ("chief_e", false) | ("reference", false) => vec![("reference", 0.0)],
            ("formulation", true) => vec![("formulation", 1.0), ("chief_i", 1f64.to_radians())],
            // SI scaling is too stiff for the fixed-step Riccati pass of the impulsive law (paper 1
            // eq. 22-23); the Lorentz-only asymptotic LQR (eq. 19-21) takes it.
            ("me_scaling", _) => {
                vec![("formulation", 1.0), ("chief_i", 1f64.to_radians()), ("impulses_per_orbit", 0.0)]
            }
            ("riccati_store_every", true) => vec![("riccati_step", 1.0), ("horizon_orbits", 0.1)],
            ("impulses_per_orbit", true) => vec![("horizon_orbits", 0.1), ("riccati_step", 0.5)],
            _ => vec![],
        }
    };
    let mut checked = 0;
    for f in registry::generated_files() {
        let vars = variables(&f.fmi2_xml);
        let lines: Vec<&str> = f.fmi2_xml.lines().collect();
        for (k, l) in lines.iter().enumerate() {
            if !l.trim_start().starts_with("<ScalarVariable ")
                || attr(l, "causality").as_deref() == Some("output")
            {
                continue;
            }
            let name = attr(l, "name").unwrap();
            for (bound, at_max) in [("min", false), ("max", true)] {
                let Some(value) = attr(lines[k + 1], bound) else { continue };
                let value: f64 = value.parse().unwrap();
                let (_, mut s) = model(f.identifier);
                let mut values: BTreeMap<String, f64> = context(f.identifier, &name, at_max)
                    .into_iter()
                    .map(|(n, v)| (n.to_string(), v))
                    .collect();
                values.insert(name.clone(), value);
                set_values(s.as_mut(), &vars, &values);
                let r = s.initialize(0.0, None, &NoLog);
                assert!(
                    r.is_ok(),
                    "{}: {name} = {value} (declared {bound}) refused: {:?}",
                    f.identifier,
                    r.err()
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 20, "only {checked} bounds found");
}

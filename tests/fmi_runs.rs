//! The block path of get and set over the variable table's runs (value references a model
//! stores together as one slice, `Table::run`): it must give, bit for bit, what the per-value
//! getters and setters give, check every value reference once, and refuse what the per-value
//! path refuses with the same messages (naming the variable), whatever the order of the value
//! references in a call: runs read whole, in part, from the middle, across two runs, mixed with
//! variables outside runs, repeated or out of order.

use lorentz_formation::fmi::bytes::{ByteReader, ByteWriter};
use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{BaseType, Causality, Kind, Model, Run};
use lorentz_formation::fmi::model_description::guid;
use lorentz_formation::fmi::slave::{ModelSlave, SetScope, Slave};
use lorentz_formation::models::controller::ControllerModel;
use lorentz_formation::models::plant::PlantModel;

fn vr<M: Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no {name}")) as u32
}

fn run_of<M: Model>(vr: usize) -> Option<Run<M>> {
    match M::variables()[vr].kind {
        Kind::Real { run, .. } => run,
        _ => None,
    }
}

/// Every run is declared on consecutive value references with offsets 0..len, one causality,
/// variability and setter presence, and its slice has exactly `len` values.
fn runs_are_well_formed<M: Model>() -> usize {
    let vars = M::variables();
    let m = M::new();
    let mut runs = 0;
    let mut k = 0;
    while k < vars.len() {
        let Some(first) = run_of::<M>(k) else {
            k += 1;
            continue;
        };
        assert_eq!(first.offset, 0, "{}: a run starts at offset 0", vars[k].name);
        assert_eq!((first.get)(&m).len(), first.len, "{}: slice length", vars[k].name);
        for j in 0..first.len {
            let (v, r) = (&vars[k + j], run_of::<M>(k + j).expect("run member"));
            assert_eq!((r.offset, r.len), (j, first.len), "{}", v.name);
            assert_eq!(r.get as usize, first.get as usize, "{}: one getter per run", v.name);
            assert_eq!(r.set.map(|f| f as usize), first.set.map(|f| f as usize), "{}", v.name);
            assert_eq!(v.causality, vars[k].causality, "{}", v.name);
            assert_eq!(v.discrete, vars[k].discrete, "{}", v.name);
            assert_eq!(v.on_set, vars[k].on_set, "{}", v.name);
            let Kind::Real { set, .. } = v.kind else { unreachable!() };
            assert_eq!(set.is_some(), r.set.is_some(), "{}", v.name);
            assert_eq!(set.is_some(), v.causality.is_settable(), "{}", v.name);
        }
        runs += 1;
        k += first.len;
    }
    runs
}

#[test]
fn runs_are_declared_consistently() {
    assert!(runs_are_well_formed::<PlantModel>() >= 6);
    assert!(runs_are_well_formed::<ControllerModel>() >= 6);
}

/// Each run's slice element equals the per-value getter, and writing through the run's setter
/// is what the per-value setter writes, on a model whose settable values are all distinct.
fn run_accessors_agree<M: Model>(m: &mut M) {
    let vars = M::variables();
    for (k, v) in vars.iter().enumerate() {
        let Some(r) = run_of::<M>(k) else { continue };
        assert_eq!((r.get)(m)[r.offset].to_bits(), v.value(m).to_bits(), "{}", v.name);
        if let Some(set) = r.set {
            let x = 1000.0 + k as f64 + 0.25;
            set(m)[r.offset] = x;
            assert_eq!(v.value(m).to_bits(), x.to_bits(), "{}: run setter", v.name);
            let y = -x * 3.0;
            assert!(v.set_value(m, y));
            assert_eq!((r.get)(m)[r.offset].to_bits(), y.to_bits(), "{}: per-value setter", v.name);
        }
    }
}

#[test]
fn run_accessors_agree_with_the_per_value_ones() {
    let mut p = PlantModel::new();
    run_accessors_agree(&mut p);
    p = PlantModel::new();
    p.initialize(0.0, None, &NoLog).unwrap();
    p.update_outputs();
    run_accessors_agree(&mut p);
    p.do_step(0.0, 0.1, &NoLog).unwrap();
    p.update_outputs();
    run_accessors_agree(&mut p);

    let mut c = ControllerModel::new();
    run_accessors_agree(&mut c);
    let mut c = controller_model(&p);
    run_accessors_agree(&mut c);
}

/// The plant's measured outputs, by name, for the controller's inputs of the same names.
const MEASURED: [&str; 6] = ["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"];

fn measured_names() -> Vec<String> {
    MEASURED.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
}

/// A controller initialized at t = 0 with the plant's measured outputs as its inputs.
fn controller_model(p: &PlantModel) -> ControllerModel {
    let mut c = ControllerModel::new();
    c.initialize(0.0, Some(600.0), &NoLog).unwrap();
    for name in measured_names() {
        let x = PlantModel::variable(&name).unwrap().value(p);
        assert!(ControllerModel::variable(&name).unwrap().set_value(&mut c, x));
    }
    c.update_outputs();
    c
}

/// Value-reference lists that use the runs in every way: all of them in order, reversed, each
/// alone, pairs across a run boundary, from the middle of a run, repeated, mixed with others.
fn call_patterns(n: u32) -> Vec<Vec<u32>> {
    let all: Vec<u32> = (0..n).collect();
    let mut p = vec![all.clone(), all.iter().rev().copied().collect()];
    p.extend(all.iter().map(|&k| vec![k]));
    p.extend(all.windows(2).map(|w| w.to_vec()));
    p.extend(all.windows(5).step_by(2).map(|w| w.to_vec()));
    p.extend((0..n.saturating_sub(7)).step_by(3).map(|k| vec![k + 1, k + 2, k + 2, k + 3, k, k + 6, k + 4]));
    p
}

/// The Real value references of `M` among `vrs`.
fn reals<M: Model>(vrs: &[u32]) -> Vec<u32> {
    let vars = M::variables();
    vrs.iter().copied().filter(|&k| vars[k as usize].base_type() == BaseType::Real).collect()
}

/// Every read through the slave (runs whole or in part, in any order) equals the per-value
/// getter of a model in the same state, bit for bit.
fn gets_agree<M: Model>(s: &mut ModelSlave<M>, m: &M) {
    let vars = M::variables();
    for vrs in call_patterns(vars.len() as u32) {
        let vrs = reals::<M>(&vrs);
        let mut got = vec![f64::NAN; vrs.len()];
        s.get_reals(&vrs, &mut got).unwrap_or_else(|e| panic!("{vrs:?}: {e}"));
        for (&k, x) in vrs.iter().zip(&got) {
            let v = &vars[k as usize];
            assert_eq!(x.to_bits(), v.value(m).to_bits(), "{} in {vrs:?}", v.name);
        }
    }
}

#[test]
fn gets_through_runs_equal_the_per_value_getters() {
    // The same parameters, steps and inputs through the slave and on a bare model.
    let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    s.initialize(0.0, None, &NoLog).unwrap();
    let mut p = PlantModel::new();
    p.initialize(0.0, None, &NoLog).unwrap();
    p.update_outputs();
    gets_agree(&mut s, &p);
    let (q, dv) = (vr::<PlantModel>("q_m"), [vr::<PlantModel>("dv_x"), vr::<PlantModel>("dv_y")]);
    for k in 0..3 {
        let t = k as f64 * 0.1;
        s.do_step(t, 0.1, &NoLog).unwrap();
        p.do_step(t, 0.1, &NoLog).unwrap();
        p.update_outputs();
        gets_agree(&mut s, &p);
        s.set_reals(&[q, dv[0], dv[1]], &[1e-3, 0.5, -0.25], SetScope::InputsOnly).unwrap();
        for (name, x) in [("q_m", 1e-3), ("dv_x", 0.5), ("dv_y", -0.25)] {
            assert!(PlantModel::variable(name).unwrap().set_value(&mut p, x));
        }
        p.update_feedthrough();
        gets_agree(&mut s, &p);
    }

    let mut c = ModelSlave::<ControllerModel>::new(guid::<ControllerModel>().into());
    c.initialize(0.0, Some(600.0), &NoLog).unwrap();
    let names = measured_names();
    let inputs: Vec<u32> = names.iter().map(|n| vr::<ControllerModel>(n)).collect();
    let values: Vec<f64> = names.iter().map(|n| PlantModel::variable(n).unwrap().value(&p)).collect();
    c.set_reals(&inputs, &values, SetScope::InputsOnly).unwrap();
    gets_agree(&mut c, &controller_model(&p));
}

/// The bytes of a slave's FMU state body (every settable value, through the per-value getters).
fn state(s: &dyn Slave) -> Vec<u8> {
    let mut w = ByteWriter::default();
    s.save(&mut w);
    w.buf
}

#[test]
fn sets_through_runs_equal_per_value_sets() {
    // Every settable Real, all at once (runs whole) and one by one (the per-value order).
    fn check<M: Model>() {
        let vars = M::variables();
        let settable: Vec<u32> = (0..vars.len() as u32)
            .filter(|&k| vars[k as usize].causality.is_settable())
            .filter(|&k| vars[k as usize].base_type() == BaseType::Real)
            .collect();
        let values: Vec<f64> = settable.iter().map(|&k| 0.5 + k as f64 * 1.75).collect();
        for order in [settable.clone(), settable.iter().rev().copied().collect()] {
            let vals: Vec<f64> =
                order.iter().map(|k| values[settable.iter().position(|j| j == k).unwrap()]).collect();
            let mut block = ModelSlave::<M>::new(guid::<M>().into());
            block.set_reals(&order, &vals, SetScope::ParametersAndInputs).unwrap();
            let mut each = ModelSlave::<M>::new(guid::<M>().into());
            for (k, x) in order.iter().zip(&vals) {
                each.set_reals(&[*k], &[*x], SetScope::ParametersAndInputs).unwrap();
            }
            assert_eq!(state(&block), state(&each), "{}", M::IDENTIFIER);
            let mut back = vec![0.0; order.len()];
            block.get_reals(&order, &mut back).unwrap();
            assert_eq!(back, vals);
        }
    }
    check::<PlantModel>();
    check::<ControllerModel>();
}

#[test]
fn a_non_finite_value_in_a_run_is_refused_by_name_after_the_ones_before_it() {
    let names = measured_names();
    let inputs: Vec<u32> = names.iter().map(|n| vr::<ControllerModel>(n)).collect();
    for bad in [4usize, 9, 17] {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut s = ModelSlave::<ControllerModel>::new(guid::<ControllerModel>().into());
            let mut values: Vec<f64> = (0..18).map(|k| 10.0 + k as f64).collect();
            values[bad] = x;
            let e = s.set_reals(&inputs, &values, SetScope::InputsOnly).unwrap_err();
            assert_eq!(e.message(), format!("{} = {x} refused: not a finite number", names[bad]));
            // The values before it are set, the ones from it on are not (as one by one).
            let mut got = vec![0.0; 18];
            let mut each = ModelSlave::<ControllerModel>::new(guid::<ControllerModel>().into());
            for k in 0..bad {
                each.set_reals(&inputs[k..k + 1], &values[k..k + 1], SetScope::InputsOnly).unwrap();
            }
            assert_eq!(state(&s), state(&each), "bad value at {bad}");
            s.get_reals(&inputs, &mut got).unwrap();
            assert_eq!(&got[..bad], &values[..bad]);
            assert!(got[bad..].iter().all(|v| *v == 0.0));
        }
    }
}

#[test]
fn run_values_are_checked_for_scope_and_reference_by_name() {
    // A parameter run after initialization, an output run, a bad reference after a run.
    let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    s.initialize(0.0, None, &NoLog).unwrap();
    let rho0 = [vr::<PlantModel>("deputy_rho0_x"), vr::<PlantModel>("deputy_rho0_y")];
    let e = s.set_reals(&rho0, &[1.0, 2.0], SetScope::InputsOnly).unwrap_err();
    assert_eq!(e.message(), "deputy_rho0_x is a fixed parameter and cannot be set after initialization");
    let rho = [vr::<PlantModel>("rho_y"), vr::<PlantModel>("rho_z")];
    let e = s.set_reals(&rho, &[1.0, 2.0], SetScope::InputsOnly).unwrap_err();
    assert_eq!(e.message(), "rho_y is an output and cannot be set");
    let n = PlantModel::variables().len() as u32;
    let dv = vr::<PlantModel>("dv_x");
    let e = s.set_reals(&[dv, dv + 1, n], &[1.0, 2.0, 3.0], SetScope::InputsOnly).unwrap_err();
    assert_eq!(e.message(), format!("unknown value reference {n}"));
    let count = vr::<PlantModel>("impulse_count");
    let e =
        s.set_reals(&[dv, dv + 1, dv + 2, count], &[1.0, 2.0, 3.0, 4.0], SetScope::InputsOnly).unwrap_err();
    assert_eq!(e.message(), format!("value reference {count} (impulse_count) is a Integer, not a Real"));
    let mut out = [0.0; 3];
    s.get_reals(&[dv, dv + 1, dv + 2], &mut out).unwrap();
    assert_eq!(out, [1.0, 2.0, 3.0]);
    let e = s.get_reals(&[dv + 1, dv + 2, count], &mut out).unwrap_err();
    assert_eq!(e.message(), format!("value reference {count} (impulse_count) is a Integer, not a Real"));
    assert!(PlantModel::variables()[count as usize].causality == Causality::Input);
}

#[test]
fn a_state_restored_through_runs_reads_back_the_same() {
    // FMU states store settable values through the per-value path; a run reads them back.
    let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    let dv: Vec<u32> = ["dv_x", "dv_y", "dv_z"].iter().map(|n| vr::<PlantModel>(n)).collect();
    s.set_reals(&dv, &[0.125, -0.5, 3.0], SetScope::ParametersAndInputs).unwrap();
    let bytes = state(&s);
    let mut fresh = s.fresh();
    fresh.load(&mut ByteReader::new(&bytes)).unwrap();
    let mut out = [0.0; 3];
    fresh.get_reals(&dv, &mut out).unwrap();
    assert_eq!(out, [0.125, -0.5, 3.0]);
}

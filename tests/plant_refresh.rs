//! The plant's lazy output refresh: after a step every output is recomputed once, after a change
//! of q_m only f_L (the one output that depends on it), after dv or impulse_count nothing (they
//! act when the next step or event applies them). Whatever the order of sets and gets, every
//! value read must equal, bit for bit, the value a full refresh of the same state gives: here
//! that of a fresh instance restored from the FMU state (which starts with every output stale),
//! so the check also covers the state's save and restore.

use lorentz_formation::fmi::bytes::{ByteReader, ByteWriter};
use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{BaseType, Causality, Model, Stale};
use lorentz_formation::fmi::model_description::guid;
use lorentz_formation::fmi::slave::{ModelSlave, SetScope, Slave};
use lorentz_formation::models::plant::PlantModel;

fn vr(name: &str) -> u32 {
    PlantModel::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no {name}")) as u32
}

fn vrs(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr(n)).collect()
}

/// Every Real and Integer output and local of the plant (what a full refresh computes).
fn computed(ty: BaseType) -> Vec<u32> {
    let vars = PlantModel::variables();
    (0..vars.len() as u32)
        .filter(|&k| {
            let v = &vars[k as usize];
            matches!(v.causality, Causality::Output | Causality::Local) && v.base_type() == ty
        })
        .collect()
}

fn plant(params: &[(&str, f64)]) -> ModelSlave<PlantModel> {
    let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    for (name, v) in params {
        s.set_reals(&[vr(name)], &[*v], SetScope::ParametersAndInputs).unwrap();
    }
    s.initialize(0.0, None, &NoLog).unwrap();
    s
}

/// The bits of `vrs` read from `s`.
fn bits(s: &mut dyn Slave, vrs: &[u32]) -> Vec<u64> {
    let mut x = vec![0.0; vrs.len()];
    s.get_reals(vrs, &mut x).unwrap();
    x.iter().map(|v| v.to_bits()).collect()
}

/// A fresh instance restored from the state of `s`: every output is computed from scratch.
fn restored(s: &dyn Slave) -> Box<dyn Slave> {
    let mut w = ByteWriter::default();
    s.save(&mut w);
    let mut fresh = s.fresh();
    fresh.load(&mut ByteReader::new(&w.buf)).unwrap();
    fresh
}

/// Asserts that every computed value of `s` (Reals bit for bit, Integers) equals that of a full
/// refresh of the same state; `reads` first reads some of them, so partial refreshes are seen.
#[track_caller]
fn assert_current(s: &mut ModelSlave<PlantModel>, reads: &[u32], what: &str) {
    let _ = bits(s, reads);
    let mut reference = restored(s);
    let (reals, ints) = (computed(BaseType::Real), computed(BaseType::Integer));
    let names = |k: usize| &PlantModel::variables()[reals[k] as usize].name;
    let (got, want) = (bits(s, &reals), bits(reference.as_mut(), &reals));
    for k in 0..reals.len() {
        assert_eq!(
            got[k],
            want[k],
            "{what}: {} = {} but a full refresh gives {}",
            names(k),
            f64::from_bits(got[k]),
            f64::from_bits(want[k])
        );
    }
    let (mut a, mut b) = (vec![0; ints.len()], vec![0; ints.len()]);
    s.get_ints(&ints, &mut a, BaseType::Integer).unwrap();
    reference.get_ints(&ints, &mut b, BaseType::Integer).unwrap();
    assert_eq!(a, b, "{what}: integer outputs");
}

#[test]
fn only_q_m_feeds_through_and_only_to_f_l() {
    let on_set = |n: &str| PlantModel::variables()[vr(n) as usize].on_set;
    assert_eq!(on_set("q_m"), Stale::Feedthrough);
    for n in ["dv_x", "dv_y", "dv_z", "impulse_count"] {
        assert_eq!(on_set(n), Stale::Nothing, "{n}");
    }
    for n in ["chief_a", "rk4_step", "enable_lorentz", "impulse_scale", "charge_scale"] {
        assert_eq!(on_set(n), Stale::All, "{n}");
    }
}

#[test]
fn outputs_after_any_set_and_get_sequence_equal_a_full_refresh() {
    let f_l = vrs(&["f_L_x", "f_L_y", "f_L_z"]);
    let meas = vrs(&["rho_x", "rho_y", "rho_z", "rhodot_x", "r_c_x", "v_d_z"]);
    let dv = vrs(&["dv_x", "dv_y", "dv_z"]);
    let (q, count) = (vr("q_m"), vr("impulse_count"));
    for params in [vec![], vec![("charge_scale", 0.98), ("impulse_scale", 1.01)]] {
        let mut s = plant(&params);
        assert_current(&mut s, &[], "after initialization");
        for k in 0..40 {
            let t = k as f64 * 2.0;
            let what = |step: &str| format!("{params:?}, point {k}, {step}");
            // The master's order: measure, command, read the Lorentz acceleration, step.
            assert_current(&mut s, &meas, &what("measured"));
            let q_m = 1e-4 * ((k % 7) as f64 - 3.0);
            s.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
            assert_current(&mut s, &f_l, &what("after q_m"));
            s.set_reals(&dv, &[0.01 * k as f64, -0.002, 0.003], SetScope::InputsOnly).unwrap();
            assert_current(&mut s, &[], &what("after dv"));
            if k % 5 == 4 {
                s.set_ints(&[count], &[k / 5 + 1], BaseType::Integer, SetScope::InputsOnly).unwrap();
            }
            assert_current(&mut s, &f_l, &what("after impulse_count"));
            // q_m set twice before a get, and set back to what it was.
            s.set_reals(&[q], &[-q_m], SetScope::InputsOnly).unwrap();
            s.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
            assert_current(&mut s, &meas, &what("after q_m twice"));
            if k % 10 == 9 {
                // Event mode applies a pending impulse at once.
                s.update_discrete_states(&NoLog).unwrap();
                assert_current(&mut s, &f_l, &what("after the event update"));
            }
            s.do_step(t, 2.0, &NoLog).unwrap();
        }
        let mut n = [0];
        s.get_ints(&[vr("impulses_applied")], &mut n, BaseType::Integer).unwrap();
        assert_eq!(n[0], 8, "{params:?}: every changed impulse_count applied once");
    }
}

#[test]
fn model_exchange_state_changes_refresh_everything() {
    let mut s = plant(&[]);
    s.set_reals(&[vr("q_m")], &[2e-4], SetScope::InputsOnly).unwrap();
    let mut x = [0.0; 12];
    s.continuous_states(&mut x).unwrap();
    assert_current(&mut s, &vrs(&["f_L_x"]), "before");
    x[9] += 0.01;
    s.set_continuous_states(&x).unwrap();
    assert_current(&mut s, &[], "after set_continuous_states");
    s.set_time(3.0).unwrap();
    assert_current(&mut s, &[], "after set_time");
    s.set_reals(&[vr("q_m")], &[-1e-4], SetScope::ContinuousInputs).unwrap();
    assert_current(&mut s, &[], "after q_m in continuous-time mode");
}

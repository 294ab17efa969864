//! The plant's actuator-error parameters for Monte Carlo dispersions: `impulse_scale` (applied
//! Δv = impulse_scale × the commanded dv) and `charge_scale` (acting specific charge =
//! charge_scale × the commanded q_m), their declaration at the end of the table (the existing
//! value references unchanged), their validation, and their effect.

use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{BaseType, Causality, Kind, Model};
use lorentz_formation::fmi::model_description::guid;
use lorentz_formation::fmi::slave::{ModelSlave, SetScope, Slave};
use lorentz_formation::models::plant::{PlantModel, PlantParams};
use lorentz_formation::plant::PlantInputs;
use nalgebra::Vector3;

fn vr(name: &str) -> u32 {
    PlantModel::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("no {name}")) as u32
}

fn vrs(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr(n)).collect()
}

fn plant(params: &[(&str, f64)]) -> ModelSlave<PlantModel> {
    let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    for (name, v) in params {
        s.set_reals(&[vr(name)], &[*v], SetScope::ParametersAndInputs).unwrap();
    }
    s.initialize(0.0, None, &NoLog).unwrap();
    s
}

fn get(s: &mut dyn Slave, vrs: &[u32]) -> Vec<f64> {
    let mut x = vec![0.0; vrs.len()];
    s.get_reals(vrs, &mut x).unwrap();
    x
}

const DV: [f64; 3] = [0.012, -0.021, 0.0045];

#[test]
fn declared_at_the_end_of_the_table_as_fixed_parameters() {
    let vars = PlantModel::variables();
    let n = vars.len();
    // The value references of the committed modelDescriptions before these two were added.
    for (name, vr0) in [("q_m", 32), ("dv_x", 33), ("impulse_count", 36), ("rho_x", 37), ("f_L_x", 64)] {
        assert_eq!(vr(name), vr0, "{name} moved");
    }
    assert_eq!(vr("der(rhodot_eci)_z"), 88);
    for (k, name) in ["impulse_scale", "charge_scale"].iter().enumerate() {
        let v = &vars[n - 2 + k];
        assert_eq!(&v.name, name);
        assert_eq!(v.causality, Causality::Parameter);
        assert!(!v.discrete);
        assert!(!v.description.is_empty());
        match v.kind {
            Kind::Real { unit, get, index, .. } => {
                assert_eq!(unit, "1");
                assert_eq!(get(&PlantModel::new(), index), 1.0, "{name} default");
            }
            _ => panic!("{name} is not a Real"),
        }
    }
    assert_eq!(PlantParams::default().actuator(), Default::default());
}

#[test]
fn out_of_range_scales_are_refused_naming_the_variable() {
    for name in ["impulse_scale", "charge_scale"] {
        for bad in [0.0, -1.0, 10.5, 1e300] {
            let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
            s.set_reals(&[vr(name)], &[bad], SetScope::ParametersAndInputs).unwrap();
            let e = s.initialize(0.0, None, &NoLog).expect_err(&format!("{name} = {bad}"));
            assert!(e.message().contains(name), "{name} = {bad}: {e}");
        }
        for bad in [f64::NAN, f64::INFINITY] {
            let mut s = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
            let e = s.set_reals(&[vr(name)], &[bad], SetScope::ParametersAndInputs).unwrap_err();
            assert!(e.message().contains(name), "{name} = {bad}: {e}");
        }
        for good in [1e-3, 0.5, 10.0] {
            plant(&[(name, good)]);
        }
        // Fixed: not after initialization.
        let mut s = plant(&[]);
        let e = s.set_reals(&[vr(name)], &[1.0], SetScope::InputsOnly).unwrap_err();
        assert!(e.message().contains(name) && e.message().contains("fixed parameter"), "{e}");
    }
}

/// The deputy's velocity jump at an impulse applied in event mode (no integration between).
fn impulse_jump(impulse_scale: f64) -> (Vector3<f64>, Vector3<f64>, f64) {
    let mut s = plant(&[("impulse_scale", impulse_scale)]);
    let (hill, eci) = (vrs(&["rhodot_x", "rhodot_y", "rhodot_z"]), vrs(&["v_d_x", "v_d_y", "v_d_z"]));
    let (h0, e0) = (get(&mut s, &hill), get(&mut s, &eci));
    s.set_reals(&vrs(&["dv_x", "dv_y", "dv_z"]), &DV, SetScope::InputsOnly).unwrap();
    s.set_ints(&[vr("impulse_count")], &[1], BaseType::Integer, SetScope::InputsOnly).unwrap();
    assert!(s.update_discrete_states(&NoLog).unwrap().state_jumped);
    let (h1, e1) = (get(&mut s, &hill), get(&mut s, &eci));
    let d = |a: Vec<f64>, b: Vec<f64>| Vector3::from_iterator(a.iter().zip(&b).map(|(a, b)| a - b));
    (d(h1, h0), d(e1, e0), get(&mut s, &[vr("dv_total")])[0])
}

#[test]
fn the_applied_impulse_is_impulse_scale_times_the_commanded_one() {
    let dv = Vector3::from(DV);
    let (hill, eci, total) = impulse_jump(1.01);
    let (hill1, eci1, total1) = impulse_jump(1.0);
    // The Hill-frame jump of rhodot is the applied Δv (the frame does not move at the event);
    // |rhodot| ~ 2 m/s and |v_d| ~ 8 km/s bound the rounding of the differences.
    assert!((hill - 1.01 * dv).amax() < 1e-14, "{hill:?} vs 1.01 x {dv:?}");
    assert!((hill1 - dv).amax() < 1e-14, "{hill1:?} vs {dv:?}");
    assert!((eci - 1.01 * eci1).amax() < 1e-11, "ECI jump {eci:?} vs 1.01 x {eci1:?}");
    assert!((eci.norm() - 1.01 * dv.norm()).abs() < 1e-11);
    assert_eq!(total, (1.01 * dv).norm(), "dv_total counts the applied impulse");
    assert_eq!(total1, dv.norm());

    // The impulse rule itself applies exactly the scaled Δv.
    let p = PlantParams { impulse_scale: 1.01, ..Default::default() };
    let (mut a, mut b) = (p.build(0.0).unwrap(), p.build(0.0).unwrap());
    assert!(a.apply_commanded_impulse(&PlantInputs { dv_hill: dv, impulse_count: 1, q_m: 0.0 }));
    b.apply_impulse(&(1.01 * dv));
    assert_eq!(a.x, b.x);
    assert_eq!(a.dv_total, b.dv_total);

    // And so does the co-simulation step, which applies it at its start.
    let stepped = |scale: f64, dv: [f64; 3]| {
        let mut s = plant(&[("impulse_scale", scale)]);
        s.set_reals(&vrs(&["dv_x", "dv_y", "dv_z"]), &dv, SetScope::InputsOnly).unwrap();
        s.set_ints(&[vr("impulse_count")], &[1], BaseType::Integer, SetScope::InputsOnly).unwrap();
        s.do_step(0.0, 10.0, &NoLog).unwrap();
        let mut x = [0.0; 12];
        s.continuous_states(&mut x).unwrap();
        x
    };
    let scaled = DV.map(|c| 1.01 * c);
    assert_eq!(stepped(1.01, DV), stepped(1.0, scaled), "a step with scale 1.01 = one commanding 1.01 dv");
}

#[test]
fn charge_scale_scales_the_lorentz_force_and_equals_a_scaled_q_m_bit_for_bit() {
    let f_l = vrs(&["f_L_x", "f_L_y", "f_L_z"]);
    let all: Vec<u32> = (0..PlantModel::variables().len() as u32)
        .filter(|&k| {
            let v = &PlantModel::variables()[k as usize];
            v.causality != Causality::Parameter && v.base_type() == BaseType::Real
        })
        .collect();
    let q = vr("q_m");
    // a: charge_scale 0.98, commanded q; b: exact charge, commanded 0.98 q; c: exact, q.
    let (mut a, mut b, mut c) = (plant(&[("charge_scale", 0.98)]), plant(&[]), plant(&[]));
    for k in 0..200 {
        let q_m = 4e-4 * (0.01 * k as f64).sin() + 1e-4;
        a.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
        b.set_reals(&[q], &[0.98 * q_m], SetScope::InputsOnly).unwrap();
        c.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
        if k == 0 {
            // At the common initial state: f_L is 0.98 times that of the exact charge, for any
            // q_m; (0.98 q) (v x b) against 0.98 (q (v x b)) are two roundings apart at most.
            for q_m in [q_m, -3e-3, 1e-6] {
                a.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
                c.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
                let (fa, fc) = (get(&mut a, &f_l), get(&mut c, &f_l));
                for (x, y) in fa.iter().zip(&fc) {
                    assert!((x - 0.98 * y).abs() <= 2.0 * f64::EPSILON * x.abs(), "f_L {x} vs 0.98 x {y}");
                }
                assert!(fa.iter().any(|x| *x != 0.0));
            }
            a.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
            c.set_reals(&[q], &[q_m], SetScope::InputsOnly).unwrap();
        }
        // Everything a and b compute (states, f_L, derivatives) is the same, bit for bit: the
        // acting charge is charge_scale q_m, the same product b is commanded.
        let (va, vb) = (get(&mut a, &all), get(&mut b, &all));
        for (k, (x, y)) in va.iter().zip(&vb).enumerate() {
            let name = &PlantModel::variables()[all[k] as usize].name;
            if name == "q_m" {
                continue;
            }
            assert_eq!(x.to_bits(), y.to_bits(), "{name}: {x} vs {y}");
        }
        for s in [&mut a, &mut b, &mut c] {
            s.do_step(k as f64 * 5.0, 5.0, &NoLog).unwrap();
        }
    }
    let (ra, rc) = (get(&mut a, &vrs(&["rho_x", "rho_y"])), get(&mut c, &vrs(&["rho_x", "rho_y"])));
    assert!(ra != rc, "the charge error changes the trajectory");
}

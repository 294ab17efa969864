//! Closed-loop speed figures (a benchmark, not a test): the paper 2 Sec. 4.2 case (4-impulse
//! hybrid, elliptic reference, 10 orbits) through the models' `Slave` interface without the C
//! ABI, and the Riccati pass alone (time and memory). The same case through the FMUs is timed by
//! the main job (`scripts/main.sh` prints its wall time). `cargo bench --bench closed_loop`.

use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{BaseType, Model};
use lorentz_formation::fmi::model_description::guid;
use lorentz_formation::fmi::slave::{ModelSlave, SetScope, Slave};
use lorentz_formation::models::controller::{ControllerModel, ControllerParams};
use lorentz_formation::models::plant::PlantModel;
use std::time::Instant;

fn vr<M: Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("{name}")) as u32
}

fn main() {
    let p = ControllerParams::default();
    let config = p.config().expect("the default parameters are valid");
    let t0 = Instant::now();
    let law = config.design(None).expect("the default design is finite");
    println!(
        "Riccati pass, 10 orbits, RK4 {} s, stored every {} steps: {:.3} s, {:.2} MB",
        p.riccati_step,
        p.riccati_store_every,
        t0.elapsed().as_secs_f64(),
        law.memory_bytes() as f64 / 1e6
    );
    for h in [0.1, 1.0] {
        let mut plant = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
        let mut ctrl = ModelSlave::<ControllerModel>::new(guid::<ControllerModel>().into());
        let names = |b: &[&str]| -> Vec<String> {
            b.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
        };
        let meas = names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
        let p_out: Vec<u32> = meas.iter().map(|n| vr::<PlantModel>(n)).collect();
        let c_in: Vec<u32> = meas.iter().map(|n| vr::<ControllerModel>(n)).collect();
        let dv = names(&["dv"]);
        let (c_q, c_dv, c_n) = (
            vr::<ControllerModel>("q_m"),
            dv.iter().map(|n| vr::<ControllerModel>(n)).collect::<Vec<_>>(),
            vr::<ControllerModel>("impulse_count"),
        );
        let (p_q, p_dv, p_n) = (
            vr::<PlantModel>("q_m"),
            dv.iter().map(|n| vr::<PlantModel>(n)).collect::<Vec<_>>(),
            vr::<PlantModel>("impulse_count"),
        );
        let started = Instant::now();
        plant.initialize(0.0, None, &NoLog).unwrap();
        ctrl.initialize(0.0, None, &NoLog).unwrap();
        let design = started.elapsed().as_secs_f64();
        let stop = 10.0 * config.period();
        let n = (stop / h).round() as usize;
        let (mut t, mut m, mut q, mut d, mut count) = (0.0, [0.0; 18], [0.0], [0.0; 3], [0]);
        let c_q = [c_q];
        for _ in 0..n {
            plant.get_reals(&p_out, &mut m).unwrap();
            ctrl.set_reals(&c_in, &m, SetScope::InputsOnly).unwrap();
            ctrl.get_reals(&c_q, &mut q).unwrap();
            plant.set_reals(&[p_q], &q, SetScope::InputsOnly).unwrap();
            ctrl.get_reals(&c_dv, &mut d).unwrap();
            plant.set_reals(&p_dv, &d, SetScope::InputsOnly).unwrap();
            ctrl.get_ints(&[c_n], &mut count, BaseType::Integer).unwrap();
            plant.set_ints(&[p_n], &count, BaseType::Integer, SetScope::InputsOnly).unwrap();
            plant.do_step(t, h, &NoLog).unwrap();
            ctrl.do_step(t, h, &NoLog).unwrap();
            t += h;
        }
        let total = started.elapsed().as_secs_f64();
        println!(
            "closed loop without the C ABI, comm step {h} s, {n} steps: {total:.3} s (of which design {design:.3} s)"
        );
        // A fingerprint of the results (the final measurement and the controller's J, bit for
        // bit), so that a speed change that alters them shows.
        plant.get_reals(&p_out, &mut m).unwrap();
        let mut j = [0.0];
        ctrl.get_reals(&[vr::<ControllerModel>("J")], &mut j).unwrap();
        let fold = m.iter().chain(&j).fold(0u64, |a, v| a.rotate_left(7) ^ v.to_bits());
        println!("  final state and J fingerprint {fold:016x} (J = {:.15e}, rho_x = {:.15e} m)", j[0], m[0]);
    }
}

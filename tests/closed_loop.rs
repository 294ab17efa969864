//! Closed loop through the built FMUs (the `fmi` crate's importer, the same master as the main
//! job) against paper 2's qualitative results: Table 1's ordering, Sec. 4.3's transient,
//! Sec. 4.4's metre-level errors, and insensitivity to the communication step.

#[path = "../examples/cosim/mod.rs"]
mod cosim;

use lorentz_formation::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Packages the FMUs once into a private folder (fmu_build builds the cdylib itself).
fn fmu_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let out = root.join("target").join("test-fmus-closed-loop");
        let status = std::process::Command::new(env!("CARGO"))
            .args(["run", "--release", "-q", "-p", "fmu_build", "--", "--out"])
            .arg(&out)
            .current_dir(root)
            .status()
            .expect("run fmu_build");
        assert!(status.success(), "fmu_build failed");
        out.join("fmi2")
    })
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios").join(format!("{name}.toml")))
        .unwrap()
}

fn run(sc: &Scenario, h: f64) -> cosim::RunResult {
    cosim::run(sc, fmu_dir(), h, |_| {}).unwrap_or_else(|e| panic!("{}: {e}", sc.name))
}

fn position_error(s: &lorentz_formation::metrics::Sample) -> f64 {
    s.e.fixed_rows::<3>(0).norm()
}

/// Table 1's ordering with the deputy started on the reference: 4-impulse elliptic beats
/// Lorentz-only elliptic, which beats 4-impulse circular, in RMS position error; adding impulses
/// lowers the RMS specific charge.
#[test]
fn table1_ordering_of_the_three_controllers() {
    let m = |name: &str| {
        let sc = scenario(name);
        run(&sc, sc.comm_step).metrics.expect("closed loop")
    };
    let (hyb, lor, circ) = (
        m("paper2_sec42_hybrid4_elliptic"),
        m("paper2_sec42_lorentz_elliptic"),
        m("paper2_sec42_hybrid4_circular"),
    );
    eprintln!(
        "RMS position: hybrid elliptic {:.2} m, Lorentz elliptic {:.2} m, hybrid circular {:.2} m",
        hyb.rms_position, lor.rms_position, circ.rms_position
    );
    eprintln!(
        "RMS charge: hybrid elliptic {:.3e}, Lorentz elliptic {:.3e} C/kg",
        hyb.rms_charge, lor.rms_charge
    );
    assert!(hyb.rms_position < lor.rms_position && lor.rms_position < circ.rms_position);
    assert!(hyb.rms_charge < lor.rms_charge);
    assert_eq!((hyb.impulses, lor.impulses, circ.impulses), (40, 0, 40));
}

/// Sec. 4.3: from a [0.2 0.2 0.2] km offset the hybrid controller is back at its steady tracking
/// level (under 50 m, from 346 m) after one orbit; the Lorentz-only one stays beyond 100 m for most
/// of the horizon.
#[test]
fn sec43_hybrid_removes_the_offset_lorentz_only_does_not() {
    let hyb = scenario("paper2_sec43_offset_hybrid4_elliptic");
    let r = run(&hyb, hyb.comm_step);
    let initial = position_error(&r.samples[0]);
    assert!((initial - 346.41).abs() < 0.01, "initial offset {initial} m");
    let after_one_orbit =
        r.samples.iter().filter(|s| s.t >= r.period).map(position_error).fold(0.0, f64::max);
    eprintln!("hybrid: max |e| after one orbit {after_one_orbit:.2} m");
    assert!(after_one_orbit < 50.0, "hybrid: max |e| after one orbit {after_one_orbit} m");

    let lor = scenario("paper2_sec43_offset_lorentz_elliptic");
    let r = run(&lor, lor.comm_step);
    let far = r.samples.iter().filter(|s| position_error(s) > 100.0).count() as f64 / r.samples.len() as f64;
    eprintln!("Lorentz-only: |e| > 100 m for {:.1} % of the horizon", 100.0 * far);
    assert!(far > 0.5, "Lorentz-only tracks within 100 m for {:.1} % of the time", 100.0 * (1.0 - far));
}

/// Sec. 4.4: 20 impulses per orbit with the Gramian weights keep the errors at the metre level
/// (paper: 1.2 m, 10.1 m, 1.7 m max per Hill axis).
#[test]
fn sec44_twenty_impulses_give_metre_level_errors() {
    let sc = scenario("paper2_sec44_hybrid20_gramian");
    let m = run(&sc, sc.comm_step).metrics.expect("closed loop");
    eprintln!("Sec. 4.4 max |e| per axis {:?} m, RMS {:.2} m", m.max_position, m.rms_position);
    assert_eq!(m.impulses, 200);
    assert!(m.max_position.iter().all(|&e| e < 15.0), "max per axis {:?} m", m.max_position);
    assert!(m.rms_position < 10.0);
}

/// Communication step 0.1 s against 1 s: the RMS position error moves by less than 2 %.
#[test]
fn communication_step_changes_rms_error_by_less_than_two_percent() {
    let sc = scenario("paper2_sec42_hybrid4_elliptic");
    let (fine, coarse) = (run(&sc, 0.1).metrics.unwrap(), run(&sc, 1.0).metrics.unwrap());
    let rel = (coarse.rms_position - fine.rms_position).abs() / fine.rms_position;
    eprintln!(
        "RMS position {:.4} m at 0.1 s, {:.4} m at 1 s: {:.3} %",
        fine.rms_position,
        coarse.rms_position,
        100.0 * rel
    );
    assert!(rel < 0.02);
}

/// Every impulse lands on a communication point at its scheduled time t_k = k T/4, even when the
/// communication step does not divide T/4.
#[test]
fn impulses_land_on_their_times() {
    let mut sc = scenario("paper2_sec42_hybrid4_elliptic");
    sc.orbits = 1.0;
    let r = run(&sc, 7.0);
    assert_eq!(r.impulses.len(), 4);
    for k in 0..4 {
        let tk = k as f64 * r.period / 4.0;
        assert!(r.samples.iter().any(|s| (s.t - tk).abs() < 1e-6), "no communication point at t_{k} = {tk}");
    }
}

/// Paper 1, Sec. V: the Lorentz-only asymptotic LQR on the mean-element model keeps the
/// nonlinear closed loop bounded (max position error under 100 m) over 30 orbits, equatorial and
/// polar, with specific charges of order 1e-4 C/kg.
#[test]
fn paper1_asymptotic_lqr_stays_bounded_for_thirty_orbits() {
    for name in ["paper1_equatorial_asymptotic_lqr", "paper1_polar_asymptotic_lqr"] {
        let mut sc = scenario(name);
        sc.orbits = 30.0;
        let m = run(&sc, sc.comm_step).metrics.expect("closed loop");
        eprintln!(
            "{name}: max |e_H| {:.2} m (paper, 15 orbits: {} m), max |q/m| {:.2e} C/kg",
            m.max_position_norm, sc.paper["max_position_norm"], m.max_charge
        );
        assert!(m.max_position_norm < 100.0, "{name}: max error {} m", m.max_position_norm);
        assert!(m.max_charge > 1e-5 && m.max_charge < 1e-3, "{name}: max charge {:e}", m.max_charge);
    }
}

/// Paper 1, Fig. 7: the continuous/impulsive law fires four impulses per orbit, and a larger
/// impulse penalty R_k buys less thruster Δv (monotonically), while the loop stays bounded.
#[test]
fn paper1_impulsive_law_uses_less_dv_with_larger_penalty() {
    let dv: Vec<f64> = ["1e6", "1e8", "1e10"]
        .iter()
        .map(|rk| {
            let sc = scenario(&format!("paper1_fig7_polar_impulsive_rk{rk}"));
            let m = run(&sc, sc.comm_step).metrics.expect("closed loop");
            eprintln!(
                "R_k = {rk}: {:.3e} m/s per orbit, max |e_H| {:.2} m",
                m.dv_per_orbit, m.max_position_norm
            );
            assert_eq!(m.impulses, 60);
            assert!(m.max_position_norm < 100.0);
            m.dv_per_orbit
        })
        .collect();
    assert!(dv[0] > dv[1] && dv[1] > dv[2] && dv[2] > 0.0, "{dv:?}");
}

/// Restoring both FMUs' states (fmi2GetFMUstate / fmi2SetFMUstate through the importer) replays
/// the closed loop bit for bit, impulses included.
#[test]
fn restored_fmu_states_replay_the_closed_loop_exactly() {
    use fmi::fmi2::instance::{CoSimulation, Common};
    let sc = scenario("paper2_sec42_hybrid4_elliptic");
    let stop = sc.orbits * sc.chief_period();
    let mut plant = cosim::Slave::load(&fmu_dir().join("FormationPlant.fmu"), "plant").unwrap();
    let mut ctrl = cosim::Slave::load(&fmu_dir().join("HybridLqrController.fmu"), "controller").unwrap();
    plant.init(stop, &sc.plant).unwrap();
    ctrl.init(stop, sc.controller.as_ref().unwrap()).unwrap();
    plant.inst.exit_initialization_mode().unwrap();
    ctrl.inst.exit_initialization_mode().unwrap();
    let meas = cosim::names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
    let (p_out, c_in) = (plant.vrs(&meas).unwrap(), ctrl.vrs(&meas).unwrap());
    let (c_cmd, p_cmd) =
        (ctrl.vrs(&cosim::names(&["dv"])).unwrap(), plant.vrs(&cosim::names(&["dv"])).unwrap());
    let (c_q, p_q) = (ctrl.vrs(&["q_m".into()]).unwrap(), plant.vrs(&["q_m".into()]).unwrap());
    let (c_n, p_n) = (ctrl.vr("impulse_count").unwrap().0, plant.vr("impulse_count").unwrap().0);
    let h = sc.chief_period() / 400.0;
    let step = |plant: &mut cosim::Slave, ctrl: &mut cosim::Slave, k: usize| -> [f64; 2] {
        let (mut m, mut q, mut dv) = ([0.0; 18], [0.0; 1], [0.0; 3]);
        plant.get(&p_out, &mut m).unwrap();
        ctrl.put(&c_in, &m).unwrap();
        ctrl.get(&c_q, &mut q).unwrap();
        ctrl.get(&c_cmd, &mut dv).unwrap();
        let n = ctrl.get_int(c_n).unwrap();
        plant.put(&p_q, &q).unwrap();
        plant.put(&p_cmd, &dv).unwrap();
        plant.put_int(p_n, n).unwrap();
        let t = k as f64 * h;
        plant.inst.do_step(t, h, true).unwrap();
        ctrl.inst.do_step(t, h, true).unwrap();
        [q[0], m[0]]
    };
    for k in 0..150 {
        step(&mut plant, &mut ctrl, k);
    }
    let (ps, cs) = (plant.inst.get_fmu_state().unwrap(), ctrl.inst.get_fmu_state().unwrap());
    // 150 more steps cross the impulse at T/2 (step 200).
    let first: Vec<[f64; 2]> = (150..300).map(|k| step(&mut plant, &mut ctrl, k)).collect();
    Result::<_, _>::from(plant.inst.set_fmu_state(&ps)).unwrap();
    Result::<_, _>::from(ctrl.inst.set_fmu_state(&cs)).unwrap();
    let again: Vec<[f64; 2]> = (150..300).map(|k| step(&mut plant, &mut ctrl, k)).collect();
    assert_eq!(first, again);
    assert!(first.iter().any(|x| x[0] != 0.0));
}

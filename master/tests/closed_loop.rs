//! Closed loop through the built FMUs (the `fmi` crate's importer, the same master as the main
//! job) against paper 2's qualitative results: Table 1's ordering, Sec. 4.3's transient,
//! Sec. 4.4's metre-level errors, and insensitivity to the communication step; and the FMI 3.0
//! FMUs against the FMI 2.0 ones, with and without event mode.

use lorentz_master::cosim::{self, Interface};
use lorentz_master::metrics::{self, Sample};
use lorentz_master::scenario::{Scenario, Value};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use lorentz_master::checkout::{package_fmus, root};

/// A run with every row kept.
struct Traced {
    res: cosim::RunResult,
    samples: Vec<Sample>,
    hill: Vec<[f64; 6]>,
}

impl std::ops::Deref for Traced {
    type Target = cosim::RunResult;
    fn deref(&self) -> &cosim::RunResult {
        &self.res
    }
}

fn traced(interface: Interface, sc: &Scenario, dir: &Path, h: f64) -> Result<Traced, String> {
    let (res, rows) = cosim::run_traced(interface, sc, dir, h)?;
    // The online metrics equal those of the stored samples, bit for bit.
    let samples: Vec<Sample> = rows.iter().map(|r| r.sample).collect();
    if let Some(m) = &res.metrics {
        let stored = metrics::compute(&samples, &res.impulses, m.cost, res.period);
        assert_eq!(format!("{stored:?}"), format!("{m:?}"), "{}: online and stored metrics differ", sc.name);
    }
    Ok(Traced { res, hill: rows.iter().map(|r| r.hill).collect(), samples })
}

/// Packages the FMUs once into a private folder (fmu_build builds the cdylib itself) and returns
/// it; the FMI 2.0 FMUs are in its `fmi2/`, the FMI 3.0 ones in its `fmi3/`.
fn fmu_root() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| package_fmus(env!("CARGO"), "test-fmus-closed-loop").unwrap())
}

/// The folder of the FMI `version` (2 or 3) FMUs.
fn fmu_dir_of(version: u32) -> PathBuf {
    fmu_root().join(format!("fmi{version}"))
}

/// The FMI 2.0 FMUs.
fn fmu_dir() -> PathBuf {
    fmu_dir_of(2)
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&root().join("scenarios").join(format!("{name}.toml"))).unwrap()
}

fn run(sc: &Scenario, h: f64) -> Traced {
    traced(Interface::Fmi2, sc, &fmu_dir(), h).unwrap_or_else(|e| panic!("{}: {e}", sc.name))
}

/// A run through the given interface (FMI 2.0 or 3.0 FMUs, step or event protocol).
fn run_via(interface: Interface, sc: &Scenario, h: f64) -> Traced {
    lorentz_master::log_to_stderr();
    let dir = fmu_dir_of(if interface == Interface::Fmi2 { 2 } else { 3 });
    traced(interface, sc, &dir, h)
        .unwrap_or_else(|e| panic!("{} through {interface:?}, h = {h} s: {e}", sc.name))
}

fn position_error(s: &Sample) -> f64 {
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
/// level after one orbit (from 346 m to within 5 % of the max |e| the same controller has, over
/// the same window, when started on the reference: Sec. 4.2's run); the Lorentz-only one stays
/// beyond 100 m for most of the horizon.
#[test]
fn sec43_hybrid_removes_the_offset_lorentz_only_does_not() {
    let max_after_one_orbit =
        |r: &Traced| r.samples.iter().filter(|s| s.t >= r.period).map(position_error).fold(0.0, f64::max);
    let hyb = scenario("paper2_sec43_offset_hybrid4_elliptic");
    let r = run(&hyb, hyb.comm_step);
    let initial = position_error(&r.samples[0]);
    assert!((initial - 346.41).abs() < 0.01, "initial offset {initial} m");
    let after_one_orbit = max_after_one_orbit(&r);
    let on_reference = scenario("paper2_sec42_hybrid4_elliptic");
    let steady = max_after_one_orbit(&run(&on_reference, on_reference.comm_step));
    eprintln!(
        "hybrid: max |e| after one orbit {after_one_orbit:.2} m (started on the reference: {steady:.2} m)"
    );
    assert!(
        after_one_orbit < 1.05 * steady,
        "hybrid: max |e| after one orbit {after_one_orbit} m, started on the reference {steady} m"
    );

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

/// The impulse schedule t_k = first_impulse + k T/N before the horizon, from the scenario alone:
/// T = 2π sqrt(a³/μ) with the controller's chief_a and μ (the scenario's, else the FMUs'
/// documented default 3.986e14 m³/s²).
fn impulse_schedule(sc: &Scenario) -> Vec<f64> {
    let ctrl = sc.controller.as_ref().expect("closed loop");
    let get = |k: &str| ctrl.get(k).map(Value::as_f64);
    let a = get("chief_a").expect("chief_a");
    let mu = get("mu").or_else(|| sc.plant.get("mu").map(Value::as_f64)).unwrap_or(3.986e14);
    let period = std::f64::consts::TAU * (a * a * a / mu).sqrt();
    let n = get("impulses_per_orbit").expect("impulses_per_orbit");
    let first = get("first_impulse").unwrap_or(0.0);
    let end = (get("horizon_orbits").unwrap_or(sc.orbits) * period).min(sc.orbits * period);
    (0..).map(|k| first + k as f64 * period / n).take_while(|&t| t < end - 1e-6).collect()
}

/// Largest |ρ_H difference| over the communication points the two runs share (times within
/// 1e-9 s), with the number of shared points.
fn position_difference(a: &Traced, b: &Traced) -> (f64, usize) {
    let (mut i, mut j, mut common, mut max) = (0, 0, 0, 0.0_f64);
    while i < a.samples.len() && j < b.samples.len() {
        let (ta, tb) = (a.samples[i].t, b.samples[j].t);
        if (ta - tb).abs() < 1e-9 {
            let d = (0..3).map(|k| (a.hill[i][k] - b.hill[j][k]).powi(2)).sum::<f64>().sqrt();
            max = max.max(d);
            common += 1;
            i += 1;
            j += 1;
        } else if ta < tb {
            i += 1;
        } else {
            j += 1;
        }
    }
    (max, common)
}

/// FMI 3.0 with event mode and early return, communication step 60 s, the 10 orbits of
/// Sec. 4.2: every impulse is applied (the plant's impulses_applied increments) at its scheduled
/// time first_impulse + k T/N to 1e-9 s, and the relative position agrees with the FMI 2.0 loop
/// run with 60 s steps cut at next_impulse_time to 1e-6 m at every common communication point.
#[test]
fn fmi3_event_mode_hits_the_impulse_schedule_and_matches_fmi2() {
    let sc = scenario("paper2_sec42_hybrid4_elliptic");
    assert_eq!(sc.orbits, 10.0);
    let schedule = impulse_schedule(&sc);
    assert_eq!(schedule.len(), 40);
    let ev = run_via(Interface::Fmi3EventMode, &sc, 60.0);
    let fmi2 = run_via(Interface::Fmi2, &sc, 60.0);

    assert_eq!(ev.impulse_times.len(), schedule.len(), "impulses applied at {:?}", ev.impulse_times);
    let dt = |times: &[f64]| times.iter().zip(&schedule).map(|(t, s)| (t - s).abs()).fold(0.0, f64::max);
    let (dt3, dt2) = (dt(&ev.impulse_times), dt(&fmi2.impulse_times));
    eprintln!(
        "FMI 3 event mode: {} steps, {} early returns, {} event iterations; max |t_impulse - t_k| {dt3:.3e} s \
         (FMI 2, cut steps: {dt2:.3e} s over {} impulses)",
        ev.steps,
        ev.early_returns,
        ev.event_iterations,
        fmi2.impulse_times.len()
    );
    assert!(dt3 <= 1e-9, "impulse times off the schedule by up to {dt3} s: {:?}", ev.impulse_times);
    assert_eq!(ev.impulses.len(), 40);
    assert!(ev.early_returns > 0, "no step returned early");

    let (dp, common) = position_difference(&ev, &fmi2);
    eprintln!(
        "FMI 3 event mode vs FMI 2: max |Δρ_H| {dp:.3e} m over {common} common points \
         ({} and {} points)",
        ev.samples.len(),
        fmi2.samples.len()
    );
    assert!(
        100 * common >= 99 * fmi2.samples.len(),
        "only {common} of {} points in common",
        fmi2.samples.len()
    );
    assert!(dp <= 1e-6, "max position difference {dp} m");
}

/// FMI 3.0 without event mode runs the FMI 2.0 protocol and gives the FMI 2.0 run bit for bit:
/// every sample (time, error, charge, |f_ct|, Hill state), the impulses and their times, the cost.
#[test]
fn fmi3_without_event_mode_equals_fmi2_bit_for_bit() {
    let base = scenario("paper2_sec42_hybrid4_elliptic");
    for (orbits, h) in [(10.0, 60.0), (1.0, 7.0)] {
        let mut sc = base.clone();
        sc.orbits = orbits;
        let (a, b) = (run_via(Interface::Fmi2, &sc, h), run_via(Interface::Fmi3StepMode, &sc, h));
        let bits = |r: &Traced, k: usize| -> Vec<u64> {
            let s = &r.samples[k];
            [s.t, s.q_m, s.f_ct]
                .iter()
                .chain(s.e.iter())
                .chain(r.hill[k].iter())
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(a.samples.len(), b.samples.len(), "{orbits} orbits, h = {h} s");
        for k in 0..a.samples.len() {
            assert_eq!(bits(&a, k), bits(&b, k), "sample {k} (t = {} s), h = {h} s", a.samples[k].t);
        }
        assert_eq!(a.impulses, b.impulses);
        assert_eq!(a.impulse_times, b.impulse_times);
        assert_eq!(a.steps, b.steps);
        let cost = |r: &Traced| r.metrics.expect("closed loop").cost.to_bits();
        assert_eq!(cost(&a), cost(&b));
        assert_eq!((b.early_returns, b.event_iterations), (0, 0));
        eprintln!(
            "{orbits} orbits at {h} s: {} samples and {} impulses identical",
            a.samples.len(),
            a.impulses.len()
        );
    }
}

//! Runs of any length: a 100-orbit closed loop (paper 2 Sec. 4.2, 4 impulses per orbit) with a
//! receding horizon of 10-orbit windows keeps the tracking error of the first window, while the
//! fixed 10-orbit horizon (P = S after t_f, no impulses) does not; the process memory stays flat.
//! Alone in its binary, so the resident set is this test's.

use lorentz_formation::fmi::log::Logger;
use lorentz_formation::fmi::model::Model;
use lorentz_formation::models::controller::ControllerModel;
use lorentz_formation::models::plant::PlantModel;
use std::cell::RefCell;

fn set<M: Model>(m: &mut M, name: &str, v: f64) {
    assert!(M::variable(name).unwrap_or_else(|| panic!("{name}")).set_value(m, v), "{name} is not settable");
}

fn get<M: Model>(m: &M, name: &str) -> f64 {
    M::variable(name).unwrap_or_else(|| panic!("{name}")).value(m)
}

/// Collects the log.
#[derive(Default)]
struct Log(RefCell<Vec<String>>);

impl Logger for Log {
    fn event(&self, msg: &str) {
        self.0.borrow_mut().push(msg.to_string());
    }
    fn warning(&self, msg: &str) {
        self.0.borrow_mut().push(format!("WARNING {msg}"));
    }
}

/// Resident set size of this process [bytes].
fn rss() -> f64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap();
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).unwrap();
    line.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap() * 1024.0
}

struct Run {
    /// Largest position error |e_pos| in each 10-orbit window [m].
    max_error: Vec<f64>,
    /// Resident set after each window [bytes].
    rss: Vec<f64>,
    log: Vec<String>,
}

/// 100 orbits, communication step T/4000 (every impulse on a communication point), plant RK4 at
/// most 1 s, with `horizon_mode` (stop time not given: the FMU does not know the run's length),
/// the plant's J2 on or off.
fn run(horizon_mode: f64, j2: bool) -> Run {
    let log = Log::default();
    let mut plant = PlantModel::new();
    set(&mut plant, "rk4_step", 1.0);
    set(&mut plant, "enable_J2", j2 as i64 as f64);
    plant.initialize(0.0, None, &log).unwrap();
    let mut c = ControllerModel::new();
    set(&mut c, "horizon_mode", horizon_mode);
    // The design knows the plant's gravity (its windows follow the J2 drift the plant has).
    set(&mut c, "J2", if j2 { get(&plant, "J2") } else { 0.0 });
    c.initialize(0.0, None, &log).unwrap();
    let period = 2.0 * std::f64::consts::PI * (get(&c, "chief_a").powi(3) / get(&c, "mu")).sqrt();
    let h = period / 4000.0;
    let names = |b: &[&str]| -> Vec<String> {
        b.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
    };
    let inputs = names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
    let dv = names(&["dv"]);
    let (mut max_error, mut rss_after) = (vec![0.0f64; 10], vec![]);
    plant.update_outputs();
    for k in 0..400_000usize {
        let t = k as f64 * h;
        for n in &inputs {
            set(&mut c, n, get(&plant, n));
        }
        c.update_outputs();
        let e = (0..3).map(|i| get(&c, ["e_pos_x", "e_pos_y", "e_pos_z"][i]).powi(2)).sum::<f64>().sqrt();
        let w = k / 40_000;
        max_error[w] = max_error[w].max(e);
        set(&mut plant, "q_m", get(&c, "q_m"));
        for n in &dv {
            set(&mut plant, n, get(&c, n));
        }
        set(&mut plant, "impulse_count", get(&c, "impulse_count"));
        c.do_step(t, h, &log).unwrap();
        plant.do_step(t, h, &log).unwrap();
        plant.update_outputs();
        if (k + 1) % 40_000 == 0 {
            rss_after.push(rss());
        }
    }
    Run { max_error, rss: rss_after, log: log.0.into_inner() }
}

#[test]
fn a_receding_horizon_keeps_the_first_windows_error_bound_in_flat_memory() {
    // Without J2 the chief's orbit repeats, and the field's geometry with it every day: each
    // window faces what the first did, so the first window's error is the bound.
    let receding = run(0.0, false);
    let fixed = run(1.0, false);
    let mb = |v: &[f64]| v.iter().map(|x| format!("{:.1}", x / 1e6)).collect::<Vec<_>>().join(" ");
    eprintln!("no J2, receding: max |e_pos| per window [m]: {:?}", receding.max_error);
    eprintln!("no J2, fixed:    max |e_pos| per window [m]: {:?}", fixed.max_error);
    eprintln!("receding: RSS after each window [MB]: {}", mb(&receding.rss));
    let bound = receding.max_error[0];
    // The same design on the first window: the two runs agree there.
    assert_eq!(receding.max_error[0], fixed.max_error[0]);
    for (w, e) in receding.max_error.iter().enumerate().skip(1) {
        assert!(*e <= bound, "window {w}: {e} m over the first window's {bound} m");
    }
    // Without the receding horizon the error leaves the bound: the test can fail.
    assert!(fixed.max_error[9] > 100.0 * bound, "fixed horizon: {:?}", fixed.max_error);
    // One window is designed at a time: the resident set after window 2 does not grow.
    let growth = receding.rss[9] - receding.rss[1];
    assert!(growth < 2e6, "RSS grew by {:.2} MB over 8 windows: {}", growth / 1e6, mb(&receding.rss));
    assert!(receding.log.iter().any(|m| m.contains("horizon: receding")), "{:?}", &receding.log[..3]);
    let windows: Vec<&String> =
        receding.log.iter().filter(|m| m.contains("receding horizon: window")).collect();
    // Windows 1..=10: the last point of the run, t = 100 T, starts window 10.
    assert_eq!(windows.len(), 10, "{windows:?}");
    assert!(fixed.log.iter().any(|m| m.contains("WARNING") && m.contains("past the fixed horizon")));
}

/// With J2 the apsidal line turns about 5 degrees per window against the field, so later windows
/// face other geometry than the first: the receding horizon keeps the error at the first window's
/// scale, the fixed one loses the formation.
#[test]
fn with_j2_the_receding_horizon_keeps_the_formation_the_fixed_one_loses() {
    let receding = run(0.0, true);
    let fixed = run(1.0, true);
    eprintln!("J2, receding: max |e_pos| per window [m]: {:?}", receding.max_error);
    eprintln!("J2, fixed:    max |e_pos| per window [m]: {:?}", fixed.max_error);
    let worst = receding.max_error.iter().copied().fold(0.0, f64::max);
    eprintln!("J2: worst receding window / first window = {:.2}", worst / receding.max_error[0]);
    assert!(fixed.max_error[9] > 100.0 * worst, "{:?} vs {:?}", fixed.max_error, receding.max_error);
}

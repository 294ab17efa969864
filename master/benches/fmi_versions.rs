//! FMI 2.0 against FMI 3.0 (a benchmark, not a test): the paper 2 Sec. 4.2 closed loop
//! (4-impulse hybrid, elliptic reference, 10 orbits) through the built FMUs with the Rust master
//! (lorentz_master::cosim), wall time per interface and communication step, side by side, with ratios
//! against FMI 2.0 at 0.1 s. The 60 s runs are the step protocol cut at next_impulse_time (FMI 2,
//! FMI 3 without event mode) and FMI 3 with event mode and early return at the impulse times.
//!
//! `cargo bench --bench fmi_versions [-- --repeat N]` (best of N, default 1).

use lorentz_master::cosim::{self, Interface};
use lorentz_master::scenario::Scenario;
use std::time::Instant;

fn main() {
    lorentz_master::log_to_stderr();
    let mut repeat = 1;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        if a == "--repeat" {
            repeat = args.next().and_then(|n| n.parse().ok()).expect("--repeat N");
        }
    }
    let root = lorentz_master::checkout::root();
    let out = lorentz_master::checkout::package_fmus(env!("CARGO"), "bench-fmus-fmi-versions").expect("FMUs");
    let sc =
        Scenario::load(&root.join("scenarios").join("paper2_sec42_hybrid4_elliptic.toml")).expect("scenario");

    let cases = [
        ("FMI 2.0", Interface::Fmi2, 0.1),
        ("FMI 3.0 step mode", Interface::Fmi3StepMode, 0.1),
        ("FMI 3.0 event mode", Interface::Fmi3EventMode, 0.1),
        ("FMI 2.0, cut at impulses", Interface::Fmi2, 60.0),
        ("FMI 3.0 step mode, cut", Interface::Fmi3StepMode, 60.0),
        ("FMI 3.0 event mode, early return", Interface::Fmi3EventMode, 60.0),
    ];
    println!("{} orbits of {} through the FMUs, Rust master, best of {repeat}", sc.orbits, sc.name);
    println!(
        "{:<34} {:>6} {:>8} {:>6} {:>10} {:>8} {:>12}",
        "interface", "h [s]", "steps", "early", "wall [s]", "ratio", "RMS pos [m]"
    );
    let mut reference = None;
    for (label, interface, h) in cases {
        let dir = out.join(if interface == Interface::Fmi2 { "fmi2" } else { "fmi3" });
        let mut best = f64::INFINITY;
        let mut last = None;
        for _ in 0..repeat {
            let started = Instant::now();
            let r = cosim::run_with(interface, &sc, &dir, h, &mut |_| Ok(()), |_| {})
                .unwrap_or_else(|e| panic!("{label}, h = {h} s: {e}"));
            best = best.min(started.elapsed().as_secs_f64());
            last = Some(r);
        }
        let r = last.expect("at least one run");
        let base = *reference.get_or_insert(best);
        let rms = r.metrics.map_or(f64::NAN, |m| m.rms_position);
        println!(
            "{label:<34} {h:>6} {:>8} {:>6} {best:>10.3} {:>8.3} {rms:>12.4}",
            r.steps,
            r.early_returns,
            best / base
        );
    }
}

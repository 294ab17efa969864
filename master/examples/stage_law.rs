//! Zero-order hold against the law evaluated inside the RK4 stages, on the core (no FMU).
//!
//! The FMU co-simulation holds the specific charge over each communication step (ZOH): the
//! controller evaluates eq. 20a at the communication points only. Paper 2 does not say whether
//! its simulation did the same or evaluated the law at every integrator stage. This example
//! closes the loop on the Rust core (`plant::Plant`, `control::design::Plan` /
//! `ControlLaw::command`) both ways, with the paper 2 Sec. 4.2 defaults of `ControllerParams` and
//! `PlantParams` (DGRF 1975 dipole, Greenwich angle 0, J2 and Lorentz on, RK4 at h):
//!
//! - `zoh`: q̂ from the communication point, held over the RK4 step (what the FMUs do);
//! - `stage`: q̂ = eq. 20a from the measured state at each of the four RK4 stages.
//!
//! Steps are h (default 0.1 s), cut at the impulse times as the FMU master cuts them; impulses
//! (eq. 20b) are applied at the points in both modes. Prints the metrics as JSON (the same
//! definitions as the FMU runs', J with ½ on the impulse terms) and `half_impulse_terms`,
//! ½ Σ_k (e_kᵀ Q_ds e_k + ν_kᵀ R_ds ν_k), the part of J that eq. 18 as printed doubles.
//!
//! `cargo run --release --example stage_law -- --mode stage --reference 1 --eq16-reading 2 --impulses-per-orbit 4`

use lorentz_formation::astro::hill_frame::HillFrame;
use lorentz_formation::control::cost::HybridCost;
use lorentz_formation::control::design::{HorizonMode, Plan};
use lorentz_formation::control::law::{ControlLaw, Measurement};
use lorentz_formation::models::controller::ControllerParams;
use lorentz_formation::models::plant::PlantParams;
use lorentz_formation::plant::dynamics::{Forces, State, split};
use lorentz_master::metrics::{self, Sample};

struct Args {
    stage: bool,
    reference: i64,
    eq16_reading: i64,
    impulses_per_orbit: i64,
    alpha0: f64,
    h: f64,
    orbits: f64,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        stage: false,
        reference: 1,
        eq16_reading: 2,
        impulses_per_orbit: 4,
        alpha0: std::f64::consts::FRAC_PI_2,
        h: 0.1,
        orbits: 10.0,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        let v = it.next().ok_or_else(|| format!("{k} needs a value"))?;
        let bad = |e: &dyn std::fmt::Display| format!("{k} {v}: {e}");
        match k.as_str() {
            "--mode" => {
                a.stage = match v.as_str() {
                    "zoh" => false,
                    "stage" => true,
                    _ => return Err(format!("--mode {v}: zoh or stage")),
                }
            }
            "--reference" => a.reference = v.parse().map_err(|e| bad(&e))?,
            "--eq16-reading" => a.eq16_reading = v.parse().map_err(|e| bad(&e))?,
            "--impulses-per-orbit" => a.impulses_per_orbit = v.parse().map_err(|e| bad(&e))?,
            "--alpha0" => a.alpha0 = v.parse().map_err(|e| bad(&e))?,
            "--h" => a.h = v.parse().map_err(|e| bad(&e))?,
            "--orbits" => a.orbits = v.parse().map_err(|e| bad(&e))?,
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    Ok(a)
}

/// What the plant's outputs would give the controller at state x.
fn measure(forces: &Forces, x: &State) -> Measurement {
    let (r_c, v_c, rho_g, rho_dot_g) = split(x);
    let (rho, rho_dot) = HillFrame::new(&r_c, &v_c, &forces.perturbation(&r_c)).to_hill(&rho_g, &rho_dot_g);
    Measurement { rho, rho_dot, r_c, v_c, r_d: r_c + rho_g, v_d: v_c + rho_dot_g }
}

fn run(a: &Args) -> Result<(metrics::Metrics, f64), String> {
    let mut cp = ControllerParams {
        reference: a.reference,
        impulses_per_orbit: a.impulses_per_orbit,
        alpha0: a.alpha0,
        horizon_orbits: a.orbits,
        ..Default::default()
    };
    if a.reference == 1 {
        cp.eq16_reading = a.eq16_reading;
    }
    let config = cp.config()?;
    let plan = Plan::new(config, HorizonMode::Fixed, 0.0).map_err(|e| e.to_string())?;
    let law: &dyn ControlLaw = plan.law();
    let schedule = *plan.schedule();
    let period = config.period();
    let stop = a.orbits * period;

    // The deputy on the controller's reference at t = 0, as the FMU master places it.
    let mut pp = PlantParams::default();
    let chief_only = pp.build(0.0)?;
    let m0 = measure(&chief_only.forces, &chief_only.x);
    let c0 = law.command(0.0, &m0, None);
    pp.rho0 = c0.rho_ref;
    pp.rho_dot0 = c0.rho_dot_ref;
    let mut plant = pp.build(0.0)?;
    let forces = plant.forces;

    let mut samples = Vec::new();
    let mut impulses = Vec::new();
    let mut cost = HybridCost::default();
    let mut fired = 0usize;
    let mut half_impulse_terms = 0.0;
    let mut t = 0.0f64;
    let eps = 1e-9;
    loop {
        let due = schedule.due(fired, t);
        let c = law.command(t, &measure(&forces, &plant.x), due);
        let (r_d, v_d) = plant.deputy();
        let at_end = t >= stop - eps;
        cost.close_point(&c, due.is_some() && !at_end);
        samples.push(Sample {
            t,
            e: c.e_minus,
            q_m: c.q_m,
            f_ct: forces.lorentz(t, c.q_m, &r_d, &v_d).norm(),
        });
        if at_end {
            let m = metrics::compute(&samples, &impulses, cost.total(&c, law.terminal_cost(&c)), period);
            return Ok((m, half_impulse_terms));
        }
        if due.is_some() {
            plant.apply_impulse(&c.dv);
            impulses.push(c.dv);
            half_impulse_terms += 0.5 * c.impulse_cost;
            fired += 1;
        }
        let next_impulse = schedule.time(fired).unwrap_or(f64::INFINITY);
        let h = (a.h).min(stop - t).min(next_impulse - t);
        cost.book_step(&c, h);
        let x = plant.x;
        plant.x = if a.stage {
            // Eq. 20a at each stage from the stage's state (no impulse inside a step).
            let f = |ts: f64, xs: &State| {
                let q = law.command(ts, &measure(&forces, xs), None).q_m;
                forces.derivative(ts, q, xs)
            };
            let k1 = f(t, &x);
            let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)));
            let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)));
            let k4 = f(t + h, &(x + k3 * h));
            x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
        } else {
            lorentz_formation::plant::integrator::rk4_step(&forces, c.q_m, t, &x, h)
        };
        if plant.x.iter().any(|v| !v.is_finite()) {
            return Err(format!("state became non-finite at t = {t} s"));
        }
        // The next point: land exactly on an impulse time or the horizon.
        let t_next = t + h;
        t = if (t_next - next_impulse).abs() < 1e-6 {
            next_impulse
        } else if (t_next - stop).abs() < 1e-6 {
            stop
        } else {
            t_next
        };
        plant.t = t;
    }
}

fn main() {
    let a = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("stage_law: {e}");
            std::process::exit(2);
        }
    };
    match run(&a) {
        Ok((m, half)) => {
            let out = serde_json::json!({ "metrics": m, "half_impulse_terms": half });
            println!("{}", serde_json::to_string_pretty(&out).expect("metrics serialize"))
        }
        Err(e) => {
            eprintln!("stage_law: {e}");
            std::process::exit(1);
        }
    }
}

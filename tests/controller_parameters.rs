//! One home per parameter: every parameter of the controller FMU changes what it commands, in a
//! design where it applies (a parameter written to a field no design reads, as `mu` once was,
//! fails here: it leaves every bit of the run unchanged), and a parameter that does not apply is
//! refused, naming it.

use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{Causality, Kind, Model};
use lorentz_formation::models::controller::ControllerModel;
use lorentz_formation::models::plant::PlantModel;

fn set<M: Model>(m: &mut M, name: &str, v: f64) {
    assert!(M::variable(name).unwrap_or_else(|| panic!("{name}")).set_value(m, v), "{name} is not settable");
}

fn get<M: Model>(m: &M, name: &str) -> f64 {
    M::variable(name).unwrap_or_else(|| panic!("{name}")).value(m)
}

/// The designs a parameter may apply to: short horizons and coarse Riccati steps keep it fast.
const BASES: &[(&str, &[(&str, f64)])] = &[
    ("Cartesian, elliptic", &[SHORT[0], SHORT[1], SHORT[2]]),
    ("Cartesian, circular", &[SHORT[0], SHORT[1], SHORT[2], ("reference", 0.0)]),
    ("Cartesian, Gramian weights", &[SHORT[0], SHORT[1], SHORT[2], ("gramian_weights", 1.0)]),
    ("mean elements, hybrid", &[SHORT[0], SHORT[1], SHORT[2], ("formulation", 1.0)]),
    (
        "mean elements, hybrid, Radau",
        &[SHORT[0], SHORT[1], SHORT[2], ("formulation", 1.0), ("riccati_method", 1.0)],
    ),
    ("mean elements, asymptotic", &[("formulation", 1.0), ("impulses_per_orbit", 0.0)]),
    (
        "Cartesian, IGRF-14 design dipole",
        &[SHORT[0], SHORT[1], SHORT[2], ("field_from_igrf", 1.0), ("start_epoch_jd", 2_461_041.5)],
    ),
];
/// A 0.25-orbit horizon (the runs go past it) on a coarse Riccati grid.
const SHORT: [(&str, f64); 3] =
    [("horizon_orbits", 0.25), ("riccati_step", 5.0), ("riccati_store_every", 2.0)];
/// Inclined, so that both formulations accept the chief.
const COMMON: &[(&str, f64)] = &[("chief_i", 0.5)];

/// What the controller commands at a few points of a 2000 s run (past the 0.25-orbit horizon)
/// from the plant's measured states, or the initialization error.
fn signature(params: &[(&str, f64)]) -> Result<Vec<f64>, String> {
    let mut plant = PlantModel::new();
    set(&mut plant, "chief_i", 0.5);
    plant.initialize(0.0, None, &NoLog).map_err(|e| format!("plant: {e:?}"))?;
    let mut c = ControllerModel::new();
    for (name, v) in COMMON.iter().chain(params) {
        set(&mut c, name, *v);
    }
    c.initialize(0.0, None, &NoLog).map_err(|e| format!("{e:?}"))?;
    let inputs: Vec<String> = ["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]
        .iter()
        .flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}")))
        .collect();
    let outputs = ["q_m", "dv_x", "dv_y", "dv_z", "next_impulse_time", "J", "rho_ref_x", "rho_ref_y", "x_a"];
    let mut sig = vec![];
    let (mut t, h) = (0.0, 100.0);
    plant.update_outputs();
    for _ in 0..20 {
        for n in &inputs {
            set(&mut c, n, get(&plant, n));
        }
        c.update_outputs();
        sig.extend(outputs.iter().map(|n| get(&c, n)));
        c.do_step(t, h, &NoLog).map_err(|e| format!("{e:?}"))?;
        plant.do_step(t, h, &NoLog).map_err(|e| format!("plant: {e:?}"))?;
        plant.update_outputs();
        t += h;
    }
    Ok(sig)
}

/// A changed value within the variable's range (and the design's domain).
fn changed(name: &str, v: f64, kind: &Kind<ControllerModel>) -> f64 {
    match kind {
        Kind::Boolean { .. } => 1.0 - v,
        Kind::Integer { max, .. } => {
            if max.is_some_and(|m| v as i64 >= m) {
                v - 1.0
            } else {
                v + 1.0
            }
        }
        Kind::Real { .. } if v == 0.0 => {
            if name == "dz_a" {
                10.0
            } else if name.ends_with("_orbits") {
                2.0
            } else {
                1e-3
            }
        }
        // Small, so the chief's perigee stays above R_e; the Riccati grid takes whole steps.
        Kind::Real { .. } if name == "riccati_step" => v * 0.7,
        Kind::Real { .. } => v * 1.0001,
    }
}

/// In every design that accepts a changed parameter, the command changes: none is silently
/// ignored (the old `mu`, which formulation 1 ignored, fails this).
#[test]
fn every_parameter_changes_the_command_where_it_applies() {
    let defaults = ControllerModel::new();
    let (mut report, mut ignored, mut unused) = (vec![], vec![], vec![]);
    let base_signatures: Vec<Vec<f64>> =
        BASES.iter().map(|(what, p)| signature(p).unwrap_or_else(|e| panic!("{what}: {e}"))).collect();
    for var in ControllerModel::variables().iter().filter(|v| v.causality == Causality::Parameter) {
        let v0 = get(&defaults, &var.name);
        let mut applies = 0;
        for ((what, base), sig0) in BASES.iter().zip(&base_signatures) {
            let mut params = base.to_vec();
            let current = params.iter().chain(COMMON).find(|p| p.0 == var.name).map_or(v0, |p| p.1);
            let v1 = changed(&var.name, current, &var.kind);
            params.retain(|p| p.0 != var.name);
            params.push((var.name.as_str(), v1));
            // field_from_igrf needs an epoch, and an epoch alone does not apply: the smallest
            // change that turns the IGRF-14 design on sets both.
            if var.name == "field_from_igrf" && v1 == 1.0 {
                params.push(("start_epoch_jd", 2_461_041.5));
            }
            let sig1 = match signature(&params) {
                Ok(s) => s,
                Err(e) if e.contains("does not apply") => continue,
                // SI scaling makes the hybrid design stiff: RK4 at 5 s diverges, refused with the
                // remedy named (the Radau base takes it).
                Err(e)
                    if var.name == "me_scaling"
                        && e.contains("not finite")
                        && e.contains("riccati_method") =>
                {
                    continue;
                }
                Err(e) => panic!("{} = {v1} in {what}: refused although it applies: {e}", var.name),
            };
            applies += 1;
            let diff = sig0
                .iter()
                .zip(&sig1)
                .map(|(a, b)| (a - b).abs() / a.abs().max(b.abs()).max(1e-300))
                .fold(0.0, f64::max);
            // The runs are deterministic: a parameter no design reads leaves every bit unchanged.
            // R_e enters the Cartesian law, and chief_e the circular one (its model takes e = 0,
            // Sec. 4.2), through the perigee check only (tested below).
            let check_only = (var.name == "R_e" && what.starts_with("Cartesian"))
                || (var.name == "chief_e" && *what == "Cartesian, circular");
            if diff > 0.0 {
                report.push(format!("{} -> {v1}: {what}, max rel. change {diff:.1e}", var.name));
            } else if !check_only {
                ignored.push(format!("{} in {what}", var.name));
            }
        }
        if applies == 0 {
            unused.push(var.name.clone());
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(ignored.is_empty(), "parameters accepted but ignored: {ignored:?}");
    assert!(unused.is_empty(), "parameters no design accepts: {unused:?}");
}

/// R_e and chief_e bound the chief's perigee in the Cartesian laws too.
#[test]
fn r_e_and_chief_e_set_the_controllers_perigee_check() {
    // Default chief: perigee 7092 km × 0.9 = 6382.8 km.
    for reference in [0.0, 1.0] {
        let base = [SHORT[0], SHORT[1], SHORT[2], ("reference", reference)];
        let e = signature(&[&base[..], &[("R_e", 6.39e6)]].concat()).expect_err("perigee below R_e");
        assert!(e.contains("chief_a") && e.contains("R_e = 6390000"), "{e}");
        signature(&[&base[..], &[("R_e", 6.38e6)]].concat()).expect("perigee above R_e");
        let e = signature(&[&base[..], &[("chief_e", 0.11)]].concat()).expect_err("perigee below R_e");
        assert!(e.contains("chief_e") && e.contains("R_e = 6378000"), "{e}");
    }
}

#[test]
fn a_parameter_the_design_does_not_use_is_refused_by_name() {
    for (params, needle) in [
        (&[("me_Q", 1.0)][..], "me_Q"),
        (&[("impulses_per_orbit", 0.0), ("R_ds", 1.0)][..], "R_ds"),
        (&[("formulation", 1.0), ("R_ct", 1.0)][..], "R_ct"),
        (&[("reference", 0.0), ("eq16_reading", 2.0)][..], "eq16_reading"),
        (&[("gramian_Q_ct", 1.0)][..], "gramian_Q_ct"),
        (&[("formulation", 1.0), ("impulses_per_orbit", 0.0), ("riccati_step", 2.0)][..], "riccati_step"),
    ] {
        let e = signature(params).expect_err(needle);
        assert!(e.contains(needle) && e.contains("does not apply"), "{params:?}: {e}");
    }
}

//! Physics of the core against independent facts: conservation laws, analytic J2 rates, the
//! dipole's known values, the HCW solution, and a second integrator.

use lorentz_formation::astro::constants::{GravityParams, J2_EARTH, MU_EARTH, R_EARTH};
use lorentz_formation::astro::hill_frame::HillFrame;
use lorentz_formation::astro::kepler::{self, Elements};
use lorentz_formation::astro::lorentz;
use lorentz_formation::astro::magnetic_field::DipoleParams;
use lorentz_formation::control::reference;
use lorentz_formation::plant::dynamics::Forces;
use lorentz_formation::plant::integrator::Integrator;
use lorentz_formation::plant::{Plant, PlantInputs};
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::PI;

fn forces(j2: bool, lorentz: bool) -> Forces {
    Forces {
        gravity: GravityParams::default(),
        field: DipoleParams::default().into(),
        j2,
        lorentz,
        reuse_midpoint_field: false,
    }
}

fn elements(a: f64, e: f64, i: f64) -> Elements {
    Elements { a, e, i, raan: 0.3, argp: 1.1, nu: 0.0 }
}

/// Runs the plant with constant inputs on a uniform communication grid, calling `each` after
/// every step.
fn run(plant: &mut Plant, inputs: &PlantInputs, h: f64, steps: usize, mut each: impl FnMut(&Plant)) {
    for _ in 0..steps {
        plant.step(inputs, h).unwrap();
        each(plant);
    }
}

fn energy_and_momentum(r: &Vector3<f64>, v: &Vector3<f64>) -> (f64, Vector3<f64>) {
    (0.5 * v.norm_squared() - MU_EARTH / r.norm(), r.cross(v))
}

#[test]
fn two_body_conserves_energy_and_angular_momentum_over_ten_orbits() {
    let el = elements(7.092e6, 0.1, 0.5);
    let rho = Vector3::new(300.0, -800.0, 500.0);
    let mut p = Plant::new(
        forces(false, false),
        Integrator::Rk4 { step: 0.1 },
        0.0,
        &el,
        &rho,
        &Vector3::new(0.1, 0.2, -0.3),
    );
    let t_orbit = kepler::period(MU_EARTH, el.a);
    let (rc, vc) = p.chief();
    let (rd, vd) = p.deputy();
    let (ec0, hc0) = energy_and_momentum(&rc, &vc);
    let (ed0, hd0) = energy_and_momentum(&rd, &vd);
    let steps = (10.0 * t_orbit / 0.1).round() as usize;
    let mut worst = 0.0f64;
    run(&mut p, &PlantInputs::default(), 0.1, steps, |p| {
        if p.impulses_applied == 0 && ((p.t / 0.1).round() as usize).is_multiple_of(1000) {
            let (rc, vc) = p.chief();
            let (rd, vd) = p.deputy();
            let (ec, hc) = energy_and_momentum(&rc, &vc);
            let (ed, hd) = energy_and_momentum(&rd, &vd);
            worst = worst
                .max(((ec - ec0) / ec0).abs())
                .max(((ed - ed0) / ed0).abs())
                .max((hc - hc0).norm() / hc0.norm())
                .max((hd - hd0).norm() / hd0.norm());
        }
    });
    eprintln!("worst relative drift of energy / angular momentum over 10 orbits: {worst:.2e}");
    assert!(worst < 1e-9, "worst relative drift {worst:e}");
}

/// Least-squares slope of y against x.
fn slope(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// Mean drift of Ω and ω over 10 orbits against the J2 secular rates (paper 1, eq. 2 Ω̇ row and eq. 3).
#[test]
fn j2_node_and_perigee_drift_match_secular_rates() {
    // e well above the J2 short-period amplitude of the eccentricity vector (~1e-3), so that the
    // osculating ω is a meaningful measure of the perigee.
    for (a, e, i_deg) in [(7.092e6, 0.1, 45.0), (7.5e6, 0.1, 98.0), (7.5e6, 0.05, 20.0)] {
        let i = i_deg * PI / 180.0;
        let el = elements(a, e, i);
        let mut p = Plant::new(
            forces(true, false),
            Integrator::Rk4 { step: 0.1 },
            0.0,
            &el,
            &Vector3::zeros(),
            &Vector3::zeros(),
        );
        let t_orbit = kepler::period(MU_EARTH, a);
        // Orbit averages of the osculating angles remove the short-period terms; the slope of
        // the ten averages is the secular rate.
        let per_orbit = 1000;
        let h = t_orbit / per_orbit as f64;
        let (mut ts, mut raans, mut argps) = (vec![], vec![], vec![]);
        let (mut last_raan, mut last_argp) = (el.raan, el.argp);
        for k in 0..10 {
            let (mut sum_raan, mut sum_argp) = (0.0, 0.0);
            run(&mut p, &PlantInputs::default(), h, per_orbit, |p| {
                let (r, v) = p.chief();
                let osc = kepler::state_to_elements(MU_EARTH, &r, &v);
                last_raan = unwrap_near(osc.raan, last_raan);
                last_argp = unwrap_near(osc.argp, last_argp);
                sum_raan += last_raan;
                sum_argp += last_argp;
            });
            ts.push((k as f64 + 0.5) * t_orbit);
            raans.push(sum_raan / per_orbit as f64);
            argps.push(sum_argp / per_orbit as f64);
        }
        let n = kepler::mean_motion(MU_EARTH, a);
        let k = J2_EARTH * n * (R_EARTH / (a * (1.0 - e * e))).powi(2);
        let raan_rate = -1.5 * k * i.cos();
        let argp_rate = 0.75 * k * (5.0 * i.cos().powi(2) - 1.0);
        let (got_raan, got_argp) = (slope(&ts, &raans), slope(&ts, &argps));
        eprintln!(
            "i = {i_deg} deg: dΩ/dt {:+.3} %, dω/dt {:+.3} % from the secular rates",
            100.0 * (got_raan / raan_rate - 1.0),
            100.0 * (got_argp / argp_rate - 1.0)
        );
        assert!(
            ((got_raan - raan_rate) / raan_rate).abs() < 0.02,
            "i={i_deg}: dΩ/dt {got_raan:e} vs {raan_rate:e}"
        );
        assert!(
            ((got_argp - argp_rate) / argp_rate).abs() < 0.02,
            "i={i_deg}: dω/dt {got_argp:e} vs {argp_rate:e}"
        );
    }
}

fn unwrap_near(x: f64, reference: f64) -> f64 {
    x - 2.0 * PI * ((x - reference) / (2.0 * PI)).round()
}

#[test]
fn dipole_strength_at_equator_and_pole_and_inverse_cube_falloff() {
    let f = DipoleParams::default();
    let m = f.axis_eci(0.0);
    // A direction on the magnetic equator: perpendicular to m̂.
    let eq = m.cross(&Vector3::z()).normalize();
    let b_eq = f.field(0.0, &(eq * f.r_ref)).norm();
    let b_pole = f.field(0.0, &(m * f.r_ref)).norm();
    assert!((b_eq - f.b0).abs() < 1e-12 * f.b0, "{b_eq} vs {}", f.b0);
    assert!((b_pole - 2.0 * f.b0).abs() < 1e-12 * f.b0);
    // The equatorial field is antiparallel to m̂ (northward, since m̂ points south).
    assert!((f.field(0.0, &(eq * f.r_ref)).normalize() + m).norm() < 1e-12);
    assert!(m.z < 0.0, "dipole axis must point into the southern hemisphere");
    let r = Vector3::new(4.0e6, -2.5e6, 3.1e6);
    for k in [1.5, 2.0, 3.7] {
        let ratio = f.field(0.0, &r).norm() / f.field(0.0, &(r * k)).norm();
        assert!((ratio - k * k * k).abs() < 1e-10 * ratio);
    }
}

#[test]
fn field_corotates_with_the_earth() {
    let f = DipoleParams::default();
    let r = Vector3::new(6.9e6, 0.4e6, -1.2e6);
    for t in [10.0, 3600.0, 43_082.0] {
        let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), f.omega_e * t);
        let b_t = f.field(t, &(rot * r));
        let b_0 = rot * f.field(0.0, &r);
        assert!((b_t - b_0).norm() < 1e-12 * b_0.norm(), "t={t}");
    }
    // Over one sidereal day the field at a fixed inertial point returns to itself.
    let day = 2.0 * PI / f.omega_e;
    assert!((f.field(day, &r) - f.field(0.0, &r)).norm() < 1e-12 * f.field(0.0, &r).norm());
}

#[test]
fn lorentz_acceleration_is_orthogonal_and_linear_in_charge() {
    let f = DipoleParams::default();
    let r = Vector3::new(6.5e6, 2.0e6, 1.0e6);
    let v = Vector3::new(-2.0e3, 6.5e3, 2.5e3);
    let b = f.field(100.0, &r);
    let v_rel = lorentz::relative_velocity(&f.omega_vec(), &r, &v);
    assert!((v_rel - (v - Vector3::new(-f.omega_e * r.y, f.omega_e * r.x, 0.0))).norm() < 1e-9);
    let a1 = lorentz::acceleration(1e-3, &v_rel, &b);
    assert!(a1.dot(&b).abs() < 1e-12 * a1.norm() * b.norm());
    assert!(a1.dot(&v_rel).abs() < 1e-12 * a1.norm() * v_rel.norm());
    let a3 = lorentz::acceleration(-3e-3, &v_rel, &b);
    assert!((a3 + 3.0 * a1).norm() < 1e-14 * a3.norm());
    // Magnitude check: |q̂ v_rel × b| = q̂ |v_rel| |b| sin(angle).
    let sin = (1.0 - (v_rel.normalize().dot(&b.normalize())).powi(2)).sqrt();
    assert!((a1.norm() - 1e-3 * v_rel.norm() * b.norm() * sin).abs() < 1e-12 * a1.norm());
}

#[test]
fn hill_round_trip_is_exact_to_a_nanometre() {
    let el = elements(7.092e6, 0.1, 0.9);
    let (r, v) = kepler::elements_to_state(MU_EARTH, &el);
    let g = GravityParams::default();
    let frame = HillFrame::new(&r, &v, &lorentz_formation::astro::gravity::j2_perturbation(&g, &r));
    for (rho, rho_dot) in [
        (Vector3::new(1000.0, -2000.0, 500.0), Vector3::new(0.3, -1.1, 0.7)),
        (Vector3::new(-50_000.0, 3.0, 12_000.0), Vector3::new(-20.0, 4.0, 0.0)),
    ] {
        let (h, hd) = frame.to_hill(&rho, &rho_dot);
        let (back, back_dot) = frame.to_eci(&h, &hd);
        assert!((back - rho).norm() < 1e-9 && (back_dot - rho_dot).norm() < 1e-12);
    }
}

/// A deputy placed on a 1 km PCO of a near-circular chief follows the HCW solution (eq. 12)
/// within 5 m over one orbit, J2 and Lorentz off. Measured: 2.8 m at e = 0 (the nonlinear
/// terms), 3.9 m at e = 1e-4, 13.9 m at e = 1e-3 (the eccentricity HCW neglects, ~1e4·e m).
#[test]
fn pco_follows_hcw_prediction_for_one_orbit() {
    let el = Elements { a: 6.892e6, e: 1e-4, i: 0.8, raan: 0.2, argp: 0.0, nu: 0.0 };
    let n = kepler::mean_motion(MU_EARTH, el.a);
    let alpha0 = 0.4;
    let (rho0, rho_dot0) = reference::circular_pco(1000.0, n, 0.0, alpha0);
    let mut p = Plant::new(forces(false, false), Integrator::Rk4 { step: 0.1 }, 0.0, &el, &rho0, &rho_dot0);
    let t_orbit = kepler::period(MU_EARTH, el.a);
    let steps = (t_orbit / 1.0).round() as usize;
    let mut worst = 0.0f64;
    run(&mut p, &PlantInputs::default(), 1.0, steps, |p| {
        let (rho, _) = p.hill_state();
        let (hcw, _) = reference::circular_pco(1000.0, n, p.t, alpha0);
        worst = worst.max((rho - hcw).norm());
    });
    eprintln!("max deviation from the HCW PCO over one orbit: {worst:.2} m");
    assert!(worst < 5.0, "max deviation from HCW {worst} m");
    assert!(worst > 0.5, "deviation {worst} m implausibly small: the nonlinear terms alone give ~3 m");
}

#[test]
fn impulse_is_applied_once_per_counter_change() {
    let el = elements(7.092e6, 0.1, 0.5);
    let mut p = Plant::new(
        forces(true, true),
        Integrator::Rk4 { step: 0.1 },
        0.0,
        &el,
        &Vector3::zeros(),
        &Vector3::zeros(),
    );
    let dv = Vector3::new(0.01, -0.02, 0.005);
    let mut u = PlantInputs { q_m: 0.0, dv_hill: dv, impulse_count: 1 };
    let (_, rd0) = p.hill_state();
    p.step(&u, 1e-9).unwrap();
    // The jump in ρ̇_H equals Δv (eq. 10b), up to the drift over the tiny step.
    let (_, rd1) = p.hill_state();
    assert!((rd1 - rd0 - dv).norm() < 1e-9, "{}", rd1 - rd0 - dv);
    for _ in 0..5 {
        p.step(&u, 1.0).unwrap();
    }
    assert_eq!(p.impulses_applied, 1);
    assert!((p.dv_total - dv.norm()).abs() < 1e-15);
    u.impulse_count = 2;
    p.step(&u, 1.0).unwrap();
    assert_eq!(p.impulses_applied, 2);
}

#[test]
fn communication_step_does_not_change_rk4_result_without_lorentz() {
    let el = elements(7.092e6, 0.1, 0.5);
    let rho = Vector3::new(500.0, 1000.0, -300.0);
    let build =
        || Plant::new(forces(true, false), Integrator::Rk4 { step: 0.1 }, 0.0, &el, &rho, &Vector3::zeros());
    let (mut a, mut b) = (build(), build());
    run(&mut a, &PlantInputs::default(), 0.1, 6000, |_| {});
    run(&mut b, &PlantInputs::default(), 1.0, 600, |_| {});
    assert!((a.x - b.x).norm() < 1e-6, "{}", (a.x - b.x).norm());
    // A step that is not a multiple of the RK4 step still lands on the grid.
    let mut c = build();
    run(&mut c, &PlantInputs::default(), 0.37, 1000, |_| {});
    assert!((c.t - 370.0).abs() < 1e-9);
}

/// RK4 at 0.1 s and adaptive DOP853 agree on a one-orbit run with J2 and Lorentz force.
#[test]
fn rk4_and_dop853_agree() {
    let el = elements(7.092e6, 0.1, 0.5);
    let rho = Vector3::new(500.0, 1000.0, -300.0);
    let u = PlantInputs { q_m: 5e-4, ..Default::default() };
    let t_orbit = kepler::period(MU_EARTH, el.a);
    let mut a =
        Plant::new(forces(true, true), Integrator::Rk4 { step: 0.1 }, 0.0, &el, &rho, &Vector3::zeros());
    let mut b = Plant::new(
        forces(true, true),
        Integrator::Dop853 { rel_tol: 1e-13, abs_tol: 1e-7 },
        0.0,
        &el,
        &rho,
        &Vector3::zeros(),
    );
    let steps = (t_orbit / 10.0).round() as usize;
    run(&mut a, &u, 10.0, steps, |_| {});
    run(&mut b, &u, 10.0, steps, |_| {});
    let (ra, _) = a.hill_state();
    let (rb, _) = b.hill_state();
    eprintln!("RK4 0.1 s vs DOP853: relative positions differ by {:.2e} m", (ra - rb).norm());
    assert!((ra - rb).norm() < 1e-3, "relative positions differ by {} m", (ra - rb).norm());
    assert!(
        (a.chief().0 - b.chief().0).norm() < 1e-2,
        "chief differs by {} m",
        (a.chief().0 - b.chief().0).norm()
    );
}

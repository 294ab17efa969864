//! Plant speed figures (a benchmark, not a test): 10 orbits of paper 2 Sec. 4.2 with J2 and the
//! Lorentz force, RK4 at 0.1 s, and DOP853 at the tolerance that gives 1 mm accuracy in the
//! relative position against the RK4 reference; and one orbit of RK4 at 0.1 s with the IGRF-14
//! field (degree 13, field_model = 1, epoch 2026-01-01T00:00:00 UTC) against the same orbit with
//! the tilted dipole, the ratio measured in the same run. `cargo bench --bench plant`.

use lorentz_formation::astro::kepler;
use lorentz_formation::models::plant::PlantParams;
use lorentz_formation::plant::PlantInputs;
use std::time::Instant;

fn main() {
    let mut p = PlantParams::default();
    let t_orbit = kepler::period(p.gravity.mu, p.chief.a);
    // Ten orbits rounded to whole ten minutes, so the 0.1 s, 60 s and 600 s grids end at the same time.
    let stop = (10.0 * t_orbit / 600.0).round() * 600.0;
    let u = PlantInputs { q_m: 1e-4, ..Default::default() };
    let run = |p: &PlantParams, h: f64| {
        let mut plant = p.build(0.0).unwrap();
        let n = (stop / h).round() as usize;
        let t0 = Instant::now();
        for _ in 0..n {
            plant.step(&u, h).unwrap();
        }
        (t0.elapsed().as_secs_f64(), plant.hill_state().0)
    };
    let (best, rho_ref) = (0..3)
        .map(|_| run(&p, 0.1))
        .fold((f64::INFINITY, Default::default()), |a, b| if b.0 < a.0 { b } else { a });
    println!("RK4 0.1 s, 10 orbits ({:.0} steps, comm step 0.1 s): {best:.3} s (best of 3)", stop / 0.1);
    let (t_big, _) = run(&p, 60.0);
    println!("RK4 0.1 s internal, comm step 60 s: {t_big:.3} s");
    p.integrator = 1;
    for tol in [1e-7, 1e-8, 1e-9, 1e-10, 1e-12] {
        p.rel_tol = tol;
        p.abs_tol = tol * 1e3;
        let (t, rho) = run(&p, 600.0);
        println!(
            "DOP853 rel_tol {tol:e}, abs_tol {:e}, comm step 600 s: {t:.4} s, |Δρ_H| vs RK4 = {:.2e} m",
            tol * 1e3,
            (rho - rho_ref).norm()
        );
    }

    // IGRF-14 degree 13 against the dipole: one orbit, RK4 at 0.1 s, comm step 0.1 s.
    let one = |p: &PlantParams| {
        let n = (t_orbit / 0.1).round() as usize;
        (0..3)
            .map(|_| {
                let mut plant = p.build(0.0).unwrap();
                let t0 = Instant::now();
                for _ in 0..n {
                    plant.step(&u, 0.1).unwrap();
                }
                t0.elapsed().as_secs_f64()
            })
            .fold(f64::INFINITY, f64::min)
    };
    let dipole = PlantParams::default();
    let igrf = PlantParams { field_model: 1, igrf_degree: 13, start_epoch_jd: 2_461_041.5, ..dipole };
    let igrf1 = PlantParams { igrf_degree: 1, ..igrf };
    let cached = PlantParams { igrf_midpoint_reuse: true, ..igrf };
    let (t_dip, t_igrf, t_igrf1, t_cached) = (one(&dipole), one(&igrf), one(&igrf1), one(&cached));
    println!(
        "RK4 0.1 s, one orbit ({:.0} steps): dipole {t_dip:.3} s, IGRF-14 degree 13 {t_igrf:.3} s ({:.2} x), degree 1 {t_igrf1:.3} s ({:.2} x), degree 13 with igrf_midpoint_reuse {t_cached:.3} s ({:.2} x) (best of 3)",
        t_orbit / 0.1,
        t_igrf / t_dip,
        t_igrf1 / t_dip,
        t_cached / t_dip
    );
}

//! Field evaluation cost (a benchmark, not a test): ns per field vector of the tilted dipole
//! (`astro::magnetic_field::Dipole::field`) and of IGRF-14 (`astro::igrf::Coefficients::field_eci`,
//! inertial in and out, at degree 13 and degree 1), with their ratios to the dipole, all measured
//! in the same run on the same 1000 positions (6500–13000 km). Also the cost of
//! `Coefficients::at` (the time interpolation, needed once per date, not per position).
//! `cargo bench --bench field`.

use lorentz_formation::astro::igrf::Coefficients;
use lorentz_formation::astro::magnetic_field::{Dipole, DipoleParams};
use nalgebra::Vector3;
use std::hint::black_box;
use std::time::Instant;

const N: usize = 1000;

/// Best-of-7 ns per call of `f` over all positions, each run at least ~50 ms.
fn ns_per_call(positions: &[Vector3<f64>], mut f: impl FnMut(f64, &Vector3<f64>) -> Vector3<f64>) -> f64 {
    let mut reps = 1usize;
    loop {
        let t0 = Instant::now();
        run(positions, reps, &mut f);
        if t0.elapsed().as_secs_f64() > 0.05 {
            break;
        }
        reps *= 2;
    }
    (0..7)
        .map(|_| {
            let t0 = Instant::now();
            run(positions, reps, &mut f);
            t0.elapsed().as_secs_f64() * 1e9 / (reps * positions.len()) as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn run(positions: &[Vector3<f64>], reps: usize, f: &mut impl FnMut(f64, &Vector3<f64>) -> Vector3<f64>) {
    let mut acc = Vector3::zeros();
    for k in 0..reps {
        for (i, r) in positions.iter().enumerate() {
            acc += f(black_box((k * N + i) as f64), black_box(r));
        }
    }
    black_box(acc);
}

fn main() {
    // Deterministic positions: a golden-angle spiral over the sphere, radii spread over the range.
    let positions: Vec<Vector3<f64>> = (0..N)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / N as f64;
            let phi = 2.399_963_229_728_653 * i as f64;
            let r = 6.5e6 + 6.5e6 * ((i * 7919) % N) as f64 / N as f64;
            let s = (1.0 - z * z).sqrt();
            r * Vector3::new(s * phi.cos(), s * phi.sin(), z)
        })
        .collect();
    let coef = Coefficients::at(2025.3).unwrap();
    let dipole = Dipole::from(coef.dipole_params());
    let p: DipoleParams = dipole.params;

    let t_dip = ns_per_call(&positions, |t, r| dipole.field(t, r));
    let t_13 = ns_per_call(&positions, |t, r| coef.field_eci(13, p.greenwich0 + p.omega_e * t, r).unwrap());
    let t_1 = ns_per_call(&positions, |t, r| coef.field_eci(1, p.greenwich0 + p.omega_e * t, r).unwrap());
    let t_13e = ns_per_call(&positions, |_, r| coef.field_ecef(13, r).unwrap());
    let t_at = ns_per_call(&positions, |t, _| {
        let c = Coefficients::at(2025.0 + t * 1e-9).unwrap();
        Vector3::new(c.g(1, 0), 0.0, 0.0)
    });

    println!("field evaluation, ns per vector (best of 7, {N} positions):");
    println!("  tilted dipole (Dipole::field, ECI)        {t_dip:8.1} ns   1.0 x");
    println!("  IGRF-14 degree 13 (field_eci)             {t_13:8.1} ns  {:5.1} x", t_13 / t_dip);
    println!("  IGRF-14 degree 1  (field_eci)             {t_1:8.1} ns  {:5.1} x", t_1 / t_dip);
    println!("  IGRF-14 degree 13 (field_ecef, no rotation) {t_13e:6.1} ns  {:5.1} x", t_13e / t_dip);
    println!("  IGRF-14 Coefficients::at (per date)       {t_at:8.1} ns  {:5.1} x", t_at / t_dip);
}

//! The closed loop through both FMUs against the bare arithmetic it performs (a benchmark, not a
//! test): paper 2 Sec. 4.2 (4-impulse hybrid, elliptic reference), 10 orbits at 0.1 s.
//!
//! - `bare`: a dependency-free loop (std only, arrays) doing what each step must do at the least:
//!   the chief's Hill frame with its J2 rate (paper 2 eq. 2–5), the error against a reference, a
//!   gain row times the error (the shape of eq. 20a), and one RK4 step of chief + deputy with
//!   two-body + J2 (eq. 6, 8) and the tilted-dipole Lorentz force (eq. 9a). Its final state is
//!   checked against the plant core (`lorentz_formation::plant::Plant`) driven by the same law.
//! - `loop`: the Rust master through the FMI 2.0 FMUs (`cosim::run_with`), Riccati design
//!   included, output off.
//! - `main job`: the `lorentz-formation` binary with its default output (decimated CSV, metrics,
//!   plots).
//!
//! Runs alternate, so the machine's load falls on all three alike; prints medians with ranges and
//! the ratios loop / bare and main job / loop. `cargo bench -p lorentz_master --bench
//! loop_vs_arithmetic [-- --repeat N]`.

use lorentz_formation::models::plant::PlantParams;
use lorentz_formation::plant::PlantInputs;
use lorentz_master::cosim::{self, Interface};
use lorentz_master::scenario::Scenario;
use std::time::Instant;

type V3 = [f64; 3];

fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(k: f64, a: V3) -> V3 {
    [k * a[0], k * a[1], k * a[2]]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The constants the bare loop needs.
#[derive(Clone, Copy)]
struct Constants {
    mu: f64,
    r_e: f64,
    j2: f64,
    b0: f64,
    r_ref: f64,
    omega_e: f64,
    greenwich0: f64,
    axis_ef: V3,
}

impl Constants {
    /// Two-body + J2 (eq. 6, 8).
    fn gravity(&self, r: V3) -> V3 {
        let rn2 = dot(r, r);
        let inv_r3 = 1.0 / (rn2 * rn2.sqrt());
        let k = 1.5 * self.j2 * self.r_e * self.r_e / rn2;
        let s = 5.0 * r[2] * r[2] / rn2 - 1.0;
        let radial = -self.mu * inv_r3 * (1.0 - k * s);
        [radial * r[0], radial * r[1], radial * r[2] - 2.0 * self.mu * inv_r3 * k * r[2]]
    }

    /// The J2 part alone (eq. 8).
    fn j2_part(&self, r: V3) -> V3 {
        let rn2 = dot(r, r);
        let rn = rn2.sqrt();
        let k = 1.5 * self.mu * self.j2 * self.r_e * self.r_e / (rn2 * rn2 * rn);
        let s = 5.0 * r[2] * r[2] / rn2 - 1.0;
        [k * s * r[0], k * s * r[1], k * (s - 2.0) * r[2]]
    }

    /// Dipole axis in ECI at t.
    fn axis(&self, t: f64) -> V3 {
        let (s, c) = (self.greenwich0 + self.omega_e * t).sin_cos();
        let m = self.axis_ef;
        [c * m[0] - s * m[1], s * m[0] + c * m[1], m[2]]
    }

    /// State derivative [r_c, v_c, ρ_G, ρ̇_G] with the Lorentz force q (v − ω×r) × b (eq. 9a).
    fn derivative(&self, m: V3, q: f64, x: &[f64; 12]) -> [f64; 12] {
        let (r_c, v_c) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let (rho, rho_dot) = ([x[6], x[7], x[8]], [x[9], x[10], x[11]]);
        let (r_d, v_d) = (add(r_c, rho), add(v_c, rho_dot));
        let rn2 = dot(r_d, r_d);
        let rn = rn2.sqrt();
        let ratio = self.r_ref / rn;
        let k = self.b0 * ratio * ratio * ratio;
        let b = scale(k, sub(scale(3.0 * dot(m, r_d) / rn / rn, r_d), m));
        let v_rel = sub(v_d, cross([0.0, 0.0, self.omega_e], r_d));
        let f = scale(q, cross(v_rel, b));
        let a_c = self.gravity(r_c);
        let a_rel = add(sub(self.gravity(r_d), a_c), f);
        let mut d = [0.0; 12];
        d[..3].copy_from_slice(&v_c);
        d[3..6].copy_from_slice(&a_c);
        d[6..9].copy_from_slice(&rho_dot);
        d[9..].copy_from_slice(&a_rel);
        d
    }

    /// Classical RK4 step.
    fn rk4(&self, q: f64, t: f64, x: &[f64; 12], h: f64) -> [f64; 12] {
        let stage =
            |x: &[f64; 12], k: &[f64; 12], a: f64| -> [f64; 12] { std::array::from_fn(|i| x[i] + a * k[i]) };
        let mid = self.axis(t + 0.5 * h);
        let k1 = self.derivative(self.axis(t), q, x);
        let k2 = self.derivative(mid, q, &stage(x, &k1, 0.5 * h));
        let k3 = self.derivative(mid, q, &stage(x, &k2, 0.5 * h));
        let k4 = self.derivative(self.axis(t + h), q, &stage(x, &k3, h));
        std::array::from_fn(|i| x[i] + (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) * (h / 6.0))
    }

    /// Hill-frame relative state (eq. 2–5), the frame's rate with the chief's J2 (eq. 4b).
    fn hill(&self, x: &[f64; 12]) -> [f64; 6] {
        let (r, v) = ([x[0], x[1], x[2]], [x[3], x[4], x[5]]);
        let (rho, rho_dot) = ([x[6], x[7], x[8]], [x[9], x[10], x[11]]);
        let unit_rate = |a: V3, a_dot: V3| -> (V3, V3) {
            let n = dot(a, a).sqrt();
            (scale(1.0 / n, a), sub(scale(1.0 / n, a_dot), scale(dot(a, a_dot) / (n * n * n), a)))
        };
        let h = cross(r, v);
        let h_dot = cross(r, self.j2_part(r));
        let (e1, e1d) = unit_rate(r, v);
        let x2 = cross(h, r);
        let (e2, e2d) = unit_rate(x2, add(cross(h_dot, r), cross(h, v)));
        let (e3, e3d) = unit_rate(h, h_dot);
        let p = [dot(e1, rho), dot(e2, rho), dot(e3, rho)];
        let pd = [
            dot(e1d, rho) + dot(e1, rho_dot),
            dot(e2d, rho) + dot(e2, rho_dot),
            dot(e3d, rho) + dot(e3, rho_dot),
        ];
        [p[0], p[1], p[2], pd[0], pd[1], pd[2]]
    }
}

/// A gain row [C/kg per m, per m/s]: commands of order 1e-5 C/kg for the errors of the run.
const GAIN: [f64; 6] = [2e-8, 2e-8, 2e-8, 2e-5, 2e-5, 2e-5];

/// q = −g·(x_H − x_ref).
fn law(hill: &[f64; 6], reference: &[f64; 6]) -> f64 {
    -(0..6).map(|k| GAIN[k] * (hill[k] - reference[k])).sum::<f64>()
}

/// The bare loop: n steps of h from x0; returns the final state.
fn bare(c: &Constants, x0: &[f64; 12], reference: &[f64; 6], n: usize, h: f64) -> [f64; 12] {
    let mut x = *x0;
    let mut t = 0.0;
    for _ in 0..n {
        let q = law(&c.hill(&x), reference);
        x = c.rk4(q, t, &x, h);
        t += h;
    }
    x
}

fn median_range(v: &mut [f64]) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[0], v[v.len() - 1])
}

fn main() {
    let mut repeat = 5;
    let mut args = std::env::args();
    while let Some(a) = args.next() {
        if a == "--repeat" {
            repeat = args.next().and_then(|n| n.parse().ok()).expect("--repeat N");
        }
    }
    lorentz_master::log_to_stderr();
    let root = lorentz_master::checkout::root();
    let fmus = lorentz_master::checkout::package_fmus(env!("CARGO"), "bench-fmus-loop").expect("FMUs");
    let scenario_path = root.join("scenarios").join("paper2_sec42_hybrid4_elliptic.toml");
    let sc = Scenario::load(&scenario_path).expect("scenario");
    let h = 0.1;
    let stop = sc.orbits * sc.chief_period();
    let n = (stop / h).round() as usize;

    // The plant core at the scenario's default parameters, for the initial state and the check.
    let p = PlantParams::default();
    let plant0 = p.build(0.0).expect("default plant");
    let d = p.field;
    let c = Constants {
        mu: p.gravity.mu,
        r_e: p.gravity.r_e,
        j2: p.gravity.j2,
        b0: d.b0,
        r_ref: d.r_ref,
        omega_e: d.omega_e,
        greenwich0: d.greenwich0,
        axis_ef: {
            let (st, ct) = d.coelevation.sin_cos();
            let (sl, cl) = d.east_longitude.sin_cos();
            [st * cl, st * sl, ct]
        },
    };
    let x0: [f64; 12] = std::array::from_fn(|k| plant0.x[k]);
    let reference = c.hill(&x0);

    // The check: the plant core driven by the same law ends where the bare loop does.
    let bare_final = bare(&c, &x0, &reference, n, h);
    let mut plant = plant0.clone();
    for _ in 0..n {
        let (rho, rho_dot) = plant.hill_state();
        let hill = [rho.x, rho.y, rho.z, rho_dot.x, rho_dot.y, rho_dot.z];
        let inputs = PlantInputs { q_m: law(&hill, &reference), ..Default::default() };
        plant.step(&inputs, h).expect("plant step");
    }
    let rel = |a: &[f64], b: &[f64]| {
        let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
        d / b.iter().map(|y| y * y).sum::<f64>().sqrt()
    };
    let (chief_rel, deputy_rel) =
        (rel(&bare_final[..6], &plant.x.as_slice()[..6]), rel(&bare_final[6..], &plant.x.as_slice()[6..]));
    println!(
        "check: bare loop vs plant core after {n} steps: chief state {chief_rel:.1e} relative, relative state {deputy_rel:.1e} relative"
    );
    assert!(chief_rel < 1e-9 && deputy_rel < 1e-6, "the bare loop does not do the plant's arithmetic");

    let exe = env!("CARGO_BIN_EXE_lorentz-formation");
    let out = std::env::temp_dir().join(format!("lorentz-bench-main-{}", std::process::id()));
    let (mut t_bare, mut t_loop, mut t_main) = (vec![], vec![], vec![]);
    for k in 0..repeat {
        let s = Instant::now();
        let x = bare(&c, &x0, &reference, n, h);
        t_bare.push(s.elapsed().as_secs_f64());
        assert_eq!(x, bare_final);

        let s = Instant::now();
        let r = cosim::run_with(Interface::Fmi2, &sc, &fmus.join("fmi2"), h, &mut |_| Ok(()), |_| {})
            .expect("closed loop");
        t_loop.push(s.elapsed().as_secs_f64());
        // Steps cut at impulse times (FMI 2 protocol) add one each.
        assert!(r.steps >= n && r.steps <= n + r.impulses.len(), "{} steps", r.steps);

        let s = Instant::now();
        let st = std::process::Command::new(exe)
            .arg("--quiet")
            .arg("--scenario")
            .arg(&scenario_path)
            .arg("--fmu-dir")
            .arg(fmus.join("fmi2"))
            .arg("--out")
            .arg(&out)
            .stdout(std::process::Stdio::null())
            .status()
            .expect("main job");
        t_main.push(s.elapsed().as_secs_f64());
        assert!(st.success(), "main job failed");
        eprintln!(
            "run {}/{repeat}: bare {:.3} s, loop {:.3} s, main job {:.3} s",
            k + 1,
            t_bare[k],
            t_loop[k],
            t_main[k]
        );
    }
    let _ = std::fs::remove_dir_all(&out);
    let ratios: Vec<f64> = t_loop.iter().zip(&t_bare).map(|(l, b)| l / b).collect();
    let main_ratios: Vec<f64> = t_main.iter().zip(&t_loop).map(|(m, l)| m / l).collect();
    let (mut r1, mut r2) = (ratios, main_ratios);
    let f = |label: &str, v: &mut Vec<f64>, unit: &str| {
        let (m, lo, hi) = median_range(v);
        println!("{label:<34} {m:>8.3}{unit} (range {lo:.3}–{hi:.3}, {repeat} runs)");
    };
    println!("10 orbits at {h} s, {n} steps");
    f("bare arithmetic [s]", &mut t_bare, "");
    f("closed loop through the FMUs [s]", &mut t_loop, "");
    f("main job, default output [s]", &mut t_main, "");
    f("loop / bare (target <= 2.5)", &mut r1, "");
    f("main job / loop (target <= 1.5)", &mut r2, "");
}

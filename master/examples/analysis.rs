//! Paper 1 analysis command (Sobiesiak & Damaren 2015): the controllability Gramian of the
//! Lorentz-augmented mean-differential-element system, its uncontrollable direction ν0, the
//! transformed input B̂(t) and the closed-loop Floquet multipliers of the asymptotic LQR.
//!
//! `cargo run --release --example analysis -- <orbit|grid|interval|bhat|floquet> [options]`
//!
//! The state scaling is explicit (`--scaling relative-a|si`, default relative-a: δa/a, angles
//! in rad; si: δa in m). The equatorial case uses i = 1 deg: Gauss's equations (eq. 5) divide by
//! sin i and are singular at i = 0.

use lorentz_master::plot;

use clap::{Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use lorentz_formation::analysis::gramian;
use lorentz_formation::astro::constants::GravityParams;
use lorentz_formation::astro::magnetic_field::DipoleParams;
use lorentz_formation::control::asymptotic_lqr::{AsymptoticLqr, Matrix5, Scaling};
use lorentz_formation::control::care;
use lorentz_formation::control::mean_element_model::{MeanElementModel, synodic_orbits};
use nalgebra::{DMatrix, Matrix6, Vector6};
use plotters::coord::Shift;
use plotters::prelude::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Earth rotation rate used for the synodic period [rad/s].
const OMEGA_E: f64 = 7.292_115_9e-5;
/// Tolerance of the synodic period [sidereal days].
const SYNODIC_TOL: f64 = 0.05;
/// Cap on the synodic period of the grid [orbits].
const GRID_MAX_ORBITS: usize = 40;
/// Largest number of RK4 steps of an automatic-step monodromy matrix.
const MAX_FLOQUET_STEPS: f64 = 5e6;
/// Semi-major axis of the paper's Figs. 3–4 [m].
const A_FIG34: f64 = 6_945_033.0;
/// Element labels.
const EL: [&str; 6] = ["a", "i", "Omega", "q1", "q2", "lambda"];

#[derive(Parser)]
#[command(about = "Paper 1 analysis: Gramian, nu0, B-hat, Floquet multipliers")]
struct Cli {
    /// State scaling before the Gramian: relative-a (δa/a) or si (δa in m).
    #[arg(long, global = true, value_enum, default_value = "relative-a")]
    scaling: ScalingArg,
    /// Integration / quadrature step [s].
    #[arg(long, global = true, default_value_t = 10.0)]
    h: f64,
    /// Greenwich sidereal angle at t = 0 [deg] (the papers leave it unstated).
    #[arg(long, global = true, default_value_t = 0.0)]
    greenwich0: f64,
    /// Tilted-dipole epoch: 1975 (DGRF, DipoleParams::default()) or 2000 (IGRF, NOTES.md values).
    #[arg(long, global = true, value_enum, default_value = "1975")]
    dipole_epoch: Epoch,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Gramian eigenvalues and ν0 of one orbit (Ω = 0, q1 = e, q2 = 0, λ = 0).
    Orbit {
        /// Semi-major axis [m].
        #[arg(long)]
        a: f64,
        /// Inclination [deg].
        #[arg(long)]
        i: f64,
        /// Eccentricity.
        #[arg(long, default_value_t = 0.001)]
        e: f64,
        /// Gramian interval [orbits] (default: the synodic period).
        #[arg(long)]
        orbits: Option<usize>,
        /// Also write the result as JSON to this file.
        #[arg(long)]
        json: Option<PathBuf>,
    },
    /// ν0 over a = 6639.2..12000 km, i = 1..90 deg, e = 0.001 (paper Fig. 2).
    Grid {
        /// Output folder.
        #[arg(long, default_value = "target/analysis")]
        out: PathBuf,
        /// Number of semi-major axes.
        #[arg(long, default_value_t = 12)]
        na: usize,
        /// Number of inclinations.
        #[arg(long, default_value_t = 10)]
        ni: usize,
    },
    /// Gramian eigenvectors vs the Gramian interval, 1..30 orbits (paper Figs. 3–4).
    Interval {
        /// Orbit: equatorial (i = 1 deg) or polar (i = 90 deg).
        #[arg(long, value_enum)]
        case: Case,
        /// Semi-major axis [m] (Figs. 3–4: 6945.033 km).
        #[arg(long, default_value_t = A_FIG34)]
        a: f64,
        /// Eccentricity (Figs. 3–4: circular).
        #[arg(long, default_value_t = 0.0)]
        e: f64,
        /// Largest interval [orbits].
        #[arg(long, default_value_t = 30)]
        max_orbits: usize,
        /// Output folder.
        #[arg(long, default_value = "target/analysis")]
        out: PathBuf,
    },
    /// |B̂(t)| components over the synodic period for a Table 1 case (paper Fig. 5).
    Bhat {
        /// Table 1 case.
        #[arg(long, value_enum)]
        case: Case,
        /// Output folder.
        #[arg(long, default_value = "target/analysis")]
        out: PathBuf,
        /// Sampling interval [s].
        #[arg(long, default_value_t = 60.0)]
        dt: f64,
    },
    /// Asymptotic LQR designs of both Table 1 cases and their Floquet multipliers (Table 2).
    Floquet {
        /// Output folder.
        #[arg(long, default_value = "target/analysis")]
        out: PathBuf,
        /// Design repetitions for the timing.
        #[arg(long, default_value_t = 5)]
        repeat: usize,
        /// Factor on the paper's Q weights (sensitivity studies; 1 = paper).
        #[arg(long, default_value_t = 1.0)]
        q_scale: f64,
        /// RK4 step of the monodromy matrix [s] (default: min(--h, 2 / peak closed-loop rate), inside
        /// RK4's stability interval).
        #[arg(long)]
        h_floquet: Option<f64>,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Epoch {
    #[value(name = "1975")]
    E1975,
    #[value(name = "2000")]
    E2000,
}

impl Cli {
    /// The field model: the default DGRF 1975 dipole, or the IGRF 2000 dipole terms of NOTES.md
    /// (B0 = 30 120 nT, axis coelevation 169.54°, east longitude 108.43°), with the Greenwich angle.
    fn field(&self) -> DipoleParams {
        let base = DipoleParams { greenwich0: self.greenwich0.to_radians(), ..DipoleParams::default() };
        match self.dipole_epoch {
            Epoch::E1975 => base,
            Epoch::E2000 => DipoleParams {
                b0: 30_120e-9,
                coelevation: 169.54f64.to_radians(),
                east_longitude: 108.43f64.to_radians(),
                ..base
            },
        }
    }

    fn field_name(&self) -> String {
        let epoch = match self.dipole_epoch {
            Epoch::E1975 => "DGRF 1975",
            Epoch::E2000 => "IGRF 2000",
        };
        format!("{epoch} tilted dipole, Greenwich angle {} deg at t = 0", self.greenwich0)
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum ScalingArg {
    RelativeA,
    Si,
}

impl ScalingArg {
    fn scaling(self) -> Scaling {
        match self {
            ScalingArg::RelativeA => Scaling::RelativeA,
            ScalingArg::Si => Scaling::Si,
        }
    }
    fn name(self) -> &'static str {
        match self {
            ScalingArg::RelativeA => "relative-a (x_a = δa/a, angles in rad)",
            ScalingArg::Si => "si (x_a = δa in m, angles in rad)",
        }
    }
    fn id(self) -> &'static str {
        match self {
            ScalingArg::RelativeA => "relative-a",
            ScalingArg::Si => "si",
        }
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Case {
    Equatorial,
    Polar,
}

/// One case of paper 1's Table 1 with its Sec. V weights and Table 2 multipliers.
struct PaperCase {
    name: &'static str,
    i_deg: f64,
    /// Deputy mean differential elements in the table's units (m, deg, deg, -, -, deg).
    delta: [f64; 6],
    q: f64,
    r: f64,
    table2: [f64; 6],
}

impl Case {
    fn paper(self) -> PaperCase {
        match self {
            Case::Equatorial => PaperCase {
                name: "equatorial",
                i_deg: 1.0,
                delta: [-0.1129, 8.313e-3, -2.659e-8, 7.746e-9, -7.255e-5, -2.019e-6],
                q: 5e7,
                r: 1e3,
                table2: [1.5284e-17, 5.0672e-2, 5.0672e-2, 0.1150, 0.1150, 1.00000],
            },
            Case::Polar => PaperCase {
                name: "polar",
                i_deg: 90.0,
                delta: [1.484e-4, 8.313e-3, -1.122e-9, -1.461e-9, -7.255e-5, -2.072e-6],
                q: 9.6e6,
                r: 3.5e3,
                table2: [4.5473e-18, 3.7344e-9, 6.0324e-5, 1.9112e-4, 3.2301e-2, 0.99994],
            },
        }
    }
    fn i_deg(self) -> f64 {
        self.paper().i_deg
    }
    fn name(self) -> &'static str {
        self.paper().name
    }
}

impl PaperCase {
    /// Reference mean elements: chief (a = 6892 km, Ω = 0, q1 = 0.001, q2 = 0, λ = 0) plus the
    /// deputy's differential elements (degrees converted to radians).
    fn z0(&self) -> Vector6<f64> {
        let d = &self.delta;
        let chief = Vector6::new(6_892_000.0, self.i_deg.to_radians(), 0.0, 0.001, 0.0, 0.0);
        chief + Vector6::new(d[0], d[1].to_radians(), d[2].to_radians(), d[3], d[4], d[5].to_radians())
    }
    fn model(&self, field: DipoleParams) -> MeanElementModel {
        MeanElementModel::new(GravityParams::default(), field, self.z0())
    }
}

fn main() {
    let cli = Cli::parse();
    let res = match &cli.cmd {
        Cmd::Orbit { a, i, e, orbits, json } => orbit(&cli, *a, *i, *e, *orbits, json.as_deref()),
        Cmd::Grid { out, na, ni } => grid(&cli, out, *na, *ni),
        Cmd::Interval { case, a, e, max_orbits, out } => interval(&cli, *case, *a, *e, *max_orbits, out),
        Cmd::Bhat { case, out, dt } => bhat(&cli, *case, out, *dt),
        Cmd::Floquet { out, repeat, q_scale, h_floquet } => floquet(&cli, out, *repeat, *q_scale, *h_floquet),
    };
    if let Err(e) = res {
        eprintln!("analysis: {e}");
        std::process::exit(1);
    }
}

// ---------------------------------------------------------------------------------------------
// Gramian helpers

/// Model of an orbit [a, i, Ω = 0, q1 = e, q2 = 0, λ = 0].
fn orbit_model(cli: &Cli, a: f64, i_deg: f64, e: f64) -> MeanElementModel {
    let z0 = Vector6::new(a, i_deg.to_radians(), 0.0, e, 0.0, 0.0);
    MeanElementModel::new(GravityParams::default(), cli.field(), z0)
}

fn synodic(model: &MeanElementModel) -> usize {
    synodic_orbits(model.period(), OMEGA_E, SYNODIC_TOL)
}

/// Flips v so that its largest-magnitude component is positive.
fn sign_normalized(v: Vector6<f64>) -> Vector6<f64> {
    if v[v.iamax()] < 0.0 { -v } else { v }
}

/// Gramian of the scaled system (as in `AsymptoticLqr::design`) over [0, span]: eigenvalues
/// ascending and the unit eigenvectors as columns, each with its largest component positive.
fn gramian_eigen(
    model: &MeanElementModel,
    scaling: Scaling,
    span: f64,
    h: f64,
) -> (Vector6<f64>, Matrix6<f64>) {
    let d = scaling.diagonal(model.z0[0]);
    let dm = Matrix6::from_diagonal(&d);
    let dinv = Matrix6::from_diagonal(&d.map(|x| 1.0 / x));
    let a_s = dm * model.a_tilde() * dinv;
    let w = gramian::controllability_gramian(&a_s, |t| dm * model.b_tilde(t), 0.0, span, h);
    let (vals, mut vecs) = gramian::sorted_eigen(&w);
    for k in 0..6 {
        let v = sign_normalized(vecs.column(k).into_owned());
        vecs.set_column(k, &v);
    }
    (vals, vecs)
}

/// The Jacobi-integral direction: for a field co-rotating with the Earth the Lorentz force is
/// normal to v_rel = v − ω_E × r, so C = −μ/(2a) − ω_E √(μ a (1 − e²)) cos i (energy in the
/// Earth-fixed frame, mean a, e, i unchanged by J2) is constant whatever the charge; its gradient
/// at the reference at t1, in the scaled coordinates (D⁻¹ ∇C), normalized, is the left null
/// vector of the Gramian W(t1, 0).
fn jacobi_nu0(model: &MeanElementModel, scaling: Scaling, t1: f64) -> Vector6<f64> {
    let z = model.reference(t1);
    let (mu, w) = (model.gravity.mu, OMEGA_E);
    let (a, i, q1, q2) = (z[0], z[1], z[3], z[4]);
    let eta2 = 1.0 - q1 * q1 - q2 * q2;
    let h = (mu * a * eta2).sqrt();
    let (si, ci) = i.sin_cos();
    let grad = Vector6::new(
        mu / (2.0 * a * a) - w * h * ci / (2.0 * a),
        w * h * si,
        0.0,
        w * ci * h * q1 / eta2,
        w * ci * h * q2 / eta2,
        0.0,
    );
    let d = scaling.diagonal(model.z0[0]);
    sign_normalized(grad.component_div(&d).normalize())
}

/// Angle between two directions [rad] (sign-insensitive).
fn angle(u: &Vector6<f64>, v: &Vector6<f64>) -> f64 {
    let (u, v) = (u.normalize(), v.normalize());
    let c = u.dot(&v);
    (u - v * c).norm().atan2(c.abs())
}

fn fmt_vec(v: &Vector6<f64>) -> String {
    EL.iter().zip(v.iter()).map(|(l, x)| format!("{l} {x:+.4e}")).collect::<Vec<_>>().join(", ")
}

fn mkdir(dir: &Path) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn vec_json(v: &Vector6<f64>) -> Value {
    json!(v.iter().copied().collect::<Vec<f64>>())
}

/// Row-major nested list.
fn mat_json(m: &DMatrix<f64>) -> Value {
    json!((0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect::<Vec<f64>>()).collect::<Vec<_>>())
}

fn m5(m: &Matrix5) -> DMatrix<f64> {
    DMatrix::from_column_slice(5, 5, m.as_slice())
}

// ---------------------------------------------------------------------------------------------
// orbit

fn orbit(
    cli: &Cli,
    a: f64,
    i: f64,
    e: f64,
    orbits: Option<usize>,
    json_out: Option<&Path>,
) -> Result<(), String> {
    let model = orbit_model(cli, a, i, e);
    let syn = synodic(&model);
    let k = orbits.unwrap_or(syn);
    let span = k as f64 * model.period();
    let started = Instant::now();
    let (vals, vecs) = gramian_eigen(&model, cli.scaling.scaling(), span, cli.h);
    let wall = started.elapsed().as_secs_f64();
    let nu0 = vecs.column(0).into_owned();
    let ratio = vals[0] / vals[5];
    let jac = jacobi_nu0(&model, cli.scaling.scaling(), span);
    println!("orbit: a = {:.3} km, i = {i} deg, e = {e}, Omega = q2 = lambda = 0", a / 1e3);
    println!("field: {}", cli.field_name());
    println!("scaling: {}", cli.scaling.name());
    println!(
        "Gramian interval: {k} orbits = {span:.0} s (synodic period {syn} orbits), step {} s, {:.3} s wall",
        cli.h, wall
    );
    println!(
        "eigenvalues (ascending): {}",
        vals.iter().map(|x| format!("{x:.4e}")).collect::<Vec<_>>().join(" ")
    );
    println!("nu0: {}", fmt_vec(&nu0));
    println!("ratio smallest/largest eigenvalue: {ratio:.4e}");
    println!("Jacobi-integral direction grad C at t1: {}", fmt_vec(&jac));
    println!("angle(nu0, grad C) = {:.3e} rad", angle(&nu0, &jac));
    if let Some(path) = json_out {
        let j = json!({
            "a": a, "i_deg": i, "e": e, "scaling": cli.scaling.id(), "orbits": k, "synodic_orbits": syn,
            "span_s": span, "h": cli.h, "eigenvalues": vec_json(&vals), "nu0": vec_json(&nu0),
            "eigenvectors": (0..6).map(|c| vec_json(&vecs.column(c).into_owned())).collect::<Vec<_>>(),
            "ratio": ratio, "wall_s": wall, "field": cli.field_name(), "jacobi_nu0": vec_json(&jac),
            "angle_nu0_jacobi": angle(&nu0, &jac),
        });
        write(path, &serde_json::to_string_pretty(&j).unwrap())?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// grid (Fig. 2)

struct GridPoint {
    a_km: f64,
    i_deg: f64,
    orbits: usize,
    nu0: Vector6<f64>,
    vals: Vector6<f64>,
    /// Angle between ν0 and the Jacobi-integral direction [rad].
    jac_angle: f64,
}

fn grid(cli: &Cli, out: &Path, na: usize, ni: usize) -> Result<(), String> {
    mkdir(out)?;
    let (na, ni) = (na.max(2), ni.max(2));
    let a_km: Vec<f64> = (0..na).map(|k| 6639.2 + (12000.0 - 6639.2) * k as f64 / (na - 1) as f64).collect();
    // i = 1 deg instead of 0: Gauss's equations are singular at i = 0 (1/sin i).
    let i_deg: Vec<f64> = (0..ni).map(|k| (90.0 * k as f64 / (ni - 1) as f64).max(1.0)).collect();
    let bar = ProgressBar::new((na * ni) as u64);
    bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed_precise} eta {eta}").unwrap());
    let started = Instant::now();
    let mut pts = Vec::new();
    for &i in &i_deg {
        for &a in &a_km {
            let model = orbit_model(cli, a * 1e3, i, 0.001);
            let orbits = synodic(&model).min(GRID_MAX_ORBITS);
            let span = orbits as f64 * model.period();
            let (vals, vecs) = gramian_eigen(&model, cli.scaling.scaling(), span, cli.h);
            let nu0 = vecs.column(0).into_owned();
            let jac_angle = angle(&nu0, &jacobi_nu0(&model, cli.scaling.scaling(), span));
            pts.push(GridPoint { a_km: a, i_deg: i, orbits, nu0, vals, jac_angle });
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    let mut csv = String::from(
        "a_km,i_deg,orbits,nu0_a,nu0_i,nu0_Omega,nu0_q1,nu0_q2,nu0_lambda,lambda0,lambda5,eig_ratio,\
         angle_nu0_jacobi\n",
    );
    for p in &pts {
        let n = &p.nu0;
        csv += &format!(
            "{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}\n",
            p.a_km,
            p.i_deg,
            p.orbits,
            n[0],
            n[1],
            n[2],
            n[3],
            n[4],
            n[5],
            p.vals[0],
            p.vals[5],
            p.vals[0] / p.vals[5],
            p.jac_angle
        );
    }
    let csv_path = out.join("grid.csv");
    write(&csv_path, &csv)?;
    let summary = json!({
        "na": na, "ni": ni, "a_km": a_km, "i_deg": i_deg, "e": 0.001, "scaling": cli.scaling.id(),
        "h": cli.h, "max_orbits": GRID_MAX_ORBITS, "wall_s": wall, "field": cli.field_name(),
    });
    write(&out.join("grid.json"), &serde_json::to_string_pretty(&summary).unwrap())?;
    println!(
        "grid: {na} x {ni} orbits (a = 6639.2..12000 km, i = 1..90 deg; i = 1 deg stands for 0, \
         where Gauss's equations are singular), e = 0.001, scaling {}",
        cli.scaling.name()
    );
    println!(
        "Gramian over each orbit's synodic period (tol {SYNODIC_TOL} day, capped at {GRID_MAX_ORBITS} orbits)"
    );
    println!("field: {}", cli.field_name());
    println!("wall time {wall:.2} s ({:.1} ms per orbit)", 1e3 * wall / pts.len() as f64);
    println!(
        "{:>9} {:>6} {:>4} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "a_km", "i_deg", "k", "|nu0_a|", "|nu0_i|", "max_other", "ratio", "ang_gradC"
    );
    for p in &pts {
        let other = (2..6).map(|j| p.nu0[j].abs()).fold(0.0, f64::max);
        println!(
            "{:>9.1} {:>6.1} {:>4} {:>10.4e} {:>10.4e} {:>10.3e} {:>10.3e} {:>10.2e}",
            p.a_km,
            p.i_deg,
            p.orbits,
            p.nu0[0].abs(),
            p.nu0[1].abs(),
            other,
            p.vals[0] / p.vals[5],
            p.jac_angle
        );
    }
    let legends = [SeriesLabelPosition::LowerLeft, SeriesLabelPosition::LowerRight];
    for (comp, name, log) in [(0usize, "a", false), (1, "i", true)] {
        let series: Vec<(String, Vec<(f64, f64)>)> = i_deg
            .iter()
            .map(|&i| {
                let line = pts
                    .iter()
                    .filter(|p| p.i_deg == i)
                    .map(|p| (p.a_km, p.nu0[comp].abs().max(1e-16)))
                    .collect();
                (format!("i = {i:.0} deg"), line)
            })
            .collect();
        let path = out.join(format!("grid_nu0_{name}.png"));
        let root = BitMapBackend::new(&path, (1000, 650)).into_drawing_area();
        lines(
            &root,
            &format!("|nu0_{name}| vs a, e = 0.001, synodic Gramian ({})", cli.scaling.id()),
            "a [km]",
            &format!("|nu0_{name}|"),
            &series,
            log,
            legends[comp].clone(),
        )?;
        root.present().map_err(|e| format!("{}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    println!("wrote {}", csv_path.display());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// interval (Figs. 3–4)

fn interval(cli: &Cli, case: Case, a: f64, e: f64, max_orbits: usize, out: &Path) -> Result<(), String> {
    mkdir(out)?;
    let model = orbit_model(cli, a, case.i_deg(), e);
    let period = model.period();
    let started = Instant::now();
    let mut rows: Vec<(usize, Vector6<f64>, Matrix6<f64>)> = Vec::new();
    for k in 1..=max_orbits.max(1) {
        let (vals, mut vecs) = gramian_eigen(&model, cli.scaling.scaling(), k as f64 * period, cli.h);
        // Keep each eigenvector's sign continuous with the previous interval.
        if let Some((_, _, prev)) = rows.last() {
            for c in 0..6 {
                if vecs.column(c).dot(&prev.column(c)) < 0.0 {
                    let v = -vecs.column(c).into_owned();
                    vecs.set_column(c, &v);
                }
            }
        }
        rows.push((k, vals, vecs));
    }
    let wall = started.elapsed().as_secs_f64();
    let mut header = String::from("orbits,t1_s");
    for k in 0..6 {
        header += &format!(",lambda{k}");
    }
    for k in 0..6 {
        for l in EL {
            header += &format!(",nu{k}_{l}");
        }
    }
    let mut csv = header + "\n";
    for (k, vals, vecs) in &rows {
        csv += &format!("{k},{}", *k as f64 * period);
        for v in vals.iter() {
            csv += &format!(",{v:e}");
        }
        for c in 0..6 {
            for j in 0..6 {
                csv += &format!(",{:e}", vecs[(j, c)]);
            }
        }
        csv += "\n";
    }
    let name = case.name();
    let csv_path = out.join(format!("interval_{name}.csv"));
    write(&csv_path, &csv)?;
    println!(
        "interval: {name}, a = {:.3} km, i = {} deg, e = {e}, scaling {}, t1 = 1..{max_orbits} orbits, {wall:.2} s wall",
        a / 1e3,
        case.i_deg(),
        cli.scaling.name()
    );
    println!(
        "{:>6} {:>11} {:>11} {:>11} {:>11}   nu0 components",
        "orbits", "lambda0", "lambda5", "ratio", ""
    );
    for (k, vals, vecs) in &rows {
        println!(
            "{k:>6} {:>11.4e} {:>11.4e} {:>11.4e}   {}",
            vals[0],
            vals[5],
            vals[0] / vals[5],
            fmt_vec(&vecs.column(0).into_owned())
        );
    }
    // How far each eigenvector moves: the largest angle to its value at the synodic interval.
    let syn = synodic(&model).min(rows.len());
    let reference = &rows[syn - 1].2;
    let drift: Vec<f64> = (0..6)
        .map(|c| {
            let r = reference.column(c).into_owned();
            rows.iter().map(|(_, _, v)| angle(&v.column(c).into_owned(), &r)).fold(0.0, f64::max)
        })
        .collect();
    println!(
        "largest angle of nu_k over 1..{max_orbits} orbits to nu_k at {syn} orbits [rad]: {}",
        drift.iter().enumerate().map(|(k, x)| format!("nu{k} {x:.2e}")).collect::<Vec<_>>().join(", ")
    );
    let summary = json!({
        "case": name, "a": a, "i_deg": case.i_deg(), "e": e, "scaling": cli.scaling.id(),
        "synodic_orbits": syn, "max_angle_to_synodic": drift, "wall_s": wall, "field": cli.field_name(),
    });
    write(&out.join(format!("interval_{name}.json")), &serde_json::to_string_pretty(&summary).unwrap())?;
    let path = out.join(format!("interval_{name}.png"));
    let root = BitMapBackend::new(&path, (1500, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = root.split_evenly((2, 3));
    for (c, panel) in panels.iter().enumerate() {
        let series: Vec<(String, Vec<(f64, f64)>)> = (0..6)
            .map(|j| {
                let pts = rows.iter().map(|(k, _, v)| (*k as f64, v[(j, c)].abs().max(1e-16))).collect();
                (format!("|nu{c}_{}|", EL[j]), pts)
            })
            .collect();
        lines(
            panel,
            &format!("nu{c} ({name}, {})", cli.scaling.id()),
            "Gramian interval [orbits]",
            "",
            &series,
            true,
            SeriesLabelPosition::LowerRight,
        )?;
    }
    root.present().map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {} and {}", csv_path.display(), path.display());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// bhat (Fig. 5)

fn design(cli: &Cli, case: Case, q_scale: f64) -> Result<(PaperCase, f64, AsymptoticLqr), String> {
    let mut pc = case.paper();
    pc.q *= q_scale;
    let model = pc.model(cli.field());
    let span = synodic(&model) as f64 * model.period();
    let lqr = AsymptoticLqr::design(model, cli.scaling.scaling(), span, pc.q, pc.r, cli.h)?;
    Ok((pc, span, lqr))
}

fn bhat(cli: &Cli, case: Case, out: &Path, dt: f64) -> Result<(), String> {
    mkdir(out)?;
    let (pc, span, lqr) = design(cli, case, 1.0)?;
    let n = (span / dt).ceil() as usize;
    // B̂_k is the component along ν_k (eigenvalues ascending): b_hat()[5 - k].
    let mut rows = Vec::with_capacity(n + 1);
    for s in 0..=n {
        let t = span * s as f64 / n as f64;
        let b = lqr.b_hat(t);
        rows.push((t, Vector6::from_fn(|k, _| b[5 - k].abs())));
    }
    let mean = rows.iter().fold(Vector6::zeros(), |acc, (_, b)| acc + b) / rows.len() as f64;
    let min_other = (1..6).map(|k| mean[k]).fold(f64::INFINITY, f64::min);
    let frac_smallest =
        rows.iter().filter(|(_, b)| (1..6).all(|k| b[0] < b[k])).count() as f64 / rows.len() as f64;
    let mut csv = String::from("t_s,bhat0,bhat1,bhat2,bhat3,bhat4,bhat5\n");
    for (t, b) in &rows {
        csv += &format!("{t}");
        for x in b.iter() {
            csv += &format!(",{x:e}");
        }
        csv += "\n";
    }
    let csv_path = out.join(format!("bhat_{}.csv", pc.name));
    write(&csv_path, &csv)?;
    println!(
        "bhat: {} (Table 1, i = {} deg), scaling {}, synodic period {span:.0} s, sampled every {dt} s",
        pc.name,
        pc.i_deg,
        cli.scaling.name()
    );
    println!(
        "mean |B_hat_k| (k = component along nu_k): {}",
        mean.iter().enumerate().map(|(k, x)| format!("{k}: {x:.4e}")).collect::<Vec<_>>().join(", ")
    );
    println!("ratio mean|B_hat_0| / min_k>0 mean|B_hat_k| = {:.4e}", mean[0] / min_other);
    println!("fraction of samples where |B_hat_0| is the smallest component: {frac_smallest:.4}");
    let summary = json!({
        "case": pc.name, "scaling": cli.scaling.id(), "span_s": span, "dt": dt, "mean_abs": vec_json(&mean),
        "ratio_b0_to_min_other": mean[0] / min_other, "fraction_b0_smallest": frac_smallest,
        "field": cli.field_name(),
    });
    write(&out.join(format!("bhat_{}.json", pc.name)), &serde_json::to_string_pretty(&summary).unwrap())?;
    let series: Vec<(String, Vec<(f64, f64)>)> = (0..6)
        .map(|k| {
            let stride = (rows.len() / 3000).max(1);
            let pts = rows.iter().step_by(stride).map(|(t, b)| (*t / 3600.0, b[k].max(1e-30))).collect();
            (format!("|B_hat_{k}|"), pts)
        })
        .collect();
    let path = out.join(format!("bhat_{}.png", pc.name));
    let root = BitMapBackend::new(&path, (1200, 600)).into_drawing_area();
    lines(
        &root,
        &format!("|B_hat(t)| components, {} case ({})", pc.name, cli.scaling.id()),
        "t [h]",
        "|B_hat_k|",
        &series,
        true,
        SeriesLabelPosition::MiddleRight,
    )?;
    root.present().map_err(|e| format!("{}: {e}", path.display()))?;
    println!("wrote {} and {}", csv_path.display(), path.display());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// floquet (Table 2)

/// Peak and mean over the span of the closed loop's fast rate b̂_cᵀ P_ss b̂_c / R [1/s] (the
/// nonzero eigenvalue of the rank-one feedback term), sampled every h.
fn stiffness(lqr: &AsymptoticLqr, h: f64) -> (f64, f64) {
    let n = (lqr.span / h).ceil().max(1.0) as usize;
    let (mut peak, mut sum) = (0.0f64, 0.0);
    for k in 0..=n {
        let b = lqr.b_hat(lqr.span * k as f64 / n as f64);
        let bc = b.fixed_rows::<5>(0).into_owned();
        let rate = (bc.transpose() * lqr.p_ss * bc)[0] / lqr.r;
        peak = peak.max(rate);
        sum += rate;
    }
    (peak, sum / (n + 1) as f64)
}

fn floquet(cli: &Cli, out: &Path, repeat: usize, q_scale: f64, h_floquet: Option<f64>) -> Result<(), String> {
    mkdir(out)?;
    let mut cases = serde_json::Map::new();
    println!(
        "floquet: asymptotic LQR of paper 1 Table 1 cases, scaling {}, step {} s",
        cli.scaling.name(),
        cli.h
    );
    println!("field: {}", cli.field_name());
    for case in [Case::Equatorial, Case::Polar] {
        let mut times = Vec::new();
        let mut designed = None;
        for _ in 0..repeat.max(1) {
            let started = Instant::now();
            let d = design(cli, case, q_scale)?;
            times.push(started.elapsed().as_secs_f64());
            designed = Some(d);
        }
        let (pc, span, lqr) = designed.unwrap();
        times.sort_by(f64::total_cmp);
        let (t_min, t_med) = (times[0], times[times.len() / 2]);
        let started = Instant::now();
        let (peak_rate, mean_rate) = stiffness(&lqr, cli.h);
        let h_floq = h_floquet.unwrap_or(cli.h.min(2.0 / peak_rate));
        let steps = span / h_floq;
        // A fixed-step RK4 monodromy of a very stiff loop (the SI scaling) would take minutes.
        let mult = if h_floquet.is_none() && steps > MAX_FLOQUET_STEPS {
            None
        } else {
            Some(lqr.floquet_multipliers(span, h_floq)?)
        };
        let t_floq = started.elapsed().as_secs_f64();
        let g = lqr.g;
        let a_c: Matrix5 = lqr.a_hat.fixed_view::<5, 5>(0, 0).into_owned();
        let q = Matrix5::identity() * pc.q;
        let res = care::residual(&m5(&a_c), &m5(&g), &m5(&q), &m5(&lqr.p_ss));
        let nu0 = sign_normalized(lqr.nu0());
        println!(
            "\n{} (i = {} deg, Q = {:e}·1, R = {:e}), Gramian/average over {} orbits = {span:.0} s",
            pc.name,
            pc.i_deg,
            pc.q,
            pc.r,
            synodic(&lqr.model)
        );
        println!(
            "design time: min {:.4} s, median {:.4} s over {} runs (target < 0.2 s); Floquet {:.3} s",
            t_min,
            t_med,
            times.len(),
            t_floq
        );
        println!(
            "Gramian eigenvalues: {}",
            lqr.eigenvalues.iter().map(|x| format!("{x:.4e}")).collect::<Vec<_>>().join(" ")
        );
        println!("nu0: {}", fmt_vec(&nu0));
        println!("CARE residual: {res:.3e}");
        println!(
            "closed-loop fast rate b_cᵀ P b_c / R: peak {peak_rate:.3e} 1/s, mean {mean_rate:.3e} 1/s; \
             monodromy RK4 step {h_floq:.4} s"
        );
        match &mult {
            None => println!(
                "Floquet multipliers skipped: {steps:.2e} RK4 steps needed (limit {MAX_FLOQUET_STEPS:e}); \
                 pass --h-floquet to force"
            ),
            Some(mult) => {
                println!("1 - |mu_6| = {:.3e}", 1.0 - mult[5].norm());
                println!("{:>3} {:>12} {:>12} {:>12}", "k", "ours", "Table 2", "ours/paper");
                for (k, m) in mult.iter().enumerate() {
                    println!(
                        "{:>3} {:>12.4e} {:>12.4e} {:>12.4e}",
                        k + 1,
                        m.norm(),
                        pc.table2[k],
                        m.norm() / pc.table2[k]
                    );
                }
            }
        }
        let mult_json = mult
            .as_ref()
            .map(|m| m.iter().map(|m| json!({"re": m.re, "im": m.im, "abs": m.norm()})).collect::<Vec<_>>());
        let mult_abs = mult.as_ref().map(|m| m.iter().map(|m| m.norm()).collect::<Vec<_>>());
        let mut a_hat = DMatrix::zeros(6, 6);
        a_hat.copy_from(&lqr.a_hat);
        let mut t = DMatrix::zeros(6, 6);
        t.copy_from(&lqr.t);
        cases.insert(
            pc.name.to_string(),
            json!({
                "i_deg": pc.i_deg,
                "z0": vec_json(&lqr.model.z0),
                "scaling": cli.scaling.id(),
                "field": cli.field_name(),
                "d": vec_json(&lqr.d),
                "span_s": span,
                "orbits": synodic(&lqr.model),
                "h": cli.h,
                "q_scalar": pc.q,
                "r": pc.r,
                "A_c": mat_json(&m5(&a_c)),
                "G": mat_json(&m5(&g)),
                "Q": mat_json(&m5(&q)),
                "P_ss": mat_json(&m5(&lqr.p_ss)),
                "A_hat": mat_json(&a_hat),
                "T": mat_json(&t),
                "care_residual": res,
                "eigenvalues": vec_json(&lqr.eigenvalues),
                "nu0": vec_json(&nu0),
                "multipliers": mult_json,
                "multipliers_abs": mult_abs,
                "table2": pc.table2.to_vec(),
                "design_time_s": {"min": t_min, "median": t_med, "runs": times.len()},
                "floquet_time_s": t_floq,
                "floquet_step_s": h_floq,
                "peak_rate": peak_rate,
                "mean_rate": mean_rate,
            }),
        );
    }
    let path = out.join("floquet.json");
    write(&path, &serde_json::to_string_pretty(&Value::Object(cases)).unwrap())?;
    println!("\nwrote {}", path.display());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// plotting

use plot::register_font;

/// Line plot of several (label, points) series on one drawing area, optionally with a log y axis.
fn lines(
    area: &DrawingArea<BitMapBackend, Shift>,
    title: &str,
    x_desc: &str,
    y_desc: &str,
    series: &[(String, Vec<(f64, f64)>)],
    log_y: bool,
    legend: SeriesLabelPosition,
) -> Result<(), String> {
    register_font()?;
    let e = |x: &dyn std::fmt::Display| format!("{title}: {x}");
    area.fill(&WHITE).map_err(|x| e(&x))?;
    let all = series.iter().flat_map(|(_, p)| p.iter());
    let (mut x0, mut x1, mut y0, mut y1) =
        (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in all {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    let mut chart = ChartBuilder::on(area);
    chart.caption(title, ("sans-serif", 20)).margin(10).x_label_area_size(40).y_label_area_size(80);
    let colors: Vec<RGBColor> = vec![
        RED,
        BLUE,
        GREEN,
        BLACK,
        MAGENTA,
        CYAN,
        RGBColor(255, 140, 0),
        RGBColor(128, 0, 128),
        RGBColor(0, 128, 128),
        RGBColor(128, 128, 0),
    ];
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .y_label_formatter(&|v: &f64| if log_y { format!("{v:.0e}") } else { format!("{v:.4}") })
                .draw()
                .map_err(|x| e(&x))?;
            for (k, (label, pts)) in series.iter().enumerate() {
                let c = colors[k % colors.len()];
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                    .map_err(|x| e(&x))?
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
            chart
                .configure_series_labels()
                .position(legend.clone())
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|x| e(&x))?;
        }};
    }
    if log_y {
        let (lo, hi) = (y0.max(1e-30) / 2.0, y1.max(1e-30) * 2.0);
        draw!(chart.build_cartesian_2d(x0..x1, (lo..hi).log_scale()).map_err(|x| e(&x))?);
    } else {
        let pad = 0.05 * (y1 - y0).max(1e-12);
        draw!(chart.build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad)).map_err(|x| e(&x))?);
    }
    Ok(())
}

//! The main job: a formation co-simulation through FMI 2.0 with the Rust master (the `fmi`
//! crate's importer). Runs a scenario file (scenarios/*.toml), open or closed loop, shows a
//! progress bar, writes the trajectory CSV and the metrics JSON, prints the metrics beside the
//! paper's figures, and plots the position error and the specific charge (PNG).
//!
//! `cargo run --release --example formation -- --scenario scenarios/paper2_sec42_hybrid4_elliptic.toml`

mod cosim;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use lorentz_formation::scenario::Scenario;
use std::io::Write;
use std::path::PathBuf;

#[derive(Parser)]
#[command(about = "Lorentz formation co-simulation through FMI 2.0")]
struct Args {
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper2_sec42_hybrid4_elliptic.toml")]
    scenario: PathBuf,
    /// Folder holding FormationPlant.fmu and HybridLqrController.fmu.
    #[arg(long, default_value = "target/fmu/fmi2")]
    fmu_dir: PathBuf,
    /// Output folder (default results/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's communication step [s].
    #[arg(long)]
    comm_step: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// No PNG plots.
    #[arg(long)]
    no_plots: bool,
    /// Override a scenario parameter: `plant.NAME=VALUE` or `controller.NAME=VALUE` (repeatable).
    #[arg(long = "set", value_name = "FMU.NAME=VALUE")]
    overrides: Vec<String>,
}

/// Forwards FMU warnings and errors to stderr.
struct StderrLog;
impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            eprintln!("[{} {}] {}", r.level(), r.target(), r.args());
        }
    }
    fn flush(&self) {}
}

fn main() {
    let _ = log::set_logger(&StderrLog).map(|_| log::set_max_level(log::LevelFilter::Warn));
    if let Err(e) = run(Args::parse()) {
        eprintln!("formation: {e}");
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<(), String> {
    let mut sc = Scenario::load(&args.scenario)?;
    for o in &args.overrides {
        sc.apply_override(o)?;
    }
    let h = args.comm_step.unwrap_or(sc.comm_step);
    let out_dir = args.out.unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let stop = sc.orbits * sc.chief_period();
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(1000) };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed_precise} eta {eta}").unwrap(),
    );
    let started = std::time::Instant::now();
    let r = cosim::run(&sc, &args.fmu_dir, h, |t| bar.set_position((1000.0 * t / stop) as u64))?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();

    let csv_path = out_dir.join("trajectory.csv");
    let mut csv = std::io::BufWriter::new(std::fs::File::create(&csv_path).map_err(|e| e.to_string())?);
    let io = |e: std::io::Error| e.to_string();
    writeln!(csv, "t,rho_x,rho_y,rho_z,rhodot_x,rhodot_y,rhodot_z,e_x,e_y,e_z,e_vx,e_vy,e_vz,q_m,f_ct")
        .map_err(io)?;
    for (s, x) in r.samples.iter().zip(&r.hill) {
        write!(csv, "{:.6}", s.t).map_err(io)?;
        for v in x.iter().chain(s.e.iter()).chain([s.q_m, s.f_ct].iter()) {
            write!(csv, ",{v:e}").map_err(io)?;
        }
        writeln!(csv).map_err(io)?;
    }
    csv.flush().map_err(io)?;

    println!("scenario        {}: {}", sc.name, sc.description);
    println!(
        "horizon         {:.1} s ({} orbits), communication step {h} s, {} steps",
        r.stop, sc.orbits, r.steps
    );
    println!("wall time       {wall:.3} s");
    let last = r.hill.last().expect("at least one sample");
    println!("final rho_H     [{:.3}, {:.3}, {:.3}] m", last[0], last[1], last[2]);
    let params = serde_json::json!({ "plant": r.plant_parameters, "controller": sc.controller, "comm_step": h, "stop_time": r.stop });
    std::fs::write(
        out_dir.join("parameters.json"),
        serde_json::to_string_pretty(&params).map_err(|e| e.to_string())?,
    )
    .map_err(io)?;
    if let Some(m) = &r.metrics {
        let json = serde_json::to_string_pretty(m).map_err(|e| e.to_string())?;
        std::fs::write(out_dir.join("metrics.json"), json).map_err(io)?;
        let paper = |k: &str| sc.paper.get(k).map_or("-".to_string(), |v| format!("{v:.3e}"));
        println!("{:<34} {:>12} {:>12}", "measure", "ours", "paper");
        for (label, key, v) in [
            ("hybrid cost J", "cost", m.cost),
            ("RMS specific charge [C/kg]", "rms_charge", m.rms_charge),
            ("RMS Lorentz accel. [N/kg]", "rms_lorentz", m.rms_lorentz),
            ("impulse RMS [N s/kg]", "impulse_rms", m.impulse_rms),
            ("RMS position error [m]", "rms_position", m.rms_position),
            ("RMS velocity error [m/s]", "rms_velocity", m.rms_velocity),
            ("max |e_x| [m]", "max_x", m.max_position[0]),
            ("max |e_y| [m]", "max_y", m.max_position[1]),
            ("max |e_z| [m]", "max_z", m.max_position[2]),
            ("max |e_H| [m]", "max_position_norm", m.max_position_norm),
            ("mean |dv| per orbit [m/s]", "dv_per_orbit", m.dv_per_orbit),
            ("max |q_m| [C/kg]", "max_charge", m.max_charge),
        ] {
            println!("{label:<34} {v:>12.3e} {:>12}", paper(key));
        }
        println!("impulses        {}", m.impulses);
        if !args.no_plots {
            cosim::plot::time_series(
                &out_dir.join("position_error.png"),
                "position error e_H [m]",
                &r.samples,
                |s| [s.e[0], s.e[1], s.e[2]].to_vec(),
                &["x", "y", "z"],
            )?;
            cosim::plot::time_series(
                &out_dir.join("specific_charge.png"),
                "specific charge q/m [C/kg]",
                &r.samples,
                |s| vec![s.q_m],
                &["q/m"],
            )?;
        }
    }
    println!("results         {}", out_dir.display());
    Ok(())
}

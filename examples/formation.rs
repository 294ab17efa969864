//! The main job: a formation co-simulation through FMI 2.0 with the Rust master (the `fmi`
//! crate's importer). Runs a scenario file (scenarios/*.toml), open or closed loop, shows a
//! progress bar, writes the trajectory CSV and the metrics JSON, prints the metrics beside the
//! paper's figures, and plots the position error and the specific charge (PNG). With `--oem`
//! also the chief's and the deputy's CCSDS OEM 2.0 ephemerides (`chief.oem`, `deputy.oem`, KVN,
//! GCRF, UTC; see `cosim/oem.rs`) at the CSV's samples, which then carries the ECI columns too.
//!
//! `cargo run --release --example formation -- --scenario scenarios/paper2_sec42_hybrid4_elliptic.toml`

mod cosim;

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use lorentz_formation::astro::epoch::StartEpoch;
use lorentz_formation::scenario::{Scenario, Value};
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
    /// Also write chief.oem and deputy.oem (CCSDS OEM 2.0, KVN, GCRF, UTC) at the CSV's samples,
    /// and the chief's and deputy's ECI columns in trajectory.csv. Needs a start epoch: --epoch,
    /// or the scenario's plant.start_epoch_jd.
    #[arg(long)]
    oem: bool,
    /// UTC start epoch of the OEM files, ISO 8601 (2026-01-01T00:00:00) or `JD <Julian date>`;
    /// default: the scenario's plant.start_epoch_jd.
    #[arg(long, value_name = "ISO 8601 UTC", requires = "oem")]
    epoch: Option<String>,
}

/// The plant parameter holding the run's start epoch (Julian date, UTC).
const START_EPOCH_JD: &str = "start_epoch_jd";
/// Largest difference between --epoch and plant.start_epoch_jd taken as the same epoch [s]
/// (a Julian date in an f64 resolves about 40 µs).
const EPOCH_AGREEMENT: f64 = 1e-3;

/// The OEM start epoch: `--epoch`, else the scenario's plant.start_epoch_jd; refuses none, and
/// an `--epoch` that contradicts the epoch the plant runs at.
fn oem_start(epoch: Option<&str>, sc: &Scenario) -> Result<StartEpoch, String> {
    let plant = match sc.plant.get(START_EPOCH_JD) {
        None => None,
        Some(Value::Bool(_)) => return Err(format!("plant.{START_EPOCH_JD} must be a Julian date (a Real)")),
        Some(v) => Some(
            StartEpoch::from_julian_date_utc(v.as_f64())
                .map_err(|e| format!("plant.{START_EPOCH_JD}: {e}"))?,
        ),
    };
    match (epoch, plant) {
        (Some(text), plant) => {
            let e = StartEpoch::parse(text).map_err(|e| format!("--epoch: {e}"))?;
            if let Some(p) = plant {
                let d = (e.epoch() - p.epoch()).to_seconds();
                if d.abs() > EPOCH_AGREEMENT {
                    return Err(format!(
                        "--epoch {text} is {d} s from the scenario's plant.{START_EPOCH_JD} = {} ({}), the epoch \
                         the plant runs at; drop --epoch or change plant.{START_EPOCH_JD} (--set plant.{START_EPOCH_JD}=...)",
                        p.julian_date_utc(0.0),
                        cosim::oem::epoch_text(p.epoch())
                    ));
                }
            }
            Ok(e)
        }
        (None, Some(p)) => Ok(p),
        (None, None) => Err(format!(
            "--oem needs an absolute start epoch: give --epoch <ISO 8601 UTC, e.g. 2026-01-01T00:00:00>, \
             or set plant.{START_EPOCH_JD} (a Julian date, UTC) in the scenario or with --set plant.{START_EPOCH_JD}=..."
        )),
    }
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
    // Before the run: a missing or contradictory epoch is refused without simulating.
    let start = if args.oem { Some(oem_start(args.epoch.as_deref(), &sc)?) } else { None };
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
    write!(csv, "t,rho_x,rho_y,rho_z,rhodot_x,rhodot_y,rhodot_z,e_x,e_y,e_z,e_vx,e_vy,e_vz,q_m,f_ct")
        .map_err(io)?;
    // The ECI columns only with --oem: the default CSV keeps the columns of fmpy_master.py's.
    let eci_names = cosim::names(&["r_c", "v_c", "r_d", "v_d"]);
    if start.is_some() {
        write!(csv, ",{}", eci_names.join(",")).map_err(io)?;
    }
    writeln!(csv).map_err(io)?;
    for ((s, x), eci) in r.samples.iter().zip(&r.hill).zip(&r.eci) {
        write!(csv, "{:.6}", s.t).map_err(io)?;
        for v in x.iter().chain(s.e.iter()).chain([s.q_m, s.f_ct].iter()) {
            write!(csv, ",{v:e}").map_err(io)?;
        }
        if start.is_some() {
            for v in eci {
                write!(csv, ",{v:e}").map_err(io)?;
            }
        }
        writeln!(csv).map_err(io)?;
    }
    csv.flush().map_err(io)?;
    if let Some(start) = &start {
        write_oem(&out_dir, start, &sc, &r)?;
    }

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

/// chief.oem and deputy.oem in `out_dir`: the run's samples (the CSV's rows) from `start`.
fn write_oem(
    out_dir: &std::path::Path,
    start: &StartEpoch,
    sc: &Scenario,
    r: &cosim::RunResult,
) -> Result<(), String> {
    let times: Vec<f64> = r.samples.iter().map(|s| s.t).collect();
    let plant_epoch = match sc.plant.get(START_EPOCH_JD) {
        Some(v) => format!("Earth orientation in the run: the plant's {START_EPOCH_JD} = {}.", v.as_f64()),
        None => format!(
            "The scenario sets no plant {START_EPOCH_JD}: the plant's Earth orientation is not tied to this epoch, which labels the states only."
        ),
    };
    let header = vec![
        format!("Lorentz-augmented formation flight, scenario {}: {}", sc.name, sc.description),
        "Written by the lorentz_formation co-simulation master (examples/formation.rs); the samples are"
            .to_string(),
        format!("the rows of trajectory.csv: epoch = {} UTC + t [s].", cosim::oem::epoch_text(start.epoch())),
        plant_epoch,
    ];
    let meta = cosim::oem::frame_comments();
    let created = cosim::oem::now();
    for (name, id, cols, note) in [
        ("CHIEF", "SIM-CHIEF", 0..6, None),
        (
            "DEPUTY",
            "SIM-DEPUTY",
            6..12,
            Some(format!(
                "Impulsive dv: the state at an impulse epoch is the one before the impulse ({} impulses).",
                r.impulse_times.len()
            )),
        ),
    ] {
        let states: Vec<[f64; 6]> =
            r.eci.iter().map(|x| x[cols.clone()].try_into().expect("six values")).collect();
        let mut data = vec!["epoch, x y z [km], x_dot y_dot z_dot [km/s]".to_string()];
        data.extend(note);
        let eph = cosim::oem::Ephemeris {
            object_name: name,
            object_id: id,
            start,
            times: &times,
            states: &states,
            header_comments: &header,
            meta_comments: &meta,
            data_comments: &data,
            created,
        };
        let path = out_dir.join(format!("{}.oem", name.to_lowercase()));
        let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        cosim::oem::write(&mut std::io::BufWriter::new(file), &eph)?;
    }
    Ok(())
}

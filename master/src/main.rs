//! The main job: a formation co-simulation through FMI 2.0 with the Rust master (the `fmi`
//! crate's importer). Runs a scenario file (scenarios/*.toml), open or closed loop, shows a
//! progress bar, streams the trajectory CSV (one row every `--output-every` seconds, default 10;
//! every communication point with 0), computes the metrics online, prints them beside the paper's
//! figures, writes metrics.json and parameters.json, and plots the position error and the
//! specific charge (PNG). With `--oem` also the chief's and the deputy's CCSDS OEM 2.0
//! ephemerides (`chief.oem`, `deputy.oem`, KVN, GCRF, UTC; see `oem.rs`) at the CSV's rows,
//! which then carries the ECI columns too. With `--run K`, run K of the scenario's Monte Carlo
//! dispersions (its parameters a function of the dispersions' seed and K only).
//!
//! `lorentz-formation --scenario scenarios/paper2_sec42_hybrid4_elliptic.toml`

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use lorentz_formation::astro::epoch::StartEpoch;
use lorentz_master::cosim::{self, Interface, Row};
use lorentz_master::metrics::Sample;
use lorentz_master::oem::{self, Ephemeris, OemWriter};
use lorentz_master::output::{Decimation, TrajectoryCsv};
use lorentz_master::scenario::{Scenario, Value};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(name = "lorentz-formation", about = "Lorentz formation co-simulation through FMI 2.0")]
struct Args {
    /// Scenario file.
    #[arg(long, default_value = "scenarios/paper2_sec42_hybrid4_elliptic.toml")]
    scenario: PathBuf,
    /// Folder holding FormationPlant.fmu and HybridLqrController.fmu.
    #[arg(long, default_value = "target/fmu/fmi2")]
    fmu_dir: PathBuf,
    /// Output folder (default results/<scenario name>, with --run K results/<scenario name>/run_K).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's communication step [s].
    #[arg(long)]
    comm_step: Option<f64>,
    /// Override the scenario's horizon [chief orbital periods].
    #[arg(long)]
    orbits: Option<f64>,
    /// Run K of the scenario's [dispersions] (parameters from the dispersions' seed and K only).
    #[arg(long, value_name = "K")]
    run: Option<u64>,
    /// Trajectory rows every this many seconds (and the last one); 0: every communication point.
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS")]
    output_every: f64,
    /// No trajectory.csv.
    #[arg(long)]
    no_trajectory: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// No PNG plots.
    #[arg(long)]
    no_plots: bool,
    /// Override a scenario parameter: `plant.NAME=VALUE` or `controller.NAME=VALUE` (repeatable).
    #[arg(long = "set", value_name = "FMU.NAME=VALUE")]
    overrides: Vec<String>,
    /// Also write chief.oem and deputy.oem (CCSDS OEM 2.0, KVN, GCRF, UTC) at the CSV's rows,
    /// and the chief's and deputy's ECI columns in trajectory.csv. Needs a start epoch: --epoch,
    /// or the scenario's plant.start_epoch_jd.
    #[arg(long, conflicts_with = "no_trajectory")]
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
                        oem::epoch_text(p.epoch())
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

fn main() {
    lorentz_master::log_to_stderr();
    if let Err(e) = run(Args::parse()) {
        match lorentz_master::last_logged_error() {
            Some(fmu) => eprintln!("formation: {e} (last FMU error: {fmu})"),
            None => eprintln!("formation: {e}"),
        }
        std::process::exit(1);
    }
}

/// Most points kept for the plots (the plot thins further).
const PLOT_POINTS: usize = 20_000;

/// The OEM files being written, with the metadata they share.
struct Oem {
    chief: OemWriter<BufWriter<File>>,
    deputy: OemWriter<BufWriter<File>>,
}

impl Oem {
    fn open(out_dir: &Path, start: &StartEpoch, sc: &Scenario, stop: f64) -> Result<Oem, String> {
        let plant_epoch = match sc.plant.get(START_EPOCH_JD) {
            Some(v) => {
                format!("Earth orientation in the run: the plant's {START_EPOCH_JD} = {}.", v.as_f64())
            }
            None => format!(
                "The scenario sets no plant {START_EPOCH_JD}: the plant's Earth orientation is not tied to this epoch, which labels the states only."
            ),
        };
        let header = vec![
            format!("Lorentz-augmented formation flight, scenario {}: {}", sc.name, sc.description),
            "Written by the lorentz_formation co-simulation master (lorentz-formation); the samples are"
                .to_string(),
            format!("the rows of trajectory.csv: epoch = {} UTC + t [s].", oem::epoch_text(start.epoch())),
            plant_epoch,
        ];
        let meta = oem::frame_comments();
        let created = oem::now();
        let open = |name: &str, id: &str, note: Option<&str>| -> Result<OemWriter<BufWriter<File>>, String> {
            let mut data = vec!["epoch, x y z [km], x_dot y_dot z_dot [km/s]".to_string()];
            data.extend(note.map(str::to_string));
            let eph = Ephemeris {
                object_name: name,
                object_id: id,
                start,
                t_first: 0.0,
                t_last: stop,
                header_comments: &header,
                meta_comments: &meta,
                data_comments: &data,
                created,
            };
            let path = out_dir.join(format!("{}.oem", name.to_lowercase()));
            let file = File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            OemWriter::new(BufWriter::new(file), &eph)
        };
        Ok(Oem {
            chief: open("CHIEF", "SIM-CHIEF", None)?,
            deputy: open(
                "DEPUTY",
                "SIM-DEPUTY",
                Some("Impulsive dv: the state at an impulse epoch is the one before the impulse."),
            )?,
        })
    }
}

fn run(args: Args) -> Result<(), String> {
    let mut sc = Scenario::load(&args.scenario)?;
    for o in &args.overrides {
        sc.apply_override(o)?;
    }
    if let Some(orbits) = args.orbits {
        if !(orbits > 0.0 && orbits.is_finite()) {
            return Err(format!("--orbits {orbits}: a positive number of chief periods"));
        }
        sc.orbits = orbits;
    }
    let dispersed = match args.run {
        Some(k) => {
            let starts = cosim::start_values(&args.fmu_dir)?;
            Some(sc.disperse(k, starts).map_err(|e| format!("run {k}: {e}"))?)
        }
        None => None,
    };
    let h = args.comm_step.unwrap_or(sc.comm_step);
    if !(h > 0.0 && h.is_finite()) {
        return Err(format!("--comm-step {h}: a positive number of seconds"));
    }
    // Before the run: a missing or contradictory epoch is refused without simulating.
    let start = if args.oem { Some(oem_start(args.epoch.as_deref(), &sc)?) } else { None };
    let out_dir = args.out.clone().unwrap_or_else(|| {
        let base = PathBuf::from("results").join(&sc.name);
        match args.run {
            Some(k) => base.join(format!("run_{k}")),
            None => base,
        }
    });
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let stop = sc.orbits * sc.chief_period();
    let io = |e: std::io::Error| format!("{}: {e}", out_dir.display());
    // Written before the run too, so a run that fails still records what it was given.
    let write_parameters = |plant: &std::collections::BTreeMap<String, Value>, wall: Option<f64>| {
        let params = serde_json::json!({
            "plant": plant,
            "controller": sc.controller,
            "deputy_offset": sc.deputy_offset,
            "comm_step": h,
            "stop_time": stop,
            "run": args.run,
            "seed": args.run.and(sc.dispersions.as_ref().map(|d| d.seed)),
            "dispersed": dispersed,
            "complete": wall.is_some(),
            "wall_time": wall,
        });
        let text = serde_json::to_string_pretty(&params).map_err(|e| e.to_string())?;
        std::fs::write(out_dir.join("parameters.json"), text).map_err(io)
    };
    write_parameters(&sc.plant, None)?;

    let mut csv = if args.no_trajectory {
        None
    } else {
        let path = out_dir.join("trajectory.csv");
        let file = File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        Some(TrajectoryCsv::new(BufWriter::with_capacity(1 << 16, file), start.is_some()).map_err(io)?)
    };
    let mut oem = match &start {
        Some(s) => Some(Oem::open(&out_dir, s, &sc, stop)?),
        None => None,
    };
    let mut keep = Decimation::new(args.output_every, stop)?;
    let plot_stride = ((stop / h) as usize / PLOT_POINTS).max(1);
    let mut plot: Vec<Sample> = Vec::new();
    let mut row_index = 0usize;
    let mut sink = |r: &Row| -> Result<(), String> {
        if row_index.is_multiple_of(plot_stride) {
            plot.push(r.sample);
        }
        row_index += 1;
        if !keep.keep(r.sample.t) {
            return Ok(());
        }
        if let Some(c) = &mut csv {
            c.row(r).map_err(|e| format!("trajectory.csv: {e}"))?;
        }
        if let Some(o) = &mut oem {
            o.chief.state(r.sample.t, &r.eci[..6])?;
            o.deputy.state(r.sample.t, &r.eci[6..])?;
        }
        Ok(())
    };

    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(1000) };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {percent:>3}% {elapsed_precise} eta {eta}")
            .map_err(|e| e.to_string())?,
    );
    let started = std::time::Instant::now();
    let mut shown = 0;
    let r = cosim::run_with(Interface::Fmi2, &sc, &args.fmu_dir, h, &mut sink, |t| {
        // The bar in permille, touched only when that changes (it reads the clock).
        let p = (1000.0 * t / stop) as u64;
        if p != shown {
            shown = p;
            bar.set_position(p);
        }
    })?;
    let wall = started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if let Some(c) = csv {
        c.finish().map_err(|e| format!("trajectory.csv: {e}"))?;
    }
    if let Some(o) = oem {
        o.chief.finish()?;
        o.deputy.finish()?;
    }
    if plot.last().is_none_or(|s| s.t != r.last.sample.t) {
        plot.push(r.last.sample);
    }

    println!("scenario        {}: {}", sc.name, sc.description);
    if let (Some(k), Some(d)) = (args.run, &dispersed) {
        let seed = sc.dispersions.as_ref().map_or(0, |d| d.seed);
        println!("run             {k} of the dispersions (seed {seed}): {} values dispersed", d.len());
    }
    println!(
        "horizon         {:.1} s ({} orbits), communication step {h} s, {} steps",
        r.stop, sc.orbits, r.steps
    );
    println!("wall time       {wall:.3} s");
    let last = &r.last.hill;
    println!("final rho_H     [{:.3}, {:.3}, {:.3}] m", last[0], last[1], last[2]);
    write_parameters(&r.plant_parameters, Some(wall))?;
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
            lorentz_master::plot::time_series(
                &out_dir.join("position_error.png"),
                "position error e_H [m]",
                &plot,
                |s| [s.e[0], s.e[1], s.e[2]].to_vec(),
                &["x", "y", "z"],
            )?;
            lorentz_master::plot::time_series(
                &out_dir.join("specific_charge.png"),
                "specific charge q/m [C/kg]",
                &plot,
                |s| vec![s.q_m],
                &["q/m"],
            )?;
        }
    }
    println!("results         {}", out_dir.display());
    Ok(())
}

//! Co-simulation master over the built FMUs, through the `fmi` crate's FMI 2.0 importer.
//!
//! Runs a scenario file (scenarios/*.toml): the plant FMU alone with a constant charge (open
//! loop), or plant + controller in closed loop. Shows a progress bar, writes the trajectory CSV
//! and prints a summary.
//!
//! `cargo run --release --example formation -- --scenario scenarios/plant_open_loop.toml`

use clap::Parser;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use indicatif::{ProgressBar, ProgressStyle};
use lorentz_formation::scenario::{Scenario, Value};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(about = "Closed-loop Lorentz formation co-simulation through FMI 2.0")]
struct Args {
    /// Scenario file.
    #[arg(long, default_value = "scenarios/plant_open_loop.toml")]
    scenario: PathBuf,
    /// Folder holding FormationPlant.fmu (and HybridLqrController.fmu).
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
}

/// One FMU instance with its value references by name.
struct Slave {
    inst: InstanceCS,
    vars: HashMap<String, (u32, char)>,
    _import: Fmi2Import,
}

impl Slave {
    fn load(path: &Path, name: &str) -> Result<Slave, String> {
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let vars = import
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| {
                use fmi::fmi2::schema::ScalarVariableElement as E;
                let ty = match v.elem {
                    E::Real(_) => 'R',
                    E::Integer(_) => 'I',
                    E::Boolean(_) => 'B',
                    _ => '?',
                };
                (v.name.clone(), (v.value_reference, ty))
            })
            .collect();
        let inst =
            import.instantiate_cs(name, false, true).map_err(|e| format!("instantiate {name}: {e}"))?;
        Ok(Slave { inst, vars, _import: import })
    }

    fn vr(&self, name: &str) -> Result<(u32, char), String> {
        self.vars.get(name).copied().ok_or_else(|| format!("no variable {name}"))
    }

    fn vrs(&self, names: &[&str]) -> Result<Vec<u32>, String> {
        names.iter().map(|n| self.vr(n).map(|v| v.0)).collect()
    }

    fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
        let (vr, ty) = self.vr(name)?;
        let r = match (ty, value) {
            ('R', v) => self.inst.set_real(&[vr], &[v.as_f64()]),
            ('I', Value::Int(i)) => self.inst.set_integer(&[vr], &[*i as i32]),
            ('B', Value::Bool(b)) => self.inst.set_boolean(&[vr], &[*b as i32]),
            _ => return Err(format!("{name}: value {value:?} does not match the variable's type")),
        };
        r.map(|_| ()).map_err(|e| format!("set {name}: {e:?}"))
    }

    fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.inst.get_real(vrs, out).map(|_| ()).map_err(|e| format!("get_real: {e:?}"))
    }
}

/// Forwards FMU log messages to stderr.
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

const HILL: [&str; 6] = ["rho_x", "rho_y", "rho_z", "rhodot_x", "rhodot_y", "rhodot_z"];

fn main() {
    let _ = log::set_logger(&StderrLog).map(|_| log::set_max_level(log::LevelFilter::Warn));
    if let Err(e) = run(Args::parse()) {
        eprintln!("formation: {e}");
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<(), String> {
    let sc = Scenario::load(&args.scenario)?;
    let h = args.comm_step.unwrap_or(sc.comm_step);
    let stop = sc.orbits * sc.chief_period();
    let out_dir = args.out.unwrap_or_else(|| PathBuf::from("results").join(&sc.name));
    std::fs::create_dir_all(&out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;

    let mut plant = Slave::load(&args.fmu_dir.join("FormationPlant.fmu"), "plant")?;
    plant.inst.setup_experiment(None, 0.0, Some(stop)).map_err(|e| format!("setup: {e:?}"))?;
    for (k, v) in &sc.plant {
        plant.set(k, v)?;
    }
    plant.set("q_m", &Value::Real(sc.open_loop_q_m))?;
    plant.inst.enter_initialization_mode().map_err(|e| format!("plant init: {e:?}"))?;
    plant.inst.exit_initialization_mode().map_err(|e| format!("plant init: {e:?}"))?;

    let hill_vr = plant.vrs(&HILL)?;
    let n_steps = (stop / h).ceil() as usize;
    let bar = if args.quiet { ProgressBar::hidden() } else { ProgressBar::new(n_steps as u64) };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} steps {elapsed_precise} eta {eta}").unwrap(),
    );
    let csv_path = out_dir.join("trajectory.csv");
    let mut csv = std::io::BufWriter::new(std::fs::File::create(&csv_path).map_err(|e| e.to_string())?);
    writeln!(csv, "t,{}", HILL.join(",")).map_err(|e| e.to_string())?;
    let mut x = [0.0; 6];
    let started = std::time::Instant::now();
    let mut t = 0.0;
    for k in 0..n_steps {
        plant.get_reals(&hill_vr, &mut x)?;
        writeln!(csv, "{t:.6},{}", x.map(|v| format!("{v:.9e}")).join(",")).map_err(|e| e.to_string())?;
        let step = h.min(stop - t);
        plant.inst.do_step(t, step, true).map_err(|e| format!("plant doStep at t = {t}: {e:?}"))?;
        t = if k + 1 == n_steps { stop } else { t + step };
        bar.inc(1);
    }
    plant.get_reals(&hill_vr, &mut x)?;
    writeln!(csv, "{t:.6},{}", x.map(|v| format!("{v:.9e}")).join(",")).map_err(|e| e.to_string())?;
    csv.flush().map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    plant.inst.terminate().map_err(|e| format!("terminate: {e:?}"))?;
    println!("scenario      {} ({})", sc.name, sc.description);
    println!("horizon       {stop:.1} s ({} orbits), communication step {h} s, {n_steps} steps", sc.orbits);
    println!("wall time     {:.3} s", started.elapsed().as_secs_f64());
    println!("final rho_H   [{:.3}, {:.3}, {:.3}] m", x[0], x[1], x[2]);
    println!("final rhodot  [{:.6}, {:.6}, {:.6}] m/s", x[3], x[4], x[5]);
    println!("trajectory    {}", csv_path.display());
    Ok(())
}

//! Propagates the formation plant with the Rust core directly (no FMU, no C ABI) and prints the
//! outputs on a communication grid as CSV, the reference the Python FMU tests compare against.
//!
//! The plant is driven through `ModelSlave<PlantModel>`, the very object the FMI layers wrap:
//! parameters and inputs are set by their FMU variable names (value references come from the
//! plant's variable table), then `initialize(0)` and one `do_step(t, h)` per communication step.
//!
//! Usage:
//!   cargo run --release --example core_propagate -- --step H --stop T [--set name=value]...
//!       [--outputs name,name,...]
//!
//! - `--set name=value`: any parameter or input of the FMU (`chief_a`, `enable_J2=0`,
//!   `integrator=1`, `rk4_step=0.1`, `q_m=1e-4`, ...); Booleans take 0/1 or false/true.
//! - `--outputs`: the output columns (FMU variable names); default rho, rhodot, r_c, v_c.
//!
//! The grid is the one fmpy uses: t_k = k H (k = 0..n, n = round(T / H)), each step from t_k to
//! t_{k+1} with h = t_{k+1} - t_k. Values are printed with 17 significant digits.

use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{BaseType, Model, Variable};
use lorentz_formation::fmi::model_description::guid;
use lorentz_formation::fmi::slave::{ModelSlave, SetScope, Slave};
use lorentz_formation::models::plant::PlantModel;
use std::io::Write;
use std::process::ExitCode;

const DEFAULT_OUTPUTS: [&str; 12] = [
    "rho_x", "rho_y", "rho_z", "rhodot_x", "rhodot_y", "rhodot_z", "r_c_x", "r_c_y", "r_c_z", "v_c_x",
    "v_c_y", "v_c_z",
];

fn lookup(name: &str) -> Result<(u32, &'static Variable<PlantModel>), String> {
    PlantModel::variables()
        .iter()
        .enumerate()
        .find(|(_, v)| v.name == name)
        .map(|(i, v)| (i as u32, v))
        .ok_or_else(|| format!("no variable named {name} in the plant FMU"))
}

fn set(slave: &mut ModelSlave<PlantModel>, name: &str, value: &str) -> Result<(), String> {
    let (vr, v) = lookup(name)?;
    if !v.causality.is_settable() {
        return Err(format!("{name} is computed by the model and cannot be set"));
    }
    let scope = SetScope::ParametersAndInputs;
    match v.base_type() {
        BaseType::Real => {
            let x: f64 = value.trim().parse().map_err(|e| format!("{name}={value}: {e}"))?;
            slave.set_reals(&[vr], &[x], scope).map_err(|e| e.to_string())
        }
        BaseType::Integer => {
            let x: i64 = value.trim().parse().map_err(|e| format!("{name}={value}: {e}"))?;
            slave.set_ints(&[vr], &[x], BaseType::Integer, scope).map_err(|e| e.to_string())
        }
        BaseType::Boolean => {
            let x = match value.trim() {
                "1" | "true" => 1,
                "0" | "false" => 0,
                other => return Err(format!("{name}={other}: a Boolean takes 0/1 or false/true")),
            };
            slave.set_ints(&[vr], &[x], BaseType::Boolean, scope).map_err(|e| e.to_string())
        }
    }
}

fn get(slave: &mut ModelSlave<PlantModel>, vr: u32, ty: BaseType) -> Result<f64, String> {
    let r = match ty {
        BaseType::Real => {
            let mut x = [0.0];
            slave.get_reals(&[vr], &mut x).map(|_| x[0])
        }
        other => {
            let mut x = [0];
            slave.get_ints(&[vr], &mut x, other).map(|_| x[0] as f64)
        }
    };
    r.map_err(|e| e.to_string())
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut step = None;
    let mut stop = None;
    let mut sets: Vec<(String, String)> = Vec::new();
    let mut outputs: Vec<String> = DEFAULT_OUTPUTS.iter().map(|s| s.to_string()).collect();
    while let Some(a) = args.next() {
        let mut value = |what: &str| args.next().ok_or_else(|| format!("{what} needs a value"));
        match a.as_str() {
            "--step" => step = Some(value("--step")?.parse::<f64>().map_err(|e| format!("--step: {e}"))?),
            "--stop" => stop = Some(value("--stop")?.parse::<f64>().map_err(|e| format!("--stop: {e}"))?),
            "--set" => {
                let kv = value("--set")?;
                let (k, v) = kv.split_once('=').ok_or_else(|| format!("--set {kv}: expected name=value"))?;
                sets.push((k.trim().to_string(), v.to_string()));
            }
            "--outputs" => {
                outputs = value("--outputs")?
                    .split(',')
                    .map(|s| s.trim().to_string())
                    .filter(|s| !s.is_empty())
                    .collect()
            }
            "-h" | "--help" => {
                println!("usage: core_propagate --step H --stop T [--set name=value]... [--outputs a,b,...]");
                return Ok(());
            }
            other => return Err(format!("unknown argument {other}")),
        }
    }
    let step = step.ok_or("--step H is required")?;
    let stop = stop.ok_or("--stop T is required")?;
    if !(step > 0.0 && step.is_finite() && stop >= 0.0 && stop.is_finite()) {
        return Err(format!("--step {step} must be positive and --stop {stop} non-negative"));
    }

    let mut slave = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    for (k, v) in &sets {
        set(&mut slave, k, v)?;
    }
    let columns: Vec<(u32, BaseType)> =
        outputs.iter().map(|n| lookup(n).map(|(vr, v)| (vr, v.base_type()))).collect::<Result<_, _>>()?;

    let t0 = 0.0;
    slave.initialize(t0, None, &NoLog).map_err(|e| e.to_string())?;
    let n = (stop / step).round() as u64;

    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    let io = |e: std::io::Error| e.to_string();
    write!(out, "time").map_err(io)?;
    for name in &outputs {
        write!(out, ",{name}").map_err(io)?;
    }
    writeln!(out).map_err(io)?;
    let mut t = t0;
    for k in 0..=n {
        if k > 0 {
            let t_next = t0 + k as f64 * step;
            slave.do_step(t, t_next - t, &NoLog).map_err(|e| format!("step at t = {t} s: {e}"))?;
            t = t_next;
        }
        write!(out, "{t:.17e}").map_err(io)?;
        for &(vr, ty) in &columns {
            write!(out, ",{:.17e}", get(&mut slave, vr, ty)?).map_err(io)?;
        }
        writeln!(out).map_err(io)?;
    }
    out.flush().map_err(io)?;
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("core_propagate: {e}");
            ExitCode::FAILURE
        }
    }
}

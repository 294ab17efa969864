//! The co-simulation master shared by the `formation` example and the closed-loop tests: loads
//! the FMUs with the `fmi` crate's FMI 2.0 importer and runs a scenario, open or closed loop.
//!
//! Closed-loop exchange at each communication point t (the controller has direct feedthrough):
//! plant outputs → controller inputs, controller outputs → plant inputs, then both step from t.
//! The step ends at the controller's next impulse time when that comes first, so every impulse
//! lands on a communication point.

#![allow(dead_code)]

pub mod plot;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use lorentz_formation::metrics::{self, Metrics, Sample};
use lorentz_formation::scenario::{Scenario, Value};
use nalgebra::{Vector3, Vector6};
use std::collections::HashMap;
use std::path::Path;

/// One FMU instance with its value references by name.
pub struct Slave {
    /// The FMI 2.0 instance.
    pub inst: InstanceCS,
    vars: HashMap<String, (u32, char)>,
    _import: Fmi2Import,
}

fn err<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> String + '_ {
    move |e| format!("{what}: {e:?}")
}

impl Slave {
    /// Imports the FMU at `path` and instantiates it.
    pub fn load(path: &Path, name: &str) -> Result<Slave, String> {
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

    /// Value reference and type letter (R, I, B) of a variable.
    pub fn vr(&self, name: &str) -> Result<(u32, char), String> {
        self.vars.get(name).copied().ok_or_else(|| format!("no variable {name}"))
    }

    /// Value references of Real variables by name.
    pub fn vrs(&self, names: &[String]) -> Result<Vec<u32>, String> {
        names.iter().map(|n| self.vr(n).map(|v| v.0)).collect()
    }

    /// Sets a variable from a scenario value, checking the type.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
        let (vr, ty) = self.vr(name)?;
        let r = match (ty, value) {
            ('R', v) => self.inst.set_real(&[vr], &[v.as_f64()]),
            ('I', Value::Int(i)) => self.inst.set_integer(&[vr], &[*i as i32]),
            ('B', Value::Bool(b)) => self.inst.set_boolean(&[vr], &[*b as i32]),
            _ => return Err(format!("{name}: value {value:?} does not match the variable's type")),
        };
        r.map(|_| ()).map_err(err(&format!("set {name}")))
    }

    /// Reads Reals.
    pub fn get(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.inst.get_real(vrs, out).map(|_| ()).map_err(err("get_real"))
    }

    /// Writes Reals.
    pub fn put(&mut self, vrs: &[u32], v: &[f64]) -> Result<(), String> {
        self.inst.set_real(vrs, v).map(|_| ()).map_err(err("set_real"))
    }

    /// Reads one Integer.
    pub fn get_int(&mut self, vr: u32) -> Result<i32, String> {
        let mut v = [0];
        self.inst.get_integer(&[vr], &mut v).map_err(err("get_integer"))?;
        Ok(v[0])
    }

    /// Writes one Integer.
    pub fn put_int(&mut self, vr: u32, v: i32) -> Result<(), String> {
        self.inst.set_integer(&[vr], &[v]).map(|_| ()).map_err(err("set_integer"))
    }

    /// setupExperiment, the parameters, enterInitializationMode.
    pub fn init(
        &mut self,
        stop: f64,
        params: &std::collections::BTreeMap<String, Value>,
    ) -> Result<(), String> {
        self.inst.setup_experiment(None, 0.0, Some(stop)).map_err(err("setup_experiment"))?;
        for (k, v) in params {
            self.set(k, v)?;
        }
        self.inst.enter_initialization_mode().map_err(err("enter_initialization_mode")).map(|_| ())
    }
}

/// `<base>_x, <base>_y, <base>_z` for each base name.
pub fn names(base: &[&str]) -> Vec<String> {
    base.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
}

/// What a run produced.
pub struct RunResult {
    /// One sample per communication point (the last one at the horizon).
    pub samples: Vec<Sample>,
    /// Relative state (ρ_H, ρ̇_H) at each sample.
    pub hill: Vec<[f64; 6]>,
    /// The impulses applied.
    pub impulses: Vec<Vector3<f64>>,
    /// Paper 2's measures (closed loop only).
    pub metrics: Option<Metrics>,
    /// Horizon [s].
    pub stop: f64,
    /// Communication steps taken.
    pub steps: usize,
    /// Chief period [s].
    pub period: f64,
    /// The plant parameters used, with the deputy's initial state as placed.
    pub plant_parameters: std::collections::BTreeMap<String, Value>,
}

/// Runs a scenario from the FMUs in `fmu_dir` with communication step `h`; `progress` is called
/// with the time after every step.
pub fn run(
    sc: &Scenario,
    fmu_dir: &Path,
    h: f64,
    mut progress: impl FnMut(f64),
) -> Result<RunResult, String> {
    let period = sc.chief_period();
    let stop = sc.orbits * period;
    let mut plant = Slave::load(&fmu_dir.join("FormationPlant.fmu"), "plant")?;
    plant.init(stop, &sc.plant)?;
    let plant_out = plant.vrs(&names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]))?;
    let f_l = plant.vrs(&names(&["f_L"]))?;
    let plant_q = plant.vrs(&["q_m".to_string()])?;
    let plant_dv = plant.vrs(&names(&["dv"]))?;
    let plant_count = plant.vr("impulse_count")?.0;
    let mut meas = [0.0; 18];

    let mut ctrl = match &sc.controller {
        Some(params) => {
            let mut c = Slave::load(&fmu_dir.join("HybridLqrController.fmu"), "controller")?;
            c.init(stop, params)?;
            Some(c)
        }
        None => None,
    };
    let ctrl_in = names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
    let mut ctrl_out_names = vec!["q_m".to_string(), "next_impulse_time".to_string(), "J".to_string()];
    ctrl_out_names.extend(names(&["dv", "e_pos", "e_vel"]));
    let (ctrl_in_vr, ctrl_out_vr, ref_vr, ctrl_count) = match &ctrl {
        Some(c) => (
            c.vrs(&ctrl_in)?,
            c.vrs(&ctrl_out_names)?,
            c.vrs(&names(&["rho_ref", "rhodot_ref"]))?,
            c.vr("impulse_count")?.0,
        ),
        None => (vec![], vec![], vec![], 0),
    };

    // Place the deputy on the controller's reference plus the scenario's offset (Sec. 4.1).
    let mut plant_parameters = sc.plant.clone();
    if let Some(c) = &mut ctrl {
        plant.get(&plant_out, &mut meas)?;
        c.put(&ctrl_in_vr, &meas)?;
        let mut r = [0.0; 6];
        c.get(&ref_vr, &mut r)?;
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            for (name, v) in [
                (format!("deputy_rho0_{axis}"), r[k] + sc.deputy_offset[k]),
                (format!("deputy_rhodot0_{axis}"), r[3 + k] + sc.deputy_offset[3 + k]),
            ] {
                plant.set(&name, &Value::Real(v))?;
                plant_parameters.insert(name, Value::Real(v));
            }
        }
    } else {
        plant.put(&plant_q, &[sc.open_loop_q_m])?;
        plant_parameters.insert("q_m".into(), Value::Real(sc.open_loop_q_m));
    }
    plant.inst.exit_initialization_mode().map_err(err("plant exit_initialization_mode"))?;
    if let Some(c) = &mut ctrl {
        c.inst.exit_initialization_mode().map_err(err("controller exit_initialization_mode"))?;
    }

    let mut out = vec![0.0; ctrl_out_vr.len()];
    let capacity = (stop / h).ceil() as usize + 64;
    let mut samples = Vec::with_capacity(capacity);
    let mut hill = Vec::with_capacity(capacity);
    let mut impulses = Vec::new();
    let mut last_count = 0;
    let mut t = 0.0;
    let mut steps = 0;
    let mut cost = 0.0;
    let eps = 1e-9 * stop.max(1.0);
    loop {
        plant.get(&plant_out, &mut meas)?;
        let mut sample = Sample { t, ..Default::default() };
        let mut next_event = f64::INFINITY;
        if let Some(c) = &mut ctrl {
            c.put(&ctrl_in_vr, &meas)?;
            c.get(&ctrl_out_vr, &mut out)?;
            let count = c.get_int(ctrl_count)?;
            sample.q_m = out[0];
            next_event = out[1];
            cost = out[2];
            let dv = Vector3::new(out[3], out[4], out[5]);
            sample.e = Vector6::from_column_slice(&out[6..12]);
            plant.put(&plant_q, &[out[0]])?;
            plant.put(&plant_dv, &out[3..6])?;
            plant.put_int(plant_count, count)?;
            // An impulse commanded at the last point (the horizon) is never applied.
            if count != last_count && t < stop - eps {
                impulses.push(dv);
                last_count = count;
            }
        } else {
            sample.q_m = sc.open_loop_q_m;
        }
        let mut f = [0.0; 3];
        plant.get(&f_l, &mut f)?;
        sample.f_ct = Vector3::from(f).norm();
        samples.push(sample);
        hill.push(meas[..6].try_into().expect("six values"));
        if t >= stop - eps {
            break;
        }
        let mut step = h.min(stop - t);
        if next_event > t + eps && next_event < t + step - eps {
            step = next_event - t;
        }
        plant.inst.do_step(t, step, true).map_err(|e| format!("plant doStep at t = {t}: {e:?}"))?;
        if let Some(c) = &mut ctrl {
            c.inst.do_step(t, step, true).map_err(|e| format!("controller doStep at t = {t}: {e:?}"))?;
        }
        t += step;
        if (t - stop).abs() < eps {
            t = stop;
        }
        steps += 1;
        progress(t);
    }
    plant.inst.terminate().map_err(err("plant terminate"))?;
    if let Some(c) = &mut ctrl {
        c.inst.terminate().map_err(err("controller terminate"))?;
    }
    let metrics = ctrl.is_some().then(|| metrics::compute(&samples, &impulses, cost, period));
    Ok(RunResult { samples, hill, impulses, metrics, stop, steps, period, plant_parameters })
}

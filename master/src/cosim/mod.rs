//! The co-simulation master shared by the `formation` example, the closed-loop tests and the
//! FMI-version benchmark: loads the FMUs with the `fmi` crate's FMI 2.0 or FMI 3.0 importer and
//! runs a scenario, open or closed loop. One loop serves both versions, over [`Instance`].
//!
//! Closed-loop exchange at each communication point t (the controller has direct feedthrough):
//! plant outputs → controller inputs, controller outputs (q_m, dv, impulse_count) → plant inputs.
//!
//! Step protocol (FMI 2, and FMI 3 without event mode): both FMUs step from t; the step ends at
//! the controller's `next_impulse_time` output when that comes first, so every impulse lands on a
//! communication point, where the plant applies it at the start of its next step.
//!
//! Event protocol (FMI 3 with eventModeUsed and earlyReturnAllowed, docs: notes/fmi3_spec.md):
//! Event Mode after initialization and an event iteration at t = 0; then at every point the
//! controller steps first by h and returns early at an impulse time, the plant steps to where the
//! controller stopped, and when either asks for event handling both enter Event Mode, iterate
//! (exchange, controller then plant fmi3UpdateDiscreteStates, until neither needs another
//! update) and go back to Step Mode. The plant applies the impulse as a state jump in the event
//! iteration.

pub mod instance;

use crate::dispersions::Target;
use crate::metrics::{Accumulator, Metrics, Sample};
use crate::scenario::{Scenario, Value};
pub use instance::{Fmi2Instance, Fmi3Instance, Instance, StepOutcome};
use nalgebra::{Vector3, Vector6};
use std::collections::BTreeMap;
use std::path::Path;

/// One FMU instance with its value references by name.
pub struct Slave<I: Instance = Fmi2Instance> {
    /// The importer's instance.
    pub inst: I,
    name: String,
    vars: instance::Variables,
    _import: I::Import,
}

impl Slave<Fmi2Instance> {
    /// Imports the FMI 2.0 FMU at `path` and instantiates it for co-simulation.
    pub fn load(path: &Path, name: &str) -> Result<Self, String> {
        Self::open(path, name, false)
    }
}

impl Slave<Fmi3Instance> {
    /// Imports the FMI 3.0 FMU at `path` and instantiates it for co-simulation, with
    /// eventModeUsed = earlyReturnAllowed = `event_mode`.
    pub fn load3(path: &Path, name: &str, event_mode: bool) -> Result<Self, String> {
        Self::open(path, name, event_mode)
    }
}

impl<I: Instance> Slave<I> {
    /// Imports the FMU at `path` and instantiates it (`event_mode`: FMI 3 only).
    pub fn open(path: &Path, name: &str, event_mode: bool) -> Result<Self, String> {
        let (inst, import, vars) = I::open(path, name, event_mode)?;
        Ok(Slave { inst, name: name.to_string(), vars, _import: import })
    }

    /// Value reference and type letter (R, I, B) of a variable.
    pub fn vr(&self, name: &str) -> Result<(u32, char), String> {
        self.vars.get(name).copied().ok_or_else(|| format!("{}: no variable {name}", self.name))
    }

    /// Value references of Real variables by name.
    pub fn vrs(&self, names: &[String]) -> Result<Vec<u32>, String> {
        names.iter().map(|n| self.vr(n).map(|v| v.0)).collect()
    }

    /// Prefixes an error with the instance name and the call (allocates on the error path only).
    fn ctx<'s>(&'s self, what: &'s str) -> impl Fn(String) -> String + 's {
        move |e| format!("{} {what}: {e}", self.name)
    }

    /// Sets a variable from a scenario value, checking the type.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<(), String> {
        let (vr, ty) = self.vr(name)?;
        let r = match (ty, value) {
            ('R', v) => self.inst.set_f64(&[vr], &[v.as_f64()]),
            ('I', Value::Int(i)) => self.inst.set_i64(vr, *i),
            ('B', Value::Bool(b)) => self.inst.set_bool(vr, *b),
            _ => return Err(format!("{name}: value {value:?} does not match the variable's type")),
        };
        r.map_err(|e| format!("{} set {name}: {e}", self.name))
    }

    /// Reads Reals.
    pub fn get(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.inst.get_f64(vrs, out).map_err(self.ctx("get"))
    }

    /// Writes Reals.
    pub fn put(&mut self, vrs: &[u32], v: &[f64]) -> Result<(), String> {
        self.inst.set_f64(vrs, v).map_err(self.ctx("set"))
    }

    /// Reads one Integer.
    pub fn get_int(&mut self, vr: u32) -> Result<i64, String> {
        self.inst.get_i64(vr).map_err(self.ctx("get"))
    }

    /// Writes one Integer.
    pub fn put_int(&mut self, vr: u32, v: i64) -> Result<(), String> {
        self.inst.set_i64(vr, v).map_err(self.ctx("set"))
    }

    /// The experiment (FMI 2: setupExperiment), the parameters, enterInitializationMode.
    pub fn init(&mut self, stop: f64, params: &BTreeMap<String, Value>) -> Result<(), String> {
        self.inst.setup(stop).map_err(self.ctx("setup"))?;
        for (k, v) in params {
            self.set(k, v)?;
        }
        self.inst.enter_initialization(stop).map_err(self.ctx("enter initialization mode"))
    }

    /// exitInitializationMode.
    pub fn exit_init(&mut self) -> Result<(), String> {
        self.inst.exit_initialization().map_err(self.ctx("exit initialization mode"))
    }

    /// One doStep.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        self.inst.step(t, h).map_err(|e| format!("{} doStep(t = {t}, h = {h}): {e}", self.name))
    }
}

/// `<base>_x, <base>_y, <base>_z` for each base name.
pub fn names(base: &[&str]) -> Vec<String> {
    base.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
}

/// Which importer and protocol a run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    /// FMI 2.0, steps cut at the controller's next impulse time.
    Fmi2,
    /// FMI 3.0 without event mode: the FMI 2 protocol.
    Fmi3StepMode,
    /// FMI 3.0 with eventModeUsed and earlyReturnAllowed: early return at impulse times and an
    /// event iteration there.
    Fmi3EventMode,
}

/// One communication point as the master records it, taken at the point's first exchange
/// (before any impulse there).
#[derive(Clone, Copy, Debug, Default)]
pub struct Row {
    /// Time, error, charge and |f_ct|.
    pub sample: Sample,
    /// Relative state (ρ_H, ρ̇_H) [m, m/s].
    pub hill: [f64; 6],
    /// Chief and deputy ECI states r_c, v_c, r_d, v_d [m, m/s] (the plant's outputs read in the
    /// same exchange as `hill`).
    pub eci: [f64; 12],
}

/// Where a run's rows go as they are produced (a writer, a collector, nothing).
pub type Sink<'a> = &'a mut dyn FnMut(&Row) -> Result<(), String>;

/// What a run produced; the rows went to the run's [`Sink`] (nothing of them is kept).
pub struct RunResult {
    /// The last row (at the horizon).
    pub last: Row,
    /// Rows produced (communication points).
    pub rows: usize,
    /// The impulses commanded (and applied: one commanded at the horizon is never applied).
    pub impulses: Vec<Vector3<f64>>,
    /// Times at which the plant applied an impulse: one entry per increment of its
    /// `impulses_applied` output, at the start of the step in which it incremented (step
    /// protocol) or at the event instant whose iteration incremented it (event protocol).
    pub impulse_times: Vec<f64>,
    /// Paper 2's measures (closed loop only).
    pub metrics: Option<Metrics>,
    /// Horizon [s].
    pub stop: f64,
    /// Communication steps taken.
    pub steps: usize,
    /// Communication steps that ended early (FMI 3 event protocol).
    pub early_returns: usize,
    /// Event iterations run (Event Mode entered, the one after initialization included).
    pub event_iterations: usize,
    /// Chief period [s].
    pub period: f64,
    /// The plant parameters used, with the deputy's initial state as placed.
    pub plant_parameters: BTreeMap<String, Value>,
}

/// Runs a scenario through the FMUs in `fmu_dir` (FMI 2.0 or 3.0 ones, as `interface` says) with
/// communication step `h`; every row goes to `sink` as it is produced, and `progress` is called
/// with the time after every step.
pub fn run_with(
    interface: Interface,
    sc: &Scenario,
    fmu_dir: &Path,
    h: f64,
    sink: Sink,
    progress: impl FnMut(f64),
) -> Result<RunResult, String> {
    match interface {
        Interface::Fmi2 => run_generic::<Fmi2Instance>(sc, fmu_dir, h, false, sink, progress),
        Interface::Fmi3StepMode => run_generic::<Fmi3Instance>(sc, fmu_dir, h, false, sink, progress),
        Interface::Fmi3EventMode => run_generic::<Fmi3Instance>(sc, fmu_dir, h, true, sink, progress),
    }
}

/// [`run_with`] keeping every row (for tests and short runs: memory grows with the run).
pub fn run_traced(
    interface: Interface,
    sc: &Scenario,
    fmu_dir: &Path,
    h: f64,
) -> Result<(RunResult, Vec<Row>), String> {
    let mut rows = Vec::new();
    let r = run_with(
        interface,
        sc,
        fmu_dir,
        h,
        &mut |row| {
            rows.push(*row);
            Ok(())
        },
        |_| {},
    )?;
    Ok((r, rows))
}

/// The start values of the FMI 2.0 FMUs' variables in `fmu_dir` (their modelDescription's), for
/// the nominal of a dispersion the scenario does not set.
pub fn start_values(fmu_dir: &Path) -> Result<impl Fn(&Target) -> Option<Value>, String> {
    let plant = instance::fmi2_start_values(&fmu_dir.join("FormationPlant.fmu"))?;
    let ctrl = instance::fmi2_start_values(&fmu_dir.join("HybridLqrController.fmu"))?;
    Ok(move |t: &Target| match t {
        Target::Plant(n) => plant.get(n).cloned(),
        Target::Controller(n) => ctrl.get(n).cloned(),
        Target::Shared(n) => plant.get(n).cloned(),
        Target::Offset(_) => None,
    })
}

/// Most event iterations at one instant before the master gives up.
const MAX_EVENT_ITERATIONS: usize = 100;

/// The closed loop's wiring and what it has recorded so far.
struct Master<'a, I: Instance> {
    plant: Slave<I>,
    ctrl: Option<Slave<I>>,
    plant_out: Vec<u32>,
    f_l: Vec<u32>,
    /// q_m, dv_x, dv_y, dv_z: set in one call.
    plant_q_dv: Vec<u32>,
    plant_count: u32,
    plant_applied: u32,
    ctrl_in_vr: Vec<u32>,
    ctrl_out_vr: Vec<u32>,
    ctrl_count: u32,
    open_loop_q_m: f64,
    stop: f64,
    eps: f64,
    meas: [f64; 18],
    out: Vec<f64>,
    sink: Sink<'a>,
    acc: Accumulator,
    last: Row,
    rows: usize,
    impulses: Vec<Vector3<f64>>,
    impulse_times: Vec<f64>,
    last_count: i64,
    last_applied: i64,
    next_event: f64,
    /// Half a communication step: the controller's impulse_count changes only when an impulse
    /// fires, at the next_impulse_time it announced (`next_event`, −∞ before the first
    /// exchange), so it is read only from half a step before that (far more than any rounding of
    /// the time, on either side), not at every point.
    half_step: f64,
    /// The impulse_count last set on the plant (None before the first exchange): an input keeps
    /// its value, so it is set again only when it changes.
    plant_count_set: Option<i64>,
}

impl<I: Instance> Master<'_, I> {
    /// The exchange at t; returns the sample of this point (the plant's outputs ρ_H, ρ̇_H, r_c,
    /// v_c, r_d, v_d read in it stay in `meas`).
    fn exchange(&mut self, t: f64) -> Result<Sample, String> {
        self.plant.get(&self.plant_out, &mut self.meas)?;
        let mut sample = Sample { t, ..Default::default() };
        let count_due = t >= self.next_event - self.half_step;
        self.next_event = f64::INFINITY;
        if let Some(c) = &mut self.ctrl {
            c.put(&self.ctrl_in_vr, &self.meas)?;
            c.get(&self.ctrl_out_vr, &mut self.out)?;
            let count = if count_due { c.get_int(self.ctrl_count)? } else { self.last_count };
            // next_impulse_time, q_m, dv, e_pos, e_vel: the controller's value-reference order.
            let out = &self.out;
            self.next_event = out[0];
            sample.q_m = out[1];
            let dv = Vector3::new(out[2], out[3], out[4]);
            sample.e = Vector6::from_column_slice(&out[5..11]);
            self.plant.put(&self.plant_q_dv, &out[1..5])?;
            if self.plant_count_set != Some(count) {
                self.plant.put_int(self.plant_count, count)?;
                self.plant_count_set = Some(count);
            }
            // An impulse commanded at the last point (the horizon) is never applied.
            if count != self.last_count && t < self.stop - self.eps {
                self.impulses.push(dv);
                self.acc.impulse(&dv);
                self.last_count = count;
            }
        } else {
            sample.q_m = self.open_loop_q_m;
        }
        let mut f = [0.0; 3];
        self.plant.get(&self.f_l, &mut f)?;
        sample.f_ct = Vector3::from(f).norm();
        Ok(sample)
    }

    /// Records the sample of the last exchange with its plant outputs (in place in `last`).
    fn record(&mut self, sample: Sample) -> Result<(), String> {
        if self.ctrl.is_some() {
            self.acc.sample(&sample);
        }
        let row = &mut self.last;
        row.sample = sample;
        row.hill.copy_from_slice(&self.meas[..6]);
        row.eci.copy_from_slice(&self.meas[6..]);
        self.rows += 1;
        (self.sink)(&self.last)
    }

    /// Reads the plant's impulse counter; every increment since the last read is an impulse
    /// applied at `at`.
    fn note_applied(&mut self, at: f64) -> Result<(), String> {
        let n = self.plant.get_int(self.plant_applied)?;
        if n < self.last_applied {
            return Err(format!(
                "plant impulses_applied went down from {} to {n} at t = {at}",
                self.last_applied
            ));
        }
        for _ in self.last_applied..n {
            self.impulse_times.push(at);
        }
        self.last_applied = n;
        Ok(())
    }

    /// The event iteration at t (both FMUs in Event Mode); records the first exchange as the
    /// sample of this point.
    fn event_iteration(&mut self, t: f64, record: bool) -> Result<(), String> {
        for k in 0..MAX_EVENT_ITERATIONS {
            let point = self.exchange(t)?;
            if k == 0 && record {
                self.record(point)?;
            }
            let mut again = false;
            let mut slaves: Vec<&mut Slave<I>> = self.ctrl.iter_mut().collect();
            slaves.push(&mut self.plant);
            for s in slaves {
                let d = s
                    .inst
                    .update_discrete_states()
                    .map_err(|e| format!("{} at t = {t}, event iteration {k}: {e}", s.name))?;
                if d.terminate_simulation {
                    return Err(format!("{} asks to terminate at t = {t} (event iteration {k})", s.name));
                }
                again |= d.discrete_states_need_update;
            }
            if !again {
                return self.note_applied(t);
            }
        }
        Err(format!("event iteration at t = {t} did not settle in {MAX_EVENT_ITERATIONS} rounds"))
    }

    /// Both FMUs Step Mode → Event Mode, or back.
    fn switch_mode(&mut self, t: f64, to_event: bool) -> Result<(), String> {
        let mut slaves: Vec<&mut Slave<I>> = self.ctrl.iter_mut().collect();
        slaves.push(&mut self.plant);
        for s in slaves {
            let r = if to_event { s.inst.enter_event_mode() } else { s.inst.enter_step_mode() };
            r.map_err(|e| format!("{} at t = {t}: {e}", s.name))?;
        }
        Ok(())
    }
}

fn run_generic<I: Instance>(
    sc: &Scenario,
    fmu_dir: &Path,
    h: f64,
    event_mode: bool,
    sink: Sink,
    mut progress: impl FnMut(f64),
) -> Result<RunResult, String> {
    let period = sc.chief_period();
    let stop = sc.orbits * period;
    let mut plant = Slave::<I>::open(&fmu_dir.join("FormationPlant.fmu"), "plant", event_mode)?;
    plant.init(stop, &sc.plant)?;
    let plant_out = plant.vrs(&names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]))?;
    let f_l = plant.vrs(&names(&["f_L"]))?;
    let plant_q = plant.vrs(&["q_m".to_string()])?;
    let plant_dv = plant.vrs(&names(&["dv"]))?;
    let plant_count = plant.vr("impulse_count")?.0;
    let plant_applied = plant.vr("impulses_applied")?.0;
    let mut meas = [0.0; 18];

    let mut ctrl = match &sc.controller {
        Some(params) => {
            let mut c = Slave::<I>::open(&fmu_dir.join("HybridLqrController.fmu"), "controller", event_mode)?;
            c.init(stop, params)?;
            Some(c)
        }
        None => None,
    };
    let ctrl_in = names(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
    let mut ctrl_out_names = vec!["next_impulse_time".to_string(), "q_m".to_string()];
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
    plant.exit_init()?;
    if let Some(c) = &mut ctrl {
        c.exit_init()?;
    }

    let mut m = Master {
        plant,
        ctrl,
        plant_out,
        f_l,
        plant_q_dv: [plant_q, plant_dv].concat(),
        plant_count,
        plant_applied,
        ctrl_in_vr,
        out: vec![0.0; ctrl_out_vr.len()],
        ctrl_out_vr,
        ctrl_count,
        open_loop_q_m: sc.open_loop_q_m,
        stop,
        eps: 1e-9 * stop.max(1.0),
        meas,
        sink,
        acc: Accumulator::default(),
        last: Row::default(),
        rows: 0,
        impulses: Vec::new(),
        impulse_times: Vec::new(),
        last_count: 0,
        last_applied: 0,
        next_event: f64::NEG_INFINITY,
        half_step: 0.5 * h,
        plant_count_set: None,
    };
    let eps = m.eps;
    let mut t = 0.0;
    let mut steps = 0;
    let mut early_returns = 0;
    let mut event_iterations = 0;
    if event_mode {
        // Both FMUs are in Event Mode after initialization.
        m.event_iteration(t, true)?;
        event_iterations += 1;
        m.switch_mode(t, false)?;
    }
    let mut sampled = event_mode;
    loop {
        let point = m.exchange(t)?;
        if !sampled {
            m.record(point)?;
        }
        if t >= stop - eps {
            break;
        }
        let mut step = h.min(stop - t);
        if !event_mode && m.next_event > t + eps && m.next_event < t + step - eps {
            step = m.next_event - t;
        }
        let (t_next, events) = if event_mode {
            // The controller first: it returns early at an impulse time; the plant follows it.
            let c = match &mut m.ctrl {
                Some(c) => Some(c.do_step(t, step)?),
                None => None,
            };
            let t_end = match c {
                Some(c) if c.early_return => {
                    early_returns += 1;
                    if !(c.last_successful_time > t && c.last_successful_time < t + step) {
                        return Err(format!(
                            "controller doStep(t = {t}, h = {step}) returned early at lastSuccessfulTime = {}, \
                             outside (t, t + h)",
                            c.last_successful_time
                        ));
                    }
                    c.last_successful_time
                }
                _ => t + step,
            };
            let p = m.plant.do_step(t, t_end - t)?;
            if p.early_return {
                return Err(format!(
                    "plant doStep(t = {t}, h = {}) returned early at {}",
                    t_end - t,
                    p.last_successful_time
                ));
            }
            if c.is_some_and(|c| c.terminate_simulation) || p.terminate_simulation {
                return Err(format!("an FMU asks to terminate in doStep at t = {t}"));
            }
            (t_end, c.is_some_and(|c| c.event_handling_needed) || p.event_handling_needed)
        } else {
            m.plant.do_step(t, step)?;
            if let Some(c) = &mut m.ctrl {
                c.do_step(t, step)?;
            }
            (t + step, false)
        };
        // An impulse applied inside doStep is applied at its start (the counter is read while
        // one is commanded and not yet seen applied).
        if m.last_count != m.last_applied {
            m.note_applied(t)?;
        }
        t = t_next;
        if (t - stop).abs() < eps {
            t = stop;
        }
        steps += 1;
        sampled = false;
        if events {
            m.switch_mode(t, true)?;
            m.event_iteration(t, true)?;
            event_iterations += 1;
            m.switch_mode(t, false)?;
            sampled = true;
        }
        progress(t);
    }
    // Eq. 18's J: the controller's output at the last point, read once there.
    let cost = match &mut m.ctrl {
        Some(c) => {
            let (vr, mut j) = (c.vr("J")?.0, [0.0]);
            c.get(&[vr], &mut j)?;
            j[0]
        }
        None => 0.0,
    };
    m.plant.inst.terminate().map_err(|e| format!("plant: {e}"))?;
    if let Some(c) = &mut m.ctrl {
        c.inst.terminate().map_err(|e| format!("controller: {e}"))?;
    }
    let metrics = m.ctrl.is_some().then(|| m.acc.finish(cost, period));
    Ok(RunResult {
        last: m.last,
        rows: m.rows,
        impulses: m.impulses,
        impulse_times: m.impulse_times,
        metrics,
        stop,
        steps,
        early_returns,
        event_iterations,
        period,
        plant_parameters,
    })
}

//! The tabulated law (B_ct from the design window's `InputTable` in the Riccati pass of eq. 19a
//! and in eq. 20a, only the rows of P that B_ct selects interpolated) against the design and
//! eq. 20a evaluated as written (`HybridLqr::as_written`, `HybridLqr::command_direct`:
//! B_ct(t) from Kepler's equation, the field and the Hill rotation at every stage and point, the
//! whole P):
//! the closed loops of every paper 2 scenario agree within 1e-9 relative in their metrics, and the
//! loop driven here with the tabulated law is the controller FMU model's own (through `ModelSlave`,
//! without the C ABI), so the comparison is about the shipped path.

use lorentz_formation::control::cost::HybridCost;
use lorentz_formation::control::design::{ControllerConfig, Formulation, HorizonMode};
use lorentz_formation::control::hybrid_lqr::HybridLqr;
use lorentz_formation::control::law::{ControlLaw, Measurement};
use lorentz_formation::control::schedule::ImpulseSchedule;
use lorentz_formation::fmi::log::NoLog;
use lorentz_formation::fmi::model::{BaseType, Model};
use lorentz_formation::fmi::model_description::guid;
use lorentz_formation::fmi::slave::{ModelSlave, SetScope, Slave};
use lorentz_formation::models::controller::ControllerModel;
use lorentz_formation::models::plant::PlantModel;
use lorentz_master::metrics::{self, Metrics, Sample};
use lorentz_master::scenario::{Scenario, Value};
use nalgebra::{Vector3, Vector6};
use std::collections::BTreeMap;
use std::path::Path;

fn vr<M: Model>(name: &str) -> u32 {
    M::variables().iter().position(|v| v.name == name).unwrap_or_else(|| panic!("{name}")) as u32
}

fn names(base: &[&str]) -> Vec<String> {
    base.iter().flat_map(|b| ["x", "y", "z"].map(|a| format!("{b}_{a}"))).collect()
}

fn vrs<M: Model>(base: &[&str]) -> Vec<u32> {
    names(base).iter().map(|n| vr::<M>(n)).collect()
}

/// Sets a scenario's parameter table on an instance before its initialization.
fn set_params<M: Model>(slave: &mut ModelSlave<M>, params: &BTreeMap<String, Value>) {
    for (name, value) in params {
        let r = vr::<M>(name);
        let scope = SetScope::ParametersAndInputs;
        match M::variables()[r as usize].base_type() {
            BaseType::Real => slave.set_reals(&[r], &[value.as_f64()], scope),
            ty => slave.set_ints(&[r], &[value.as_f64() as i64], ty, scope),
        }
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// The controller configuration a scenario's parameter table gives.
fn config(params: &BTreeMap<String, Value>) -> ControllerConfig {
    let mut m = ControllerModel::new();
    for (name, value) in params {
        let v = &ControllerModel::variables()[vr::<ControllerModel>(name) as usize];
        assert!(v.set_value(&mut m, value.as_f64()), "{name}");
    }
    m.p.config().expect("valid scenario")
}

/// The single fixed-horizon design of the scenario (all paper 2 scenarios run one horizon), and
/// the same design with eq. 19a's B_ct evaluated at every stage instead of read from the table.
fn design(config: &ControllerConfig) -> (HybridLqr, HybridLqr) {
    let Formulation::Cartesian(c) = config.formulation else { panic!("a paper 2 scenario") };
    let window = config.window(0, &config.schedule(HorizonMode::Fixed));
    let law = c.design(config.nominal_orbit(), &config.gravity, config.field, window, config.grid);
    let written = law.as_written(config.grid);
    (law, written)
}

/// What the controller gives the master at one point.
struct Out {
    q_m: f64,
    dv: [f64; 3],
    count: i64,
    next_impulse: f64,
    cost: f64,
    e_minus: Vector6<f64>,
}

/// A controller in the loop: the FMU model, or the law driven here with the model's bookkeeping.
trait Controller {
    fn exchange(&mut self, t: f64, meas: &[f64; 18]) -> Out;
    fn step(&mut self, t: f64, h: f64);
}

/// The controller FMU model through its `Slave` interface (the tabulated law).
struct Fmu(ModelSlave<ControllerModel>);

impl Controller for Fmu {
    fn exchange(&mut self, _: f64, meas: &[f64; 18]) -> Out {
        let c = &mut self.0;
        let inputs = vrs::<ControllerModel>(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
        c.set_reals(&inputs, meas, SetScope::InputsOnly).unwrap();
        let mut out = [0.0; 12];
        let mut outputs = vec![vr::<ControllerModel>("q_m"), vr::<ControllerModel>("next_impulse_time")];
        outputs.push(vr::<ControllerModel>("J"));
        outputs.extend(vrs::<ControllerModel>(&["dv", "e_pos", "e_vel"]));
        c.get_reals(&outputs, &mut out).unwrap();
        let mut count = [0];
        c.get_ints(&[vr::<ControllerModel>("impulse_count")], &mut count, BaseType::Integer).unwrap();
        Out {
            q_m: out[0],
            next_impulse: out[1],
            cost: out[2],
            dv: [out[3], out[4], out[5]],
            count: count[0],
            e_minus: Vector6::from_column_slice(&out[6..12]),
        }
    }

    fn step(&mut self, t: f64, h: f64) {
        self.0.do_step(t, h, &NoLog).unwrap();
    }
}

/// The law driven directly, with the bookkeeping of the controller model in step mode: the
/// command of eq. 17, 20a–b at each point, the impulse fired and the cost of eq. 18 booked when
/// the step from the point is taken.
struct Direct<'a> {
    law: &'a HybridLqr,
    /// Eq. 20a as written (`command_direct`) instead of the tabulated `command`.
    as_written: bool,
    schedule: ImpulseSchedule,
    window_end: f64,
    fired: usize,
    cost: HybridCost,
    last: Option<(lorentz_formation::control::law::Command, bool)>,
}

impl Controller for Direct<'_> {
    fn exchange(&mut self, t: f64, x: &[f64; 18]) -> Out {
        let v = |k: usize| Vector3::new(x[k], x[k + 1], x[k + 2]);
        let m = Measurement { rho: v(0), rho_dot: v(3), r_c: v(6), v_c: v(9), r_d: v(12), v_d: v(15) };
        assert!(m.usable(false));
        let due = self.schedule.due(self.fired, t);
        let cmd =
            if self.as_written { self.law.command_direct(t, &m, due) } else { self.law.command(t, &m, due) };
        let count = self.fired + due.is_some() as usize;
        self.last = Some((cmd, due.is_some()));
        Out {
            q_m: cmd.q_m,
            dv: [cmd.dv.x, cmd.dv.y, cmd.dv.z],
            count: count as i64,
            next_impulse: self.schedule.time(count).unwrap_or(self.window_end),
            cost: self.cost.total(&cmd, self.law.terminal_cost(&cmd)),
            e_minus: cmd.e_minus,
        }
    }

    fn step(&mut self, _: f64, h: f64) {
        let (cmd, pending) = self.last.take().expect("an exchange before the step");
        self.cost.close_point(&cmd, pending);
        self.fired += pending as usize;
        self.cost.book_step(&cmd, h);
    }
}

/// The plant of the scenario with the deputy at `deputy` (ρ_H0, ρ̇_H0), initialized at t = 0.
fn plant(sc: &Scenario, deputy: Option<[f64; 6]>, stop: f64) -> ModelSlave<PlantModel> {
    let mut p = ModelSlave::<PlantModel>::new(guid::<PlantModel>().into());
    let mut params = sc.plant.clone();
    if let Some(d) = deputy {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            params.insert(format!("deputy_rho0_{axis}"), Value::Real(d[k]));
            params.insert(format!("deputy_rhodot0_{axis}"), Value::Real(d[3 + k]));
        }
    }
    set_params(&mut p, &params);
    p.initialize(0.0, Some(stop), &NoLog).unwrap();
    p
}

/// The closed loop of `sc` at its communication step as the FMI 2 master runs it (steps cut at
/// the next impulse time), the deputy on the reference plus the scenario's offset; its metrics.
fn closed_loop(sc: &Scenario, law: &HybridLqr, ctrl: &mut dyn Controller) -> Metrics {
    let (period, h) = (sc.chief_period(), sc.comm_step);
    let stop = sc.orbits * period;
    let outputs = vrs::<PlantModel>(&["rho", "rhodot", "r_c", "v_c", "r_d", "v_d"]);
    let mut meas = [0.0; 18];
    plant(sc, None, stop).get_reals(&outputs, &mut meas).unwrap();
    let v = |k: usize| Vector3::new(meas[k], meas[k + 1], meas[k + 2]);
    let (rho, rho_dot) = law.reference_state(0.0, &v(6), &v(9));
    let o = sc.deputy_offset;
    let deputy = [0, 1, 2, 3, 4, 5].map(|k| if k < 3 { rho[k] } else { rho_dot[k - 3] } + o[k]);
    let mut p = plant(sc, Some(deputy), stop);
    let (p_q, p_dv, p_n, p_f) = (
        vr::<PlantModel>("q_m"),
        vrs::<PlantModel>(&["dv"]),
        vr::<PlantModel>("impulse_count"),
        vrs::<PlantModel>(&["f_L"]),
    );
    let eps = 1e-9 * stop.max(1.0);
    let (mut t, mut last_count) = (0.0, 0);
    let (mut samples, mut impulses) = (Vec::new(), Vec::new());
    loop {
        p.get_reals(&outputs, &mut meas).unwrap();
        let out = ctrl.exchange(t, &meas);
        p.set_reals(&[p_q], &[out.q_m], SetScope::InputsOnly).unwrap();
        p.set_reals(&p_dv, &out.dv, SetScope::InputsOnly).unwrap();
        p.set_ints(&[p_n], &[out.count], BaseType::Integer, SetScope::InputsOnly).unwrap();
        if out.count != last_count && t < stop - eps {
            impulses.push(Vector3::from(out.dv));
            last_count = out.count;
        }
        let mut f = [0.0; 3];
        p.get_reals(&p_f, &mut f).unwrap();
        samples.push(Sample { t, e: out.e_minus, q_m: out.q_m, f_ct: Vector3::from(f).norm() });
        if t >= stop - eps {
            return metrics::compute(&samples, &impulses, out.cost, period);
        }
        let mut step = h.min(stop - t);
        if out.next_impulse > t + eps && out.next_impulse < t + step - eps {
            step = out.next_impulse - t;
        }
        p.do_step(t, step, &NoLog).unwrap();
        ctrl.step(t, step);
        t += step;
        if (t - stop).abs() < eps {
            t = stop;
        }
    }
}

/// The scalar metrics compared (J, the RMS figures, Δv per orbit, the maxima).
fn figures(m: &Metrics) -> [(&'static str, f64); 10] {
    [
        ("J", m.cost),
        ("rms_charge", m.rms_charge),
        ("rms_lorentz", m.rms_lorentz),
        ("impulse_rms", m.impulse_rms),
        ("rms_position", m.rms_position),
        ("rms_velocity", m.rms_velocity),
        ("dv_per_orbit", m.dv_per_orbit),
        ("max_charge", m.max_charge),
        ("max_position_norm", m.max_position_norm),
        ("impulses", m.impulses as f64),
    ]
}

/// Largest relative difference of the figures (an exact zero on both sides counts 0).
fn largest_change(a: &Metrics, b: &Metrics) -> (f64, &'static str) {
    figures(a)
        .iter()
        .zip(figures(b))
        .map(|(&(name, x), (_, y))| {
            let d = if x == y { 0.0 } else { (x - y).abs() / y.abs().max(x.abs()) };
            (d, name)
        })
        .fold((0.0, ""), |m, d| if d.0 > m.0 { d } else { m })
}

/// Every paper 2 scenario: the tabulated closed loop (as the FMU model runs it) against eq. 20a as
/// written, within 1e-9 relative in every metric; and the loop driven here with the tabulated law
/// equals the FMU model's to rounding (1e-12), so the loop itself mirrors the model.
#[test]
fn paper2_scenarios_keep_their_metrics() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("master/ is in the workspace")
        .join("scenarios");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with("paper2_"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "{files:?}");
    let results: Vec<(String, f64, f64)> = std::thread::scope(|s| {
        let chunks: Vec<Vec<_>> = [0, 1].map(|j| files.iter().skip(j).step_by(2).cloned().collect()).into();
        let handles: Vec<_> = chunks
            .into_iter()
            .map(|chunk| {
                s.spawn(move || {
                    chunk
                        .iter()
                        .map(|path| {
                            let sc = Scenario::load(path).unwrap();
                            let params = sc.controller.clone().expect("closed loop");
                            let config = config(&params);
                            let (law, written) = design(&config);
                            assert!(law.input_table.is_some(), "{}: no input table", sc.name);
                            let direct = |law, as_written| Direct {
                                law,
                                as_written,
                                schedule: config.schedule(HorizonMode::Fixed),
                                window_end: config.horizon(),
                                fired: 0,
                                cost: HybridCost::default(),
                                last: None,
                            };
                            let before = closed_loop(&sc, &written, &mut direct(&written, true));
                            let after = closed_loop(&sc, &law, &mut direct(&law, false));
                            let mut fmu = ModelSlave::<ControllerModel>::new(guid::<ControllerModel>().into());
                            set_params(&mut fmu, &params);
                            let stop = sc.orbits * sc.chief_period();
                            fmu.initialize(0.0, Some(stop), &NoLog).unwrap();
                            let shipped = closed_loop(&sc, &law, &mut Fmu(fmu));
                            let (change, what) = largest_change(&after, &before);
                            let (mirror, mirror_what) = largest_change(&shipped, &after);
                            eprintln!(
                                "{}: J {:.6e}, RMS position {:.6e} m, dv/orbit {:.6e} m/s, RMS charge {:.6e} C/kg; \
                                 tabulated vs as written: largest relative change {change:.3e} ({what}); \
                                 FMU model vs the loop here {mirror:.3e} ({mirror_what})",
                                sc.name, before.cost, before.rms_position, before.dv_per_orbit, before.rms_charge
                            );
                            assert!(change <= 1e-9, "{}: {what} changed by {change:e}", sc.name);
                            assert!(mirror <= 1e-12, "{}: {mirror_what} differs by {mirror:e}", sc.name);
                            (sc.name.clone(), change, mirror)
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles.into_iter().flat_map(|h| h.join().unwrap()).collect()
    });
    let worst = results.iter().map(|r| r.1).fold(0.0, f64::max);
    eprintln!("largest relative metric change over {} scenarios: {worst:.3e}", results.len());
}

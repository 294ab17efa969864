//! The two kinds of co-simulation instance the master drives (the `fmi` crate's FMI 2.0 and FMI 3.0
//! importers) behind one small trait, so the closed loop is written once.
//!
//! Variable types are reduced to three letters: `R` (FMI 2 Real, FMI 3 Float64), `I` (Integer,
//! Int64) and `B` (Boolean). FMI 2 has no Event Mode: its event calls return an error, and the
//! master never makes them on an FMI 2 instance.

use crate::scenario::Value;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::schema::VariableType;
use fmi::fmi3::{CoSimulation as _, Fmi3Model as _, GetSet as _};
use fmi::traits::FmiImport;
use std::collections::HashMap;
use std::path::Path;

/// The FMI 2.0 co-simulation instance.
pub type Fmi2Instance = fmi::fmi2::instance::InstanceCS;
/// The FMI 3.0 co-simulation instance.
pub type Fmi3Instance = fmi::fmi3::instance::InstanceCS;

/// What a doStep reported (FMI 2: a full step, never an event).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    /// The FMU needs Event Mode at the end of this step.
    pub event_handling_needed: bool,
    /// The FMU asks to stop the simulation.
    pub terminate_simulation: bool,
    /// The step ended before t + h.
    pub early_return: bool,
    /// Where the step ended (t + h unless it returned early).
    pub last_successful_time: f64,
}

/// What an fmi3UpdateDiscreteStates reported.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscreteOutcome {
    /// Another event iteration is needed at this instant.
    pub discrete_states_need_update: bool,
    /// The FMU asks to stop the simulation.
    pub terminate_simulation: bool,
    /// A continuous state jumped.
    pub values_of_continuous_states_changed: bool,
    /// The next time event, if any.
    pub next_event_time: Option<f64>,
}

/// Variable table of an imported FMU: name → (value reference, type letter).
pub type Variables = HashMap<String, (u32, char)>;

/// One co-simulation instance, FMI 2 or FMI 3.
pub trait Instance: Sized {
    /// The import that owns the unpacked FMU (kept alive as long as the instance).
    type Import;
    /// "FMI 2.0" or "FMI 3.0", for messages.
    const VERSION: &'static str;

    /// Unpacks, reads the model description and instantiates for co-simulation.
    fn open(path: &Path, name: &str, event_mode: bool) -> Result<(Self, Self::Import, Variables), String>;
    /// Reads Reals / Float64s.
    fn get_f64(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String>;
    /// Writes Reals / Float64s.
    fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String>;
    /// Reads one Integer / Int64.
    fn get_i64(&mut self, vr: u32) -> Result<i64, String>;
    /// Writes one Integer / Int64.
    fn set_i64(&mut self, vr: u32, value: i64) -> Result<(), String>;
    /// Writes one Boolean.
    fn set_bool(&mut self, vr: u32, value: bool) -> Result<(), String>;
    /// Before the parameters are set (FMI 2: fmi2SetupExperiment; FMI 3: nothing).
    fn setup(&mut self, stop: f64) -> Result<(), String>;
    /// Enters Initialization Mode (FMI 3 passes the experiment here).
    fn enter_initialization(&mut self, stop: f64) -> Result<(), String>;
    /// Exits Initialization Mode (FMI 3 with event mode: into Event Mode).
    fn exit_initialization(&mut self) -> Result<(), String>;
    /// One communication step from t of size h.
    fn step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String>;
    /// Step Mode → Event Mode.
    fn enter_event_mode(&mut self) -> Result<(), String>;
    /// One event iteration of this FMU.
    fn update_discrete_states(&mut self) -> Result<DiscreteOutcome, String>;
    /// Event Mode → Step Mode.
    fn enter_step_mode(&mut self) -> Result<(), String>;
    /// Terminates.
    fn terminate(&mut self) -> Result<(), String>;
}

fn err<E: std::fmt::Debug>(what: &str) -> impl Fn(E) -> String + '_ {
    move |e| format!("{what}: {e:?}")
}

/// The start values in an FMI 2.0 FMU's modelDescription.xml by variable name.
pub fn fmi2_start_values(path: &Path) -> Result<HashMap<String, Value>, String> {
    use fmi::fmi2::schema::ScalarVariableElement as E;
    let import: Fmi2Import = fmi::import::from_path(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(import
        .model_description()
        .model_variables
        .variables
        .iter()
        .filter_map(|v| {
            let start = match &v.elem {
                E::Real(r) => r.start.map(Value::Real),
                E::Integer(i) => i.start.map(|i| Value::Int(i.into())),
                E::Boolean(b) => b.start.map(Value::Bool),
                _ => None,
            }?;
            Some((v.name.clone(), start))
        })
        .collect())
}

impl Instance for Fmi2Instance {
    type Import = Fmi2Import;
    const VERSION: &'static str = "FMI 2.0";

    fn open(path: &Path, name: &str, event_mode: bool) -> Result<(Self, Fmi2Import, Variables), String> {
        if event_mode {
            return Err(format!("{}: FMI 2.0 co-simulation has no Event Mode", path.display()));
        }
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
        Ok((inst, import, vars))
    }

    fn get_f64(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.get_real(vrs, out).map(|_| ()).map_err(err("get_real"))
    }

    fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.set_real(vrs, values).map(|_| ()).map_err(err("set_real"))
    }

    fn get_i64(&mut self, vr: u32) -> Result<i64, String> {
        let mut v = [0];
        self.get_integer(&[vr], &mut v).map_err(err("get_integer"))?;
        Ok(v[0].into())
    }

    fn set_i64(&mut self, vr: u32, value: i64) -> Result<(), String> {
        let v =
            i32::try_from(value).map_err(|_| format!("set_integer: {value} does not fit an fmi2Integer"))?;
        self.set_integer(&[vr], &[v]).map(|_| ()).map_err(err("set_integer"))
    }

    fn set_bool(&mut self, vr: u32, value: bool) -> Result<(), String> {
        self.set_boolean(&[vr], &[value as i32]).map(|_| ()).map_err(err("set_boolean"))
    }

    fn setup(&mut self, stop: f64) -> Result<(), String> {
        self.setup_experiment(None, 0.0, Some(stop)).map(|_| ()).map_err(err("setup_experiment"))
    }

    fn enter_initialization(&mut self, _stop: f64) -> Result<(), String> {
        self.enter_initialization_mode().map(|_| ()).map_err(err("enter_initialization_mode"))
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        self.exit_initialization_mode().map(|_| ()).map_err(err("exit_initialization_mode"))
    }

    fn step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        self.do_step(t, h, true).map_err(err("doStep"))?;
        Ok(StepOutcome {
            event_handling_needed: false,
            terminate_simulation: false,
            early_return: false,
            last_successful_time: t + h,
        })
    }

    fn enter_event_mode(&mut self) -> Result<(), String> {
        Err("FMI 2.0 co-simulation has no Event Mode".into())
    }

    fn update_discrete_states(&mut self) -> Result<DiscreteOutcome, String> {
        Err("FMI 2.0 co-simulation has no Event Mode".into())
    }

    fn enter_step_mode(&mut self) -> Result<(), String> {
        Err("FMI 2.0 co-simulation has no Step Mode".into())
    }

    fn terminate(&mut self) -> Result<(), String> {
        fmi::fmi2::instance::Common::terminate(self).map(|_| ()).map_err(err("terminate"))
    }
}

impl Instance for Fmi3Instance {
    type Import = Fmi3Import;
    const VERSION: &'static str = "FMI 3.0";

    /// Instantiates with eventModeUsed = earlyReturnAllowed = `event_mode`.
    fn open(path: &Path, name: &str, event_mode: bool) -> Result<(Self, Fmi3Import, Variables), String> {
        let import: Fmi3Import = fmi::import::from_path(path).map_err(|e| match e {
            // fmi-schema 0.8.0 reads BaseUnit's A and K as `a` and `k` and has no unit,
            // displayUnit, quantity, nominal... on Float64, and refuses unknown attributes.
            fmi::Error::Schema(_) => format!(
                "{}: {e} (the fmi crate's FMI 3.0 schema, fmi-schema 0.8.0, cannot read this \
                 modelDescription.xml)",
                path.display()
            ),
            e => format!("{}: {e}", path.display()),
        })?;
        let vars = import
            .model_description()
            .model_variables
            .iter_abstract()
            .map(|v| {
                let ty = match v.data_type() {
                    VariableType::FmiFloat64 => 'R',
                    VariableType::FmiInt64 => 'I',
                    VariableType::FmiBoolean => 'B',
                    _ => '?',
                };
                (v.name().to_string(), (v.value_reference(), ty))
            })
            .collect();
        let inst = import
            .instantiate_cs(name, false, true, event_mode, event_mode, &[])
            .map_err(|e| format!("instantiate {name} (eventModeUsed = {event_mode}): {e}"))?;
        Ok((inst, import, vars))
    }

    fn get_f64(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), String> {
        self.get_float64(vrs, out).map(|_| ()).map_err(err("fmi3GetFloat64"))
    }

    fn set_f64(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.set_float64(vrs, values).map(|_| ()).map_err(err("fmi3SetFloat64"))
    }

    fn get_i64(&mut self, vr: u32) -> Result<i64, String> {
        let mut v = [0];
        self.get_int64(&[vr], &mut v).map_err(err("fmi3GetInt64"))?;
        Ok(v[0])
    }

    fn set_i64(&mut self, vr: u32, value: i64) -> Result<(), String> {
        self.set_int64(&[vr], &[value]).map(|_| ()).map_err(err("fmi3SetInt64"))
    }

    fn set_bool(&mut self, vr: u32, value: bool) -> Result<(), String> {
        self.set_boolean(&[vr], &[value]).map(|_| ()).map_err(err("fmi3SetBoolean"))
    }

    fn setup(&mut self, _stop: f64) -> Result<(), String> {
        Ok(())
    }

    fn enter_initialization(&mut self, stop: f64) -> Result<(), String> {
        fmi::fmi3::Common::enter_initialization_mode(self, None, 0.0, Some(stop))
            .map(|_| ())
            .map_err(err("fmi3EnterInitializationMode"))
    }

    fn exit_initialization(&mut self) -> Result<(), String> {
        fmi::fmi3::Common::exit_initialization_mode(self)
            .map(|_| ())
            .map_err(err("fmi3ExitInitializationMode"))
    }

    fn step(&mut self, t: f64, h: f64) -> Result<StepOutcome, String> {
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, f64::NAN);
        self.do_step(t, h, true, &mut event, &mut terminate, &mut early, &mut last)
            .map_err(err("fmi3DoStep"))?;
        Ok(StepOutcome {
            event_handling_needed: event,
            terminate_simulation: terminate,
            early_return: early,
            last_successful_time: last,
        })
    }

    fn enter_event_mode(&mut self) -> Result<(), String> {
        fmi::fmi3::Common::enter_event_mode(self).map(|_| ()).map_err(err("fmi3EnterEventMode"))
    }

    fn update_discrete_states(&mut self) -> Result<DiscreteOutcome, String> {
        let mut flags = fmi::EventFlags::default();
        fmi::fmi3::Common::update_discrete_states(self, &mut flags)
            .map_err(err("fmi3UpdateDiscreteStates"))?;
        Ok(DiscreteOutcome {
            discrete_states_need_update: flags.discrete_states_need_update,
            terminate_simulation: flags.terminate_simulation,
            values_of_continuous_states_changed: flags.values_of_continuous_states_changed,
            next_event_time: flags.next_event_time,
        })
    }

    fn enter_step_mode(&mut self) -> Result<(), String> {
        fmi::fmi3::CoSimulation::enter_step_mode(self).map(|_| ()).map_err(err("fmi3EnterStepMode"))
    }

    fn terminate(&mut self) -> Result<(), String> {
        fmi::fmi3::Common::terminate(self).map(|_| ()).map_err(err("fmi3Terminate"))
    }
}

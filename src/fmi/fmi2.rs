//! FMI 2.0 entry points (co-simulation and model exchange): a thin skin over the
//! version-neutral [`Instance`] that translates types and status codes and checks each
//! function's allowed phases in one table.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::abi::{self, Handle, MeVector, slice, slice_mut, with_instance};
use super::instance::{Instance, Interface, Phase};
use super::log::LogSink;
use super::model::BaseType;
use super::status::{ModelError, Status};
use std::ffi::{CString, c_char, c_int, c_uint, c_void};
use std::panic::catch_unwind;

/// fmi2Status.
pub type Fmi2Status = c_int;

/// fmi2CallbackLogger (variadic printf-style).
pub type Logger = unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// fmi2CallbackFunctions.
#[repr(C)]
pub struct CallbackFunctions {
    /// Logger.
    pub logger: Option<Logger>,
    /// allocateMemory (unused: canNotUseMemoryManagementFunctions = true).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// freeMemory (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// stepFinished (unused: no asynchronous steps).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// componentEnvironment passed back to the logger.
    pub component_environment: *mut c_void,
}

/// fmi2EventInfo.
#[repr(C)]
pub struct EventInfo {
    /// newDiscreteStatesNeeded.
    pub new_discrete_states_needed: c_int,
    /// terminateSimulation.
    pub terminate_simulation: c_int,
    /// nominalsOfContinuousStatesChanged.
    pub nominals_changed: c_int,
    /// valuesOfContinuousStatesChanged.
    pub values_changed: c_int,
    /// nextEventTimeDefined.
    pub next_event_time_defined: c_int,
    /// nextEventTime.
    pub next_event_time: f64,
}

/// Allowed phases of each function (FMI 2.0 state machines: co-simulation section 4.2.4, model
/// exchange section 3.2.3; a co-simulation instance never enters event or continuous-time mode).
mod mask {
    use super::Phase::*;
    const INSTANTIATED: u32 = Instantiated as u32;
    const INIT: u32 = Initialization as u32;
    const EVENT: u32 = Event as u32;
    const CT: u32 = ContinuousTime as u32;
    const STEP: u32 = Step as u32;
    const FAILED: u32 = StepFailed as u32;
    const TERMINATED: u32 = Terminated as u32;
    const ERROR: u32 = Error as u32;
    pub const ANY: u32 = INSTANTIATED | INIT | EVENT | CT | STEP | FAILED | TERMINATED | ERROR;
    pub const SETUP_EXPERIMENT: u32 = INSTANTIATED;
    pub const ENTER_INIT: u32 = INSTANTIATED;
    pub const EXIT_INIT: u32 = INIT;
    pub const TERMINATE: u32 = STEP | FAILED | EVENT | CT;
    pub const GET: u32 = INIT | EVENT | CT | STEP | FAILED | TERMINATED | ERROR;
    pub const SET: u32 = INSTANTIATED | INIT | EVENT | CT | STEP;
    pub const DO_STEP: u32 = STEP;
    pub const STATUS: u32 = STEP | FAILED | TERMINATED;
    pub const ENTER_EVENT: u32 = CT;
    pub const NEW_DISCRETE_STATES: u32 = EVENT;
    pub const ENTER_CT: u32 = EVENT;
    pub const COMPLETED_STEP: u32 = CT;
    pub const SET_TIME: u32 = EVENT | CT;
    pub const SET_STATES: u32 = CT;
    pub const GET_STATES: u32 = INIT | EVENT | CT | TERMINATED | ERROR;
}

fn code(s: Status) -> Fmi2Status {
    s as Fmi2Status
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    _resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    logging_on: c_int,
) -> *mut c_void {
    catch_unwind(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: checked non-null; the struct is owned by the master for the instance's life.
        let cb = unsafe { &*functions };
        let name = unsafe { abi::required_str(instance_name, "instanceName") };
        let c_name = CString::new(name.clone().unwrap_or_default()).unwrap_or_default();
        let env = cb.component_environment;
        let callback = cb.logger.map(|logger| -> super::log::Callback {
            Box::new(move |status, category, msg| {
                let cat = CString::new(category).unwrap_or_default();
                let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
                // SAFETY: the logger was supplied by the master for this instance; "%s" keeps any
                // '%' in the message from being read as a format directive.
                unsafe {
                    logger(env, c_name.as_ptr(), code(status), cat.as_ptr(), c"%s".as_ptr(), text.as_ptr())
                };
            })
        });
        let sink = LogSink::new(callback, logging_on != 0);
        let fail = |msg: String| {
            sink.status(Status::Error, &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        match name {
            Err(msg) => return fail(msg),
            Ok(n) if n.trim().is_empty() => return fail("instanceName must be a non-empty string".into()),
            Ok(_) => {}
        }
        let interface = match fmu_type {
            0 => Interface::ModelExchange,
            1 => Interface::CoSimulation,
            _ => {
                return fail(format!(
                    "fmuType {fmu_type} is neither fmi2ModelExchange (0) nor fmi2CoSimulation (1)"
                ));
            }
        };
        let guid = match unsafe { abi::required_str(guid, "fmuGUID") } {
            Ok(g) => g,
            Err(msg) => return fail(msg),
        };
        let Some(slave) = super::registry::instantiate(guid) else {
            return fail(format!("unknown fmuGUID {guid}: the modelDescription does not match this binary"));
        };
        let id = slave.identifier();
        match Instance::new(sink, slave, interface) {
            Ok(inst) => {
                inst.sink.log(
                    Status::Ok,
                    "logEvents",
                    &format!("instantiated {id} for {interface:?} ({guid})"),
                );
                abi::into_raw(inst)
            }
            Err((sink, msg)) => {
                sink.status(Status::Error, &format!("fmi2Instantiate: {msg}"));
                std::ptr::null_mut()
            }
        }
    })
    .unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    unsafe { abi::free(c) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    code(with_instance(c, "fmi2SetDebugLogging", mask::ANY, |h| {
        abi::set_debug_logging(h, logging_on != 0, n, categories)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: *mut c_void,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: c_int,
    stop_time: f64,
) -> Fmi2Status {
    code(with_instance(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |h| {
        h.inst.set_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2EnterInitializationMode", mask::ENTER_INIT, |h| {
        h.inst.phase = Phase::Initialization;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2ExitInitializationMode", mask::EXIT_INIT, |h| {
        h.inst.exit_initialization()?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2Terminate", mask::TERMINATE, |h| {
        h.inst.phase = Phase::Terminated;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2Reset", mask::ANY, |h| {
        h.inst.reset();
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut f64,
) -> Fmi2Status {
    code(with_instance(c, "fmi2GetReal", mask::GET, |h| {
        let (vr, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        h.inst.prepare_for_get()?;
        h.inst.slave.get_reals(vr, out)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const f64,
) -> Fmi2Status {
    code(with_instance(c, "fmi2SetReal", mask::SET, |h| {
        let (vr, vals) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        let scope = h.inst.scope();
        h.inst.slave.set_reals(vr, vals, scope)?;
        Ok(Status::Ok)
    }))
}

/// Values per slave call when fmi2Integer / fmi2Boolean arrays are widened to i64: a stack
/// buffer, so a get or set allocates nothing.
const CHUNK: usize = 32;

fn get_ints(
    c: *mut c_void,
    func: &str,
    ty: BaseType,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    code(with_instance(c, func, mask::GET, |h| {
        let (vr, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        h.inst.prepare_for_get()?;
        let mut buf = [0i64; CHUNK];
        for (vr, out) in vr.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
            let wide = &mut buf[..vr.len()];
            h.inst.slave.get_ints(vr, wide, ty)?;
            for ((o, &v), r) in out.iter_mut().zip(wide.iter()).zip(vr) {
                *o = c_int::try_from(v)
                    .map_err(|_| format!("value {v} of vr {r} does not fit in fmi2Integer"))?;
            }
        }
        Ok(Status::Ok)
    }))
}

fn set_ints(
    c: *mut c_void,
    func: &str,
    ty: BaseType,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    code(with_instance(c, func, mask::SET, |h| {
        let (vr, vals) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        let scope = h.inst.scope();
        let mut buf = [0i64; CHUNK];
        for (vr, vals) in vr.chunks(CHUNK).zip(vals.chunks(CHUNK)) {
            let wide = &mut buf[..vr.len()];
            for (w, &v) in wide.iter_mut().zip(vals) {
                *w = v as i64;
            }
            h.inst.slave.set_ints(vr, wide, ty, scope)?;
        }
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    get_ints(c, "fmi2GetInteger", BaseType::Integer, vr, n, value)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    get_ints(c, "fmi2GetBoolean", BaseType::Boolean, vr, n, value)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetInteger(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    set_ints(c, "fmi2SetInteger", BaseType::Integer, vr, n, value)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    set_ints(c, "fmi2SetBoolean", BaseType::Boolean, vr, n, value)
}

/// This model has no String variables: any value reference is unknown.
fn no_strings(c: *mut c_void, func: &str, allowed: u32, vr: *const c_uint, n: usize) -> Fmi2Status {
    code(with_instance(c, func, allowed, |_| {
        let vr = unsafe { slice(vr, n, "vr") }?;
        match vr.first() {
            Some(r) => {
                Err(format!("unknown String value reference {r}: this model has no String variables").into())
            }
            None => Ok(Status::Ok),
        }
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    no_strings(c, "fmi2GetString", mask::GET, vr, n)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    no_strings(c, "fmi2SetString", mask::SET, vr, n)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> Fmi2Status {
    code(with_instance(c, "fmi2DoStep", mask::DO_STEP, |hd| {
        hd.inst.require(Interface::CoSimulation, "fmi2DoStep")?;
        hd.inst.do_step(t, h)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2CancelStep", mask::DO_STEP, |_| {
        Err("no asynchronous step is pending (canRunAsynchronuously = false)".into())
    }))
}

fn status_query(
    c: *mut c_void,
    func: &str,
    f: impl FnOnce(&Handle) -> Result<Status, ModelError>,
) -> Fmi2Status {
    code(with_instance(c, func, mask::STATUS, |h| f(h)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    status_query(c, "fmi2GetStatus", |h| {
        if kind != 0 {
            return Ok(Status::Discard);
        }
        // fmi2DoStepStatus (no asynchronous steps): complete, or discarded.
        let s = match h.inst.phase {
            Phase::Step => Status::Ok,
            Phase::StepFailed => Status::Discard,
            _ => Status::Error,
        };
        unsafe { abi::write(value, code(s), "value") }?;
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Fmi2Status {
    status_query(c, "fmi2GetRealStatus", |h| {
        if kind != 2 {
            return Ok(Status::Discard);
        }
        // fmi2LastSuccessfulTime.
        unsafe { abi::write(value, h.inst.time, "value") }?;
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    status_query(c, "fmi2GetIntegerStatus", |_| Ok(Status::Discard))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    status_query(c, "fmi2GetBooleanStatus", |_| {
        if kind != 3 {
            return Ok(Status::Discard);
        }
        // fmi2Terminated: the FMU never asks to end the simulation.
        unsafe { abi::write(value, 0, "value") }?;
        Ok(Status::Ok)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    status_query(c, "fmi2GetStringStatus", |_| Ok(Status::Discard))
}

fn unsupported(c: *mut c_void, func: &str, why: &'static str) -> Fmi2Status {
    code(with_instance(c, func, mask::ANY, |_| Err(why.into())))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2SetRealInputDerivatives",
        "input derivatives are not supported (canInterpolateInputs = false)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2GetRealOutputDerivatives",
        "output derivatives are not supported (maxOutputDerivativeOrder = 0)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: *mut c_void,
    _unknown: *const c_uint,
    _nu: usize,
    _known: *const c_uint,
    _nk: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    unsupported(
        c,
        "fmi2GetDirectionalDerivative",
        "directional derivatives are not provided (providesDirectionalDerivative = false)",
    )
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2GetFMUstate", mask::ANY, |h| h.get_state(state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2SetFMUstate", mask::ANY, |h| h.set_state(state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2FreeFMUstate", mask::ANY, |h| h.free_state(state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    code(with_instance(c, "fmi2SerializedFMUstateSize", mask::ANY, |h| h.state_size(state, size)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    code(with_instance(c, "fmi2SerializeFMUstate", mask::ANY, |h| h.serialize(state, bytes as *mut u8, size)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    code(with_instance(c, "fmi2DeSerializeFMUstate", mask::ANY, |h| {
        h.deserialize(bytes as *const u8, size, state)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterEventMode(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2EnterEventMode", mask::ENTER_EVENT, |h| {
        h.inst.phase = Phase::Event;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2NewDiscreteStates(c: *mut c_void, info: *mut EventInfo) -> Fmi2Status {
    code(with_instance(c, "fmi2NewDiscreteStates", mask::NEW_DISCRETE_STATES, |h| {
        if info.is_null() {
            return Err("fmi2EventInfo is a null pointer".into());
        }
        let (update, next) = h.inst.update_discrete_states()?;
        let e = EventInfo {
            new_discrete_states_needed: update.needs_update as c_int,
            terminate_simulation: update.terminate as c_int,
            nominals_changed: 0,
            values_changed: update.state_jumped as c_int,
            next_event_time_defined: next.is_some() as c_int,
            next_event_time: next.unwrap_or(0.0),
        };
        unsafe { abi::write(info, e, "fmi2EventInfo") }?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: *mut c_void) -> Fmi2Status {
    code(with_instance(c, "fmi2EnterContinuousTimeMode", mask::ENTER_CT, |h| {
        h.inst.phase = Phase::ContinuousTime;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
    c: *mut c_void,
    _no_set_prior: c_int,
    enter_event_mode: *mut c_int,
    terminate_simulation: *mut c_int,
) -> Fmi2Status {
    code(with_instance(c, "fmi2CompletedIntegratorStep", mask::COMPLETED_STEP, |_| {
        // No step events: the impulses arrive as input changes, impacts as event indicators.
        unsafe {
            abi::write(enter_event_mode, 0, "enterEventMode")?;
            abi::write(terminate_simulation, 0, "terminateSimulation")?;
        }
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetTime(c: *mut c_void, time: f64) -> Fmi2Status {
    code(with_instance(c, "fmi2SetTime", mask::SET_TIME, |h| {
        h.inst.set_time(time)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetContinuousStates(c: *mut c_void, x: *const f64, nx: usize) -> Fmi2Status {
    code(with_instance(c, "fmi2SetContinuousStates", mask::SET_STATES, |h| {
        h.inst.check_states_len(nx, "x")?;
        let x = unsafe { slice(x, nx, "x") }?;
        h.inst.set_continuous_states(x)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetDerivatives(c: *mut c_void, dx: *mut f64, nx: usize) -> Fmi2Status {
    code(abi::me_vector(c, "fmi2GetDerivatives", mask::GET_STATES, MeVector::Derivatives, dx, nx))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetContinuousStates(c: *mut c_void, x: *mut f64, nx: usize) -> Fmi2Status {
    code(abi::me_vector(c, "fmi2GetContinuousStates", mask::GET_STATES, MeVector::States, x, nx))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
    c: *mut c_void,
    x: *mut f64,
    nx: usize,
) -> Fmi2Status {
    code(abi::me_vector(c, "fmi2GetNominalsOfContinuousStates", mask::GET_STATES, MeVector::Nominals, x, nx))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetEventIndicators(c: *mut c_void, z: *mut f64, nz: usize) -> Fmi2Status {
    code(abi::me_vector(c, "fmi2GetEventIndicators", mask::GET_STATES, MeVector::EventIndicators, z, nz))
}

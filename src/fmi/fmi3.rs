//! FMI 3.0 entry points (co-simulation and model exchange): a thin skin over the
//! version-neutral [`Instance`] that translates types and status codes and checks each
//! function's allowed phases in one table. Event mode and early return carry the models' events
//! (the controller's impulse times, the plant's impulses and impacts).

#![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]

use super::abi::{self, Handle, MeVector, slice, slice_mut, with_instance, write};
use super::instance::{Instance, Interface, Phase};
use super::log::LogSink;
use super::model::BaseType;
use super::status::{ModelError, Status};
use std::ffi::{CString, c_char, c_int, c_void};
use std::panic::catch_unwind;

/// fmi3Status.
pub type Fmi3Status = c_int;
/// fmi3ValueReference.
type Vr = u32;
/// fmi3Boolean passed by value (C `bool`), read as a byte so any non-zero value means true.
type Bool = u8;

/// fmi3LogMessageCallback.
pub type LogMessage = unsafe extern "C" fn(*mut c_void, Fmi3Status, *const c_char, *const c_char);
/// fmi3IntermediateUpdateCallback (never called: no intermediate update).
pub type IntermediateUpdate =
    unsafe extern "C" fn(*mut c_void, f64, Bool, Bool, Bool, Bool, *mut bool, *mut f64);

/// Allowed phases of each function (FMI 3.0 co-simulation state machine, section 4.2).
mod mask {
    use super::Phase::*;
    const INSTANTIATED: u32 = Instantiated as u32;
    const INIT: u32 = Initialization as u32;
    const EVENT: u32 = Event as u32;
    const STEP: u32 = Step as u32;
    const CT: u32 = ContinuousTime as u32;
    const DISCARDED: u32 = StepFailed as u32;
    const TERMINATED: u32 = Terminated as u32;
    const ERROR: u32 = Error as u32;
    pub const ANY: u32 = INSTANTIATED | INIT | EVENT | STEP | CT | DISCARDED | TERMINATED | ERROR;
    pub const ENTER_INIT: u32 = INSTANTIATED;
    pub const EXIT_INIT: u32 = INIT;
    pub const ENTER_EVENT: u32 = STEP | CT;
    pub const UPDATE_DISCRETE: u32 = EVENT;
    pub const ENTER_STEP: u32 = EVENT;
    pub const DO_STEP: u32 = STEP;
    pub const TERMINATE: u32 = STEP | DISCARDED | EVENT | CT;
    pub const GET: u32 = INIT | EVENT | STEP | CT | DISCARDED | TERMINATED | ERROR;
    pub const SET: u32 = INSTANTIATED | INIT | EVENT | STEP | CT;
    pub const ENTER_CT: u32 = EVENT;
    pub const COMPLETED_STEP: u32 = CT;
    pub const SET_TIME: u32 = EVENT | CT;
    pub const SET_STATES: u32 = CT;
    pub const GET_STATES: u32 = INIT | EVENT | CT | TERMINATED | ERROR;
}

fn code(s: Status) -> Fmi3Status {
    s as Fmi3Status
}

#[unsafe(no_mangle)]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

fn sink(env: *mut c_void, log: Option<LogMessage>, logging_on: Bool) -> LogSink {
    let callback = log.map(|log| -> super::log::Callback {
        Box::new(move |status, category, msg| {
            let cat = CString::new(category).unwrap_or_default();
            let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the callback was supplied by the importer for this instance.
            unsafe { log(env, code(status), cat.as_ptr(), text.as_ptr()) };
        })
    });
    LogSink::new(callback, logging_on != 0)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    token: *const c_char,
    _resource_path: *const c_char,
    _visible: Bool,
    logging_on: Bool,
    event_mode_used: Bool,
    early_return_allowed: Bool,
    _required_intermediate: *const Vr,
    n_required_intermediate: usize,
    env: *mut c_void,
    log: Option<LogMessage>,
    _intermediate_update: Option<IntermediateUpdate>,
) -> *mut c_void {
    catch_unwind(|| {
        let sink = sink(env, log, logging_on);
        let func = "fmi3InstantiateCoSimulation";
        if n_required_intermediate > 0 {
            let msg = format!("{n_required_intermediate} intermediate variables requested; this FMU has none (no intermediate update)");
            sink.status(Status::Error, &format!("{func}: {msg}"));
            return None;
        }
        let slave = find_model(&sink, func, instance_name, token)?;
        let mut inst = new_instance(sink, slave, Interface::CoSimulation, "fmi3InstantiateCoSimulation")?;
        inst.event_mode_used = event_mode_used != 0;
        inst.early_return_allowed = early_return_allowed != 0;
        Some(abi::into_raw(inst))
    })
    .ok()
    .flatten()
    .unwrap_or(std::ptr::null_mut())
}

/// The instance, or None after logging why the model refuses this interface.
fn new_instance(
    sink: LogSink,
    slave: Box<dyn super::slave::Slave>,
    interface: Interface,
    func: &str,
) -> Option<Instance> {
    let (id, token) = (slave.identifier(), slave.guid().to_string());
    match Instance::new(sink, slave, interface) {
        Ok(inst) => {
            inst.sink.log(Status::Ok, "logEvents", &format!("instantiated {id} for {interface:?} ({token})"));
            Some(inst)
        }
        Err((sink, msg)) => {
            sink.status(Status::Error, &format!("{func}: {msg}"));
            None
        }
    }
}

/// Checks the common instantiation arguments and finds the model.
fn find_model(
    sink: &LogSink,
    func: &str,
    instance_name: *const c_char,
    token: *const c_char,
) -> Option<Box<dyn super::slave::Slave>> {
    let fail = |msg: String| {
        sink.status(Status::Error, &format!("{func}: {msg}"));
        None
    };
    match unsafe { abi::required_str(instance_name, "instanceName") } {
        Err(msg) => return fail(msg),
        Ok(n) if n.trim().is_empty() => return fail("instanceName must be a non-empty string".into()),
        Ok(_) => {}
    }
    let token = match unsafe { abi::required_str(token, "instantiationToken") } {
        Ok(t) => t,
        Err(msg) => return fail(msg),
    };
    let Some(slave) = super::registry::instantiate(token) else {
        return fail(format!(
            "unknown instantiationToken {token}: the modelDescription does not match this binary"
        ));
    };
    Some(slave)
}

fn refuse_instantiate(env: *mut c_void, log: Option<LogMessage>, func: &str, what: &str) -> *mut c_void {
    let _ = catch_unwind(|| {
        sink(env, log, 1).status(
            Status::Error,
            &format!("{func}: {what} is not supported by this FMU (co-simulation only)"),
        )
    });
    std::ptr::null_mut()
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    instance_name: *const c_char,
    token: *const c_char,
    _resource_path: *const c_char,
    _visible: Bool,
    logging_on: Bool,
    env: *mut c_void,
    log: Option<LogMessage>,
) -> *mut c_void {
    catch_unwind(|| {
        let func = "fmi3InstantiateModelExchange";
        let sink = sink(env, log, logging_on);
        let slave = find_model(&sink, func, instance_name, token)?;
        Some(abi::into_raw(new_instance(sink, slave, Interface::ModelExchange, func)?))
    })
    .ok()
    .flatten()
    .unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: Bool,
    _logging_on: Bool,
    env: *mut c_void,
    log: Option<LogMessage>,
    _clock_update: *const c_void,
    _lock_preemption: *const c_void,
    _unlock_preemption: *const c_void,
) -> *mut c_void {
    refuse_instantiate(env, log, "fmi3InstantiateScheduledExecution", "Scheduled Execution")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeInstance(c: *mut c_void) {
    unsafe { abi::free(c) }
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    c: *mut c_void,
    logging_on: Bool,
    n: usize,
    categories: *const *const c_char,
) -> Fmi3Status {
    code(with_instance(c, "fmi3SetDebugLogging", mask::ANY, |h| {
        abi::set_debug_logging(h, logging_on != 0, n, categories)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    c: *mut c_void,
    _tolerance_defined: Bool,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: Bool,
    stop_time: f64,
) -> Fmi3Status {
    code(with_instance(c, "fmi3EnterInitializationMode", mask::ENTER_INIT, |h| {
        h.inst.set_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))?;
        h.inst.phase = Phase::Initialization;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3ExitInitializationMode(c: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3ExitInitializationMode", mask::EXIT_INIT, |h| {
        h.inst.exit_initialization()?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterEventMode(c: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3EnterEventMode", mask::ENTER_EVENT, |h| {
        if h.inst.interface == Interface::CoSimulation && !h.inst.event_mode_used {
            return Err("the instance was created with eventModeUsed = false".into());
        }
        h.inst.phase = Phase::Event;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    c: *mut c_void,
    discrete_states_need_update: *mut bool,
    terminate_simulation: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> Fmi3Status {
    code(with_instance(c, "fmi3UpdateDiscreteStates", mask::UPDATE_DISCRETE, |h| {
        let outs = [discrete_states_need_update, terminate_simulation, nominals_changed, values_changed];
        if outs.iter().any(|p| p.is_null()) || next_event_time_defined.is_null() || next_event_time.is_null()
        {
            return Err("an output argument is a null pointer".into());
        }
        let (update, next) = h.inst.update_discrete_states()?;
        unsafe {
            write(discrete_states_need_update, update.needs_update, "discreteStatesNeedUpdate")?;
            write(terminate_simulation, update.terminate, "terminateSimulation")?;
            write(nominals_changed, false, "nominalsOfContinuousStatesChanged")?;
            write(values_changed, update.state_jumped, "valuesOfContinuousStatesChanged")?;
            write(next_event_time_defined, next.is_some(), "nextEventTimeDefined")?;
            write(next_event_time, next.unwrap_or(0.0), "nextEventTime")?;
        }
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterStepMode(c: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3EnterStepMode", mask::ENTER_STEP, |h| {
        h.inst.require(Interface::CoSimulation, "fmi3EnterStepMode")?;
        h.inst.phase = Phase::Step;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DoStep(
    c: *mut c_void,
    t: f64,
    step: f64,
    _no_set_prior: Bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    code(with_instance(c, "fmi3DoStep", mask::DO_STEP, |h| {
        if [event_handling_needed, terminate_simulation, early_return].iter().any(|p| p.is_null())
            || last_successful_time.is_null()
        {
            return Err("an output argument is a null pointer".into());
        }
        let out = h.inst.do_step(t, step)?;
        unsafe {
            write(event_handling_needed, out.event_due, "eventHandlingNeeded")?;
            write(terminate_simulation, false, "terminateSimulation")?;
            write(early_return, out.early_return, "earlyReturn")?;
            write(last_successful_time, out.time, "lastSuccessfulTime")?;
        }
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Terminate(c: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3Terminate", mask::TERMINATE, |h| {
        h.inst.phase = Phase::Terminated;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3Reset(c: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3Reset", mask::ANY, |h| {
        h.inst.reset();
        Ok(Status::Ok)
    }))
}

/// Checks nValues against nValueReferences (every variable here is a scalar).
fn scalar_counts(n_vr: usize, n_values: usize) -> Result<(), ModelError> {
    if n_vr != n_values {
        return Err(format!(
            "nValues = {n_values} but {n_vr} value references of scalar variables were given"
        )
        .into());
    }
    Ok(())
}

/// The value reference of the independent variable `time` (one past the table).
fn time_vr(h: &Handle) -> Vr {
    h.inst.slave.variable_count() as Vr
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFloat64(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3GetFloat64", mask::GET, |h| {
        scalar_counts(n_vr, n_values)?;
        let (vr, out) = unsafe { (slice(vr, n_vr, "valueReferences")?, slice_mut(values, n_vr, "values")?) };
        h.inst.prepare_for_get()?;
        let time = time_vr(h);
        if vr.contains(&time) {
            for (r, o) in vr.iter().zip(out.iter_mut()) {
                *o = if *r == time { h.inst.time } else { get_one(h, *r)? };
            }
        } else {
            h.inst.slave.get_reals(vr, out)?;
        }
        Ok(Status::Ok)
    }))
}

fn get_one(h: &mut Handle, vr: Vr) -> Result<f64, ModelError> {
    let mut v = [0.0];
    h.inst.slave.get_reals(&[vr], &mut v)?;
    Ok(v[0])
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFloat64(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3SetFloat64", mask::SET, |h| {
        scalar_counts(n_vr, n_values)?;
        let (vr, vals) = unsafe { (slice(vr, n_vr, "valueReferences")?, slice(values, n_vr, "values")?) };
        if vr.contains(&time_vr(h)) {
            return Err("time is the independent variable and cannot be set".into());
        }
        let scope = h.inst.scope();
        h.inst.slave.set_reals(vr, vals, scope)?;
        Ok(Status::Ok)
    }))
}

/// Values per slave call when fmi3Boolean arrays are widened to i64: a stack buffer, so a get or
/// set allocates nothing.
const CHUNK: usize = 32;

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetInt64(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    values: *mut i64,
    n_values: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3GetInt64", mask::GET, |h| {
        scalar_counts(n_vr, n_values)?;
        let (vr, out) = unsafe { (slice(vr, n_vr, "valueReferences")?, slice_mut(values, n_vr, "values")?) };
        h.inst.prepare_for_get()?;
        h.inst.slave.get_ints(vr, out, BaseType::Integer)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetInt64(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    values: *const i64,
    n_values: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3SetInt64", mask::SET, |h| {
        scalar_counts(n_vr, n_values)?;
        let (vr, vals) = unsafe { (slice(vr, n_vr, "valueReferences")?, slice(values, n_vr, "values")?) };
        let scope = h.inst.scope();
        h.inst.slave.set_ints(vr, vals, BaseType::Integer, scope)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBoolean(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    values: *mut bool,
    n_values: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3GetBoolean", mask::GET, |h| {
        scalar_counts(n_vr, n_values)?;
        let (vr, out) = unsafe { (slice(vr, n_vr, "valueReferences")?, slice_mut(values, n_vr, "values")?) };
        h.inst.prepare_for_get()?;
        let mut buf = [0i64; CHUNK];
        for (vr, out) in vr.chunks(CHUNK).zip(out.chunks_mut(CHUNK)) {
            let wide = &mut buf[..vr.len()];
            h.inst.slave.get_ints(vr, wide, BaseType::Boolean)?;
            for (o, &v) in out.iter_mut().zip(wide.iter()) {
                *o = v != 0;
            }
        }
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBoolean(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    values: *const Bool,
    n_values: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3SetBoolean", mask::SET, |h| {
        scalar_counts(n_vr, n_values)?;
        let (vr, vals) = unsafe { (slice(vr, n_vr, "valueReferences")?, slice(values, n_vr, "values")?) };
        let scope = h.inst.scope();
        let mut buf = [0i64; CHUNK];
        for (vr, vals) in vr.chunks(CHUNK).zip(vals.chunks(CHUNK)) {
            let wide = &mut buf[..vr.len()];
            for (w, &b) in wide.iter_mut().zip(vals) {
                *w = (b != 0) as i64;
            }
            h.inst.slave.set_ints(vr, wide, BaseType::Boolean, scope)?;
        }
        Ok(Status::Ok)
    }))
}

/// A variable type this model does not have: no value reference is valid for it.
fn no_such_type(
    c: *mut c_void,
    func: &str,
    allowed: u32,
    vr: *const Vr,
    n_vr: usize,
    ty: &str,
) -> Fmi3Status {
    code(with_instance(c, func, allowed, |_| {
        let vr = unsafe { slice(vr, n_vr, "valueReferences") }?;
        match vr.first() {
            Some(r) => Err(format!("value reference {r}: this FMU has no {ty} variables").into()),
            None => Ok(Status::Ok),
        }
    }))
}

macro_rules! absent_types {
    ($($get:ident, $set:ident, $ty:ty, $name:literal;)+) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $get(c: *mut c_void, vr: *const Vr, n_vr: usize, _values: *mut $ty, _n: usize) -> Fmi3Status {
            no_such_type(c, stringify!($get), mask::GET, vr, n_vr, $name)
        }
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $set(c: *mut c_void, vr: *const Vr, n_vr: usize, _values: *const $ty, _n: usize) -> Fmi3Status {
            no_such_type(c, stringify!($set), mask::SET, vr, n_vr, $name)
        }
    )+};
}

absent_types! {
    fmi3GetFloat32, fmi3SetFloat32, f32, "Float32";
    fmi3GetInt8, fmi3SetInt8, i8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8";
    fmi3GetInt16, fmi3SetInt16, i16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16";
    fmi3GetInt32, fmi3SetInt32, i32, "Int32";
    fmi3GetUInt32, fmi3SetUInt32, u32, "UInt32";
    fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64";
    fmi3GetString, fmi3SetString, *const c_char, "String";
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetBinary(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    _sizes: *mut usize,
    _values: *mut *const u8,
    _n: usize,
) -> Fmi3Status {
    no_such_type(c, "fmi3GetBinary", mask::GET, vr, n_vr, "Binary")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetBinary(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    _sizes: *const usize,
    _values: *const *const u8,
    _n: usize,
) -> Fmi3Status {
    no_such_type(c, "fmi3SetBinary", mask::SET, vr, n_vr, "Binary")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetClock(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    _values: *mut bool,
) -> Fmi3Status {
    no_such_type(c, "fmi3GetClock", mask::ANY, vr, n_vr, "Clock")
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetClock(
    c: *mut c_void,
    vr: *const Vr,
    n_vr: usize,
    _values: *const Bool,
) -> Fmi3Status {
    no_such_type(c, "fmi3SetClock", mask::ANY, vr, n_vr, "Clock")
}

macro_rules! clock_queries {
    ($($name:ident($($arg:ident: $ty:ty),*);)+) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut c_void, vr: *const Vr, n_vr: usize, $($arg: $ty),*) -> Fmi3Status {
            $(let _ = $arg;)*
            no_such_type(c, stringify!($name), mask::ANY, vr, n_vr, "Clock")
        }
    )+};
}

clock_queries! {
    fmi3GetIntervalDecimal(_intervals: *mut f64, _qualifiers: *mut c_int);
    fmi3GetIntervalFraction(_counters: *mut u64, _resolutions: *mut u64, _qualifiers: *mut c_int);
    fmi3GetShiftDecimal(_shifts: *mut f64);
    fmi3GetShiftFraction(_counters: *mut u64, _resolutions: *mut u64);
    fmi3SetIntervalDecimal(_intervals: *const f64);
    fmi3SetIntervalFraction(_counters: *const u64, _resolutions: *const u64);
    fmi3SetShiftDecimal(_shifts: *const f64);
    fmi3SetShiftFraction(_counters: *const u64, _resolutions: *const u64);
}

fn unsupported(c: *mut c_void, func: &str, why: &'static str) -> Fmi3Status {
    code(with_instance(c, func, mask::ANY, |_| Err(why.into())))
}

macro_rules! refused {
    ($($name:ident($($arg:ident: $ty:ty),*) => $why:expr;)+) => {$(
        #[unsafe(no_mangle)]
        pub unsafe extern "C" fn $name(c: *mut c_void, $($arg: $ty),*) -> Fmi3Status {
            $(let _ = $arg;)*
            unsupported(c, stringify!($name), $why)
        }
    )+};
}

refused! {
    fmi3GetNumberOfVariableDependencies(_vr: Vr, _n: *mut usize) => "variable dependencies are declared in the modelDescription's ModelStructure, not provided at run time";
    fmi3GetVariableDependencies(_dependent: Vr, _element: *mut usize, _independents: *mut Vr, _element_ind: *mut usize, _kinds: *mut c_int, _n: usize) => "variable dependencies are declared in the modelDescription's ModelStructure, not provided at run time";
    fmi3GetDirectionalDerivative(_u: *const Vr, _nu: usize, _k: *const Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize) => "directional derivatives are not provided (providesDirectionalDerivatives = false)";
    fmi3GetAdjointDerivative(_u: *const Vr, _nu: usize, _k: *const Vr, _nk: usize, _seed: *const f64, _ns: usize, _sens: *mut f64, _nsens: usize) => "adjoint derivatives are not provided (providesAdjointDerivatives = false)";
    fmi3EnterConfigurationMode() => "this FMU has no structural parameters (no configuration mode)";
    fmi3ExitConfigurationMode() => "this FMU has no structural parameters (no configuration mode)";
    fmi3EvaluateDiscreteStates() => "fmi3EvaluateDiscreteStates is for Model Exchange and Scheduled Execution";
    fmi3GetOutputDerivatives(_vr: *const Vr, _nvr: usize, _orders: *const i32, _values: *mut f64, _n: usize) => "output derivatives are not provided (maxOutputDerivativeOrder = 0)";
    fmi3ActivateModelPartition(_clock: Vr, _time: f64) => "Scheduled Execution is not supported";
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetFMUState(c: *mut c_void, state: *mut *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3GetFMUState", mask::ANY, |h| h.get_state(state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetFMUState(c: *mut c_void, state: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3SetFMUState", mask::ANY, |h| h.set_state(state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3FreeFMUState(c: *mut c_void, state: *mut *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3FreeFMUState", mask::ANY, |h| h.free_state(state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3SerializedFMUStateSize", mask::ANY, |h| h.state_size(state, size)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Fmi3Status {
    code(with_instance(c, "fmi3SerializeFMUState", mask::ANY, |h| h.serialize(state, bytes, size)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    c: *mut c_void,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi3Status {
    code(with_instance(c, "fmi3DeserializeFMUState", mask::ANY, |h| h.deserialize(bytes, size, state)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: *mut c_void) -> Fmi3Status {
    code(with_instance(c, "fmi3EnterContinuousTimeMode", mask::ENTER_CT, |h| {
        h.inst.require(Interface::ModelExchange, "fmi3EnterContinuousTimeMode")?;
        h.inst.phase = Phase::ContinuousTime;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(
    c: *mut c_void,
    _no_set_prior: Bool,
    enter_event_mode: *mut bool,
    terminate_simulation: *mut bool,
) -> Fmi3Status {
    code(with_instance(c, "fmi3CompletedIntegratorStep", mask::COMPLETED_STEP, |_| {
        // No step events: the impulses arrive as input changes, impacts as event indicators.
        unsafe {
            write(enter_event_mode, false, "enterEventMode")?;
            write(terminate_simulation, false, "terminateSimulation")?;
        }
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetTime(c: *mut c_void, time: f64) -> Fmi3Status {
    code(with_instance(c, "fmi3SetTime", mask::SET_TIME, |h| {
        h.inst.require(Interface::ModelExchange, "fmi3SetTime")?;
        h.inst.set_time(time)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3SetContinuousStates(c: *mut c_void, x: *const f64, nx: usize) -> Fmi3Status {
    code(with_instance(c, "fmi3SetContinuousStates", mask::SET_STATES, |h| {
        h.inst.require(Interface::ModelExchange, "fmi3SetContinuousStates")?;
        h.inst.check_states_len(nx, "continuousStates")?;
        let x = unsafe { slice(x, nx, "continuousStates") }?;
        h.inst.set_continuous_states(x)?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(
    c: *mut c_void,
    dx: *mut f64,
    nx: usize,
) -> Fmi3Status {
    code(abi::me_vector(
        c,
        "fmi3GetContinuousStateDerivatives",
        mask::GET_STATES,
        MeVector::Derivatives,
        dx,
        nx,
    ))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetContinuousStates(c: *mut c_void, x: *mut f64, nx: usize) -> Fmi3Status {
    code(abi::me_vector(c, "fmi3GetContinuousStates", mask::GET_STATES, MeVector::States, x, nx))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(
    c: *mut c_void,
    x: *mut f64,
    nx: usize,
) -> Fmi3Status {
    code(abi::me_vector(c, "fmi3GetNominalsOfContinuousStates", mask::GET_STATES, MeVector::Nominals, x, nx))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetEventIndicators(c: *mut c_void, z: *mut f64, nz: usize) -> Fmi3Status {
    code(abi::me_vector(c, "fmi3GetEventIndicators", mask::GET_STATES, MeVector::EventIndicators, z, nz))
}

/// fmi3GetNumberOf*: one of the Model Exchange sizes.
fn me_size(c: *mut c_void, func: &str, n: *mut usize, pick: fn((usize, usize)) -> usize) -> Fmi3Status {
    code(with_instance(c, func, mask::ANY, |h| {
        h.inst.require(Interface::ModelExchange, func)?;
        unsafe { write(n, pick(h.inst.slave.me_sizes()), "n") }?;
        Ok(Status::Ok)
    }))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: *mut c_void, n: *mut usize) -> Fmi3Status {
    me_size(c, "fmi3GetNumberOfContinuousStates", n, |s| s.0)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: *mut c_void, n: *mut usize) -> Fmi3Status {
    me_size(c, "fmi3GetNumberOfEventIndicators", n, |s| s.1)
}

//! FMI 2.0 co-simulation entry points over any [`Slave`]: the only place (with `fmi::registry`)
//! that handles raw pointers. Every function catches panics, checks its pointers, value
//! references and the FMI state machine, and reports failures through the logger callback.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::bytes::fnv1a;
use super::model::BaseType;
use super::model_description::LOG_CATEGORIES;
use super::slave::{SetScope, Slave};
use std::collections::HashSet;
use std::ffi::{CStr, CString, c_char, c_int, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// fmi2Status.
pub type Fmi2Status = c_int;
/// fmi2OK.
pub const OK: Fmi2Status = 0;
/// fmi2Warning.
pub const WARNING: Fmi2Status = 1;
/// fmi2Discard.
pub const DISCARD: Fmi2Status = 2;
/// fmi2Error.
pub const ERROR: Fmi2Status = 3;
/// fmi2Fatal.
pub const FATAL: Fmi2Status = 4;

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

/// States of the FMI 2.0 co-simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated = 1,
    Initialization = 2,
    StepComplete = 4,
    StepFailed = 8,
    Terminated = 16,
    Error = 32,
    Fatal = 64,
}

impl Phase {
    fn from_byte(b: u8) -> Option<Phase> {
        [
            Phase::Instantiated,
            Phase::Initialization,
            Phase::StepComplete,
            Phase::StepFailed,
            Phase::Terminated,
            Phase::Error,
        ]
        .into_iter()
        .find(|p| *p as u8 == b)
    }
}

const INSTANTIATED: u32 = Phase::Instantiated as u32;
const INIT: u32 = Phase::Initialization as u32;
const STEP_COMPLETE: u32 = Phase::StepComplete as u32;
const STEP_FAILED: u32 = Phase::StepFailed as u32;
const TERMINATED: u32 = Phase::Terminated as u32;
const ERROR_STATE: u32 = Phase::Error as u32;
/// Every state but Fatal.
const ANY: u32 = INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE;
const GETTABLE: u32 = INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE;
const SETTABLE: u32 = INSTANTIATED | INIT | STEP_COMPLETE;

const MAGIC: u64 = 0x4c46_4d49_3200_0001;

/// Where an instance's messages go, and which are wanted.
struct LogSink {
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    logging_on: bool,
    categories: [bool; LOG_CATEGORIES.len()],
}

impl LogSink {
    fn log(&self, status: Fmi2Status, category: &str, msg: &str) {
        let Some(logger) = self.logger else { return };
        let cat_index = LOG_CATEGORIES.iter().position(|(c, _)| *c == category);
        let always = status >= ERROR;
        let enabled = self.logging_on
            && cat_index.is_some_and(|i| self.categories[i] || self.categories[LOG_CATEGORIES.len() - 1]);
        if !(always || enabled) {
            return;
        }
        let cat = CString::new(category).unwrap_or_default();
        let text = CString::new(msg.replace('\0', " ")).unwrap_or_default();
        // SAFETY: the logger was supplied by the master for this instance; "%s" keeps any '%' in
        // the message from being read as a format directive.
        unsafe { logger(self.env, self.name.as_ptr(), status, cat.as_ptr(), c"%s".as_ptr(), text.as_ptr()) };
    }
}

struct Instance {
    magic: u64,
    sink: LogSink,
    phase: Phase,
    slave: Box<dyn Slave>,
    start_time: f64,
    stop_time: Option<f64>,
    time: f64,
    states: HashSet<usize>,
}

impl Instance {
    fn log(&self, status: Fmi2Status, category: &str, msg: &str) {
        self.sink.log(status, category, msg);
    }

    fn error(&mut self, msg: &str) -> Fmi2Status {
        self.log(ERROR, "logStatusError", msg);
        self.phase = Phase::Error;
        ERROR
    }

    fn scope(&self) -> SetScope {
        if self.phase == Phase::StepComplete { SetScope::InputsOnly } else { SetScope::ParametersAndInputs }
    }
}

/// Runs `f` on a checked instance in one of the `allowed` states; maps errors and panics.
fn with_instance(
    c: *mut c_void,
    func: &str,
    allowed: u32,
    f: impl FnOnce(&mut Instance) -> Result<Fmi2Status, String>,
) -> Fmi2Status {
    if c.is_null() {
        return ERROR;
    }
    let inst = c as *mut Instance;
    // SAFETY: c was returned by fmi2Instantiate (checked by the magic word below) and the master
    // calls one function per instance at a time, as FMI requires.
    let result = catch_unwind(AssertUnwindSafe(|| {
        let inst = unsafe { &mut *inst };
        if inst.magic != MAGIC {
            return ERROR;
        }
        if inst.phase == Phase::Fatal {
            inst.log(FATAL, "logStatusFatal", &format!("{func}: the instance is in the fatal state"));
            return FATAL;
        }
        if inst.phase as u32 & allowed == 0 {
            let phase = inst.phase;
            return inst.error(&format!("{func}: illegal call in state {phase:?}"));
        }
        match f(inst) {
            Ok(s) => s,
            Err(msg) => inst.error(&format!("{func}: {msg}")),
        }
    }));
    result.unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        // SAFETY: as above; the panic happened inside a call on this instance.
        let inst = unsafe { &mut *inst };
        if inst.magic == MAGIC {
            inst.phase = Phase::Fatal;
            inst.log(FATAL, "logStatusFatal", &format!("{func}: internal error (panic): {what}"));
        }
        FATAL
    })
}

/// Checks a (pointer, length) pair from the master and views it as a slice.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(format!("{what} is a null pointer"));
    }
    // SAFETY: the master guarantees n readable elements at p (FMI calling convention).
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(format!("{what} is a null pointer"));
    }
    // SAFETY: the master guarantees n writable elements at p.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        return None;
    }
    // SAFETY: FMI strings are NUL-terminated.
    unsafe { CStr::from_ptr(p) }.to_str().ok()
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
        let name = unsafe { c_str(instance_name) }.unwrap_or("").to_string();
        let sink = LogSink {
            name: CString::new(name.clone()).unwrap_or_default(),
            logger: cb.logger,
            env: cb.component_environment,
            logging_on: logging_on != 0,
            categories: [true; LOG_CATEGORIES.len()],
        };
        let fail = |msg: String| {
            sink.log(ERROR, "logStatusError", &format!("fmi2Instantiate: {msg}"));
            std::ptr::null_mut()
        };
        if name.is_empty() {
            return fail("instanceName must be a non-empty string".into());
        }
        if fmu_type != 1 {
            return fail(format!(
                "fmuType {fmu_type} requested; this FMU supports fmi2CoSimulation (1) only"
            ));
        }
        let Some(guid) = (unsafe { c_str(guid) }) else {
            return fail("fmuGUID is null".into());
        };
        let Some(slave) = crate::models::instantiate(guid) else {
            return fail(format!("unknown fmuGUID {guid}: the modelDescription does not match this binary"));
        };
        let inst = Instance {
            magic: MAGIC,
            sink,
            phase: Phase::Instantiated,
            slave,
            start_time: 0.0,
            stop_time: None,
            time: 0.0,
            states: HashSet::new(),
        };
        inst.log(OK, "logEvents", &format!("instantiated {} ({guid})", inst.slave.identifier()));
        Box::into_raw(Box::new(inst)) as *mut c_void
    })
    .unwrap_or(std::ptr::null_mut())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeInstance(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(|| {
        // SAFETY: c came from fmi2Instantiate. Clearing the magic first is a best-effort guard:
        // a second free of the same pointer is undefined behaviour, as in any C API.
        let inst = unsafe { &mut *(c as *mut Instance) };
        if inst.magic != MAGIC {
            return;
        }
        inst.magic = 0;
        for s in inst.states.drain() {
            drop(unsafe { Box::from_raw(s as *mut Vec<u8>) });
        }
        drop(unsafe { Box::from_raw(c as *mut Instance) });
    });
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: *mut c_void,
    logging_on: c_int,
    n: usize,
    categories: *const *const c_char,
) -> Fmi2Status {
    with_instance(c, "fmi2SetDebugLogging", ANY, |inst| {
        let cats = unsafe { slice(categories, n, "categories") }?;
        // No categories: switch all of them. Categories listed: with loggingOn only those are
        // logged; with loggingOff those are switched off.
        let on = logging_on != 0;
        let sink = &mut inst.sink;
        if cats.is_empty() {
            sink.logging_on = on;
            sink.categories = [on; LOG_CATEGORIES.len()];
        } else if on {
            sink.logging_on = true;
            sink.categories = [false; LOG_CATEGORIES.len()];
        }
        for &p in cats {
            let name = unsafe { c_str(p) }.ok_or("a category name is null or not UTF-8")?;
            let i = LOG_CATEGORIES
                .iter()
                .position(|(c, _)| *c == name)
                .ok_or_else(|| format!("unknown log category {name}"))?;
            sink.categories[i] = logging_on != 0;
        }
        Ok(OK)
    })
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
    with_instance(c, "fmi2SetupExperiment", INSTANTIATED, |inst| {
        if !start_time.is_finite() {
            return Err(format!("startTime = {start_time} is not finite"));
        }
        if stop_time_defined != 0 && (stop_time.is_nan() || stop_time < start_time) {
            return Err(format!("stopTime = {stop_time} is before startTime = {start_time}"));
        }
        inst.start_time = start_time;
        inst.time = start_time;
        inst.stop_time = (stop_time_defined != 0).then_some(stop_time);
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2EnterInitializationMode", INSTANTIATED, |inst| {
        inst.phase = Phase::Initialization;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2ExitInitializationMode", INIT, |inst| {
        let t0 = inst.start_time;
        inst.slave.initialize(t0)?;
        inst.phase = Phase::StepComplete;
        inst.log(OK, "logEvents", &format!("initialized at t = {t0} s"));
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Terminate(c: *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2Terminate", STEP_COMPLETE | STEP_FAILED, |inst| {
        inst.phase = Phase::Terminated;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2Reset(c: *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2Reset", ANY, |inst| {
        inst.slave.reset();
        inst.phase = Phase::Instantiated;
        inst.start_time = 0.0;
        inst.time = 0.0;
        inst.stop_time = None;
        Ok(OK)
    })
}

/// Before a get in initialization mode the model is prepared, so outputs are defined.
fn prepare_for_get(inst: &mut Instance) -> Result<(), String> {
    if inst.phase == Phase::Initialization {
        let t0 = inst.start_time;
        inst.slave.initialize(t0)?;
    }
    Ok(())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *mut f64,
) -> Fmi2Status {
    with_instance(c, "fmi2GetReal", GETTABLE, |inst| {
        let (vr, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        prepare_for_get(inst)?;
        inst.slave.get_reals(vr, out)?;
        Ok(OK)
    })
}

fn get_ints(
    c: *mut c_void,
    func: &str,
    ty: BaseType,
    vr: *const c_uint,
    n: usize,
    value: *mut c_int,
) -> Fmi2Status {
    with_instance(c, func, GETTABLE, |inst| {
        let (vr, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        prepare_for_get(inst)?;
        for (r, o) in vr.iter().zip(out.iter_mut()) {
            let v = inst.slave.get_int(*r, ty)?;
            *o =
                c_int::try_from(v).map_err(|_| format!("value {v} of vr {r} does not fit in fmi2Integer"))?;
        }
        Ok(OK)
    })
}

fn set_ints(
    c: *mut c_void,
    func: &str,
    ty: BaseType,
    vr: *const c_uint,
    n: usize,
    value: *const c_int,
) -> Fmi2Status {
    with_instance(c, func, SETTABLE, |inst| {
        let (vr, vals) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        let scope = inst.scope();
        for (r, v) in vr.iter().zip(vals) {
            inst.slave.set_int(*r, *v as i64, ty, scope)?;
        }
        Ok(OK)
    })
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
pub unsafe extern "C" fn fmi2GetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    _value: *mut *const c_char,
) -> Fmi2Status {
    with_instance(c, "fmi2GetString", GETTABLE, |_| {
        let vr = unsafe { slice(vr, n, "vr") }?;
        match vr.first() {
            Some(r) => Err(format!("unknown String value reference {r}: this model has no String variables")),
            None => Ok(OK),
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetReal(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    value: *const f64,
) -> Fmi2Status {
    with_instance(c, "fmi2SetReal", SETTABLE, |inst| {
        let (vr, vals) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        let scope = inst.scope();
        inst.slave.set_reals(vr, vals, scope)?;
        Ok(OK)
    })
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

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetString(
    c: *mut c_void,
    vr: *const c_uint,
    n: usize,
    _value: *const *const c_char,
) -> Fmi2Status {
    with_instance(c, "fmi2SetString", SETTABLE, |_| {
        let vr = unsafe { slice(vr, n, "vr") }?;
        match vr.first() {
            Some(r) => Err(format!("unknown String value reference {r}: this model has no String variables")),
            None => Ok(OK),
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DoStep(c: *mut c_void, t: f64, h: f64, _no_set_prior: c_int) -> Fmi2Status {
    with_instance(c, "fmi2DoStep", STEP_COMPLETE, |inst| {
        if !(h > 0.0 && h.is_finite()) {
            return Err(format!("communicationStepSize = {h} must be positive and finite"));
        }
        let tol = 1e-9 * (1.0 + t.abs());
        if !t.is_finite() || (t - inst.time).abs() > tol {
            return Err(format!("currentCommunicationPoint = {t} s but the FMU is at t = {} s", inst.time));
        }
        if let Some(stop) = inst.stop_time
            && t + h > stop + tol
        {
            return Err(format!("step to {} s goes past stopTime = {stop} s", t + h));
        }
        if let Err(msg) = inst.slave.do_step(t, h) {
            inst.phase = Phase::StepFailed;
            inst.log(ERROR, "logStatusError", &format!("fmi2DoStep: {msg}"));
            inst.phase = Phase::Error;
            return Ok(ERROR);
        }
        inst.time = t + h;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2CancelStep(c: *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2CancelStep", STEP_COMPLETE, |_| {
        Err("no asynchronous step is pending (canRunAsynchronuously = false)".into())
    })
}

fn status_query(c: *mut c_void, func: &str, f: impl FnOnce(&Instance) -> Fmi2Status) -> Fmi2Status {
    with_instance(c, func, STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE, |inst| Ok(f(inst)))
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    status_query(c, "fmi2GetStatus", |inst| {
        if kind == 0 && !value.is_null() {
            // fmi2DoStepStatus: the last step is always complete (no asynchronous steps).
            unsafe { *value = if inst.phase == Phase::StepComplete { OK } else { ERROR } };
            OK
        } else {
            DISCARD
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealStatus(c: *mut c_void, kind: c_int, value: *mut f64) -> Fmi2Status {
    status_query(c, "fmi2GetRealStatus", |inst| {
        if kind == 2 && !value.is_null() {
            // fmi2LastSuccessfulTime.
            unsafe { *value = inst.time };
            OK
        } else {
            DISCARD
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    status_query(c, "fmi2GetIntegerStatus", |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetBooleanStatus(c: *mut c_void, kind: c_int, value: *mut c_int) -> Fmi2Status {
    status_query(c, "fmi2GetBooleanStatus", |_| {
        if kind == 3 && !value.is_null() {
            // fmi2Terminated: the FMU never asks to end the simulation.
            unsafe { *value = 0 };
            OK
        } else {
            DISCARD
        }
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: *mut c_void,
    _kind: c_int,
    _value: *mut *const c_char,
) -> Fmi2Status {
    status_query(c, "fmi2GetStringStatus", |_| DISCARD)
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *const f64,
) -> Fmi2Status {
    with_instance(c, "fmi2SetRealInputDerivatives", ANY, |_| {
        Err("input derivatives are not supported (canInterpolateInputs = false)".into())
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: *mut c_void,
    _vr: *const c_uint,
    _n: usize,
    _order: *const c_int,
    _value: *mut f64,
) -> Fmi2Status {
    with_instance(c, "fmi2GetRealOutputDerivatives", ANY, |_| {
        Err("output derivatives are not supported (maxOutputDerivativeOrder = 0)".into())
    })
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
    with_instance(c, "fmi2GetDirectionalDerivative", ANY, |_| {
        Err("directional derivatives are not provided (providesDirectionalDerivative = false)".into())
    })
}

/// Bytes of an FMU state: the FMI phase, the time, then the slave's own checked format.
fn snapshot(inst: &Instance) -> Vec<u8> {
    let mut b = vec![inst.phase as u8];
    b.extend_from_slice(&inst.time.to_le_bytes());
    b.extend_from_slice(&inst.start_time.to_le_bytes());
    b.extend_from_slice(&inst.stop_time.unwrap_or(f64::NAN).to_le_bytes());
    b.extend_from_slice(&inst.slave.save());
    let sum = fnv1a(&b);
    b.extend_from_slice(&sum.to_le_bytes());
    b
}

const SNAPSHOT_HEADER: usize = 1 + 3 * 8;

/// Checks a snapshot (checksum, phase, times) and splits it into (phase, times, slave bytes).
fn parse_snapshot(b: &[u8]) -> Result<(Phase, [f64; 3], &[u8]), String> {
    if b.len() < SNAPSHOT_HEADER + 8 {
        return Err("FMU state is too short".into());
    }
    let (b, sum) = b.split_at(b.len() - 8);
    if fnv1a(b).to_le_bytes() != sum {
        return Err("FMU state: checksum mismatch (corrupted bytes)".into());
    }
    let phase = Phase::from_byte(b[0]).ok_or_else(|| format!("FMU state: invalid phase byte {}", b[0]))?;
    let f = |k: usize| f64::from_le_bytes(b[1 + 8 * k..9 + 8 * k].try_into().expect("8 bytes"));
    let (time, start, stop) = (f(0), f(1), f(2));
    if !(time.is_finite() && start.is_finite() && start <= time && (stop.is_nan() || time <= stop)) {
        return Err(format!("FMU state: inconsistent times (start {start}, time {time}, stop {stop})"));
    }
    Ok((phase, [time, start, stop], &b[SNAPSHOT_HEADER..]))
}

fn restore(inst: &mut Instance, bytes: &[u8]) -> Result<(), String> {
    let (phase, [time, start, stop], body) = parse_snapshot(bytes)?;
    inst.slave.load(body)?;
    inst.phase = phase;
    inst.time = time;
    inst.start_time = start;
    inst.stop_time = (!stop.is_nan()).then_some(stop);
    Ok(())
}

fn known_state(inst: &Instance, s: *mut c_void) -> Result<&'static mut Vec<u8>, String> {
    if s.is_null() || !inst.states.contains(&(s as usize)) {
        return Err("FMUstate was not created by this instance (or was freed)".into());
    }
    // SAFETY: s is in this instance's set of live states, each a leaked Box<Vec<u8>>.
    Ok(unsafe { &mut *(s as *mut Vec<u8>) })
}

fn store_state(inst: &mut Instance, slot: *mut *mut c_void, bytes: Vec<u8>) -> Result<(), String> {
    if slot.is_null() {
        return Err("FMUstate pointer is null".into());
    }
    // SAFETY: checked non-null; the master passes the address of its fmi2FMUstate variable.
    let current = unsafe { *slot };
    if !current.is_null() && inst.states.contains(&(current as usize)) {
        *known_state(inst, current)? = bytes;
    } else {
        let p = Box::into_raw(Box::new(bytes)) as *mut c_void;
        inst.states.insert(p as usize);
        unsafe { *slot = p };
    }
    Ok(())
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2GetFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2GetFMUstate", ANY, |inst| {
        let bytes = snapshot(inst);
        store_state(inst, state, bytes)?;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SetFMUstate(c: *mut c_void, state: *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2SetFMUstate", ANY, |inst| {
        let bytes = known_state(inst, state)?.clone();
        restore(inst, &bytes)?;
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: *mut c_void, state: *mut *mut c_void) -> Fmi2Status {
    with_instance(c, "fmi2FreeFMUstate", ANY, |inst| {
        if state.is_null() {
            return Err("FMUstate pointer is null".into());
        }
        let s = unsafe { *state };
        if s.is_null() {
            return Ok(OK);
        }
        known_state(inst, s)?;
        inst.states.remove(&(s as usize));
        drop(unsafe { Box::from_raw(s as *mut Vec<u8>) });
        unsafe { *state = std::ptr::null_mut() };
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> Fmi2Status {
    with_instance(c, "fmi2SerializedFMUstateSize", ANY, |inst| {
        let n = known_state(inst, state)?.len();
        if size.is_null() {
            return Err("size is a null pointer".into());
        }
        unsafe { *size = n };
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: *mut c_void,
    state: *mut c_void,
    bytes: *mut c_char,
    size: usize,
) -> Fmi2Status {
    with_instance(c, "fmi2SerializeFMUstate", ANY, |inst| {
        let src = known_state(inst, state)?;
        if size < src.len() {
            return Err(format!("buffer of {size} bytes is smaller than the state ({} bytes)", src.len()));
        }
        let dst = unsafe { slice_mut(bytes as *mut u8, src.len(), "serializedState") }?;
        dst.copy_from_slice(src);
        Ok(OK)
    })
}

#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: *mut c_void,
    bytes: *const c_char,
    size: usize,
    state: *mut *mut c_void,
) -> Fmi2Status {
    with_instance(c, "fmi2DeSerializeFMUstate", ANY, |inst| {
        let src = unsafe { slice(bytes as *const u8, size, "serializedState") }?.to_vec();
        // Validate fully before accepting: parse the header and load into a scratch slave.
        let (_, _, body) = parse_snapshot(&src)?;
        let mut scratch = crate::models::instantiate_like(inst.slave.identifier()).ok_or("no such model")?;
        scratch.load(body)?;
        store_state(inst, state, src)?;
        Ok(OK)
    })
}

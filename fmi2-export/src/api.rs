//! The 34 FMI 2.0 co-simulation functions, generic over the model. `export_fmi2!` emits
//! one-line `extern "C"` shims into these. Every function:
//! - checks the instance pointer and the state machine (mask) first,
//! - catches panics, so nothing unwinds into the host,
//! - logs a message naming the function, the variable or argument and the value before it
//!   returns an error status.

use crate::ffi::*;
use crate::instance::*;
use crate::model::*;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

pub const TYPES_PLATFORM: &std::ffi::CStr = c"default";
pub const VERSION: &std::ffi::CStr = c"2.0";

pub fn get_types_platform() -> *const c_char {
    TYPES_PLATFORM.as_ptr()
}

pub fn get_version() -> *const c_char {
    VERSION.as_ptr()
}

/// Logs `message`, moves the instance to the error state, returns fmi2Error.
#[cold]
#[inline(never)]
fn fail<M: Model>(inst: &mut Instance<M>, message: &str) -> fmi2Status {
    inst.error(message);
    inst.state = State::Error;
    FMI2_ERROR
}

#[cold]
#[inline(never)]
fn illegal<M: Model>(inst: &mut Instance<M>, function: &str) -> fmi2Status {
    if inst.state == State::Fatal {
        // After fmi2Fatal only fmi2FreeInstance is allowed; logging may be unsafe too.
        return FMI2_ERROR;
    }
    let msg = format!(
        "{function}: illegal call sequence: not allowed in state {}",
        inst.state.name()
    );
    fail(inst, &msg)
}

#[cold]
#[inline(never)]
fn trace<M: Model>(inst: &Instance<M>, function: &str) {
    let msg = format!("{function} in state {}", inst.state.name());
    inst.log.log(FMI2_OK, LOG_CALLS, &msg);
}

#[cold]
#[inline(never)]
fn panicked<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    payload: Box<dyn std::any::Any + Send>,
) -> fmi2Status {
    // The model's invariants may be broken: nothing but fmi2FreeInstance after this.
    let msg = format!(
        "{function}: internal error (panic caught): {}",
        crate::panic::describe(&*payload)
    );
    let _ = catch_unwind(AssertUnwindSafe(|| inst.error(&msg)));
    inst.state = State::Fatal;
    FMI2_FATAL
}

/// Runs `body` on the instance behind `c` if the current state is in `mask`.
///
/// # Safety
/// `c` must be NULL or a pointer returned by `instantiate::<M>` and not yet freed, and no
/// other call on the same instance may run at the same time (the FMI standard's rule).
#[inline(always)]
unsafe fn call<M: Model>(
    c: fmi2Component,
    function: &'static str,
    mask: u16,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    if c.is_null() {
        return FMI2_ERROR;
    }
    // SAFETY: per this function's contract `c` is a live `Instance<M>` used by one thread.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    if inst.state as u16 & mask == 0 {
        return illegal(inst, function);
    }
    if inst.log.calls {
        trace(inst, function);
    }
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(status) => status,
        Err(panic) => panicked(inst, function, panic),
    }
}

/// Slices from a C array and its length; NULL with `n == 0` is an empty slice.
///
/// # Safety
/// A non-NULL `ptr` must point to `n` readable elements.
unsafe fn slice<'a, T>(ptr: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: non-NULL with `n` elements, per the caller.
        Some(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// # Safety
/// A non-NULL `ptr` must point to `n` writable elements.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if ptr.is_null() {
        None
    } else {
        // SAFETY: non-NULL with `n` elements, per the caller.
        Some(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

// ---------------------------------------------------------------- instantiation

/// `fmi2Instantiate`.
///
/// # Safety
/// String arguments are NULL or NUL-terminated; `functions` is NULL or points to a valid
/// `fmi2CallbackFunctions` (copied here, so it may be freed after the call).
pub unsafe fn instantiate<M: Model>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    crate::panic::install();
    // Counted from here, so a panic while the instance is created is silenced too.
    let alive = crate::panic::Alive::new();
    let result = catch_unwind(AssertUnwindSafe(move || {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL and valid per the contract; copied before use.
        let functions = unsafe { *functions };
        if functions.logger.is_none() {
            return std::ptr::null_mut();
        }
        let name = Instance::<M>::c_str(instance_name).unwrap_or_default();
        let info = &M::INFO;
        let log = HostLogger::new(
            functions.logger,
            functions.component_environment,
            CString::new(name.clone()).unwrap_or_default(),
            info.extra_log_categories,
            logging_on != FMI2_FALSE,
        );
        let refuse = |msg: String| {
            log.log(
                FMI2_ERROR,
                LOG_STATUS_ERROR,
                &format!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        if instance_name.is_null() {
            return refuse("instanceName is NULL".into());
        }
        if name.is_empty() {
            return refuse("instanceName is empty".into());
        }
        if fmu_type != FMI2_CO_SIMULATION {
            return refuse(format!(
                "fmuType = {fmu_type}: this FMU supports only fmi2CoSimulation ({FMI2_CO_SIMULATION})"
            ));
        }
        let Some(guid) = Instance::<M>::c_str(guid) else {
            return refuse("fmuGUID is NULL".into());
        };
        if guid != info.guid {
            return refuse(format!(
                "fmuGUID = '{guid}' does not match this FMU's guid '{}'",
                info.guid
            ));
        }
        let resources = match Instance::<M>::c_str(resource_location) {
            None => None,
            Some(s) if s.is_empty() => None,
            Some(s) => match crate::uri::file_uri_to_path(&s) {
                Ok(p) => Some(p),
                Err(e) => return refuse(format!("fmuResourceLocation: {e}")),
            },
        };
        match Instance::<M>::new(log, resources, alive) {
            Ok(inst) => Box::into_raw(Box::new(inst)) as fmi2Component,
            Err(e) => {
                // `log` moved into the failed constructor; log through a fresh one.
                let log = HostLogger::new(
                    functions.logger,
                    functions.component_environment,
                    CString::new(name).unwrap_or_default(),
                    info.extra_log_categories,
                    true,
                );
                log.log(
                    FMI2_ERROR,
                    LOG_STATUS_ERROR,
                    &format!("fmi2Instantiate: {e}"),
                );
                std::ptr::null_mut()
            }
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`; NULL is a no-op.
///
/// # Safety
/// `c` is NULL or a live instance of `M` that is not used again.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `c` came from `Box::into_raw` in `instantiate::<M>`.
        drop(unsafe { Box::from_raw(c as *mut Instance<M>) });
    }));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// See [`call`]; `categories` points to `n` C strings.
pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SetDebugLogging", mask::SET_DEBUG_LOGGING, |inst| {
            let Some(cats) = slice(categories, n) else {
                return fail(
                    inst,
                    &format!("fmi2SetDebugLogging: categories is NULL with nCategories = {n}"),
                );
            };
            let mut names = Vec::with_capacity(n);
            for (i, &p) in cats.iter().enumerate() {
                match Instance::<M>::c_str(p) {
                    Some(s) => names.push(s),
                    None => {
                        return fail(
                            inst,
                            &format!("fmi2SetDebugLogging: categories[{i}] is NULL"),
                        )
                    }
                }
            }
            match inst.log.set_debug_logging(logging_on != FMI2_FALSE, &names) {
                Ok(()) => FMI2_OK,
                Err(e) => fail(inst, &format!("fmi2SetDebugLogging: {e}")),
            }
        })
    }
}

// ---------------------------------------------------------------- life cycle

/// # Safety
/// See [`call`].
pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SetupExperiment", mask::SETUP_EXPERIMENT, |inst| {
            if !start_time.is_finite() {
                return fail(
                    inst,
                    &format!("fmi2SetupExperiment: startTime = {start_time} is not finite"),
                );
            }
            let stop = (stop_time_defined != FMI2_FALSE).then_some(stop_time);
            if let Some(stop) = stop {
                if stop.partial_cmp(&start_time) == Some(std::cmp::Ordering::Less) || stop.is_nan()
                {
                    return fail(
                        inst,
                        &format!("fmi2SetupExperiment: stopTime = {stop} is before startTime = {start_time}"),
                    );
                }
            }
            let tol = (tolerance_defined != FMI2_FALSE).then_some(tolerance);
            if let Some(t) = tol {
                if !(t > 0.0 && t.is_finite()) {
                    return fail(
                        inst,
                        &format!("fmi2SetupExperiment: tolerance = {t} must be positive"),
                    );
                }
            }
            if let Err(e) = inst.model.setup_experiment(start_time, stop, tol) {
                return fail(inst, &format!("fmi2SetupExperiment: {e}"));
            }
            inst.start_time = start_time;
            inst.stop_time = stop;
            inst.clock = Clock::new(start_time);
            inst.last_successful_time = start_time;
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2EnterInitializationMode",
            mask::ENTER_INITIALIZATION_MODE,
            |inst| {
                inst.state = State::InitializationMode;
                FMI2_OK
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn exit_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2ExitInitializationMode",
            mask::EXIT_INITIALIZATION_MODE,
            |inst| {
                let start = inst.start_time;
                let Instance { model, log, .. } = inst;
                match model.exit_initialization(start, &mut ModelLog { host: log }) {
                    Ok(()) => {
                        inst.state = State::StepComplete;
                        FMI2_OK
                    }
                    Err(e) => fail(inst, &format!("fmi2ExitInitializationMode: {e}")),
                }
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2Terminate", mask::TERMINATE, |inst| {
            inst.state = State::Terminated;
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2Reset", mask::RESET, |inst| match inst.reset() {
            Ok(()) => FMI2_OK,
            Err(e) => fail(inst, &format!("fmi2Reset: {e}")),
        })
    }
}

// ---------------------------------------------------------------- get / set

/// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`: one generic path for every numeric
/// type. A single value with call logging off takes the fast path (no loop, no message).
///
/// # Safety
/// See [`call`]; `vr` and `value` are NULL or point to `n` elements.
#[inline(always)]
pub unsafe fn get<M: Model, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T::Ffi,
) -> fmi2Status {
    if n == 1 && !c.is_null() && !vr.is_null() && !value.is_null() {
        // SAFETY: per this function's contract `c` is a live `Instance<M>` used by one
        // thread; `vr` and `value` point to one element each.
        unsafe {
            let inst = &*(c as *const Instance<M>);
            if inst.state as u16 & mask::GET != 0 && !inst.log.calls {
                if let Some(slot) = T::slots(&inst.slots).get(*vr as usize) {
                    let (get, model) = (slot.get, &inst.model);
                    return match catch_unwind(AssertUnwindSafe(|| get(model))) {
                        Ok(x) => {
                            *value = x.to_ffi();
                            FMI2_OK
                        }
                        Err(panic) => panicked(&mut *(c as *mut Instance<M>), T::GET, panic),
                    };
                }
            }
        }
    }
    unsafe { get_checked::<M, T>(c, vr, n, value) }
}

/// The general path of [`get`]: any number of values, call logging, every check.
///
/// # Safety
/// See [`get`].
#[inline(never)]
unsafe fn get_checked<M: Model, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T::Ffi,
) -> fmi2Status {
    unsafe {
        call::<M>(c, T::GET, mask::GET, |inst| {
            get_many::<M, T>(inst, vr, n, value)
        })
    }
}

/// # Safety
/// `vr` and `value` are NULL or point to `n` elements.
#[inline(never)]
unsafe fn get_many<M: Model, T: Scalar>(
    inst: &mut Instance<M>,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut T::Ffi,
) -> fmi2Status {
    let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(value, n) }) else {
        return null_arrays(inst, T::GET, n);
    };
    let slots = T::slots(&inst.slots);
    for (&v, o) in vrs.iter().zip(out.iter_mut()) {
        match slots.get(v as usize) {
            Some(slot) => *o = (slot.get)(&inst.model).to_ffi(),
            None => return unknown_vr(inst, T::GET, T::TYPE, v),
        }
    }
    FMI2_OK
}

#[cold]
#[inline(never)]
fn null_arrays<M: Model>(inst: &mut Instance<M>, function: &str, n: usize) -> fmi2Status {
    fail(
        inst,
        &format!("{function}: vr or value is NULL with nvr = {n}"),
    )
}

#[cold]
#[inline(never)]
fn unknown_vr<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    t: BaseType,
    vr: u32,
) -> fmi2Status {
    fail(
        inst,
        &format!("{function}: unknown {t:?} value reference {vr}"),
    )
}

#[cold]
#[inline(never)]
fn not_settable<M: Model>(inst: &mut Instance<M>, function: &str, row: u32) -> fmi2Status {
    let e = inst.not_settable_message(function, row as usize);
    fail(inst, &e)
}

#[cold]
#[inline(never)]
fn not_acceptable<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    row: u32,
    shown: &dyn std::fmt::Display,
) -> fmi2Status {
    let name = inst.vars[row as usize].name;
    fail(
        inst,
        &format!("{function}: variable '{name}' = {shown}: not finite"),
    )
}

/// A setter's warning or refusal: logged with the function, the variable and the value.
/// Returns the status for this value (OK, Warning or Error).
#[cold]
#[inline(never)]
fn set_outcome<M: Model>(
    inst: &mut Instance<M>,
    function: &str,
    row: u32,
    shown: &dyn std::fmt::Display,
    outcome: SetOutcome,
) -> fmi2Status {
    let name = inst.vars[row as usize].name;
    match outcome {
        SetOutcome::Accepted => FMI2_OK,
        SetOutcome::Warning(w) => {
            inst.warning(&format!("{function}: variable '{name}' = {shown}: {w}"));
            FMI2_WARNING
        }
        SetOutcome::Refused(e) => fail(
            inst,
            &format!("{function}: variable '{name}' = {shown}: {e}"),
        ),
    }
}

/// Sets one value: the checks every setter makes, then the model's setter.
#[inline(always)]
fn set_one<M: Model, T: Scalar>(inst: &mut Instance<M>, vr: u32, x: T) -> fmi2Status {
    let Some(slot) = T::slots(&inst.slots).get(vr as usize) else {
        return unknown_vr(inst, T::SET, T::TYPE, vr);
    };
    let row = slot.row;
    let (Some(set), true) = (slot.set, slot.settable_in & inst.state as u16 != 0) else {
        return not_settable(inst, T::SET, row);
    };
    if !x.is_acceptable() {
        return not_acceptable(inst, T::SET, row, &x);
    }
    match set(&mut inst.model, x) {
        SetOutcome::Accepted => FMI2_OK,
        other => set_outcome(inst, T::SET, row, &x, other),
    }
}

/// `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`. A single value with call logging
/// off that the setter accepts as given takes the fast path.
///
/// # Safety
/// See [`call`]; `vr` and `value` are NULL or point to `n` elements.
#[inline(always)]
pub unsafe fn set<M: Model, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T::Ffi,
) -> fmi2Status {
    if n == 1 && !c.is_null() && !vr.is_null() && !value.is_null() {
        // SAFETY: per this function's contract `c` is a live `Instance<M>` used by one
        // thread; `vr` and `value` point to one element each.
        unsafe {
            let inst = &mut *(c as *mut Instance<M>);
            let state = inst.state as u16;
            if state & mask::SET != 0 && !inst.log.calls {
                if let Some(slot) = T::slots(&inst.slots).get(*vr as usize) {
                    let x = T::from_ffi(*value);
                    if let (Some(set), true, true) =
                        (slot.set, slot.settable_in & state != 0, x.is_acceptable())
                    {
                        let row = slot.row;
                        let model = &mut inst.model;
                        return match catch_unwind(AssertUnwindSafe(|| set(model, x))) {
                            Ok(SetOutcome::Accepted) => FMI2_OK,
                            Ok(other) => set_outcome(inst, T::SET, row, &x, other),
                            Err(panic) => panicked(inst, T::SET, panic),
                        };
                    }
                }
            }
        }
    }
    unsafe { set_checked::<M, T>(c, vr, n, value) }
}

/// The general path of [`set`]: any number of values, call logging, every check.
///
/// # Safety
/// See [`set`].
#[inline(never)]
unsafe fn set_checked<M: Model, T: Scalar>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T::Ffi,
) -> fmi2Status {
    unsafe {
        call::<M>(c, T::SET, mask::SET, |inst| {
            set_many::<M, T>(inst, vr, n, value)
        })
    }
}

/// # Safety
/// `vr` and `value` are NULL or point to `n` elements.
#[inline(never)]
unsafe fn set_many<M: Model, T: Scalar>(
    inst: &mut Instance<M>,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const T::Ffi,
) -> fmi2Status {
    let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(value, n) }) else {
        return null_arrays(inst, T::SET, n);
    };
    let mut status = FMI2_OK;
    for (&v, &x) in vrs.iter().zip(vals) {
        match set_one(inst, v, T::from_ffi(x)) {
            FMI2_OK => {}
            FMI2_WARNING => status = FMI2_WARNING,
            refused => return refused,
        }
    }
    status
}

/// # Safety
/// See [`call`]; `vr` and `value` point to `n` elements.
pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2GetString", mask::GET, |inst| {
            let (Some(vrs), Some(out)) = (slice(vr, n), slice_mut(value, n)) else {
                return null_arrays(inst, "fmi2GetString", n);
            };
            // The returned pointers stay valid until the next call on this instance.
            let mut buffer = Vec::with_capacity(n);
            for &v in vrs {
                let Some(slot) = inst.slots.string.get(v as usize) else {
                    return unknown_vr(inst, "fmi2GetString", BaseType::String, v);
                };
                let s = (slot.get)(&inst.model).replace('\0', " ");
                buffer.push(CString::new(s).unwrap_or_default());
            }
            for (o, s) in out.iter_mut().zip(&buffer) {
                *o = s.as_ptr();
            }
            inst.string_buffer = buffer;
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`]; `vr` and `value` point to `n` elements, each a C string.
pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetString";
    unsafe {
        call::<M>(c, F, mask::SET, |inst| {
            let (Some(vrs), Some(vals)) = (slice(vr, n), slice(value, n)) else {
                return null_arrays(inst, F, n);
            };
            let mut status = FMI2_OK;
            for (&v, &p) in vrs.iter().zip(vals) {
                let Some(slot) = inst.slots.string.get(v as usize) else {
                    return unknown_vr(inst, F, BaseType::String, v);
                };
                let row = slot.row;
                let (Some(set), true) = (slot.set, slot.settable_in & inst.state as u16 != 0)
                else {
                    return not_settable(inst, F, row);
                };
                let Some(s) = Instance::<M>::c_str(p) else {
                    let name = inst.vars[row as usize].name;
                    return fail(inst, &format!("{F}: variable '{name}': value is NULL"));
                };
                let shown = format!("'{s}'");
                let outcome = set(&mut inst.model, &s);
                match set_outcome(inst, F, row, &shown, outcome) {
                    FMI2_OK => {}
                    FMI2_WARNING => status = FMI2_WARNING,
                    refused => return refused,
                }
            }
            status
        })
    }
}

// ---------------------------------------------------------------- FMU state

/// # Safety
/// See [`call`]; `state` points to a writable `fmi2FMUstate` holding NULL or a state of
/// this FMU.
pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2GetFMUstate", mask::FMU_STATE, |inst| {
            if state.is_null() {
                return fail(inst, "fmi2GetFMUstate: FMUstate is NULL");
            }
            let snap = inst.snapshot();
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(snap)) as fmi2FMUstate;
            } else {
                // The standard lets a host pass an existing state to be overwritten.
                *(*state as *mut Snapshot<M>) = snap;
            }
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`]; `state` is a state of this FMU.
pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SetFMUstate", mask::FMU_STATE, |inst| {
            if state.is_null() {
                return fail(inst, "fmi2SetFMUstate: FMUstate is NULL");
            }
            // SAFETY: states handed out by this FMU are `Box<Snapshot<M>>`.
            let snap = &*(state as *const Snapshot<M>);
            inst.restore(snap);
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`]; `state` is NULL or points to NULL or to a state of this FMU.
pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2FreeFMUstate", mask::FMU_STATE, |_inst| {
            if state.is_null() || (*state).is_null() {
                return FMI2_OK;
            }
            drop(Box::from_raw(*state as *mut Snapshot<M>));
            *state = std::ptr::null_mut();
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`]; `state` is a state of this FMU; `size` is writable.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SerializedFMUstateSize", mask::FMU_STATE, |inst| {
            if state.is_null() || size.is_null() {
                return fail(inst, "fmi2SerializedFMUstateSize: FMUstate or size is NULL");
            }
            let snap = &*(state as *const Snapshot<M>);
            match crate::state::serialize::<M>(snap) {
                Ok(data) => {
                    *size = data.len();
                    FMI2_OK
                }
                Err(e) => fail(inst, &format!("fmi2SerializedFMUstateSize: {e}")),
            }
        })
    }
}

/// # Safety
/// See [`call`]; `bytes` points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2SerializeFMUstate", mask::FMU_STATE, |inst| {
            if state.is_null() || bytes.is_null() {
                return fail(
                    inst,
                    "fmi2SerializeFMUstate: FMUstate or serializedState is NULL",
                );
            }
            let data = match crate::state::serialize::<M>(&*(state as *const Snapshot<M>)) {
                Ok(data) => data,
                Err(e) => return fail(inst, &format!("fmi2SerializeFMUstate: {e}")),
            };
            if size < data.len() {
                return fail(
                    inst,
                    &format!(
                        "fmi2SerializeFMUstate: size = {size} is smaller than the state ({} bytes)",
                        data.len()
                    ),
                );
            }
            std::ptr::copy_nonoverlapping(data.as_ptr(), bytes as *mut u8, data.len());
            FMI2_OK
        })
    }
}

/// # Safety
/// See [`call`]; `bytes` points to `size` readable bytes; `state` is writable.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2DeSerializeFMUstate", mask::FMU_STATE, |inst| {
            if state.is_null() {
                return fail(inst, "fmi2DeSerializeFMUstate: FMUstate is NULL");
            }
            let Some(data) = slice(bytes as *const u8, size) else {
                return fail(
                    inst,
                    &format!("fmi2DeSerializeFMUstate: serializedState is NULL with size = {size}"),
                );
            };
            match crate::state::deserialize::<M>(data) {
                Ok(snap) => {
                    if (*state).is_null() {
                        *state = Box::into_raw(Box::new(snap)) as fmi2FMUstate;
                    } else {
                        *(*state as *mut Snapshot<M>) = snap;
                    }
                    FMI2_OK
                }
                // Nothing was restored, but fmi2Error means the simulation cannot go on
                // (FMI 2.0, 2.1.3): the instance enters the error state like after any
                // other error, and fmi2Reset brings it back.
                Err(e) => fail(inst, &format!("fmi2DeSerializeFMUstate: {e}")),
            }
        })
    }
}

// ---------------------------------------------------------------- unsupported

/// # Safety
/// See [`call`].
pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2GetDirectionalDerivative",
            mask::DIRECTIONAL_DERIVATIVE,
            |inst| {
                fail(inst, "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative=\"false\")")
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn set_real_input_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2SetRealInputDerivatives",
            mask::SET_REAL_INPUT_DERIVATIVES,
            |inst| {
                fail(
                    inst,
                    "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=\"false\")",
                )
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn get_real_output_derivatives<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        call::<M>(
            c,
            "fmi2GetRealOutputDerivatives",
            mask::GET_REAL_OUTPUT_DERIVATIVES,
            |inst| {
                fail(
                    inst,
                    "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=\"0\")",
                )
            },
        )
    }
}

/// # Safety
/// See [`call`].
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // Steps are synchronous, so the instance is never in stepInProgress and this is
    // always an illegal call sequence.
    unsafe { call::<M>(c, "fmi2CancelStep", mask::CANCEL_STEP, |_| FMI2_OK) }
}

// ---------------------------------------------------------------- stepping

/// `fmi2DoStep`.
///
/// # Safety
/// See [`call`].
pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe {
        call::<M>(c, "fmi2DoStep", mask::DO_STEP, |inst| {
            let (t, h) = (current_communication_point, communication_step_size);
            // `h > 0 && h < inf` also refuses NaN, in two compares.
            if !(h > 0.0 && h < f64::INFINITY) {
                return bad_step_size(inst, h);
            }
            let now = inst.clock.now();
            if !t.is_finite() || !inst.clock.matches_at(now, t, h) {
                return bad_communication_point(inst, t, now);
            }
            let next = inst.clock.advanced_from(now, h);
            let end = next.now();
            if let Some(stop) = inst.stop_time {
                if end > stop + Clock::REL_TOL * h {
                    return past_stop_time(inst, t, h, stop);
                }
            }
            let outcome = {
                let Instance { model, log, .. } = &mut *inst;
                model.do_step(now, next.step, &mut ModelLog { host: log })
            };
            if let StepOutcome::Ok = outcome {
                inst.clock = next;
                inst.last_successful_time = end;
                return FMI2_OK;
            }
            step_not_ok(inst, t, next, end, outcome)
        })
    }
}

#[cold]
#[inline(never)]
fn bad_step_size<M: Model>(inst: &mut Instance<M>, h: f64) -> fmi2Status {
    fail(
        inst,
        &format!("fmi2DoStep: communicationStepSize = {h} must be positive and finite"),
    )
}

#[cold]
#[inline(never)]
fn bad_communication_point<M: Model>(inst: &mut Instance<M>, t: f64, now: f64) -> fmi2Status {
    fail(
        inst,
        &format!("fmi2DoStep: currentCommunicationPoint = {t} does not match the FMU's time {now}"),
    )
}

#[cold]
#[inline(never)]
fn past_stop_time<M: Model>(inst: &mut Instance<M>, t: f64, h: f64, stop: f64) -> fmi2Status {
    fail(
        inst,
        &format!("fmi2DoStep: step from t = {t} by h = {h} ends past the stop time {stop}"),
    )
}

#[cold]
#[inline(never)]
fn step_not_ok<M: Model>(
    inst: &mut Instance<M>,
    t: f64,
    next: Clock,
    end: f64,
    outcome: StepOutcome,
) -> fmi2Status {
    match outcome {
        StepOutcome::Ok => {
            inst.clock = next;
            inst.last_successful_time = end;
            FMI2_OK
        }
        StepOutcome::Warning(w) => {
            inst.clock = next;
            inst.last_successful_time = end;
            inst.warning(&format!("fmi2DoStep at t = {t}: {w}"));
            FMI2_WARNING
        }
        StepOutcome::Discard {
            message,
            last_successful_time,
        } => {
            inst.last_successful_time = last_successful_time;
            inst.terminated = true;
            inst.state = State::StepFailed;
            inst.log.log(
                FMI2_DISCARD,
                LOG_STATUS_DISCARD,
                &format!("fmi2DoStep at t = {t}: {message}"),
            );
            FMI2_DISCARD
        }
        StepOutcome::Error(e) => fail(inst, &format!("fmi2DoStep at t = {t}: {e}")),
    }
}

/// Shared body of the `fmi2Get*Status` functions.
///
/// # Safety
/// See [`call`]; `value` is writable.
unsafe fn status<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    kind: fmi2StatusKind,
    value: *mut T,
    read: impl Fn(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        call::<M>(c, function, mask::GET_STATUS, |inst| {
            if value.is_null() {
                return fail(inst, &format!("{function}: value is NULL"));
            }
            match read(inst, kind) {
                Some(v) => {
                    *value = v;
                    FMI2_OK
                }
                None => {
                    // Not an error: the standard says an unavailable status is fmi2Discard.
                    inst.log.log(
                        FMI2_DISCARD,
                        LOG_STATUS_DISCARD,
                        &format!("{function}: status kind {kind} is not available from this FMU"),
                    );
                    FMI2_DISCARD
                }
            }
        })
    }
}

/// # Safety
/// See [`call`]; `value` is writable.
pub unsafe fn get_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    unsafe { status::<M, fmi2Status>(c, "fmi2GetStatus", kind, value, |_, _| None) }
}

/// # Safety
/// See [`call`]; `value` is writable.
pub unsafe fn get_real_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe {
        status::<M, f64>(c, "fmi2GetRealStatus", kind, value, |inst, k| {
            (k == FMI2_LAST_SUCCESSFUL_TIME).then_some(inst.last_successful_time)
        })
    }
}

/// # Safety
/// See [`call`]; `value` is writable.
pub unsafe fn get_integer_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { status::<M, i32>(c, "fmi2GetIntegerStatus", kind, value, |_, _| None) }
}

/// # Safety
/// See [`call`]; `value` is writable.
pub unsafe fn get_boolean_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        status::<M, i32>(c, "fmi2GetBooleanStatus", kind, value, |inst, k| {
            (k == FMI2_TERMINATED).then_some(inst.terminated as i32)
        })
    }
}

/// # Safety
/// See [`call`]; `value` is writable.
pub unsafe fn get_string_status<M: Model>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe { status::<M, fmi2String>(c, "fmi2GetStringStatus", kind, value, |_, _| None) }
}

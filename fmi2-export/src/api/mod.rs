//! The 34 FMI 2.0 co-simulation functions, generic over the model. `export_fmi2!` emits
//! one-line `extern "C"` shims into these. Every function:
//! - checks the instance pointer and the state machine (mask) first,
//! - catches panics, so nothing unwinds into the host,
//! - logs a message naming the function, the variable or argument and the value before it
//!   returns an error status.
//!
//! One file per concern: [`lifecycle`] (instantiate .. reset), [`values`] (get/set of every
//! type), [`step`] (do_step, cancel, status), [`state`] (FMU state), [`unsupported`]. The
//! functions are re-exported here, so `api::<fn>` is the one public path.

mod lifecycle;
mod state;
mod step;
mod unsupported;
mod values;

pub use lifecycle::{
    enter_initialization_mode, exit_initialization_mode, free_instance, instantiate, reset,
    set_debug_logging, setup_experiment, terminate,
};
pub use state::{
    deserialize_fmu_state, free_fmu_state, get_fmu_state, serialize_fmu_state,
    serialized_fmu_state_size, set_fmu_state,
};
#[cfg(test)]
pub(crate) use step::positive_finite;
pub use step::{
    cancel_step, do_step, get_boolean_status, get_integer_status, get_real_status, get_status,
    get_string_status,
};
pub use unsupported::{
    get_directional_derivative, get_real_output_derivatives, set_real_input_derivatives,
};
pub use values::{get, get_string, set, set_string};

use crate::ffi::*;
use crate::instance::*;
use crate::model::*;
use std::ffi::c_char;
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

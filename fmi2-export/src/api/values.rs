//! `fmi2Get*` and `fmi2Set*` of every type: a fast path for one value, a general path
//! for the rest.

use super::*;
use std::ffi::CString;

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

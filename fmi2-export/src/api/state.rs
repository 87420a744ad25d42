//! The FMU state functions: get, set, free, serialize, deserialize.

use super::*;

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

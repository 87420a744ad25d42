//! `fmi2DoStep`, `fmi2CancelStep` and the `fmi2Get*Status` functions.

use super::*;

/// # Safety
/// See [`call`].
pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    // Steps are synchronous, so the instance is never in stepInProgress and this is
    // always an illegal call sequence.
    unsafe { call::<M>(c, "fmi2CancelStep", mask::CANCEL_STEP, |_| FMI2_OK) }
}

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
            if !positive_finite(h) {
                return bad_step_size(inst, h);
            }
            let now = inst.clock.now();
            // The master's point is usually the clock's time exactly (it counts steps
            // the same way): the tolerance is computed only when it is not.
            if !t.is_finite() || (t != now && !inst.clock.matches_at(now, t, h)) {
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

/// `h > 0 && h < inf` (so not NaN) on the bits, in one compare: the positive finite
/// non-zero doubles are exactly the bit patterns 1 ..= 0x7FEF_FFFF_FFFF_FFFF (LLVM turns
/// the two float compares into a dozen integer instructions).
#[inline(always)]
pub(crate) fn positive_finite(h: f64) -> bool {
    h.to_bits().wrapping_sub(1) < f64::MAX.to_bits()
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

//! Instantiation, logging set-up and the life-cycle transitions (setup .. reset).

use super::*;
use std::ffi::CString;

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

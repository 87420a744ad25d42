//! The FMI 2.0 Co-Simulation export layer, written once for every FMU of the project.
//!
//! A model implements [`Model`] (identity, variable table, physics callbacks); the layer
//! owns the instance state machine, call-sequence checks, logging through the host,
//! value-reference dispatch, FMU state, panic containment and the XML. One invocation of
//! [`export_fmi2!`] in the model's cdylib emits the 34 C symbols.

/// The raw C-ABI functions behind the `export_fmi2!` shims: unsafe, generic over the
/// model, not an API to call from Rust.
#[doc(hidden)]
pub mod api;
pub mod ffi;
pub mod instance;
pub mod model;
#[doc(hidden)]
pub mod panic;
pub mod state;
pub mod table;
pub mod testing;
pub mod uri;
pub mod xml;

#[cfg(test)]
mod tests;

pub use instance::Scalar;
pub use model::*;
pub use state::StateError;
pub use xml::{model_description, print_model_description};

/// Emits the 34 `fmi2*` co-simulation symbols for the model type `$model`, each a
/// one-line shim into [`api`]. Use it once, in the FMU's cdylib crate.
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::fmi2_functions!(fmi2_exports, $model, #[no_mangle]);
    };
}

/// The 34 shims of [`export_fmi2!`] in `pub mod $module`, with the given attribute on
/// each (`#[no_mangle]` there). Without one they are ordinary Rust items exporting no
/// symbol, so one Rust program can link several models and call each model's C ABI in
/// process (the fuzz targets: instrumented code, which a dlopened FMU is not);
/// `$module::lookup` gives each function by its FMI name. One table below lists every
/// shim (name, C signature, the `api` call), and `lookup` is made from the same table.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_functions {
    ($module:ident, $model:ty $(, #[$attr:meta])?) => {
        pub mod $module {
            #![allow(non_snake_case, dead_code, clippy::missing_safety_doc)]
            use super::*;
            use std::ffi::c_char;
            use $crate::api;
            use $crate::ffi::*;
            type M = $model;

            $(#[$attr])?
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                api::get_types_platform()
            }
            $(#[$attr])?
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                api::get_version()
            }

            $crate::fmi2_functions! { @table [$(#[$attr])?] [fmi2GetTypesPlatform fmi2GetVersion]
                fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize,
                    cats: *const fmi2String) -> fmi2Status
                    = api::set_debug_logging::<M>(c, on, n, cats);
                fmi2Instantiate(name: fmi2String, ty: fmi2Type, guid: fmi2String,
                    res: fmi2String, f: *const fmi2CallbackFunctions, visible: fmi2Boolean,
                    logging: fmi2Boolean) -> fmi2Component
                    = api::instantiate::<M>(name, ty, guid, res, f, visible, logging);
                fmi2FreeInstance(c: fmi2Component) = api::free_instance::<M>(c);
                fmi2SetupExperiment(c: fmi2Component, tol_defined: fmi2Boolean, tol: fmi2Real,
                    start: fmi2Real, stop_defined: fmi2Boolean, stop: fmi2Real) -> fmi2Status
                    = api::setup_experiment::<M>(c, tol_defined, tol, start, stop_defined, stop);
                fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status
                    = api::enter_initialization_mode::<M>(c);
                fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status
                    = api::exit_initialization_mode::<M>(c);
                fmi2Terminate(c: fmi2Component) -> fmi2Status = api::terminate::<M>(c);
                fmi2Reset(c: fmi2Component) -> fmi2Status = api::reset::<M>(c);
                // Values: one generic path per direction (`api::get`, `api::set`) for the
                // numeric types, Strings apart (their memory).
                values fmi2GetReal fmi2SetReal: fmi2Real = f64;
                values fmi2GetInteger fmi2SetInteger: fmi2Integer = i32;
                values fmi2GetBoolean fmi2SetBoolean: fmi2Boolean = bool;
                fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize,
                    v: *mut fmi2String) -> fmi2Status = api::get_string::<M>(c, vr, n, v);
                fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize,
                    v: *const fmi2String) -> fmi2Status = api::set_string::<M>(c, vr, n, v);
                // FMU state.
                fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status
                    = api::get_fmu_state::<M>(c, s);
                fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status
                    = api::set_fmu_state::<M>(c, s);
                fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status
                    = api::free_fmu_state::<M>(c, s);
                fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate,
                    size: *mut usize) -> fmi2Status
                    = api::serialized_fmu_state_size::<M>(c, s, size);
                fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, b: *mut fmi2Byte,
                    size: usize) -> fmi2Status = api::serialize_fmu_state::<M>(c, s, b, size);
                fmi2DeSerializeFMUstate(c: fmi2Component, b: *const fmi2Byte, size: usize,
                    s: *mut fmi2FMUstate) -> fmi2Status
                    = api::deserialize_fmu_state::<M>(c, b, size, s);
                // Derivatives: not supported (the capability flags say so).
                fmi2GetDirectionalDerivative(c: fmi2Component, _u: *const fmi2ValueReference,
                    _nu: usize, _z: *const fmi2ValueReference, _nz: usize,
                    _dz: *const fmi2Real, _du: *mut fmi2Real) -> fmi2Status
                    = api::get_directional_derivative::<M>(c);
                fmi2SetRealInputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference,
                    _n: usize, _o: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status
                    = api::set_real_input_derivatives::<M>(c);
                fmi2GetRealOutputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference,
                    _n: usize, _o: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status
                    = api::get_real_output_derivatives::<M>(c);
                // Stepping and its status.
                fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real,
                    no_prior: fmi2Boolean) -> fmi2Status = api::do_step::<M>(c, t, h, no_prior);
                fmi2CancelStep(c: fmi2Component) -> fmi2Status = api::cancel_step::<M>(c);
                fmi2GetStatus(c: fmi2Component, k: fmi2StatusKind,
                    v: *mut fmi2Status) -> fmi2Status = api::get_status::<M>(c, k, v);
                fmi2GetRealStatus(c: fmi2Component, k: fmi2StatusKind,
                    v: *mut fmi2Real) -> fmi2Status = api::get_real_status::<M>(c, k, v);
                fmi2GetIntegerStatus(c: fmi2Component, k: fmi2StatusKind,
                    v: *mut fmi2Integer) -> fmi2Status = api::get_integer_status::<M>(c, k, v);
                fmi2GetBooleanStatus(c: fmi2Component, k: fmi2StatusKind,
                    v: *mut fmi2Boolean) -> fmi2Status = api::get_boolean_status::<M>(c, k, v);
                fmi2GetStringStatus(c: fmi2Component, k: fmi2StatusKind,
                    v: *mut fmi2String) -> fmi2Status = api::get_string_status::<M>(c, k, v);
            }
        }
    };
    // The table: every shim, then `lookup` over them and the `safe` ones named first.
    (@table [$($attr:tt)*] [$($safe:ident)*] $($shims:tt)*) => {
        $crate::fmi2_functions!(@shims [$($attr)*] $($shims)*);
        $crate::fmi2_functions!(@lookup [$($safe)*] $($shims)*);
    };
    // `values GET SET: FFI = T`: the getter and setter of a numeric type.
    (@shims [$($attr:tt)*] values $get:ident $set:ident: $ffi:ty = $t:ty; $($rest:tt)*) => {
        $crate::fmi2_functions!(@shims [$($attr)*]
            $get(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut $ffi)
                -> fmi2Status = api::get::<M, $t>(c, vr, n, v);
            $set(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const $ffi)
                -> fmi2Status = api::set::<M, $t>(c, vr, n, v);
            $($rest)*);
    };
    (@shims [$($attr:tt)*] $name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $call:expr;
        $($rest:tt)*) => {
        $($attr)*
        pub unsafe extern "C" fn $name($($arg: $ty),*) $(-> $ret)? {
            unsafe { $call }
        }
        $crate::fmi2_functions!(@shims [$($attr)*] $($rest)*);
    };
    (@shims [$($attr:tt)*]) => {};
    // `lookup`: the names collected from the table.
    (@lookup [$($names:ident)*] values $get:ident $set:ident: $ffi:ty = $t:ty; $($rest:tt)*) => {
        $crate::fmi2_functions!(@lookup [$($names)* $get $set] $($rest)*);
    };
    (@lookup [$($names:ident)*] $name:ident($($arg:ident: $ty:ty),*) $(-> $ret:ty)? = $call:expr;
        $($rest:tt)*) => {
        $crate::fmi2_functions!(@lookup [$($names)* $name] $($rest)*);
    };
    (@lookup [$($names:ident)*]) => {
        /// The function named `name` (an FMI 2.0 function name), if it is one.
        pub fn lookup(name: &str) -> Option<*const std::ffi::c_void> {
            let f: *const std::ffi::c_void = match name {
                $(stringify!($names) => $names as *const _,)*
                _ => return None,
            };
            Some(f)
        }
    };
}

//! The FMU models linked into the fuzz target and called through their C ABI in process:
//! the export layer's 34 shims per model, without exported symbols (so the models can
//! share one program). libFuzzer then sees the coverage of the export layer and the
//! models' code, which a dlopened packaged library (not instrumented) hides. The model
//! description and resources still come from the packaged FMU (`target/fmu/<id>.fmu`).
#![allow(dead_code)]

use mrd_aas::fmi_seq::Runner;
use mrd_aas::{Fmi2, Fmu};
use std::ffi::c_void;

fmi2_export::fmi2_functions!(plant, mrd_aas_plant::PlantFmu);
fmi2_export::fmi2_functions!(controller, mrd_aas_controller::ControllerFmu);
fmi2_export::fmi2_functions!(delay, mrd_aas_delay::DelayFmu);
fmi2_export::fmi2_functions!(osc, oscillator::Oscillator);

/// The packaged FMU `id` with the functions of its model linked here.
pub fn fmu(id: &str) -> Fmu {
    let lookup: fn(&str) -> Option<*const c_void> = match id {
        "mrd_aas_plant" => plant::lookup,
        "mrd_aas_controller" => controller::lookup,
        "mrd_aas_delay" => delay::lookup,
        "oscillator" => osc::lookup,
        _ => panic!("no linked model {id}"),
    };
    // SAFETY: each lookup is the `fmi2_functions!` table of that model, whose items have
    // the FMI 2.0 signatures of their names.
    Fmu::open_with(id, |_| unsafe { Fmi2::linked(lookup) })
}

/// A sequence runner on the linked model `id`.
pub fn runner(id: &str, excluded: &[&str], profiles: &[&[(&str, &str)]]) -> Runner {
    Runner::with_fmu(fmu(id), excluded, profiles)
}

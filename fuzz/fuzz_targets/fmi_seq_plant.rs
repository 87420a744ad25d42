//! FMI call sequences decoded from bytes on the packaged mrd_aas_plant FMU (C ABI).
#![no_main]
mod common;
use libfuzzer_sys::fuzz_target;
use mrd_aas::fmi_seq::Runner;
use std::sync::OnceLock;

static RUNNER: OnceLock<Runner> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let runner =
        RUNNER.get_or_init(|| Runner::new("mrd_aas_plant", &[], mrd_aas::fmi_seq::PLANT_PROFILES));
    common::run(runner, data);
});

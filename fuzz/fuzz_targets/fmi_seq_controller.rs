//! FMI call sequences decoded from bytes on the mrd_aas_controller model, linked in process and
//! called through its C ABI (the export layer's shims), so its code is instrumented.
#![no_main]
mod common;
mod linked;
use libfuzzer_sys::fuzz_target;
use mrd_aas::fmi_seq::Runner;
use std::sync::OnceLock;

static RUNNER: OnceLock<Runner> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let runner = RUNNER.get_or_init(|| linked::runner("mrd_aas_controller", &[], &[]));
    common::run(runner, data);
});

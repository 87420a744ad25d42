//! FMI call sequences decoded from bytes on the oscillator model (the test FMU; its
//! deliberate panic switch is never set), linked in process and called through its C
//! ABI (the export layer's shims), so its code is instrumented.
#![no_main]
mod common;
mod linked;
use libfuzzer_sys::fuzz_target;
use mrd_aas::fmi_seq::Runner;
use std::sync::OnceLock;

static RUNNER: OnceLock<Runner> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let runner = RUNNER.get_or_init(|| linked::runner("oscillator", &["panic_in_step"], &[]));
    common::run(runner, data);
});

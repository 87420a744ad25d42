//! Bytes into fmi2DeSerializeFMUstate of each packaged FMU (first byte: which FMU).
#![no_main]
use libfuzzer_sys::fuzz_target;
use mrd_aas::fmi_seq::{Runner, PLANT_PROFILES};
use std::sync::OnceLock;

static RUNNERS: OnceLock<[Runner; 3]> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let runners = RUNNERS.get_or_init(|| {
        [
            Runner::new("mrd_aas_plant", &[], PLANT_PROFILES),
            Runner::new("mrd_aas_controller", &[], &[]),
            Runner::new("oscillator", &["panic_in_step"], &[]),
        ]
    });
    let Some((&which, bytes)) = data.split_first() else {
        return;
    };
    let r = &runners[which as usize % 3];
    let findings = r.restore_crafted(bytes);
    if !findings.is_empty() {
        panic!("{}: {findings:#?}", r.fmu.id);
    }
});

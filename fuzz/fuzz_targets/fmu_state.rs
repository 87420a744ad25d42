//! Bytes into fmi2DeSerializeFMUstate of each model, linked in process and called through
//! its C ABI (first byte: which model, in the order of `IDS`).
#![no_main]
mod linked;
use libfuzzer_sys::fuzz_target;
use mrd_aas::fmi_seq::{Runner, PLANT_PROFILES};
use std::sync::OnceLock;

/// The models by the input's first byte (seeds: `write_fmu_state_seeds` in
/// tests/fmi_sequences.rs writes the same order).
const IDS: [&str; 4] = [
    "mrd_aas_plant",
    "mrd_aas_controller",
    "oscillator",
    "mrd_aas_delay",
];

static RUNNERS: OnceLock<Vec<Runner>> = OnceLock::new();

fuzz_target!(|data: &[u8]| {
    let runners = RUNNERS.get_or_init(|| {
        IDS.iter()
            .map(|&id| match id {
                "mrd_aas_plant" => linked::runner(id, &[], PLANT_PROFILES),
                "oscillator" => linked::runner(id, &["panic_in_step"], &[]),
                _ => linked::runner(id, &[], &[]),
            })
            .collect()
    });
    let Some((&which, bytes)) = data.split_first() else {
        return;
    };
    let r = &runners[which as usize % runners.len()];
    let findings = r.restore_crafted(bytes);
    if !findings.is_empty() {
        panic!("{}: {findings:#?}", r.fmu.id);
    }
});

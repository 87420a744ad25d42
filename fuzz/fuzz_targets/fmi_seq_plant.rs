//! FMI call sequences decoded from bytes on the mrd_aas_plant model, linked in process
//! and called through its C ABI (the export layer's shims), so its code is instrumented.
#![no_main]
mod common;
mod linked;
use libfuzzer_sys::fuzz_target;
use mrd_aas::fmi_seq::Runner;
use std::sync::OnceLock;

static RUNNER: OnceLock<Runner> = OnceLock::new();

/// The proptest's start profiles (`PLANT_PROFILES`) with `h_int` = 1 ms: a step of a
/// given length then takes a tenth of the substeps (the 20 s steps took most of the
/// time: 230 inputs per CPU-second instead of about 500). Profiles only pick start
/// values; a sequence can still set `h_int` (its start value 1e-4 s among them) and
/// every other variable to anything, so the calls explored are the same.
const PROFILES: &[&[(&str, &str)]] = &[
    &[("road_class", "flat"), ("h_int", "1e-3")],
    &[("N_road", "4"), ("road_knot_spacing", "0.05"), ("h_int", "1e-3")],
    &[("road_class", "flat"), ("v", "100"), ("h_int", "1e-3")],
];

fuzz_target!(|data: &[u8]| {
    let runner = RUNNER.get_or_init(|| linked::runner("mrd_aas_plant", &[], PROFILES));
    common::run(runner, data);
});

//! State-machine test through the C ABI: random FMI 2.0 call sequences on each packaged
//! FMU, checked against the standard's co-simulation state table (the oracle is in
//! `tests/support/fmi_seq.rs`, shared with the fuzz targets in `fuzz/`).
//!
//! `FMI_SEQ_CASES` overrides the number of sequences per FMU (default 10,000).

use mrd_aas::fmi_seq::{decode, Runner};
use proptest::prelude::*;
use proptest::test_runner::{Config, FileFailurePersistence, TestRunner};

fn cases() -> u32 {
    std::env::var("FMI_SEQ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10_000)
}

/// Runs `cases()` random sequences of up to 48 calls on `id`; fails with the shrunk
/// sequence and what the FMU did wrong.
fn sequences(id: &str, excluded: &[&str], profiles: &[&[(&str, &str)]]) {
    let runner = Runner::new(id, excluded, profiles);
    let config = Config {
        cases: cases(),
        failure_persistence: Some(Box::new(FileFailurePersistence::Off)),
        // Deterministic: the same sequences on every run (proptest's fixed seed).
        rng_algorithm: proptest::test_runner::RngAlgorithm::ChaCha,
        ..Config::default()
    };
    let mut tr = TestRunner::new_with_rng(
        config,
        proptest::test_runner::TestRng::from_seed(
            proptest::test_runner::RngAlgorithm::ChaCha,
            &[7u8; 32],
        ),
    );
    let started = std::time::Instant::now();
    let result = tr.run(&prop::collection::vec(any::<u8>(), 0..400), |bytes| {
        let ops = decode(&bytes, 48);
        let findings = runner.run(&ops);
        prop_assert!(
            findings.is_empty(),
            "{id}: {findings:#?}\nsequence: {ops:#?}"
        );
        Ok(())
    });
    eprintln!(
        "{id}: {} sequences in {:.1} s",
        cases(),
        started.elapsed().as_secs_f64()
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn oscillator_call_sequences_follow_the_state_table() {
    // `panic_in_step` is the test FMU's deliberate panic (tested in conformance.rs).
    sequences("oscillator", &["panic_in_step"], &[]);
}

#[test]
fn plant_call_sequences_follow_the_state_table() {
    sequences("mrd_aas_plant", &[], mrd_aas::fmi_seq::PLANT_PROFILES);
}

#[test]
fn controller_call_sequences_follow_the_state_table() {
    sequences("mrd_aas_controller", &[], &[]);
}

/// The sequence targets' regression inputs (`fuzz/regressions/fmi_seq_<model>/`: what
/// the fuzz campaigns found), decoded as the fuzz targets decode them and run through the
/// same oracle here (the plant with the proptest's start profiles; its fuzz target's differ
/// in h_int only), so the normal suite checks them without the nightly toolchain.
/// Among them, found by this stop's long campaign on the controller (after 510,531
/// executions), the plant (900,664) and the oscillator (553,107): a damaged FMU state the
/// FMU accepted, restored a second time after an fmi2Error; the oracle had assumed the
/// instance state it was in when the bytes were read, while the FMU restores the one
/// inside them (a false finding of the oracle, fixed: it now resets after restoring a
/// crafted state).
#[test]
fn sequences_found_by_the_fuzz_campaigns_follow_the_state_table() {
    let plant = mrd_aas::fmi_seq::PLANT_PROFILES;
    for (target, id, excluded, profiles) in [
        ("fmi_seq_controller", "mrd_aas_controller", &[][..], &[][..]),
        ("fmi_seq_plant", "mrd_aas_plant", &[], plant),
        ("fmi_seq_oscillator", "oscillator", &["panic_in_step"], &[]),
    ] {
        let dir = mrd_aas::workspace_root()
            .join("fuzz/regressions")
            .join(target);
        let runner = Runner::new(id, excluded, profiles);
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            // The fuzz targets' bound on calls per input (fuzz_targets/common.rs).
            let ops = decode(&std::fs::read(&path).unwrap(), 64);
            let findings = runner.run(&ops);
            assert!(findings.is_empty(), "{}: {findings:#?}", path.display());
            n += 1;
        }
        assert!(n >= 1, "no input in {}", dir.display());
    }
}

/// Writes the seed corpus of the `fmu_state` fuzz target (serialized states of each FMU
/// in several machine states, prefixed by the FMU's index in the target's `IDS`).
#[test]
#[ignore = "writes fuzz/seeds/fmu_state; run after a change of the state format"]
fn write_fmu_state_seeds() {
    let dir = mrd_aas::workspace_root().join("fuzz/seeds/fmu_state");
    std::fs::create_dir_all(&dir).unwrap();
    for (i, (id, profiles)) in [
        ("mrd_aas_plant", mrd_aas::fmi_seq::PLANT_PROFILES),
        ("mrd_aas_controller", &[][..]),
        ("oscillator", &[][..]),
        ("mrd_aas_delay", &[][..]),
    ]
    .into_iter()
    .enumerate()
    {
        let r = Runner::new(id, &[], profiles);
        for (name, blob) in r.state_blobs() {
            let mut b = vec![i as u8];
            b.extend_from_slice(&blob);
            std::fs::write(dir.join(format!("{id}_{name}")), b).unwrap();
        }
    }
}

#[test]
fn delay_call_sequences_follow_the_state_table() {
    sequences("mrd_aas_delay", &[], &[]);
}

#[test]
fn signal_call_sequences_follow_the_state_table() {
    sequences("mrd_aas_signal", &[], &[]);
}

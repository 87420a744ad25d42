//! Network JSON (the controller's resources/rbf_network.json) through
//! `suspension::rbf::RbfNetwork::from_json_str`: any text gives a network or an error,
//! never a panic; an accepted network with ordinary weights evaluates to finite outputs and survives a
//! save/load round trip unchanged.
#![no_main]
use libfuzzer_sys::fuzz_target;
use suspension::rbf::RbfNetwork;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(net) = RbfNetwork::from_json_str(text, "fuzz.json") else {
        return;
    };
    // Cap the work per input (a valid network may be large).
    if net.len() > 100_000 {
        return;
    }
    // Finite weights of ordinary size give a finite output (a Gaussian basis is <= 1).
    if net.weights().iter().all(|w| w.abs() < 1e150) {
        for chi in [[0.0, 0.0, 0.0], [1.0, -1.0, 0.5], [-3.0, 2.0, 10.0]] {
            let y = net.output(&chi);
            assert!(y.is_finite(), "output {y} at {chi:?}");
        }
    }
    let saved = net.to_json_string();
    let back = RbfNetwork::from_json_str(&saved, "round trip").expect("a saved network loads");
    assert_eq!(
        back.to_json_string(),
        saved,
        "round trip changed the network"
    );
});

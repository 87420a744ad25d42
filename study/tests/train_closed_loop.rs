//! What the trained network buys in closed loop, without FMUs (issue 5): the plant and the
//! adaptive controller from `suspension`, flat road, no delay, 300 kg, the Table 3
//! setpoint, ride-height connection. Without the network the controller's mass estimate
//! carries the damper force its tanh model lacks (mostly the accumulator, 1000 N/m x
//! 50 mm): a reference simulation measured about 5.4 kg during the +50 mm stage. With the
//! network the controller ships, the error there must be <= 1 kg. (Two 20 s runs at 1 ms:
//! about 1 s in a debug build.)
use std::path::PathBuf;
use study::closed_loop::{closed_loop, ClosedLoopConfig};
use suspension::rbf::RbfNetwork;

fn shipped() -> RbfNetwork {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-controller/resources/rbf_network.json");
    RbfNetwork::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn shipped_network_removes_the_mass_estimate_error_at_plus_50_mm() {
    let off = closed_loop(&ClosedLoopConfig::default()).unwrap();
    let on = closed_loop(&ClosedLoopConfig {
        network: Some(shipped()),
        ..ClosedLoopConfig::default()
    })
    .unwrap();
    for (a, b) in off.iter().zip(&on) {
        println!(
            "{:>2}-{:<2} s: RMSE {:.4} -> {:.4} mm, mass error at end {:+.3} -> {:+.3} kg, max {:.3} -> {:.3} kg",
            a.from, a.to, a.rmse_mm, b.rmse_mm, a.mass_error_end, b.mass_error_end,
            a.mass_error_max, b.mass_error_max
        );
    }
    // Window 10-13 s: the settled part of the +50 mm stage.
    let (a, b) = (&off[2], &on[2]);
    assert_eq!((a.from, a.to), (10.0, 13.0));
    // The reference figure without a network (about 5.4 kg): the run shows the problem.
    assert!(
        (4.5..6.5).contains(&a.mass_error_max),
        "network off: {} kg",
        a.mass_error_max
    );
    assert!(
        b.mass_error_max <= 1.0,
        "network on: {} kg",
        b.mass_error_max
    );
    // During the rise too (5-10 s).
    assert!(
        on[1].mass_error_max <= 1.0,
        "5-10 s: {} kg",
        on[1].mass_error_max
    );
}

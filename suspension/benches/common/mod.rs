//! Shared by the controller benches.

use suspension::control::ControllerInputs;

/// Synthetic measured signals at step `k` (1 ms steps): a body moving around the 50 mm
/// setpoint with a road-like 7 rad/s component, so the estimators, the filter and the
/// schedule all work.
pub fn inputs(k: usize) -> ControllerInputs {
    let t = k as f64 * 1e-3;
    ControllerInputs {
        x1: 0.05 + 0.004 * (7.0 * t).sin(),
        x2: 0.028 * (7.0 * t).cos(),
        x3: 5.5 + 0.05 * (7.0 * t).sin(),
        height_setpoint: 0.05,
        a_s: -0.196 * (7.0 * t).sin(),
        ..ControllerInputs::default()
    }
}

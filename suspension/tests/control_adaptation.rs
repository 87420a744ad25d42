//! Online adaptation of the network weights (eq. 29): against a force the controller's
//! model lacks, the adapted network must cut the tracking error. Run at gamma_w = 1e6
//! (the default 1e4 is chosen for robustness on rough roads and adapts slowly).
mod control_common;
use control_common::*;
use suspension::control::{Controller, ControllerParams};
use suspension::rbf::RbfNetwork;

/// An accumulator-like stiffness and a friction-like force: both functions of (x1, x2).
fn unmodelled(x1: f64, x2: f64) -> f64 {
    1000.0 * x1 + 5.0 * (x2 / 0.002).tanh()
}

fn rms_e1(adaptation: bool) -> (f64, f64) {
    let p = ControllerParams {
        tau_k: 0.0,
        adaptation,
        gamma_w: 1e6,
        ..ControllerParams::default()
    };
    let mut plant = MatchedPlant::at_rest(&p, 330.0);
    plant.extra_force = unmodelled;
    let mut c = Controller::new(p, Some(RbfNetwork::default_grid())).unwrap();
    let log = run_closed_loop(
        &mut c,
        &mut plant,
        Actuator::Duties,
        |t| if t >= 1.0 { 0.05 } else { 0.0 },
        1e-3,
        9000,
    );
    let e: Vec<f64> = log
        .iter()
        .filter(|s| s.t >= 1.0)
        .map(|s| s.x[0] - s.out.x_d)
        .collect();
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let w_max = c
        .network()
        .unwrap()
        .weights()
        .iter()
        .fold(0.0f64, |a, w| a.max(w.abs()));
    (rms, w_max)
}

#[test]
fn adaptation_reduces_the_error_from_an_unmodelled_force() {
    let (off, w_off) = rms_e1(false);
    let (on, w_on) = rms_e1(true);
    println!(
        "RMS e1 1-9 s: adaptation off {:.4} mm, on {:.4} mm; max |W| {w_on:.2} N",
        off * 1e3,
        on * 1e3
    );
    assert_eq!(w_off, 0.0);
    assert!(on < 0.5 * off, "adaptation on {on} m vs off {off} m");
    assert!(w_on < 50.0, "weights stay moderate: {w_on}");
}

//! `pe_accel = auto` (docs/control.md section 2): on the matched model of
//! tests/control_common, with the accelerometer connected it is the `a_s_input` law bit for
//! bit; with `a_s` left unconnected (0.0 at every sample) it falls back to the rate
//! derivative once the rate has moved, at the documented time, with exactly one warning
//! naming the input; a body at rest never triggers it.
mod control_common;
use control_common::*;
use suspension::control::adaptive::{AUTO_ACCEL_WAIT, AUTO_X2_MOVED};
use suspension::control::{AccelSource, Controller, ControllerParams};

const H: f64 = 1e-3;

struct Run {
    /// (m_s_hat, u) bits per step.
    out: Vec<(u64, u64)>,
    x2: Vec<f64>,
    m_err: Vec<f64>,
    /// (step, message) of every warning.
    warnings: Vec<(usize, String)>,
}

fn params(accel: AccelSource) -> ControllerParams {
    ControllerParams {
        tau_k: 0.0,
        pe_rate: 20.0,
        pe_filter_hz: 5.0,
        pe_accel: accel,
        ..ControllerParams::default()
    }
}

/// Closed loop on the matched plant: `mass(t)` the plant's mass; `accelerometer` false
/// leaves `a_s` at 0.0 (an unconnected input).
fn run(p: ControllerParams, mass: fn(f64) -> f64, accelerometer: bool, seconds: f64) -> Run {
    let mut plant = MatchedPlant::at_rest(&p, mass(0.0));
    let mut c = Controller::new(p, None).unwrap();
    let steps = (seconds / H).round() as usize;
    let mut r = Run {
        out: Vec::new(),
        x2: Vec::new(),
        m_err: Vec::new(),
        warnings: Vec::new(),
    };
    for k in 0..steps {
        plant.mass = mass(k as f64 * H);
        let i = plant.sample(0.0, accelerometer);
        r.x2.push(plant.x[1]);
        c.step(&i, H).expect("controller step");
        r.warnings
            .extend(c.take_warnings().into_iter().map(|w| (k, w)));
        let o = *c.outputs();
        r.out.push((o.m_s_hat.to_bits(), o.u.to_bits()));
        r.m_err.push(o.m_s_hat - plant.mass);
        plant.advance(&o, Actuator::IdealU, H, 4);
    }
    r
}

fn mass_step(t: f64) -> f64 {
    if t >= 1.0 {
        330.0
    } else {
        300.0
    }
}

#[test]
fn auto_with_the_accelerometer_connected_is_the_a_s_input_law_bit_for_bit() {
    let auto = run(params(AccelSource::Auto), mass_step, true, 5.0);
    let input = run(params(AccelSource::Input), mass_step, true, 5.0);
    assert_eq!(auto.out, input.out);
    assert!(auto.warnings.is_empty(), "{:?}", auto.warnings);
    // The rate did move (the test would prove nothing otherwise).
    assert!(auto.x2.iter().any(|v| v.abs() > 2.0 * AUTO_X2_MOVED));
}

#[test]
fn auto_without_an_accelerometer_falls_back_once_at_the_documented_time() {
    let auto = run(params(AccelSource::Auto), mass_step, false, 6.0);
    let blind = run(params(AccelSource::Input), mass_step, false, 6.0);
    // The step at which the rate first left its start value by AUTO_X2_MOVED; the switch
    // comes AUTO_ACCEL_WAIT later (that step counted as the first of the wait).
    let moved = auto
        .x2
        .iter()
        .position(|v| (v - auto.x2[0]).abs() > AUTO_X2_MOVED)
        .expect("the rate moves after the mass step");
    assert!(moved as f64 * H >= 1.0, "moved at step {moved}");
    let switch = moved + (AUTO_ACCEL_WAIT / H).round() as usize - 1;
    assert_eq!(auto.warnings.len(), 1, "{:?}", auto.warnings);
    let (k, w) = &auto.warnings[0];
    assert_eq!(*k, switch, "{w}");
    assert!(
        w.contains("pe_accel = auto") && w.contains("input a_s") && w.contains("rate derivative"),
        "{w}"
    );
    // Until the rate moved it is the a_s_input law reading 0.0 (right for a body at rest);
    // then the prediction error waits for the switch instead of reading a wrong 0.
    // (u reads the estimate's rate, so the step `moved` itself differs.)
    assert!(auto.out[..moved] == blind.out[..moved]);
    assert_ne!(auto.out[moved], blind.out[moved]);
    // After the fallback the estimate still identifies the mass (matched model: the rate
    // derivative is the body's acceleration here).
    let last = auto.m_err.len() - 1;
    assert!(auto.m_err[last].abs() < 1.0, "{}", auto.m_err[last]);
}

#[test]
fn a_body_at_rest_never_triggers_the_fallback() {
    let r = run(params(AccelSource::Auto), |_| 300.0, false, 5.0);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    let input = run(params(AccelSource::Input), |_| 300.0, false, 5.0);
    assert_eq!(r.out, input.out);
}

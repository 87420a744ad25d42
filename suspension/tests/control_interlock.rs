//! The wrong-way interlock (`wrong_way_band`, docs/control.md section 4c) on the matched
//! model of tests/control_common: with it no valve acts the wrong way by more than the
//! band, for every law; without it the same runs do.
mod control_common;
use control_common::*;
use suspension::control::{Controller, ControllerParams, Law};

const H: f64 = 1e-3;

/// Steps (of 8 s) where a valve is open the wrong way by more than 2 mm: deflating while
/// the body is more than 2 mm below `x_d`, or inflating while more than 2 mm above. The
/// plant's mass steps 300 -> 345 kg at 2 s (the estimate lags it) and the setpoint goes
/// +30 mm at 0.5 s and back to 0 at 5 s.
fn wrong_way_steps(p: ControllerParams) -> (usize, usize) {
    let mut c = Controller::new(p.clone(), None).unwrap();
    let mut plant = MatchedPlant::at_rest(&p, 300.0);
    let (mut deflating, mut inflating) = (0, 0);
    for k in 0..8000 {
        let t = k as f64 * H;
        plant.mass = if t >= 2.0 { 345.0 } else { 300.0 };
        let setpoint = if (0.5..5.0).contains(&t) { 0.03 } else { 0.0 };
        c.step(&plant.sample(setpoint, false), H)
            .expect("controller step");
        let o = *c.outputs();
        let e = plant.x[0] - o.x_d;
        deflating += usize::from(e < -0.002 && o.duty_deflate > 0.0);
        inflating += usize::from(e > 0.002 && o.duty_inflate > 0.0);
        plant.advance(&o, Actuator::Duties, H, 4);
    }
    (deflating, inflating)
}

#[test]
fn no_valve_acts_the_wrong_way_beyond_the_band() {
    for law in [Law::Adaptive, Law::Pi, Law::Hmpc] {
        let p = |band| ControllerParams {
            law,
            tau_k: 0.03,
            wrong_way_band: band,
            ..ControllerParams::default()
        };
        let free = wrong_way_steps(p(0.0));
        let held = wrong_way_steps(p(0.002));
        println!("{law:?}: wrong-way steps (deflating, inflating) without the interlock {free:?}, with {held:?}");
        assert!(
            free.0 + free.1 > 0,
            "{law:?}: the case has no wrong-way action to stop"
        );
        assert_eq!(held, (0, 0), "{law:?}");
    }
}

#[test]
fn the_band_is_checked() {
    let p = ControllerParams {
        wrong_way_band: -0.001,
        ..ControllerParams::default()
    };
    let e = Controller::new(p, None).unwrap_err().to_string();
    assert!(e.contains("wrong_way_band") && e.contains("-0.001"), "{e}");
}

#[test]
fn each_baseline_reads_its_own_band_and_zero_reads_the_shared_one() {
    let run = |p: ControllerParams| {
        let mut c = Controller::new(p.clone(), None).unwrap();
        let mut plant = MatchedPlant::at_rest(&p, 300.0);
        let mut bits = Vec::new();
        for k in 0..4000 {
            plant.mass = if k >= 1000 { 345.0 } else { 300.0 };
            c.step(&plant.sample(0.03, false), H)
                .expect("controller step");
            let o = *c.outputs();
            bits.push((o.duty_inflate.to_bits(), o.duty_deflate.to_bits()));
            plant.advance(&o, Actuator::Duties, H, 4);
        }
        bits
    };
    for law in [Law::Pi, Law::Hmpc] {
        let base = ControllerParams {
            law,
            tau_k: 0.03,
            ..ControllerParams::default()
        };
        let mut own = base.clone();
        match law {
            Law::Pi => own.pi_wrong_way_band = 0.002,
            _ => own.hmpc_wrong_way_band = 0.002,
        }
        let shared = ControllerParams {
            wrong_way_band: 0.002,
            ..base.clone()
        };
        assert_eq!(run(own.clone()), run(shared), "{law:?}");
        assert_ne!(run(own), run(base), "{law:?}: the band changed nothing");
    }
    // The adaptive law reads the shared band only.
    let p = |pi: f64| ControllerParams {
        tau_k: 0.03,
        pi_wrong_way_band: pi,
        hmpc_wrong_way_band: pi,
        ..ControllerParams::default()
    };
    assert_eq!(run(p(0.002)), run(p(0.0)));
}

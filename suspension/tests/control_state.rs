//! Controller state: clone and serialise mid-run, continue bit-identically (the network
//! adapts online, so its weights are part of the state); non-finite inputs are refused
//! with a message naming the input and the value, and leave the state untouched.

mod limits_common;
use limits_common::with_measurement;
use suspension::control::{Controller, ControllerInputs, ControllerOutputs, ControllerParams, Law};
use suspension::rbf::RbfNetwork;

fn inputs(k: usize) -> ControllerInputs {
    let t = k as f64 * 1e-3;
    ControllerInputs {
        x1: 0.02 + 0.003 * (6.0 * t).sin(),
        x2: 0.018 * (6.0 * t).cos(),
        x3: 5.45 + 0.04 * (6.0 * t).sin(),
        height_setpoint: if k > 200 { 0.05 } else { 0.0 },
        ..ControllerInputs::default()
    }
}

fn run(c: &mut Controller, from: usize, to: usize) -> Vec<ControllerOutputs> {
    (from..to)
        .map(|k| {
            c.step(&inputs(k), 1e-3).unwrap();
            *c.outputs()
        })
        .collect()
}

fn bits(o: &[ControllerOutputs]) -> Vec<u64> {
    o.iter()
        .flat_map(|o| {
            [
                o.duty_inflate,
                o.duty_deflate,
                o.u,
                o.e3,
                o.m_s_hat,
                o.f_delta_hat,
                o.z_a,
                o.x_d_dddot,
            ]
        })
        .map(f64::to_bits)
        .collect()
}

#[test]
fn restored_state_continues_bit_identically() {
    for law in [Law::Adaptive, Law::Hmpc, Law::Pi] {
        let p = ControllerParams {
            law,
            meas_filter_hz: 3.0,
            ..ControllerParams::default()
        };
        let mut c = Controller::new(p, Some(RbfNetwork::default_grid())).unwrap();
        run(&mut c, 0, 500);
        let cloned = c.clone();
        let bytes = bincode::serialize(&c).unwrap();
        let reference = run(&mut c, 500, 1000);
        let mut from_clone = cloned;
        let mut from_bytes: Controller = bincode::deserialize(&bytes).unwrap();
        assert_eq!(
            bits(&run(&mut from_clone, 500, 1000)),
            bits(&reference),
            "{law:?} clone"
        );
        assert_eq!(
            bits(&run(&mut from_bytes, 500, 1000)),
            bits(&reference),
            "{law:?} bytes"
        );
        if law == Law::Adaptive {
            // The weights did adapt, so the test covers them.
            assert!(c.network().unwrap().weights().iter().any(|&w| w != 0.0));
        }
    }
}

#[test]
fn non_finite_inputs_are_refused_by_name() {
    let mut c = Controller::new(
        ControllerParams::default(),
        Some(RbfNetwork::default_grid()),
    )
    .unwrap();
    run(&mut c, 0, 50);
    let before = c.clone();
    for (name, bad) in [
        ("x1", f64::NAN),
        ("x2", f64::INFINITY),
        ("x3", f64::NEG_INFINITY),
        ("height_setpoint", f64::NAN),
    ] {
        let i = with_measurement(inputs(50), name, bad);
        let e = c.step(&i, 1e-3).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains(&format!("{bad}")), "{e}");
        assert_eq!(c, before, "state unchanged after a refused step");
    }
    let mut i = inputs(50);
    i.x3 = -1.0;
    assert!(c.step(&i, 1e-3).unwrap_err().to_string().contains("x3"));
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let p = ControllerParams {
        m_max: 250.0,
        ..ControllerParams::default()
    };
    let e = Controller::new(p, None).unwrap_err().to_string();
    assert!(e.contains("m_max") && e.contains("250"), "{e}");
    let p = ControllerParams {
        k3: f64::NAN,
        ..ControllerParams::default()
    };
    assert!(Controller::new(p, None)
        .unwrap_err()
        .to_string()
        .contains("k3"));
}

//! Issue 16, the controller's side: every parameter and input has a range of
//! `suspension::ranges::CONTROLLER_RANGES`, refused outside it with a message naming the
//! variable, the value and the range; a saved controller cannot bring in what `new`
//! refuses; and no number a step is given makes a law panic.

mod limits_common;
use limits_common::{assert_ranges_hold, awkward_step, spoil_one, with_measurement};
use suspension::control::{
    check_input, check_integer_parameter, check_real_parameter, Controller, ControllerInputs,
    ControllerParams, Law, ReferenceMode, INPUT_NAMES,
};
use suspension::ranges::{controller_range, CONTROLLER_RANGES};
use suspension::rbf::RbfNetwork;

fn inputs() -> ControllerInputs {
    ControllerInputs {
        x1: 0.01,
        x2: 0.0,
        x3: 5.1,
        height_setpoint: 0.05,
        air_temperature: 293.15,
        ..ControllerInputs::default()
    }
}

fn assert_names(msg: &str, name: &str, value: &str, range: &str) {
    assert!(
        msg.contains(name) && msg.contains(value) && msg.contains(range),
        "expected {name}, {value} and {range} in: {msg}"
    );
}

#[test]
fn every_controller_parameter_and_input_has_a_range_holding_its_default() {
    let d = ControllerParams::default();
    assert_ranges_hold(d.real_fields(), controller_range);
    assert_ranges_hold(
        [
            ("hmpc_N", d.hmpc_horizon as f64),
            ("hmpc_substeps", d.hmpc_substeps as f64),
        ],
        controller_range,
    );
    for name in INPUT_NAMES {
        assert!(controller_range(name).is_some(), "{name}");
    }
    // Every Real parameter, 2 Integer ones, 10 inputs: nothing else in the table.
    assert_eq!(
        CONTROLLER_RANGES.len(),
        ControllerParams::default().real_fields().len() + 2 + 10
    );
    check_input("x3", inputs().x3).unwrap();
    check_input("air_temperature", inputs().air_temperature).unwrap();
}

#[test]
fn parameters_out_of_range_are_refused_by_name_value_and_range() {
    for (name, value, range) in [
        ("tau_k", 1e6, "[0, 1] s"),
        ("T_mpc", 1e-300, "[0.0001, 10] s"),
        ("omega_ref", 0.0, "[0.001, 1000] rad/s"),
        ("m_max", 1e9, "[1, 5000] kg"),
        ("gamma", 1.0, "[1.05, 1.67]"),
        ("I_damper", -1.0, "[0, 20] A"),
    ] {
        let msg = check_real_parameter(name, value).unwrap_err();
        assert_names(&msg, name, &value.to_string(), range);
    }
    let msg = check_real_parameter("k3", f64::NAN).unwrap_err();
    assert_names(&msg, "k3", "NaN", "finite");
    for (name, value) in [("hmpc_N", 11i64), ("hmpc_N", 0), ("hmpc_substeps", 1 << 40)] {
        let msg = check_integer_parameter(name, value).unwrap_err();
        assert_names(&msg, name, &value.to_string(), "[1, ");
    }
    // `new` refuses them too, by the same table.
    let p = ControllerParams {
        hmpc_horizon: 11,
        ..ControllerParams::default()
    };
    let msg = Controller::new(p, None).unwrap_err().to_string();
    assert_names(&msg, "hmpc_N", "11", "[1, 10]");
    let p = ControllerParams {
        tau_k: 5.0,
        ..ControllerParams::default()
    };
    let msg = Controller::new(p, None).unwrap_err().to_string();
    assert_names(&msg, "tau_k", "5", "[0, 1] s");
}

#[test]
fn inputs_out_of_range_are_refused_by_the_step_and_leave_the_state() {
    let mut c = Controller::new(ControllerParams::default(), None).unwrap();
    c.step(&inputs(), 1e-3).unwrap();
    let before = c.clone();
    for (name, value, range) in [
        ("x1", 5.0, "[-1, 1] m"),
        ("x2", -1e300, "[-50, 50] m/s"),
        ("x3", 1e9, "[0.001, 1000] bar"),
        ("height_setpoint", 2.0, "[-1, 1] m"),
    ] {
        let msg = check_input(name, value).unwrap_err();
        assert_names(&msg, name, &value.to_string(), range);
        let i = with_measurement(inputs(), name, value);
        let msg = c.step(&i, 1e-3).unwrap_err().to_string();
        assert_names(&msg, name, &value.to_string(), range);
        assert_eq!(c, before);
    }
    // The direct-feed reference inputs are checked only when they are used.
    let mut i = inputs();
    i.x_d_dddot = 1e300;
    c.step(&i, 1e-3).unwrap();
}

#[test]
fn a_step_longer_than_the_bound_is_refused_before_it_blows_the_states_up() {
    let mut c = Controller::new(ControllerParams::default(), None).unwrap();
    c.step(&inputs(), 1e-3).unwrap();
    let before = c.clone();
    for h in [1e300, 1.0001, f64::INFINITY, f64::NAN, 0.0, -1e-3] {
        let msg = c.step(&inputs(), h).unwrap_err().to_string();
        assert!(
            msg.contains(&format!("h = {h} s")) && msg.contains("(0, 1] s"),
            "{msg}"
        );
        assert_eq!(c, before);
    }
    c.step(&inputs(), 1.0).unwrap();
}

#[test]
fn a_saved_controller_with_a_parameter_new_refuses_is_not_read_back() {
    let params = ControllerParams {
        law: Law::Hmpc,
        ..ControllerParams::default()
    };
    let mut c = Controller::new(params, None).unwrap();
    c.step(&inputs(), 1e-3).unwrap();
    let mut v = serde_json::to_value(&c).unwrap();
    // Past the solver's fixed arrays: indexing them would panic in the next step.
    v["params"]["hmpc_horizon"] = serde_json::json!(11);
    let err = serde_json::from_value::<Controller>(v)
        .unwrap_err()
        .to_string();
    assert!(err.contains("hmpc_N") && err.contains("11"), "{err}");
    let back: Controller = serde_json::from_value(serde_json::to_value(&c).unwrap()).unwrap();
    assert_eq!(back, c);
}

#[test]
fn no_number_a_step_is_given_makes_a_law_panic() {
    let mut k = 0u64;
    for law in [Law::Adaptive, Law::Hmpc, Law::Pi] {
        for reference_mode in [ReferenceMode::Filter, ReferenceMode::Direct] {
            let params = ControllerParams {
                law,
                reference_mode,
                use_air_temperature: true,
                meas_filter_hz: 5.0,
                ..ControllerParams::default()
            };
            let mut c = Controller::new(params, Some(RbfNetwork::default_grid())).unwrap();
            for _ in 0..300 {
                k += 1;
                let mut i = inputs();
                spoil_one(
                    [
                        &mut i.x1,
                        &mut i.x2,
                        &mut i.x3,
                        &mut i.height_setpoint,
                        &mut i.x_d,
                        &mut i.x_d_dot,
                        &mut i.x_d_ddot,
                        &mut i.x_d_dddot,
                        &mut i.air_temperature,
                    ],
                    k,
                );
                let h = awkward_step(k);
                // Compared as bytes: bitwise for NaN, without the basis scratch.
                let before = bincode::serialize(&c).unwrap();
                if c.step(&i, h).is_err() {
                    assert_eq!(
                        bincode::serialize(&c).unwrap(),
                        before,
                        "{law:?}: a failed step changed the controller"
                    );
                } else {
                    let o = c.outputs();
                    assert!(
                        [o.u, o.e1, o.e2, o.e3, o.m_s_hat, o.z_a, o.e_n]
                            .iter()
                            .all(|v| v.is_finite()),
                        "{law:?}: a step that succeeded output a non-finite value: {o:?}"
                    );
                    assert!(
                        (0.0..=1.0).contains(&o.duty_inflate)
                            && (0.0..=1.0).contains(&o.duty_deflate),
                        "{law:?}: duties {} {}",
                        o.duty_inflate,
                        o.duty_deflate
                    );
                }
            }
        }
    }
}

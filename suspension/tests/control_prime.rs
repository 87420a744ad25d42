//! Before the first step the controller shows the start estimate its first step will use.

use suspension::control::{Controller, ControllerInputs, ControllerParams};

#[test]
fn prime_shows_the_static_balance_mass_and_the_first_step_keeps_it() {
    // The pressure that carries 345 kg: p = p_atm + m g / A_as, in bar.
    let x3 = 1.0133 + 345.0 * 9.807 / 0.0072 / 1e5;
    let inputs = ControllerInputs {
        x1: 0.0,
        x2: 0.0,
        x3,
        height_setpoint: 0.0,
        x_d: 0.0,
        x_d_dot: 0.0,
        x_d_ddot: 0.0,
        x_d_dddot: 0.0,
        air_temperature: 293.15,
        a_s: 0.0,
    };
    let mut c = Controller::new(ControllerParams::default(), None).unwrap();
    assert_eq!(
        c.outputs().m_s_hat,
        330.0,
        "before priming: the configured start"
    );
    c.prime(&inputs).unwrap();
    let primed = c.outputs().m_s_hat;
    assert!((primed - 345.0).abs() < 1e-9, "primed estimate {primed}");
    c.step(&inputs, 1e-3).unwrap();
    // One step of adaptation at rest on the balance moves the estimate by almost nothing.
    assert!(
        (c.outputs().m_s_hat - 345.0).abs() < 1e-6,
        "{}",
        c.outputs().m_s_hat
    );
    // Bad measurements are refused by prime as by step.
    let mut bad = inputs;
    bad.x3 = f64::NAN;
    let mut c = Controller::new(ControllerParams::default(), None).unwrap();
    assert!(c.prime(&bad).is_err());
}

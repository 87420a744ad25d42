//! Bad values of plant.md section 8: each gives an error (or a warning for a clamped
//! value) naming the variable and the value, and the last good state stays readable.

use suspension::plant::{
    DamperModel, InitMode, Plant, PlantError, PlantInputs, PlantParams, RoadClass, ValveMode,
};

fn plant() -> Plant {
    let mut p = Plant::new(
        PlantParams::default(),
        &PlantInputs::default(),
        0.0,
        Some(1.0),
    )
    .unwrap();
    for k in 0..10u64 {
        p.step(k as f64 * 1e-3, 1e-3, &PlantInputs::default())
            .unwrap();
    }
    p
}

#[test]
fn bad_inputs_are_refused_and_the_state_is_kept() {
    let base = PlantInputs::default();
    let cases: Vec<(PlantInputs, &str, &str)> = vec![
        (
            PlantInputs {
                m_s: f64::NAN,
                ..base
            },
            "m_s",
            "NaN",
        ),
        (PlantInputs { m_s: 0.0, ..base }, "m_s", "= 0"),
        (
            PlantInputs {
                m_s: -300.0,
                ..base
            },
            "m_s",
            "-300",
        ),
        (
            PlantInputs {
                m_s: f64::INFINITY,
                ..base
            },
            "m_s",
            "inf",
        ),
        (
            PlantInputs {
                duty_inflate: f64::NAN,
                ..base
            },
            "duty_inflate",
            "NaN",
        ),
        (
            PlantInputs {
                duty_deflate: f64::NEG_INFINITY,
                ..base
            },
            "duty_deflate",
            "-inf",
        ),
        (
            PlantInputs {
                damper_current: f64::NAN,
                ..base
            },
            "damper_current",
            "NaN",
        ),
        (
            PlantInputs {
                d_n: f64::INFINITY,
                ..base
            },
            "d_n",
            "inf",
        ),
        (
            PlantInputs {
                z_r_ext: f64::NAN,
                ..base
            },
            "z_r_ext",
            "NaN",
        ),
    ];
    for (inputs, name, value) in cases {
        let mut p = plant();
        let before = *p.outputs();
        let state = p.state();
        let err = p.step(p.time(), 1e-3, &inputs).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, PlantError::BadInput { .. }), "{msg}");
        assert!(msg.contains(name) && msg.contains(value), "{name}: {msg}");
        assert_eq!(*p.outputs(), before);
        assert_eq!(p.state(), state);
        assert!((p.time() - 0.01).abs() < 1e-15);
        // The plant goes on with good inputs.
        p.step(p.time(), 1e-3, &PlantInputs::default()).unwrap();
        // A bad initial input is refused by the constructor too.
        let err = Plant::new(PlantParams::default(), &inputs, 0.0, None).unwrap_err();
        assert!(err.to_string().contains(name), "{err}");
    }
}

#[test]
fn duties_outside_0_1_and_negative_current_are_clamped_with_a_warning() {
    let base = PlantInputs::default();
    for (inputs, name, value) in [
        (
            PlantInputs {
                duty_inflate: 1.5,
                ..base
            },
            "duty_inflate",
            "1.5",
        ),
        (
            PlantInputs {
                duty_inflate: -0.2,
                ..base
            },
            "duty_inflate",
            "-0.2",
        ),
        (
            PlantInputs {
                duty_deflate: 2.0,
                ..base
            },
            "duty_deflate",
            "= 2",
        ),
        (
            PlantInputs {
                damper_current: -0.1,
                ..base
            },
            "damper_current",
            "-0.1",
        ),
    ] {
        let mut p = plant();
        let mut q = plant();
        let warnings = p.step(p.time(), 1e-3, &inputs).unwrap();
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(
            warnings[0].contains(name) && warnings[0].contains(value),
            "{}",
            warnings[0]
        );
        // Same as the clamped value.
        let clamped = PlantInputs {
            duty_inflate: inputs.duty_inflate.clamp(0.0, 1.0),
            duty_deflate: inputs.duty_deflate.clamp(0.0, 1.0),
            damper_current: inputs.damper_current.max(0.0),
            ..inputs
        };
        assert!(q.step(q.time(), 1e-3, &clamped).unwrap().is_empty());
        assert_eq!(p.state(), q.state());
    }
}

#[test]
fn bad_parameters_are_refused_by_name_and_value() {
    let d = PlantParams::default();
    let cases: Vec<(PlantParams, &str, &str)> = vec![
        (
            PlantParams {
                speed_kmh: -40.0,
                ..d.clone()
            },
            "v",
            "-40",
        ),
        (
            PlantParams {
                speed_kmh: f64::NAN,
                ..d.clone()
            },
            "v",
            "NaN",
        ),
        (
            PlantParams {
                m_u: 0.0,
                ..d.clone()
            },
            "m_u",
            "0",
        ),
        (
            PlantParams {
                a_as: -1.0,
                ..d.clone()
            },
            "A_as",
            "-1",
        ),
        (
            PlantParams {
                h_int: 0.0,
                ..d.clone()
            },
            "h_int",
            "0",
        ),
        (
            PlantParams {
                t_pwm: f64::INFINITY,
                ..d.clone()
            },
            "T_pwm",
            "inf",
        ),
        (
            PlantParams {
                h_min_spring: 0.3,
                ..d.clone()
            },
            "h_min_spring",
            "0.3",
        ),
        (
            PlantParams {
                n_road: 1,
                ..d.clone()
            },
            "N_road",
            "1",
        ),
        (
            PlantParams {
                c_t: -5.0,
                ..d.clone()
            },
            "c_t",
            "-5",
        ),
        (
            PlantParams {
                p_reservoir_bar: 0.0,
                ..d.clone()
            },
            "P_r",
            "0",
        ),
    ];
    for (params, name, value) in cases {
        let err = Plant::new(params, &PlantInputs::default(), 0.0, None).unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains(&format!("parameter {name} =")) && msg.contains(value),
            "{name}: {msg}"
        );
    }
    // Unknown option names.
    for (err, name, value) in [
        (RoadClass::parse("Z").unwrap_err(), "road_class", "\"Z\""),
        (
            DamperModel::parse("linear").unwrap_err(),
            "damper_model",
            "\"linear\"",
        ),
        (
            ValveMode::parse("pulsed").unwrap_err(),
            "valve_mode",
            "\"pulsed\"",
        ),
        (InitMode::parse("").unwrap_err(), "init_mode", "\"\""),
    ] {
        let msg = err.to_string();
        assert!(
            msg.contains(name) && msg.contains(value) && msg.contains("allowed"),
            "{msg}"
        );
    }
    assert_eq!(RoadClass::parse("H").unwrap(), RoadClass::H);
    assert_eq!(
        DamperModel::parse("bouc_wen").unwrap(),
        DamperModel::BoucWen
    );
}

#[test]
fn bad_step_calls_are_refused() {
    let mut p = plant();
    let state = p.state();
    for h in [0.0, -1e-3, f64::NAN] {
        let msg = p
            .step(p.time(), h, &PlantInputs::default())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("step size h"), "{msg}");
    }
    let msg = p
        .step(0.5, 1e-3, &PlantInputs::default())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("0.5") && msg.contains("0.01"), "{msg}");
    assert_eq!(p.state(), state);
}

#[test]
fn spring_below_its_minimum_height_fails_the_step_and_keeps_the_last_good_state() {
    // Too little air for the load and the deflation valve wide open: the body sinks
    // onto the bump stop (h0 + delta < h_min_spring).
    let params = PlantParams {
        init_mode: InitMode::GivenPressure,
        p0_bar: 1.2,
        road_class: RoadClass::Flat,
        ..PlantParams::default()
    };
    let inputs = PlantInputs {
        duty_deflate: 1.0,
        ..PlantInputs::default()
    };
    let mut p = Plant::new(params, &inputs, 0.0, None).unwrap();
    let mut failure = None;
    for k in 0..10_000u64 {
        let before = *p.outputs();
        match p.step(k as f64 * 1e-3, 1e-3, &inputs) {
            Ok(_) => {}
            Err(e) => {
                failure = Some((e, before, k));
                break;
            }
        }
    }
    let (err, before, k) = failure.expect("the spring must hit the bump stop");
    let msg = err.to_string();
    println!("{msg}");
    assert!(
        msg.contains("h_min_spring") && msg.contains("spring height"),
        "{msg}"
    );
    assert!(matches!(err, PlantError::LeftDomain { .. }));
    // Last good state: the one at the start of the failed step.
    assert_eq!(*p.outputs(), before);
    assert!((p.time() - k as f64 * 1e-3).abs() < 1e-12);
    assert!(
        before.spring_height >= 0.02 && before.spring_height < 0.05,
        "{}",
        before.spring_height
    );
}

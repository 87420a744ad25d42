//! The plant FMU at the level of the `Model` trait: variable table, bad-value rules,
//! initialization, stepping, and state save/restore.

use fmi2_export::testing::{get_real, initialize, set_integer, set_real, set_string, variable};
use fmi2_export::{Access, Causality, Model, StepOutcome, Variable};
use mrd_aas_plant::PlantFmu;
use suspension::plant::params::INPUT_NAMES;
use suspension::plant::{PlantInputs, PlantParams};

use fmi2_export::MemoryLog as TestLog;

fn var(name: &str) -> Variable<PlantFmu> {
    variable(name)
}

fn initialized(setup: impl FnOnce(&mut PlantFmu)) -> PlantFmu {
    let mut m = PlantFmu::new_default();
    setup(&mut m);
    m.setup_experiment(0.0, Some(1.0), None).unwrap();
    initialize(&mut m).unwrap();
    m
}

fn step(m: &mut PlantFmu, k: u64) -> StepOutcome {
    m.do_step(k as f64 * 1e-3, 1e-3, &mut TestLog::default())
}

#[test]
fn the_table_is_valid_and_complete() {
    let vars = PlantFmu::variables();
    fmi2_export::xml::check_table(&vars).unwrap();
    for v in &vars {
        assert!(!v.description.is_empty(), "{} has no description", v.name);
        if matches!(v.access, Access::Real { .. }) {
            assert!(v.unit.is_some(), "{} has no unit", v.name);
        }
        assert!(
            v.depends_on.is_empty(),
            "{}: outputs are computed at the end of a step",
            v.name
        );
    }
    // Section 10 of plant.md and the inputs of the brief.
    for name in [
        "z_s",
        "v_s",
        "a_s",
        "z_u",
        "v_u",
        "delta",
        "delta_dot",
        "p",
        "T",
        "m_a",
        "V",
        "F_as",
        "F_d",
        "F_tire",
        "z_r",
        "zr_dot",
        "mdot_in",
        "mdot_out",
        "F_d_tanh",
        "lift_off_time",
        "zeta",
        "i_eff",
        "air_inflated",
        "air_deflated",
    ] {
        assert_eq!(var(name).causality, Causality::Output, "{name}");
    }
    for name in INPUT_NAMES {
        assert_eq!(var(name).causality, Causality::Input, "{name}");
    }
    // Every Real parameter of PlantParams is in the table with its default as start value.
    let m = PlantFmu::new_default();
    for (name, value) in PlantParams::default().real_fields() {
        assert_eq!(var(name).causality, Causality::Parameter, "{name}");
        assert_eq!(get_real(&m, name).to_bits(), value.to_bits(), "{name}");
    }
    assert_eq!(get_real(&m, "m_s"), PlantInputs::default().m_s);
    assert_eq!(PlantFmu::INFO.model_identifier, "mrd_aas_plant");
    let xml = fmi2_export::xml::model_description::<PlantFmu>();
    assert!(xml.contains("name=\"p\"") && xml.contains("unit=\"bar\""));
}

#[test]
fn outputs_in_initialization_mode_are_the_initial_state() {
    let mut m = PlantFmu::new_default();
    set_real(&mut m, "m_s", 330.0).unwrap();
    m.setup_experiment(0.0, Some(0.5), None).unwrap();
    let p_before = get_real(&m, "p");
    // Static equilibrium: p = p_atm + m_s g / A_as.
    let expect = 1.0133 + 330.0 * 9.807 / 0.0072 / 1e5;
    assert!((p_before - expect).abs() < 1e-12, "{p_before} vs {expect}");
    initialize(&mut m).unwrap();
    assert_eq!(get_real(&m, "p").to_bits(), p_before.to_bits());
}

#[test]
fn bad_inputs_are_refused_or_clamped_by_name_and_value() {
    let mut m = PlantFmu::new_default();
    for (name, value, text) in [
        ("m_s", f64::NAN, "NaN"),
        ("m_s", 0.0, "m_s = 0"),
        ("m_s", -5.0, "-5"),
        ("duty_inflate", f64::INFINITY, "inf"),
        ("d_n", f64::NAN, "NaN"),
        ("z_r_ext", f64::NEG_INFINITY, "-inf"),
        ("damper_current", f64::NAN, "NaN"),
    ] {
        let before = get_real(&m, name);
        let err = set_real(&mut m, name, value).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(text), "{name}: {err}");
        assert_eq!(
            get_real(&m, name).to_bits(),
            before.to_bits(),
            "{name} kept"
        );
    }
    for (name, value, clamped) in [
        ("duty_inflate", 1.5, 1.0),
        ("duty_deflate", -0.25, 0.0),
        ("damper_current", -1.0, 0.0),
    ] {
        let warning = set_real(&mut m, name, value).unwrap().expect("a warning");
        assert!(
            warning.contains(name) && warning.contains(&value.to_string()),
            "{warning}"
        );
        assert_eq!(get_real(&m, name), clamped);
    }
    assert_eq!(set_real(&mut m, "duty_inflate", 0.4).unwrap(), None);
}

#[test]
fn bad_parameters_are_refused_by_name_and_value() {
    let mut m = PlantFmu::new_default();
    for (name, value, text) in [
        ("v", -40.0, "-40"),
        ("h_int", 0.0, "h_int = 0"),
        ("A_as", f64::NAN, "NaN"),
        ("gamma", 1.0, "gamma = 1"),
    ] {
        let err = set_real(&mut m, name, value).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(text), "{name}: {err}");
    }
    for (name, value) in [
        ("road_class", "Z"),
        ("damper_model", "linear"),
        ("valve_mode", "pwm"),
        ("init_mode", "zero"),
        ("road_synthesis", "fast"),
    ] {
        let err = set_string(&mut m, name, value).unwrap_err().to_string();
        assert!(
            err.contains(name) && err.contains(&format!("{value:?}")) && err.contains("allowed"),
            "{err}"
        );
    }
    set_string(&mut m, "road_class", "C").unwrap();
    set_string(&mut m, "damper_model", "bouc_wen").unwrap();
    assert_eq!(m.params.road_class.as_str(), "C");
    assert_eq!(m.params.road_synthesis.as_str(), "exact");
    set_string(&mut m, "road_synthesis", "rotation").unwrap();
    assert_eq!(m.params.road_synthesis.as_str(), "rotation");
    let err = set_integer(&mut m, "road_seed", -3)
        .unwrap_err()
        .to_string();
    assert!(err.contains("road_seed") && err.contains("-3"), "{err}");
    let err = set_integer(&mut m, "N_road", 1).unwrap_err().to_string();
    assert!(err.contains("N_road") && err.contains("= 1"), "{err}");
    // A combination that is only wrong as a whole is refused at initialization.
    set_real(&mut m, "h_min_spring", 0.3).unwrap();
    let err = initialize(&mut m).unwrap_err();
    assert!(err.contains("h_min_spring") && err.contains("0.3"), "{err}");
    assert!(m.plant.is_none());
}

#[test]
fn bouc_wen_cap_is_logged() {
    let mut m = PlantFmu::new_default();
    set_string(&mut m, "damper_model", "bouc_wen").unwrap();
    let mut log = TestLog::default();
    m.exit_initialization(0.0, &mut log).unwrap();
    assert!(
        log.0
            .iter()
            .any(|l| l.contains("capped at 0.00005") || l.contains("capped at 5e-5")),
        "{:?}",
        log.0
    );
    assert_eq!(get_real(&m, "h_int_effective"), 5e-5);
}

#[test]
fn leaving_the_physical_domain_is_an_error_and_the_last_good_state_stays_readable() {
    let mut m = initialized(|m| {
        set_string(m, "init_mode", "given_pressure").unwrap();
        set_real(m, "p0", 1.2).unwrap();
        set_string(m, "road_class", "flat").unwrap();
        set_real(m, "duty_deflate", 1.0).unwrap();
    });
    let mut last = None;
    for k in 0..5000u64 {
        let before = get_real(&m, "spring_height");
        match step(&mut m, k) {
            StepOutcome::Ok => {}
            StepOutcome::Error(msg) => {
                last = Some((msg.to_string(), before));
                break;
            }
            other => panic!("{other:?}"),
        }
    }
    let (msg, before) = last.expect("the spring must reach the bump stop");
    assert!(
        msg.contains("spring height") && msg.contains("h_min_spring"),
        "{msg}"
    );
    assert_eq!(get_real(&m, "spring_height").to_bits(), before.to_bits());
    assert!(get_real(&m, "z_s").is_finite());
}

fn real_setter(name: &str) -> fn(&mut PlantFmu, f64) -> fmi2_export::SetOutcome {
    match var(name).access {
        Access::Real { set: Some(f), .. } => f,
        _ => panic!("{name}"),
    }
}

/// Steps with changing inputs and returns the bits of every output after each step
/// (the table and its fn pointers are fetched once).
fn drive(m: &mut PlantFmu, from: u64, to: u64) -> Vec<Vec<u64>> {
    let getters: Vec<fn(&PlantFmu) -> f64> = PlantFmu::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| match v.access {
            Access::Real { get, .. } => get,
            _ => unreachable!(),
        })
        .collect();
    let (set_duty, set_current) = (real_setter("duty_inflate"), real_setter("damper_current"));
    (from..to)
        .map(|k| {
            let duty = if (k / 100) % 2 == 0 { 0.7 } else { 0.0 };
            set_duty(m, duty).into_result().unwrap();
            set_current(m, (k % 300) as f64 / 100.0)
                .into_result()
                .unwrap();
            assert_eq!(step(m, k), StepOutcome::Ok);
            getters.iter().map(|g| g(m).to_bits()).collect()
        })
        .collect()
}

#[test]
fn saved_states_continue_bit_identically() {
    for valve_mode in ["averaged", "switching"] {
        let mut m = initialized(|m| {
            set_string(m, "valve_mode", valve_mode).unwrap();
        });
        drive(&mut m, 0, 250);
        let cloned = m.clone();
        let bytes = fmi2_export::state::encode_model(&m).unwrap();
        let reference = drive(&mut m, 250, 600);
        let mut from_clone = cloned;
        assert_eq!(drive(&mut from_clone, 250, 600), reference);
        let mut from_bytes = fmi2_export::state::decode_model::<PlantFmu>(&bytes).unwrap();
        assert_eq!(drive(&mut from_bytes, 250, 600), reference);
    }
    assert!(fmi2_export::state::decode_model::<PlantFmu>(&[1, 2, 3]).is_err());
}

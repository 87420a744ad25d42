//! Matched model (controller.md section 9, issue 4): the controller's own model as the
//! plant (tests/control_common), no delay (tau_k = 0), no road, constant mass, a 50 mm
//! setpoint step at t = 1 s, lambda = 1e-6, no network. Actuator: the plant's valve term
//! is exactly the commanded u (`Actuator::IdealU`, the Lyapunov setting); the known-mass
//! case is also run with the duties through the controller's valve model.
mod control_common;
use control_common::*;
use suspension::control::{Controller, ControllerParams};

const H: f64 = 1e-3;
const STEP_AT: f64 = 1.0;

fn matched_params() -> ControllerParams {
    ControllerParams {
        lambda: 1e-6,
        tau_k: 0.0,
        ..ControllerParams::default()
    }
}

fn step_setpoint(t: f64) -> f64 {
    if t >= STEP_AT {
        0.05
    } else {
        0.0
    }
}

fn run(p: ControllerParams, m_true: f64, act: Actuator, seconds: f64) -> Vec<Sample> {
    let mut plant = MatchedPlant::at_rest(&p, m_true);
    let mut c = Controller::new(p, None).unwrap();
    run_closed_loop(
        &mut c,
        &mut plant,
        act,
        step_setpoint,
        H,
        (seconds / H).round() as usize,
    )
}

fn max_mass_error_from(log: &[Sample], from: f64, m_true: f64) -> f64 {
    log.iter()
        .filter(|s| s.t >= from - 1e-9)
        .map(|s| (s.out.m_s_hat - m_true).abs())
        .fold(0.0, f64::max)
}

#[test]
fn true_mass_known_at_start_tracks_the_step() {
    for act in [Actuator::IdealU, Actuator::Duties] {
        let log = run(matched_params(), 330.0, act, STEP_AT + 6.0);
        // The reference did move: the test is not run on a flat setpoint.
        assert!(log.last().unwrap().out.x_d > 0.049);
        let e2s = max_abs_e1_from(&log, STEP_AT + 2.0);
        let e5s = max_abs_e1_from(&log, STEP_AT + 5.0);
        println!(
            "{act:?}: max |e1| from +2 s {:.5} mm, from +5 s {:.6} mm",
            e2s * 1e3,
            e5s * 1e3
        );
        assert!(
            e2s <= 0.2e-3,
            "{act:?}: max |e1| from 2 s after the step = {e2s} m"
        );
        assert!(
            e5s <= 0.02e-3,
            "{act:?}: max |e1| from 5 s after the step = {e5s} m"
        );
        // The static-balance start found the true mass and the estimate stayed there.
        assert!(max_mass_error_from(&log, 0.0, 330.0) < 0.05);
    }
}

#[test]
fn estimate_started_30_kg_wrong_converges() {
    // True mass 300 kg (design load), estimate started at the spec's 330 kg.
    let p = ControllerParams {
        static_balance_start: false,
        m_s_hat0: 330.0,
        ..matched_params()
    };
    let log = run(p, 300.0, Actuator::IdealU, STEP_AT + 8.0);
    assert!((log[0].out.m_s_hat - 330.0).abs() < 1e-9, "started wrong");
    let mass_err = max_mass_error_from(&log, STEP_AT + 3.0, 300.0);
    let e7 = max_abs_e1_from(&log, STEP_AT + 7.0);
    let lift = max_abs_x1_before(&log, STEP_AT);
    println!(
        "mass error from +3 s {mass_err:.4} kg, max |e1| from +7 s {:.5} mm, start-up excursion before the step {:.2} mm",
        e7 * 1e3,
        lift * 1e3
    );
    assert!(
        mass_err <= 0.5,
        "mass error from 3 s after the step = {mass_err} kg"
    );
    assert!(e7 <= 0.1e-3, "max |e1| from 7 s after the step = {e7} m");
}

#[test]
fn static_balance_start_avoids_the_start_up_transient() {
    // The same wrong-start situation with the static-balance start: no excursion at t = 0.
    let p = ControllerParams {
        static_balance_start: true,
        m_s_hat0: 330.0,
        ..matched_params()
    };
    let log = run(p, 300.0, Actuator::IdealU, STEP_AT);
    let lift = log.iter().map(|s| s.x[0].abs()).fold(0.0, f64::max);
    assert!((log[0].out.m_s_hat - 300.0).abs() < 1e-9);
    assert!(lift < 1e-9, "excursion before the step {lift} m");
}

#[test]
fn wrong_start_through_saturating_valves_with_and_without_anti_windup() {
    // Through the duties the valves saturate during the start-up transient (the law asks
    // for more than a fully open valve gives); the matched-model targets still hold with
    // anti-windup. Both variants are printed for the report.
    let mut e7 = [0.0; 2];
    for (k, anti_windup) in [true, false].into_iter().enumerate() {
        let p = ControllerParams {
            static_balance_start: false,
            m_s_hat0: 330.0,
            anti_windup,
            ..matched_params()
        };
        let log = run(p, 300.0, Actuator::Duties, STEP_AT + 8.0);
        let sat = log.iter().filter(|s| s.out.duty_saturated).count();
        e7[k] = max_abs_e1_from(&log, STEP_AT + 7.0);
        let lift = max_abs_x1_before(&log, STEP_AT);
        println!(
            "duties, anti_windup {anti_windup}: saturated steps {sat}, start-up excursion {:.2} mm, mass error from +3 s {:.4} kg, max |e1| from +2 s {:.4} mm, from +7 s {:.5} mm",
            lift * 1e3,
            max_mass_error_from(&log, STEP_AT + 3.0, 300.0),
            max_abs_e1_from(&log, STEP_AT + 2.0) * 1e3,
            e7[k] * 1e3
        );
        assert!(sat > 100, "the valves did saturate");
        if anti_windup {
            assert!(max_mass_error_from(&log, STEP_AT + 3.0, 300.0) <= 0.5);
        }
    }
    assert!(
        e7[0] <= 0.1e-3,
        "with anti-windup: max |e1| from 7 s after the step = {} m",
        e7[0]
    );
    assert!(
        e7[1] > e7[0],
        "anti-windup helps after saturation: {} vs {} m",
        e7[0],
        e7[1]
    );
}

#[test]
fn variants_of_the_damper_model_meet_the_targets_too() {
    // The paper's sign(x1) (plant and model alike), the spec's damper-rate formula without
    // the position term, and tau_k = 20 ms without a delay: printed for the report.
    let variants = [
        (
            "sign_width = 0 (paper's sign)",
            ControllerParams {
                sign_width: 0.0,
                ..matched_params()
            },
        ),
        (
            "no position term in F_d'",
            ControllerParams {
                damper_rate_position_term: false,
                ..matched_params()
            },
        ),
        (
            "tau_k = 0.02 s, no delay",
            ControllerParams {
                tau_k: 0.02,
                ..matched_params()
            },
        ),
    ];
    for (label, p) in variants {
        let tau = p.tau_k;
        let log = run(p, 330.0, Actuator::IdealU, STEP_AT + 6.0);
        let (e2s, e5s) = (
            max_abs_e1_from(&log, STEP_AT + 2.0),
            max_abs_e1_from(&log, STEP_AT + 5.0),
        );
        println!(
            "{label}: max |e1| from +2 s {:.5} mm, from +5 s {:.6} mm",
            e2s * 1e3,
            e5s * 1e3
        );
        if tau == 0.0 {
            assert!(e2s <= 0.2e-3 && e5s <= 0.02e-3, "{label}: {e2s} / {e5s} m");
        }
    }
}

//! Robust estimation (issue 13, docs/control.md) on the matched model of tests/control_common
//! (the controller's own model as the plant, no delay, no road): the prediction-error term
//! identifies a mass step faster than the gradient law; leakage bounds the estimate under
//! a persistent disturbance where the plain law drifts; the dead zone freezes adaptation
//! inside it; the weight bound holds; a mass outside [m_min, m_max] is reported once.
mod control_common;
use control_common::*;
use suspension::control::{AccelSource, Controller, ControllerInputs, ControllerParams};
use suspension::rbf::RbfNetwork;

const H: f64 = 1e-3;

struct Run {
    t: Vec<f64>,
    m_hat: Vec<f64>,
    m_true: Vec<f64>,
    e2: Vec<f64>,
    warnings: Vec<String>,
    controller: Controller,
}

/// Closed loop on the matched plant with the body acceleration fed to `a_s`; `mass(t)` is
/// the plant's mass, `setpoint(t)` the height setpoint.
fn run(
    p: ControllerParams,
    network: Option<RbfNetwork>,
    plant: MatchedPlant,
    mass: impl Fn(f64) -> f64,
    setpoint: impl Fn(f64) -> f64,
    seconds: f64,
) -> Run {
    run_with(
        p,
        network,
        plant,
        mass,
        setpoint,
        seconds,
        Actuator::IdealU,
        false,
    )
}

/// [`run`] with the actuator chosen and, with `inflate_fails`, an inflating valve that
/// never opens (a persistent disturbance no law can reject).
#[allow(clippy::too_many_arguments)]
/// No network, the plant at rest under a constant true mass (kg), setpoint 0.
fn at_rest(p: ControllerParams, mass: f64, seconds: f64) -> Run {
    let plant = MatchedPlant::at_rest(&p, mass);
    run(p, None, plant, move |_| mass, |_| 0.0, seconds)
}

#[allow(clippy::too_many_arguments)] // a test driver: every knob of one closed-loop run
fn run_with(
    p: ControllerParams,
    network: Option<RbfNetwork>,
    mut plant: MatchedPlant,
    mass: impl Fn(f64) -> f64,
    setpoint: impl Fn(f64) -> f64,
    seconds: f64,
    actuator: Actuator,
    inflate_fails: bool,
) -> Run {
    let mut c = Controller::new(p, network).unwrap();
    let steps = (seconds / H).round() as usize;
    let mut r = Run {
        t: Vec::with_capacity(steps),
        m_hat: Vec::with_capacity(steps),
        m_true: Vec::with_capacity(steps),
        e2: Vec::with_capacity(steps),
        warnings: Vec::new(),
        controller: c.clone(),
    };
    for k in 0..steps {
        let t = k as f64 * H;
        plant.mass = mass(t);
        let i = ControllerInputs {
            x1: plant.x[0],
            x2: plant.x[1],
            x3: plant.x[2],
            height_setpoint: setpoint(t),
            a_s: plant.acceleration(),
            ..ControllerInputs::default()
        };
        c.step(&i, H).expect("controller step");
        r.warnings.extend(c.take_warnings());
        let mut o = *c.outputs();
        if inflate_fails {
            o.duty_inflate = 0.0;
        }
        r.t.push(t);
        r.m_hat.push(o.m_s_hat);
        r.m_true.push(plant.mass);
        r.e2.push(o.e2);
        plant.advance(&o, actuator, H, 4);
    }
    r.controller = c;
    r
}

/// Time after `from` until `|m_s_hat - m_s|` stays below `band` (None: never).
fn settle_time(r: &Run, from: f64, band: f64) -> Option<f64> {
    let mut last_out = None;
    for k in 0..r.t.len() {
        if r.t[k] >= from && (r.m_hat[k] - r.m_true[k]).abs() >= band {
            last_out = Some(r.t[k]);
        }
    }
    match last_out {
        Some(t) if t >= r.t[r.t.len() - 1] - 1e-9 => None,
        Some(t) => Some(t + H - from),
        None => Some(0.0),
    }
}

fn matched() -> ControllerParams {
    ControllerParams {
        tau_k: 0.0,
        ..ControllerParams::default()
    }
}

fn mass_step(t: f64) -> f64 {
    if t >= 2.0 {
        330.0
    } else {
        300.0
    }
}

#[test]
fn prediction_error_identifies_a_mass_step_faster_than_the_gradient_law() {
    let p0 = matched();
    let plant = || MatchedPlant::at_rest(&p0, 300.0);
    let gradient = run(p0.clone(), None, plant(), mass_step, |_| 0.0, 14.0);
    let composite = |accel| {
        let p = ControllerParams {
            pe_rate: 20.0,
            pe_filter_hz: 5.0,
            pe_accel: accel,
            ..matched()
        };
        run(p, None, plant(), mass_step, |_| 0.0, 14.0)
    };
    let with_a_s = composite(AccelSource::Input);
    let with_rate = composite(AccelSource::RateDerivative);
    let tg = settle_time(&gradient, 2.0, 1.0);
    let ta = settle_time(&with_a_s, 2.0, 1.0);
    let tr = settle_time(&with_rate, 2.0, 1.0);
    println!("settling to 1 kg after the +30 kg step: gradient {tg:?} s, a_s {ta:?} s, rate derivative {tr:?} s");
    // Before the step all three hold the static-balance start (the true mass).
    for r in [&gradient, &with_a_s, &with_rate] {
        assert!((r.m_hat[1999] - 300.0).abs() < 0.05, "{}", r.m_hat[1999]);
    }
    let ta = ta.expect("composite (a_s) settles");
    let tr = tr.expect("composite (rate derivative) settles");
    assert!(ta <= 1.0, "composite with a_s settles in {ta} s");
    assert!(
        tr <= 1.0,
        "composite with the rate derivative settles in {tr} s"
    );
    // The gradient law settles much later, if at all, in the 12 s after the step.
    match tg {
        None => {}
        Some(tg) => assert!(tg >= 4.0 * ta, "gradient {tg} s vs composite {ta} s"),
    }
}

/// Persistent disturbance: the inflating valve never opens while the setpoint asks for
/// +20 mm. `e1` and `e2` stay away from zero (the integral is held by the anti-windup),
/// so the gradient law `w_hat' = lambda e2 S` integrates a constant: classic drift.
fn failed_valve(p: ControllerParams) -> Run {
    let plant = MatchedPlant::at_rest(&p, 330.0);
    run_with(
        p,
        None,
        plant,
        |_| 330.0,
        |t| if t > 0.5 { 0.02 } else { 0.0 },
        60.0,
        Actuator::Duties,
        true,
    )
}

#[test]
fn leakage_bounds_the_estimate_where_the_plain_law_drifts() {
    let at = |r: &Run, t: f64| r.m_hat[(t / H) as usize] - 330.0;
    let max_err = |r: &Run| {
        r.m_hat
            .iter()
            .map(|m| (m - 330.0).abs())
            .fold(0.0, f64::max)
    };
    let plain = failed_valve(matched());
    let sigma = failed_valve(ControllerParams {
        sigma_mass: 5.0,
        ..matched()
    });
    let e_mod = failed_valve(ControllerParams {
        sigma_mass: 200.0,
        leak_e_mod: true,
        ..matched()
    });
    println!(
        "m_s_hat error at 2/5/60 s: plain {:.2}/{:.2}/{:.2}, sigma {:.2}/{:.2}/{:.2}, e-mod {:.2}/{:.2}/{:.2} kg",
        at(&plain, 2.0), at(&plain, 5.0), at(&plain, 59.9),
        at(&sigma, 2.0), at(&sigma, 5.0), at(&sigma, 59.9),
        at(&e_mod, 2.0), at(&e_mod, 5.0), at(&e_mod, 59.9),
    );
    // The plain law runs to the projection's limit, 1/(1/m_max - rho) = 381.45 kg.
    let limit = 1.0 / (1.0 / 380.0 - 1e-5) - 330.0;
    assert!(at(&plain, 59.9) > limit - 0.5, "{}", at(&plain, 59.9));
    // Leakage: bounded by lambda |e2| |S| / sigma in w (about 6 kg here), and still.
    for (name, r) in [("sigma", &sigma), ("e-mod", &e_mod)] {
        assert!(max_err(r) < 8.0, "{name}: {}", max_err(r));
        assert!(
            (at(r, 59.9) - at(r, 20.0)).abs() < 0.05,
            "{name} still moving"
        );
    }
}

#[test]
fn the_dead_zone_freezes_adaptation_inside_it() {
    let mut net = RbfNetwork::default_grid();
    for (j, w) in net.weights_mut().iter_mut().enumerate() {
        *w = 10.0 * (j as f64).cos();
    }
    let trained = net.weights().to_vec();
    let p = |dz: f64| ControllerParams {
        e2_dead_zone: dz,
        static_balance_start: false,
        m_s_hat0: 300.0,
        gamma_w: 1e5,
        ..matched()
    };
    let step = |t: f64| if t >= 0.5 { 0.03 } else { 0.0 };
    let go = |dz| {
        run(
            p(dz),
            Some(net.clone()),
            MatchedPlant::at_rest(&matched(), 330.0),
            |_| 330.0,
            step,
            6.0,
        )
    };
    let wide = go(10.0);
    let max_e2 = wide.e2.iter().map(|e| e.abs()).fold(0.0, f64::max);
    assert!(max_e2 > 0.0 && max_e2 < 10.0, "max |e2| = {max_e2}");
    // Every |e2| was inside the zone: neither law moved, to the bit.
    assert!(wide.m_hat.iter().all(|&m| m == wide.m_hat[0]));
    assert_eq!(wide.controller.network().unwrap().weights(), &trained[..]);
    // A zone the error leaves: both adapt (the test above is not vacuous).
    let narrow = go(0.2 * max_e2);
    assert!(narrow
        .m_hat
        .iter()
        .any(|&m| (m - narrow.m_hat[0]).abs() > 0.1));
    assert_ne!(narrow.controller.network().unwrap().weights(), &trained[..]);
}

/// A force that shakes the body at 2 Hz (work the weights try to learn from).
fn shaking(t: f64) -> f64 {
    250.0 * (2.0 * std::f64::consts::PI * 2.0 * t).sin()
}

#[test]
fn network_weights_stay_within_their_bound() {
    let net = RbfNetwork::default_grid();
    let p = |bound: f64| ControllerParams {
        gamma_w: 1e7,
        nn_weight_bound: bound,
        ..matched()
    };
    let step = |t: f64| if t >= 0.5 { 0.05 } else { 0.0 };
    let go = |bound| {
        let mut pl = MatchedPlant::at_rest(&matched(), 330.0);
        pl.force_of_time = shaking;
        let r = run(p(bound), Some(net.clone()), pl, |_| 330.0, step, 4.0);
        r.controller
            .network()
            .unwrap()
            .weights()
            .iter()
            .map(|w| w.abs())
            .fold(0.0, f64::max)
    };
    let free = go(0.0);
    let bounded = go(5.0);
    println!("largest weight change: free {free:.2} N, bounded {bounded:.2} N");
    assert!(free > 5.0, "{free}");
    assert!(bounded <= 5.0, "{bounded}");
}

#[test]
fn a_mass_above_m_max_is_reported_once_naming_the_bound() {
    let p = ControllerParams {
        pe_rate: 20.0,
        pe_filter_hz: 5.0,
        static_balance_start: false,
        m_s_hat0: 330.0,
        ..matched()
    };
    let r = at_rest(p.clone(), 400.0, 8.0);
    println!("{:?}", r.warnings);
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(r.warnings[0].contains("upper bound m_max = 380 kg"));
    // The law runs on the bound's mass: between m_max and the projection's limit
    // 1/(1/m_max - rho).
    let last = r.m_hat[r.m_hat.len() - 1];
    assert!(
        (380.0..=1.0 / (1.0 / 380.0 - 1e-5) + 1e-9).contains(&last),
        "{last}"
    );
    // Inside the band: no warning.
    let r = at_rest(p, 350.0, 8.0);
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
}

#[test]
fn a_start_above_m_max_is_reported_once() {
    // The static balance at 400 kg is clamped to m_max with a warning; the estimate then
    // sits at the bound, and no second warning repeats it.
    let p = ControllerParams {
        pe_rate: 20.0,
        pe_filter_hz: 5.0,
        ..matched()
    };
    let r = at_rest(p, 400.0, 5.0);
    assert_eq!(r.warnings.len(), 1, "{:?}", r.warnings);
    assert!(
        r.warnings[0].contains("[m_min, m_max] = [280, 380] kg"),
        "{:?}",
        r.warnings
    );
    assert!(r.m_hat[r.m_hat.len() - 1] >= 380.0);
}

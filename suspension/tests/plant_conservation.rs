//! Conservation and equilibrium of the plant (plant.md sections 1-3).

use suspension::gas::PA_PER_BAR;
use suspension::plant::{InitMode, Plant, PlantInputs, PlantParams, RoadClass};

fn run(plant: &mut Plant, t_end: f64, h: f64, inputs: &PlantInputs, mut each: impl FnMut(&Plant)) {
    let t0 = plant.time();
    let steps = ((t_end - t0) / h).round() as u64;
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        plant.step(t, h, inputs).expect("step");
        each(plant);
    }
}

#[test]
fn air_mass_is_conserved_with_both_valves_closed() {
    // Class C road at 40 km/h: the spring works hard (volume changes, heat exchange),
    // but no air crosses its boundary.
    let params = PlantParams {
        road_class: RoadClass::C,
        ..PlantParams::default()
    };
    let inputs = PlantInputs::default();
    let mut plant = Plant::new(params, &inputs, 0.0, Some(5.0)).unwrap();
    let m0 = plant.state().m_a;
    let mut worst = 0.0f64;
    let mut travel = 0.0f64;
    run(&mut plant, 5.0, 1e-3, &inputs, |p| {
        worst = worst.max((p.state().m_a - m0).abs() / m0);
        travel = travel.max(p.outputs().delta.abs());
    });
    println!("relative air-mass change over 5 s, valves closed: {worst:e}; max |delta| {travel} m");
    assert!(travel > 1e-3, "the road must move the suspension: {travel}");
    assert!(worst <= 1e-15, "{worst:e}");
}

#[test]
fn air_mass_balance_with_valves_open_and_disturbance() {
    let params = PlantParams::default();
    let inputs = PlantInputs {
        duty_inflate: 0.4,
        duty_deflate: 0.3,
        d_n: 0.018,
        ..PlantInputs::default()
    };
    let mut plant = Plant::new(params, &inputs, 0.0, Some(3.0)).unwrap();
    let m0 = plant.state().m_a;
    let mut worst = 0.0f64;
    run(&mut plant, 3.0, 1e-3, &inputs, |p| {
        let s = p.state();
        let balance = s.m_a - m0 - (s.air_inflated - s.air_deflated + s.air_disturbance);
        worst = worst.max(balance.abs() / m0);
    });
    let s = plant.state();
    println!(
        "mass balance error {worst:e} (relative); inflated {} kg, deflated {} kg, disturbance {} kg",
        s.air_inflated, s.air_deflated, s.air_disturbance
    );
    assert!(s.air_inflated > 1e-3 && s.air_deflated > 5e-4);
    // Round-off of 30 000 substeps of four separately integrated masses.
    assert!(worst < 1e-11, "{worst:e}");
}

fn rest_drift(m_s: f64) -> (f64, f64) {
    let params = PlantParams {
        road_class: RoadClass::Flat,
        init_mode: InitMode::StaticEquilibrium,
        ..PlantParams::default()
    };
    let inputs = PlantInputs {
        m_s,
        ..PlantInputs::default()
    };
    let mut plant = Plant::new(params, &inputs, 0.0, Some(20.0)).unwrap();
    let z0 = plant.outputs().z_s;
    let p0 = plant.outputs().p_bar;
    let mut drift = 0.0f64;
    let mut dp = 0.0f64;
    run(&mut plant, 20.0, 1e-3, &inputs, |p| {
        drift = drift.max((p.outputs().z_s - z0).abs());
        dp = dp.max((p.outputs().p_bar - p0).abs());
    });
    (drift, dp)
}

#[test]
fn rest_in_equilibrium_at_the_initial_mass() {
    // 250.1373 kg: the initial force balance has a round-off residual (a_s ~ -4e-15 m/s2).
    for m_s in [300.0, 345.0, 250.1373] {
        let (drift, dp) = rest_drift(m_s);
        println!(
            "m_s = {m_s} kg: max |z_s - z_s(0)| over 20 s = {drift:e} m, max |dp| = {dp:e} bar"
        );
        assert!(drift < 1e-9, "m_s = {m_s}: drift {drift:e} m");
    }
    // The equilibrium pressure of the spec: about 5.10 bar at 300 kg, 5.51 at 330, 5.92 at 360.
    for (m_s, p_expect) in [(300.0, 5.10), (330.0, 5.51), (360.0, 5.92)] {
        let plant = Plant::new(
            PlantParams::default(),
            &PlantInputs {
                m_s,
                ..PlantInputs::default()
            },
            0.0,
            Some(1.0),
        )
        .unwrap();
        let p = plant.outputs().p_bar;
        assert!((p - p_expect).abs() < 0.006, "{m_s} kg: {p} bar");
    }
}

#[test]
fn given_pressure_lifts_the_body() {
    // p0 = 5.4 bar is above the 5.10 bar equilibrium at 300 kg: the body rises.
    let params = PlantParams {
        road_class: RoadClass::Flat,
        init_mode: InitMode::GivenPressure,
        ..PlantParams::default()
    };
    let inputs = PlantInputs::default();
    let mut plant = Plant::new(params, &inputs, 0.0, None).unwrap();
    assert!((plant.outputs().p_bar - 5.4).abs() < 1e-12);
    let mut peak = 0.0f64;
    run(&mut plant, 1.0, 1e-3, &inputs, |p| {
        peak = peak.max(p.outputs().z_s)
    });
    // Static lift (5.4 - 5.0996) bar * A_as / 27 kN/m is about 8 mm; the first peak overshoots.
    println!("peak lift with p0 = 5.4 bar: {peak} m");
    assert!(peak > 0.008 && peak < 0.03, "{peak}");
}

/// The pressure form of plant.md section 3, written here from the spec:
/// dp/dt = gamma R / V (T_s mdot_in - T mdot_out + T mdot_dist) - gamma p dV/dt / V
///         + (gamma - 1) Qdot / V.
fn dp_dt_pressure_form(
    params: &PlantParams,
    r: &suspension::plant::RateReport,
    temperature: f64,
) -> f64 {
    let g = params.gas.gamma;
    let f = &r.flows;
    g * params.gas.r / r.volume
        * (params.t_supply * f.mdot_in - temperature * f.mdot_out + temperature * f.mdot_dist)
        - g * r.p * r.dvolume / r.volume
        + (g - 1.0) * r.qdot / r.volume
}

#[test]
fn pressure_form_agrees_with_mass_temperature_form_along_a_trajectory() {
    let params = PlantParams {
        road_class: RoadClass::C,
        t_supply: 303.15,
        ..PlantParams::default()
    };
    let inputs = PlantInputs {
        duty_inflate: 0.5,
        duty_deflate: 0.2,
        d_n: 0.018,
        ..PlantInputs::default()
    };
    let mut plant = Plant::new(params.clone(), &inputs, 0.0, Some(2.0)).unwrap();
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    // The disturbance alone adds exactly s_p d_n to dp/dt.
    let mut worst_dist = 0.0f64;
    run(&mut plant, 2.0, 1e-3, &inputs, |p| {
        let s = p.state();
        let r = p.derivatives(p.time(), &inputs);
        // d/dt (m_a R T / V) from the (m_a, T) derivatives.
        let from_states =
            params.gas.r * (r.rates.m_a * s.temperature + s.m_a * r.rates.temperature) / r.volume
                - r.p * r.dvolume / r.volume;
        let pressure_form = dp_dt_pressure_form(&params, &r, s.temperature);
        worst = worst.max((from_states - pressure_form).abs());
        scale = scale.max(pressure_form.abs());
        let g = params.gas.gamma;
        let dist_part = g * params.gas.r / r.volume * s.temperature * r.flows.mdot_dist;
        worst_dist = worst_dist.max((dist_part - 0.018 * PA_PER_BAR).abs());
    });
    println!(
        "pressure form vs (m_a, T) form: max diff {worst:e} Pa/s of max |dp/dt| {scale:e} Pa/s"
    );
    assert!(scale > 1e4, "trajectory must exercise the gas: {scale}");
    assert!(worst < 1e-9 * scale, "{worst:e} vs {scale:e}");
    assert!(worst_dist < 1e-9, "{worst_dist:e}");
}

#[test]
fn pressure_and_temperature_states_integrated_both_ways_agree() {
    // Integrate the pressure form as an independent ODE along the plant's own trajectory
    // (trapezoidal in time on the 0.1 ms grid) and compare it with p from (m_a, T, V).
    let params = PlantParams {
        road_class: RoadClass::B,
        ..PlantParams::default()
    };
    let inputs = PlantInputs {
        duty_inflate: 0.5,
        d_n: 0.018,
        ..PlantInputs::default()
    };
    let h = 1e-4;
    let mut plant = Plant::new(params.clone(), &inputs, 0.0, Some(1.0)).unwrap();
    let mut p_form = plant.outputs().p_bar * PA_PER_BAR;
    let mut rate_prev = dp_dt_pressure_form(
        &params,
        &plant.derivatives(0.0, &inputs),
        plant.state().temperature,
    );
    let mut worst = 0.0f64;
    for k in 0..10_000u64 {
        plant.step(k as f64 * h, h, &inputs).unwrap();
        let rate = dp_dt_pressure_form(
            &params,
            &plant.derivatives(plant.time(), &inputs),
            plant.state().temperature,
        );
        p_form += 0.5 * h * (rate_prev + rate);
        rate_prev = rate;
        worst = worst.max((p_form - plant.outputs().p_bar * PA_PER_BAR).abs());
    }
    println!("integrated pressure form vs m_a R T / V over 1 s: max diff {worst:e} Pa");
    // Trapezoid error with h = 0.1 ms on this trajectory is far below 1 Pa (1e-5 bar).
    assert!(worst < 1.0, "{worst} Pa");
}

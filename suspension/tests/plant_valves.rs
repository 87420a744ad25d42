//! Valves of plant.md section 5: the orifice law, PWM switching, averaged vs switching.

use suspension::gas::Gas;
use suspension::orifice::Orifice;
use suspension::plant::{Plant, PlantInputs, PlantParams, RoadClass, ValveMode};

#[test]
fn orifice_unchoked_flows_against_hand_values() {
    // C_q S_x P_u sqrt(2 gamma / ((gamma - 1) R T)) sqrt(r^(2/gamma) - r^((gamma+1)/gamma)),
    // P_u = 5 bar, T = 293.15 K, evaluated by hand (Python, double precision).
    let gas = Gas::default();
    let o = Orifice::default();
    for (r, hand) in [
        (0.7, 8.801060683819854e-4),
        (0.9, 5.826506997382866e-4),
        (0.99, 1.9394309223599136e-4),
    ] {
        let got = o.mass_flow(&gas, 5e5, 293.15, 5e5 * r);
        assert!(
            (got - hand).abs() < 1e-12 * hand,
            "r = {r}: {got} vs {hand}"
        );
    }
    // Choked from the 16 bar reservoir: 3.0211 g/s.
    let got = o.mass_flow(&gas, 16e5, 293.15, 5e5);
    assert!((got - 3.0211250634369206e-3).abs() < 1e-15, "{got}");
}

#[test]
fn plant_valve_flows_are_the_orifice_law() {
    let inputs = PlantInputs {
        duty_inflate: 1.0,
        duty_deflate: 1.0,
        ..PlantInputs::default()
    };
    let plant = Plant::new(PlantParams::default(), &inputs, 0.0, None).unwrap();
    let o = plant.outputs();
    let gas = Gas::default();
    let orifice = Orifice::default();
    let p = o.p_bar * 1e5;
    assert!((o.mdot_in - orifice.mass_flow(&gas, 16e5, 293.15, p)).abs() < 1e-18);
    assert!((o.mdot_out - orifice.mass_flow(&gas, p, o.temperature, 1.0133e5)).abs() < 1e-18);
    assert!(
        o.mdot_in > 2.9e-3 && o.mdot_out > 0.5e-3,
        "{} {}",
        o.mdot_in,
        o.mdot_out
    );
}

fn switching() -> PlantParams {
    PlantParams {
        valve_mode: ValveMode::Switching,
        road_class: RoadClass::Flat,
        ..PlantParams::default()
    }
}

#[test]
fn substeps_include_every_pwm_edge() {
    let plant = Plant::new(switching(), &PlantInputs::default(), 0.0, None).unwrap();
    let inputs = PlantInputs {
        duty_inflate: 0.3,
        duty_deflate: 0.55,
        ..PlantInputs::default()
    };
    // Edges by hand: k*20 ms, k*20 + 6 ms, k*20 + 11 ms.
    let hand: Vec<f64> = (0..10)
        .flat_map(|k| [0.0, 0.006, 0.011].map(|e| k as f64 * 0.02 + e))
        .collect();
    for comm_h in [1e-3f64, 7e-4, 0.05] {
        let steps = (0.2 / comm_h).round() as u64;
        let mut seen = 0;
        for k in 0..steps {
            let t = k as f64 * comm_h;
            let grid = plant.substep_times(t, comm_h, &inputs).unwrap();
            assert_eq!(grid[0], t);
            assert_eq!(*grid.last().unwrap(), t + comm_h);
            for w in grid.windows(2) {
                assert!(w[1] > w[0] && w[1] - w[0] <= 1e-4 * (1.0 + 1e-9), "{w:?}");
            }
            for e in hand.iter().filter(|e| **e > t && **e < t + comm_h) {
                assert!(
                    grid.iter().any(|g| (g - e).abs() < 1e-12),
                    "edge {e} missing in step at {t} (h {comm_h}): {grid:?}"
                );
                seen += 1;
            }
        }
        assert!(seen > 0);
        println!("comm step {comm_h}: {seen} PWM edges inside steps, all on the substep grid");
    }
}

#[test]
fn switching_inflation_delivers_exactly_duty_times_period_of_choked_flow() {
    // Inflow from the 16 bar reservoir is choked, so its rate does not depend on the
    // spring: each period delivers 0.3 * 20 ms of the open valve's flow, if the solver
    // lands on the edges (stepping over one would miss up to h_int / 6 ms = 1.7 %).
    let inputs = PlantInputs {
        duty_inflate: 0.3,
        ..PlantInputs::default()
    };
    let mut plant = Plant::new(switching(), &inputs, 0.0, None).unwrap();
    let open = Orifice::default().mass_flow(&Gas::default(), 16e5, 293.15, 5e5);
    let h = 7e-4; // not a divisor of the period or of the open time
    for k in 0..1000u64 {
        plant.step(k as f64 * h, h, &inputs).unwrap();
    }
    // 0.7 s = 35 periods.
    let expect = 35.0 * 0.3 * 0.02 * open;
    let got = plant.state().air_inflated;
    println!("switching inflation over 35 periods: {got:e} kg vs duty x period x choked flow {expect:e} kg");
    assert!((got / expect - 1.0).abs() < 1e-9, "{got} vs {expect}");
}

#[test]
fn averaged_and_switching_agree_in_mean_over_many_periods() {
    let run = |valve_mode: ValveMode, inputs: &PlantInputs| {
        let params = PlantParams {
            valve_mode,
            road_class: RoadClass::Flat,
            ..PlantParams::default()
        };
        let mut plant = Plant::new(params, inputs, 0.0, None).unwrap();
        let mut z_mean = 0.0;
        for k in 0..3000u64 {
            plant.step(k as f64 * 1e-3, 1e-3, inputs).unwrap();
            // Mean body height over the last second (50 PWM periods).
            if k >= 2000 {
                z_mean += plant.outputs().z_s / 1000.0;
            }
        }
        (plant.state(), z_mean)
    };
    for inputs in [
        PlantInputs {
            duty_inflate: 0.3,
            ..PlantInputs::default()
        },
        PlantInputs {
            duty_deflate: 0.4,
            ..PlantInputs::default()
        },
    ] {
        let (a, za) = run(ValveMode::Averaged, &inputs);
        let (s, zs) = run(ValveMode::Switching, &inputs);
        let air = |x: &suspension::plant::State| x.air_inflated + x.air_deflated;
        let rel = air(&s) / air(&a) - 1.0;
        println!(
            "duties {}/{}: air moved averaged {:e} kg, switching {:e} kg ({:+.4} %); mean z_s over 1 s {za:.6} vs {zs:.6} m",
            inputs.duty_inflate,
            inputs.duty_deflate,
            air(&a),
            air(&s),
            rel * 100.0
        );
        assert!(air(&a) > 1e-3);
        assert!(rel.abs() < 2e-3, "{rel}");
        assert!((za - zs).abs() < 2e-4, "{za} vs {zs}");
    }
}

//! The optional DOPRI5 integrator (`solver = "dopri5"`, plant.md section 7): it meets its
//! tolerance against a fine RK4 reference, lands on the road knots, keeps its step-size
//! state across a saved and restored state, and refuses tolerances outside their range.

use suspension::plant::{Plant, PlantInputs, PlantParams, RoadClass, Solver, ValveMode};

const H: f64 = 1e-3;

/// A mass stage, the inflation valve for a while, a varying damper current.
fn inputs(k: usize) -> PlantInputs {
    let t = k as f64 * H;
    PlantInputs {
        m_s: if t < 0.3 { 300.0 } else { 330.0 },
        duty_inflate: if (0.1..0.5).contains(&t) { 0.45 } else { 0.0 },
        damper_current: 1.0 + 0.8 * (9.0 * t).sin(),
        ..PlantInputs::default()
    }
}

fn dopri5(road: RoadClass, rtol: f64) -> PlantParams {
    PlantParams {
        road_class: road,
        solver: Solver::Dopri5,
        rtol,
        atol: rtol * 1e-3,
        ..PlantParams::default()
    }
}

/// `z_s` after every step of a run of `steps` steps.
fn run(params: PlantParams, steps: usize) -> (Vec<f64>, Plant) {
    let mut plant = Plant::new(params, &inputs(0), 0.0, Some(steps as f64 * H)).unwrap();
    let mut z = Vec::new();
    for k in 0..steps {
        plant.step(k as f64 * H, H, &inputs(k)).unwrap();
        z.push(plant.outputs().z_s);
    }
    (z, plant)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn error_against_fine_rk4_falls_with_the_tolerance() {
    let reference = run(
        PlantParams {
            road_class: RoadClass::Flat,
            h_int: 1e-4 / 16.0,
            ..PlantParams::default()
        },
        600,
    )
    .0;
    let loose = max_diff(&run(dopri5(RoadClass::Flat, 1e-5), 600).0, &reference);
    let (tight_z, tight) = run(dopri5(RoadClass::Flat, 1e-9), 600);
    let tight_err = max_diff(&tight_z, &reference);
    // The default RK4 is within 1e-11 m of the reference here; rtol 1e-9 must be as good.
    assert!(tight_err < 2e-11, "rtol 1e-9: {tight_err:e} m");
    assert!(loose > 10.0 * tight_err, "{loose:e} vs {tight_err:e}");
    let st = tight.dopri5_state();
    assert!(st.accepted >= 600 && st.h_next > 0.0, "{st:?}");
}

#[test]
fn steps_land_on_every_road_knot() {
    // At 40 km/h a 1 ms step crosses 2.2 knots of 5 mm: with the knots as boundaries there
    // are at least as many accepted steps as knots passed, whatever the tolerance allows.
    let (_, plant) = run(dopri5(RoadClass::B, 1e-4), 300);
    let knots = (plant.outputs().distance / 0.005).floor() as u64;
    let st = plant.dopri5_state();
    assert!(
        st.accepted >= knots,
        "{} steps for {knots} knots",
        st.accepted
    );
    // On the flat road nothing forces them: one step per communication step suffices.
    let (_, flat) = run(dopri5(RoadClass::Flat, 1e-4), 300);
    assert!(
        flat.dopri5_state().accepted < knots,
        "{:?}",
        flat.dopri5_state()
    );
}

#[test]
fn a_restored_state_continues_with_the_same_bits() {
    let params = PlantParams {
        valve_mode: ValveMode::Switching,
        ..dopri5(RoadClass::B, 1e-7)
    };
    let (_, mut a) = run(params, 250);
    let bytes = bincode::serialize(&a).unwrap();
    let mut b: Plant = bincode::deserialize(&bytes).unwrap();
    assert_eq!(a.dopri5_state(), b.dopri5_state());
    for k in 250..400 {
        a.step(k as f64 * H, H, &inputs(k)).unwrap();
        b.step(k as f64 * H, H, &inputs(k)).unwrap();
        assert_eq!(
            a.outputs().z_s.to_bits(),
            b.outputs().z_s.to_bits(),
            "step {k}"
        );
    }
    assert_eq!(a.dopri5_state(), b.dopri5_state());
}

#[test]
fn rk4_ignores_the_tolerances() {
    let base = PlantParams::default();
    let other = PlantParams {
        rtol: 1e-3,
        atol: 1e-5,
        ..PlantParams::default()
    };
    let (a, pa) = run(base, 200);
    let (b, _) = run(other, 200);
    assert_eq!(a, b);
    assert_eq!(pa.dopri5_state().evaluations, 0);
}

#[test]
fn tolerances_out_of_range_and_unknown_solvers_are_refused() {
    for (rtol, atol, name, value) in [
        (0.5, 1e-9, "rtol", "0.5"),
        (1e-12, 1e-9, "rtol", "0.000000000001"),
        (1e-6, 0.0, "atol", "0"),
        (1e-6, f64::NAN, "atol", "NaN"),
    ] {
        let p = PlantParams {
            rtol,
            atol,
            ..dopri5(RoadClass::B, 1e-6)
        };
        let msg = Plant::new(p, &PlantInputs::default(), 0.0, Some(1.0))
            .unwrap_err()
            .to_string();
        assert!(msg.contains(name) && msg.contains(value), "{msg}");
    }
    let msg = Solver::parse("euler").unwrap_err().to_string();
    assert!(
        msg.contains("solver") && msg.contains("euler") && msg.contains("dopri5"),
        "{msg}"
    );
    assert_eq!(Solver::parse("dopri5").unwrap(), Solver::Dopri5);
}

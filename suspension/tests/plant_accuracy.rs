//! The accuracy contract of plant.md section 7.
//!
//! The full 20 s Table 3 runs need about 3 million RK4 substeps at `h_int / 16`; they
//! run under `cargo test --release` and are ignored in debug builds, where a 2 s version
//! of the same scenario (events compressed in time) checks the same bounds.

use suspension::plant::{
    DamperModel, InitMode, Plant, PlantInputs, PlantParams, RoadClass, ValveMode,
};

/// Table 3 scenario with synthetic duties, its event times scaled by `scale`
/// (1.0 = the 20 s scenario): inflate 0.5 during 5-8 s, deflate 0.6 during 13-16 s,
/// `d_n = 0.018 cos(0.01 t)`; with `mass_ramp` the five mass stages of scenarios.md
/// (300/330/360/330/300 kg, 0.5 s ramps at 4, 8, 12, 16 s).
/// The inputs are held on the 1 ms grid (integer milliseconds), so that runs with other
/// communication steps see the same input signals.
fn table3_inputs(t: f64, scale: f64, mass_ramp: bool) -> PlantInputs {
    let ms = (t * 1e3 + 1e-6).floor();
    let t = ms * 1e-3;
    let s = ms * 1e-3 / scale;
    let m_s = if mass_ramp {
        let ramp = |t0: f64| ((s - t0) / 0.5).clamp(0.0, 1.0);
        300.0 + 30.0 * ramp(4.0) + 30.0 * ramp(8.0) - 30.0 * ramp(12.0) - 30.0 * ramp(16.0)
    } else {
        300.0
    };
    PlantInputs {
        m_s,
        duty_inflate: if (5e3..8e3).contains(&(ms / scale).round()) {
            0.5
        } else {
            0.0
        },
        duty_deflate: if (13e3..16e3).contains(&(ms / scale).round()) {
            0.6
        } else {
            0.0
        },
        d_n: 0.018 * (0.01 * t).cos(),
        ..PlantInputs::default()
    }
}

/// Runs the scenario and returns `(z_s, p_bar)` at every 1 ms.
fn run(
    params: &PlantParams,
    stop: f64,
    comm_h: f64,
    scale: f64,
    mass_ramp: bool,
) -> Vec<(f64, f64)> {
    let mut plant = Plant::new(
        params.clone(),
        &table3_inputs(0.0, scale, mass_ramp),
        0.0,
        Some(stop),
    )
    .unwrap();
    let steps = (stop / comm_h).round() as u64;
    let per_ms = (1e-3 / comm_h).round() as u64;
    let mut out = Vec::new();
    for k in 0..steps {
        let t = k as f64 * comm_h;
        plant
            .step(t, comm_h, &table3_inputs(t, scale, mass_ramp))
            .unwrap();
        if (k + 1) % per_ms == 0 {
            out.push((plant.outputs().z_s, plant.outputs().p_bar));
        }
    }
    out
}

fn max_diff(a: &[(f64, f64)], b: &[(f64, f64)]) -> (f64, f64) {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold((0.0, 0.0), |(dz, dp), (x, y)| {
        (
            f64::max(dz, (x.0 - y.0).abs()),
            f64::max(dp, (x.1 - y.1).abs()),
        )
    })
}

fn contract(stop: f64, scale: f64, mass_ramp: bool) -> (f64, f64) {
    let coarse = PlantParams::default();
    let fine = PlantParams {
        h_int: coarse.h_int / 16.0,
        ..coarse.clone()
    };
    let a = run(&coarse, stop, 1e-3, scale, mass_ramp);
    let b = run(&fine, stop, 1e-3, scale, mass_ramp);
    // The run must actually move the body by the valves (about 0.1 m up and down).
    let z_range = a.iter().map(|v| v.0).fold(f64::MIN, f64::max)
        - a.iter().map(|v| v.0).fold(f64::MAX, f64::min);
    assert!(z_range > 0.02, "scenario too quiet: {z_range}");
    max_diff(&a, &b)
}

/// The contract with and without the mass ramp: h_int and h_int/16 within 1 um, 1e-5 bar.
fn assert_contract(stop: f64, scale: f64) {
    for mass_ramp in [false, true] {
        let (dz, dp) = contract(stop, scale, mass_ramp);
        println!("{stop} s Table 3 (mass ramp {mass_ramp}): h_int vs h_int/16: max |dz_s| = {dz:e} m, max |dp| = {dp:e} bar");
        assert!(dz < 1e-6 && dp < 1e-5, "dz {dz:e} m, dp {dp:e} bar");
    }
}

#[test]
fn accuracy_contract_short_scenario() {
    assert_contract(2.0, 0.1);
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "20 s at h_int/16: run with cargo test --release"
)]
fn accuracy_contract_table3_full() {
    assert_contract(20.0, 1.0);
}

#[test]
fn communication_step_does_not_change_the_result() {
    for valve_mode in [ValveMode::Averaged, ValveMode::Switching] {
        let params = PlantParams {
            valve_mode,
            ..PlantParams::default()
        };
        let a = run(&params, 2.0, 1e-3, 0.1, true);
        // 0.5 ms: the same substep grid; 0.25 ms: 3 substeps of 83 us, another grid.
        for comm_h in [5e-4, 2.5e-4] {
            let b = run(&params, 2.0, comm_h, 0.1, true);
            let (dz, dp) = max_diff(&a, &b);
            println!("{valve_mode:?}: comm step 1 ms vs {comm_h} s: max |dz_s| = {dz:e} m, max |dp| = {dp:e} bar");
            assert!(dz < 1e-6 && dp < 1e-5, "dz {dz:e} m, dp {dp:e} bar");
        }
    }
}

/// Smooth problem: tanh damper, flat road, constant inflation, no lift-off. It starts from
/// a state reached after 0.2 s (fine steps) with the body oscillating (p0 = 5.7 bar), and
/// `delta > 0` throughout, so the damper's jump at `delta = 0` is never crossed. The step
/// sizes are large because at 1e-4 s the RK4 error (~1e-15 m) is below the round-off floor
/// of this run (~2e-13 m, from summing the air mass); every `h_int` divides the 4 ms
/// communication step.
#[test]
fn rk4_order_about_four_on_the_smooth_problem() {
    let params = PlantParams {
        damper_model: DamperModel::Tanh,
        road_class: RoadClass::Flat,
        init_mode: InitMode::GivenPressure,
        p0_bar: 5.7,
        h_int: 1e-5,
        ..PlantParams::default()
    };
    let inputs = PlantInputs {
        duty_inflate: 0.3,
        damper_current: 0.5,
        ..PlantInputs::default()
    };
    let comm_h = 4e-3;
    let mut warm = Plant::new(params, &inputs, 0.0, None).unwrap();
    for k in 0..50u64 {
        warm.step(k as f64 * comm_h, comm_h, &inputs).unwrap();
    }
    assert!(warm.outputs().delta > 5e-3, "{}", warm.outputs().delta);
    let run_from = |h_int: f64| -> Vec<f64> {
        let mut p = warm.clone();
        p.set_h_int(h_int).unwrap();
        let mut out = Vec::new();
        let mut min_delta = f64::MAX;
        for k in 50..550u64 {
            p.step(k as f64 * comm_h, comm_h, &inputs).unwrap();
            let o = p.outputs();
            min_delta = min_delta.min(o.delta);
            out.push(o.z_s);
        }
        assert!(min_delta > 0.0, "delta crossed 0: {min_delta}");
        assert_eq!(p.outputs().lift_off_time, 0.0);
        out
    };
    let reference = run_from(2.5e-5);
    let err = |h_int: f64| {
        let r = run_from(h_int);
        r.iter()
            .zip(&reference)
            .fold(0.0f64, |e, (a, b)| e.max((a - b).abs()))
    };
    let (e4, e2, e1) = (err(4e-3), err(2e-3), err(1e-3));
    let (r1, r2) = (e4 / e2, e2 / e1);
    println!(
        "smooth problem, max |z_s - ref| over 2 s: h=4e-3 {e4:e}, 2e-3 {e2:e}, 1e-3 {e1:e}; ratios {r1:.2}, {r2:.2}; observed order {:.3}, {:.3}",
        r1.log2(),
        r2.log2()
    );
    assert!(
        e1 > 1e-12,
        "error must stay above the round-off floor to measure the order: {e1:e}"
    );
    for r in [r1, r2] {
        assert!(r > 12.0 && r < 21.0, "error ratio on halving h_int: {r}");
    }
}

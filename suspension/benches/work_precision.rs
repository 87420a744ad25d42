//! Work-precision figures of the plant's integrators (plant.md section 7): RK4 at several
//! `h_int` and DOPRI5 at several tolerances, each against RK4 at `h_int = 1e-4 / 16`, on
//! a flat road, road class B and class B with switching valves. Cost per 1 ms step as
//! right-hand sides (load-independent), and ns (timed, so load-dependent). Prints figures;
//! asserts nothing about time. Run: `cargo bench -p suspension --bench work_precision`.
//!
//! `WP_CASE=<road>:<solver>:<h_int or rtol>` (e.g. `B:dopri5:1e-6`) runs that one case
//! without the reference, for an instruction count under
//! `valgrind --tool=callgrind --toggle-collect='*work_precision*steps*'` (divide by
//! `STEPS - 1`; `substep_times`, the RK4 count, is included: about 2% of a step).

use std::hint::black_box;
use std::time::Instant;
use suspension::plant::{Plant, PlantInputs, PlantParams, Road, RoadClass, Solver, ValveMode};

const H: f64 = 1e-3;
const STEPS: usize = 3000;

/// Inputs of step `k`: a mass stage, both valves in turn, a varying damper current.
fn inputs(k: usize) -> PlantInputs {
    let t = k as f64 * H;
    PlantInputs {
        m_s: if t < 1.0 { 300.0 } else { 340.0 },
        duty_inflate: if (0.4..1.6).contains(&t) { 0.45 } else { 0.0 },
        duty_deflate: if (1.9..2.6).contains(&t) { 0.35 } else { 0.0 },
        damper_current: 1.0 + 0.8 * (2.0 * std::f64::consts::PI * 1.5 * t).sin(),
        ..PlantInputs::default()
    }
}

struct Run {
    z_s: Vec<f64>,
    p: Vec<f64>,
    rhs_per_step: f64,
    ns_per_step: f64,
    rejected: u64,
}

/// Steps 1.. of the run (the measured part), recording `z_s` and `p`; the RK4 substeps.
#[inline(never)]
fn steps(plant: &mut Plant, z_s: &mut Vec<f64>, p: &mut Vec<f64>) -> u64 {
    let mut rk4_substeps = 0u64;
    for k in 1..STEPS {
        let u = inputs(k);
        if plant.params().solver == Solver::Rk4 {
            rk4_substeps += plant.substep_times(k as f64 * H, H, &u).unwrap().len() as u64 - 1;
        }
        plant.step(k as f64 * H, H, black_box(&u)).unwrap();
        z_s.push(plant.outputs().z_s);
        p.push(plant.outputs().p_bar);
    }
    rk4_substeps
}

fn run_case(params: PlantParams) -> Run {
    // Build the run's road table first (the plant takes it from the process's cache): it
    // is the same for every case and not the integrator's cost.
    let mut road = Road::new(&params);
    road.build_knots(
        (params.speed_mps() * STEPS as f64 * H / params.road_knot_spacing) as usize + 3,
    );
    let mut plant = Plant::new(params, &inputs(0), 0.0, Some(STEPS as f64 * H)).unwrap();
    plant.step(0.0, H, &inputs(0)).unwrap();
    let (mut z_s, mut p) = (vec![plant.outputs().z_s], vec![plant.outputs().p_bar]);
    let start = Instant::now();
    let rk4_substeps = steps(&mut plant, &mut z_s, &mut p);
    let ns = start.elapsed().as_nanos() as f64 / (STEPS - 1) as f64;
    let d = plant.dopri5_state();
    let rhs = match plant.params().solver {
        Solver::Rk4 => 4 * rk4_substeps,
        Solver::Dopri5 => d.evaluations,
    };
    Run {
        z_s,
        p,
        rhs_per_step: rhs as f64 / (STEPS - 1) as f64,
        ns_per_step: ns,
        rejected: d.rejected,
    }
}

fn params(road: &str, solver: &str, value: f64) -> PlantParams {
    let mut p = PlantParams::default();
    match road {
        "flat" => p.road_class = RoadClass::Flat,
        "B" => p.road_class = RoadClass::B,
        "B_switching" => p.valve_mode = ValveMode::Switching,
        _ => panic!("road {road}: flat, B or B_switching"),
    }
    match solver {
        "rk4" => p.h_int = value,
        "dopri5" => {
            p.solver = Solver::Dopri5;
            p.rtol = value;
            p.atol = value * 1e-3;
        }
        _ => panic!("solver {solver}: rk4 or dopri5"),
    }
    p
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn main() {
    if let Ok(case) = std::env::var("WP_CASE") {
        let f: Vec<&str> = case.split(':').collect();
        let r = run_case(params(f[0], f[1], f[2].parse().unwrap()));
        println!("{case}: {:.1} rhs per step", r.rhs_per_step);
        return;
    }
    let rk4_h = [2e-4, 1e-4, 5e-5];
    let tols = [1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10];
    println!("work-precision, {STEPS} steps of {H} s; error = max over steps against RK4 at h_int = 6.25e-6 s");
    println!("dopri5: atol = 1e-3 rtol (states in SI units)");
    println!(
        "{:<12} {:<8} {:>8} {:>12} {:>12} {:>10} {:>10} {:>9}",
        "road", "solver", "h/rtol", "err z_s m", "err p bar", "rhs/step", "ns/step", "rejected"
    );
    for road in ["flat", "B", "B_switching"] {
        let reference = run_case(params(road, "rk4", 1e-4 / 16.0));
        let cases = rk4_h
            .iter()
            .map(|h| ("rk4", *h))
            .chain(tols.iter().map(|t| ("dopri5", *t)));
        for (solver, value) in cases {
            let r = run_case(params(road, solver, value));
            println!(
                "{road:<12} {solver:<8} {value:>8.0e} {:>12.3e} {:>12.3e} {:>10.1} {:>10.0} {:>9}",
                max_diff(&r.z_s, &reference.z_s),
                max_diff(&r.p, &reference.p),
                r.rhs_per_step,
                r.ns_per_step,
                r.rejected
            );
        }
    }
}

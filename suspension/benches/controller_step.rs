//! Controller step timing (issue 4 targets: `adaptive` <= 1 us per step, `hmpc` with N = 5
//! <= 20 us per solve). Plain main, no harness: `cargo bench -p suspension --bench
//! controller_step`. Prints the median over batches of the mean time per step.

mod common;

use common::inputs;
use std::hint::black_box;
use std::time::Instant;
use suspension::control::{
    AccelSource, Controller, ControllerInputs, ControllerParams, FilterScope, Law,
};
use suspension::rbf::RbfNetwork;

const BATCH: usize = 1000;

/// Batches per timing: 200, or `CONTROLLER_BENCH_BATCHES` (fewer under callgrind).
fn batches() -> usize {
    std::env::var("CONTROLLER_BENCH_BATCHES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200)
}

/// `cargo bench --bench controller_step -- WORD` times only the cases whose label has WORD.
fn selected(label: &str) -> bool {
    match std::env::args().skip(1).find(|a| !a.starts_with('-')) {
        Some(word) => label.contains(&word),
        None => true,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    v[v.len() / 2]
}

fn time_steps(label: &str, mut c: Controller) -> f64 {
    if !selected(label) {
        return 0.0;
    }
    // Warm-up.
    for k in 0..BATCH {
        c.step(&inputs(k), 1e-3).unwrap();
    }
    let ins: Vec<ControllerInputs> = (0..BATCH).map(inputs).collect();
    let mut per_step = Vec::with_capacity(batches());
    for _ in 0..batches() {
        let t0 = Instant::now();
        for i in &ins {
            c.step(black_box(i), 1e-3).unwrap();
        }
        per_step.push(t0.elapsed().as_nanos() as f64 / BATCH as f64);
        black_box(c.outputs());
    }
    let min = per_step.iter().cloned().fold(f64::INFINITY, f64::min);
    let m = median(per_step);
    // The minimum batch is shown too: on a shared machine it is the cleaner figure.
    println!("{label}: median {m:.0} ns per step (fastest batch {min:.0} ns)");
    m
}

/// Median over batches of the mean time of one call of `f`.
fn time_fn(label: &str, mut f: impl FnMut(usize) -> f64) {
    if !selected(label) {
        return;
    }
    let mut sink = 0.0;
    let mut per_call = Vec::with_capacity(batches());
    for _ in 0..batches() {
        let t0 = Instant::now();
        for k in 0..BATCH {
            sink += f(k);
        }
        per_call.push(t0.elapsed().as_nanos() as f64 / BATCH as f64);
    }
    black_box(sink);
    let min = per_call.iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "  {label}: median {:.0} ns per call (fastest batch {min:.0} ns)",
        median(per_call)
    );
}

fn main() {
    let grid = RbfNetwork::default_grid();
    time_steps(
        "adaptive (default grid 6x9x4, adaptation on)",
        Controller::new(ControllerParams::default(), Some(grid.clone())).unwrap(),
    );
    time_steps(
        "adaptive (no network)",
        Controller::new(ControllerParams::default(), None).unwrap(),
    );
    // Every robust-estimation addition on (docs/control.md): prediction error with the
    // accelerometer, leakage with e-modification on both laws, the dead zone, the weight
    // bound, the windup limit and the feedback-only measurement filter.
    let all = ControllerParams {
        pe_rate: 20.0,
        pe_filter_hz: 5.0,
        sigma_mass: 0.05,
        sigma_nn: 0.05,
        leak_e_mod: true,
        e2_dead_zone: 1e-3,
        nn_weight_bound: 50.0,
        mass_windup_limit: true,
        meas_filter_hz: 0.7,
        meas_filter_scope: FilterScope::Feedback,
        // Roughness scheduling on (issue 13's tuned preset's blend range).
        sched_r_lo: 0.03,
        sched_r_hi: 0.08,
        ..ControllerParams::default()
    };
    time_steps(
        "adaptive, gains = tuned (issue 13's preset; default grid, adaptation on)",
        Controller::new(
            ControllerParams::preset(suspension::control::GainPreset::Tuned),
            Some(grid.clone()),
        )
        .unwrap(),
    );
    time_steps(
        "adaptive, every robust-estimation addition on (default grid, adaptation on)",
        Controller::new(all.clone(), Some(grid.clone())).unwrap(),
    );
    time_steps(
        "adaptive, every addition on, pe from the rate derivative",
        Controller::new(
            ControllerParams {
                pe_accel: AccelSource::RateDerivative,
                ..all
            },
            Some(grid.clone()),
        )
        .unwrap(),
    );
    // A network whose centres moved off the grid (as after centre training): no factor tables.
    let mut moved = grid.clone();
    let centres: Vec<[f64; 3]> = moved
        .centres()
        .iter()
        .enumerate()
        .map(|(j, c)| [c[0] + 1e-3 * j as f64, c[1], c[2]])
        .collect();
    let widths = moved.widths().to_vec();
    moved.set_centres_and_widths(centres, widths).unwrap();
    time_steps(
        "adaptive (216 neurons off the grid, direct evaluation)",
        Controller::new(ControllerParams::default(), Some(moved)).unwrap(),
    );
    // hmpc: T_mpc equal to the step, so that every step solves.
    let hp = ControllerParams {
        law: Law::Hmpc,
        hmpc_horizon: 5,
        t_mpc: 1e-3,
        ..ControllerParams::default()
    };
    time_steps(
        "hmpc N = 5 (a solve every step)",
        Controller::new(hp.clone(), None).unwrap(),
    );
    let qs = ControllerParams {
        hmpc_model: suspension::control::hmpc::HmpcModel::QuasiStatic,
        ..hp.clone()
    };
    time_steps(
        "hmpc N = 5 quasi_static (a solve every step)",
        Controller::new(qs, None).unwrap(),
    );
    // Parts, for orientation.
    println!("parts:");
    let valves = ControllerParams::default().valve_model();
    time_fn("valve model duties (one orifice evaluation)", |k| {
        valves
            .duties(black_box(0.3), 0.05, 5.4 + 1e-6 * k as f64, 293.15)
            .inflate
    });
    let mut h = vec![0.0; grid.len()];
    time_fn("network evaluate, default grid", |k| {
        grid.evaluate(black_box(&[0.1, -0.2 + 1e-6 * k as f64, 0.0]), &mut h)
            .output
    });
    let c = Controller::new(hp.clone(), None).unwrap();
    let problem = c.hmpc_problem_at(5.4);
    let x_d = [0.05; 5];
    time_fn("hmpc solve N = 5 (363 nodes)", |k| {
        problem
            .solve(black_box(0.04), 1e-6 * k as f64, 5.45, 0, &x_d)
            .cost
    });
    let pi = ControllerParams {
        law: Law::Pi,
        ..ControllerParams::default()
    };
    time_steps("pi", Controller::new(pi, None).unwrap());
}

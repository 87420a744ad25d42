//! Times `Plant::step` at a 1 ms communication step (target: <= 1.5 us median with the
//! defaults). Run with `cargo bench -p suspension --bench plant_step`. The first case
//! builds the class B road table; the later ones find it in the process's table cache.

use std::hint::black_box;
use std::time::Instant;
use suspension::plant::{DamperModel, Plant, PlantInputs, PlantParams, ValveMode};

/// Median and 90th percentile of the per-step time (ns) over batches of 100 steps.
fn time_steps(params: PlantParams, inputs: PlantInputs, label: &str) {
    // `cargo bench --bench plant_step -- WORD` runs only the cases whose label has WORD.
    if let Some(filter) = std::env::args().skip(1).find(|a| !a.starts_with('-')) {
        if !label.contains(&filter) {
            return;
        }
    }
    let h = 1e-3;
    // `PLANT_BENCH_STEPS=n`: fewer steps, for `valgrind --tool=callgrind` (instruction
    // counts per step do not depend on the machine's load).
    let steps: u64 = std::env::var("PLANT_BENCH_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20_000);
    let mut plant = Plant::new(params, &inputs, 0.0, Some(steps as f64 * h)).unwrap();
    let repeats: u64 = std::env::var("PLANT_BENCH_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1);
    let batch = 100;
    let mut per_step = Vec::new();
    let mut total_ns = 0.0;
    let start_state = plant.clone();
    for _ in 0..repeats {
        plant = start_state.clone();
        let mut k = 0u64;
        while k < steps {
            let start = Instant::now();
            for _ in 0..batch {
                plant.step(k as f64 * h, h, black_box(&inputs)).unwrap();
                k += 1;
            }
            let ns = start.elapsed().as_nanos() as f64;
            total_ns += ns;
            per_step.push(ns / batch as f64);
        }
    }
    black_box(plant.outputs());
    per_step.sort_by(f64::total_cmp);
    let median = per_step[per_step.len() / 2];
    let p90 = per_step[per_step.len() * 9 / 10];
    // The mean includes the steps that extend the road table (200 cosines per 5 mm knot,
    // unless another plant of the process built them: the table is shared).
    let mean = total_ns / (repeats * steps) as f64;
    println!(
        "plant_step {label}: median {median:.0} ns per 1 ms step (p90 {p90:.0} ns, mean {mean:.0} ns \
         with the road table's growth), {} substeps per step",
        (h / plant.h_int_effective()).round()
    );
}

fn main() {
    time_steps(
        PlantParams::default(),
        PlantInputs::default(),
        "defaults (class B, 40 km/h, smooth_hysteretic, valves closed)",
    );
    let busy = PlantInputs {
        duty_inflate: 0.5,
        duty_deflate: 0.3,
        damper_current: 1.0,
        d_n: 0.018,
        ..PlantInputs::default()
    };
    time_steps(
        PlantParams::default(),
        busy,
        "defaults, both valves averaged-open",
    );
    time_steps(
        PlantParams {
            valve_mode: ValveMode::Switching,
            ..PlantParams::default()
        },
        busy,
        "switching valves",
    );
    time_steps(
        PlantParams {
            damper_model: DamperModel::BoucWen,
            ..PlantParams::default()
        },
        PlantInputs::default(),
        "bouc_wen (h_int capped at 5e-5 s)",
    );
}

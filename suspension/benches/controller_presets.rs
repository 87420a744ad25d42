//! The controller step with each gain preset, in nanoseconds and in instructions: `gains =
//! "paper"` (Table 2, every addition off) and `gains = "tuned"` (issue 13's preset: the
//! prediction-error term on the accelerometer, the e2 dead zone, the weight bound, the
//! windup limit, the feedback-only measurement filter and the roughness schedule), both
//! with the shipped 216-neuron grid adapting. Targets: issue 13 <= 1 us, issue 15 <= 0.5 us
//! per step with every addition on. Prints figures; asserts nothing about time.
//!
//! In the tuned preset the weights hold while `|e2|` is inside the dead zone (every step
//! of these inputs, and of every shipped scenario), and the step then skips the basis and
//! the weight pass (provably the same bits). `tuned_adapting` is the tuned preset with
//! `e2_dead_zone = 0`: the bounded weight update runs every step, the step's worst case.
//!
//!     cargo bench -p suspension --bench controller_presets
//!
//! The instruction count does not depend on the machine's load: the bench runs itself under
//! `valgrind --tool=callgrind` for two step counts and prints the difference per step (the
//! set-up cancels). Without valgrind that part says so and is skipped.
//! `CONTROLLER_PRESET_STEPS=n PRESET=paper|tuned|tuned_adapting`: only run n steps of one
//! preset (what the callgrind runs do).

mod common;

use common::inputs;
use std::hint::black_box;
use std::process::Command;
use std::time::Instant;
use suspension::control::{Controller, ControllerInputs, ControllerParams, GainPreset};
use suspension::rbf::RbfNetwork;

const BATCH: usize = 1000;
const BATCHES: usize = 200;
/// Step counts of the two callgrind runs.
const CALLGRIND_STEPS: [usize; 2] = [2_000, 12_000];

fn controller(name: &str) -> Controller {
    let mut params = ControllerParams::preset(preset_of(name));
    if name == "tuned_adapting" {
        params.e2_dead_zone = 0.0;
    }
    Controller::new(params, Some(RbfNetwork::default_grid())).expect("the presets are valid")
}

fn run_steps(c: &mut Controller, ins: &[ControllerInputs], from: usize, n: usize) {
    for k in from..from + n {
        c.step(black_box(&ins[k % ins.len()]), 1e-3)
            .expect("a valid step");
    }
    black_box(c.outputs());
}

/// (median, fastest) batch mean in ns per step.
fn time_ns(name: &str) -> (f64, f64) {
    let mut c = controller(name);
    let ins: Vec<ControllerInputs> = (0..BATCH).map(inputs).collect();
    run_steps(&mut c, &ins, 0, BATCH);
    let mut per_step: Vec<f64> = (0..BATCHES)
        .map(|_| {
            let t0 = Instant::now();
            run_steps(&mut c, &ins, 0, BATCH);
            t0.elapsed().as_nanos() as f64 / BATCH as f64
        })
        .collect();
    per_step.sort_by(f64::total_cmp);
    (per_step[per_step.len() / 2], per_step[0])
}

/// Instructions per step under callgrind, or why there is no figure.
fn instructions(preset: &str) -> Result<f64, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut totals = Vec::new();
    for n in CALLGRIND_STEPS {
        let out = std::env::temp_dir().join(format!(
            "controller_presets.{}.{preset}.{n}.callgrind",
            std::process::id()
        ));
        let status = Command::new("valgrind")
            .arg("--tool=callgrind")
            .arg(format!("--callgrind-out-file={}", out.display()))
            .arg(&exe)
            .env("CONTROLLER_PRESET_STEPS", n.to_string())
            .env("PRESET", preset)
            .output()
            .map_err(|e| format!("valgrind not run ({e}): install it (scripts/setup)"))?;
        if !status.status.success() {
            return Err(format!(
                "valgrind failed ({}): {}",
                status.status,
                String::from_utf8_lossy(&status.stderr).trim()
            ));
        }
        let text = std::fs::read_to_string(&out)
            .map_err(|e| format!("cannot read {}: {e}", out.display()))?;
        let _ = std::fs::remove_file(&out);
        let total = text
            .lines()
            .find_map(|l| l.strip_prefix("summary: ").or(l.strip_prefix("totals: ")))
            .and_then(|v| v.split_whitespace().next()?.parse::<f64>().ok())
            .ok_or_else(|| format!("{}: no summary line", out.display()))?;
        totals.push(total);
    }
    Ok((totals[1] - totals[0]) / (CALLGRIND_STEPS[1] - CALLGRIND_STEPS[0]) as f64)
}

fn preset_of(name: &str) -> GainPreset {
    match name {
        "paper" => GainPreset::Paper,
        "tuned" | "tuned_adapting" => GainPreset::Tuned,
        other => panic!("PRESET must be paper, tuned or tuned_adapting, got {other:?}"),
    }
}

fn main() {
    // Child mode: n steps of one preset, for callgrind.
    if let Some(n) = std::env::var("CONTROLLER_PRESET_STEPS")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        let preset = std::env::var("PRESET").unwrap_or_else(|_| "tuned".into());
        let mut c = controller(&preset);
        let ins: Vec<ControllerInputs> = (0..BATCH).map(inputs).collect();
        run_steps(&mut c, &ins, 0, n);
        return;
    }
    println!(
        "controller step, adaptive law, shipped 216-neuron grid adapting, 1 ms \
         ({BATCHES} batches of {BATCH} steps; targets: issue 13 <= 1000 ns, issue 15 <= 500 ns with every addition on)"
    );
    for name in ["paper", "tuned", "tuned_adapting"] {
        let (median, fastest) = time_ns(name);
        let ir = match instructions(name) {
            Ok(ir) => format!("{ir:.0} instructions per step (callgrind)"),
            Err(e) => format!("no instruction count: {e}"),
        };
        let verdict = |limit: f64| if median <= limit { "met" } else { "missed" };
        println!(
            "gains = {name:<14}: median {median:.0} ns per step (fastest batch {fastest:.0} ns), {ir}; \
             <= 1000 ns {}, <= 500 ns {}",
            verdict(1000.0),
            verdict(500.0)
        );
    }
}

//! Fig. 3: the network the controller FMU ships, on the damper bench. The bench data come
//! from `suspension::training::run_bench` (the default damper on the strokes of
//! scenarios.md), the error table and the plot from `harness train` (`train::error_table`,
//! `train::fig3`); nothing is re-implemented here.

use crate::train::{error_table, fig3, BenchData};
use serde_json::{json, Value};
use std::path::Path;
use suspension::plant::DamperModel;
use suspension::rbf::RbfNetwork;
use suspension::training::{
    run_bench, target_failures, BenchConfig, CurrentErrors, NominalModel, StrokeSet,
};

/// Currents of the Fig. 3 plots (held-out strokes): the co-simulations' 0 A and the worst.
pub const FIG3_CURRENTS: [f64; 2] = [0.0, 3.0];

fn rows(errs: &[CurrentErrors]) -> Value {
    Value::Array(
        errs.iter()
            .map(|e| {
                json!({
                    "current_a": e.current, "samples": e.samples,
                    "max_abs_n": e.max_abs, "rms_n": e.rms,
                    "worst_displacement_mm": e.worst.displacement * 1e3,
                    "worst_velocity_m_s": e.worst.velocity,
                })
            })
            .collect(),
    )
}

/// Runs the bench (quick: the held-out strokes only, at 1 kHz), evaluates `net`, draws the
/// Fig. 3 plots into `figure_dir` and returns the figures as JSON.
pub fn run(net: &RbfNetwork, quick: bool, figure_dir: &Path) -> Result<Value, String> {
    // Quick mode (a test of the report) samples at 1 kHz: a fifth of the work.
    let cfg = if quick {
        BenchConfig {
            sample_rate: 1000.0,
            ..BenchConfig::default()
        }
    } else {
        BenchConfig::default()
    };
    let model = DamperModel::SmoothHysteretic;
    let held_out = run_bench(model, StrokeSet::HeldOut, &cfg).map_err(|e| e.to_string())?;
    let training = if quick {
        Vec::new()
    } else {
        run_bench(model, StrokeSet::Training, &cfg).map_err(|e| e.to_string())?
    };
    let bench = BenchData {
        training,
        held_out,
        training_set: StrokeSet::Training,
        more: Vec::new(),
    };
    let nominal = NominalModel::controller_default();
    let table = error_table(&bench, &nominal, &[("tanh", None), ("network", Some(net))]);
    let mut sets = json!({});
    for set in ["training", "held_out"] {
        let tanh = table.get("tanh", set).unwrap_or_default();
        let with = table.get("network", set).unwrap_or_default();
        sets[set] = json!({
            "samples": if set == "training" { bench.training.len() } else { bench.held_out.len() },
            "tanh": rows(tanh),
            "tanh_plus_network": rows(with),
            "target_failures": if tanh.is_empty() { Value::Null } else { json!(target_failures(tanh, with)) },
        });
    }
    let mut figures = Vec::new();
    for current in FIG3_CURRENTS {
        let name = format!("fig3_held_out_{current}A.png");
        fig3(
            &bench.held_out,
            &nominal,
            net,
            current,
            &figure_dir.join(&name),
        )?;
        figures.push(Value::String(name));
    }
    Ok(json!({
        "damper_model": model.as_str(),
        "nominal_sign_width_m": nominal.sign_width,
        "sample_rate_hz": cfg.sample_rate,
        "cycles": cfg.cycles,
        "dropped_cycles": cfg.dropped_cycles,
        "training_strokes_skipped": quick,
        "sets": sets,
        "figures": figures,
    }))
}

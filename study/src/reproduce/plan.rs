//! The runs of the reproduction: the 39 scenario files of `scenarios/` as they are, the
//! additions of controller.md switched off one at a time (or on, for the measurement
//! filter), the delay removed, and three plant-only runs that measure what the reasons in
//! the report rest on (passive deflection on class B, the valves' authority).
//!
//! A variant is its base file plus a list of [`Change`]s applied to the JSON text, so the
//! report can say exactly what differs; the effective scenario is written next to the
//! run's results (`scenario.json`, FMU paths absolute) so `harness run` can repeat it.

use serde_json::{json, Value};

/// What the reproduction changes in a base scenario.
#[derive(Debug, Clone, PartialEq)]
pub enum Change {
    /// `fmus[name == fmu].parameters[name] = value`.
    Param {
        fmu: &'static str,
        name: &'static str,
        value: Value,
    },
    /// Remove the delay of every connection (the controller's `tau_k` is a parameter and
    /// changed separately).
    NoDelay,
}

impl Change {
    fn param(fmu: &'static str, name: &'static str, value: Value) -> Self {
        Change::Param { fmu, name, value }
    }

    /// One line for the report.
    pub fn describe(&self) -> String {
        match self {
            Change::Param { fmu, name, value } => format!("{fmu}.{name} = {value}"),
            Change::NoDelay => "no delay on the connections".to_string(),
        }
    }
}

/// Where a run's scenario comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// `scenarios/<stem>.json`, with changes.
    File {
        stem: &'static str,
        changes: Vec<Change>,
    },
    /// Built here (plant only): see [`plant_only`].
    PlantOnly(PlantOnly),
}

/// The plant-only runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PlantOnly {
    /// Valves shut, 300 kg, road class B at this speed (km/h), no pressure disturbance:
    /// the deflection the road alone causes.
    Passive { speed: f64 },
    /// Flat road, 300 kg, no disturbance; the inflating valve fully open from 1 to 2 s,
    /// the deflating valve fully open from 3 to 6 s: how fast the valves move the body.
    ValveAuthority,
    /// Valves shut, flat road, no disturbance, the mass stages of fig6a: how far the body
    /// sinks and rises by the load changes alone.
    MassStages,
}

/// One run of the reproduction.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Unique; also the folder name.
    pub name: String,
    pub source: Source,
    /// Rough CPU seconds, to start the long runs first.
    pub cost: f64,
}

impl RunSpec {
    pub fn base_stem(&self) -> Option<&'static str> {
        match &self.source {
            Source::File { stem, .. } => Some(stem),
            Source::PlantOnly(_) => None,
        }
    }
    pub fn changes(&self) -> &[Change] {
        match &self.source {
            Source::File { changes, .. } => changes,
            Source::PlantOnly(_) => &[],
        }
    }
    /// The scenario file the report names.
    pub fn file_label(&self) -> String {
        match &self.source {
            Source::File { stem, .. } => format!("scenarios/{stem}.json"),
            Source::PlantOnly(_) => "built by harness reproduce (plan.rs)".to_string(),
        }
    }
    pub fn changes_label(&self) -> String {
        match &self.source {
            Source::File { changes, .. } if changes.is_empty() => "-".to_string(),
            Source::File { changes, .. } => changes
                .iter()
                .map(Change::describe)
                .collect::<Vec<_>>()
                .join("; "),
            Source::PlantOnly(PlantOnly::Passive { speed }) => format!(
                "plant only, valves shut, 300 kg, road B at {speed} km/h, no disturbance"
            ),
            Source::PlantOnly(PlantOnly::ValveAuthority) => {
                "plant only, flat road, 300 kg, inflating valve open 1-2 s, deflating valve open 3-6 s"
                    .to_string()
            }
            Source::PlantOnly(PlantOnly::MassStages) => {
                "plant only, valves shut, flat road, the fig6a mass stages, no disturbance".to_string()
            }
        }
    }
}

/// The variables written to the CSV files (the metrics read their own; recording does
/// not change results).
pub const RECORD_CLOSED_LOOP: &[&str] = &[
    "plant.z_s",
    "plant.delta",
    "plant.delta_dot",
    "plant.a_s",
    "plant.p",
    "plant.F_d",
    "plant.F_d_tanh",
    "plant.m_s",
    "controller.x_d",
    "controller.x_d_dot",
    "controller.e1",
    "controller.height_setpoint",
    "controller.m_s_hat",
    "controller.F_delta_hat",
    "controller.F_damper_model",
    "controller.duty_inflate",
    "controller.duty_deflate",
];
pub const RECORD_PLANT_ONLY: &[&str] = &[
    "plant.z_s",
    "plant.delta",
    "plant.delta_dot",
    "plant.a_s",
    "plant.p",
    "plant.m_s",
];

/// Measurement-filter cut-off of the variant runs (Hz): below the body mode (about
/// 1.45 Hz, plant.md section 9), so it removes most road-induced body motion from x1, x2.
pub const MEAS_FILTER_HZ: f64 = 1.0;

/// The 39 scenario files, in the order the report lists them.
pub fn base_stems() -> Vec<&'static str> {
    const ALL: [&str; 39] = [
        "fig6a_tau1",
        "fig6a_tau1_flat",
        "fig6a_tau1_literal",
        "fig6a_tau1_literal_flat",
        "fig6a_tau2",
        "fig6a_tau2_flat",
        "fig6a_tau2_literal",
        "fig6a_tau2_literal_flat",
        "fig6a_tau3",
        "fig6a_tau3_flat",
        "fig6a_tau3_literal",
        "fig6a_tau3_literal_flat",
        "fig6b_tau1",
        "fig6b_tau1_flat",
        "fig6b_tau1_literal",
        "fig6b_tau1_literal_flat",
        "fig6b_tau2",
        "fig6b_tau2_flat",
        "fig6b_tau2_literal",
        "fig6b_tau2_literal_flat",
        "fig6b_tau3",
        "fig6b_tau3_flat",
        "fig6b_tau3_literal",
        "fig6b_tau3_literal_flat",
        "table3_adaptive",
        "table3_adaptive_flat",
        "table3_adaptive_literal",
        "table3_adaptive_literal_flat",
        "table3_hmpc",
        "table3_hmpc_flat",
        "table3_hmpc_literal",
        "table3_hmpc_literal_flat",
        "table3_pi",
        "table3_pi_flat",
        "table3_pi_literal",
        "table3_pi_literal_flat",
        "drift200_tau3",
        "fig6b_tau3_roadC",
        "mass400_tau3_flat",
    ];
    ALL.to_vec()
}

fn cost_of(stem: &str) -> f64 {
    let road = !stem.ends_with("_flat");
    let mut c = if stem.starts_with("fig6b") && road {
        1.0
    } else if road {
        0.55
    } else {
        0.3
    };
    if stem.contains("hmpc") {
        c += 0.3;
    }
    if stem.starts_with("drift200") {
        // 200 s instead of 20.
        c *= 10.0;
    }
    c
}

fn variant(name: &str, stem: &'static str, changes: Vec<Change>) -> RunSpec {
    RunSpec {
        name: name.to_string(),
        source: Source::File { stem, changes },
        cost: cost_of(stem),
    }
}

/// Every run, base files first.
pub fn runs() -> Vec<RunSpec> {
    let mut out: Vec<RunSpec> = base_stems()
        .into_iter()
        .map(|s| variant(s, s, Vec::new()))
        .collect();
    let c = |name, v| Change::param("controller", name, v);
    // The paper's sign(x1) instead of tanh(x1/2 mm).
    for stem in ["table3_adaptive_flat", "table3_adaptive"] {
        out.push(variant(
            &format!("{stem}__sign0"),
            stem,
            vec![c("sign_width", json!(0.0))],
        ));
    }
    // m_s_hat starts at m_s_hat0 (330 kg) instead of the static balance.
    for stem in ["table3_adaptive_flat", "fig6a_tau3_flat"] {
        out.push(variant(
            &format!("{stem}__no_static_start"),
            stem,
            vec![c("static_balance_start", json!(false))],
        ));
    }
    for stem in ["table3_adaptive_flat", "fig6a_tau3_flat"] {
        out.push(variant(
            &format!("{stem}__no_anti_windup"),
            stem,
            vec![c("anti_windup", json!(false))],
        ));
    }
    for stem in ["table3_adaptive", "fig6a_tau3"] {
        out.push(variant(
            &format!("{stem}__meas_filter"),
            stem,
            vec![c("meas_filter_hz", json!(MEAS_FILTER_HZ))],
        ));
    }
    for stem in ["table3_adaptive_flat", "fig6a_tau3_flat", "fig6a_tau3"] {
        out.push(variant(
            &format!("{stem}__no_network"),
            stem,
            vec![c("network_enabled", json!(false))],
        ));
    }
    // The delay's share: no delay at all, and the delay without its compensator.
    out.push(variant(
        "fig6a_tau3_flat__no_delay",
        "fig6a_tau3_flat",
        vec![Change::NoDelay, c("tau_k", json!(0.0))],
    ));
    out.push(variant(
        "fig6a_tau3_flat__no_compensator",
        "fig6a_tau3_flat",
        vec![c("tau_k", json!(0.0))],
    ));
    out.extend(tuned_runs());
    for speed in [40.0, 100.0] {
        out.push(RunSpec {
            name: format!("passive_road_{speed}"),
            source: Source::PlantOnly(PlantOnly::Passive { speed }),
            cost: if speed > 50.0 { 0.6 } else { 0.3 },
        });
    }
    out.push(RunSpec {
        name: "valve_authority".to_string(),
        source: Source::PlantOnly(PlantOnly::ValveAuthority),
        cost: 0.1,
    });
    out.push(RunSpec {
        name: "mass_stages_passive".to_string(),
        source: Source::PlantOnly(PlantOnly::MassStages),
        cost: 0.1,
    });
    out
}

/// Road seeds held out of every tune (they ran seeds 1, 6 and 7: studies/tune_files.py).
pub const HELD_OUT_SEEDS: [u32; 4] = [2, 3, 4, 5];

/// Issue 13: the tuned preset (`gains = "tuned"`) on the tuning cases, on the held-out
/// cases (other road seeds, fig6b, road C, 400 kg, the 200 s run), the paper preset on the
/// held-out seeds beside it, and the tuned baselines.
fn tuned_runs() -> Vec<RunSpec> {
    let gains = |g: &str| Change::param("controller", "gains", json!(g));
    let seed = |k: u32| Change::param("plant", "road_seed", json!(k));
    let mut out = Vec::new();
    for stem in [
        "fig6a_tau3_flat",
        "fig6a_tau3",
        "table3_adaptive_flat",
        "table3_adaptive",
        "fig6b_tau3_flat",
        "fig6b_tau3",
        "drift200_tau3",
        "fig6b_tau3_roadC",
        "mass400_tau3_flat",
        "table3_hmpc_flat",
        "table3_hmpc",
        "table3_pi_flat",
        "table3_pi",
    ] {
        out.push(variant(
            &format!("{stem}__tuned"),
            stem,
            vec![gains("tuned")],
        ));
    }
    for stem in ["fig6a_tau3", "table3_adaptive", "table3_hmpc"] {
        for k in HELD_OUT_SEEDS {
            out.push(variant(&format!("{stem}__seed{k}"), stem, vec![seed(k)]));
            out.push(variant(
                &format!("{stem}__seed{k}__tuned"),
                stem,
                vec![seed(k), gains("tuned")],
            ));
        }
    }
    out
}

/// The fig6a mass stages (scenarios/generate.py MASS_STAGES).
pub const MASS_STAGES: [[f64; 2]; 9] = [
    [0.0, 300.0],
    [4.0, 300.0],
    [4.5, 330.0],
    [8.0, 330.0],
    [8.5, 360.0],
    [12.0, 360.0],
    [12.5, 330.0],
    [16.0, 330.0],
    [16.5, 300.0],
];

/// Plant-only scenario JSON (the plant FMU path relative to `scenarios/`).
pub fn plant_only(kind: PlantOnly) -> Value {
    let mut mass = json!({"to": "plant.m_s", "value": 300.0});
    let (road, speed, stop, duties, description) = match kind {
        PlantOnly::Passive { speed } => (
            "B",
            speed,
            20.0,
            vec![
                json!({"to": "plant.duty_inflate", "value": 0.0}),
                json!({"to": "plant.duty_deflate", "value": 0.0}),
            ],
            format!(
                "passive: plant alone, valves shut, 300 kg, damper 0 A, road class B at {speed} km/h \
                 (seed 1), no pressure disturbance; deflection and body motion from the road alone"
            ),
        ),
        PlantOnly::ValveAuthority => (
            "flat",
            40.0,
            8.0,
            vec![
                json!({"to": "plant.duty_inflate", "table": [[0, 0], [1, 1], [2, 0]], "interpolation": "step"}),
                json!({"to": "plant.duty_deflate", "table": [[0, 0], [3, 1], [6, 0]], "interpolation": "step"}),
            ],
            "valve authority: plant alone, flat road, 300 kg, no disturbance; inflating valve fully \
             open 1-2 s, deflating valve fully open 3-6 s"
                .to_string(),
        ),
        PlantOnly::MassStages => {
            mass = json!({"to": "plant.m_s", "table": MASS_STAGES});
            (
                "flat",
                40.0,
                20.0,
                vec![
                    json!({"to": "plant.duty_inflate", "value": 0.0}),
                    json!({"to": "plant.duty_deflate", "value": 0.0}),
                ],
                "mass stages, valves shut: plant alone, flat road, the fig6a mass stages \
                 300/330/360/330/300 kg (0.5 s ramps at 4, 8, 12, 16 s), no disturbance"
                    .to_string(),
            )
        }
    };
    let mut signals = vec![
        mass,
        json!({"to": "plant.d_n", "value": 0.0}),
        json!({"to": "plant.z_r_ext", "value": 0.0}),
        json!({"to": "plant.damper_current", "value": 0.0}),
    ];
    signals.extend(duties);
    json!({
        "description": description,
        "fmus": [{
            "name": "plant",
            "path": "../target/fmu/mrd_aas_plant.fmu",
            "parameters": {"road_class": road, "road_seed": 1, "v": speed, "init_mode": "static_equilibrium"}
        }],
        "start_time": 0.0,
        "stop_time": stop,
        "step": 0.001,
        "coupling": {"scheme": "jacobi"},
        "connections": [],
        "signals": signals,
        "metrics": {
            // The reference is the constant 0 input: e1 is the deflection (or body height) itself.
            "tracking": [
                {"name": "delta", "height": "plant.delta", "reference": "plant.z_r_ext"},
                {"name": "z_s", "height": "plant.z_s", "reference": "plant.z_r_ext"}
            ],
            "settle_band": 0.001,
            "windows": [[0.0, stop]],
            "events": [],
            "body_acceleration": "plant.a_s",
            "air_in": "plant.mdot_in",
            "air_out": "plant.mdot_out",
            "lowpass_hz": 0.5
        }
    })
}

/// The effective scenario of `run`: the base file's JSON with the changes, the record
/// list, and (quick mode) a shorter stop time. `base_text` is the base file's content.
pub fn effective_scenario(
    run: &RunSpec,
    base_text: Option<&str>,
    quick_stop: Option<f64>,
) -> Result<Value, String> {
    let (mut s, record) = match &run.source {
        Source::File { stem, changes } => {
            let text = base_text.ok_or_else(|| format!("scenarios/{stem}.json: no text"))?;
            let mut s: Value =
                serde_json::from_str(text).map_err(|e| format!("scenarios/{stem}.json: {e}"))?;
            for ch in changes {
                apply(&mut s, ch).map_err(|e| format!("{}: {e}", run.name))?;
            }
            (s, RECORD_CLOSED_LOOP)
        }
        Source::PlantOnly(kind) => (plant_only(*kind), RECORD_PLANT_ONLY),
    };
    s["record"] = json!(record);
    if let Some(t) = quick_stop {
        let stop = s["stop_time"].as_f64().unwrap_or(t);
        s["stop_time"] = json!(t.min(stop));
    }
    Ok(s)
}

fn apply(s: &mut Value, ch: &Change) -> Result<(), String> {
    match ch {
        Change::Param { fmu, name, value } => {
            let fmus = s["fmus"]
                .as_array_mut()
                .ok_or("the scenario has no fmus array")?;
            let f = fmus
                .iter_mut()
                .find(|f| f["name"] == *fmu)
                .ok_or_else(|| format!("no FMU named {fmu}"))?;
            if !f["parameters"].is_object() {
                f["parameters"] = json!({});
            }
            f["parameters"][*name] = value.clone();
        }
        Change::NoDelay => {
            if let Some(conns) = s["connections"].as_array_mut() {
                for c in conns {
                    if let Some(o) = c.as_object_mut() {
                        o.remove("delay");
                    }
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_names_are_unique_and_cover_the_39_files() {
        let r = runs();
        let mut names: Vec<&str> = r.iter().map(|x| x.name.as_str()).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n);
        for s in base_stems() {
            assert!(
                r.iter().any(|x| x.name == s && x.changes().is_empty()),
                "{s}"
            );
        }
    }

    #[test]
    fn changes_are_applied_to_the_json() {
        let base = r#"{"fmus": [{"name": "plant", "path": "p.fmu"}, {"name": "controller", "path": "c.fmu", "parameters": {"tau_k": 0.03}}],
            "stop_time": 20.0, "step": 0.001, "coupling": {"scheme": "jacobi"},
            "connections": [{"from": "controller.u", "to": "plant.u", "delay": "tau3"}]}"#;
        let run = variant(
            "x",
            "fig6a_tau3_flat",
            vec![
                Change::NoDelay,
                Change::param("controller", "tau_k", json!(0.0)),
                Change::param("plant", "road_class", json!("flat")),
            ],
        );
        let s = effective_scenario(&run, Some(base), Some(2.0)).unwrap();
        assert_eq!(s["fmus"][1]["parameters"]["tau_k"], json!(0.0));
        assert_eq!(s["fmus"][0]["parameters"]["road_class"], json!("flat"));
        assert!(s["connections"][0].get("delay").is_none());
        assert_eq!(s["stop_time"], json!(2.0));
        assert_eq!(s["record"][0], json!("plant.z_s"));
    }
}

//! The scenario files of `scenarios/`: they parse, they say what scenarios.md section 2
//! asks, every name in them exists in the packaged FMUs, and a short closed-loop run is
//! complete and bit-identical on rerun. The FMUs come from `cargo run -p harness -- package`.

mod support;

use cosim::run::Options;
use cosim::LoadedScenario;
use std::path::PathBuf;
use study::run::run_loaded;
use support::require_fmus;

fn scenario_dir() -> PathBuf {
    study::package::workspace_root().join("scenarios")
}

fn all() -> Vec<LoadedScenario> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenario_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    files.sort();
    files
        .iter()
        .map(|p| LoadedScenario::read(p).unwrap_or_else(|e| panic!("{e}")))
        .collect()
}

/// Issue 13's added cases (not in scenarios.md section 2).
const ADDED: [&str; 3] = ["drift200_tau3", "fig6b_tau3_roadC", "mass400_tau3_flat"];

fn stem(s: &LoadedScenario) -> String {
    s.file.file_stem().unwrap().to_string_lossy().into_owned()
}

#[test]
fn every_run_of_section_2_has_its_four_variants() {
    let names: Vec<String> = all().iter().map(stem).collect();
    let mut expected = Vec::new();
    for run in [
        "fig6a_tau1",
        "fig6a_tau2",
        "fig6a_tau3",
        "fig6b_tau1",
        "fig6b_tau2",
        "fig6b_tau3",
    ]
    .into_iter()
    .chain(["table3_adaptive", "table3_hmpc", "table3_pi"])
    {
        for v in ["", "_flat", "_literal", "_literal_flat"] {
            expected.push(format!("{run}{v}"));
        }
    }
    expected.extend(ADDED.iter().map(|s| s.to_string()));
    for e in &expected {
        assert!(names.contains(e), "scenarios/{e}.json is missing");
    }
    assert_eq!(names.len(), expected.len(), "unexpected files: {names:?}");
}

#[test]
fn scenario_contents_match_scenarios_md() {
    for s in all() {
        let name = stem(&s);
        if ADDED.contains(&name.as_str()) {
            continue;
        }
        let sc = &s.scenario;
        assert_eq!(
            (sc.start_time, sc.stop_time, sc.step),
            (0.0, 20.0, 0.001),
            "{name}"
        );
        let plant = &sc.fmus[0];
        let ctrl = &sc.fmus[1];
        assert_eq!(plant.path, "../target/fmu/mrd_aas_plant.fmu");
        assert_eq!(ctrl.path, "../target/fmu/mrd_aas_controller.fmu");
        let road = plant.parameters["road_class"].as_str().unwrap();
        assert_eq!(
            road,
            if name.ends_with("_flat") { "flat" } else { "B" },
            "{name}"
        );
        let speed = plant.parameters["v"].as_f64().unwrap();
        assert_eq!(
            speed,
            if name.starts_with("fig6b") {
                100.0
            } else {
                40.0
            },
            "{name}"
        );
        // Sensor connections: deflection (ride height) or the paper's z_s, v_s.
        let x1 = sc
            .connections
            .iter()
            .find(|c| c.to == "controller.x1")
            .unwrap();
        let x2 = sc
            .connections
            .iter()
            .find(|c| c.to == "controller.x2")
            .unwrap();
        if name.contains("_literal") {
            assert_eq!(
                (x1.from.as_str(), x2.from.as_str()),
                ("plant.z_s", "plant.v_s"),
                "{name}"
            );
        } else {
            assert_eq!(
                (x1.from.as_str(), x2.from.as_str()),
                ("plant.delta", "plant.delta_dot"),
                "{name}"
            );
        }
        // The delay sits on every controller-to-plant connection and tau_k matches it.
        let tau_k = ctrl.parameters["tau_k"].as_f64().unwrap();
        let expected = ["tau1", "tau2", "tau3"]
            .into_iter()
            .find(|t| name.contains(t));
        for out in ["duty_inflate", "duty_deflate", "damper_current"] {
            let c = sc
                .connections
                .iter()
                .find(|c| c.from == format!("controller.{out}") && c.to == format!("plant.{out}"))
                .unwrap_or_else(|| panic!("{name}: controller.{out} -> plant.{out} missing"));
            assert_eq!(
                c.delay.as_ref().and_then(|d| match d {
                    cosim::Delay::Expr(e) => Some(e.as_str()),
                    _ => None,
                }),
                expected,
                "{name} {out}"
            );
        }
        let want_tau_k = match expected {
            Some("tau1") => 0.01,
            Some("tau2") => 0.02,
            Some("tau3") => 0.03,
            _ => 0.0,
        };
        assert_eq!(tau_k, want_tau_k, "{name}");
        // Table 3: constant 300 kg and the setpoint steps at 5 s and 13 s.
        let sp = sc
            .signals
            .iter()
            .find(|g| g.to == "controller.height_setpoint")
            .unwrap();
        let m = sc.signals.iter().find(|g| g.to == "plant.m_s").unwrap();
        if name.starts_with("table3") {
            assert_eq!(m.value, Some(300.0), "{name}");
            assert_eq!(
                sp.table.as_deref(),
                Some(&[[0.0, 0.0], [5.0, 0.05], [13.0, 0.0]][..]),
                "{name}"
            );
            assert_eq!(sp.interpolation.as_deref(), Some("step"));
            let law = ctrl.parameters["law"].as_str().unwrap();
            assert!(name.contains(law), "{name}: law {law}");
        } else {
            assert_eq!(sp.value, Some(0.05), "{name}");
            let t = m.table.as_ref().unwrap();
            // 300 until 4 s, ramps of 0.5 s to 330, 360, 330, 300 at 4, 8, 12, 16 s.
            assert_eq!(t.first(), Some(&[0.0, 300.0]));
            assert_eq!(t.last(), Some(&[16.5, 300.0]));
            assert!(
                t.contains(&[8.5, 360.0]) && t.contains(&[12.0, 360.0]),
                "{name}"
            );
        }
        let d = sc.signals.iter().find(|g| g.to == "plant.d_n").unwrap();
        assert_eq!(d.expr.as_deref(), Some("0.018*math::cos(0.01*t)"));
    }
}

#[test]
fn added_cases_are_what_issue_13_asks() {
    let all = all();
    let get = |n: &str| {
        let s = all.iter().find(|s| stem(s) == n).unwrap();
        let plant = &s.scenario.fmus[0].parameters;
        let mass = s
            .scenario
            .signals
            .iter()
            .find(|g| g.to == "plant.m_s")
            .unwrap();
        (
            s.scenario.stop_time,
            plant["road_class"].as_str().unwrap().to_string(),
            plant["v"].as_f64().unwrap(),
            mass.value,
        )
    };
    assert_eq!(get("drift200_tau3"), (200.0, "B".into(), 40.0, Some(300.0)));
    let (stop, road, v, _) = get("fig6b_tau3_roadC");
    assert_eq!((stop, road.as_str(), v), (20.0, "C", 100.0));
    // Above m_max = 380 kg, the controller's default bound.
    assert_eq!(
        get("mass400_tau3_flat"),
        (20.0, "flat".into(), 40.0, Some(400.0))
    );
}

#[test]
fn every_name_exists_in_the_packaged_fmus() {
    require_fmus();
    for s in all() {
        let slaves = cosim::run::load_fmus(&s).unwrap_or_else(|e| panic!("{e}"));
        if let Err(e) = s.simulation(slaves) {
            panic!("{e}");
        }
    }
}

#[test]
fn short_closed_loop_runs_are_complete_and_bit_identical() {
    require_fmus();
    for name in ["fig6a_tau3", "table3_hmpc_literal_flat"] {
        let run = |tag: &str| {
            let mut s = LoadedScenario::read(&scenario_dir().join(format!("{name}.json"))).unwrap();
            s.scenario.stop_time = 0.3;
            let dir = std::env::temp_dir().join(format!(
                "harness-run-scn-{}-{name}-{tag}",
                std::process::id()
            ));
            let _ = std::fs::remove_dir_all(&dir);
            let o = run_loaded(
                &s,
                cosim::run::load_fmus(&s).unwrap(),
                &Options::quiet(&dir),
            )
            .unwrap();
            assert!(o.complete, "{name}: {:?}", o.failure);
            assert_eq!(o.steps_done, 300);
            ["plant.csv", "controller.csv", "summary.json"]
                .map(|f| std::fs::read(dir.join(f)).unwrap())
        };
        assert_eq!(run("a"), run("b"), "{name}");
    }
}

//! Export then import, without running: delay grouping and the order, the warnings where
//! a package cannot equal its scenario, typed parameter values back as the scenario's,
//! inline parameter values with a prefix.

use cosim::scenario::{FmuSpec, Scenario};
use cosim::{LoadedScenario, Scheme};
use serde_json::json;
use ssp::{ExportOptions, SspPackage};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

fn fmu(id: &str) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../target/fmu/{id}.fmu"));
    assert!(
        p.is_file(),
        "{} is missing: run scripts/package first",
        p.display()
    );
    p
}

/// The FMU of `scenario` named `name`.
fn fmu_named<'a>(scenario: &'a Scenario, name: &str) -> &'a FmuSpec {
    scenario.fmus.iter().find(|f| f.name == name).unwrap()
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ssp-roundtrip-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Plant and controller with every connection delayed by `delay`, in `coupling`.
fn scenario(d: &Path, delay: serde_json::Value, coupling: serde_json::Value) -> LoadedScenario {
    let pairs = [
        ("plant.delta", "controller.x1"),
        ("plant.delta_dot", "controller.x2"),
        ("plant.p", "controller.x3"),
        ("plant.a_s", "controller.a_s"),
        ("controller.duty_inflate", "plant.duty_inflate"),
        ("controller.duty_deflate", "plant.duty_deflate"),
        ("controller.damper_current", "plant.damper_current"),
    ];
    let s = json!({
        "fmus": [
            {"name": "plant", "path": fmu("mrd_aas_plant"), "parameters": {"v": 50, "road_seed": 7, "road_class": "flat"}},
            {"name": "controller", "path": fmu("mrd_aas_controller"), "parameters": {"tau_k": 0.02}}
        ],
        "stop_time": 1.0, "step": 0.001, "coupling": coupling,
        "connections": pairs.iter().map(|(a, b)| json!({"from": a, "to": b, "delay": delay})).collect::<Vec<_>>(),
        "signals": [{"to": "plant.m_s", "value": 310.0}, {"to": "controller.height_setpoint", "table": [[0, 0], [0.5, 0.05]], "interpolation": "step"}]
    });
    let path = d.join("s.json");
    std::fs::write(&path, s.to_string()).unwrap();
    LoadedScenario::read(&path).unwrap()
}

fn opts() -> ExportOptions {
    ExportOptions {
        delay_fmu: fmu("mrd_aas_delay"),
        signal_fmu: fmu("mrd_aas_signal"),
    }
}

#[test]
fn seven_delayed_connections_take_two_delay_fmus_and_warn_against_the_order() {
    let d = dir("groups");
    let sc = scenario(
        &d,
        json!({"steps": 30}),
        json!({"scheme": "gauss-seidel", "order": ["controller", "plant"]}),
    );
    let out = d.join("p.ssp");
    let r = ssp::export(&sc, &opts(), &out).unwrap();
    assert_eq!(r.delay_components, ["delay", "delay2"]);
    assert_eq!(r.signal_components, ["signals"]);
    // plant -> controller against the order [controller, plant]: four warnings.
    assert_eq!(r.warnings.len(), 4, "{:#?}", r.warnings);
    assert!(r
        .warnings
        .iter()
        .all(|w| w.contains("-> controller.") && w.contains("one step later")));
    let back = SspPackage::open(&out).unwrap().scenario().unwrap();
    let s = &back.scenario;
    assert_eq!(s.coupling.scheme, Scheme::GaussSeidel);
    // Each delay FMU right after its last sender (delay: the plant's four outputs;
    // delay2: the controller's three commands); the signals last.
    assert_eq!(
        s.coupling.order.as_deref().unwrap(),
        ["controller", "delay2", "plant", "delay", "signals"]
    );
    assert_eq!(s.connections.len(), 7 * 2 + 2);
    let delay = fmu_named(s, "delay");
    // 30 steps of 1 ms, written as seconds: the delay FMU reads it as exactly 30 steps.
    assert_eq!(delay.parameters["tau_expr"], json!("0.03"));
    assert_eq!(delay.parameters["max_delay"], json!(0.03));
    let plant = fmu_named(s, "plant");
    // Typed by the FMU: v is Real (50 -> 50.0), road_seed Integer.
    assert_eq!(plant.parameters["v"].as_f64(), Some(50.0));
    assert!(plant.parameters["v"].is_f64());
    assert_eq!(plant.parameters["road_seed"], json!(7));
    let signals = fmu_named(s, "signals");
    assert_eq!(signals.parameters["signal1"], json!("310.0"));
    assert_eq!(
        signals.parameters["signal2"],
        json!("step: 0.0 0.0; 0.5 0.05")
    );
    assert_eq!(s.record.as_deref().unwrap(), ["plant.*", "controller.*"]);
}

#[test]
fn a_jacobi_scenario_with_delays_warns_and_a_causal_bound_is_kept() {
    let d = dir("jacobi");
    let delay = json!({"expr": "tau1", "max_delay": 0.05, "mode": "causal"});
    let sc = scenario(&d, delay, json!({"scheme": "jacobi"}));
    let out = d.join("p.ssp");
    let r = ssp::export(&sc, &opts(), &out).unwrap();
    assert_eq!(r.warnings.len(), 7);
    assert!(r.warnings[0].contains("Jacobi"), "{}", r.warnings[0]);
    let back = SspPackage::open(&out).unwrap().scenario().unwrap();
    let delay = fmu_named(&back.scenario, "delay");
    assert_eq!(delay.parameters["tau_expr"], json!("tau1"));
    assert_eq!(delay.parameters["max_delay"], json!(0.05));
    assert_eq!(delay.parameters["mode"], json!("causal"));
    assert_eq!(back.scenario.coupling.scheme, Scheme::Jacobi);
}

#[test]
fn inline_parameter_values_with_a_prefix_override_the_ssv_file() {
    let d = dir("inline");
    let sc = scenario(
        &d,
        json!(0.02),
        json!({"scheme": "gauss-seidel", "order": ["controller", "plant"]}),
    );
    let out = d.join("p.ssp");
    ssp::export(&sc, &opts(), &out).unwrap();
    let edited = d.join("inline.ssp");
    let mut zin = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
    let mut zout = zip::ZipWriter::new(std::fs::File::create(&edited).unwrap());
    for i in 0..zin.len() {
        let mut e = zin.by_index(i).unwrap();
        let name = e.name().to_string();
        let mut b = Vec::new();
        e.read_to_end(&mut b).unwrap();
        if name == "SystemStructure.ssd" {
            let s = String::from_utf8(b).unwrap();
            let from = "<ssd:ParameterBinding source=\"resources/plant.ssv\"/>";
            assert!(s.contains(from));
            let inline = format!(
                "{from}<ssd:ParameterBinding prefix=\"plant.\"><ssd:ParameterValues><ssv:ParameterSet version=\"1.0\" name=\"x\"><ssv:Parameters>\
                 <ssv:Parameter name=\"plant.v\"><ssv:Real value=\"61.5\"/></ssv:Parameter>\
                 <ssv:Parameter name=\"plant.m_s\"><ssv:Real value=\"320\"/></ssv:Parameter>\
                 </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>"
            );
            b = s.replacen(from, &inline, 1).into_bytes();
        }
        zout.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zout.write_all(&b).unwrap();
    }
    zout.finish().unwrap();
    let back = SspPackage::open(&edited).unwrap().scenario().unwrap();
    let plant = fmu_named(&back.scenario, "plant");
    assert_eq!(plant.parameters["v"], json!(61.5));
    assert_eq!(
        plant.parameters["road_seed"],
        json!(7),
        "the file's other values stay"
    );
    // An input's value is a start value, as in a scenario's "start".
    assert_eq!(plant.start["m_s"], json!(320.0));
    assert!(!plant.parameters.contains_key("m_s"));
}

#[test]
fn the_unpacked_folder_is_removed_with_the_package() {
    let d = dir("cleanup");
    let sc = scenario(&d, json!(0.02), json!({"scheme": "jacobi"}));
    let out = d.join("p.ssp");
    ssp::export(&sc, &opts(), &out).unwrap();
    let pkg = SspPackage::open(&out).unwrap();
    let sc = pkg.scenario().unwrap();
    let fmu_path = PathBuf::from(&sc.scenario.fmus[0].path);
    assert!(fmu_path.is_file());
    drop(pkg);
    assert!(!fmu_path.exists());
}

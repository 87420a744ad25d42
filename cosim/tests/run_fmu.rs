//! The master on a real FMI 2.0 FMU: the test oscillator (`tests/oscillator`), loaded
//! through the `fmi` crate. The FMU is built by `cargo run -p harness -- package`; these
//! tests fail with that instruction when it is missing.

use cosim::run::{run_loaded, Options};
use cosim::slave::{Causality, VarType};
use cosim::{Fmi2Slave, LoadedScenario, Slave};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiInstance;
use std::path::{Path, PathBuf};

fn oscillator_fmu() -> PathBuf {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../target/fmu")
        .join("oscillator.fmu");
    assert!(
        p.is_file(),
        "{} is missing: build the FMUs first with `cargo run -p harness -- package`",
        p.display()
    );
    p
}

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harness-run-fmu-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A scenario file next to the FMU so its relative `path` is used as users write it.
fn scenario(text: &str) -> LoadedScenario {
    let fmu = oscillator_fmu();
    let file = fmu.parent().unwrap().join("test-scenario.json");
    LoadedScenario::parse(text, &file).unwrap()
}

fn load_all(sc: &LoadedScenario) -> Vec<Box<dyn Slave>> {
    cosim::run::load_fmus(sc).unwrap()
}

fn column(dir: &Path, file: &str, name: &str) -> Vec<(f64, f64)> {
    let mut r = csv::Reader::from_path(dir.join(file)).unwrap();
    let h = r.headers().unwrap().clone();
    let i = h
        .iter()
        .position(|x| x == name)
        .unwrap_or_else(|| panic!("{name} not in {h:?}"));
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            (rec[0].parse().unwrap(), rec[i].parse().unwrap())
        })
        .collect()
}

/// Exact x(t) of m x'' + c x' + k x = F from (x0, v0) with F constant.
fn exact(m: f64, k: f64, c: f64, x0: f64, v0: f64, f: f64, t: f64) -> (f64, f64) {
    let w0 = (k / m).sqrt();
    let s = c / (2.0 * m);
    let wd = (w0 * w0 - s * s).sqrt();
    let xe = f / k;
    let y0 = x0 - xe;
    let e = (-s * t).exp();
    let (sn, cs) = (wd * t).sin_cos();
    let y = e * (y0 * cs + (v0 + s * y0) / wd * sn);
    let v = e * (v0 * cs - (w0 * w0 * y0 + s * v0) / wd * sn);
    (xe + y, v)
}

#[test]
fn loads_the_model_description() {
    let s = Fmi2Slave::load(&oscillator_fmu(), "osc").unwrap();
    assert_eq!(s.model_name(), "oscillator");
    let f = s.variable("F").unwrap();
    assert_eq!((f.causality, f.var_type), (Causality::Input, VarType::Real));
    let steps = s.variable("steps").unwrap();
    assert_eq!(
        (steps.causality, steps.var_type),
        (Causality::Output, VarType::Integer)
    );
    assert_eq!(s.variable("label").unwrap().var_type, VarType::String);
    assert!(s.unpacked_dir().join("modelDescription.xml").is_file());
}

#[test]
fn free_oscillation_matches_the_exact_solution_at_every_row() {
    let sc = scenario(
        r#"{
  "fmus": [{"name": "osc", "path": "oscillator.fmu", "parameters": {"x0": 0.2, "v0": -0.5, "c": 0.8}}],
  "stop_time": 2.0, "step": 0.001,
  "coupling": {"scheme": "jacobi"},
  "signals": [{"to": "osc.F", "table": [[0, 0], [0.5, 2.0]], "interpolation": "step"}],
  "record": ["osc.x", "osc.v", "osc.F", "osc.steps"]
}"#,
    );
    let dir = out_dir("exact");
    let o = run_loaded(&sc, load_all(&sc), &Options::quiet(&dir)).unwrap();
    assert!(o.complete, "{:?}", o.failure);
    let k_spring = (2.0 * std::f64::consts::PI).powi(2);
    let x = column(&dir, "osc.csv", "x");
    assert_eq!(x.len(), 2001);
    // F = 0 until 0.5 s, then 2 N from the step starting at 0.5 s (held over steps).
    let (x05, v05) = exact(1.0, k_spring, 0.8, 0.2, -0.5, 0.0, 0.5);
    for (k, (t, xv)) in x.iter().enumerate() {
        assert_eq!(*t, k as f64 * 0.001);
        let (xe, _) = if k <= 500 {
            exact(1.0, k_spring, 0.8, 0.2, -0.5, 0.0, *t)
        } else {
            exact(1.0, k_spring, 0.8, x05, v05, 2.0, t - 0.5)
        };
        assert!((xv - xe).abs() < 1e-9, "t = {t}: {xv} vs exact {xe}");
    }
    let f = column(&dir, "osc.csv", "F");
    assert_eq!(f[499].1, 0.0);
    assert_eq!(f[500].1, 2.0);
    let steps = column(&dir, "osc.csv", "steps");
    assert_eq!(steps[2000].1, 2000.0);
}

fn chain_scenario(scheme: &str) -> String {
    // osc0 swings freely; its position (m) drives osc1's force (N) unchanged.
    format!(
        r#"{{
  "fmus": [
    {{"name": "osc0", "path": "oscillator.fmu", "parameters": {{"x0": 0.3}}}},
    {{"name": "osc1", "path": "oscillator.fmu", "parameters": {{"x0": 0.0}}}}
  ],
  "stop_time": 0.5, "step": 0.001,
  "coupling": {{"scheme": "{scheme}", "order": ["osc0", "osc1"]}},
  "connections": [{{"from": "osc0.x", "to": "osc1.F"}}],
  "signals": [{{"to": "osc0.F", "value": 0}}],
  "record": ["osc0.x", "osc1.x"]
}}"#
    )
}

#[test]
fn coupled_fmus_match_a_hand_written_loop_exactly() {
    for (scheme, gs) in [("gauss-seidel", true), ("jacobi", false)] {
        let sc = scenario(&chain_scenario(scheme));
        let dir = out_dir(scheme);
        let o = run_loaded(&sc, load_all(&sc), &Options::quiet(&dir)).unwrap();
        assert!(o.complete, "{:?}", o.failure);
        let x0 = column(&dir, "osc0.csv", "x");
        let x1 = column(&dir, "osc1.csv", "x");
        let reference = reference_chain(gs, 500);
        assert_eq!(reference.len(), x0.len());
        for (k, r) in reference.iter().enumerate() {
            assert_eq!(x0[k].1.to_bits(), r[0].to_bits(), "{scheme} osc0 row {k}");
            assert_eq!(x1[k].1.to_bits(), r[1].to_bits(), "{scheme} osc1 row {k}");
        }
    }
}

/// The same coupled system stepped by hand through the fmi crate: the master must give
/// exactly these numbers.
fn reference_chain(gauss_seidel: bool, n: usize) -> Vec<[f64; 2]> {
    let vr = |name: &str| {
        Fmi2Slave::load(&oscillator_fmu(), "vr_lookup")
            .unwrap()
            .variable(name)
            .unwrap()
            .value_reference
    };
    let (vr_x0, vr_f, vr_x) = (vr("x0"), vr("F"), vr("x"));
    let imports: Vec<Fmi2Import> = (0..2)
        .map(|_| fmi::import::from_path(oscillator_fmu()).unwrap())
        .collect();
    let mut inst: Vec<_> = imports
        .iter()
        .enumerate()
        .map(|(i, im)| im.instantiate_cs(&format!("ref{i}"), false, false).unwrap())
        .collect();
    inst[0].set_real(&[vr_x0], &[0.3]).unwrap();
    inst[1].set_real(&[vr_x0], &[0.0]).unwrap();
    for i in inst.iter_mut() {
        FmiInstance::enter_initialization_mode(i, None, 0.0, Some(n as f64 * 0.001)).unwrap();
    }
    for i in inst.iter_mut() {
        FmiInstance::exit_initialization_mode(i).unwrap();
    }
    let mut x = [[0.0]; 2];
    for (i, s) in inst.iter_mut().enumerate() {
        s.get_real(&[vr_x], &mut x[i]).unwrap();
    }
    let mut rows = vec![[x[0][0], x[1][0]]];
    for k in 0..n {
        let t = k as f64 * 0.001;
        let f1_jacobi = x[0][0];
        inst[0].set_real(&[vr_f], &[0.0]).unwrap();
        inst[0].do_step(t, 0.001, true).unwrap();
        inst[0].get_real(&[vr_x], &mut x[0]).unwrap();
        let f1 = if gauss_seidel { x[0][0] } else { f1_jacobi };
        inst[1].set_real(&[vr_f], &[f1]).unwrap();
        inst[1].do_step(t, 0.001, true).unwrap();
        inst[1].get_real(&[vr_x], &mut x[1]).unwrap();
        rows.push([x[0][0], x[1][0]]);
    }
    rows
}

#[test]
fn rerun_with_fmus_is_bit_identical() {
    let run = |name: &str| {
        let sc = scenario(&chain_scenario("gauss-seidel").replace(
            r#""connections": [{"from": "osc0.x", "to": "osc1.F"}]"#,
            r#""connections": [{"from": "osc0.x", "to": "osc1.F", "delay": "tau3"}]"#,
        ));
        let dir = out_dir(name);
        let o = run_loaded(&sc, load_all(&sc), &Options::quiet(&dir)).unwrap();
        assert!(o.complete);
        ["osc0.csv", "osc1.csv", "summary.json"].map(|f| std::fs::read(dir.join(f)).unwrap())
    };
    assert_eq!(run("rerun-a"), run("rerun-b"));
}

#[test]
fn discard_from_the_fmu_stops_the_run_with_partial_results() {
    // x_limit 0.25 with x0 = 0.3 and x decreasing: the first step that ends beyond
    // |x| > 0.25 on the far swing (x reaches about -0.29) is discarded.
    let sc = scenario(
        r#"{
  "fmus": [{"name": "osc", "path": "oscillator.fmu", "parameters": {"x0": 0.24, "x_limit": 0.25}}],
  "stop_time": 2.0, "step": 0.001,
  "coupling": {"scheme": "jacobi"},
  "signals": [{"to": "osc.F", "value": -5.0}],
  "record": ["osc.x"]
}"#,
    );
    let dir = out_dir("discard");
    let o = run_loaded(&sc, load_all(&sc), &Options::quiet(&dir)).unwrap();
    assert!(!o.complete);
    assert_eq!(o.exit_code(), 3);
    let msg = o.failure.as_ref().unwrap().to_string();
    assert!(
        msg.contains("'osc'") && msg.contains("fmi2Discard") && msg.contains("fmi2DoStep"),
        "{msg}"
    );
    let x = column(&dir, "osc.csv", "x");
    let last = x.last().unwrap();
    assert!(x.iter().all(|(_, v)| v.abs() <= 0.25));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], false);
    assert_eq!(s["error"]["status"], "fmi2Discard");
    // The failed step starts one step after the last row written.
    let t_fail = s["error"]["time"].as_f64().unwrap();
    assert!(
        (t_fail - (last.0 + 0.001)).abs() < 1e-12,
        "{t_fail} vs {}",
        last.0
    );
}

#[test]
fn a_value_the_fmu_refuses_is_bad_input_with_the_fmus_reason() {
    let sc = scenario(
        r#"{
  "fmus": [{"name": "osc_refuse", "path": "oscillator.fmu", "parameters": {"m": -1.0}}],
  "stop_time": 0.1, "step": 0.001,
  "coupling": {"scheme": "jacobi"}
}"#,
    );
    let o = run_loaded(&sc, load_all(&sc), &Options::quiet(out_dir("refuse"))).unwrap();
    assert!(!o.complete);
    assert_eq!(o.exit_code(), 2);
    assert_eq!(o.steps_done, 0);
    // fmi2Terminate is not called on an FMU in the error state.
    assert_eq!(o.summary["terminate_errors"], serde_json::json!([]));
    let msg = o.failure.unwrap().to_string();
    assert!(
        msg.contains("'osc_refuse'") && msg.contains("fmus[0].parameters.m"),
        "{msg}"
    );
    assert!(
        msg.contains("m must be positive"),
        "the FMU's log message is missing: {msg}"
    );
}

#[test]
fn wrong_names_against_the_real_model_description() {
    let sc = scenario(
        r#"{
  "fmus": [{"name": "osc", "path": "oscillator.fmu", "parameters": {"stifness": 3.0}}],
  "stop_time": 0.1, "step": 0.001,
  "coupling": {"scheme": "jacobi"}
}"#,
    );
    let e = run_loaded(&sc, load_all(&sc), &Options::quiet(out_dir("names"))).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("FMU 'osc' (oscillator) has no variable 'stifness'"),
        "{msg}"
    );
    let sc = scenario(
        r#"{
  "fmus": [{"name": "osc", "path": "oscillator.fmu"}],
  "stop_time": 0.1, "step": 0.001,
  "coupling": {"scheme": "jacobi"},
  "signals": [{"to": "osc.x", "value": 1}]
}"#,
    );
    let msg = run_loaded(&sc, load_all(&sc), &Options::quiet(out_dir("names2")))
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("signals[0].to") && msg.contains("causality output"),
        "{msg}"
    );
}

#[test]
fn missing_fmu_file_says_how_to_build_it() {
    let sc = LoadedScenario::parse(
        r#"{"fmus": [{"name": "p", "path": "../target/fmu/no_such.fmu"}], "stop_time": 1, "step": 0.5, "coupling": {"scheme": "jacobi"}}"#,
        Path::new("/work/nowhere/scenarios/x.json"),
    )
    .unwrap();
    let e = cosim::run::load_fmus(&sc).err().unwrap();
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("fmus[0].path") && msg.contains("no_such.fmu"),
        "{msg}"
    );
    assert!(msg.contains("cargo run -p harness -- package"), "{msg}");
}

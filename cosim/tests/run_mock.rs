//! A scenario run end to end on mock slaves: result files, summary, determinism, failures,
//! the master's call sequence, and the errors a scenario can produce.

use cosim::run::{run_loaded, Options};
use cosim::testing::MockProbe;
use cosim::{LoadedScenario, RunError, Slave};
use std::path::{Path, PathBuf};

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("harness-run-mock-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn mocks(sc: &LoadedScenario) -> (Vec<Box<dyn Slave>>, Vec<MockProbe>) {
    cosim::testing::scenario_mocks(sc)
}

fn load(text: &str) -> LoadedScenario {
    LoadedScenario::parse(text, Path::new("/scenarios/test.json")).unwrap()
}

fn build_err(text: &str) -> String {
    let sc = load(text);
    let (slaves, _) = mocks(&sc);
    match run_loaded(&sc, slaves, &Options::quiet(out_dir("err"))) {
        Err(e) => {
            assert_eq!(e.exit_code(), 2, "{e}");
            e.to_string()
        }
        Ok(_) => panic!("scenario was accepted"),
    }
}

const TWO: &str = r#"{
  "description": "two mocks",
  "fmus": [
    {"name": "src", "path": "gain", "parameters": {"k": 2.0}},
    {"name": "acc", "path": "integrator", "parameters": {"k": 1.0}, "start": {"x": 1.0, "u2": 0.5}}
  ],
  "stop_time": 0.1, "step": 0.001,
  "coupling": {"scheme": "gauss-seidel", "order": ["src", "acc"]},
  "connections": [
    {"from": "src.y", "to": "acc.u"},
    {"from": "src.count", "to": "acc.offset"}
  ],
  "signals": [{"to": "src.u", "table": [[0, 0], [0.05, 0.25]], "interpolation": "step"}]
}"#;

fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(p)
        .unwrap();
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

#[test]
fn csv_has_cross_check_layout_with_all_outputs_by_default() {
    let sc = load(TWO);
    let (slaves, probes) = mocks(&sc);
    let dir = out_dir("layout");
    let o = run_loaded(&sc, slaves, &Options::quiet(&dir)).unwrap();
    assert!(o.complete);
    assert_eq!(o.exit_code(), 0);
    let text = std::fs::read_to_string(dir.join("acc.csv")).unwrap();
    let first = text.lines().next().unwrap();
    // Quoted names exactly as declared, outputs in declaration order, time first.
    assert_eq!(first, r#""time","y","count","positive","label_out""#);
    let (_, rows) = read_csv(&dir.join("acc.csv"));
    assert_eq!(rows.len(), 101);
    for (k, r) in rows.iter().enumerate() {
        let t: f64 = r[0].parse().unwrap();
        assert_eq!(t, k as f64 * 0.001, "row {k}");
        assert!(!r[0].contains(' ') && !r[0].contains('"'));
    }
    // count is an Integer output: k steps done at row k.
    assert_eq!(rows[100][2], "100");
    for p in &probes {
        let p = p.lock().unwrap();
        assert!(p.violations.is_empty(), "{:?}", p.violations);
        assert!(p.terminated);
        assert_eq!(p.steps.len(), 100);
    }
}

#[test]
fn start_values_parameters_and_integer_connections_take_effect() {
    let sc = load(TWO);
    let (slaves, _) = mocks(&sc);
    let dir = out_dir("values");
    run_loaded(&sc, slaves, &Options::quiet(&dir)).unwrap();
    let (_, src) = read_csv(&dir.join("src.csv"));
    let (_, acc) = read_csv(&dir.join("acc.csv"));
    // src: y = 2*u, u = 0 then 0.25 from t = 0.05; y after the step with u held.
    for (k, r) in src.iter().enumerate() {
        let y: f64 = r[1].parse().unwrap();
        let expected = if k >= 51 { 0.5 } else { 0.0 };
        assert_eq!(y, expected, "src row {k}");
    }
    // acc: x' = u + u2 from x = 1 (start values before init / in init mode), y = x + offset
    // with offset = src.count (Integer connection, Gauss-Seidel: count at t_{k+1}).
    let mut x = 1.0f64;
    for (k, r) in acc.iter().enumerate() {
        let y: f64 = r[1].parse().unwrap();
        let offset = k as f64; // src.count read after src's step k-1 -> k, held over acc's step k-1
        let expected = if k == 0 { 1.0 } else { x + offset };
        assert!(
            (y - expected).abs() < 1e-12,
            "acc row {k}: {y} vs {expected}"
        );
        // advance x over step k with u = src.y(t_{k+1}) (Gauss-Seidel, src first).
        let u_next = if k + 1 >= 51 { 0.5 } else { 0.0 };
        x += 0.001 * (u_next + 0.5);
    }
}

#[test]
fn rerun_gives_bit_identical_files() {
    let run = |name: &str| {
        let sc = load(TWO);
        let (slaves, _) = mocks(&sc);
        let dir = out_dir(name);
        run_loaded(&sc, slaves, &Options::quiet(&dir)).unwrap();
        ["src.csv", "acc.csv", "summary.json"].map(|f| std::fs::read(dir.join(f)).unwrap())
    };
    let a = run("det-a");
    let b = run("det-b");
    assert_eq!(a, b);
}

#[test]
fn fmu_error_stops_the_run_and_keeps_results_marked_incomplete() {
    for (kind, status) in [("gain-fail", "fmi2Error"), ("gain-discard", "fmi2Discard")] {
        let text = TWO.replace(
            r#""path": "integrator""#,
            &format!(r#""path": "{kind}@0.05""#),
        );
        let sc = load(&text);
        let (slaves, probes) = mocks(&sc);
        let dir = out_dir(kind);
        let o = run_loaded(&sc, slaves, &Options::quiet(&dir)).unwrap();
        assert!(!o.complete);
        assert_eq!(o.exit_code(), 3);
        let msg = o.failure.as_ref().unwrap().to_string();
        assert!(
            msg.contains("'acc'") && msg.contains("fmi2DoStep") && msg.contains(status),
            "{msg}"
        );
        assert!(msg.contains("t = 0.05"), "{msg}");
        // Rows 0..49 (t < 0.05) are written; the failed step's row is not.
        let (_, rows) = read_csv(&dir.join("acc.csv"));
        assert_eq!(rows.len(), 50);
        assert_eq!(rows.last().unwrap()[0], "0.049");
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["complete"], false);
        assert_eq!(s["exit_code"], 3);
        assert_eq!(s["error"]["fmu"], "acc");
        assert_eq!(s["error"]["call"], "fmi2DoStep");
        assert_eq!(s["error"]["status"], status);
        assert_eq!(s["error"]["time"], 0.05);
        assert_eq!(s["last_time"], 0.049);
        // The others are terminated after a failure; the failing one too after fmi2Discard,
        // but not after fmi2Error (then only fmi2FreeInstance is legal).
        assert!(probes[0].lock().unwrap().terminated);
        assert_eq!(
            probes[1].lock().unwrap().terminated,
            status == "fmi2Discard"
        );
    }
}

#[test]
fn jacobi_run_breaks_no_call_sequence_rule() {
    let text = TWO.replace("gauss-seidel", "jacobi");
    let sc = load(&text);
    let (slaves, probes) = mocks(&sc);
    let o = run_loaded(&sc, slaves, &Options::quiet(out_dir("jacobi"))).unwrap();
    assert!(o.complete);
    for p in &probes {
        let p = p.lock().unwrap();
        assert!(p.violations.is_empty(), "{:?}", p.violations);
        // One batched setter and getter call per type in use per step at most.
        assert!(p.gets > 0 && p.sets > 0);
    }
}

#[test]
fn recorded_inputs_are_the_values_applied_not_read_back() {
    let text = TWO.replace(
        r#""signals""#,
        r#""record": ["acc.u", "acc.offset", "src.u", "src.*"], "signals""#,
    );
    let sc = load(&text);
    let (slaves, probes) = mocks(&sc);
    let dir = out_dir("inputs");
    run_loaded(&sc, slaves, &Options::quiet(&dir)).unwrap();
    let (h, rows) = read_csv(&dir.join("src.csv"));
    assert_eq!(h, ["time", "u", "y", "count", "positive", "label_out"]);
    // src.u at row k is the signal at t_k.
    assert_eq!(rows[49][1], "0.0");
    assert_eq!(rows[50][1], "0.25");
    let (h, rows) = read_csv(&dir.join("acc.csv"));
    assert_eq!(h, ["time", "u", "offset"]);
    // acc.u over step k is src.y(t_{k+1}) (Gauss-Seidel, src first): 0.5 from row 50.
    assert_eq!(rows[49][1], "0.0");
    assert_eq!(rows[50][1], "0.5");
    assert_eq!(rows[100][2], "100");
    for p in &probes {
        assert!(p.lock().unwrap().violations.is_empty());
    }
}

#[test]
fn unknown_variable_names_the_fmu_and_the_nearest_names() {
    let msg = build_err(&TWO.replace(r#""to": "acc.u""#, r#""to": "acc.uu""#));
    assert!(msg.contains("connections[0].to"), "{msg}");
    assert!(
        msg.contains("'acc'") && msg.contains("mock_integrator"),
        "{msg}"
    );
    assert!(msg.contains("no variable 'uu'"), "{msg}");
    assert!(msg.contains("nearest: u, u2"), "{msg}");
    assert!(msg.starts_with("/scenarios/test.json"), "{msg}");
}

/// `TWO` with `from` replaced by `to` is refused as bad input with a message holding
/// every one of `needles`.
fn refused(from: &str, to: &str, needles: &[&str]) {
    let msg = build_err(&TWO.replace(from, to));
    assert!(needles.iter().all(|n| msg.contains(n)), "{msg}");
}

#[test]
fn unknown_fmu_and_unknown_parameter_are_refused() {
    refused(
        r#""from": "src.y""#,
        r#""from": "sr.y""#,
        &["no FMU named 'sr'", "src"],
    );
    refused(
        r#"{"k": 2.0}"#,
        r#"{"kk": 2.0}"#,
        &["fmus[0].parameters.kk", "nearest: k"],
    );
}

#[test]
fn connecting_to_a_non_input_or_from_a_non_output_is_refused() {
    refused(
        r#""to": "acc.u""#,
        r#""to": "acc.y""#,
        &["has causality output; only inputs"],
    );
    refused(
        r#""from": "src.y""#,
        r#""from": "src.k""#,
        &["has causality parameter; only outputs"],
    );
}

#[test]
fn mismatched_types_are_refused() {
    refused(
        r#""from": "src.count", "to": "acc.offset""#,
        r#""from": "src.count", "to": "acc.u2""#,
        &["type mismatch", "Integer", "Real"],
    );
    refused(
        r#""from": "src.count", "to": "acc.offset""#,
        r#""from": "src.count", "to": "acc.offset", "delay": 0.01"#,
        &["a delay needs Real variables"],
    );
}

#[test]
fn bad_values_name_the_field_and_the_value() {
    for (from, to, needles) in [
        (
            r#"{"k": 2.0}"#,
            r#"{"k": "two"}"#,
            &["fmus[0].parameters.k", "\"two\""][..],
        ),
        (
            r#""x": 1.0"#,
            r#""y": 1.0"#,
            &["fmus[1].start.y", "cannot be given a start value"],
        ),
        (
            r#""x": 1.0"#,
            r#""k": 1.0"#,
            &["is a parameter; put it in \"parameters\""],
        ),
        (r#""u2": 0.5"#, r#""u": 0.5"#, &["driven by connections[0]"]),
        (
            r#""to": "src.u""#,
            r#""to": "acc.u""#,
            &["signals[0].to", "already driven"],
        ),
        (
            r#""interpolation": "step""#,
            r#""interpolation": "cubic""#,
            &["signals[0].interpolation", "\"cubic\""],
        ),
        (
            r#"{"from": "src.y", "to": "acc.u"}"#,
            r#"{"from": "src.y", "to": "acc.u", "delay": "tau4"}"#,
            &["connections[0].delay", "'tau4'"],
        ),
    ] {
        refused(from, to, needles);
    }
}

#[test]
fn run_errors_map_to_exit_codes() {
    let e = RunError::Load("x".into());
    assert_eq!(e.exit_code(), 2);
    let e = RunError::Output("x".into());
    assert_eq!(e.exit_code(), 1);
}

#[test]
fn constant_signal_is_applied_at_every_step() {
    // A constant is set once in initialization mode and kept: the gain's output after
    // each step is k*value.
    let text = TWO.replace(
        r#"{"to": "src.u", "table": [[0, 0], [0.05, 0.25]], "interpolation": "step"}"#,
        r#"{"to": "src.u", "value": 0.25}"#,
    );
    let sc = load(&text);
    let (slaves, _) = mocks(&sc);
    let dir = out_dir("constant");
    run_loaded(&sc, slaves, &Options::quiet(&dir)).unwrap();
    let (_, src) = read_csv(&dir.join("src.csv"));
    // Row 0 is the initialization value (y = k*u with u set in initialization mode).
    for (k, r) in src.iter().enumerate() {
        assert_eq!(r[1], "0.5", "row {k}");
    }
}

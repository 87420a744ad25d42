//! The study's metrics observer on mock slaves: the `metrics` block of a scenario becomes
//! the summary's `metrics` section (scenarios.md section 3).

use cosim::run::Options;
use cosim::{LoadedScenario, RunError};
use std::path::{Path, PathBuf};
use study::run::run_loaded;

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("study-metrics-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn load(text: &str) -> LoadedScenario {
    LoadedScenario::parse(text, Path::new("/scenarios/test.json")).unwrap()
}

fn mocks(sc: &LoadedScenario) -> (Vec<Box<dyn cosim::Slave>>, Vec<cosim::testing::MockProbe>) {
    cosim::testing::scenario_mocks(sc)
}

#[test]
fn summary_reports_metrics_per_window() {
    let text = r#"{
  "fmus": [
    {"name": "plant", "path": "gain"},
    {"name": "ref", "path": "gain"}
  ],
  "stop_time": 1.0, "step": 0.001,
  "coupling": {"scheme": "jacobi"},
  "signals": [
    {"to": "plant.u", "table": [[0, 0], [0.5, 0.01]], "interpolation": "step"},
    {"to": "ref.u", "value": 0}
  ],
  "record": ["plant.y"],
  "metrics": {
    "tracking": [{"name": "h", "height": "plant.y", "reference": "ref.y"}],
    "windows": [[0, 0.5], [0.5, 1.0]],
    "events": [0.0, 0.5],
    "mass": {"actual": "ref.y", "estimate": "plant.y", "stage_ends": [0.5, 1.0], "bound_after": 0.2},
    "body_acceleration": "plant.y",
    "air_in": "plant.u",
    "lowpass_hz": 0
  }
}"#;
    let sc = load(text);
    let (slaves, _) = mocks(&sc);
    let o = run_loaded(&sc, slaves, &Options::quiet(out_dir("metrics"))).unwrap();
    let m = &o.summary["metrics"];
    let w = &m["tracking"][0]["raw"]["windows"];
    // Window 1: e = 0 everywhere -> RMSE 0, RT at the window start.
    assert_eq!(w[0]["samples"], 500);
    assert_eq!(w[0]["rmse_mm"], 0.0);
    assert_eq!(w[0]["rt_s"], 0.0);
    // Window 2 (0.5..1.0, stop time included: 501 samples): y = 0 at t = 0.5, 10 mm from
    // 0.501 (one step of CS lag): RMSE = 10 mm * sqrt(500/501); never within 1 mm: no RT.
    assert_eq!(w[1]["samples"], 501);
    let rmse = w[1]["rmse_mm"].as_f64().unwrap();
    assert!(
        (rmse - 10.0 * (500.0f64 / 501.0).sqrt()).abs() < 1e-9,
        "{rmse}"
    );
    assert_eq!(w[1]["max_abs_mm"], 10.0);
    assert!(w[1]["rt_s"].is_null());
    let ev = &m["tracking"][0]["raw"]["events"];
    assert_eq!(ev[0]["convergence_time_s"], 0.0);
    assert!(ev[1]["convergence_time_s"].is_null());
    assert!(m["tracking"][0]["lowpass"].is_null());
    // Mass error = plant.y - 0: 0 at the end of stage 1, 0.01 at the end of stage 2.
    let st = &m["mass"]["stages"];
    assert_eq!(st[0]["error_at_end_kg"], 0.0);
    assert_eq!(st[1]["error_at_end_kg"], 0.01);
    assert_eq!(st[1]["max_abs_error_after_kg"], 0.01);
    // Air: trapezoid of the input u (0 up to 0.499 s, 0.01 from 0.5 s): 0.005 over
    // 0.5..1 plus half a step of the jump, 0.005005.
    let air = m["air"]["inflated_kg"].as_f64().unwrap();
    assert!((air - 0.005005).abs() < 1e-12, "{air}");
}

#[test]
fn lowpass_view_is_reported_beside_the_raw_one() {
    let text = r#"{
  "fmus": [{"name": "plant", "path": "gain"}, {"name": "ref", "path": "gain"}],
  "stop_time": 4.0, "step": 0.001,
  "coupling": {"scheme": "jacobi"},
  "signals": [
    {"to": "plant.u", "expr": "0.003*math::sin(2*math::pi*5*t)"},
    {"to": "ref.u", "value": 0}
  ],
  "record": ["plant.y"],
  "metrics": {"tracking": [{"name": "h", "height": "plant.y", "reference": "ref.y"}], "windows": [[1, 3]]}
}"#;
    let sc = load(text);
    let (slaves, _) = mocks(&sc);
    let o = run_loaded(&sc, slaves, &Options::quiet(out_dir("lowpass"))).unwrap();
    let t = &o.summary["metrics"]["tracking"][0];
    let raw = t["raw"]["windows"][0]["rmse_mm"].as_f64().unwrap();
    let lp = t["lowpass"]["windows"][0]["rmse_mm"].as_f64().unwrap();
    assert_eq!(t["lowpass"]["cutoff_hz"], 0.5);
    // A 3 mm, 5 Hz oscillation: RMS 3/sqrt(2) mm raw; the 0.5 Hz view removes it.
    assert!((raw - 3.0 / 2f64.sqrt()).abs() < 1e-3, "{raw}");
    assert!(lp < 0.01, "{lp}");
    // Raw: |e| leaves the 1 mm band in every half period (0.1 s), so RT is within the
    // window's last period; the low-pass view is within the band from the window start.
    let rt = t["raw"]["windows"][0]["rt_s"].as_f64().unwrap();
    assert!(rt > 2.8 && rt < 3.0, "{rt}");
    assert_eq!(t["lowpass"]["windows"][0]["rt_s"], 1.0);
}

/// The error of a run on a gain FMU whose metrics block is a `tracking` list of `entry`.
fn tracking_error(entry: &str, out: &str) -> RunError {
    let text = format!(
        r#"{{
  "fmus": [{{"name": "plant", "path": "gain"}}],
  "stop_time": 1.0, "step": 0.001,
  "coupling": {{"scheme": "jacobi"}},
  "metrics": {{"tracking": [{entry}]}}
}}"#
    );
    let sc = load(&text);
    let (slaves, _) = mocks(&sc);
    run_loaded(&sc, slaves, &Options::quiet(out_dir(out))).unwrap_err()
}

#[test]
fn a_bad_metrics_block_names_its_field() {
    let e = tracking_error(
        r#"{"name": "h", "height": "plant.y", "referenc": "plant.u"}"#,
        "bad",
    );
    assert_eq!(e.exit_code(), 2);
    let msg = e.to_string();
    assert!(
        msg.contains("metrics.tracking[0]") && msg.contains("referenc"),
        "{msg}"
    );
}

#[test]
fn a_metrics_reference_to_a_missing_variable_is_refused() {
    let e = tracking_error(
        r#"{"name": "h", "height": "plant.yy", "reference": "plant.u"}"#,
        "missing",
    );
    let msg = e.to_string();
    assert!(
        msg.contains("metrics.tracking[0].height") && msg.contains("'yy'"),
        "{msg}"
    );
}

//! `harness sweep` end to end on the packaged FMUs (scripts/package builds them):
//! determinism across --jobs, kill and resume, failed points, bad input.

mod common;
use common::{harness, packaged_fmu, root, scratch, HARNESS};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn need_fmus() {
    for f in ["mrd_aas_plant", "mrd_aas_controller"] {
        packaged_fmu(f);
    }
}

fn tmp(name: &str) -> PathBuf {
    scratch("sweep-fmu", name)
}

fn sweep(args: &[&str]) -> Output {
    Command::new(HARNESS)
        .arg("sweep")
        .args(args)
        .output()
        .unwrap()
}

/// `harness sweep FILE --out OUT [--jobs N] -q`.
fn sweep_quietly(file: &Path, out: &Path, jobs: Option<usize>) -> Output {
    let (file, out) = (file.to_str().unwrap(), out.to_str().unwrap());
    let jobs = jobs.map(|j| j.to_string());
    let mut args = vec![file, "--out", out];
    if let Some(j) = &jobs {
        args.extend(["--jobs", j]);
    }
    args.push("-q");
    sweep(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A sweep file in `dir` over the table3 scenario (absolute base path).
fn sweep_file(dir: &Path, body: &str) -> PathBuf {
    let base = root().join("scenarios/table3_adaptive.json");
    let text = format!(
        r#"{{"base": "{}", "seed": 11, "set": [{{"target": {{"stop_time": true}}, "value": 1.0}}], {body},
            "collect": [{{"name": "rmse_mm", "pointer": "/metrics/tracking/0/raw/rmse_mm"}}]}}"#,
        base.display()
    );
    let p = dir.join("sweep.json");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn smoke_sweep_is_the_same_with_one_or_two_jobs() {
    need_fmus();
    let d = tmp("smoke");
    let smoke = root().join("studies/smoke.json");
    let a = sweep_quietly(&smoke, &d.join("j1"), Some(1));
    assert!(a.status.success(), "{}", stderr(&a));
    let b = sweep_quietly(&smoke, &d.join("j2"), Some(2));
    assert!(b.status.success(), "{}", stderr(&b));
    let ra = std::fs::read_to_string(d.join("j1/results.csv")).unwrap();
    assert_eq!(
        ra,
        std::fs::read_to_string(d.join("j2/results.csv")).unwrap()
    );
    let rows: Vec<&str> = ra.lines().collect();
    assert!(rows.len() <= 17 && rows.len() > 2, "{} rows", rows.len());
    // Every point ran and gave a positive tracking error; distinct road seeds differ.
    for r in &rows[1..] {
        let c: Vec<&str> = r.split(',').collect();
        assert_eq!(c[c.len() - 2], "ok", "{r}");
        assert!(c[4].parse::<f64>().unwrap() > 0.0, "{r}");
    }
    assert_ne!(rows[1].split(',').nth(4), rows[2].split(',').nth(4));
    // No per-run files unless asked.
    assert!(!d.join("j1/runs").exists());
}

#[test]
fn a_killed_sweep_resumes_without_losing_or_repeating_a_point() {
    need_fmus();
    let d = tmp("kill");
    let f = sweep_file(
        &d,
        r#""axes": [{"name": "road_seed", "target": {"parameter": "plant.road_seed"}, "seeds": {"count": 16}}]"#,
    );
    let out = d.join("out");
    let mut child = Command::new(HARNESS)
        .args([
            "sweep",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            "1",
            "-q",
        ])
        .spawn()
        .unwrap();
    let points = out.join("points");
    let count = || {
        std::fs::read_dir(&points).map_or(0, |r| {
            r.flatten()
                .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
                .count()
        })
    };
    let t0 = Instant::now();
    while count() < 3 && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let done: Vec<(String, Vec<u8>)> = std::fs::read_dir(&points)
        .unwrap()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    assert!(
        done.len() >= 3 && done.len() < 16,
        "{} records at the kill",
        done.len()
    );
    for (_, bytes) in &done {
        serde_json::from_slice::<serde_json::Value>(bytes).expect("a whole record");
    }
    let r = sweep(&[
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "2",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let msg = stderr(&r);
    assert!(
        msg.contains(&format!(
            "16 points ({} resumed, {} run, 0 failed)",
            done.len(),
            16 - done.len()
        )),
        "{msg}"
    );
    for (name, bytes) in &done {
        assert_eq!(
            &std::fs::read(points.join(name)).unwrap(),
            bytes,
            "{name} was rewritten"
        );
    }
    let whole = sweep_quietly(&f, &d.join("whole"), Some(2));
    assert!(whole.status.success());
    assert_eq!(
        std::fs::read(out.join("results.csv")).unwrap(),
        std::fs::read(d.join("whole/results.csv")).unwrap()
    );
}

#[test]
fn a_failing_point_is_a_row_with_its_reason_and_the_exit_code_says_so() {
    need_fmus();
    let d = tmp("fail");
    let f = sweep_file(
        &d,
        r#""axes": [{"name": "delay_s", "target": {"delay": "plant.duty_inflate"}, "values": [0.0, -0.5, 0.01]}]"#,
    );
    let r = sweep_quietly(&f, &d.join("out"), None);
    assert_eq!(r.status.code(), Some(3), "{}", stderr(&r));
    let csv = std::fs::read_to_string(d.join("out/results.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 4);
    assert!(
        rows[1].ends_with(",ok,") && rows[3].ends_with(",ok,"),
        "{csv}"
    );
    assert!(
        rows[2].contains(",failed,") && rows[2].contains("-0.5"),
        "{csv}"
    );
    assert!(
        stderr(&r).contains("1 of 3 points failed"),
        "{}",
        stderr(&r)
    );
}

#[test]
fn bad_input_exits_2_before_any_run_naming_field_and_value() {
    need_fmus();
    let d = tmp("bad");
    let out = d.join("out");
    let cases = [
        (
            r#""axes": [{"name": "s", "target": {"parameter": "plant.road_sed"}, "values": [1]}]"#,
            vec!["axes[0].target", "road_sed", "road_seed"],
        ),
        (
            r#""axes": [{"name": "s", "target": {"signal": "plant.m_ss"}, "values": [1]}]"#,
            vec!["axes[0].target", "m_ss", "plant.m_s"],
        ),
        (
            r#""axes": [{"name": "s", "target": {"parameter": "plant.road_seed"}, "values": [1.5]}]"#,
            vec!["axes[0].target", "1.5", "Integer"],
        ),
        (
            r#""axes": [{"name": "h", "target": {"pointer": "/step"}, "values": [0.001, 0.0007]}]"#,
            vec!["point 1", "h=0.0007", "whole number of steps"],
        ),
        (
            r#""axes": [{"name": "d", "target": {"delay": "plant.duty_inflat"}, "values": [0.01]}]"#,
            vec!["axes[0].target", "plant.duty_inflat", "plant.duty_inflate"],
        ),
        (
            r#""axes": [{"name": "x", "target": {"start": "controller.m_s_hatt"}, "values": [300]}]"#,
            vec!["axes[0].target", "m_s_hatt", "m_s_hat"],
        ),
        (
            r#""axes": [{"name": "v", "target": {"parameter": "plant.v"}, "range": {"from": 30, "to": 120, "count": 0}}]"#,
            vec!["axes[0].range.count", "at least 1"],
        ),
        (
            r#""axes": [{"name": "a", "target": {"parameter": "plant.v"}, "values": [30, 40]},
                {"name": "b", "target": {"parameter": "plant.road_seed"}, "values": [1, 2, 3]}],
               "combine": {"zip": ["a", "b"]}"#,
            vec!["combine.zip", "2 and 3"],
        ),
    ];
    for (body, words) in cases {
        let f = sweep_file(&d, body);
        let r = sweep_quietly(&f, &out, None);
        let msg = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{msg}");
        for w in words {
            assert!(msg.contains(w), "`{w}` not in: {msg}");
        }
        assert!(!out.exists(), "an output folder was made for bad input");
    }
    // The stop_time set in the file conflicts with an axis on it.
    let f = sweep_file(
        &d,
        r#""axes": [{"name": "t", "target": {"stop_time": true}, "values": [2.0]}]"#,
    );
    let r = sweep_quietly(&f, &out, None);
    assert_eq!(r.status.code(), Some(2));
    assert!(stderr(&r).contains("same variable"), "{}", stderr(&r));
    assert!(!out.exists(), "an output folder was made for bad input");
    // A metric pointer that matches nothing in a run's summary.
    let base = root().join("scenarios/table3_adaptive.json");
    let text = format!(
        r#"{{"base": "{}", "axes": [{{"name": "s", "target": {{"parameter": "plant.road_seed"}}, "values": [1]}}],
        "collect": [{{"name": "r", "pointer": "/metrics/tracking/0/raw/rmse"}}]}}"#,
        base.display()
    );
    std::fs::write(d.join("p.json"), text).unwrap();
    let r = sweep_quietly(&d.join("p.json"), &out, None);
    assert_eq!(r.status.code(), Some(2));
    assert!(
        stderr(&r).contains("collect[0].pointer") && stderr(&r).contains("rmse_mm"),
        "{}",
        stderr(&r)
    );
    assert!(!out.exists(), "an output folder was made for bad input");
    // An output folder that cannot be made.
    std::fs::write(d.join("file"), "x").unwrap();
    let f = sweep_file(
        &d,
        r#""axes": [{"name": "s", "target": {"parameter": "plant.road_seed"}, "values": [1]}]"#,
    );
    let r = sweep_quietly(&f, &d.join("file/out"), None);
    assert_eq!(r.status.code(), Some(2), "{}", stderr(&r));
    assert!(
        stderr(&r).contains("--out") && stderr(&r).contains("file/out"),
        "{}",
        stderr(&r)
    );
}

#[test]
fn tune_writes_a_best_scenario_that_reproduces_its_objective() {
    need_fmus();
    let d = tmp("tune");
    let base = root().join("scenarios/table3_adaptive.json");
    let text = format!(
        r#"{{"base": "{}", "seed": 5, "set": [{{"target": {{"stop_time": true}}, "value": 1.0}}],
            "collect": [{{"name": "rmse_mm", "pointer": "/metrics/tracking/0/raw/rmse_mm"}}],
            "tune": {{"objective": "rmse_mm", "population": 3, "generations": 1, "parameters": [
                {{"name": "k1", "target": {{"parameter": "controller.k1"}}, "low": 1, "high": 50, "scale": "log"}}]}}}}"#,
        base.display()
    );
    let f = d.join("tune.json");
    std::fs::write(&f, text).unwrap();
    let out = d.join("out");
    let (f, o) = (f.to_str().unwrap(), out.to_str().unwrap());
    let (code, text) = harness("tune", &[f, "--out", o, "--jobs", "2"]);
    assert_eq!(code, 0, "{text}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows[0], "index,generation,k1,rmse_mm,status,reason");
    assert_eq!(rows.len(), 1 + 6, "{csv}");
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    let min = rows[1..]
        .iter()
        .map(|r| r.split(',').nth(3).unwrap().parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert_eq!(best["value"].as_f64().unwrap(), min);
    let k1 = best["scenario_fragment"]["fmus"][0]["parameters"]["k1"]
        .as_f64()
        .unwrap();
    assert!((1.0..=50.0).contains(&k1), "{best}");
    assert_eq!(best["scenario_fragment"]["fmus"][0]["name"], "controller");
    // The best scenario, run on its own where it was written, gives the same objective
    // to the bit.
    let best_scn = out.join("best_scenario.json");
    let run_out = d.join("run");
    let (b, o) = (best_scn.to_str().unwrap(), run_out.to_str().unwrap());
    let (code, text) = harness("run", &[b, "--out", o, "-q"]);
    assert_eq!(code, 0, "{text}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("run/summary.json")).unwrap())
            .unwrap();
    assert_eq!(
        summary["metrics"]["tracking"][0]["raw"]["rmse_mm"]
            .as_f64()
            .unwrap(),
        min
    );
}

#[test]
fn the_robustness_study_plans_600_paired_points_within_its_ranges() {
    need_fmus();
    let f = root().join("studies/robustness.json");
    let r = sweep(&[f.to_str().unwrap(), "--plan"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let plan: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    assert_eq!(plan["count"], 600);
    let pts = plan["points"].as_array().unwrap();
    let vals = |i: usize| -> Vec<String> {
        pts[i]["values"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    for i in 0..200 {
        let (a, h, p) = (vals(i), vals(200 + i), vals(400 + i));
        assert_eq!(
            (a[0].as_str(), h[0].as_str(), p[0].as_str()),
            ("adaptive", "hmpc", "pi")
        );
        // The same conditions for the three laws.
        assert_eq!(a[1..], h[1..]);
        assert_eq!(a[1..], p[1..]);
        let num = |k: usize| a[k].parse::<f64>().unwrap();
        assert!((30.0..120.0).contains(&num(2)), "{a:?}");
        assert!((280.0..380.0).contains(&num(3)), "{a:?}");
        assert!((0.0..2.0).contains(&num(4)), "{a:?}");
    }
    let seeds: std::collections::BTreeSet<String> = (0..200).map(|i| vals(i)[1].clone()).collect();
    assert_eq!(seeds.len(), 200, "road seeds repeat");
}

/// The tuned preset's study (`robustness_tuned.json`) draws exactly the conditions of
/// `robustness.json` (same seed and axes), point by point, under another plan (its `set`
/// differs), and its runs have `gains = "tuned"`, which the base scenario pins to "paper".
#[test]
fn the_tuned_robustness_study_plans_the_same_conditions_with_the_tuned_preset() {
    need_fmus();
    let plan = |f: &str| -> serde_json::Value {
        let r = sweep(&[root().join(f).to_str().unwrap(), "--plan"]);
        assert!(r.status.success(), "{f}: {}", stderr(&r));
        serde_json::from_slice(&r.stdout).unwrap()
    };
    let (paper, tuned) = (
        plan("studies/robustness.json"),
        plan("studies/robustness_tuned.json"),
    );
    assert_eq!(tuned["count"], 600);
    assert_eq!(paper["header"], tuned["header"]);
    assert_eq!(paper["columns"], tuned["columns"]);
    assert_eq!(paper["points"], tuned["points"]);
    assert_ne!(paper["fingerprint"], tuned["fingerprint"]);
    // Point 400 (pi, the first condition) with gains = "tuned".
    let d = tmp("robustness-tuned");
    let r = sweep(&[
        root()
            .join("studies/robustness_tuned.json")
            .to_str()
            .unwrap(),
        "--points",
        "400",
        "--keep-runs",
        "--out",
        d.to_str().unwrap(),
        "-q",
    ]);
    assert!(r.status.success(), "{}", stderr(&r));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("runs/400/summary.json")).unwrap())
            .unwrap();
    let controller = summary["fmus"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["name"] == "controller")
        .unwrap();
    assert_eq!(controller["parameters"]["gains"], "tuned");
    assert_eq!(controller["parameters"]["law"], "pi");
}

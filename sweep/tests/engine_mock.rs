//! The sweep engine on a mock master (no FMU): plans, determinism across --jobs, resume,
//! failed points, bad input, tuning.

use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use sweep::engine::{self, Options};
use sweep::{Catalog, FmuVars, Runner, Study, VarInfo, VarType};

/// A master whose "run" is a formula of the scenario's values: f = (a - 3)^2 + (b + 1)^2
/// (parameters of FMU `m`), g = seed mod 7, h = stop_time. Runs with a = 13 fail.
#[derive(Default)]
struct Mock {
    calls: Mutex<BTreeMap<String, usize>>,
}

fn var(n: &str, c: &str, t: VarType) -> VarInfo {
    VarInfo {
        name: n.into(),
        causality: c.into(),
        var_type: t,
    }
}

impl Runner for Mock {
    fn describe(&self, _base: &Value, _file: &Path) -> Result<Catalog, String> {
        Ok(Catalog {
            fmus: vec![FmuVars {
                name: "m".into(),
                variables: vec![
                    var("a", "parameter", VarType::Real),
                    var("b", "parameter", VarType::Real),
                    var("seed", "parameter", VarType::Integer),
                    var("n", "parameter", VarType::Integer),
                    var("mode", "parameter", VarType::String),
                    var("u", "input", VarType::Real),
                    var("y", "output", VarType::Real),
                ],
            }],
            summary_shape: json!({"metrics": {"f": 0.0, "g": 0, "h": 0.0, "k": 0, "maybe": null}}),
        })
    }

    fn run(&self, s: &Value, _file: &Path, keep: Option<&Path>) -> Result<Value, String> {
        let p = &s["fmus"][0]["parameters"];
        let a = p["a"].as_f64().unwrap_or(0.0);
        let b = p["b"].as_f64().unwrap_or(0.0);
        *self
            .calls
            .lock()
            .unwrap()
            .entry(format!("{a},{b},{}", p["seed"]))
            .or_default() += 1;
        if a == 13.0 {
            return Err("FMU 'm' returned fmi2Error from fmi2DoStep at t = 0.5 s".into());
        }
        let n = match p.get("n") {
            None => 4,
            Some(v) => v
                .as_i64()
                .ok_or_else(|| format!("n = {v} reached the FMU as a non-integer number"))?,
        };
        if let Some(dir) = keep {
            std::fs::create_dir_all(dir).unwrap();
            std::fs::write(dir.join("summary.json"), "{}").unwrap();
        }
        Ok(json!({"metrics": {
            "f": (a - 3.0).powi(2) + (b + 1.0).powi(2),
            "g": p["seed"].as_u64().unwrap_or(0) % 7,
            "h": s["stop_time"],
            "k": (n - 4) * (n - 4),
            "maybe": null,
        }}))
    }
}

const BASE: &str = r#"{"fmus": [{"name": "m", "path": "m.fmu", "parameters": {"a": 0.0, "b": 0.0}}], "stop_time": 1.0,
  "signals": [{"to": "m.u", "table": [[0, 1.0], [1, 2.0]]}]}"#;

fn write_sweep(dir: &Path, body: Value) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("base.json"), BASE).unwrap();
    let mut doc = json!({"base": "base.json", "seed": 5,
        "collect": [{"name": "f", "pointer": "/metrics/f"}, {"name": "g", "pointer": "/metrics/g"}, {"name": "maybe", "pointer": "/metrics/maybe"}],
        "objectives": [{"name": "score", "expr": "f + g"}, {"name": "uses_null", "expr": "maybe + 1"}]});
    for (k, v) in body.as_object().unwrap() {
        doc[k] = v.clone();
    }
    let p = dir.join("sweep.json");
    std::fs::write(&p, serde_json::to_string_pretty(&doc).unwrap()).unwrap();
    p
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sweep-mock-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(out: &Path, jobs: usize) -> Options {
    Options {
        jobs,
        out: out.to_path_buf(),
        keep_runs: false,
        progress: false,
    }
}

fn product_sweep(dir: &Path) -> PathBuf {
    write_sweep(
        dir,
        json!({"axes": [
            {"name": "a", "target": {"parameter": "m.a"}, "values": [1, 3, 13]},
            {"name": "b", "target": {"parameter": "m.b"}, "range": {"from": -2, "to": 0, "count": 3}},
            {"name": "seed", "target": {"parameter": "m.seed"}, "seeds": {"count": 2}}
        ]}),
    )
}

/// The product sweep loaded in a fresh folder: (folder, sweep file, runner, study).
fn product_study(name: &str) -> (PathBuf, PathBuf, Mock, Study) {
    let d = tmp(name);
    let f = product_sweep(&d);
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    (d, f, m, study)
}

#[test]
fn product_sweep_writes_one_row_per_point_with_metrics_and_failures() {
    let (d, _, m, study) = product_study("product");
    assert_eq!(study.points.len(), 18);
    let o = engine::run_sweep(&study, &m, &opts(&d.join("out"), 2), None).unwrap();
    assert_eq!((o.total, o.ran, o.resumed, o.failed), (18, 18, 0, 6));
    let text = std::fs::read_to_string(d.join("out/results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "index,a,b,seed,f,g,maybe,score,uses_null,status,reason"
    );
    assert_eq!(lines.len(), 19);
    // Point 2: a = 1, b = -2 (first axis slowest), seed sample 0. f = 4 + 1.
    let r: Vec<&str> = lines[3].split(',').collect();
    assert_eq!(&r[..3], &["2", "1", "-1"]);
    let r: Vec<&str> = lines[1].split(',').collect();
    assert_eq!((r[1], r[2], r[4]), ("1", "-2", "5"));
    let seed: u64 = r[3].parse().unwrap();
    assert_eq!(r[5], (seed % 7).to_string());
    assert_eq!(r[6], "", "a null metric is an empty cell");
    assert_eq!(r[7], format!("{}", 5.0 + (seed % 7) as f64));
    assert_eq!(r[8], "", "an objective of a null metric is empty");
    assert_eq!(r[9], "ok");
    // a = 13 rows failed with the reason, the sweep went on.
    let failed: Vec<&&str> = lines[1..]
        .iter()
        .filter(|l| l.contains(",failed,"))
        .collect();
    assert_eq!(failed.len(), 6);
    assert!(failed
        .iter()
        .all(|l| l.split(',').nth(1) == Some("13") && l.contains("fmi2DoStep")));
}

#[test]
fn results_do_not_depend_on_jobs() {
    let (d, f, m, study) = product_study("jobs");
    engine::run_sweep(&study, &m, &opts(&d.join("j1"), 1), None).unwrap();
    engine::run_sweep(&study, &m, &opts(&d.join("j4"), 4), None).unwrap();
    let a = std::fs::read(d.join("j1/results.csv")).unwrap();
    let b = std::fs::read(d.join("j4/results.csv")).unwrap();
    assert_eq!(a, b);
    // And a reloaded study has the same plan.
    let again = Study::load(&f, &m).unwrap();
    assert_eq!(again.points, study.points);
    assert_eq!(again.fingerprint(), study.fingerprint());
}

#[test]
fn a_resumed_sweep_runs_only_the_missing_points() {
    let (d, _, m, study) = product_study("resume");
    let out = d.join("out");
    // First part: points 0..5 only (as a worker would), plus a stale temporary file.
    engine::run_sweep(&study, &m, &opts(&out, 2), Some(&[0, 1, 2, 3, 4])).unwrap();
    std::fs::write(out.join("points/.7.json.tmp-1-1"), "{\"half\":").unwrap();
    let before: usize = m.calls.lock().unwrap().values().sum();
    assert_eq!(before, 5);
    let first = std::fs::read(out.join("points/3.json")).unwrap();
    let o = engine::run_sweep(&study, &m, &opts(&out, 3), None).unwrap();
    assert_eq!((o.resumed, o.ran), (5, 13));
    assert!(
        m.calls.lock().unwrap().values().all(|n| *n == 1),
        "a point ran twice: {:?}",
        m.calls.lock().unwrap()
    );
    assert_eq!(
        std::fs::read(out.join("points/3.json")).unwrap(),
        first,
        "a finished record was rewritten"
    );
    assert!(!out.join("points/.7.json.tmp-1-1").exists());
    // Same bytes as an uninterrupted sweep.
    engine::run_sweep(&study, &m, &opts(&d.join("whole"), 1), None).unwrap();
    assert_eq!(
        std::fs::read(out.join("results.csv")).unwrap(),
        std::fs::read(d.join("whole/results.csv")).unwrap()
    );
    // A third run resumes everything and runs nothing.
    let o = engine::run_sweep(&study, &m, &opts(&out, 2), None).unwrap();
    assert_eq!((o.resumed, o.ran), (18, 0));
}

#[test]
fn records_of_another_plan_are_refused() {
    let (d, _, m, study) = product_study("foreign");
    engine::run_sweep(&study, &m, &opts(&d.join("out"), 2), Some(&[0])).unwrap();
    let f2 = write_sweep(
        &d,
        json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1, 2]}]}),
    );
    let other = Study::load(&f2, &m).unwrap();
    let e = engine::run_sweep(&other, &m, &opts(&d.join("out"), 2), None).unwrap_err();
    assert_eq!(e.exit_code(), sweep::EXIT_BAD_INPUT);
    assert!(e.to_string().contains("another sweep plan"), "{e}");
}

#[test]
fn zip_latin_hypercube_and_signal_targets() {
    let d = tmp("zip");
    let f = write_sweep(
        &d,
        json!({
            "axes": [
                {"name": "a", "target": {"parameter": "m.a"}, "uniform": {"low": 0, "high": 1, "count": 4}},
                {"name": "stop", "target": {"stop_time": true}, "values": [1, 2, 3, 4]},
                {"name": "lhs", "latin_hypercube": {"count": 2, "dims": [
                    {"name": "b", "target": {"parameter": "m.b"}, "low": 0, "high": 1},
                    {"name": "u_level", "target": {"signal": "m.u", "rows": [1]}, "low": 5, "high": 6}]}}
            ],
            "combine": {"product": [{"zip": ["a", "stop"]}, "lhs"]}
        }),
    );
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    assert_eq!(study.points.len(), 8);
    let names: Vec<&str> = study.columns.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["a", "stop", "b", "u_level"]);
    // Zipped: point 2k and 2k+1 share a and stop; stop follows the list.
    assert_eq!(study.points[2][1], json!(2));
    assert_eq!(study.points[2][0], study.points[3][0]);
    let s = study.scenario(&study.points[5]).unwrap();
    assert_eq!(s["stop_time"], json!(3));
    assert_eq!(s["signals"][0]["table"][1][1], study.points[5][3]);
    assert_eq!(s["signals"][0]["table"][0][1], json!(1.0));
}

fn load_err(body: Value) -> sweep::SweepError {
    let d = tmp(&format!("bad-{}", body.to_string().len()));
    let f = write_sweep(&d, body);
    Study::load(&f, &Mock::default()).unwrap_err()
}

#[test]
fn bad_input_names_the_field_and_the_value() {
    // The sweep file, the field the error names (None: not checked), what the message says.
    let cases: Vec<(Value, Option<&str>, &[&str])> = vec![
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.aa"}, "values": [1]}]}),
            Some("axes[0].target"),
            &["\"aa\"", "nearest parameters: a"],
        ),
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": []}]}),
            Some("axes[0].values"),
            &[],
        ),
        (
            json!({"axes": [
            {"name": "a", "target": {"parameter": "m.a"}, "values": [1]},
            {"name": "a2", "target": {"parameter": "m.a"}, "values": [2]}]}),
            Some("axes[1].target"),
            &["same variable"],
        ),
        (
            json!({"axes": [
            {"name": "u1", "target": {"signal": "m.u"}, "values": [1]},
            {"name": "u2", "target": {"signal": "m.u", "rows": [0]}, "values": [2]}]}),
            None,
            &["same variable"],
        ),
        (
            json!({"axes": [
            {"name": "a", "target": {"parameter": "m.a"}, "values": [1, 2]},
            {"name": "b", "target": {"parameter": "m.b"}, "values": [1, 2, 3]}],
            "combine": {"zip": ["a", "b"]}}),
            Some("combine.zip"),
            &["2 and 3"],
        ),
        (
            json!({"axes": [
            {"name": "a", "target": {"parameter": "m.a"}, "values": [1, 2]},
            {"name": "b", "target": {"parameter": "m.b"}, "values": [1, 2]}],
            "combine": {"product": ["a"]}}),
            None,
            &["\"b\" is not used"],
        ),
        (
            json!({"axes": [{"name": "s", "target": {"parameter": "m.seed"}, "values": [1, 2.5]}]}),
            Some("axes[0].target"),
            &["point 1", "2.5", "whole number"],
        ),
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1]}],
            "collect": [{"name": "f", "pointer": "/metrics/ff"}]}),
            Some("collect[0].pointer"),
            &["/metrics/ff", "nearest keys there: f"],
        ),
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1]}],
            "objectives": [{"name": "o", "expr": "f + gg"}]}),
            Some("objectives[0].expr"),
            &["\"gg\"", "nearest: g"],
        ),
        (json!({"axes": []}), Some("axes"), &[]),
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.a", "start": "m.a"},
            "values": [1]}]}),
            Some("axes[0].target"),
            &["needs exactly one of `parameter`, `start`, `signal`, `delay`, `stop_time`, `pointer`"],
        ),
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1],
            "range": {"from": 0, "to": 1, "count": 2}}]}),
            Some("axes[0]"),
            &["axis \"a\" needs exactly one of `values`, `range`, `uniform`, `normal`, \
               `lognormal`, `seeds`, `latin_hypercube`"],
        ),
        (
            json!({"axes": [{"name": "1a", "target": {"parameter": "m.a"}, "values": [1]}]}),
            Some("axes[0].name"),
            &["\"1a\" is not a name (letters, digits, '_')"],
        ),
        (
            json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1]}],
            "collect": [{"name": "f", "pointer": "/metrics/f"}],
            "objectives": [{"name": "f", "expr": "2 * f"}]}),
            Some("objectives[0].name"),
            &["\"f\" is not a new name (letters, digits, '_')"],
        ),
    ];
    for (body, field, needles) in cases {
        let e = load_err(body);
        if let Some(field) = field {
            assert_eq!(e.field, field, "{e}");
        }
        assert!(needles.iter().all(|n| e.message.contains(n)), "{e}");
    }
}

#[test]
fn an_unwritable_output_folder_is_bad_input() {
    let (d, _, m, study) = product_study("unwritable");
    let blocker = d.join("file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let e = engine::run_sweep(&study, &m, &opts(&blocker.join("out"), 1), None).unwrap_err();
    assert_eq!(e.exit_code(), sweep::EXIT_BAD_INPUT);
    assert!(e.to_string().contains("cannot be created"), "{e}");
    assert!(m.calls.lock().unwrap().is_empty(), "a point ran");
}

#[test]
fn keep_runs_keeps_each_runs_files() {
    let d = tmp("keep");
    let f = write_sweep(
        &d,
        json!({"axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1, 2]}]}),
    );
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    let mut o = opts(&d.join("out"), 1);
    engine::run_sweep(&study, &m, &o, None).unwrap();
    assert!(!d.join("out/runs").exists());
    o.out = d.join("kept");
    o.keep_runs = true;
    engine::run_sweep(&study, &m, &o, None).unwrap();
    assert!(d.join("kept/runs/1/summary.json").exists());
}

fn tune_file(d: &Path) -> PathBuf {
    write_sweep(
        d,
        json!({"tune": {"objective": "f", "population": 10, "generations": 12, "parameters": [
        {"name": "a", "target": {"parameter": "m.a"}, "low": -10, "high": 10},
        {"name": "b", "target": {"parameter": "m.b"}, "low": 0.01, "high": 100, "scale": "log"}]}}),
    )
}

/// The tuned objective is f = (a-3)^2 + (b+1)^2 over b >= 0.01: the minimum is f = 1.0201
/// at a = 3, b = 0.01. `best` is within `da` of that a, below `b_max` and `f_max`.
fn assert_near_the_minimum(best: &sweep::engine::Record, da: f64, b_max: f64, f_max: f64) {
    let v = sweep::tune::record_values(best);
    assert!((v[0] - 3.0).abs() < da, "{v:?}");
    assert!(v[1] < b_max, "{v:?}");
    assert!(best.objective.unwrap() < f_max, "{best:?}");
}

#[test]
fn tune_finds_the_minimum_deterministically_and_resumes() {
    let d = tmp("tune");
    let f = tune_file(&d);
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    let o1 = sweep::tune::run_tune(&study, &m, &opts(&d.join("t1"), 1)).unwrap();
    assert_eq!(o1.evaluations, 130);
    let best = o1.best.clone().unwrap();
    assert_near_the_minimum(&best, 0.3, 0.2, 1.2);
    let m3 = Mock::default();
    let o3 = sweep::tune::run_tune(&study, &m3, &opts(&d.join("t3"), 3)).unwrap();
    assert_eq!(o3.best.unwrap().params_bits, best.params_bits);
    assert_eq!(
        std::fs::read(d.join("t1/results.csv")).unwrap(),
        std::fs::read(d.join("t3/results.csv")).unwrap()
    );
    // The fragment names the FMU and the tuned parameters only.
    let frag: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("t1/best.json")).unwrap()).unwrap();
    assert_eq!(frag["scenario_fragment"]["fmus"][0]["name"], json!("m"));
    assert_eq!(
        frag["scenario_fragment"]["fmus"][0]["parameters"]["a"]
            .as_f64()
            .unwrap()
            .to_bits(),
        sweep::tune::record_values(&best)[0].to_bits()
    );
    assert!(frag["scenario_fragment"].get("signals").is_none());
    // Resume: delete the last 40 records; only those run again.
    for i in 90..130 {
        std::fs::remove_file(d.join(format!("t1/points/{i}.json"))).unwrap();
    }
    let m4 = Mock::default();
    let o4 = sweep::tune::run_tune(&study, &m4, &opts(&d.join("t1"), 2)).unwrap();
    assert_eq!(o4.resumed, 90);
    assert_eq!(m4.calls.lock().unwrap().values().sum::<usize>(), 40);
    assert_eq!(
        std::fs::read(d.join("t1/results.csv")).unwrap(),
        std::fs::read(d.join("t3/results.csv")).unwrap()
    );
}

#[test]
fn tune_rounds_integer_targets_and_records_them_as_integers() {
    let d = tmp("tune-int");
    let f = write_sweep(
        &d,
        json!({"collect": [{"name": "f", "pointer": "/metrics/f"}, {"name": "k", "pointer": "/metrics/k"}],
        "objectives": [{"name": "fk", "expr": "f + 10 * k"}],
        "tune": {"objective": "fk", "population": 8, "generations": 8, "parameters": [
        {"name": "a", "target": {"parameter": "m.a"}, "low": -10, "high": 10},
        {"name": "n", "target": {"parameter": "m.n"}, "low": 1, "high": 30, "scale": "log"}]}}),
    );
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    let o = sweep::tune::run_tune(&study, &m, &opts(&d.join("t"), 2)).unwrap();
    // Every run got a JSON integer (the mock fails otherwise).
    assert_eq!(o.failed, 0);
    let best = o.best.unwrap();
    let v = sweep::tune::record_values(&best);
    assert_eq!(v[1], 4.0, "{v:?}");
    let csv = std::fs::read_to_string(d.join("t/results.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = head.iter().position(|h| *h == "n").unwrap();
    let mut seen = std::collections::BTreeSet::new();
    for line in csv.lines().skip(1) {
        let cell = line.split(',').nth(col).unwrap();
        let n: i64 = cell
            .parse()
            .unwrap_or_else(|_| panic!("n cell {cell:?} is not an integer"));
        assert!((1..=30).contains(&n), "{n}");
        seen.insert(n);
    }
    // The swarm searched more than one value.
    assert!(seen.len() > 3, "{seen:?}");
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("t/best.json")).unwrap()).unwrap();
    assert_eq!(doc["values"]["n"], json!(4));
    assert_eq!(
        doc["scenario_fragment"]["fmus"][0]["parameters"]["n"],
        json!(4)
    );
    // Fractional bounds on an Integer target are refused.
    let bad = write_sweep(
        &d.join("bad"),
        json!({"tune": {"objective": "f", "parameters": [
        {"name": "n", "target": {"parameter": "m.n"}, "low": 1.5, "high": 30}]}}),
    );
    let e = Study::load(&bad, &m).unwrap_err().to_string();
    assert!(e.contains("whole numbers") && e.contains("1.5"), "{e}");
}

#[test]
fn cases_run_every_point_in_each_scenario_and_collect_by_case() {
    let d = tmp("cases");
    std::fs::create_dir_all(&d).unwrap();
    // Case "shifted": b starts at 10 in its own base; the axis writes a only, so f differs
    // by the base's b: f(a, 0) = (a-3)^2 + 1, f(a, 10) = (a-3)^2 + 121.
    std::fs::write(
        d.join("shifted.json"),
        BASE.replace("\"b\": 0.0", "\"b\": 10.0"),
    )
    .unwrap();
    let f = write_sweep(
        &d,
        json!({
            "cases": [{"name": "plain", "base": "base.json"}, {"name": "shifted", "base": "shifted.json"}],
            "axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1, 3]}],
            "collect": [{"name": "f_plain", "case": "plain", "pointer": "/metrics/f"},
                        {"name": "f_shifted", "case": "shifted", "pointer": "/metrics/f"}],
            "objectives": [{"name": "both", "expr": "f_plain + f_shifted"}]
        }),
    );
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    let o = engine::run_sweep(&study, &m, &opts(&d.join("out"), 1), None).unwrap();
    assert_eq!((o.total, o.failed), (2, 0));
    let text = std::fs::read_to_string(d.join("out/results.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "index,a,f_plain,f_shifted,both,status,reason");
    assert_eq!(lines[1], "0,1,5,125,130,ok,");
    assert_eq!(lines[2], "1,3,1,121,122,ok,");
    // Each case ran once per point (the base itself is not run).
    let calls = m.calls.lock().unwrap();
    assert_eq!(calls.get("1,0,null"), Some(&1));
    assert_eq!(calls.get("1,10,null"), Some(&1));
    // A collect entry without its case, or naming no case, is refused by field.
    for (collect, want) in [
        (
            json!([{"name": "x", "pointer": "/metrics/f"}]),
            "collect[0].case",
        ),
        (
            json!([{"name": "x", "case": "nope", "pointer": "/metrics/f"}]),
            "collect[0].case",
        ),
    ] {
        let f = write_sweep(
            &d,
            json!({"cases": [{"name": "plain", "base": "base.json"}],
                   "axes": [{"name": "a", "target": {"parameter": "m.a"}, "values": [1]}],
                   "collect": collect, "objectives": []}),
        );
        let e = Study::load(&f, &m).unwrap_err().to_string();
        assert!(e.contains(want), "{e}");
    }
}

fn pattern_file(d: &Path, evaluations: usize) -> PathBuf {
    write_sweep(
        d,
        json!({"tune": {"objective": "f", "method": "pattern", "evaluations": evaluations, "parameters": [
        {"name": "a", "target": {"parameter": "m.a"}, "low": -10, "high": 10, "start": -8},
        {"name": "b", "target": {"parameter": "m.b"}, "low": 0.01, "high": 100, "scale": "log", "start": 50}]}}),
    )
}

fn rows(csv: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            head.iter()
                .cloned()
                .zip(l.split(',').map(String::from))
                .collect()
        })
        .collect()
}

#[test]
fn pattern_tune_starts_at_start_polls_each_parameter_and_converges() {
    let d = tmp("pattern");
    let f = pattern_file(&d, 200);
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    let o1 = sweep::tune::run_tune(&study, &m, &opts(&d.join("t1"), 1)).unwrap();
    assert!(o1.stopped.contains("min_step"), "{}", o1.stopped);
    let n = o1.evaluations;
    assert!((40..200).contains(&n), "{n}");
    let r = rows(&d.join("t1/results.csv"));
    // Evaluation 0 is the start; generation 1 polls a +- 5 (a quarter of its range) and
    // b by a quarter of its log range, clamped to the bounds.
    let num = |i: usize, c: &str| r[i][c].parse::<f64>().unwrap();
    assert_eq!((num(0, "a"), num(0, "b")), (-8.0, 50.0));
    assert_eq!((num(1, "a"), num(1, "b")), (-3.0, 50.0));
    assert_eq!((num(2, "a"), num(2, "b")), (-10.0, 50.0));
    let up = (50f64.ln() + 0.25 * (100f64.ln() - 0.01f64.ln()))
        .exp()
        .min(100.0);
    assert_eq!(num(3, "b"), up);
    assert!((num(4, "b") - 50.0 * (-0.25 * 1e4f64.ln()).exp()).abs() < 1e-9);
    let best = o1.best.clone().unwrap();
    assert_near_the_minimum(&best, 0.05, 0.02, 1.03);
    // Same bits for any --jobs, and a resumed tune runs only what is missing.
    let m3 = Mock::default();
    sweep::tune::run_tune(&study, &m3, &opts(&d.join("t3"), 3)).unwrap();
    let csv = |p: &str| std::fs::read(d.join(p)).unwrap();
    assert_eq!(csv("t1/results.csv"), csv("t3/results.csv"));
    for i in 30..n {
        std::fs::remove_file(d.join(format!("t1/points/{i}.json"))).unwrap();
    }
    let m4 = Mock::default();
    let o4 = sweep::tune::run_tune(&study, &m4, &opts(&d.join("t1"), 2)).unwrap();
    assert_eq!(o4.resumed, 30);
    assert_eq!(m4.calls.lock().unwrap().values().sum::<usize>(), n - 30);
    assert_eq!(csv("t1/results.csv"), csv("t3/results.csv"));
    // A budget is a hard limit, also inside a generation (polls beyond it are not run).
    let short = Study::load(&pattern_file(&d.join("short"), 7), &m).unwrap();
    let o = sweep::tune::run_tune(&short, &m, &opts(&d.join("t7"), 2)).unwrap();
    assert_eq!(o.evaluations, 7);
    assert!(o.stopped.contains("budget of 7"), "{}", o.stopped);
}

#[test]
fn pattern_tune_on_an_integer_stops_when_its_steps_converge() {
    let d = tmp("pattern-int");
    let f = write_sweep(
        &d,
        json!({"collect": [{"name": "f", "pointer": "/metrics/f"}, {"name": "g", "pointer": "/metrics/g"}, {"name": "k", "pointer": "/metrics/k"}],
        "objectives": [],
        "tune": {"objective": "k", "method": "pattern", "evaluations": 1000, "parameters": [
        {"name": "n", "target": {"parameter": "m.n"}, "low": 1, "high": 30, "start": 25}]}}),
    );
    let m = Mock::default();
    let study = Study::load(&f, &m).unwrap();
    let o = sweep::tune::run_tune(&study, &m, &opts(&d.join("t"), 2)).unwrap();
    assert_eq!(o.failed, 0);
    let v = sweep::tune::record_values(o.best.as_ref().unwrap());
    assert_eq!(v, vec![4.0]);
    assert!(o.stopped.contains("min_step"), "{}", o.stopped);
    // Polls that round to a value already seen in their generation are not run.
    assert!(o.evaluations < 40, "{}", o.evaluations);
    let r = rows(&d.join("t/results.csv"));
    let mut per_gen: BTreeMap<(String, String), usize> = BTreeMap::new();
    for row in &r {
        *per_gen
            .entry((row["generation"].clone(), row["n"].clone()))
            .or_default() += 1;
    }
    assert!(per_gen.values().all(|&c| c == 1), "{per_gen:?}");
}

#[test]
fn tune_method_settings_are_checked_before_any_run() {
    let d = tmp("pattern-bad");
    let m = Mock::default();
    let load = |dir: &str, tune: Value| {
        let f = write_sweep(&d.join(dir), json!({ "tune": tune }));
        Study::load(&f, &m).unwrap_err().to_string()
    };
    let p = |extra: Value| {
        let mut a = json!({"name": "a", "target": {"parameter": "m.a"}, "low": -10, "high": 10});
        for (k, v) in extra.as_object().unwrap() {
            a[k] = v.clone();
        }
        a
    };
    let e = load(
        "outside",
        json!({"objective": "f", "method": "pattern", "parameters": [p(json!({"start": 12}))]}),
    );
    assert!(
        e.contains("tune.parameters[0].start") && e.contains("12") && e.contains("[-10, 10]"),
        "{e}"
    );
    let e = load(
        "mixed",
        json!({"objective": "f", "method": "pattern", "population": 8, "parameters": [p(json!({}))]}),
    );
    assert!(
        e.contains("tune.population") && e.contains("particle_swarm"),
        "{e}"
    );
    let e = load(
        "swarm-start",
        json!({"objective": "f", "parameters": [p(json!({"start": 1}))]}),
    );
    assert!(
        e.contains("tune.parameters[0].start") && e.contains("pattern"),
        "{e}"
    );
    let e = load(
        "step",
        json!({"objective": "f", "method": "pattern", "step": 1.5, "parameters": [p(json!({}))]}),
    );
    assert!(e.contains("tune.step") && e.contains("1.5"), "{e}");
    let e = load(
        "method",
        json!({"objective": "f", "method": "simplex", "parameters": [p(json!({}))]}),
    );
    assert!(e.contains("tune.method") && e.contains("simplex"), "{e}");
}

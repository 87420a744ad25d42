//! Issue 16 (D5-D9): what the master does after a refused value or an early failure, on
//! mock slaves: the exit code of a refused value, the FMI state machine after a failure,
//! and the result folder it leaves.

use cosim::run::{run_loaded, Options, RunOutcome};
use cosim::testing::MockProbe;
use cosim::{LoadedScenario, RunError};
use std::path::{Path, PathBuf};

fn out_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-safety-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn load(text: &str) -> LoadedScenario {
    LoadedScenario::parse(text, Path::new("/scenarios/test.json")).unwrap()
}

/// `text` run on mock slaves with `opts`: the outcome and the slaves' probes.
fn run_mock(text: &str, opts: &Options) -> (Result<RunOutcome, RunError>, Vec<MockProbe>) {
    let sc = load(text);
    let (slaves, probes) = cosim::testing::scenario_mocks(&sc);
    (run_loaded(&sc, slaves, opts), probes)
}

/// `text` run on mock slaves into `out` completed.
fn completes(text: &str, out: &Path) -> bool {
    run_mock(text, &Options::quiet(out)).0.unwrap().complete
}

const TWO: &str = r#"{
  "fmus": [
    {"name": "src", "path": "gain", "parameters": {"k": 2.0}},
    {"name": "acc", "path": "integrator", "parameters": {"k": 1.0}, "start": {"x": 1.0}}
  ],
  "stop_time": 0.1, "step": 0.001,
  "coupling": {"scheme": "gauss-seidel", "order": ["src", "acc"]},
  "connections": [{"from": "src.y", "to": "acc.u"}],
  "signals": [{"to": "src.u", "table": [[0, 0], [0.05, 0.25]], "interpolation": "step"}]
}"#;

fn no_violations(probes: &[MockProbe]) {
    for p in probes {
        let p = p.lock().unwrap();
        assert!(p.violations.is_empty(), "{:?}", p.violations);
    }
}

/// `text` fails as bad input (exit 2) with no FMI violation and no instance terminated.
fn bad_input_terminates_nothing(text: &str, out: &str) {
    let (o, probes) = run_mock(text, &Options::quiet(out_dir(out)));
    let o = o.unwrap();
    assert_eq!(o.exit_code(), 2, "{:?}", o.failure);
    no_violations(&probes);
    for p in &probes {
        assert!(!p.lock().unwrap().terminated);
    }
}

/// D8: a parameter refused before initialization leaves every instance instantiated;
/// only fmi2FreeInstance is legal then, never fmi2Terminate.
#[test]
fn refused_parameter_terminates_no_instance_in_the_instantiated_state() {
    bad_input_terminates_nothing(&TWO.replace(r#""k": 2.0"#, r#""k": -5000.0"#), "d8-param");
}

/// D8: a start input refused in initialization mode: nobody left initialization mode.
#[test]
fn refused_start_input_terminates_no_instance_in_initialization_mode() {
    bad_input_terminates_nothing(
        &TWO.replace(r#""x": 1.0"#, r#""x": 1.0, "u2": -5000.0"#),
        "d8-init",
    );
}

/// D7: a signal value the FMU refuses when it is set is bad input (exit 2), at t = 0 in
/// initialization mode as well as later in step mode.
#[test]
fn refused_signal_value_is_bad_input_at_t0_and_later() {
    for (table, time) in [
        ("[[0, -3000], [1, -3000]]", 0.0),
        ("[[0, 0], [0.05, -3000]]", 0.05),
    ] {
        let text = TWO.replace("[[0, 0], [0.05, 0.25]]", table);
        let (o, probes) = run_mock(&text, &Options::quiet(out_dir("d7")));
        let o = o.unwrap();
        let e = o.failure.as_ref().expect("the run fails");
        assert_eq!(o.exit_code(), 2, "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("'src'") && msg.contains("fmi2SetReal"),
            "{msg}"
        );
        assert!(msg.contains(&format!("t = {time} s")), "{msg}");
        assert_eq!(o.summary["exit_code"], 2);
        no_violations(&probes);
    }
}

/// D7: a value another FMU sends over a connection and the receiver refuses is a failed
/// simulation (exit 3): the user wrote nothing wrong.
#[test]
fn refused_connected_value_is_a_failed_simulation() {
    // src.y = k*u = 2 * -600 = -1200, refused by acc.u.
    let text = TWO.replace("[[0, 0], [0.05, 0.25]]", "[[0, 0], [0.05, -600]]");
    let (o, probes) = run_mock(&text, &Options::quiet(out_dir("d7-conn")));
    let o = o.unwrap();
    let e = o.failure.as_ref().expect("the run fails");
    assert_eq!(o.exit_code(), 3, "{e}");
    assert!(e.to_string().contains("'acc'"), "{e}");
    no_violations(&probes);
}

fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The folder `out_dir` lives in, holding nothing but `out_dir` (so a staging folder
/// left behind shows).
fn fresh_parent(name: &str) -> PathBuf {
    let parent = out_dir(name);
    std::fs::create_dir_all(&parent).unwrap();
    parent.join("results")
}

/// D6: a run that fails before its first row (a refused parameter) leaves the earlier
/// results exactly as they were, and no temporary folder.
#[test]
fn failure_before_the_first_row_keeps_the_earlier_results() {
    let out = fresh_parent("d6");
    let (o, _) = run_mock(TWO, &Options::quiet(&out));
    let o = o.unwrap();
    assert!(o.complete);
    let before: Vec<(String, Vec<u8>)> = listing(&out)
        .into_iter()
        .map(|f| (f.clone(), std::fs::read(out.join(&f)).unwrap()))
        .collect();
    assert_eq!(
        before.len(),
        4,
        "the marker, src.csv, acc.csv, summary.json"
    );

    let (o, _) = run_mock(
        &TWO.replace(r#""k": 2.0"#, r#""k": -5000.0"#),
        &Options::quiet(&out),
    );
    let o = o.unwrap();
    assert_eq!(o.exit_code(), 2);
    assert!(o.csv_files.is_empty());
    let after: Vec<(String, Vec<u8>)> = listing(&out)
        .into_iter()
        .map(|f| (f.clone(), std::fs::read(out.join(&f)).unwrap()))
        .collect();
    assert_eq!(before, after);
    assert_eq!(listing(out.parent().unwrap()), vec!["results"]);
}

/// D6: with no earlier results, a run without a row creates no folder at all.
#[test]
fn failure_before_the_first_row_creates_nothing() {
    let out = fresh_parent("d6-new");
    let (o, _) = run_mock(
        &TWO.replace(r#""k": 2.0"#, r#""k": -5000.0"#),
        &Options::quiet(&out),
    );
    let o = o.unwrap();
    assert_eq!(o.exit_code(), 2);
    assert!(listing(out.parent().unwrap()).is_empty());
}

/// D9: new results replace the folder as a whole: a file of the earlier run (the CSV of
/// an FMU the new run does not have) does not survive; an incomplete run with rows
/// replaces it too.
#[test]
fn new_results_replace_the_folder_as_a_whole() {
    let out = fresh_parent("d9");
    let three = TWO
        .replace(
            r#"  ],
  "stop_time""#,
            r#"  ,{"name": "extra", "path": "gain"}],
  "stop_time""#,
        )
        .replace(r#"["src", "acc"]"#, r#"["src", "acc", "extra"]"#);
    assert!(completes(&three, &out));
    assert!(out.join("extra.csv").is_file());

    let (o, _) = run_mock(
        &TWO.replace(r#""path": "integrator""#, r#""path": "gain-fail@0.05""#),
        &Options::quiet(&out),
    );
    let o = o.unwrap();
    assert_eq!(o.exit_code(), 3);
    assert_eq!(
        listing(&out),
        vec![".mrd-aas-run", "acc.csv", "src.csv", "summary.json"]
    );
    assert_eq!(listing(out.parent().unwrap()), vec!["results"]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["complete"], false);
}

/// D5: fmi2Warning is counted per FMU in summary.json; `strict` turns a completed run with
/// warnings into exit 4 (results written); without warnings strict changes nothing.
#[test]
fn warnings_are_counted_and_strict_fails_the_run() {
    // src.u = 5000 from t = 0.05: clamped (a warning) at each of the 50 steps from there;
    // so is acc.u = src.y = 2000.
    let text = TWO.replace("[[0, 0], [0.05, 0.25]]", "[[0, 0], [0.05, 5000]]");
    for strict in [false, true] {
        let dir = out_dir(&format!("d5-{strict}"));
        let mut opts = Options::quiet(&dir);
        opts.strict = strict;
        let (o, probes) = run_mock(&text, &opts);
        let o = o.unwrap();
        assert!(o.complete);
        assert_eq!(o.warnings, 100);
        assert_eq!(o.exit_code(), if strict { 4 } else { 0 });
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["warnings"], 100);
        assert_eq!(s["exit_code"], if strict { 4 } else { 0 });
        assert_eq!(s["fmus"][0]["name"], "src");
        assert_eq!(s["fmus"][0]["warnings"], 50);
        assert_eq!(s["fmus"][1]["warnings"], 50);
        assert!(dir.join("src.csv").is_file());
        no_violations(&probes);
    }
    let mut opts = Options::quiet(out_dir("d5-clean"));
    opts.strict = true;
    let o = run_mock(TWO, &opts).0.unwrap();
    assert_eq!((o.warnings, o.exit_code()), (0, 0));
}

/// Every file under `dir` (relative path, contents), sorted: a folder's exact state.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                v.push((rel + "/", Vec::new()));
                stack.push(p);
            } else {
                v.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    v.sort();
    v
}

fn refused(out: &Path) -> String {
    let (e, probes) = run_mock(TWO, &Options::quiet(out));
    let e = e.unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    // Refused before the run started.
    for p in &probes {
        let p = p.lock().unwrap();
        assert!(p.steps.is_empty() && p.sets == 0 && !p.terminated);
    }
    e.to_string()
}

/// A user's own folder given as --out (files and a subfolder, no marker) is refused with
/// exit 2 naming the folder and its files, and survives byte for byte; nothing is left
/// beside it.
#[test]
fn a_folder_of_the_users_own_files_is_refused_and_kept() {
    let out = fresh_parent("foreign");
    std::fs::create_dir_all(out.join("thesis")).unwrap();
    std::fs::write(out.join("notes.txt"), "my notes\n").unwrap();
    std::fs::write(out.join("thesis").join("ch1.tex"), [0u8, 1, 2, 255]).unwrap();
    // Looks like results but is not: a CSV with no summary naming it.
    std::fs::write(out.join("plant.csv"), "time,x\n0,1\n").unwrap();
    let before = tree(&out);
    let msg = refused(&out);
    assert!(msg.contains(&out.display().to_string()), "{msg}");
    assert!(
        msg.contains("notes.txt") && msg.contains("thesis/"),
        "{msg}"
    );
    assert!(msg.contains("nothing was run or changed"), "{msg}");
    assert_eq!(tree(&out), before);
    assert_eq!(listing(out.parent().unwrap()), vec!["results"]);
}

/// A file the user added to an earlier result folder is not the harness's to delete:
/// the folder is refused as it is; without that file it is replaced.
#[test]
fn a_result_folder_with_an_added_file_is_refused() {
    let out = fresh_parent("added");
    assert!(completes(TWO, &out));
    std::fs::write(out.join("plot.png"), b"\x89PNG").unwrap();
    let before = tree(&out);
    let msg = refused(&out);
    assert!(
        msg.contains("earlier run") && msg.contains("plot.png"),
        "{msg}"
    );
    assert_eq!(tree(&out), before);
    std::fs::remove_file(out.join("plot.png")).unwrap();
    assert!(completes(TWO, &out));
}

/// The marker lists exactly the result set, extra files of the caller included (the
/// study's scenario.json), and a marked folder is replaced by the next run.
#[test]
fn the_marker_lists_the_result_set_and_lets_the_next_run_replace_it() {
    let out = fresh_parent("marker");
    let mut opts = Options::quiet(&out);
    opts.extra_files
        .push(("scenario.json".into(), "{}\n".into()));
    assert!(run_mock(TWO, &opts).0.unwrap().complete);
    let marker: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join(".mrd-aas-run")).unwrap()).unwrap();
    assert_eq!(
        marker["files"],
        serde_json::json!(["acc.csv", "scenario.json", "src.csv", "summary.json"])
    );
    assert_eq!(
        std::fs::read_to_string(out.join("scenario.json")).unwrap(),
        "{}\n"
    );
    // The next run (no extra file) replaces it: scenario.json goes with the old set.
    assert!(completes(&TWO.replace(r#""k": 2.0"#, r#""k": 3.0"#), &out));
    assert_eq!(
        listing(&out),
        vec![".mrd-aas-run", "acc.csv", "src.csv", "summary.json"]
    );
    assert!(std::fs::read_to_string(out.join("summary.json"))
        .unwrap()
        .contains("3.0"));
}

/// A result folder written before the marker existed (summary.json naming its CSVs, and
/// scenario.json) is replaced; the same with one more file is refused.
#[test]
fn a_result_folder_from_before_the_marker_is_replaced() {
    let out = fresh_parent("legacy");
    let write_legacy = |extra: bool| {
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        for f in ["plant.csv", "controller.csv"] {
            std::fs::write(out.join(f), "time,x\n0,1\n").unwrap();
        }
        std::fs::write(out.join("scenario.json"), "{}").unwrap();
        std::fs::write(
            out.join("summary.json"),
            r#"{"complete": true, "files": {"plant": "plant.csv", "controller": "controller.csv"}}"#,
        )
        .unwrap();
        if extra {
            std::fs::write(out.join("mine.csv"), "1,2\n").unwrap();
        }
    };
    write_legacy(true);
    let before = tree(&out);
    let msg = refused(&out);
    assert!(
        msg.contains("mine.csv") && !msg.contains("plant.csv"),
        "{msg}"
    );
    assert_eq!(tree(&out), before);

    write_legacy(false);
    assert!(completes(TWO, &out));
    assert_eq!(
        listing(&out),
        vec![".mrd-aas-run", "acc.csv", "src.csv", "summary.json"]
    );
}

/// An empty folder is used; a file given as --out is refused (exit 2) and kept.
#[test]
fn an_empty_folder_is_used_and_a_file_is_refused() {
    let out = fresh_parent("empty");
    std::fs::create_dir_all(&out).unwrap();
    assert!(completes(TWO, &out));

    let file = fresh_parent("file");
    std::fs::write(&file, "data").unwrap();
    let msg = refused(&file);
    assert!(msg.contains("is a file"), "{msg}");
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "data");
}

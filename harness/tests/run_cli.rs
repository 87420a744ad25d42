//! `harness run` end to end on the project's FMUs (issue 16, D6, D7, D10): exit codes, the
//! messages of bad input, and the result folder after a failure.

mod common;
use common::{harness, root, scratch, shipped_scenario};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    scratch("harness-run-cli", name)
}

/// `table3_adaptive_flat.json` with `edit` applied, written into `dir` (FMU paths made
/// absolute).
fn scenario(dir: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    let text = shipped_scenario("table3_adaptive_flat", "mrd_aas_plant");
    let p = dir.join("s.json");
    std::fs::write(&p, edit(text)).unwrap();
    p
}

fn run(args: &[&str]) -> (i32, String) {
    harness("run", args)
}

/// `harness run` on the scenario edited by `edit`, then `args`: exit 2 (bad input) with a
/// message holding every needle; the message.
fn bad_input(
    dir: &Path,
    edit: impl Fn(String) -> String,
    args: &[&str],
    needles: &[&str],
) -> String {
    let s = scenario(dir, edit);
    let (code, msg) = run(&[&[s.to_str().unwrap()], args].concat());
    assert_eq!(code, 2, "{msg}");
    assert!(needles.iter().all(|n| msg.contains(n)), "{msg}");
    msg
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn negative_stop_time_reaches_the_range_check() {
    let d = tmp("neg");
    let needles = ["--stop-time", "-1 is not within"];
    bad_input(&d, |t| t, &["--stop-time", "-1", "-q"], &needles);
}

#[test]
fn a_directory_as_the_fmu_is_called_a_directory() {
    let d = tmp("dir");
    let fmu_dir = d.join("plant.fmu");
    std::fs::create_dir_all(&fmu_dir).unwrap();
    let plant = root().join("target/fmu/mrd_aas_plant.fmu");
    let msg = bad_input(
        &d,
        |t| t.replacen(&plant.display().to_string(), fmu_dir.to_str().unwrap(), 1),
        &["-q", "--out", d.join("o").to_str().unwrap()],
        &["is a directory"],
    );
    assert!(!msg.contains("does not exist"), "{msg}");
}

#[test]
fn nan_in_a_table_is_named() {
    let d = tmp("nan");
    let nan = |t: String| t.replace("[5, 0.05]", "[5, NaN]");
    bad_input(&d, nan, &["-q"], &["`NaN`", "signals[1].table"]);
}

/// D7: a mass signal the plant refuses at t = 0 is bad input.
#[test]
fn a_refused_mass_signal_is_exit_2() {
    let d = tmp("mass");
    let msg = bad_input(
        &d,
        |t| t.replace("\"value\": 300.0", "\"value\": -300.0"),
        &[
            "-q",
            "--stop-time",
            "0.05",
            "--out",
            d.join("o").to_str().unwrap(),
        ],
        &[],
    );
    assert!(msg.contains("m_s") || msg.contains("fmi2SetReal"), "{msg}");
}

/// D6: refused parameters leave the earlier results as they were, and no temporary folder.
#[test]
fn a_refused_parameter_keeps_the_earlier_results() {
    let d = tmp("keep");
    let out = d.join("o");
    let good = scenario(&d, |t| t);
    let args = ["-q", "--stop-time", "0.05", "--out", out.to_str().unwrap()];
    let (code, msg) = run(&[&[good.to_str().unwrap()][..], &args].concat());
    assert_eq!(code, 0, "{msg}");
    let before = files(&out);
    assert!(before.iter().any(|(f, _)| f == "controller.csv"));
    for (from, to) in [
        ("\"road_class\": \"flat\"", "\"road_class\": \"Z\""),
        ("\"law\": \"adaptive\"", "\"law\": \"foo\""),
        ("\"v\": 40.0", "\"v\": 40.0, \"m_u\": -30.0"),
    ] {
        let bad = scenario(&d, |t| t.replace(from, to));
        let (code, msg) = run(&[&[bad.to_str().unwrap()][..], &args].concat());
        assert_eq!(code, 2, "{to}: {msg}");
        assert_eq!(files(&out), before, "{to}");
        let mut names: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, vec!["o", "s.json"], "{to}");
    }
}

fn summary(out: &Path) -> String {
    std::fs::read_to_string(out.join("summary.json")).unwrap()
}

/// D5: a deflating duty of 1e6 (clamped by the plant, fmi2Warning at every step) shows on
/// stderr (the first lines, then a count), is counted in summary.json, and fails the run
/// under --strict (exit 4, results written); --fmu-log off silences the echo.
#[test]
fn fmu_warnings_are_shown_counted_and_fail_a_strict_run() {
    let d = tmp("warn");
    let out = d.join("o");
    // The signal replaces the controller's connection to duty_deflate.
    let s = scenario(&d, |t| {
        let conn = "    {\n      \"from\": \"controller.duty_deflate\",\n      \"to\": \"plant.duty_deflate\"\n    },\n";
        assert!(t.contains(conn));
        t.replace(conn, "").replace(
            "\"value\": 300.0",
            "\"value\": 300.0 }, { \"to\": \"plant.duty_deflate\", \"value\": 1e6",
        )
    });
    let (s, o) = (s.to_str().unwrap(), out.to_str().unwrap());
    let (code, msg) = run(&[s, "--stop-time", "0.05", "--out", o]);
    assert_eq!(code, 0, "{msg}");
    assert_eq!(msg.matches("[plant] WARN").count(), 5, "{msg}");
    assert!(msg.contains("clamped to 1"), "{msg}");
    assert!(msg.contains("[plant] 46 more FMU log messages"), "{msg}");
    let sum = summary(&out);
    assert!(sum.contains("\"warnings\": 51"), "{sum}");

    let (code, msg) = run(&[s, "--stop-time", "0.05", "--out", o, "--strict", "-q"]);
    assert_eq!(code, 4, "{msg}");
    assert!(summary(&out).contains("\"exit_code\": 4"));
    assert!(out.join("plant.csv").is_file());

    let (code, msg) = run(&[s, "--stop-time", "0.05", "--out", o, "--fmu-log", "off"]);
    assert_eq!(code, 0, "{msg}");
    assert!(!msg.contains("WARN"), "{msg}");
    let (code, msg) = run(&[s, "--fmu-log", "loud"]);
    assert_eq!(code, 2, "{msg}");
    assert!(msg.contains("loud"), "{msg}");
}

/// D5: the controller's warning that a 400 kg static-balance start was clamped to 380 kg
/// (logged with fmi2OK) is shown and counted; --strict fails on it.
#[test]
fn a_logged_warning_with_ok_status_counts_too() {
    let d = tmp("warn400");
    let out = d.join("o");
    let s = scenario(&d, |t| t.replace("\"value\": 300.0", "\"value\": 400.0"));
    let (s, o) = (s.to_str().unwrap(), out.to_str().unwrap());
    let (code, msg) = run(&[s, "--stop-time", "0.01", "--out", o, "--strict"]);
    assert_eq!(code, 4, "{msg}");
    assert!(
        msg.contains("[controller] WARN") && msg.contains("clamped to 380"),
        "{msg}"
    );
    assert!(summary(&out).contains("\"logged_warnings\": 1"));
}

/// `--out` at a folder of the user's own files (say `--out ~/data`): exit 2 naming the
/// folder and the files, every byte kept; a folder holding a previous run's results is
/// replaced (exit 0).
#[test]
fn out_at_a_users_folder_is_refused_and_a_result_folder_replaced() {
    let d = tmp("foreign");
    let s = scenario(&d, |t| t);
    let data = d.join("data");
    std::fs::create_dir_all(&data).unwrap();
    std::fs::write(data.join("measurements.csv"), "t,z\n0,0.1\n").unwrap();
    std::fs::write(data.join("summary.json"), "{\"mine\": true}\n").unwrap();
    let before = files(&data);
    let args = |out: &Path| {
        let v: Vec<String> = [s.to_str().unwrap(), "-q", "--stop-time", "0.05", "--out"]
            .iter()
            .map(|a| a.to_string())
            .chain([out.display().to_string()])
            .collect();
        v
    };
    let a = args(&data);
    let (code, msg) = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 2, "{msg}");
    assert!(
        msg.contains(&data.display().to_string()) && msg.contains("measurements.csv"),
        "{msg}"
    );
    assert_eq!(files(&data), before);

    let out = d.join("o");
    let a = args(&out);
    let a: Vec<&str> = a.iter().map(String::as_str).collect();
    assert_eq!(run(&a).0, 0);
    let first = files(&out);
    assert!(first.iter().any(|(f, _)| f == ".mrd-aas-run"));
    let (code, msg) = run(&a);
    assert_eq!(code, 0, "{msg}");
    assert_eq!(files(&out), first, "same scenario, same bits");
}

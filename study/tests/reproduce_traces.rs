//! The series `harness reproduce` keeps in memory as a run goes (`traces::Recorder`) are
//! the ones reading the run's CSV files back gives (`Traces::read`), bit for bit, for
//! real, integer and string columns alike. Needs the packaged FMUs
//! (`cargo run -p harness -- package`).

mod support;

use cosim::run::{self as cosim_run, Options};
use cosim::LoadedScenario;
use serde_json::{json, Value};
use study::reproduce::traces::{Recorder, Traces};
use support::require_fmus;

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

#[test]
fn recorded_series_are_the_csv_files_read_back() {
    require_fmus();
    let root = study::package::workspace_root();
    let file = root.join("scenarios").join("table3_adaptive.json");
    let mut s: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    s["stop_time"] = json!(0.5);
    // Reals from both FMUs, an integer and a string parameter.
    s["record"] = json!([
        "plant.z_s",
        "plant.delta",
        "plant.a_s",
        "plant.road_seed",
        "plant.road_class",
        "controller.m_s_hat",
        "controller.duty_inflate",
    ]);
    let sc = LoadedScenario::parse(&serde_json::to_string(&s).unwrap(), &file)
        .unwrap_or_else(|e| panic!("{e}"));
    let dir = std::env::temp_dir().join(format!("reproduce-traces-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let recorder = Recorder::default();
    let handle = recorder.handle();
    let mut observers = study::run::observers(&sc).unwrap();
    observers.push(Box::new(recorder));
    let slaves = cosim_run::load_fmus(&sc).unwrap_or_else(|e| panic!("{e}"));
    let outcome = cosim_run::run_loaded_with(&sc, slaves, &Options::quiet(&dir), observers)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(outcome.complete);
    assert_eq!(outcome.csv_files.len(), 2, "{:?}", outcome.csv_files);
    let kept = handle
        .lock()
        .unwrap()
        .take()
        .expect("the recorder handed its series over");
    let read = Traces::read(&dir, &outcome.csv_files).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(kept.time.len(), 501);
    assert_eq!(kept.time.len(), read.time.len());
    assert!(kept.time.iter().zip(&read.time).all(|(a, b)| same(*a, *b)));
    let keys: Vec<&String> = kept.columns().keys().collect();
    assert_eq!(keys, read.columns().keys().collect::<Vec<_>>());
    assert_eq!(keys.len(), 7, "{keys:?}");
    for (k, v) in kept.columns() {
        let w = read.get(k).unwrap();
        assert_eq!(v.len(), w.len(), "{k}");
        let differ = v.iter().zip(w).filter(|(a, b)| !same(**a, **b)).count();
        assert_eq!(differ, 0, "{k}: {differ} values differ");
    }
    // Something real moved, and the integer and the string read as the CSV has them.
    let z = kept.get("plant.z_s").unwrap();
    assert!(z.iter().any(|x| *x != z[0]));
    assert!(kept
        .get("plant.road_seed")
        .unwrap()
        .iter()
        .all(|x| *x == 1.0));
    assert!(kept
        .get("plant.road_class")
        .unwrap()
        .iter()
        .all(|x| x.is_nan()));
    let _ = std::fs::remove_dir_all(&dir);
}

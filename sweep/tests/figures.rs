//! Figures of a finished sweep (feature `plot`; `cargo test --workspace` has it through
//! the harness): one PNG per metric, of the kind the design axes call for.
#![cfg(feature = "plot")]

use serde_json::{json, Value};
use std::path::Path;
use sweep::engine::{self, Options};
use sweep::{Catalog, FmuVars, Runner, Study, VarInfo, VarType};

struct Mock;

impl Runner for Mock {
    fn describe(&self, _: &Value, _: &Path) -> Result<Catalog, String> {
        let v = |n: &str, t| VarInfo {
            name: n.into(),
            causality: "parameter".into(),
            var_type: t,
        };
        Ok(Catalog {
            fmus: vec![FmuVars {
                name: "m".into(),
                variables: vec![
                    v("a", VarType::Real),
                    v("law", VarType::String),
                    v("seed", VarType::Integer),
                ],
            }],
            summary_shape: json!({"f": 0.0}),
        })
    }
    fn run(&self, s: &Value, _: &Path, _: Option<&Path>) -> Result<Value, String> {
        let p = &s["fmus"][0]["parameters"];
        let a = p["a"].as_f64().unwrap_or(0.0);
        let law = if p["law"] == json!("pi") { 2.0 } else { 1.0 };
        Ok(json!({"f": law * a + (p["seed"].as_u64().unwrap_or(0) % 5) as f64}))
    }
}

fn png_size(p: &Path) -> (u32, u32) {
    let b = std::fs::read(p).unwrap();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is not a PNG",
        p.display()
    );
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

fn run(name: &str, axes: Value) -> (std::path::PathBuf, Vec<std::path::PathBuf>) {
    let d = std::env::temp_dir().join(format!("sweep-fig-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join("s.json");
    let doc = json!({"base": {"fmus": [{"name": "m", "path": "m.fmu"}], "stop_time": 1.0},
        "axes": axes, "collect": [{"name": "f", "pointer": "/f"}], "objectives": [{"name": "g", "expr": "2 * f"}]});
    std::fs::write(&f, doc.to_string()).unwrap();
    let study = Study::load(&f, &Mock).unwrap();
    let out = d.join("out");
    engine::run_sweep(
        &study,
        &Mock,
        &Options {
            jobs: 2,
            out: out.clone(),
            keep_runs: false,
            progress: false,
        },
        None,
    )
    .unwrap();
    let files = sweep::figures::draw(&study, &out).unwrap();
    (out, files)
}

#[test]
fn one_png_per_metric_and_objective_for_each_kind_of_figure() {
    let seeds = json!({"name": "seed", "target": {"parameter": "m.seed"}, "seeds": {"count": 3}});
    let a = json!({"name": "a", "target": {"parameter": "m.a"}, "range": {"from": 1, "to": 4, "count": 4}});
    let law =
        json!({"name": "law", "target": {"parameter": "m.law"}, "values": ["adaptive", "pi"]});
    let mc = json!({"name": "a", "target": {"parameter": "m.a"}, "normal": {"mean": 0, "sd": 1, "count": 30}});
    for (name, axes) in [
        ("line", json!([a, seeds])),
        ("categorical", json!([law, seeds])),
        ("heat", json!([law, a, seeds])),
        ("histogram", json!([mc])),
    ] {
        let (out, files) = run(name, axes);
        let names: Vec<String> = files
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, ["f.png", "g.png"], "{name}");
        for p in &files {
            assert_eq!(p.parent().unwrap(), out.join("figures"));
            assert_eq!(png_size(p), (960, 640), "{name}");
            // A drawn figure, not a blank canvas: a PNG of one colour compresses to < 5 kB.
            assert!(
                std::fs::metadata(p).unwrap().len() > 10_000,
                "{name}: {} looks empty",
                p.display()
            );
        }
    }
}

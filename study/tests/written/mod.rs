//! A written report folder read back (its runs' summaries and derived metrics, the bench
//! results, the summary, the robustness document) and rendered again from a template and
//! a claims table: shared by the report tests, no FMU needed.

use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use study::reproduce::exec::RunData;
use study::reproduce::{numbers, plan, report, traces::Traces};

pub fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A written report folder read back: its summary, bench results and runs.
pub struct Written {
    pub summary: Value,
    pub bench: Value,
    /// `robustness.json`, if the folder has one.
    pub robustness: Option<Value>,
    pub specs: Vec<plan::RunSpec>,
    pub runs: BTreeMap<String, RunData>,
}

pub fn read_written(dir: &Path) -> Written {
    let specs = plan::runs();
    let mut runs = BTreeMap::new();
    for s in &specs {
        let p = |f: &str| dir.join("runs").join(format!("{}.{f}.json", s.name));
        if !p("summary").is_file() {
            continue;
        }
        let data = RunData {
            spec: s.clone(),
            summary: read_json(&p("summary")),
            derived: read_json(&p("derived")),
            traces: Traces::default(),
            dir: PathBuf::new(),
            seconds: 0.0,
        };
        runs.insert(s.name.clone(), data);
    }
    Written {
        summary: read_json(&dir.join("summary.json")),
        bench: read_json(&dir.join("bench.json")),
        robustness: dir
            .join("robustness.json")
            .is_file()
            .then(|| read_json(&dir.join("robustness.json"))),
        specs,
        runs,
    }
}

/// The report of `w` from a template and a claims table, with these figure files.
pub fn render_written(
    w: &Written,
    quick_stop: Option<f64>,
    figures: &[String],
    template: &str,
    claims: &str,
) -> Result<report::Report, String> {
    let sources = numbers::Sources {
        runs: w
            .runs
            .iter()
            .map(|(k, r)| (k.clone(), (&r.summary, &r.derived)))
            .collect(),
        bench: &w.bench,
        robustness: w.robustness.as_ref().unwrap_or(&Value::Null),
    };
    let mut nums = numbers::Numbers::new(sources);
    let ctx = report::Ctx {
        runs: &w.runs,
        specs: &w.specs,
        bench: &w.bench,
        provenance: &w.summary["provenance"],
        quick_stop,
        figures,
        threads: 2,
        robustness: w.robustness.as_ref(),
    };
    report::render(&ctx, &mut nums, template, claims)
}

//! `harness reproduce --quick` into a temporary folder: the report has its sections and
//! figures, every number in its tables is one of the recorded numbers, each recorded number
//! is what its source (a run's JSON, the bench JSON, the paper's table, a calculation on
//! those) holds, Table 3 shows the runs' windows in the paper's layout, and a second
//! invocation writes the same files apart from the timing line. The calculations and the
//! paper's numbers are re-done here, not taken from the code under test. Needs the
//! packaged FMUs (`cargo run -p harness -- package`).

mod support;
mod written;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use support::require_fmus;

const QUICK_STOP: f64 = 1.0;

/// scenarios.md section 4, Table 3 (RT "-" rows have no RT).
const PAPER: [(&str, [Option<f64>; 6]); 5] = [
    (
        "0-5 s",
        [
            Some(0.6273),
            Some(0.1521),
            Some(75.75),
            Some(0.2549),
            Some(0.1459),
            Some(42.76),
        ],
    ),
    (
        "5-10 s",
        [
            Some(7.3058),
            Some(2.7969),
            Some(61.72),
            Some(7.6781),
            Some(5.7588),
            Some(25.00),
        ],
    ),
    (
        "10-13 s",
        [Some(0.2974), Some(0.1858), Some(37.53), None, None, None],
    ),
    (
        "13-15 s",
        [
            Some(17.0576),
            Some(6.8637),
            Some(59.76),
            Some(16.1348),
            Some(14.3173),
            Some(11.26),
        ],
    ),
    (
        "15-20 s",
        [Some(1.0783), Some(0.1626), Some(84.92), None, None, None],
    ),
];

fn reproduce_into(tag: &str) -> PathBuf {
    require_fmus();
    let base = std::env::temp_dir().join(format!("harness-reproduce-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let args = study::reproduce::Args {
        report_dir: Some(base.join("report")),
        runs_dir: Some(base.join("runs")),
        quick: true,
        quick_stop: QUICK_STOP,
        jobs: Some(2),
        adopt_robustness: None,
        adopt_robustness_tuned: None,
    };
    let out = study::reproduce::reproduce(&args).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        out.incomplete.is_empty(),
        "incomplete runs: {:?}",
        out.incomplete
    );
    base.join("report")
}

fn first() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| reproduce_into("a"))
}

use written::read_json;

/// Table rows of a markdown text (header and separator rows dropped), as cells.
fn table_rows(md: &str) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    let lines: Vec<&str> = md.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].starts_with('|') && i + 1 < lines.len() && lines[i + 1].starts_with("|---") {
            i += 2;
            while i < lines.len() && lines[i].starts_with('|') {
                let l = lines[i].trim();
                let inner = &l[1..l.len() - 1];
                rows.push(inner.split(" | ").map(|c| c.trim().to_string()).collect());
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    rows
}

fn is_number(cell: &str) -> bool {
    let t = cell.strip_prefix('-').unwrap_or(cell);
    !t.is_empty()
        && t.chars().all(|c| c.is_ascii_digit() || c == '.')
        && t.chars().next().is_some_and(|c| c.is_ascii_digit())
        && t.matches('.').count() <= 1
}

fn format(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// Resolves a recorded source here, independently of the code under test.
fn resolve(src: &Value, report: &Path) -> Option<f64> {
    match src["kind"].as_str().unwrap() {
        "run" => {
            let run = src["run"].as_str().unwrap();
            let file = src["file"].as_str().unwrap();
            assert!(file == "summary" || file == "derived", "{src}");
            let doc = read_json(&report.join("runs").join(format!("{run}.{file}.json")));
            doc.pointer(src["pointer"].as_str().unwrap())?.as_f64()
        }
        "bench" => read_json(&report.join("bench.json"))
            .pointer(src["pointer"].as_str().unwrap())?
            .as_f64(),
        "robustness" => read_json(&report.join("robustness.json"))
            .pointer(src["pointer"].as_str().unwrap())?
            .as_f64(),
        "paper" => {
            let v = src["value"].as_f64().unwrap();
            let what = src["what"].as_str().unwrap();
            let (window, vals) = PAPER
                .iter()
                .find(|(w, _)| what.contains(w))
                .unwrap_or_else(|| panic!("paper source names no window: {what}"));
            let col = [
                "RMSE baseline",
                "RMSE proposed",
                "RMSE improvement %",
                "RT baseline",
                "RT proposed",
                "RT improvement %",
            ]
            .iter()
            .position(|c| what.ends_with(c))
            .unwrap_or_else(|| panic!("paper source names no column: {what}"));
            assert_eq!(
                vals[col],
                Some(v),
                "paper's Table 3 {window} column {col}: {what}"
            );
            Some(v)
        }
        "calc" => {
            let inputs: Vec<Option<f64>> = src["inputs"]
                .as_array()
                .unwrap()
                .iter()
                .map(|s| resolve(s, report))
                .collect();
            let op = &src["op"];
            match op["op"].as_str().unwrap() {
                "improvement" => match inputs[..] {
                    [Some(a), Some(b)] if a != 0.0 => Some(100.0 * (a - b) / a),
                    _ => None,
                },
                "max" => inputs
                    .iter()
                    .copied()
                    .collect::<Option<Vec<f64>>>()?
                    .into_iter()
                    .reduce(f64::max),
                "max_present" => inputs.iter().flatten().copied().reduce(f64::max),
                "max_abs" => inputs
                    .iter()
                    .copied()
                    .collect::<Option<Vec<f64>>>()?
                    .into_iter()
                    .map(f64::abs)
                    .reduce(f64::max),
                "count_le" => {
                    let limit = op["limit"].as_f64().unwrap();
                    Some(inputs.iter().flatten().filter(|x| **x <= limit).count() as f64)
                }
                "count_present" => Some(inputs.iter().flatten().count() as f64),
                "sum" => Some(inputs[0]? + inputs[1]?),
                "scale" => Some(inputs[0]? * op["factor"].as_f64().unwrap()),
                "count_less" => Some(
                    inputs
                        .chunks(2)
                        .filter(|p| match p {
                            [Some(a), Some(b)] => a < b,
                            [Some(_), None] => true,
                            _ => false,
                        })
                        .count() as f64,
                ),
                other => panic!("unknown calculation {other}"),
            }
        }
        other => panic!("unknown source kind {other}"),
    }
}

#[test]
fn report_has_its_sections_figures_and_files() {
    let dir = first();
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    assert!(
        md.starts_with("# Reproduction"),
        "{}",
        &md[..80.min(md.len())]
    );
    let mut at = 0;
    for h in [
        "## How this was produced",
        "## Verdicts",
        "## The same claims on the paper-literal connection",
        "## Road motion without control",
        "## Why the claims fail where they do",
        "## Table 3",
        "### Road class B at 40 km/h",
        "### Flat road",
        "### All three laws",
        "## The additions",
        "## Fig. 6 and Fig. 7 runs",
        "## Fig. 3",
        "## Robustness",
        "### The tuned preset on the same conditions",
        "## Figures",
        "## Runs",
    ] {
        let pos = md[at..]
            .find(&format!("\n{h}"))
            .unwrap_or_else(|| panic!("section {h:?} missing or out of order"));
        at += pos + 1;
    }
    assert_eq!(
        md.lines().filter(|l| l.starts_with("- Wall time:")).count(),
        1,
        "one timing line"
    );
    assert!(md.contains("QUICK MODE"));
    // Every figure the report shows exists and is a PNG.
    let mut figures = 0;
    for part in md.split("](").skip(1) {
        let name = &part[..part.find(')').unwrap()];
        if !name.ends_with(".png") {
            continue;
        }
        let bytes = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n") && bytes.len() > 10_000,
            "{name}"
        );
        figures += 1;
    }
    assert!(figures >= 8, "{figures} figures");
    // Every run has its summary and derived metrics, and every run completed.
    let summary = read_json(&dir.join("summary.json"));
    let runs = summary["runs"].as_array().unwrap();
    assert!(runs.len() >= 39 + 3, "{} runs", runs.len());
    for r in runs {
        let name = r["name"].as_str().unwrap();
        for f in ["summary", "derived"] {
            assert!(
                dir.join("runs").join(format!("{name}.{f}.json")).is_file(),
                "{name}.{f}"
            );
        }
        assert_eq!(r["complete"], Value::Bool(true), "{name}");
        let s = read_json(&dir.join("runs").join(format!("{name}.summary.json")));
        assert_eq!(s["stop_time"].as_f64(), Some(QUICK_STOP), "{name}");
    }
    // The 39 files of scenarios/ are all run unchanged.
    let files: Vec<String> = std::fs::read_dir(study::package::workspace_root().join("scenarios"))
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "json")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    assert_eq!(files.len(), 39);
    for f in files {
        assert!(
            runs.iter().any(|r| r["name"] == f.as_str()
                && r["scenario"] == format!("scenarios/{f}.json").as_str()
                && r["changes"].as_array().unwrap().is_empty()),
            "{f} is not run unchanged"
        );
    }
    // Quick mode never claims a verdict.
    let verdicts = summary["verdicts"].as_array().unwrap();
    assert!(verdicts.len() >= 10);
    assert!(verdicts.iter().all(|v| v["verdict"] == "not_measured"));
}

/// Each run folder holds its runnable `scenario.json` beside the results, all listed in
/// the folder's marker; `harness run` of that file into a copy of the folder replaces the
/// copy (a result folder) and writes the same CSVs bit for bit.
#[test]
fn each_run_folder_holds_a_scenario_that_repeats_the_run() {
    let runs = first().parent().unwrap().join("runs");
    let dir = runs.join("table3_adaptive");
    let marker = read_json(&dir.join(".mrd-aas-run"));
    let listed: Vec<&str> = marker["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap())
        .collect();
    assert_eq!(
        listed,
        [
            "controller.csv",
            "plant.csv",
            "scenario.json",
            "summary.json"
        ]
    );
    let copy = std::env::temp_dir().join(format!("reproduce-rerun-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&copy);
    std::fs::create_dir_all(&copy).unwrap();
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, copy.join(p.file_name().unwrap())).unwrap();
    }
    let o = study::run::run_scenario(
        &copy.join("scenario.json"),
        &cosim::run::Options::quiet(&copy),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(o.exit_code(), 0);
    for f in ["plant.csv", "controller.csv"] {
        assert!(
            std::fs::read(dir.join(f)).unwrap() == std::fs::read(copy.join(f)).unwrap(),
            "{f} differs"
        );
    }
    let _ = std::fs::remove_dir_all(&copy);
}

#[test]
fn every_number_in_the_tables_matches_its_source() {
    let dir = first();
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let summary = read_json(&dir.join("summary.json"));
    let entries = summary["numbers"].as_array().unwrap();
    let cells: Vec<String> = table_rows(&md)
        .into_iter()
        .flatten()
        .filter(|c| is_number(c))
        .collect();
    assert!(cells.len() > 300, "{} number cells", cells.len());
    assert_eq!(
        cells.len(),
        entries.len(),
        "number cells vs recorded numbers"
    );
    for (k, (cell, e)) in cells.iter().zip(entries).enumerate() {
        let text = e["text"].as_str().unwrap();
        assert_eq!(cell, text, "cell {k}");
        let decimals = e["decimals"].as_u64().unwrap() as usize;
        let v = resolve(&e["source"], dir).unwrap_or_else(|| {
            panic!(
                "cell {k} ({text}): its source has no value: {}",
                e["source"]
            )
        });
        assert_eq!(
            v.to_bits(),
            e["value"].as_f64().unwrap().to_bits(),
            "cell {k}: {}",
            e["source"]
        );
        assert_eq!(format(v, decimals), text, "cell {k}: {}", e["source"]);
    }
}

#[test]
fn table3_shows_the_windows_of_the_runs_beside_the_papers() {
    let dir = first();
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let start = md.find("### Road class B at 40 km/h").unwrap();
    let rows = table_rows(&md[start..]);
    let run = |law: &str| read_json(&dir.join("runs").join(format!("table3_{law}.summary.json")));
    let (adaptive, hmpc) = (run("adaptive"), run("hmpc"));
    let win =
        |s: &Value, k: usize, f: &str| s["metrics"]["tracking"][0]["raw"]["windows"][k][f].as_f64();
    for (k, (window, paper)) in PAPER.iter().enumerate() {
        let r = &rows[k];
        assert_eq!(r.len(), 13, "{r:?}");
        assert_eq!(&r[0], window);
        let cell = |v: Option<f64>, d: usize| v.map_or("-".to_string(), |v| format(v, d));
        assert_eq!(
            r[1],
            cell(win(&hmpc, k, "rmse_mm"), 3),
            "{window} RMSE hmpc"
        );
        assert_eq!(
            r[2],
            cell(win(&adaptive, k, "rmse_mm"), 3),
            "{window} RMSE adaptive"
        );
        let imp = match (win(&hmpc, k, "rmse_mm"), win(&adaptive, k, "rmse_mm")) {
            (Some(b), Some(p)) => Some(100.0 * (b - p) / b),
            _ => None,
        };
        assert_eq!(r[3], cell(imp, 1), "{window} improvement");
        for (j, d) in [(0usize, 4usize), (1, 4), (2, 2)] {
            assert_eq!(r[4 + j], cell(paper[j], d), "{window} paper column {j}");
        }
        let rt = |s: &Value| win(s, k, "rt_s").map_or("never".to_string(), |v| format(v, 3));
        assert_eq!(r[7], rt(&hmpc), "{window} RT hmpc");
        assert_eq!(r[8], rt(&adaptive), "{window} RT adaptive");
        for (j, d) in [(3usize, 4usize), (4, 4), (5, 2)] {
            assert_eq!(
                r[10 + j - 3],
                cell(paper[j], d),
                "{window} paper RT column {j}"
            );
        }
    }
}

#[test]
fn a_second_invocation_writes_the_same_report() {
    let a = first().to_path_buf();
    let b = reproduce_into("b");
    // The commit line lists files that differ from the commit: other people may edit the
    // shared tree between the two invocations. Everything else must match.
    let strip = |p: &Path| -> String {
        std::fs::read_to_string(p.join("REPORT.md"))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with("- Wall time:") && !l.starts_with("- Commit:"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert_eq!(strip(&a), strip(&b));
    let mut compared = 0;
    for e in std::fs::read_dir(&a).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".png") || name == "bench.json" {
            assert!(
                std::fs::read(&p).unwrap() == std::fs::read(b.join(&name)).unwrap(),
                "{name} differs"
            );
            compared += 1;
        }
    }
    assert!(compared >= 9, "{compared} files compared");
    for e in std::fs::read_dir(a.join("runs")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            std::fs::read(&p).unwrap() == std::fs::read(b.join("runs").join(&name)).unwrap(),
            "runs/{name} differs"
        );
    }
    let (sa, sb) = (
        read_json(&a.join("summary.json")),
        read_json(&b.join("summary.json")),
    );
    assert_eq!(sa["numbers"], sb["numbers"]);
    assert_eq!(sa["verdicts"], sb["verdicts"]);
}

#[path = "reproduce_report/rendering.rs"]
mod rendering;

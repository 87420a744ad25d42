//! `harness reproduce --quick` into a temporary folder: the report has its sections and
//! figures, every number in its tables is one of the recorded numbers, each recorded number
//! is what its source (a run's JSON, the bench JSON, the paper's table, a calculation on
//! those) holds, Table 3 shows the runs' windows in the paper's layout, and a second
//! invocation writes the same files apart from the timing line. The calculations and the
//! paper's numbers are re-done here, not taken from the code under test. Needs the
//! packaged FMUs (`cargo run -p harness -- package`).

mod support;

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

fn read_json(p: &Path) -> Value {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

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

/// A written report folder read back: its summary, bench results and runs.
struct Written {
    summary: Value,
    bench: Value,
    /// `robustness.json`, if the folder has one.
    robustness: Option<Value>,
    specs: Vec<study::reproduce::plan::RunSpec>,
    runs: std::collections::BTreeMap<String, study::reproduce::exec::RunData>,
}

fn read_written(dir: &Path) -> Written {
    use study::reproduce::{exec::RunData, plan, traces::Traces};
    let specs = plan::runs();
    let mut runs = std::collections::BTreeMap::new();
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

/// The report of `w` from a template and a claims table.
fn render_written(
    w: &Written,
    quick_stop: Option<f64>,
    template: &str,
    claims: &str,
) -> Result<study::reproduce::report::Report, String> {
    use study::reproduce::{numbers, report};
    let figures: Vec<String> = w.summary["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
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
        figures: &figures,
        threads: 2,
        robustness: w.robustness.as_ref(),
    };
    report::render(&ctx, &mut nums, template, claims)
}

/// The report rendered again from a written report folder's runs, bench and provenance:
/// (REPORT.md with the folder's timing line, numbers, verdicts, console).
fn render_from(dir: &Path, quick_stop: Option<f64>) -> (String, Value, Value, String) {
    use study::reproduce::report;
    let w = read_written(dir);
    let rep = render_written(&w, quick_stop, report::TEMPLATE, report::CLAIMS)
        .unwrap_or_else(|e| panic!("{e}"));
    let old = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let timing = old
        .lines()
        .find(|l| l.starts_with(&format!("- {}", report::TIMING_PREFIX)))
        .expect("a timing line")[2..]
        .to_string();
    (
        rep.markdown.replace(report::TIMING_MARK, &timing),
        through_text(&rep.entries),
        through_text(&rep.verdicts),
        rep.console,
    )
}

fn checked_in() -> Written {
    read_written(&study::package::workspace_root().join("report"))
}

#[test]
fn a_template_naming_a_key_the_registry_lacks_is_an_error_naming_it() {
    use study::reproduce::report::{CLAIMS, TEMPLATE};
    let w = checked_in();
    let good = "{{ cell(sum('fig6a_tau3', '/metrics/tracking/0/raw/rmse_mm'), 2) }}";
    let rep = render_written(&w, None, good, CLAIMS).unwrap();
    let expected = w.runs["fig6a_tau3"].summary["metrics"]["tracking"][0]["raw"]["rmse_mm"]
        .as_f64()
        .unwrap();
    assert_eq!(rep.markdown, format(expected, 2));
    for (bad, key) in [
        (
            "{{ cell(sum('fig6a_tau3', '/metrics/tracking/0/raw/rmse_mmm'), 2) }}",
            "rmse_mmm",
        ),
        (
            "{{ cell(sum('fig6a_tau4', '/metrics/tracking/0/raw/rmse_mm'), 2) }}",
            "fig6a_tau4",
        ),
        (
            "{{ cell(der('valve_authority', '/valvez/inflate_mean_rate_mm_s'), 1) }}",
            "valvez",
        ),
        (
            "{{ cell(bench('/sets/held_outt/tanh/0/rms_n'), 1) }}",
            "held_outt",
        ),
    ] {
        let e = render_written(&w, None, bad, CLAIMS)
            .err()
            .unwrap_or_else(|| panic!("{bad}: rendered"));
        assert!(e.contains(key), "{bad}: the error does not name {key}: {e}");
    }
    // A name the template never defined is an error too, not a blank.
    assert!(render_written(&w, None, "{{ cell(no_such_number, 2) }}", CLAIMS).is_err());
    // The same in the claims table.
    let claims = CLAIMS.replacen("/valves/deflate_mean_rate_mm_s", "/valves/deflate_rate", 1);
    let e = render_written(&w, None, TEMPLATE, &claims)
        .err()
        .expect("claims with a bad key");
    assert!(e.contains("deflate_rate"), "{e}");
    // An index past the end of an array (a run stopped early) is a missing value: "-".
    let past = "{{ cell(sum('fig6a_tau3', '/metrics/tracking/0/raw/windows/99/rmse_mm'), 2) }}";
    assert_eq!(
        render_written(&w, None, past, CLAIMS).unwrap().markdown,
        "-"
    );
}

#[test]
fn a_verdict_flips_when_its_number_crosses_the_bound() {
    use study::reproduce::report::{Verdict, CLAIMS, TEMPLATE};
    // The Fig. 8 claim: max abs(F_d - F_tanh - F_delta_hat) within 20 N, flat and road B.
    let verdict = |flat: f64, road: f64| -> Verdict {
        let mut w = checked_in();
        for (run, v) in [("fig6a_tau3_flat", flat), ("fig6a_tau3", road)] {
            let d = &mut w.runs.get_mut(run).unwrap().derived;
            d["damper_model_error"]["tanh_plus_network"]["max_abs_n"] = serde_json::json!(v);
        }
        let rep = render_written(&w, None, TEMPLATE, CLAIMS).unwrap();
        let row = rep
            .verdicts
            .iter()
            .find(|r| r.claim.contains("under delays up to 30 ms"))
            .expect("the Fig. 8 claim");
        assert_eq!(row.without_road, format(flat, 1));
        row.verdict
    };
    assert_eq!(verdict(19.9, 19.9), Verdict::Holds);
    assert_eq!(verdict(20.0, 20.0), Verdict::Holds);
    assert_eq!(verdict(19.9, 20.1), Verdict::HoldsOnlyWithoutRoad);
    assert_eq!(verdict(20.1, 19.9), Verdict::HoldsOnlyWithRoad);
    assert_eq!(verdict(20.1, 20.1), Verdict::DoesNotHold);
    // A count rule: Table 3's every-window claim needs all 5 windows.
    let mut w = checked_in();
    let rmse = |w: &mut Written, run: &str, k: usize, v: f64| {
        let s = &mut w.runs.get_mut(run).unwrap().summary;
        s["metrics"]["tracking"][0]["raw"]["windows"][k]["rmse_mm"] = serde_json::json!(v);
    };
    for k in 0..5 {
        for suffix in ["", "_flat"] {
            rmse(&mut w, &format!("table3_adaptive{suffix}"), k, 1.0);
            rmse(&mut w, &format!("table3_hmpc{suffix}"), k, 2.0);
        }
    }
    let every = |w: &Written| {
        let rep = render_written(w, None, TEMPLATE, CLAIMS).unwrap();
        let r = rep
            .verdicts
            .iter()
            .find(|r| {
                r.connection == "ride-height" && r.claim.starts_with("Table 3: the proposed law")
            })
            .expect("the every-window claim")
            .clone();
        (r.without_road, r.with_road, r.verdict)
    };
    assert_eq!(every(&w), ("5".into(), "5".into(), Verdict::Holds));
    rmse(&mut w, "table3_adaptive", 2, 2.5);
    assert_eq!(
        every(&w),
        ("5".into(), "4".into(), Verdict::HoldsOnlyWithoutRoad)
    );
}

/// Through JSON text, as summary.json holds it, so floats compare as the file has them.
fn through_text(v: &impl serde::Serialize) -> Value {
    serde_json::from_str(&serde_json::to_string(v).unwrap()).unwrap()
}

#[test]
fn the_checked_in_runs_render_the_checked_in_report() {
    let dir = study::package::workspace_root().join("report");
    let summary = read_json(&dir.join("summary.json"));
    let (md, numbers, verdicts, _) = render_from(&dir, summary["quick_stop_s"].as_f64());
    let old = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    if md != old {
        let line = md
            .lines()
            .zip(old.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(md.lines().count().min(old.lines().count()));
        panic!(
            "REPORT.md differs from line {}:\nrendered: {:?}\nchecked in: {:?}",
            line + 1,
            md.lines().nth(line),
            old.lines().nth(line)
        );
    }
    assert_eq!(numbers, summary["numbers"], "recorded numbers");
    assert_eq!(verdicts, summary["verdicts"], "verdicts");
}

/// Development aid: renders the folders of `REPORT_RENDER_FROM` (`dir[,dir...]`) in full
/// and quick mode into `REPORT_RENDER_OUT`, to diff two versions of the renderer.
#[test]
#[ignore]
fn render_into_a_folder() {
    let out = PathBuf::from(std::env::var("REPORT_RENDER_OUT").unwrap());
    std::fs::create_dir_all(&out).unwrap();
    for (i, d) in std::env::var("REPORT_RENDER_FROM")
        .unwrap()
        .split(',')
        .enumerate()
    {
        for (tag, q) in [("full", None), ("quick", Some(2.0))] {
            let (md, n, v, c) = render_from(Path::new(d), q);
            let base = out.join(format!("{i}.{tag}"));
            std::fs::write(base.with_extension(format!("{tag}.md")), md).unwrap();
            std::fs::write(
                base.with_extension(format!("{tag}.json")),
                serde_json::to_string_pretty(&serde_json::json!({"numbers": n, "verdicts": v}))
                    .unwrap(),
            )
            .unwrap();
            std::fs::write(base.with_extension(format!("{tag}.console")), c).unwrap();
        }
    }
}

/// numpy's default percentile (linear between order statistics), re-done here.
fn np_percentile(sorted: &[f64], p: f64) -> f64 {
    let h = p / 100.0 * (sorted.len() - 1) as f64;
    let (lo, hi) = (h.floor() as usize, h.ceil() as usize);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

#[test]
fn the_robustness_statistics_are_those_of_the_checked_in_results() {
    use study::reproduce::robustness::{RESULTS, SWEEP};
    let dir = first();
    let doc = read_json(&dir.join("robustness.json"));
    let root = study::package::workspace_root();
    let mut rd = csv::Reader::from_path(root.join(RESULTS)).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let col = |n: &str| header.iter().position(|h| h == n).unwrap();
    let rows: Vec<Vec<String>> = rd
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    // The study: at least 200 conditions, the same ones for each of the 3 laws.
    let laws = ["adaptive", "hmpc", "pi"];
    let of =
        |law: &str| -> Vec<&Vec<String>> { rows.iter().filter(|r| r[col("law")] == law).collect() };
    let n = of("adaptive").len();
    assert!(n >= 200, "{n} conditions");
    assert_eq!(rows.len(), 3 * n);
    for law in laws {
        let rs = of(law);
        assert_eq!(rs.len(), n, "{law}");
        for (a, b) in of("adaptive").iter().zip(&rs) {
            for c in ["road_seed", "v_kmh", "load_kg", "delay_x_tau3"] {
                assert_eq!(a[col(c)], b[col(c)], "{law}: {c}");
            }
        }
    }
    // The axes' ranges as the issue states them.
    let spec = read_json(&root.join(SWEEP));
    assert_eq!(spec["axes"].as_array().unwrap().len(), 5);
    let num = |r: &Vec<String>, c: &str| r[col(c)].parse::<f64>().ok();
    for r in of("adaptive") {
        let (v, m, d) = (
            num(r, "v_kmh").unwrap(),
            num(r, "load_kg").unwrap(),
            num(r, "delay_x_tau3").unwrap(),
        );
        assert!(
            (30.0..=120.0).contains(&v) && (280.0..=380.0).contains(&m) && (0.0..=2.0).contains(&d)
        );
    }
    assert_eq!(doc["conditions"].as_u64(), Some(n as u64));
    for law in laws {
        for (m, factor) in [
            ("rmse_mm", 1.0),
            ("rmse_lp_mm", 1.0),
            ("mass_err_max_kg", 1.0),
            ("air_kg", 1e3),
        ] {
            let mut v: Vec<f64> = of(law)
                .iter()
                .filter(|r| r[col("status")] == "ok")
                .filter_map(|r| num(r, m))
                .map(|x| x * factor)
                .collect();
            v.sort_by(f64::total_cmp);
            let s = &doc["per_law"][law]["metrics"][m];
            assert_eq!(s["n"].as_u64(), Some(v.len() as u64), "{law} {m}");
            assert!(v.len() > 100, "{law} {m}: {} values", v.len());
            assert_eq!(
                s["p50"].as_f64(),
                Some(np_percentile(&v, 50.0)),
                "{law} {m} p50"
            );
            assert_eq!(
                s["p95"].as_f64(),
                Some(np_percentile(&v, 95.0)),
                "{law} {m} p95"
            );
            assert_eq!(s["worst"].as_f64(), v.last().copied(), "{law} {m} worst");
        }
    }
}

#[test]
fn robustness_results_of_other_fmus_are_marked_stale() {
    use study::reproduce::{provenance, robustness};
    require_fmus();
    let root = study::package::workspace_root();
    let fmus: Vec<Value> = ["mrd_aas_plant.fmu", "mrd_aas_controller.fmu"]
        .iter()
        .map(|f| provenance::fmu(&study::package::fmu_dir().join(f)).unwrap())
        .collect();
    let mut other = fmus.clone();
    other[1]["fnv1a64"] = Value::from("0123456789abcdef");
    let doc = robustness::document(&root, &other);
    assert_eq!(doc["status"], "stale", "{doc}");
    let why = doc["stale_reasons"].to_string();
    assert!(
        why.contains("mrd_aas_controller.fmu") && why.contains("0123456789abcdef"),
        "{why}"
    );
}

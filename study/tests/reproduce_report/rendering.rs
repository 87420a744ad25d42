//! Rendering checks on written report folders: the checked-in one, claims and templates,
//! and the robustness section's statistics and provenance.

use super::*;

use super::written::{read_written, Written};

/// The report of `w` from a template and a claims table, with the folder's figures.
fn render_written(
    w: &Written,
    quick_stop: Option<f64>,
    template: &str,
    claims: &str,
) -> Result<study::reproduce::report::Report, String> {
    let figures: Vec<String> = w.summary["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect();
    super::written::render_written(w, quick_stop, &figures, template, claims)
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

/// A robustness results.csv read here: header and rows.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Csv {
    fn read(path: &Path) -> Csv {
        let mut rd = csv::Reader::from_path(path).unwrap();
        Csv {
            header: rd.headers().unwrap().iter().map(String::from).collect(),
            rows: rd
                .records()
                .map(|r| r.unwrap().iter().map(String::from).collect())
                .collect(),
        }
    }
    fn col(&self, n: &str) -> usize {
        self.header.iter().position(|h| h == n).unwrap()
    }
    fn of(&self, law: &str) -> Vec<&Vec<String>> {
        self.rows
            .iter()
            .filter(|r| r[self.col("law")] == law)
            .collect()
    }
    fn num(&self, r: &[String], c: &str) -> Option<f64> {
        r[self.col(c)].parse::<f64>().ok()
    }
    /// The condition of a row: its road seed, speed, load and delay factor as written.
    fn condition(&self, r: &[String]) -> [String; 4] {
        ["road_seed", "v_kmh", "load_kg", "delay_x_tau3"].map(|c| r[self.col(c)].clone())
    }
}

const LAWS: [&str; 3] = ["adaptive", "hmpc", "pi"];
const METRIC_FACTORS: [(&str, f64); 4] = [
    ("rmse_mm", 1.0),
    ("rmse_lp_mm", 1.0),
    ("mass_err_max_kg", 1.0),
    ("air_kg", 1e3),
];

/// One study's results against its part of robustness.json: at least 200 conditions, the
/// same for the 3 laws, within the ranges, and every statistic re-done here.
fn check_study(doc: &Value, results: &Csv, sweep: &Path) {
    let n = results.of("adaptive").len();
    assert!(n >= 200, "{n} conditions");
    assert_eq!(results.rows.len(), 3 * n);
    for law in LAWS {
        let rs = results.of(law);
        assert_eq!(rs.len(), n, "{law}");
        for (a, b) in results.of("adaptive").iter().zip(&rs) {
            assert_eq!(results.condition(a), results.condition(b), "{law}");
        }
    }
    // The axes' ranges as the issue states them.
    let spec = read_json(sweep);
    assert_eq!(spec["axes"].as_array().unwrap().len(), 5);
    for r in results.of("adaptive") {
        let (v, m, d) = (
            results.num(r, "v_kmh").unwrap(),
            results.num(r, "load_kg").unwrap(),
            results.num(r, "delay_x_tau3").unwrap(),
        );
        assert!(
            (30.0..=120.0).contains(&v) && (280.0..=380.0).contains(&m) && (0.0..=2.0).contains(&d)
        );
    }
    assert_eq!(doc["conditions"].as_u64(), Some(n as u64));
    for law in LAWS {
        for (m, factor) in METRIC_FACTORS {
            let mut v: Vec<f64> = results
                .of(law)
                .iter()
                .filter(|r| r[results.col("status")] == "ok")
                .filter_map(|r| results.num(r, m))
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
fn the_robustness_statistics_are_those_of_the_checked_in_results() {
    use study::reproduce::robustness::{PAPER, TUNED};
    let dir = first();
    let doc = read_json(&dir.join("robustness.json"));
    let md = std::fs::read_to_string(dir.join("REPORT.md")).unwrap();
    let root = study::package::workspace_root();
    let paper = Csv::read(&root.join(PAPER.results));
    check_study(&doc, &paper, &root.join(PAPER.sweep));
    let tuned_doc = &doc["tuned"];
    assert!(md.contains("### The tuned preset on the same conditions"));
    if !root.join(TUNED.results).is_file() {
        // Not made yet: the report says so and how to make it.
        assert_eq!(tuned_doc["status"], "missing", "{tuned_doc}");
        assert!(
            md.contains(&format!(
                "**No results for the tuned preset**: `{}` is missing",
                TUNED.results
            )) && md.contains("--adopt-robustness-tuned DIR"),
            "the report does not say the tuned results are missing"
        );
        return;
    }
    let tuned = Csv::read(&root.join(TUNED.results));
    check_study(tuned_doc, &tuned, &root.join(TUNED.sweep));
    // The same conditions as the paper study, row by row.
    assert_eq!(tuned.rows.len(), paper.rows.len());
    for (a, b) in tuned.rows.iter().zip(&paper.rows) {
        assert_eq!(a[tuned.col("law")], b[paper.col("law")]);
        assert_eq!(tuned.condition(a), paper.condition(b));
    }
    // Tuned against paper per law, re-done here by matching conditions by their values
    // (not by position).
    for law in LAWS {
        let theirs: std::collections::HashMap<[String; 4], &Vec<String>> = paper
            .of(law)
            .into_iter()
            .map(|r| (paper.condition(r), r))
            .collect();
        for (m, _) in METRIC_FACTORS {
            let (mut pairs, mut lower) = (0, 0);
            for a in tuned.of(law) {
                let b = theirs[&tuned.condition(a)];
                if a[tuned.col("status")] != "ok" || b[paper.col("status")] != "ok" {
                    continue;
                }
                if let (Some(x), Some(y)) = (tuned.num(a, m), paper.num(b, m)) {
                    pairs += 1;
                    lower += usize::from(x < y);
                }
            }
            let v = &tuned_doc["versus_paper"][law][m];
            assert_eq!(v["pairs"].as_u64(), Some(pairs), "{law} {m}");
            assert_eq!(v["tuned_lower"].as_u64(), Some(lower as u64), "{law} {m}");
        }
    }
    // The tuned adaptive law against the tuned baselines, by position (the conditions
    // are checked equal above).
    for other in ["hmpc", "pi"] {
        let lower = tuned
            .of("adaptive")
            .iter()
            .zip(tuned.of(other))
            .filter(|(a, b)| {
                a[tuned.col("status")] == "ok"
                    && b[tuned.col("status")] == "ok"
                    && tuned.num(a, "rmse_mm") < tuned.num(b, "rmse_mm")
                    && tuned.num(a, "rmse_mm").is_some()
            })
            .count();
        assert_eq!(
            tuned_doc["paired"][other]["rmse_mm"]["proposed_lower"].as_u64(),
            Some(lower as u64),
            "{other}"
        );
    }
    assert!(
        md.contains("Tuned against paper preset, per law"),
        "no paired table"
    );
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
    for study in robustness::STUDIES {
        let doc = robustness::document(&root, &other, &study);
        if !root.join(study.results).is_file() {
            assert_eq!(doc["status"], "missing", "{}: {doc}", study.name);
            continue;
        }
        assert_eq!(doc["status"], "stale", "{}: {doc}", study.name);
        let why = doc["stale_reasons"].to_string();
        assert!(
            why.contains("mrd_aas_controller.fmu") && why.contains("0123456789abcdef"),
            "{}: {why}",
            study.name
        );
    }
    // Each study is checked against its own plan: the two plans differ (the tuned one
    // sets the preset), so one study's provenance is stale for the other's sweep file.
    let (paper, tuned) = (robustness::PAPER, robustness::TUNED);
    let fp_paper = robustness::fingerprint(&root, paper.sweep).unwrap();
    let fp_tuned = robustness::fingerprint(&root, tuned.sweep).unwrap();
    assert_ne!(fp_paper, fp_tuned);
    let recorded = serde_json::json!({ "fingerprint": fp_paper, "fmus": fmus });
    assert!(robustness::stale_reasons(&recorded, &fmus, &fp_paper, paper.sweep).is_empty());
    let why = robustness::stale_reasons(&recorded, &fmus, &fp_tuned, tuned.sweep);
    assert!(
        why.len() == 1 && why[0].contains(tuned.sweep) && why[0].contains(&fp_tuned),
        "{why:?}"
    );
}

/// The checked-in report folder's robustness document with a tuned part (`tuned`) put in.
fn with_tuned(tuned: Value) -> Written {
    let mut w = checked_in();
    let rd = w
        .robustness
        .as_mut()
        .expect("the checked-in report has robustness.json");
    assert!(rd.get("tuned").is_none() || rd["tuned"].is_object());
    rd["tuned"] = tuned;
    w
}

fn line_starting<'a>(md: &'a str, start: &str) -> Vec<&'a str> {
    let l = md
        .lines()
        .find(|l| l.starts_with(start))
        .unwrap_or_else(|| panic!("no line starting {start:?}"));
    l.trim_matches('|').split(" | ").map(str::trim).collect()
}

#[test]
fn the_tuned_robustness_subsection_shows_the_tuned_numbers_or_says_they_are_missing() {
    use study::reproduce::report::{CLAIMS, TEMPLATE};
    let w = checked_in();
    let Some(paper) = w.robustness.clone() else {
        panic!("the checked-in report has no robustness.json");
    };
    if paper["status"] == "missing" || paper["status"] == "unreadable" {
        return;
    }
    let strip = |mut v: Value| {
        if let Some(o) = v.as_object_mut() {
            o.remove("tuned");
        }
        v
    };
    // A document without `tuned` (a report written before the tuned study) has no
    // subsection.
    let mut old = checked_in();
    old.robustness = Some(strip(paper.clone()));
    let old = render_written(&old, None, TEMPLATE, CLAIMS).unwrap();
    assert!(!old
        .markdown
        .contains("### The tuned preset on the same conditions"));

    // A tuned part: the paper's statistics with marked values changed.
    let mut tuned = strip(paper.clone());
    tuned["per_law"]["adaptive"]["metrics"]["rmse_mm"]["p50"] = 123.4561.into();
    tuned["per_law"]["pi"]["in_range"]["metrics"]["air_kg"]["worst"] = 98.761.into();
    tuned["paired"]["hmpc"]["rmse_lp_mm"]["proposed_lower"] = 17.into();
    let mut vs = serde_json::Map::new();
    for (k, law) in ["adaptive", "hmpc", "pi"].iter().enumerate() {
        let mut m = serde_json::json!({ "conditions": 200 });
        for (j, metric) in ["rmse_mm", "rmse_lp_mm", "mass_err_max_kg", "air_kg"]
            .iter()
            .enumerate()
        {
            m[*metric] = serde_json::json!({ "pairs": 199, "tuned_lower": 10 * k + j });
        }
        vs.insert(law.to_string(), m);
    }
    tuned["versus_paper"] = Value::Object(vs);
    tuned["held_out"] = serde_json::json!({
        "tune_files": ["studies/tune_adaptive.json"], "road_seeds": [1, 6, 7],
        "speeds_kmh": [40.0], "rows_with_a_tuning_seed": 0,
    });
    tuned["figure"] = Value::Null;
    let rep = render_written(&with_tuned(tuned), None, TEMPLATE, CLAIMS).unwrap();
    let md = &rep.markdown;
    // The paper section is the one without the tuned part, and so is everything after it.
    let (head, rest) = md
        .split_once("### The tuned preset on the same conditions")
        .expect("a tuned subsection");
    assert!(old.markdown.starts_with(head));
    let tail = &rest[rest.find("\n## Figures").expect("the Figures section")..];
    assert!(old.markdown.ends_with(tail));
    // The paper's numbers are recorded as before, first; then the tuned part's cells, each
    // from the tuned document or (its paper rows) the paper's.
    assert_eq!(rep.entries[..old.entries.len()], old.entries[..]);
    let tuned_entries = &rep.entries[old.entries.len()..];
    assert!(!tuned_entries.is_empty());
    // Tuned rows show the tuned values, paper rows the paper's.
    let p = |ptr: &str| paper.pointer(ptr).and_then(Value::as_f64).unwrap();
    let tuned_row = line_starting(rest, "| `adaptive` | tuned |");
    assert_eq!(tuned_row[4], "123.456", "{tuned_row:?}");
    let paper_row = line_starting(rest, "| `adaptive` | paper |");
    assert_eq!(
        paper_row[4],
        format(p("/per_law/adaptive/metrics/rmse_mm/p50"), 3),
        "{paper_row:?}"
    );
    // The in-range table (the second `pi | tuned` row): air worst in the last column.
    let pi_rows: Vec<&str> = rest
        .lines()
        .filter(|l| l.starts_with("| `pi` | tuned |"))
        .collect();
    assert_eq!(pi_rows.len(), 2, "{pi_rows:?}");
    assert!(pi_rows[1].ends_with("| 98.76 |"), "{}", pi_rows[1]);
    let paired = line_starting(rest, "| `hmpc`, tuned |");
    assert_eq!(paired[3], "17", "{paired:?}");
    // Tuned against paper: law k, metric j has 10 k + j.
    for (k, law) in ["adaptive", "hmpc", "pi"].iter().enumerate() {
        let row = line_starting(rest, &format!("| `{law}` | 200 | 199 |"));
        let expected: Vec<String> = (0..4).map(|j| (10 * k + j).to_string()).collect();
        assert_eq!(row[3..], expected[..], "{law}: {row:?}");
    }
    // Every tuned cell is recorded with its source under /tuned.
    let src = |e: &study::reproduce::numbers::Entry| match &e.source {
        study::reproduce::numbers::Src::Robustness { pointer } => pointer.clone(),
        other => panic!("a tuned-part entry of another source: {other:?}"),
    };
    assert!(tuned_entries
        .iter()
        .any(|e| src(e) == "/tuned/versus_paper/pi/air_kg/tuned_lower" && e.value == 23.0));
    assert!(tuned_entries
        .iter()
        .all(|e| src(e).starts_with("/tuned/") || src(e).starts_with("/per_law/")));

    // Missing tuned results: the section is there and says how to make them.
    let missing = serde_json::json!({
        "status": "missing", "results": "studies/results/robustness_tuned.csv",
        "refresh": "scripts/robustness",
    });
    let md = render_written(&with_tuned(missing), None, TEMPLATE, CLAIMS)
        .unwrap()
        .markdown;
    assert!(md.contains("### The tuned preset on the same conditions"));
    assert!(md.contains(
        "**No results for the tuned preset**: `studies/results/robustness_tuned.csv` is missing. Make it with `scripts/robustness`"
    ));
    assert!(md.contains("harness reproduce --adopt-robustness-tuned DIR"));
    assert!(!md.contains("Tuned against paper preset"));
}

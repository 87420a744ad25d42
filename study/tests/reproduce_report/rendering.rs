//! Rendering checks on written report folders: the checked-in one, claims and templates,
//! and the robustness section's statistics and provenance.

use super::*;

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

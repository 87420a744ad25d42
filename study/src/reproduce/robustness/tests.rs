//! Tests of the robustness studies (statistics, pairing, staleness, held-out check).

use super::*;

#[test]
fn percentiles_interpolate_between_order_statistics() {
    // numpy.percentile([1, 2, 3, 4], 50) = 2.5; (..., 95) = 3.85.
    let v = [1.0, 2.0, 3.0, 4.0];
    assert_eq!(percentile(&v, 50.0), Some(2.5));
    assert!((percentile(&v, 95.0).unwrap() - 3.85).abs() < 1e-12);
    assert_eq!(percentile(&v, 100.0), Some(4.0));
    assert_eq!(percentile(&[7.0], 95.0), Some(7.0));
    assert_eq!(percentile(&[], 50.0), None);
}

fn fmu(file: &str, hash: &str) -> Value {
    json!({ "file": file, "fnv1a64": hash })
}

#[test]
fn a_changed_fmu_or_plan_makes_the_results_stale() {
    let recorded = json!({
        "fingerprint": "aaaa",
        "fmus": [fmu("p.fmu", "1111"), fmu("c.fmu", "2222")],
    });
    let now = [fmu("p.fmu", "1111"), fmu("c.fmu", "2222")];
    let sweep = TUNED.sweep;
    assert!(stale_reasons(&recorded, &now, "aaaa", sweep).is_empty());
    let changed = [fmu("p.fmu", "1111"), fmu("c.fmu", "3333")];
    let why = stale_reasons(&recorded, &changed, "aaaa", sweep);
    assert_eq!(why.len(), 1, "{why:?}");
    assert!(why[0].contains("c.fmu") && why[0].contains("3333") && why[0].contains("2222"));
    let why = stale_reasons(&recorded, &now, "bbbb", sweep);
    assert!(
        why.len() == 1 && why[0].contains("bbbb") && why[0].contains(sweep),
        "{why:?}"
    );
    assert_eq!(stale_reasons(&Value::Null, &now, "aaaa", sweep).len(), 3);
}

#[test]
fn the_studies_are_distinct_files_of_the_same_conditions() {
    // Every file of one study differs from the other's, so adopting or drawing one
    // never overwrites the other.
    for f in [
        |s: &Study| s.sweep,
        |s: &Study| s.results,
        |s: &Study| s.provenance,
        |s: &Study| s.figure,
        |s: &Study| s.adopt_option,
    ] {
        assert_ne!(f(&PAPER), f(&TUNED));
    }
    assert_eq!(
        (PAPER.preset, TUNED.preset),
        (GainPreset::Paper, GainPreset::Tuned)
    );
    // The tuned sweep is the paper one with only the description and `set` changed.
    let root = crate::package::workspace_root();
    let paper = read_json(&root.join(PAPER.sweep)).unwrap();
    let tuned = read_json(&root.join(TUNED.sweep)).unwrap();
    for k in ["base", "seed", "axes", "combine", "collect", "objectives"] {
        assert_eq!(paper[k], tuned[k], "{k}");
    }
    assert!(paper.get("set").is_none());
    assert_eq!(
        tuned["set"],
        json!([{ "target": { "parameter": "controller.gains" }, "value": "tuned" }])
    );
    let keys = |v: &Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    let mut expected = keys(&paper);
    expected.push("set".into());
    expected.sort();
    assert_eq!(keys(&tuned), expected);
}

/// A results table with the condition columns, `law`, the metrics and `status`: each
/// row is (law, condition number, load, rmse, rmse_lp, mass error, air kg, status);
/// condition `c` has road seed `c`, speed `40 + c`, delay factor `c / 10`.
/// (law, condition, load, rmse, rmse_lp, mass error, air, status).
type Row<'a> = (
    &'a str,
    u32,
    &'a str,
    &'a str,
    &'a str,
    &'a str,
    &'a str,
    &'a str,
);

fn table(rows: &[Row]) -> Table {
    let mut header: Vec<String> = ["law", "road_seed", "v_kmh", "load_kg", "delay_x_tau3"]
        .map(String::from)
        .to_vec();
    header.extend(METRICS.iter().map(|m| m.0.to_string()));
    header.push("status".into());
    Table {
        file: "t.csv".into(),
        header,
        rows: rows
            .iter()
            .map(|&(law, c, load, a, b, m, air, status)| {
                let cond = [
                    c.to_string(),
                    (40 + c).to_string(),
                    load.to_string(),
                    format!("{}", f64::from(c) / 10.0),
                ];
                [law.to_string()]
                    .into_iter()
                    .chain(cond)
                    .chain([a, b, m, air, status].map(String::from))
                    .collect()
            })
            .collect(),
    }
}

#[test]
fn statistics_per_law_skip_failed_rows_and_pair_conditions() {
    let t = table(&[
        ("adaptive", 0, "300", "1", "0.5", "2", "0.001", "ok"),
        ("adaptive", 1, "350", "3", "0.7", "40", "0.003", "ok"),
        ("adaptive", 2, "290", "", "", "", "", "failed"),
        ("pi", 0, "300", "2", "0.4", "5", "0.002", "ok"),
        ("pi", 1, "350", "2", "0.8", "50", "0.004", "ok"),
        ("pi", 2, "290", "9", "0.9", "9", "0.009", "ok"),
    ]);
    let s = statistics(&t, 60.0, 380.0).unwrap();
    assert_eq!(s["conditions"], 3);
    let a = &s["per_law"]["adaptive"];
    assert_eq!((a["ok"].as_u64(), a["failed"].as_u64()), (Some(2), Some(1)));
    assert_eq!(a["metrics"]["rmse_mm"]["p50"], 2.0);
    assert_eq!(a["metrics"]["rmse_mm"]["worst"], 3.0);
    // Air in g.
    assert_eq!(a["metrics"]["air_kg"]["worst"], 3.0);
    // The 300 and 290 kg conditions have their heaviest stage (360, 350 kg) within
    // 380 kg; the adaptive law's 290 kg run failed.
    let r = &a["in_range"];
    assert_eq!(
        (r["conditions"].as_u64(), r["ok"].as_u64()),
        (Some(2), Some(1))
    );
    assert_eq!(r["metrics"]["mass_err_max_kg"]["n"], 1);
    assert_eq!(r["metrics"]["mass_err_max_kg"]["worst"], 2.0);
    // pi within the range: RMSE 2 and 9 mm.
    assert_eq!(
        s["per_law"]["pi"]["in_range"]["metrics"]["rmse_mm"]["p50"],
        5.5
    );
    let p = &s["paired"]["pi"]["rmse_mm"];
    assert_eq!(
        (p["pairs"].as_u64(), p["proposed_lower"].as_u64()),
        (Some(2), Some(1))
    );
    // Unequal row counts are not a paired study.
    let t = table(&[
        ("adaptive", 0, "300", "1", "0.5", "2", "0.001", "ok"),
        ("pi", 0, "300", "2", "0.4", "5", "0.002", "ok"),
        ("pi", 1, "350", "2", "0.8", "50", "0.004", "ok"),
    ]);
    assert!(statistics(&t, 60.0, 380.0).unwrap_err().contains("paired"));
    // Nor are rows of other conditions in the same places: here the second law's
    // conditions 0 and 1 are swapped.
    let t = table(&[
        ("adaptive", 0, "300", "1", "0.5", "2", "0.001", "ok"),
        ("adaptive", 1, "300", "1", "0.5", "2", "0.001", "ok"),
        ("pi", 1, "300", "2", "0.4", "5", "0.002", "ok"),
        ("pi", 0, "300", "2", "0.8", "50", "0.004", "ok"),
    ]);
    let e = statistics(&t, 60.0, 380.0).unwrap_err();
    assert!(
        e.contains("condition 0") && e.contains("road_seed") && e.contains("paired"),
        "{e}"
    );
}

/// A tuned study of 7 conditions and the paper one, statistics and pairs worked out by
/// hand here (numpy's percentile: rank p/100 * (n - 1)).
#[test]
fn the_tuned_study_has_its_own_statistics_and_is_paired_with_the_paper_one() {
    // Tuned adaptive RMSE over the 7 conditions (condition 5 failed): sorted
    // 0.5, 1, 2, 4, 8, 16 (n = 6): P50 at rank 2.5 = 3, P95 at rank 4.75 =
    // 8 + 0.75 * 8 = 14, worst 16.
    let tuned_rmse = ["4", "1", "16", "0.5", "8", "", "2"];
    // The paper preset's adaptive RMSE on the same conditions.
    let paper_rmse = ["5", "1", "10", "0.7", "9", "3", "1"];
    let loads = ["300", "330", "310", "350", "280", "300", "290"];
    let rows = |rmse: &[&'static str; 7], other: &'static str, air: &'static str| {
        let mut v = Vec::new();
        for (c, (r, load)) in rmse.iter().zip(loads).enumerate() {
            let status = if r.is_empty() { "failed" } else { "ok" };
            v.push(("adaptive", c as u32, load, *r, *r, "1", air, status));
        }
        for (c, load) in loads.iter().enumerate() {
            v.push(("hmpc", c as u32, *load, other, other, "0", "0.002", "ok"));
        }
        v
    };
    let tuned = table(&rows(&tuned_rmse, "3", "0.001"));
    let paper = table(&rows(&paper_rmse, "6", "0.004"));
    let s = statistics(&tuned, 60.0, 380.0).unwrap();
    let m = &s["per_law"]["adaptive"]["metrics"]["rmse_mm"];
    assert_eq!(
        (m["n"].as_u64(), m["p50"].as_f64(), m["worst"].as_f64()),
        (Some(6), Some(3.0), Some(16.0))
    );
    assert!((m["p95"].as_f64().unwrap() - 14.0).abs() < 1e-12, "{m}");
    // In range (load + 60 <= 380 kg: loads 300, 310, 280, 300, 290 of conditions
    // 0, 2, 4, 5, 6; 5 failed): 4, 16, 8, 2 sorted 2, 4, 8, 16: P50 6, P95 at rank
    // 2.85 = 8 + 0.85 * 8 = 14.8.
    let r = &s["per_law"]["adaptive"]["in_range"];
    assert_eq!(
        (r["conditions"].as_u64(), r["ok"].as_u64()),
        (Some(5), Some(4))
    );
    assert_eq!(r["metrics"]["rmse_mm"]["p50"], 6.0);
    assert!((r["metrics"]["rmse_mm"]["p95"].as_f64().unwrap() - 14.8).abs() < 1e-12);
    // Tuned adaptive against tuned hmpc (3 mm everywhere): lower at 1, 0.5, 2.
    let p = &s["paired"]["hmpc"]["rmse_mm"];
    assert_eq!((&p["pairs"], &p["proposed_lower"]), (&json!(6), &json!(3)));

    let vs = versus(&tuned, &paper).unwrap();
    let a = &vs["adaptive"];
    assert_eq!(a["conditions"], 7);
    // Tuned 4 < 5, 1 = 1 (not lower), 16 > 10, 0.5 < 0.7, 8 < 9, (failed), 2 > 1.
    let r = &a["rmse_mm"];
    assert_eq!((&r["pairs"], &r["tuned_lower"]), (&json!(6), &json!(3)));
    // Equal mass errors are never lower; air 1 g < 4 g in every pair.
    assert_eq!(a["mass_err_max_kg"]["tuned_lower"], 0);
    assert_eq!(a["air_kg"]["tuned_lower"], 6);
    // hmpc tuned (3 mm) against hmpc paper (6 mm): lower in all 7.
    assert_eq!(vs["hmpc"]["rmse_mm"]["tuned_lower"], 7);
    assert_eq!(vs["hmpc"]["air_kg"]["tuned_lower"], 0);
    // The tuned adaptive law against hmpc's paper preset (6 mm): 4, 1, 0.5, 2 lower, 16
    // and 8 not; air 1 g < 2 g in all 6 pairs; mass 1 kg > 0: never lower.
    let spec = versus_spec(&tuned, &paper).unwrap();
    let h = &spec["hmpc"];
    let r = &h["rmse_mm"];
    assert_eq!((&r["pairs"], &r["proposed_lower"]), (&json!(6), &json!(4)));
    assert_eq!(h["air_kg"]["proposed_lower"], 6);
    assert_eq!(h["mass_err_max_kg"]["proposed_lower"], 0);
    assert!(spec.get("adaptive").is_none(), "{spec}");

    // Mis-paired: the paper study's adaptive rows in another order, or of another
    // speed, or fewer of them, are refused with the column and the condition.
    let mut shuffled = rows(&paper_rmse, "6", "0.004");
    shuffled.swap(2, 3);
    let e = versus(&tuned, &table(&shuffled)).unwrap_err();
    assert!(e.contains("condition 2") && e.contains("paired"), "{e}");
    let mut other = table(&rows(&paper_rmse, "6", "0.004"));
    let v = other.col("v_kmh").unwrap();
    other.rows[4][v] = "99".into();
    let e = versus(&tuned, &other).unwrap_err();
    assert!(e.contains("condition 4") && e.contains("v_kmh = 99"), "{e}");
    let mut fewer = rows(&paper_rmse, "6", "0.004");
    fewer.remove(6);
    let e = versus(&tuned, &table(&fewer)).unwrap_err();
    assert!(e.contains("7 conditions") && e.contains("6"), "{e}");
}

#[test]
fn the_tunes_road_seeds_are_found_and_counted() {
    let root = crate::package::workspace_root();
    let t = table(&[
        ("adaptive", 7, "300", "1", "1", "1", "0.001", "ok"),
        ("adaptive", 8, "300", "1", "1", "1", "0.001", "ok"),
        ("adaptive", 2, "300", "1", "1", "1", "0.001", "ok"),
    ]);
    let h = held_out(&root, &t).unwrap();
    // studies/README.md: the tunes run road B seeds 1, 6 and 7 at 40 km/h (the flat
    // cases' seed does not count: there is no road).
    assert_eq!(h["road_seeds"], json!([1, 6, 7]));
    assert_eq!(h["speeds_kmh"], json!([40.0]));
    assert_eq!(h["rows_with_a_tuning_seed"], 1);
    for f in [
        "studies/tune_adaptive.json",
        "studies/refine2_adaptive.json",
    ] {
        assert!(
            h["tune_files"].as_array().unwrap().contains(&json!(f)),
            "{f}"
        );
    }
}

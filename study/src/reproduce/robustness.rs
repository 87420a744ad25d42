//! The robustness study of the report (issue 12): `studies/robustness.json`, 200 random
//! conditions (road seed, speed, load, delay scale) run for each of the three laws.
//!
//! The 600 runs of 20 s take minutes, more than the reproduction's budget, so the report
//! reads a checked-in `results.csv` ([`RESULTS`]) made by the documented command
//! (`scripts/robustness`: `harness sweep`, then `harness reproduce --adopt-robustness`),
//! with its provenance beside it ([`PROVENANCE`]: the commit, the FMU hashes, the sweep
//! plan's fingerprint). Each reproduction compares that provenance with the FMUs it runs
//! and the plan the sweep file gives now; a difference marks the section and the JSON
//! `stale` and is printed as a warning, so an outdated table cannot pass unnoticed.
//!
//! Statistics per law over the conditions that ran: P50 and P95 (linear interpolation
//! between order statistics, numpy's default) and the worst (largest) value.

use super::provenance;
use crate::plot::{Figure, Layout, LegendPosition, Panel, Series};
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// The sweep file, relative to the workspace root.
pub const SWEEP: &str = "studies/robustness.json";
/// The checked-in results of [`SWEEP`].
pub const RESULTS: &str = "studies/results/robustness.csv";
/// How [`RESULTS`] was made.
pub const PROVENANCE: &str = "studies/results/robustness.provenance.json";
/// The command that remakes both.
pub const REFRESH: &str = "scripts/robustness";
/// The figure in the report folder.
pub const FIGURE: &str = "robustness.png";

/// The metrics of the table: results.csv column, label, unit, factor to the unit.
pub const METRICS: [(&str, &str, &str, f64); 4] = [
    ("rmse_mm", "RMSE of e1", "mm", 1.0),
    ("rmse_lp_mm", "RMSE of e1, 0.5 Hz low-pass", "mm", 1.0),
    (
        "mass_err_max_kg",
        "largest mass-estimate error at a stage end",
        "kg",
        1.0,
    ),
    ("air_kg", "air inflated + deflated", "g", 1e3),
];

/// The law the comparison is about; the others are its baselines.
pub const PROPOSED: &str = "adaptive";

/// Percentile `p` (0..=100) of sorted values, linearly interpolated between the order
/// statistics at ranks `p/100 * (n - 1)` (numpy's default, R's type 7).
pub fn percentile(sorted: &[f64], p: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = p / 100.0 * (n - 1) as f64;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// P50, P95, worst and count of `values` (NaN-free), in the unit (times `factor`).
fn stats(values: &[f64], factor: f64) -> Value {
    let mut v: Vec<f64> = values.iter().map(|x| x * factor).collect();
    v.sort_by(f64::total_cmp);
    json!({
        "n": v.len(),
        "p50": percentile(&v, 50.0),
        "p95": percentile(&v, 95.0),
        "worst": v.last(),
    })
}

/// results.csv read back: the header and the rows as text cells.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Table, String> {
        let mut r = csv::Reader::from_path(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let header = r
            .headers()
            .map_err(|e| format!("{}: {e}", path.display()))?
            .iter()
            .map(str::to_string)
            .collect();
        let rows = r
            .records()
            .map(|rec| {
                rec.map(|r| r.iter().map(str::to_string).collect())
                    .map_err(|e| format!("{}: {e}", path.display()))
            })
            .collect::<Result<_, _>>()?;
        Ok(Table { header, rows })
    }

    pub fn col(&self, name: &str) -> Result<usize, String> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "{RESULTS} has no column `{name}` (has: {})",
                self.header.join(", ")
            )
        })
    }
}

/// Each law's name with its rows, one per condition.
type LawRows<'a> = Vec<(String, Vec<&'a Vec<String>>)>;

/// Per law (in order of first appearance): per condition (the row's position within its
/// law, the same condition for every law), the row.
fn by_law(t: &Table) -> Result<LawRows<'_>, String> {
    let law = t.col("law")?;
    let mut out: LawRows<'_> = Vec::new();
    for row in &t.rows {
        let name = &row[law];
        match out.iter_mut().find(|(l, _)| l == name) {
            Some((_, rows)) => rows.push(row),
            None => out.push((name.clone(), vec![row])),
        }
    }
    Ok(out)
}

fn number(cell: &str) -> Option<f64> {
    cell.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// How far the mass stages rise above the load: the base scenario's `plant.m_s` table
/// (largest value minus the first), to tell the conditions whose heaviest stage stays
/// within the estimator's range.
pub fn stage_rise_kg(root: &Path) -> Result<f64, String> {
    let sweep: Value = read_json(&root.join(SWEEP))?;
    let base = sweep["base"]
        .as_str()
        .ok_or_else(|| format!("{SWEEP}: `base` is not a file name"))?;
    let base_path = root.join(SWEEP).parent().unwrap_or(root).join(base);
    let scn = read_json(&base_path)?;
    let table = scn["signals"]
        .as_array()
        .and_then(|s| s.iter().find(|s| s["to"] == "plant.m_s"))
        .and_then(|s| s["table"].as_array())
        .ok_or_else(|| format!("{}: no `plant.m_s` table", base_path.display()))?;
    let masses: Vec<f64> = table.iter().filter_map(|r| r[1].as_f64()).collect();
    let first = masses.first().copied().unwrap_or(0.0);
    Ok(masses.iter().copied().fold(first, f64::max) - first)
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The statistics document of the report (`report/robustness.json`) from the results
/// table: per law the counts and each metric's statistics, over all conditions and over
/// those whose heaviest stage (load + `stage_rise`) is within the estimator's range
/// (`design_max_kg`), and the paired comparison of [`PROPOSED`] with each other law.
pub fn statistics(t: &Table, stage_rise: f64, design_max_kg: f64) -> Result<Value, String> {
    let laws = by_law(t)?;
    let status = t.col("status")?;
    let load = t.col("load_kg")?;
    let conditions = laws.first().map_or(0, |(_, r)| r.len());
    if let Some((l, r)) = laws.iter().find(|(_, r)| r.len() != conditions) {
        return Err(format!(
            "{RESULTS}: law `{l}` has {} rows, the first law {conditions}: not a paired study",
            r.len()
        ));
    }
    let cols: Vec<usize> = METRICS
        .iter()
        .map(|(c, ..)| t.col(c))
        .collect::<Result<_, _>>()?;
    let ok = |row: &Vec<String>| row[status] == "ok";
    let in_range =
        |row: &Vec<String>| number(&row[load]).is_some_and(|l| l + stage_rise <= design_max_kg);
    let metrics = |rows: &[&Vec<String>]| {
        let mut m = serde_json::Map::new();
        for ((name, _, _, factor), &c) in METRICS.iter().zip(&cols) {
            let v: Vec<f64> = rows
                .iter()
                .filter(|r| ok(r))
                .filter_map(|r| number(&r[c]))
                .collect();
            m.insert(name.to_string(), stats(&v, *factor));
        }
        Value::Object(m)
    };
    let mut per_law = serde_json::Map::new();
    for (law, rows) in &laws {
        let within: Vec<&Vec<String>> = rows.iter().copied().filter(|r| in_range(r)).collect();
        per_law.insert(
            law.clone(),
            json!({
                "conditions": rows.len(),
                "ok": rows.iter().filter(|r| ok(r)).count(),
                "failed": rows.iter().filter(|r| !ok(r)).count(),
                "metrics": metrics(rows),
                "in_range": {
                    "conditions": within.len(),
                    "ok": within.iter().filter(|r| ok(r)).count(),
                    "metrics": metrics(&within),
                },
            }),
        );
    }
    // Paired: condition k of every law is the same road, speed, load and delay.
    let mut paired = serde_json::Map::new();
    if let Some((_, mine)) = laws.iter().find(|(l, _)| l == PROPOSED) {
        for (other, theirs) in laws.iter().filter(|(l, _)| l != PROPOSED) {
            let mut m = serde_json::Map::new();
            for ((name, ..), &c) in METRICS.iter().zip(&cols) {
                let pairs: Vec<(f64, f64)> = mine
                    .iter()
                    .zip(theirs)
                    .filter(|(a, b)| ok(a) && ok(b))
                    .filter_map(|(a, b)| Some((number(&a[c])?, number(&b[c])?)))
                    .collect();
                m.insert(
                    name.to_string(),
                    json!({
                        "pairs": pairs.len(),
                        "proposed_lower": pairs.iter().filter(|(a, b)| a < b).count(),
                    }),
                );
            }
            paired.insert(other.clone(), Value::Object(m));
        }
    }
    Ok(json!({
        "conditions": conditions,
        "laws": laws.iter().map(|(l, _)| l.clone()).collect::<Vec<_>>(),
        "stage_rise_kg": stage_rise,
        "design_max_kg": design_max_kg,
        "per_law": per_law,
        "paired": paired,
    }))
}

/// Why the checked-in results may not be those of this code: FMU hashes and the plan's
/// fingerprint against the checked-in provenance. Empty: fresh.
pub fn stale_reasons(recorded: &Value, fmus_now: &[Value], fingerprint_now: &str) -> Vec<String> {
    let mut why = Vec::new();
    let then: BTreeMap<String, String> = recorded["fmus"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| {
                    Some((
                        f["file"].as_str()?.to_string(),
                        f["fnv1a64"].as_str()?.to_string(),
                    ))
                })
                .collect()
        })
        .unwrap_or_default();
    for f in fmus_now {
        let (Some(file), Some(hash)) = (f["file"].as_str(), f["fnv1a64"].as_str()) else {
            continue;
        };
        match then.get(file) {
            Some(h) if h == hash => {}
            Some(h) => why.push(format!(
                "{file} is {hash} now, the results were made with {h}"
            )),
            None => why.push(format!("{file}: the provenance has no hash of it")),
        }
    }
    match recorded["fingerprint"].as_str() {
        Some(f) if f == fingerprint_now => {}
        Some(f) => why.push(format!(
            "{SWEEP} plans fingerprint {fingerprint_now} now, the results are of plan {f}"
        )),
        None => why.push("the provenance has no plan fingerprint".to_string()),
    }
    why
}

/// The fingerprint of the sweep plan as `harness sweep` computes it (the base scenario
/// is described by a one-step run).
pub fn fingerprint(root: &Path) -> Result<String, String> {
    cosim::fmi2::logging::install(false);
    let study = sweep::Study::load(
        &root.join(SWEEP),
        &crate::sweep_runner::StudyRunner::default(),
    )
    .map_err(|e| e.to_string())?;
    Ok(study.fingerprint())
}

/// Adopt a finished `harness sweep` of [`SWEEP`] in `dir`: check its records are of the
/// current plan and all there, copy its results.csv to [`RESULTS`] and write
/// [`PROVENANCE`] (commit, FMU hashes, fingerprint, command, wall time).
pub fn adopt(root: &Path, dir: &Path, fmus: &[Value]) -> Result<String, String> {
    let fp = fingerprint(root)?;
    let points = dir.join("points");
    let entries =
        std::fs::read_dir(&points).map_err(|e| format!("cannot read {}: {e}", points.display()))?;
    let (mut n, mut seconds) = (0usize, 0.0f64);
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !name.ends_with(".json") || name.starts_with('.') {
            continue;
        }
        let r = read_json(&e.path())?;
        if r["fingerprint"].as_str() != Some(fp.as_str()) {
            return Err(format!(
                "{}: a record of plan {} (the current plan of {SWEEP} is {fp}): rerun the sweep",
                e.path().display(),
                r["fingerprint"]
            ));
        }
        seconds += r["seconds"].as_f64().unwrap_or(0.0);
        n += 1;
    }
    let csv = dir.join("results.csv");
    let table = Table::read(&csv)?;
    if table.rows.len() != n || n == 0 {
        return Err(format!(
            "{}: {} rows but {n} point records: the sweep has not finished",
            csv.display(),
            table.rows.len()
        ));
    }
    let status = table.col("status")?;
    let failed = table.rows.iter().filter(|r| r[status] != "ok").count();
    let dest = root.join(RESULTS);
    if let Some(p) = dest.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("cannot create {}: {e}", p.display()))?;
    }
    std::fs::copy(&csv, &dest)
        .map_err(|e| format!("cannot copy {} to {}: {e}", csv.display(), dest.display()))?;
    let prov = json!({
        "made_by": format!("{REFRESH} (harness sweep {SWEEP} --jobs N --out DIR; harness reproduce --adopt-robustness DIR)"),
        "sweep": SWEEP,
        "fingerprint": fp,
        "git": provenance::git(root),
        "tools": provenance::tools(root),
        "fmus": fmus,
        "points": n,
        "failed": failed,
        "run_seconds_total": seconds,
        "results_fnv1a64": format!("{:016x}", provenance::fnv1a64(&std::fs::read(&dest).unwrap_or_default())),
    });
    let path = root.join(PROVENANCE);
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&prov).expect("serializes") + "\n",
    )
    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(format!(
        "robustness: adopted {n} points ({failed} failed) of {} into {RESULTS}",
        dir.display()
    ))
}

/// The report's robustness document: the statistics of the checked-in results, their
/// provenance and whether they are stale. Missing results give a document that says so
/// (the report then shows the command that makes them).
pub fn document(root: &Path, fmus_now: &[Value]) -> Value {
    let results = root.join(RESULTS);
    if !results.is_file() {
        return json!({ "status": "missing", "results": RESULTS, "refresh": REFRESH });
    }
    let recorded = read_json(&root.join(PROVENANCE)).unwrap_or(Value::Null);
    let design_max = suspension::control::ControllerParams::default().m_max;
    let computed = Table::read(&results).and_then(|t| {
        let stats = statistics(&t, stage_rise_kg(root)?, design_max)?;
        Ok(stats)
    });
    let mut doc = match computed {
        Ok(s) => s,
        Err(e) => {
            return json!({ "status": "unreadable", "error": e, "results": RESULTS, "refresh": REFRESH })
        }
    };
    let reasons = match fingerprint(root) {
        Ok(fp) => stale_reasons(&recorded, fmus_now, &fp),
        Err(e) => vec![format!("the sweep file cannot be planned: {e}")],
    };
    let bytes = std::fs::read(&results).unwrap_or_default();
    let hash = format!("{:016x}", provenance::fnv1a64(&bytes));
    let mut reasons = reasons;
    if recorded["results_fnv1a64"].as_str() != Some(hash.as_str()) {
        reasons.push(format!(
            "{RESULTS} (hash {hash}) is not the file its provenance describes"
        ));
    }
    doc["status"] = json!(if reasons.is_empty() { "fresh" } else { "stale" });
    doc["stale_reasons"] = json!(reasons);
    doc["results"] = json!(RESULTS);
    doc["refresh"] = json!(REFRESH);
    doc["provenance"] = recorded;
    doc
}

/// Empirical CDF per law of each metric, one panel per metric.
pub fn figure(root: &Path, path: &Path) -> Result<bool, String> {
    let results = root.join(RESULTS);
    if !results.is_file() {
        return Ok(false);
    }
    let t = Table::read(&results)?;
    let status = t.col("status")?;
    let mut fig = Figure::new(format!(
        "Robustness: {} conditions per law, empirical CDFs",
        by_law(&t)?.first().map_or(0, |(_, r)| r.len())
    ))
    .layout(Layout::Rows)
    .size(1000, 1800);
    for (name, label, unit, factor) in METRICS {
        let c = t.col(name)?;
        let mut panel = Panel::new(format!("{label} ({unit})"), "fraction of conditions")
            .y_range(0.0, 1.0)
            .legend(LegendPosition::LowerRight);
        for (law, rows) in by_law(&t)? {
            let mut v: Vec<f64> = rows
                .iter()
                .filter(|r| r[status] == "ok")
                .filter_map(|r| number(&r[c]))
                .map(|x| x * factor)
                .collect();
            v.sort_by(f64::total_cmp);
            let n = v.len() as f64;
            // A step line: up by 1/n at each value.
            let mut pts = Vec::with_capacity(2 * v.len());
            for (k, x) in v.iter().enumerate() {
                pts.push((*x, k as f64 / n));
                pts.push((*x, (k + 1) as f64 / n));
            }
            panel = panel.series(Series::line(law, pts));
        }
        fig = fig.panel(panel);
    }
    fig.save_png(path).map_err(|e| e.to_string())?;
    Ok(true)
}

#[cfg(test)]
mod tests {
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
        assert!(stale_reasons(&recorded, &now, "aaaa").is_empty());
        let changed = [fmu("p.fmu", "1111"), fmu("c.fmu", "3333")];
        let why = stale_reasons(&recorded, &changed, "aaaa");
        assert_eq!(why.len(), 1, "{why:?}");
        assert!(why[0].contains("c.fmu") && why[0].contains("3333") && why[0].contains("2222"));
        let why = stale_reasons(&recorded, &now, "bbbb");
        assert!(why.len() == 1 && why[0].contains("bbbb"), "{why:?}");
        assert_eq!(stale_reasons(&Value::Null, &now, "aaaa").len(), 3);
    }

    fn table(rows: &[[&str; 7]]) -> Table {
        let mut header: Vec<String> = ["law", "load_kg"].map(String::from).to_vec();
        header.extend(METRICS.iter().map(|m| m.0.to_string()));
        header.push("status".into());
        Table {
            header,
            rows: rows
                .iter()
                .map(|r| {
                    let mut v: Vec<String> = r[..6].iter().map(|s| s.to_string()).collect();
                    v.push(r[6].to_string());
                    v
                })
                .collect(),
        }
    }

    #[test]
    fn statistics_per_law_skip_failed_rows_and_pair_conditions() {
        let t = table(&[
            ["adaptive", "300", "1", "0.5", "2", "0.001", "ok"],
            ["adaptive", "350", "3", "0.7", "40", "0.003", "ok"],
            ["adaptive", "290", "", "", "", "", "failed"],
            ["pi", "300", "2", "0.4", "5", "0.002", "ok"],
            ["pi", "350", "2", "0.8", "50", "0.004", "ok"],
            ["pi", "290", "9", "0.9", "9", "0.009", "ok"],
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
            ["adaptive", "300", "1", "0.5", "2", "0.001", "ok"],
            ["pi", "300", "2", "0.4", "5", "0.002", "ok"],
            ["pi", "350", "2", "0.8", "50", "0.004", "ok"],
        ]);
        assert!(statistics(&t, 60.0, 380.0).unwrap_err().contains("paired"));
    }
}

//! The robustness studies of the report (issues 12 and 13): Monte Carlo sweeps of 200
//! random conditions (road seed, speed, load, delay scale) run for each of the three laws,
//! one per gain preset ([`STUDIES`]): [`PAPER`] (`studies/robustness.json`: the base
//! scenario's `gains = "paper"`) and [`TUNED`] (`studies/robustness_tuned.json`: the same
//! seed and axes, so the same conditions, with `controller.gains = "tuned"` set on every
//! point).
//!
//! The 600 runs of 20 s of a study take minutes, more than the reproduction's budget, so
//! the report reads a checked-in `results.csv` per study ([`Study::results`]) made by the
//! documented command (`scripts/robustness`: `harness sweep`, then `harness reproduce
//! --adopt-robustness DIR` / `--adopt-robustness-tuned DIR`), with its provenance beside
//! it ([`Study::provenance`]: the commit, the FMU hashes, the sweep plan's fingerprint).
//! Each reproduction compares that provenance with the FMUs it runs and the plan the sweep
//! file gives now; a difference marks the section and the JSON `stale` and is printed as
//! a warning, so an outdated table cannot pass unnoticed.
//!
//! Statistics per law over the conditions that ran: P50 and P95 (linear interpolation
//! between order statistics, numpy's default) and the worst (largest) value. Paired
//! comparisons pair condition `k` of one law (or study) with condition `k` of the other,
//! after checking that both rows have the same condition (every [`CONDITIONS`] column).
//!
//! The report's document (`report/robustness.json`) is the paper study's at the top level
//! (its keys as before the tuned study existed) with the tuned study's under
//! [`TUNED_KEY`], which also holds the paired comparison of each law's tuned preset with
//! its paper preset, condition by condition ([`versus`]).

use super::provenance;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::Path;
use suspension::control::{ControllerParams, GainPreset};

/// One robustness study of the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Study {
    /// Short name ("paper", "tuned"): messages and the figure's title.
    pub name: &'static str,
    /// The gain preset every point runs with (the estimator's range comes from it).
    pub preset: GainPreset,
    /// The sweep file, relative to the workspace root.
    pub sweep: &'static str,
    /// The checked-in results of [`Study::sweep`].
    pub results: &'static str,
    /// How [`Study::results`] was made.
    pub provenance: &'static str,
    /// The figure in the report folder.
    pub figure: &'static str,
    /// The `harness reproduce` option that adopts a finished sweep of it.
    pub adopt_option: &'static str,
    /// The study whose [`PROPOSED`] law the figure draws dashed behind this one's.
    pub behind: Option<&'static Study>,
}

/// The paper preset's study (issue 12): the base scenario pins `gains = "paper"`.
pub const PAPER: Study = Study {
    name: "paper",
    preset: GainPreset::Paper,
    sweep: "studies/robustness.json",
    results: "studies/results/robustness.csv",
    provenance: "studies/results/robustness.provenance.json",
    figure: "robustness.png",
    adopt_option: "--adopt-robustness",
    behind: None,
};

/// The tuned preset's study (issue 13): [`PAPER`]'s conditions with `gains = "tuned"`.
pub const TUNED: Study = Study {
    name: "tuned",
    preset: GainPreset::Tuned,
    sweep: "studies/robustness_tuned.json",
    results: "studies/results/robustness_tuned.csv",
    provenance: "studies/results/robustness_tuned.provenance.json",
    figure: "robustness_tuned.png",
    adopt_option: "--adopt-robustness-tuned",
    behind: Some(&PAPER),
};

/// Every study, in the report's order.
pub const STUDIES: [Study; 2] = [PAPER, TUNED];

/// The key of the tuned study's document inside the report's robustness document.
pub const TUNED_KEY: &str = "tuned";

/// The paper study's sweep file (kept for the callers of the single-study version).
pub const SWEEP: &str = PAPER.sweep;
/// The paper study's checked-in results.
pub const RESULTS: &str = PAPER.results;
/// How [`RESULTS`] was made.
pub const PROVENANCE: &str = PAPER.provenance;
/// The command that remakes the results of every study.
pub const REFRESH: &str = "scripts/robustness";
/// The paper study's figure.
pub const FIGURE: &str = PAPER.figure;

/// The results.csv columns that make a condition: a paired comparison checks them equal.
pub const CONDITIONS: [&str; 4] = ["road_seed", "v_kmh", "load_kg", "delay_x_tau3"];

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

/// results.csv read back: the file it came from, the header and the rows as text cells.
pub struct Table {
    /// The file, for messages.
    pub file: String,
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
        Ok(Table {
            file: path.display().to_string(),
            header,
            rows,
        })
    }

    pub fn col(&self, name: &str) -> Result<usize, String> {
        self.header.iter().position(|h| h == name).ok_or_else(|| {
            format!(
                "{} has no column `{name}` (has: {})",
                self.file,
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

/// Checks that `a` (of table `ta`) and `b` (of `tb`) are the same conditions, row by row:
/// as many rows and every [`CONDITIONS`] cell the same text.
fn check_same_conditions(
    (ta, a, what_a): (&Table, &[&Vec<String>], &str),
    (tb, b, what_b): (&Table, &[&Vec<String>], &str),
) -> Result<(), String> {
    if a.len() != b.len() {
        return Err(format!(
            "{what_a} has {} conditions, {what_b} {}: not a paired study",
            a.len(),
            b.len()
        ));
    }
    for c in CONDITIONS {
        let (ca, cb) = (ta.col(c)?, tb.col(c)?);
        if let Some(k) = (0..a.len()).find(|&k| a[k][ca] != b[k][cb]) {
            return Err(format!(
                "condition {k}: {what_a} has {c} = {}, {what_b} {c} = {}: not a paired study",
                a[k][ca], b[k][cb]
            ));
        }
    }
    Ok(())
}

fn number(cell: &str) -> Option<f64> {
    cell.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// Per metric: in how many conditions (both runs `ok` with a value) `mine` is lower than
/// `theirs` (key `lower`) and how many such pairs there are.
fn lower_counts(
    t: &Table,
    mine: &[&Vec<String>],
    u: &Table,
    theirs: &[&Vec<String>],
    lower: &str,
) -> Result<Value, String> {
    let (sa, sb) = (t.col("status")?, u.col("status")?);
    let mut m = serde_json::Map::new();
    for (name, ..) in METRICS {
        let (ca, cb) = (t.col(name)?, u.col(name)?);
        let pairs: Vec<(f64, f64)> = mine
            .iter()
            .zip(theirs)
            .filter(|(a, b)| a[sa] == "ok" && b[sb] == "ok")
            .filter_map(|(a, b)| Some((number(&a[ca])?, number(&b[cb])?)))
            .collect();
        m.insert(
            name.to_string(),
            json!({
                "pairs": pairs.len(),
                lower: pairs.iter().filter(|(a, b)| a < b).count(),
            }),
        );
    }
    Ok(Value::Object(m))
}

/// How far the mass stages rise above the load: the base scenario's `plant.m_s` table
/// (largest value minus the first) of the sweep file `sweep`, to tell the conditions whose
/// heaviest stage stays within the estimator's range.
pub fn stage_rise_kg(root: &Path, sweep: &str) -> Result<f64, String> {
    let spec: Value = read_json(&root.join(sweep))?;
    let base = spec["base"]
        .as_str()
        .ok_or_else(|| format!("{sweep}: `base` is not a file name"))?;
    let base_path = root.join(sweep).parent().unwrap_or(root).join(base);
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

/// The statistics document of one study from its results table: per law the counts and
/// each metric's statistics, over all conditions and over those whose heaviest stage
/// (load + `stage_rise`) is within the estimator's range (`design_max_kg`), and the paired
/// comparison of [`PROPOSED`] with each other law (the laws' rows checked to be the same
/// conditions).
pub fn statistics(t: &Table, stage_rise: f64, design_max_kg: f64) -> Result<Value, String> {
    let laws = by_law(t)?;
    let status = t.col("status")?;
    let load = t.col("load_kg")?;
    let conditions = laws.first().map_or(0, |(_, r)| r.len());
    if let Some((first, rows)) = laws.first() {
        for (l, r) in &laws[1..] {
            check_same_conditions(
                (t, rows, &format!("{}: law `{first}`", t.file)),
                (t, r, &format!("law `{l}`")),
            )?;
        }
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
            paired.insert(
                other.clone(),
                lower_counts(t, mine, t, theirs, "proposed_lower")?,
            );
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

/// Each law's tuned preset against its paper preset on the same conditions: per law of
/// `tuned` that `paper` has too (in `tuned`'s order), the number of conditions and per
/// metric the pairs (both runs `ok`) and in how many of them the tuned preset's value is
/// the lower (`tuned_lower`). Rows are paired by their position within the law, after
/// checking that both are the same condition.
pub fn versus(tuned: &Table, paper: &Table) -> Result<Value, String> {
    let theirs = by_law(paper)?;
    let mut out = serde_json::Map::new();
    for (law, mine) in by_law(tuned)? {
        let Some((_, theirs)) = theirs.iter().find(|(l, _)| *l == law) else {
            continue;
        };
        check_same_conditions(
            (tuned, &mine, &format!("{}: law `{law}`", tuned.file)),
            (paper, theirs, &format!("{}: law `{law}`", paper.file)),
        )?;
        let mut m = match lower_counts(tuned, &mine, paper, theirs, "tuned_lower")? {
            Value::Object(m) => m,
            _ => unreachable!("lower_counts gives an object"),
        };
        m.insert("conditions".into(), json!(mine.len()));
        out.insert(law, Value::Object(m));
    }
    Ok(Value::Object(out))
}

/// The tuned [`PROPOSED`] law against each other law's paper preset (a baseline's
/// controller.md specification) on the same conditions: per such law of `paper`, the
/// pairs and in how many the tuned proposed law is the lower (`proposed_lower`). A tuned
/// baseline can do worse than its specification off its tuning cases; this is the
/// comparison with the better of the two.
pub fn versus_spec(tuned: &Table, paper: &Table) -> Result<Value, String> {
    let mine = by_law(tuned)?;
    let Some((_, mine)) = mine.iter().find(|(l, _)| l == PROPOSED) else {
        return Ok(json!({}));
    };
    let mut out = serde_json::Map::new();
    for (law, theirs) in by_law(paper)?.iter().filter(|(l, _)| l != PROPOSED) {
        check_same_conditions(
            (tuned, mine, &format!("{}: law `{PROPOSED}`", tuned.file)),
            (paper, theirs, &format!("{}: law `{law}`", paper.file)),
        )?;
        out.insert(
            law.clone(),
            lower_counts(tuned, mine, paper, theirs, "proposed_lower")?,
        );
    }
    Ok(Value::Object(out))
}

/// What the tunes ran (studies/tune_*.json and refine*.json: each case's plant road class, seed and
/// speed), to show that a study's conditions are held out: the road seeds of the cases on
/// a road (not flat), their speeds, and how many of `t`'s conditions use such a seed.
pub fn held_out(root: &Path, t: &Table) -> Result<Value, String> {
    let dir = root.join("studies");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| format!("cannot read {}: {e}", dir.display()))?
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| (n.starts_with("tune_") || n.starts_with("refine")) && n.ends_with(".json"))
        .collect();
    files.sort();
    let (mut seeds, mut speeds) = (Vec::<i64>::new(), Vec::<f64>::new());
    for f in &files {
        let spec = read_json(&dir.join(f))?;
        for (k, case) in spec["cases"].as_array().into_iter().flatten().enumerate() {
            let scn = match &case["base"] {
                Value::String(p) => read_json(&dir.join(p))?,
                v => v.clone(),
            };
            let plant = scn["fmus"]
                .as_array()
                .and_then(|a| a.iter().find(|x| x["name"] == "plant"))
                .ok_or_else(|| format!("studies/{f}: cases[{k}] has no `plant` FMU"))?;
            let p = &plant["parameters"];
            if p["road_class"].as_str() == Some("flat") {
                continue;
            }
            let seed = p["road_seed"].as_i64().ok_or_else(|| {
                format!(
                    "studies/{f}: cases[{k}]: plant.road_seed is {}, not an integer",
                    p["road_seed"]
                )
            })?;
            if !seeds.contains(&seed) {
                seeds.push(seed);
            }
            if let Some(v) = p["v"].as_f64() {
                if !speeds.contains(&v) {
                    speeds.push(v);
                }
            }
        }
    }
    seeds.sort_unstable();
    speeds.sort_by(f64::total_cmp);
    let seed_col = t.col("road_seed")?;
    let hits = t
        .rows
        .iter()
        .filter(|r| r[seed_col].parse::<i64>().is_ok_and(|s| seeds.contains(&s)))
        .count();
    Ok(json!({
        "tune_files": files.iter().map(|f| format!("studies/{f}")).collect::<Vec<_>>(),
        "road_seeds": seeds,
        "speeds_kmh": speeds,
        "rows_with_a_tuning_seed": hits,
    }))
}

/// Why the checked-in results may not be those of this code: FMU hashes and the plan's
/// fingerprint (of the sweep file `sweep`) against the checked-in provenance. Empty: fresh.
pub fn stale_reasons(
    recorded: &Value,
    fmus_now: &[Value],
    fingerprint_now: &str,
    sweep: &str,
) -> Vec<String> {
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
            "{sweep} plans fingerprint {fingerprint_now} now, the results are of plan {f}"
        )),
        None => why.push("the provenance has no plan fingerprint".to_string()),
    }
    why
}

/// The fingerprint of the plan of the sweep file `sweep` as `harness sweep` computes it
/// (the base scenario is described by a one-step run).
pub fn fingerprint(root: &Path, sweep: &str) -> Result<String, String> {
    cosim::fmi2::logging::install(false);
    let study = sweep::Study::load(
        &root.join(sweep),
        &crate::sweep_runner::StudyRunner::default(),
    )
    .map_err(|e| e.to_string())?;
    Ok(study.fingerprint())
}

/// Adopt a finished `harness sweep` of `study`'s sweep file in `dir`: check its records
/// are of the current plan and all there, copy its results.csv to [`Study::results`] and
/// write [`Study::provenance`] (commit, FMU hashes, fingerprint, command, wall time).
pub fn adopt(root: &Path, dir: &Path, fmus: &[Value], study: &Study) -> Result<String, String> {
    let sweep = study.sweep;
    let fp = fingerprint(root, sweep)?;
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
                "{}: a record of plan {} (the current plan of {sweep} is {fp}): rerun the sweep of {sweep} (or adopt this folder with the option of its own study)",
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
    let dest = root.join(study.results);
    if let Some(p) = dest.parent() {
        std::fs::create_dir_all(p).map_err(|e| format!("cannot create {}: {e}", p.display()))?;
    }
    std::fs::copy(&csv, &dest)
        .map_err(|e| format!("cannot copy {} to {}: {e}", csv.display(), dest.display()))?;
    let prov = json!({
        "made_by": format!("{REFRESH} (harness sweep {sweep} --jobs N --out DIR; harness reproduce {} DIR)", study.adopt_option),
        "sweep": sweep,
        "fingerprint": fp,
        "git": provenance::git(root),
        "tools": provenance::tools(root),
        "fmus": fmus,
        "points": n,
        "failed": failed,
        "run_seconds_total": seconds,
        "results_fnv1a64": format!("{:016x}", provenance::fnv1a64(&std::fs::read(&dest).unwrap_or_default())),
    });
    let path = root.join(study.provenance);
    std::fs::write(
        &path,
        serde_json::to_string_pretty(&prov).expect("serializes") + "\n",
    )
    .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let label = if *study == PAPER {
        "robustness".to_string()
    } else {
        format!("robustness ({})", study.name)
    };
    Ok(format!(
        "{label}: adopted {n} points ({failed} failed) of {} into {}",
        dir.display(),
        study.results
    ))
}

/// One study's document: the statistics of its checked-in results, their provenance and
/// whether they are stale. Missing results give a document that says so (the report then
/// shows the command that makes them).
pub fn document(root: &Path, fmus_now: &[Value], study: &Study) -> Value {
    let results = root.join(study.results);
    if !results.is_file() {
        return json!({ "status": "missing", "results": study.results, "refresh": REFRESH });
    }
    let recorded = read_json(&root.join(study.provenance)).unwrap_or(Value::Null);
    let design_max = ControllerParams::preset(study.preset).m_max;
    let computed = Table::read(&results).and_then(|t| {
        let stats = statistics(&t, stage_rise_kg(root, study.sweep)?, design_max)?;
        Ok(stats)
    });
    let mut doc = match computed {
        Ok(s) => s,
        Err(e) => {
            return json!({ "status": "unreadable", "error": e, "results": study.results, "refresh": REFRESH })
        }
    };
    let reasons = match fingerprint(root, study.sweep) {
        Ok(fp) => stale_reasons(&recorded, fmus_now, &fp, study.sweep),
        Err(e) => vec![format!("the sweep file cannot be planned: {e}")],
    };
    let bytes = std::fs::read(&results).unwrap_or_default();
    let hash = format!("{:016x}", provenance::fnv1a64(&bytes));
    let mut reasons = reasons;
    if recorded["results_fnv1a64"].as_str() != Some(hash.as_str()) {
        reasons.push(format!(
            "{} (hash {hash}) is not the file its provenance describes",
            study.results
        ));
    }
    doc["status"] = json!(if reasons.is_empty() { "fresh" } else { "stale" });
    doc["stale_reasons"] = json!(reasons);
    doc["results"] = json!(study.results);
    doc["refresh"] = json!(REFRESH);
    doc["provenance"] = recorded;
    doc
}

/// The report's robustness document: [`PAPER`]'s [`document`] with [`TUNED`]'s under
/// [`TUNED_KEY`]; where the tuned results are readable, that one also has `versus_paper`
/// (each law's tuned preset against its paper preset, [`versus`]), `versus_spec` (the
/// tuned proposed law against each baseline's paper preset, [`versus_spec`]; both `null` with
/// `versus_paper_error` where the paper results are missing, unreadable or of other
/// conditions) and `held_out` (what the tunes ran, [`held_out`]; or `held_out_error`).
pub fn documents(root: &Path, fmus_now: &[Value]) -> Value {
    let mut doc = document(root, fmus_now, &PAPER);
    let mut tuned = document(root, fmus_now, &TUNED);
    if tuned.get("per_law").is_some() {
        let table = Table::read(&root.join(TUNED.results));
        let vs = table.as_ref().map_err(Clone::clone).and_then(|t| {
            let paper = root.join(PAPER.results);
            if !paper.is_file() {
                return Err(format!("{} is missing", PAPER.results));
            }
            let paper = Table::read(&paper)?;
            Ok((versus(t, &paper)?, versus_spec(t, &paper)?))
        });
        match vs {
            Ok((v, s)) => {
                tuned["versus_paper"] = v;
                tuned["versus_spec"] = s;
            }
            Err(e) => {
                tuned["versus_paper"] = Value::Null;
                tuned["versus_spec"] = Value::Null;
                tuned["versus_paper_error"] = json!(e);
            }
        }
        match table.and_then(|t| held_out(root, &t)) {
            Ok(h) => tuned["held_out"] = h,
            Err(e) => {
                tuned["held_out"] = Value::Null;
                tuned["held_out_error"] = json!(e);
            }
        }
    }
    doc[TUNED_KEY] = tuned;
    doc
}

/// The studies of [`documents`]' document: each with its part of it (`None`: the document
/// has none, as one written before the tuned study).
pub fn parts(doc: &Value) -> [(Study, Option<&Value>); 2] {
    [
        (PAPER, (!doc.is_null()).then_some(doc)),
        (TUNED, doc.get(TUNED_KEY)),
    ]
}

mod figure;
pub use figure::{figure, figures};

#[cfg(test)]
mod tests;

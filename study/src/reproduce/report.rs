//! REPORT.md from two files beside this one: `report/claims.toml`, the paper's claims as a
//! table (per claim: its id, the paper's statement, the rows with the numbers each cites, the
//! rule that gives the verdict and the reasons; issue 13's targets likewise, with a verdict
//! per gain preset; the paper's Table 3), and `report/report.md.j2`, the prose and
//! the other tables (a minijinja template). Both name numbers by their registry keys
//! ([`Src`]: a run's summary or derived metrics at a JSON pointer, the bench results, the
//! paper's table, a calculation on those); every number printed goes through [`Numbers`]
//! (formatted, recorded in the order of the cells). A key the registry lacks (a run not in
//! the plan, a field a complete run's JSON does not have, a name the template never
//! defined) is an error naming it; a value the data has not (an index past the end, a
//! null, a run that did not finish) prints as the row's placeholder.

use super::exec::RunData;
use super::numbers::{format, Entry, Numbers, Op, Sources, Src};
use super::plan::{RunSpec, HELD_OUT_SEEDS, MEAS_FILTER_HZ};
use minijinja::value::{Kwargs, Object, Value as J};
use minijinja::{Environment, Error, ErrorKind, UndefinedBehavior};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::sync::{Arc, Mutex};

mod claims;
mod registry;

use claims::*;
pub use claims::{TargetVerdict, TargetVerdictRow};
use registry::*;

pub const TEMPLATE: &str = include_str!("report/report.md.j2");
pub const CLAIMS: &str = include_str!("report/claims.toml");

/// The line that holds the timing: the only line that differs between two invocations.
pub const TIMING_PREFIX: &str = "Wall time:";
/// Placeholder replaced by the timing line once everything else is done.
pub const TIMING_MARK: &str = "@@TIMING@@";

pub struct Ctx<'a> {
    pub runs: &'a BTreeMap<String, RunData>,
    pub specs: &'a [RunSpec],
    pub bench: &'a Value,
    pub provenance: &'a Value,
    pub quick_stop: Option<f64>,
    pub figures: &'a [String],
    pub threads: usize,
    /// The robustness studies' document (`robustness::documents`: the paper preset's, the
    /// tuned preset's under `tuned`); `None`: no section (a report folder written before
    /// the study was part of the report; one without `tuned` has no tuned subsection).
    pub robustness: Option<&'a Value>,
}

/// A verdict of one claim on one connection.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    HoldsOnlyWithoutRoad,
    /// Meets the bound on road B but not on the flat road (a comparison can do that).
    HoldsOnlyWithRoad,
    DoesNotHold,
    NotMeasured,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::HoldsOnlyWithoutRoad => "holds only without road",
            Verdict::HoldsOnlyWithRoad => "holds on road B, not without road",
            Verdict::DoesNotHold => "does not hold",
            Verdict::NotMeasured => "not measured",
        }
    }
    /// From the bound's test on the flat road and on road B (`None`: no value).
    pub fn of(flat: Option<bool>, road: Option<bool>) -> Verdict {
        match (flat, road) {
            (Some(true), Some(true)) => Verdict::Holds,
            (Some(true), Some(false)) => Verdict::HoldsOnlyWithoutRoad,
            (Some(false), Some(true)) => Verdict::HoldsOnlyWithRoad,
            (Some(false), _) => Verdict::DoesNotHold,
            (Some(true), None) | (None, _) => Verdict::NotMeasured,
        }
    }
    fn name(self) -> String {
        serde_json::to_value(self)
            .expect("serializes")
            .as_str()
            .unwrap_or("")
            .to_string()
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct VerdictRow {
    pub claim: String,
    pub connection: String,
    pub runs: String,
    pub measure: String,
    pub without_road: String,
    pub with_road: String,
    pub verdict: Verdict,
    pub reason: String,
}

pub struct Report {
    pub markdown: String,
    pub entries: Vec<Entry>,
    pub verdicts: Vec<VerdictRow>,
    /// Issue 13's targets, per preset.
    pub targets: Vec<TargetVerdictRow>,
    pub console: String,
}

/// REPORT.md from the shipped template and claims table.
pub fn try_write(ctx: &Ctx, numbers: &mut Numbers) -> Result<Report, String> {
    render(ctx, numbers, TEMPLATE, CLAIMS)
}

/// REPORT.md from a template and a claims table (the shipped ones, or edited copies in a
/// test); an error names the template line and the key or name it lacks.
pub fn render(
    ctx: &Ctx,
    numbers: &mut Numbers,
    template: &str,
    claims: &str,
) -> Result<Report, String> {
    render_inner(ctx, numbers, template, claims).map_err(|e| format!("{e:#}"))
}

fn render_inner(
    ctx: &Ctx,
    numbers: &mut Numbers,
    template: &str,
    claims: &str,
) -> Result<Report, Error> {
    let reg = Arc::new(Reg {
        planned: ctx.specs.iter().map(|s| s.name.clone()).collect(),
        runs: ctx
            .runs
            .iter()
            .map(|(k, r)| {
                (
                    k.clone(),
                    (r.summary.clone(), r.derived.clone(), r.complete()),
                )
            })
            .collect(),
        bench: ctx.bench.clone(),
        robustness: ctx.robustness.cloned().unwrap_or(Value::Null),
        entries: Mutex::new(Vec::new()),
    });
    let mut env = environment(&reg);
    let claims: Claims =
        toml::from_str(claims).map_err(|e| fail(format!("report/claims.toml: {e}")))?;
    // The paper's keys of one Table 3 RMSE column, one per window.
    let windows: Vec<(String, [f64; 3])> = claims
        .paper_table3
        .iter()
        .map(|w| (w.window.clone(), w.rmse))
        .collect();
    env.add_function(
        "paper_column",
        move |what: String| -> Result<Vec<J>, Error> {
            let col = ["RMSE baseline", "RMSE proposed", "RMSE improvement %"]
                .iter()
                .position(|c| *c == what)
                .ok_or_else(|| fail(format!("report: no paper column `{what}`")))?;
            Ok(windows
                .iter()
                .map(|(w, v)| {
                    J::from_object(Key(Src::Paper {
                        what: format!("Table 3 {w} {what}"),
                        value: v[col],
                    }))
                })
                .collect())
        },
    );
    let paper_t3 = paper_rows(&claims.paper_table3);
    let quick = ctx.quick_stop.is_some();
    let (tables, verdicts) = claim_rows(&env, &reg, quick, &claims, &paper_t3)?;
    let (target_tables, targets) = target_rows(&env, &reg, quick, &claims, &paper_t3)?;
    let plant = |name: &'static str| {
        move |s: &Value| {
            let v = &s["fmus"][0]["parameters"][name];
            Some(v.as_str().map_or_else(|| v.to_string(), str::to_string))
        }
    };
    let setup = minijinja::context! {
        step => distinct(ctx, |s| s["step"].as_f64().map(|x| format!("{} ms", x * 1e3))),
        coupling => distinct(ctx, |s| {
            let order: Vec<&str> = s["coupling"]["order"].as_array()?.iter().filter_map(Value::as_str).collect();
            Some(format!("{} ({})", s["coupling"]["scheme"].as_str()?, order.join(" then ")))
        }),
        seeds => distinct(ctx, plant("road_seed")),
        roads => distinct(ctx, plant("road_class")),
        init => distinct(ctx, plant("init_mode")),
    };
    let specs: Vec<J> = ctx
        .specs
        .iter()
        .map(|s| {
            minijinja::context! {
                name => s.name, scenario => s.file_label(), changes => s.changes_label(),
                complete => ctx.runs.get(&s.name).map(RunData::complete),
            }
        })
        .collect();
    let markdown = env.render_str(template, minijinja::context! {
        prov => J::from_serialize(ctx.provenance), bench_doc => J::from_serialize(ctx.bench),
        robust_doc => J::from_serialize(ctx.robustness), robust_tuned => robust_study(&super::robustness::TUNED),
        quick_stop => ctx.quick_stop.map(|t| t.to_string()), figures => ctx.figures,
        setup, specs, tables, timing_mark => TIMING_MARK, meas_filter_hz => MEAS_FILTER_HZ.to_string(),
        held_out_seeds => HELD_OUT_SEEDS.to_vec(), tune => tune_settings(),
        paper_t3, target_tables,
    })?;
    numbers
        .entries
        .append(&mut reg.entries.lock().expect("not poisoned"));
    let mut console = format!(
        "{:<34} {:<13} {:<24} {:>9} {:>9}  claim [measure]\n",
        "verdict", "connection", "runs", "no road", "road B"
    );
    for v in &verdicts {
        let _ = writeln!(
            console,
            "{:<34} {:<13} {:<24} {:>9} {:>9}  {} [{}]",
            v.verdict.text(),
            v.connection,
            v.runs,
            v.without_road,
            v.with_road,
            v.claim,
            truncate(&v.measure, 70)
        );
    }
    if !targets.is_empty() {
        let _ = writeln!(
            console,
            "\n{:<13} {:<13} {:>9} {:>9}  issue 13 target [measure]",
            "paper", "tuned", "paper", "tuned"
        );
    }
    for t in &targets {
        let v = |v: Option<TargetVerdict>| v.map_or("-", TargetVerdict::text);
        let _ = writeln!(
            console,
            "{:<13} {:<13} {:>9} {:>9}  {}{} [{}]",
            v(t.verdict_paper),
            v(t.verdict_tuned),
            t.paper,
            t.tuned,
            if t.held_out { "(held out) " } else { "" },
            t.target,
            truncate(&t.measure, 70)
        );
    }
    Ok(Report {
        markdown,
        entries: std::mem::take(&mut numbers.entries),
        verdicts,
        targets,
        console,
    })
}

/// The tuned preset as the prose states it (settings, not results): every preset field
/// where `gains = "tuned"` differs from the paper's, and the adaptive tune's budget.
fn tune_settings() -> J {
    use suspension::control::{ControllerParams, FieldValue, GainPreset, PRESET_FIELDS};
    let paper = ControllerParams::preset(GainPreset::Paper);
    let tuned = ControllerParams::preset(GainPreset::Tuned);
    let values: Vec<String> = PRESET_FIELDS
        .iter()
        .filter(|n| tuned.field(n) != paper.field(n))
        .map(|n| {
            let v = match tuned.field(n) {
                Some(FieldValue::Real(x)) => format!("{x}"),
                Some(FieldValue::Integer(k)) => k.to_string(),
                Some(FieldValue::Boolean(b)) => b.to_string(),
                Some(FieldValue::Text(t)) => format!("\"{t}\""),
                None => "-".into(),
            };
            format!("`{n}` = {v}")
        })
        .collect();
    // The tune results behind the trade-off figure: each law's evaluations per stage,
    // which objective terms the chosen adaptive evaluation leaves above 0, or why there
    // are none.
    let results =
        super::tune_results::read(&crate::package::workspace_root().join(super::tune_results::DIR));
    let (missed, results_error) = match &results {
        Ok(t) => (super::tune_results::missed_terms(t), None),
        Err(e) => (Vec::new(), Some(e.clone())),
    };
    let budgets: Vec<Value> = results
        .iter()
        .flatten()
        .map(|t| serde_json::json!({"label": t.label, "budget": t.budget()}))
        .collect();
    J::from_serialize(serde_json::json!({
        "values": values.join(", "), "budgets": budgets,
        "missed_terms": missed, "results_error": results_error,
        "refresh": super::tune_results::REFRESH,
    }))
}

/// A robustness study's files and adopting option, as the prose names them.
fn robust_study(s: &super::robustness::Study) -> J {
    J::from_serialize(serde_json::json!({
        "name": s.name, "sweep": s.sweep, "results": s.results, "provenance": s.provenance,
        "figure": s.figure, "adopt_option": s.adopt_option,
    }))
}

/// [`try_write`]; an error here is a fault of the template or the claims table (both are
/// built in and rendered by the tests), so it stops the program with its message.
pub fn write(ctx: &Ctx, numbers: &mut Numbers) -> Report {
    try_write(ctx, numbers).unwrap_or_else(|e| panic!("{e}"))
}

fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let t: String = s.chars().take(n - 3).collect();
        format!("{t}...")
    }
}

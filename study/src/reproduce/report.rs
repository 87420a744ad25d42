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
    /// The robustness study's document (`robustness::document`); `None`: no section (a
    /// report folder written before the study was part of the report).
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

/// `claims.toml`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Claims {
    /// Appended to a failing verdict's reason on the paper-literal connection.
    literal_note: String,
    /// The paper's Table 3, per window (the template's `paper_t3`).
    paper_table3: Vec<PaperWindow>,
    claim: Vec<Claim>,
    /// Issue 13's targets for the gain presets.
    #[serde(default)]
    target: Vec<Target>,
}

/// One window of the paper's Table 3: RMSE (mm) and RT (s) of the baseline, the proposed
/// law and the improvement (%); no RT where the paper prints "-".
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PaperWindow {
    window: String,
    rmse: [f64; 3],
    rt: Option<[f64; 3]>,
}

/// `paper_table3` as the template indexes it: `(window, rmse x3, rt x3 or none)`.
fn paper_rows(windows: &[PaperWindow]) -> J {
    let rows: Vec<Vec<J>> = windows
        .iter()
        .map(|w| {
            let rt =
                w.rt.map_or([J::from(()), J::from(()), J::from(())], |r| r.map(J::from));
            std::iter::once(J::from(w.window.as_str()))
                .chain(w.rmse.map(J::from))
                .chain(rt)
                .collect()
        })
        .collect();
    J::from(rows)
}

/// The `each` / `let` / `skip` part of a claim or a target.
struct Scope<'a> {
    id: &'a str,
    each: &'a toml::Table,
    lets: &'a toml::Table,
    skip: Option<&'a str>,
}

impl Scope<'_> {
    /// The evaluation contexts: `base` with one value of `each` (if any) and the `let`
    /// names, in order; those where `skip` holds left out.
    fn contexts(
        &self,
        env: &Environment,
        base: &BTreeMap<String, J>,
    ) -> Result<Vec<BTreeMap<String, J>>, Error> {
        let bindings: Vec<Option<(String, J)>> = match self.each.iter().next() {
            Some((k, toml::Value::Array(vs))) => vs
                .iter()
                .map(|v| Some((k.clone(), J::from_serialize(v))))
                .collect(),
            _ => vec![None],
        };
        let mut out = Vec::new();
        for b in bindings {
            let mut ctx = base.clone();
            ctx.extend(b);
            for (name, expr) in self.lets {
                let expr = expr
                    .as_str()
                    .ok_or_else(|| fail(format!("{}: let {name} is not text", self.id)))?;
                let v = eval(env, expr, &ctx)?;
                ctx.insert(name.clone(), v);
            }
            if let Some(s) = self.skip {
                if eval(env, s, &ctx)?.is_true() {
                    continue;
                }
            }
            out.push(ctx);
        }
        Ok(out)
    }
}

/// One of issue 13's targets (`[[target]]` in claims.toml): rows with the paper preset's
/// and the tuned preset's value, each tested by the row's `rule`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Target {
    id: String,
    statement: String,
    /// Not run by any tune (other road seeds, fig6b, road C, 400 kg, the 200 s run).
    #[serde(default)]
    held_out: bool,
    #[serde(default)]
    each: toml::Table,
    #[serde(default, rename = "let")]
    lets: toml::Table,
    skip: Option<String>,
    row: Vec<TargetRow>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TargetRow {
    /// Template; default: the statement on a row with a rule, empty on a detail row.
    target: Option<String>,
    measure: String,
    runs: String,
    /// Expressions: the paper preset's value, the tuned preset's (a key, or a text).
    cells: [String; 2],
    decimals: usize,
    #[serde(default = "dash")]
    missing: String,
    /// Expression of `x` (a cell's value; `preset` names the column): the target. A row
    /// with a rule gets a verdict per preset.
    rule: Option<String>,
    /// `[condition, text]`: the first whose condition holds gives the note (`paper` and
    /// `tuned` are the verdicts' names).
    #[serde(default)]
    reasons: Vec<[String; 2]>,
}

/// A target's verdict for one preset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetVerdict {
    Met,
    NotMet,
    NotMeasured,
}

impl TargetVerdict {
    pub fn text(self) -> &'static str {
        match self {
            TargetVerdict::Met => "met",
            TargetVerdict::NotMet => "not met",
            TargetVerdict::NotMeasured => "not measured",
        }
    }
    fn name(self) -> &'static str {
        match self {
            TargetVerdict::Met => "met",
            TargetVerdict::NotMet => "not_met",
            TargetVerdict::NotMeasured => "not_measured",
        }
    }
}

/// A target row with a rule, as summary.json lists it.
#[derive(Debug, Clone, Serialize)]
pub struct TargetVerdictRow {
    pub id: String,
    pub target: String,
    pub held_out: bool,
    pub runs: String,
    pub measure: String,
    pub paper: String,
    pub tuned: String,
    /// `None` where the cell is a text (the comparison does not apply to that preset).
    pub verdict_paper: Option<TargetVerdict>,
    pub verdict_tuned: Option<TargetVerdict>,
    pub note: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Claim {
    id: String,
    statement: String,
    #[serde(default)]
    ride_height_only: bool,
    /// One variable and its values: the claim's rows once per value.
    #[serde(default)]
    each: toml::Table,
    /// Named expressions, evaluated in order (registry keys, flags for the reasons).
    #[serde(default, rename = "let")]
    lets: toml::Table,
    /// Expression: leave this value out (e.g. its runs are not in the plan).
    skip: Option<String>,
    row: Vec<Row>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Row {
    /// Template; default: the statement on a verdict row, empty on a detail row.
    claim: Option<String>,
    measure: String,
    runs: String,
    /// Expressions: without road, road B, road B low-pass (a key, or a text such as "n/a").
    cells: [String; 3],
    decimals: usize,
    #[serde(default = "dash")]
    missing: String,
    /// Expression of `x`, the cell's value: the paper's bound. A row with a rule or a
    /// verdict gets a verdict (from the first two cells).
    rule: Option<String>,
    /// Expression giving the verdict's name, where the two-road rule does not fit.
    verdict: Option<String>,
    /// `[condition, text]`: the first whose condition holds gives the reason (`verdict`
    /// is the verdict's name).
    #[serde(default)]
    reasons: Vec<[String; 2]>,
}

fn dash() -> String {
    "-".into()
}

fn fail(msg: impl Into<String>) -> Error {
    Error::new(ErrorKind::InvalidOperation, msg.into())
}

/// A registry key as a template value.
#[derive(Debug)]
struct Key(Src);
impl Object for Key {}

/// The registry as the template sees it: an owned copy of the sources (template functions
/// live as long as the environment), the plan's run names, and the cells printed so far.
#[derive(Debug)]
struct Reg {
    planned: BTreeSet<String>,
    runs: BTreeMap<String, (Value, Value, bool)>,
    bench: Value,
    robustness: Value,
    entries: Mutex<Vec<Entry>>,
}

/// The number at `pointer`: `Err(key)` for an object key that is not there (`strict`),
/// `Ok(None)` for an index past the end, a null or a non-number.
fn walk(doc: &Value, pointer: &str, strict: bool) -> Result<Option<f64>, String> {
    let mut at = doc;
    for token in pointer.split('/').skip(1) {
        at = match at {
            Value::Object(m) => match m.get(token) {
                Some(v) => v,
                None if strict => return Err(token.to_string()),
                None => return Ok(None),
            },
            Value::Array(a) => match token.parse::<usize>().ok().and_then(|k| a.get(k)) {
                Some(v) => v,
                None => return Ok(None),
            },
            _ => return Ok(None),
        };
    }
    Ok(at.as_f64())
}

impl Reg {
    fn run(&self, run: &str) -> Result<Option<&(Value, Value, bool)>, Error> {
        if !self.planned.contains(run) {
            return Err(fail(format!(
                "report: unknown run `{run}` (not in the plan)"
            )));
        }
        Ok(self.runs.get(run))
    }
    /// Checks that the registry has `src`, then reads it through [`Sources`].
    fn value(&self, src: &Src) -> Result<Option<f64>, Error> {
        self.check(src)?;
        let sources = Sources {
            runs: self
                .runs
                .iter()
                .map(|(k, (s, d, _))| (k.clone(), (s, d)))
                .collect(),
            bench: &self.bench,
            robustness: &self.robustness,
        };
        Ok(sources.value(src))
    }
    fn check(&self, src: &Src) -> Result<(), Error> {
        let missing = |doc: &str, pointer: &str, key: String| {
            fail(format!("report: no `{key}` in {doc} (key {pointer})"))
        };
        match src {
            Src::Run { run, file, pointer } => {
                if let Some((s, d, complete)) = self.run(run)? {
                    let doc = if *file == "summary" { s } else { d };
                    walk(doc, pointer, *complete)
                        .map_err(|k| missing(&format!("{run}.{file}.json"), pointer, k))?;
                }
            }
            Src::Bench { pointer } => {
                walk(&self.bench, pointer, true).map_err(|k| missing("bench.json", pointer, k))?;
            }
            Src::Robustness { pointer } => {
                walk(&self.robustness, pointer, true)
                    .map_err(|k| missing("robustness.json", pointer, k))?;
            }
            Src::Paper { .. } => {}
            Src::Calc { inputs, .. } => inputs.iter().try_for_each(|s| self.check(s))?,
        }
        Ok(())
    }
    fn pointer_len(&self, run: &str, file: &str, pointer: &str) -> Result<usize, Error> {
        Ok(self.run(run)?.map_or(0, |(s, d, _)| {
            let doc = if file == "summary" { s } else { d };
            doc.pointer(pointer)
                .and_then(Value::as_array)
                .map_or(0, Vec::len)
        }))
    }
    /// The cell text of `x` (a key, or a text printed as it is), recorded if `record`.
    fn text(&self, x: &J, decimals: usize, missing: &str, record: bool) -> Result<String, Error> {
        let Some(Key(src)) = x.downcast_object_ref::<Key>() else {
            return match x.as_str() {
                Some(s) => Ok(s.to_string()),
                None => Err(fail(format!(
                    "report: a cell is neither a key nor a text: {x}"
                ))),
            };
        };
        Ok(match self.value(src)? {
            Some(v) if v.is_finite() => {
                let text = format(v, decimals);
                if record {
                    let entry = Entry {
                        text: text.clone(),
                        value: v,
                        decimals,
                        source: src.clone(),
                    };
                    self.entries.lock().expect("not poisoned").push(entry);
                }
                text
            }
            _ => missing.to_string(),
        })
    }
}

fn key(v: &J) -> Result<Src, Error> {
    v.downcast_object_ref::<Key>()
        .map(|k| k.0.clone())
        .ok_or_else(|| fail(format!("report: not a registry key: {v}")))
}

fn run_src(file: &'static str, run: String, pointer: String) -> Src {
    Src::Run { run, file, pointer }
}

/// The template functions: registry keys, their values and cells, and lists of keys.
fn environment(reg: &Arc<Reg>) -> Environment<'static> {
    let mut env = Environment::new();
    env.set_undefined_behavior(UndefinedBehavior::Strict);
    env.set_trim_blocks(true);
    env.set_lstrip_blocks(true);
    env.set_keep_trailing_newline(true);
    for file in ["summary", "derived"] {
        let r = reg.clone();
        let name = if file == "summary" { "sum" } else { "der" };
        env.add_function(
            name,
            move |run: String, pointer: String| -> Result<J, Error> {
                r.run(&run)?;
                Ok(J::from_object(Key(run_src(file, run, pointer))))
            },
        );
    }
    env.add_function("bench", |pointer: String| {
        J::from_object(Key(Src::Bench { pointer }))
    });
    env.add_function("robust", |pointer: String| {
        J::from_object(Key(Src::Robustness { pointer }))
    });
    env.add_function("paper", |what: String, value: f64| {
        J::from_object(Key(Src::Paper { what, value }))
    });
    env.add_function(
        "calc",
        |op: String, inputs: Vec<J>, kw: Kwargs| -> Result<J, Error> {
            let op = match op.as_str() {
                "improvement" => Op::Improvement,
                "max" => Op::Max,
                "max_present" => Op::MaxPresent,
                "max_abs" => Op::MaxAbs,
                "count_le" => Op::CountLe {
                    limit: kw.get("limit")?,
                },
                "count_present" => Op::CountPresent,
                "sum" => Op::Sum,
                "scale" => Op::Scale {
                    factor: kw.get("factor")?,
                },
                "count_less" => Op::CountLess,
                other => return Err(fail(format!("report: unknown calculation `{other}`"))),
            };
            kw.assert_all_used()?;
            let inputs = inputs.iter().map(key).collect::<Result<_, _>>()?;
            Ok(J::from_object(Key(Src::Calc { op, inputs })))
        },
    );
    let r = reg.clone();
    env.add_function("value", move |k: J| -> Result<J, Error> {
        Ok(r.value(&key(&k)?)?.map_or(J::from(()), J::from))
    });
    let r = reg.clone();
    env.add_function(
        "cell",
        move |x: J, decimals: usize, missing: Option<String>| {
            r.text(&x, decimals, missing.as_deref().unwrap_or("-"), true)
        },
    );
    let r = reg.clone();
    env.add_function("has", move |run: String| {
        Ok::<_, Error>(r.run(&run)?.is_some())
    });
    let r = reg.clone();
    env.add_function(
        "count",
        move |run: String, pointer: String, file: Option<String>| {
            r.pointer_len(&run, file.as_deref().unwrap_or("summary"), &pointer)
        },
    );
    // The JSON at `pointer` of "bench" or "<run>.summary" / "<run>.derived" (none if absent).
    let r = reg.clone();
    env.add_function(
        "json",
        move |doc: String, pointer: String| -> Result<J, Error> {
            let d = match doc.rsplit_once('.') {
                _ if doc == "bench" => Some(&r.bench),
                Some((run, file @ ("summary" | "derived"))) => {
                    r.run(run)?
                        .map(|(s, d, _)| if file == "summary" { s } else { d })
                }
                _ => return Err(fail(format!("report: unknown document `{doc}`"))),
            };
            Ok(J::from_serialize(d.and_then(|d| d.pointer(&pointer))))
        },
    );
    // Bench keys `pattern` at the indices of the bench array at `over`.
    let r = reg.clone();
    env.add_function(
        "bench_series",
        move |pattern: String, kw: Kwargs| -> Result<Vec<J>, Error> {
            let over: String = kw.get("over")?;
            kw.assert_all_used()?;
            let n = r
                .bench
                .pointer(&over)
                .and_then(Value::as_array)
                .map_or(0, Vec::len);
            Ok((0..n)
                .map(|k| {
                    J::from_object(Key(Src::Bench {
                        pointer: pattern.replace("{}", &k.to_string()),
                    }))
                })
                .collect())
        },
    );
    // Keys `pattern` ("{}": the index) in each run that has data, at the indices `idx`
    // or `from`.. the length of the summary's array at `over`.
    let r = reg.clone();
    env.add_function(
        "series",
        move |runs: Vec<String>, pattern: String, kw: Kwargs| {
            let file = if kw.get::<Option<String>>("file")?.as_deref() == Some("derived") {
                "derived"
            } else {
                "summary"
            };
            let (idx, over, from) = (
                kw.get::<Option<Vec<usize>>>("idx")?,
                kw.get::<Option<String>>("over")?,
                kw.get::<Option<usize>>("from")?,
            );
            kw.assert_all_used()?;
            let mut out = Vec::new();
            for run in runs {
                if r.run(&run)?.is_none() {
                    continue;
                }
                let ks = match (&idx, &over) {
                    (Some(i), _) => i.clone(),
                    (None, Some(o)) => {
                        (from.unwrap_or(0)..r.pointer_len(&run, "summary", o)?).collect()
                    }
                    (None, None) => return Err(fail("report: series needs idx or over")),
                };
                for k in ks {
                    out.push(J::from_object(Key(run_src(
                        file,
                        run.clone(),
                        pattern.replace("{}", &k.to_string()),
                    ))));
                }
            }
            Ok(out)
        },
    );
    // Keys `pattern` of runs a and b interleaved (a1, b1, a2, ...), at indices below the
    // length of a's array at `over` if given.
    let r = reg.clone();
    env.add_function(
        "pairs",
        move |a: String, b: String, pattern: String, idx: Vec<usize>, over: Option<String>| {
            let n = match &over {
                Some(o) => r.pointer_len(&a, "summary", o)?,
                None => usize::MAX,
            };
            let mut out = Vec::new();
            for k in idx.into_iter().filter(|k| *k < n) {
                for run in [&a, &b] {
                    r.run(run)?;
                    out.push(J::from_object(Key(run_src(
                        "summary",
                        run.clone(),
                        pattern.replace("{}", &k.to_string()),
                    ))));
                }
            }
            Ok::<_, Error>(out)
        },
    );
    // Every pair present and |x - y| <= rel * max(|x|, floor).
    let r = reg.clone();
    env.add_function(
        "all_close",
        move |xs: Vec<J>, ys: Vec<J>, rel: f64, floor: f64| {
            let mut all = xs.len() == ys.len();
            for (x, y) in xs.iter().zip(&ys) {
                all &= matches!((r.value(&key(x)?)?, r.value(&key(y)?)?),
                (Some(e), Some(q)) if (e - q).abs() <= rel * e.abs().max(floor));
            }
            Ok::<_, Error>(all)
        },
    );
    // Two lists of keys interleaved (a1, b1, a2, ...), as far as both go: the pairs of
    // `count_less`.
    env.add_function("zip", |a: Vec<J>, b: Vec<J>| {
        a.into_iter()
            .zip(b)
            .flat_map(|(x, y)| [x, y])
            .collect::<Vec<_>>()
    });
    env.add_function("each", |pattern: String, values: Vec<String>| {
        values
            .iter()
            .map(|v| pattern.replace("{}", v))
            .collect::<Vec<_>>()
    });
    // A number as Rust prints it (2 for 2.0), where the prose states a setting.
    // Fixed decimals as Rust prints them (a setting in the prose, not a recorded number).
    env.add_filter("fixed", |v: f64, d: usize| format!("{v:.d$}"));
    env.add_filter("rs", |v: J| match f64::try_from(v.clone()) {
        Ok(x) if !v.is_integer() => x.to_string(),
        _ => v.to_string(),
    });
    env
}

fn eval(env: &Environment, expr: &str, ctx: &BTreeMap<String, J>) -> Result<J, Error> {
    env.compile_expression(expr)?
        .eval(ctx)
        .map_err(|e| fail(format!("report: `{expr}`: {e:#}")))
}

/// A row's cells evaluated (keys or texts) and as printed (not recorded: the template
/// prints and records them).
fn row_cells(
    env: &Environment,
    reg: &Reg,
    ctx: &BTreeMap<String, J>,
    exprs: &[String],
    decimals: usize,
    missing: &str,
) -> Result<(Vec<J>, Vec<String>), Error> {
    let cells = exprs
        .iter()
        .map(|e| eval(env, e, ctx))
        .collect::<Result<Vec<_>, _>>()?;
    let texts = cells
        .iter()
        .map(|x| reg.text(x, decimals, missing, false))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((cells, texts))
}

/// The text of the first `[condition, text]` whose condition holds ("" if none).
fn first_reason(
    env: &Environment,
    reasons: &[[String; 2]],
    ctx: &BTreeMap<String, J>,
) -> Result<String, Error> {
    for [when, text] in reasons {
        if eval(env, when, ctx)?.is_true() {
            return env.render_str(text, ctx);
        }
    }
    Ok(String::new())
}

/// The targets tables' rows from `claims.toml` (tuning cases, then held-out cases).
fn target_rows(
    env: &Environment,
    reg: &Reg,
    quick: bool,
    claims: &Claims,
    paper_t3: &J,
) -> Result<(Vec<J>, Vec<TargetVerdictRow>), Error> {
    let mut tables = Vec::new();
    let mut verdicts = Vec::new();
    for held_out in [false, true] {
        let mut rows = Vec::new();
        // The statement shown on the first of its rows only.
        let mut last = String::new();
        for target in claims.target.iter().filter(|t| t.held_out == held_out) {
            let base = BTreeMap::from([
                ("target_id".to_string(), J::from(target.id.as_str())),
                ("paper_t3".to_string(), paper_t3.clone()),
            ]);
            let scope = Scope {
                id: &target.id,
                each: &target.each,
                lets: &target.lets,
                skip: target.skip.as_deref(),
            };
            for ctx in scope.contexts(env, &base)? {
                for row in &target.row {
                    let (cells, texts) =
                        row_cells(env, reg, &ctx, &row.cells, row.decimals, &row.missing)?;
                    // A key's value tested by the rule; a text cell has no verdict.
                    let test = |x: &J, preset: &str| -> Result<Option<TargetVerdict>, Error> {
                        let (Some(rule), Ok(k)) = (&row.rule, key(x)) else {
                            return Ok(None);
                        };
                        let Some(v) = reg.value(&k)?.filter(|v| v.is_finite()) else {
                            return Ok(Some(TargetVerdict::NotMeasured));
                        };
                        let mut c = ctx.clone();
                        c.insert("x".into(), J::from(v));
                        c.insert("preset".into(), J::from(preset));
                        Ok(Some(if eval(env, rule, &c)?.is_true() {
                            TargetVerdict::Met
                        } else {
                            TargetVerdict::NotMet
                        }))
                    };
                    let shown = |v: Option<TargetVerdict>| {
                        v.map(|v| if quick { TargetVerdict::NotMeasured } else { v })
                    };
                    let (vp, vt) = (
                        shown(test(&cells[0], "paper")?),
                        shown(test(&cells[1], "tuned")?),
                    );
                    let mut c = ctx.clone();
                    let name = |v: Option<TargetVerdict>| v.map_or("", TargetVerdict::name);
                    c.insert("paper".into(), J::from(name(vp)));
                    c.insert("tuned".into(), J::from(name(vt)));
                    let note = first_reason(env, &row.reasons, &c)?;
                    let default_text = if row.rule.is_some() {
                        target.statement.as_str()
                    } else {
                        ""
                    };
                    let text = env.render_str(row.target.as_deref().unwrap_or(default_text), &c)?;
                    let (measure, runs) = (
                        env.render_str(&row.measure, &c)?,
                        env.render_str(&row.runs, &c)?,
                    );
                    let text = if text.is_empty() { last.clone() } else { text };
                    let shown_text = if text == last {
                        String::new()
                    } else {
                        text.clone()
                    };
                    last.clone_from(&text);
                    if row.rule.is_some() {
                        verdicts.push(TargetVerdictRow {
                            id: target.id.clone(),
                            target: text.clone(),
                            held_out,
                            runs: runs.clone(),
                            measure: measure.clone(),
                            paper: texts[0].clone(),
                            tuned: texts[1].clone(),
                            verdict_paper: vp,
                            verdict_tuned: vt,
                            note: note.clone(),
                        });
                    }
                    let bold = |v: Option<TargetVerdict>| {
                        v.map_or(String::new(), |v| format!("**{}**", v.text()))
                    };
                    rows.push(minijinja::context! {
                        target => shown_text, measure, runs, cells, decimals => row.decimals,
                        missing => row.missing, verdict_paper => bold(vp),
                        verdict_tuned => bold(vt), note,
                    });
                }
            }
        }
        tables.push(minijinja::context! { held_out, rows });
    }
    Ok((tables, verdicts))
}

/// The verdict tables' rows from `claims.toml`, per connection.
fn claim_rows(
    env: &Environment,
    reg: &Reg,
    quick: bool,
    claims: &Claims,
    paper_t3: &J,
) -> Result<(Vec<J>, Vec<VerdictRow>), Error> {
    let mut tables = Vec::new();
    let mut verdicts: Vec<VerdictRow> = Vec::new();
    for (conn, c) in [("ride-height", ""), ("paper-literal", "_literal")] {
        let literal = !c.is_empty();
        let mut rows = Vec::new();
        for claim in claims
            .claim
            .iter()
            .filter(|k| !(literal && k.ride_height_only))
        {
            let base = BTreeMap::from([
                ("c".to_string(), J::from(c)),
                ("literal".to_string(), J::from(literal)),
                ("claim_id".to_string(), J::from(claim.id.as_str())),
                ("paper_t3".to_string(), paper_t3.clone()),
            ]);
            let scope = Scope {
                id: &claim.id,
                each: &claim.each,
                lets: &claim.lets,
                skip: claim.skip.as_deref(),
            };
            for ctx in scope.contexts(env, &base)? {
                for row in &claim.row {
                    let (cells, texts) =
                        row_cells(env, reg, &ctx, &row.cells, row.decimals, &row.missing)?;
                    let test = |x: &J| -> Result<Option<bool>, Error> {
                        let (Some(rule), Ok(k)) = (&row.rule, key(x)) else {
                            return Ok(None);
                        };
                        let Some(v) = reg.value(&k)? else {
                            return Ok(None);
                        };
                        let mut c = ctx.clone();
                        c.insert("x".into(), J::from(v));
                        Ok(Some(eval(env, rule, &c)?.is_true()))
                    };
                    let verdict = match (&row.verdict, &row.rule) {
                        (Some(e), _) => Some(
                            Verdict::deserialize(serde_json::Value::String(
                                eval(env, e, &ctx)?.to_string(),
                            ))
                            .map_err(|e| fail(format!("{}: verdict: {e}", claim.id)))?,
                        ),
                        (None, Some(_)) => Some(Verdict::of(test(&cells[0])?, test(&cells[1])?)),
                        (None, None) => None,
                    };
                    let mut c = ctx.clone();
                    c.insert(
                        "verdict".into(),
                        J::from(verdict.map_or(String::new(), Verdict::name)),
                    );
                    let mut reason = first_reason(env, &row.reasons, &c)?;
                    if literal
                        && matches!(
                            verdict,
                            Some(Verdict::HoldsOnlyWithoutRoad | Verdict::DoesNotHold)
                        )
                        && texts[1] != "n/a"
                    {
                        reason.push_str(&claims.literal_note);
                    }
                    let reason = reason.trim_start_matches("; ").to_string();
                    let default_claim = if verdict.is_some() {
                        claim.statement.as_str()
                    } else {
                        ""
                    };
                    let text = env.render_str(row.claim.as_deref().unwrap_or(default_claim), &c)?;
                    let (measure, runs) = (
                        env.render_str(&row.measure, &c)?,
                        env.render_str(&row.runs, &c)?,
                    );
                    let shown = verdict.map(|v| if quick { Verdict::NotMeasured } else { v });
                    if let Some(v) = shown {
                        verdicts.push(VerdictRow {
                            claim: if text.is_empty() {
                                verdicts.last().map_or(String::new(), |r| r.claim.clone())
                            } else {
                                text.clone()
                            },
                            connection: conn.to_string(),
                            runs: runs.clone(),
                            measure: measure.clone(),
                            without_road: texts[0].clone(),
                            with_road: texts[1].clone(),
                            verdict: v,
                            reason: reason.clone(),
                        });
                    }
                    rows.push(minijinja::context! {
                        claim => text, measure, runs, cells, decimals => row.decimals, missing => row.missing,
                        verdict => shown.map_or(String::new(), |v| format!("**{}**", v.text())), reason,
                    });
                }
            }
        }
        tables.push(minijinja::context! { literal, rows });
    }
    Ok((tables, verdicts))
}

/// Distinct values of `f` over the runs' summaries, joined (the set-up as the runs state it).
fn distinct(ctx: &Ctx, f: impl Fn(&Value) -> Option<String>) -> String {
    let mut v: Vec<String> = ctx.runs.values().filter_map(|r| f(&r.summary)).collect();
    v.sort();
    v.dedup();
    if v.is_empty() {
        "-".to_string()
    } else {
        v.join(", ")
    }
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
        robust_doc => J::from_serialize(ctx.robustness),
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
    let file = crate::package::workspace_root().join("studies/tune_adaptive.json");
    let budget = std::fs::read_to_string(&file)
        .ok()
        .and_then(|t| serde_json::from_str::<Value>(&t).ok())
        .and_then(|v| {
            let t = &v["tune"];
            Some(t["population"].as_u64()? * (t["generations"].as_u64()? + 1))
        })
        .map_or_else(|| "an unknown number of".to_string(), |n| n.to_string());
    // The tune results behind the trade-off figure: which objective terms the chosen
    // adaptive evaluation leaves above 0, or why there are none.
    let results =
        super::tune_results::read(&crate::package::workspace_root().join(super::tune_results::DIR));
    let (missed, results_error) = match &results {
        Ok(t) => (super::tune_results::missed_terms(t), None),
        Err(e) => (Vec::new(), Some(e.clone())),
    };
    J::from_serialize(serde_json::json!({
        "values": values.join(", "), "budget": budget,
        "missed_terms": missed, "results_error": results_error,
        "refresh": super::tune_results::REFRESH,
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

//! The registry as the report template sees it: keys of recorded numbers, the template
//! functions that print and record them, and the environment the template renders in.

use super::*;

pub(super) fn dash() -> String {
    "-".into()
}

pub(super) fn fail(msg: impl Into<String>) -> Error {
    Error::new(ErrorKind::InvalidOperation, msg.into())
}

/// A registry key as a template value.
#[derive(Debug)]
pub(super) struct Key(pub(super) Src);
impl Object for Key {}

/// The registry as the template sees it: an owned copy of the sources (template functions
/// live as long as the environment), the plan's run names, and the cells printed so far.
#[derive(Debug)]
pub(super) struct Reg {
    pub(super) planned: BTreeSet<String>,
    pub(super) runs: BTreeMap<String, (Value, Value, bool)>,
    pub(super) bench: Value,
    pub(super) robustness: Value,
    pub(super) entries: Mutex<Vec<Entry>>,
}

/// The number at `pointer`: `Err(key)` for an object key that is not there (`strict`),
/// `Ok(None)` for an index past the end, a null or a non-number.
pub(super) fn walk(doc: &Value, pointer: &str, strict: bool) -> Result<Option<f64>, String> {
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
    pub(super) fn run(&self, run: &str) -> Result<Option<&(Value, Value, bool)>, Error> {
        if !self.planned.contains(run) {
            return Err(fail(format!(
                "report: unknown run `{run}` (not in the plan)"
            )));
        }
        Ok(self.runs.get(run))
    }
    /// Checks that the registry has `src`, then reads it through [`Sources`].
    pub(super) fn value(&self, src: &Src) -> Result<Option<f64>, Error> {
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
    pub(super) fn check(&self, src: &Src) -> Result<(), Error> {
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
    pub(super) fn pointer_len(&self, run: &str, file: &str, pointer: &str) -> Result<usize, Error> {
        Ok(self.run(run)?.map_or(0, |(s, d, _)| {
            let doc = if file == "summary" { s } else { d };
            doc.pointer(pointer)
                .and_then(Value::as_array)
                .map_or(0, Vec::len)
        }))
    }
    /// The cell text of `x` (a key, or a text printed as it is), recorded if `record`.
    pub(super) fn text(
        &self,
        x: &J,
        decimals: usize,
        missing: &str,
        record: bool,
    ) -> Result<String, Error> {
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

pub(super) fn key(v: &J) -> Result<Src, Error> {
    v.downcast_object_ref::<Key>()
        .map(|k| k.0.clone())
        .ok_or_else(|| fail(format!("report: not a registry key: {v}")))
}

pub(super) fn run_src(file: &'static str, run: String, pointer: String) -> Src {
    Src::Run { run, file, pointer }
}

/// The template functions: registry keys, their values and cells, and lists of keys.
pub(super) fn environment(reg: &Arc<Reg>) -> Environment<'static> {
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

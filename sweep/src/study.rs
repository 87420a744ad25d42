//! A loaded study: the sweep file checked against the base scenario and the master's
//! catalog, its plan (every point's values), and what to collect. Everything here is
//! checked before any run; a problem is a [`SweepError`] naming the field and the value.

use crate::plan::{self, Block, ColumnKind};
use crate::runner::{Catalog, Runner};
use crate::spec::{self, Combine, SweepError, SweepSpec, TargetSpec};
use crate::target::{self, cell, Write};
use evalexpr::{DefaultNumericTypes, Node};
use serde_json::Value;
use std::path::{Path, PathBuf};

/// One input column of results.csv.
#[derive(Debug, Clone)]
pub struct Column {
    pub name: String,
    pub kind: ColumnKind,
    pub write: Write,
    /// Field path of its target, for errors.
    pub field: String,
}

#[derive(Debug, Clone)]
pub struct Metric {
    pub name: String,
    pub pointer: String,
    /// Index into `Study::cases` (with cases).
    pub case: Option<usize>,
}

/// One scenario of a multi-case study: every point runs it with the same values.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub base: Value,
    pub base_file: PathBuf,
    pub catalog: Catalog,
    /// The `set` entries and the columns' targets, resolved in this case's scenario.
    pub fixed: Vec<Write>,
    pub writes: Vec<Write>,
}

#[derive(Debug, Clone)]
pub struct Objective {
    pub name: String,
    pub expr: String,
    pub node: Node<DefaultNumericTypes>,
}

#[derive(Debug, Clone)]
pub struct Study {
    /// The sweep file.
    pub file: PathBuf,
    pub spec: SweepSpec,
    pub base: Value,
    /// Where the base came from (relative FMU paths resolve against its directory).
    pub base_file: PathBuf,
    pub catalog: Catalog,
    /// `set` entries, resolved.
    pub fixed: Vec<(Write, Value)>,
    pub columns: Vec<Column>,
    /// Every point's values, one per column, in index order (empty for a tune file).
    pub points: Vec<Vec<Value>>,
    pub metrics: Vec<Metric>,
    pub objectives: Vec<Objective>,
    /// Empty: every point runs the base.
    pub cases: Vec<Case>,
}

/// A scenario file relative to `dir`, or a scenario inline (then relative to `file`).
fn load_base(v: &Value, dir: &Path, file: &Path) -> Result<(Value, PathBuf), String> {
    match v {
        Value::String(p) => {
            let path = dir.join(p);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("\"{p}\": cannot read {}: {e}", path.display()))?;
            let v: Value = serde_json::from_str(&text)
                .map_err(|e| format!("\"{p}\": {} is not JSON: {e}", path.display()))?;
            Ok((v, path))
        }
        v @ Value::Object(_) => Ok((v.clone(), file.to_path_buf())),
        other => Err(format!(
            "must be a scenario file name or an inline scenario object, got {other}"
        )),
    }
}

fn is_ident(s: &str) -> bool {
    !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && !s.starts_with(|c: char| c.is_ascii_digit())
}

impl Study {
    /// Read, parse and check a sweep file (and its base scenario) with `runner`.
    pub fn load(file: &Path, runner: &dyn Runner) -> Result<Study, SweepError> {
        let text = std::fs::read_to_string(file)
            .map_err(|e| SweepError::new(file, "", format!("cannot read the sweep file: {e}")))?;
        let spec = spec::parse(&text, file)?;
        Self::from_spec(spec, file, runner)
    }

    pub fn from_spec(
        spec: SweepSpec,
        file: &Path,
        runner: &dyn Runner,
    ) -> Result<Study, SweepError> {
        let err = |field: &str, m: String| SweepError::new(file, field, m);
        // `{f}.name` must be a name and, where `taken` says whether it is, a new one.
        let check_name = |f: &str, name: &str, taken: Option<bool>| {
            if is_ident(name) && taken != Some(true) {
                return Ok(());
            }
            let new = if taken.is_some() { "new " } else { "" };
            Err(err(
                &format!("{f}.name"),
                format!("\"{name}\" is not a {new}name (letters, digits, '_')"),
            ))
        };
        let dir = file.parent().unwrap_or(Path::new("."));
        let (base, base_file) = load_base(&spec.base, dir, file).map_err(|m| err("base", m))?;
        let catalog = runner
            .describe(&base, &base_file)
            .map_err(|m| err("base", m))?;
        let resolve = |t: &TargetSpec, field: &str| {
            target::resolve(t, &base, &catalog).map_err(|m| err(field, m))
        };

        let mut fixed = Vec::new();
        // Each column's target and field, to resolve again in every case.
        let mut targets: Vec<(TargetSpec, String)> = Vec::new();
        for (i, s) in spec.set.iter().enumerate() {
            let w = resolve(&s.target, &format!("set[{i}].target"))?;
            w.value_for(&s.value)
                .map_err(|m| err(&format!("set[{i}].value"), m))?;
            fixed.push((w, s.value.clone()));
        }

        // Columns and blocks.
        let mut columns: Vec<Column> = Vec::new();
        let mut blocks: Vec<(String, Block)> = Vec::new();
        let tune_mode = spec.tune.is_some();
        for (i, a) in spec.axes.iter().enumerate() {
            let f = format!("axes[{i}]");
            check_name(&f, &a.name, None)?;
            let (rows, cols) = plan::axis_values(a, spec.seed, &f).map_err(|(p, m)| err(&p, m))?;
            let first = columns.len();
            for (j, (name, kind)) in cols.into_iter().enumerate() {
                let (t, tf) = match &a.latin_hypercube {
                    Some(l) => (
                        &l.dims[j].target,
                        format!("{f}.latin_hypercube.dims[{j}].target"),
                    ),
                    None => (
                        a.target.as_ref().ok_or_else(|| {
                            err(&f, format!("axis \"{}\" has no `target`", a.name))
                        })?,
                        format!("{f}.target"),
                    ),
                };
                let write = resolve(t, &tf)?;
                targets.push((t.clone(), tf.clone()));
                columns.push(Column {
                    name,
                    kind,
                    write,
                    field: tf,
                });
            }
            blocks.push((
                a.name.clone(),
                Block {
                    columns: (first..columns.len()).collect(),
                    rows,
                },
            ));
        }
        if let Some(t) = &spec.tune {
            if !spec.axes.is_empty() {
                return Err(err(
                    "axes",
                    "a tune file has no axes: its parameters are in `tune.parameters`".into(),
                ));
            }
            if t.parameters.is_empty() {
                return Err(err("tune.parameters", "is empty".into()));
            }
            for (i, p) in t.parameters.iter().enumerate() {
                let f = format!("tune.parameters[{i}]");
                check_name(&f, &p.name, None)?;
                if !(p.low.is_finite() && p.high.is_finite() && p.high > p.low)
                    || (p.scale == spec::Scale::Log && p.low <= 0.0)
                {
                    return Err(err(&f, format!("needs finite bounds with high > low (and low > 0 on a log scale), got [{}, {}]", p.low, p.high)));
                }
                let write = resolve(&p.target, &format!("{f}.target"))?;
                targets.push((p.target.clone(), format!("{f}.target")));
                match write.var_type {
                    crate::runner::VarType::Real => {}
                    // Searched as a Real and rounded: whole bounds keep the rounded value
                    // inside them.
                    crate::runner::VarType::Integer => {
                        if p.low.fract() != 0.0 || p.high.fract() != 0.0 {
                            return Err(err(
                                &f,
                                format!(
                                    "{} is Integer: its bounds must be whole numbers, got [{}, {}]",
                                    write.what, p.low, p.high
                                ),
                            ));
                        }
                    }
                    other => {
                        return Err(err(
                            &format!("{f}.target"),
                            format!(
                                "{} is {other}; tuning needs Real or Integer targets",
                                write.what
                            ),
                        ));
                    }
                }
                columns.push(Column {
                    name: p.name.clone(),
                    kind: ColumnKind::Design,
                    write,
                    field: format!("{f}.target"),
                });
            }
            crate::tune::check_method(t).map_err(|(f, m)| err(&f, m))?;
        } else if spec.axes.is_empty() {
            return Err(err(
                "axes",
                "no axes: a sweep needs at least one (or use `tune` with `harness tune`)".into(),
            ));
        }

        // Names unique; no two targets write the same place.
        let mut names: Vec<String> = vec![
            "index".into(),
            "generation".into(),
            "status".into(),
            "reason".into(),
        ];
        for c in &columns {
            if names.contains(&c.name) {
                return Err(err(
                    &c.field.replace(".target", ".name"),
                    format!(
                        "\"{}\" is used twice (or is a reserved column name)",
                        c.name
                    ),
                ));
            }
            names.push(c.name.clone());
        }
        let all_writes: Vec<(&str, &Write)> = fixed
            .iter()
            .enumerate()
            .map(|(i, (w, _))| (i, w))
            .map(|(_, w)| ("set", w))
            .chain(columns.iter().map(|c| (c.field.as_str(), &c.write)))
            .collect();
        for (i, (fa, a)) in all_writes.iter().enumerate() {
            for (fb, b) in &all_writes[..i] {
                if a.pointers()
                    .any(|p| b.pointers().any(|q| target::overlaps(p, q)))
                {
                    return Err(err(
                        fa,
                        format!(
                            "writes {} like `{fb}` ({}): two targets write the same variable",
                            a.what, b.what
                        ),
                    ));
                }
            }
        }

        // The plan.
        let points = if tune_mode {
            Vec::new()
        } else {
            let combined = {
                let mut used = vec![false; blocks.len()];
                let c = spec.combine.clone().unwrap_or_else(|| {
                    Combine::Node(spec::CombineNode {
                        product: Some(
                            blocks
                                .iter()
                                .map(|(n, _)| Combine::Axis(n.clone()))
                                .collect(),
                        ),
                        zip: None,
                    })
                });
                let b = plan::combine(&c, "combine", &blocks, &mut used)
                    .map_err(|(p, m)| err(&p, m))?;
                if let Some(i) = used.iter().position(|u| !u) {
                    return Err(err(
                        "combine",
                        format!("axis \"{}\" is not used", blocks[i].0),
                    ));
                }
                b
            };
            // Rows in file column order.
            let mut pts = Vec::with_capacity(combined.rows.len());
            for r in combined.rows {
                let mut row = vec![Value::Null; columns.len()];
                for (c, v) in combined.columns.iter().zip(r) {
                    row[*c] = v;
                }
                pts.push(row);
            }
            pts
        };

        // Cases: each described by the master, the targets resolved in it.
        let mut cases: Vec<Case> = Vec::new();
        for (i, c) in spec.cases.iter().enumerate() {
            let f = format!("cases[{i}]");
            check_name(&f, &c.name, Some(cases.iter().any(|k| k.name == c.name)))?;
            let (cb, cf) =
                load_base(&c.base, dir, file).map_err(|m| err(&format!("{f}.base"), m))?;
            let cat = runner
                .describe(&cb, &cf)
                .map_err(|m| err(&format!("{f}.base"), m))?;
            let mut cfixed = Vec::new();
            for (j, s) in spec.set.iter().enumerate() {
                cfixed.push(
                    target::resolve(&s.target, &cb, &cat)
                        .map_err(|m| err(&format!("set[{j}].target (case {})", c.name), m))?,
                );
            }
            let mut writes = Vec::new();
            for (t, tf) in &targets {
                writes.push(
                    target::resolve(t, &cb, &cat)
                        .map_err(|m| err(&format!("{tf} (case {})", c.name), m))?,
                );
            }
            cases.push(Case {
                name: c.name.clone(),
                base: cb,
                base_file: cf,
                catalog: cat,
                fixed: cfixed,
                writes,
            });
        }

        // Metrics and objectives.
        let mut metrics: Vec<Metric> = Vec::new();
        for (i, m) in spec.collect.iter().enumerate() {
            let f = format!("collect[{i}]");
            check_name(&f, &m.name, None)?;
            if names.contains(&m.name) {
                return Err(err(
                    &format!("{f}.name"),
                    format!("\"{}\" is used twice", m.name),
                ));
            }
            names.push(m.name.clone());
            let case = match (&m.case, cases.is_empty()) {
                (None, true) => None,
                (Some(n), false) => {
                    Some(cases.iter().position(|c| &c.name == n).ok_or_else(|| {
                        let known: Vec<String> = cases.iter().map(|c| c.name.clone()).collect();
                        err(
                            &format!("{f}.case"),
                            format!(
                                "\"{n}\" is not a case (nearest: {})",
                                target::nearest_names(n, &known)
                            ),
                        )
                    })?)
                }
                (None, false) => {
                    return Err(err(
                        &format!("{f}.case"),
                        "missing: with `cases`, every collected metric names its case".into(),
                    ))
                }
                (Some(_), true) => {
                    return Err(err(
                        &format!("{f}.case"),
                        "names a case, but the file has no `cases`".into(),
                    ))
                }
            };
            let shape = match case {
                Some(c) => &cases[c].catalog.summary_shape,
                None => &catalog.summary_shape,
            };
            let wrong = match shape.pointer(&m.pointer) {
                None => Some("matches nothing in a run's summary.json"),
                Some(Value::Object(_)) | Some(Value::Array(_)) => {
                    Some("is an object or a list in summary.json, not a value")
                }
                Some(_) => None,
            };
            if let Some(wrong) = wrong {
                return Err(err(
                    &format!("{f}.pointer"),
                    format!(
                        "\"{}\" {wrong} ({})",
                        m.pointer,
                        pointer_hint(shape, &m.pointer)
                    ),
                ));
            }
            metrics.push(Metric {
                name: m.name.clone(),
                pointer: m.pointer.clone(),
                case,
            });
        }
        let mut objectives: Vec<Objective> = Vec::new();
        for (i, o) in spec.objectives.iter().enumerate() {
            let f = format!("objectives[{i}]");
            check_name(&f, &o.name, Some(names.contains(&o.name)))?;
            let node = evalexpr::build_operator_tree::<DefaultNumericTypes>(&o.expr)
                .map_err(|e| err(&format!("{f}.expr"), format!("\"{}\": {e}", o.expr)))?;
            let known: Vec<String> = metrics
                .iter()
                .map(|m| m.name.clone())
                .chain(objectives.iter().map(|o| o.name.clone()))
                .collect();
            for v in node.iter_variable_identifiers() {
                if !known.iter().any(|k| k == v) && v != "pi" {
                    return Err(err(&format!("{f}.expr"), format!(
                        "\"{}\" reads \"{v}\", which is not a collected metric or an earlier objective (nearest: {})",
                        o.expr,
                        target::nearest_names(v, &known)
                    )));
                }
            }
            names.push(o.name.clone());
            objectives.push(Objective {
                name: o.name.clone(),
                expr: o.expr.clone(),
                node,
            });
        }
        if let Some(t) = &spec.tune {
            if !metrics.iter().any(|m| m.name == t.objective)
                && !objectives.iter().any(|o| o.name == t.objective)
            {
                let known: Vec<String> = metrics
                    .iter()
                    .map(|m| m.name.clone())
                    .chain(objectives.iter().map(|o| o.name.clone()))
                    .collect();
                return Err(err(
                    "tune.objective",
                    format!(
                        "\"{}\" is not a collected metric or an objective (nearest: {})",
                        t.objective,
                        target::nearest_names(&t.objective, &known)
                    ),
                ));
            }
        }

        let study = Study {
            file: file.to_path_buf(),
            spec,
            base,
            base_file,
            catalog,
            fixed,
            columns,
            points,
            metrics,
            objectives,
            cases,
        };
        // Every point is built and checked before any run.
        for (i, p) in study.points.iter().enumerate() {
            let s = study.scenario(p).map_err(|(c, m)| {
                let col = &study.columns[c];
                err(
                    &col.field,
                    format!("point {i}, {} = {}: {m}", col.name, cell(&p[c])),
                )
            })?;
            runner
                .check(&s, &study.base_file)
                .map_err(|m| err("", format!("point {i} ({}): {m}", study.describe_point(p))))?;
            for c in 0..study.cases.len() {
                let s = study
                    .case_scenario(c, p)
                    .map_err(|(_, m)| err("cases", m))?;
                runner.check(&s, &study.cases[c].base_file).map_err(|m| {
                    err(
                        "",
                        format!(
                            "point {i} ({}), case {}: {m}",
                            study.describe_point(p),
                            study.cases[c].name
                        ),
                    )
                })?;
            }
        }
        Ok(study)
    }

    /// The scenario of a point in case `c`: that case's base, the `set` entries, the values.
    pub fn case_scenario(&self, c: usize, values: &[Value]) -> Result<Value, (usize, String)> {
        let case = &self.cases[c];
        let mut s = case.base.clone();
        for (w, (_, v)) in case.fixed.iter().zip(&self.fixed) {
            w.apply(&mut s, v).map_err(|m| (usize::MAX, m))?;
        }
        for (k, (w, v)) in case.writes.iter().zip(values).enumerate() {
            w.apply(&mut s, v).map_err(|m| (k, m))?;
        }
        Ok(s)
    }

    /// The scenario of a point: the base, the `set` entries, then the point's values.
    /// Errors: (column, message).
    pub fn scenario(&self, values: &[Value]) -> Result<Value, (usize, String)> {
        let mut s = self.base.clone();
        for (w, v) in &self.fixed {
            w.apply(&mut s, v).map_err(|m| (usize::MAX, m))?;
        }
        for (c, (col, v)) in self.columns.iter().zip(values).enumerate() {
            col.write.apply(&mut s, v).map_err(|m| (c, m))?;
        }
        Ok(s)
    }

    /// `name=value, ...` of a point.
    pub fn describe_point(&self, values: &[Value]) -> String {
        self.columns
            .iter()
            .zip(values)
            .map(|(c, v)| format!("{}={}", c.name, cell(v)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    pub fn is_tune(&self) -> bool {
        self.spec.tune.is_some()
    }

    /// The results.csv header.
    pub fn header(&self) -> Vec<String> {
        let mut h = vec!["index".to_string()];
        if self.is_tune() {
            h.push("generation".into());
        }
        h.extend(self.columns.iter().map(|c| c.name.clone()));
        h.extend(self.metrics.iter().map(|m| m.name.clone()));
        h.extend(self.objectives.iter().map(|o| o.name.clone()));
        h.push("status".into());
        h.push("reason".into());
        h
    }

    /// A fingerprint of what the results depend on (base, plan, what is collected), so a
    /// resumed sweep refuses points of another plan.
    pub fn fingerprint(&self) -> String {
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        let mut eat = |s: &str| {
            for b in s.bytes().chain([0u8]) {
                h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        eat(&self.base.to_string());
        for (w, v) in &self.fixed {
            eat(&w.what);
            eat(&v.to_string());
        }
        for c in &self.columns {
            eat(&c.write.what);
        }
        eat(&self.header().join(","));
        for m in &self.metrics {
            eat(&m.pointer);
            if let Some(c) = m.case {
                eat(&self.cases[c].name);
            }
        }
        for c in &self.cases {
            eat(&c.name);
            eat(&c.base.to_string());
        }
        for o in &self.objectives {
            eat(&o.expr);
        }
        for p in &self.points {
            for v in p {
                eat(&v.to_string());
            }
        }
        if let Some(t) = &self.spec.tune {
            eat(&format!(
                "{:?}",
                (t.population, t.generations, self.spec.seed, &t.objective)
            ));
            // The pattern search's settings join the fingerprint only when used, so the
            // fingerprints of swarm tunes (and their records) stay as they were.
            if t.method == spec::TuneMethod::Pattern {
                eat(&format!(
                    "pattern:{:?}",
                    (t.evaluations, t.step, t.min_step)
                ));
            }
            for p in &t.parameters {
                eat(&format!("{}:{}:{}:{:?}", p.name, p.low, p.high, p.scale));
                if let Some(x) = p.start {
                    eat(&format!("start:{:016x}", x.to_bits()));
                }
            }
        }
        format!("{h:016x}")
    }

    /// Metric and objective cells of a run's summary; `Err` if a pointer matches nothing.
    pub fn collect(&self, summary: &Value) -> Result<(Vec<String>, Vec<Option<f64>>), String> {
        self.collect_cases(std::slice::from_ref(summary))
    }

    /// As [`Study::collect`], with one summary per case (or the base's alone).
    pub fn collect_cases(
        &self,
        summaries: &[Value],
    ) -> Result<(Vec<String>, Vec<Option<f64>>), String> {
        let mut cells = Vec::new();
        let mut numbers: Vec<Option<f64>> = Vec::new();
        let mut ctx = evalexpr::HashMapContext::<DefaultNumericTypes>::new();
        let mut missing: Vec<&str> = Vec::new();
        for m in &self.metrics {
            let summary = &summaries[m.case.unwrap_or(0)];
            let v = summary.pointer(&m.pointer).ok_or_else(|| {
                format!(
                    "metric `{}`: pointer \"{}\" matches nothing in this run's summary.json",
                    m.name, m.pointer
                )
            })?;
            cells.push(cell(v));
            let x = v.as_f64();
            numbers.push(x);
            match x {
                Some(x) => set_var(&mut ctx, &m.name, x),
                None => missing.push(&m.name),
            }
        }
        for o in &self.objectives {
            let reads_missing = o
                .node
                .iter_variable_identifiers()
                .any(|v| missing.contains(&v));
            let x = if reads_missing {
                None
            } else {
                match o.node.eval_with_context(&ctx) {
                    Ok(evalexpr::Value::Float(f)) if f.is_finite() => Some(f),
                    Ok(evalexpr::Value::Int(i)) => Some(i as f64),
                    Ok(evalexpr::Value::Boolean(b)) => Some(f64::from(u8::from(b))),
                    Ok(other) => {
                        return Err(format!(
                            "objective `{}` = \"{}\" gave {other}, not a finite number",
                            o.name, o.expr
                        ))
                    }
                    Err(e) => return Err(format!("objective `{}` = \"{}\": {e}", o.name, o.expr)),
                }
            };
            match x {
                Some(x) => set_var(&mut ctx, &o.name, x),
                None => missing.push(&o.name),
            }
            cells.push(x.map(target::fmt_f64).unwrap_or_default());
            numbers.push(x);
        }
        Ok((cells, numbers))
    }
}

fn set_var(ctx: &mut evalexpr::HashMapContext<DefaultNumericTypes>, name: &str, x: f64) {
    let _ = evalexpr::ContextWithMutableVariables::set_value(
        ctx,
        name.into(),
        evalexpr::Value::Float(x),
    );
}

/// Where a pointer stops matching, and what keys are there instead.
fn pointer_hint(doc: &Value, pointer: &str) -> String {
    let mut cur = doc;
    let mut at = String::new();
    for seg in pointer.split('/').skip(1) {
        let key = seg.replace("~1", "/").replace("~0", "~");
        let next = match cur {
            Value::Object(m) => m.get(&key),
            Value::Array(a) => key.parse::<usize>().ok().and_then(|i| a.get(i)),
            _ => None,
        };
        match next {
            Some(n) => {
                at.push('/');
                at.push_str(seg);
                cur = n;
            }
            None => {
                let there = match cur {
                    Value::Object(m) => {
                        let keys: Vec<String> = m.keys().cloned().collect();
                        format!("nearest keys there: {}", target::nearest_names(&key, &keys))
                    }
                    Value::Array(a) => format!("a list of {} there", a.len()),
                    v => format!("{v} there"),
                };
                return format!(
                    "\"{}\" has no \"{key}\"; {there}",
                    if at.is_empty() { "/" } else { &at }
                );
            }
        }
    }
    format!(
        "it is {}",
        if cur.is_object() {
            "an object"
        } else {
            "a list"
        }
    )
}

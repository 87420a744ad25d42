//! `harness tune`: minimise an objective over bounded parameters, by one of two methods:
//! - `particle_swarm` (default): argmin's particle swarm, a global search of the box
//!   (derivative-free, bounded, population-based);
//! - `pattern`: a compass search from a start (each generation polls every parameter one
//!   step up and one step down, moves to the best poll that improves, halves the steps
//!   when none does), for refining a known design within a budget.
//!
//! An Integer target is searched as a Real and rounded to the nearest whole number before
//! it is run and recorded. A whole generation is evaluated on the sweep's rayon pool;
//! evaluations are numbered in generation order, so indices, draws (a seeded
//! Xoshiro256++) and results do not depend on `--jobs`. Every evaluation is a record and a
//! row of results.csv like a sweep point; a resumed tune replays the search and takes the
//! finished evaluations from their records (matched by the candidates' exact bits).

use crate::engine::{self, EngineError, Options, Record};
use crate::spec::{Scale, SweepError, TuneMethod, TuneParam, TuneSpec};
use crate::study::Study;
use crate::target::cell;
use crate::Runner;
use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::particleswarm::ParticleSwarm;
use rand_xoshiro::rand_core::SeedableRng;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

const DEFAULT_POPULATION: usize = 8;
const DEFAULT_GENERATIONS: usize = 10;
const DEFAULT_EVALUATIONS: usize = 100;
const DEFAULT_STEP: f64 = 0.25;
const DEFAULT_MIN_STEP: f64 = 1e-3;

/// The method's settings are consistent: (field path, message) for the first that is not.
pub(crate) fn check_method(t: &TuneSpec) -> Result<(), (String, String)> {
    let other = |field: &str, method: &str, uses: &str| {
        Err((
            format!("tune.{field}"),
            format!("is a setting of method \"{method}\"; this tune's method uses {uses}"),
        ))
    };
    match t.method {
        TuneMethod::ParticleSwarm => {
            if t.population.is_some_and(|n| n < 2) {
                return Err(("tune.population".into(), "must be at least 2".into()));
            }
            for (field, set) in [
                ("evaluations", t.evaluations.is_some()),
                ("step", t.step.is_some()),
                ("min_step", t.min_step.is_some()),
            ] {
                if set {
                    return other(field, "pattern", "population and generations");
                }
            }
            if let Some(i) = t.parameters.iter().position(|p| p.start.is_some()) {
                return other(
                    &format!("parameters[{i}].start"),
                    "pattern",
                    "no start (the swarm draws its own)",
                );
            }
        }
        TuneMethod::Pattern => {
            for (field, set) in [
                ("population", t.population.is_some()),
                ("generations", t.generations.is_some()),
            ] {
                if set {
                    return other(field, "particle_swarm", "evaluations, step and min_step");
                }
            }
            if t.evaluations == Some(0) {
                return Err(("tune.evaluations".into(), "must be at least 1".into()));
            }
            if let Some(s) = t.step.filter(|s| !(*s > 0.0 && *s <= 1.0)) {
                return Err(("tune.step".into(), format!("must be in (0, 1], got {s}")));
            }
            if let Some(m) = t.min_step.filter(|m| !(*m > 0.0 && *m <= 1.0)) {
                return Err((
                    "tune.min_step".into(),
                    format!("must be in (0, 1], got {m}"),
                ));
            }
            for (i, p) in t.parameters.iter().enumerate() {
                if let Some(x) = p.start.filter(|x| !(*x >= p.low && *x <= p.high)) {
                    return Err((
                        format!("tune.parameters[{i}].start"),
                        format!(
                            "{x} is outside the bounds [{}, {}] of {}",
                            p.low, p.high, p.name
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

struct Problem<'a> {
    study: &'a Study,
    runner: &'a dyn Runner,
    opts: &'a Options,
    pool: rayon::ThreadPool,
    /// Per search dimension: log scale?
    log: Vec<bool>,
    /// Per search dimension: an Integer target (rounded)?
    integer: Vec<bool>,
    /// Per search dimension: the bounds as written (`exp(ln(high))` can exceed `high`).
    bounds: Vec<(f64, f64)>,
    state: Mutex<TuneState>,
    bar: indicatif::ProgressBar,
}

struct TuneState {
    next_index: usize,
    generation: usize,
    records: BTreeMap<usize, Record>,
    /// First error that must stop the tune (output, or a resumed record that differs).
    fatal: Option<EngineError>,
}

fn bits(x: &[f64]) -> Vec<String> {
    x.iter().map(|v| format!("{:016x}", v.to_bits())).collect()
}

impl Problem<'_> {
    /// Search space (log where asked) to parameter values (Integer targets rounded).
    fn values(&self, p: &[f64]) -> Vec<f64> {
        p.iter()
            .zip(&self.log)
            .zip(&self.integer)
            .zip(&self.bounds)
            .map(|(((x, l), i), (lo, hi))| {
                let v = if *l { x.exp() } else { *x }.clamp(*lo, *hi);
                if *i {
                    v.round()
                } else {
                    v
                }
            })
            .collect()
    }

    /// Evaluates one generation given in parameter values (what the runs get).
    fn evaluate_generation(&self, params: &[Vec<f64>]) -> Vec<f64> {
        let (first, generation, done) = {
            let mut s = self.state.lock().expect("tune state");
            let first = s.next_index;
            s.next_index += params.len();
            let g = s.generation;
            s.generation += 1;
            let done: Vec<Option<Record>> = (first..first + params.len())
                .map(|i| s.records.get(&i).cloned())
                .collect();
            (first, g, done)
        };
        let costs: Vec<Result<f64, EngineError>> = self.pool.install(|| {
            params
                .par_iter()
                .zip(done)
                .enumerate()
                .with_max_len(1)
                .map(|(k, (vals, old))| {
                    let index = first + k;
                    let b = bits(vals);
                    let rec = match old {
                        Some(r) if r.params_bits == b => r,
                        Some(r) => {
                            return Err(EngineError::BadInput(SweepError::new(
                                Path::new("--out"),
                                "",
                                format!("the record of evaluation {index} has other parameters ({:?}) than the replayed tune ({:?}); use another --out", r.params_bits, b),
                            )))
                        }
                        None => {
                            let values = json_values(self.study, vals);
                            let mut r = engine::evaluate(self.study, self.runner, index, Some(generation), &values, self.opts);
                            r.params_bits = b;
                            engine::write_record(&self.opts.out, &r)
                                .map_err(|e| EngineError::Output(format!("cannot write the record of evaluation {index}: {e}")))?;
                            self.state.lock().expect("tune state").records.insert(index, r.clone());
                            r
                        }
                    };
                    self.bar.inc(1);
                    // A failed run or a missing objective ranks last.
                    Ok(rec.objective.filter(|x| x.is_finite()).unwrap_or(f64::INFINITY))
                })
                .collect()
        });
        let mut out = Vec::with_capacity(costs.len());
        for c in costs {
            match c {
                Ok(x) => out.push(x),
                Err(e) => {
                    let mut s = self.state.lock().expect("tune state");
                    s.fatal.get_or_insert(e);
                    out.push(f64::INFINITY);
                }
            }
        }
        out
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Self::Param) -> Result<f64, Error> {
        Ok(self.evaluate_generation(&[self.values(p)])[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
    {
        let vals: Vec<Vec<f64>> = params.iter().map(|p| self.values(p.borrow())).collect();
        let costs = self.evaluate_generation(&vals);
        if self.state.lock().expect("tune state").fatal.is_some() {
            return Err(Error::msg("tune stopped"));
        }
        Ok(costs)
    }
}

#[derive(Debug, Clone)]
pub struct TuneOutcome {
    pub evaluations: usize,
    pub resumed: usize,
    pub failed: usize,
    /// The best evaluation (lowest objective; ties: lowest index).
    pub best: Option<Record>,
    pub results: PathBuf,
    pub fragment: Option<PathBuf>,
    pub seconds: f64,
    /// Why the search stopped (the budget, converged steps, ...).
    pub stopped: String,
}

/// Run a tune file's search and write results.csv, best.json (a scenario fragment) and
/// best_scenario.json (the base with the best values, runnable as it is).
pub fn run_tune(
    study: &Study,
    runner: &dyn Runner,
    opts: &Options,
) -> Result<TuneOutcome, EngineError> {
    let started = std::time::Instant::now();
    let t = study.spec.tune.as_ref().ok_or_else(|| {
        EngineError::BadInput(SweepError::new(
            &study.file,
            "tune",
            "this file has no `tune` section (run it with `harness sweep`)",
        ))
    })?;
    engine::prepare_out(&opts.out)?;
    let records = engine::existing_records(study, &opts.out)?;
    let resumed = records.len();
    let population = t.population.unwrap_or(DEFAULT_POPULATION);
    let generations = t.generations.unwrap_or(DEFAULT_GENERATIONS);
    let total = match t.method {
        TuneMethod::ParticleSwarm => population * (generations + 1),
        TuneMethod::Pattern => t.evaluations.unwrap_or(DEFAULT_EVALUATIONS),
    };
    let log: Vec<bool> = t.parameters.iter().map(|p| p.scale == Scale::Log).collect();
    let integer: Vec<bool> = study.columns.iter().map(is_integer).collect();
    // A value of every parameter, in the space the search runs in (log for Scale::Log).
    let to_search = |x: f64, l: bool| if l { x.ln() } else { x };
    let bounds = |bound: fn(&TuneParam) -> f64| -> Vec<f64> {
        t.parameters
            .iter()
            .zip(&log)
            .map(|(p, &l)| to_search(bound(p), l))
            .collect()
    };
    let lower = bounds(|p| p.low);
    let upper = bounds(|p| p.high);
    let bar = engine::progress_bar(total as u64, opts.progress, "tune");
    let problem = Problem {
        study,
        runner,
        opts,
        pool: engine::pool(opts.jobs)?,
        log: log.clone(),
        integer,
        bounds: t.parameters.iter().map(|p| (p.low, p.high)).collect(),
        state: Mutex::new(TuneState {
            next_index: 0,
            generation: 0,
            records,
            fatal: None,
        }),
        bar: bar.clone(),
    };
    let (problem, stopped) = match t.method {
        TuneMethod::ParticleSwarm => {
            let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(study.spec.seed);
            let solver = ParticleSwarm::new((lower, upper), population).with_rng_generator(rng);
            let res = Executor::new(problem, solver)
                .configure(|s| s.max_iters(generations as u64))
                .run();
            match res {
                Ok(r) => {
                    let reason = r
                        .state()
                        .get_termination_reason()
                        .map_or_else(|| "the swarm stopped".to_string(), |r| r.text().to_string());
                    (
                        r.problem.problem.expect("the executor returns its problem"),
                        reason,
                    )
                }
                Err(e) => {
                    bar.finish_and_clear();
                    return Err(EngineError::Output(format!("the optimizer stopped: {e}")));
                }
            }
        }
        TuneMethod::Pattern => {
            let start: Vec<f64> = t
                .parameters
                .iter()
                .zip(&log)
                .zip(lower.iter().zip(&upper))
                .map(|((p, &l), (lo, hi))| p.start.map_or(0.5 * (lo + hi), |x| to_search(x, l)))
                .collect();
            // The written start values run as they are (exp(ln(x)) may differ from x).
            let mut start_values = problem.values(&start);
            for ((v, p), &int) in start_values
                .iter_mut()
                .zip(&t.parameters)
                .zip(&problem.integer)
            {
                if let Some(x) = p.start {
                    *v = if int { x.round() } else { x };
                }
            }
            let search = Pattern {
                budget: total,
                step: t.step.unwrap_or(DEFAULT_STEP),
                min_step: t.min_step.unwrap_or(DEFAULT_MIN_STEP),
                lower: &lower,
                upper: &upper,
            };
            let stopped = search.run(&problem, start, start_values);
            (problem, stopped)
        }
    };
    bar.finish_and_clear();
    let state = problem.state.into_inner().expect("tune state");
    if let Some(e) = state.fatal {
        return Err(e);
    }
    let records = state.records;
    let results = engine::assemble(study, &opts.out, &records)?;
    let failed = records.values().filter(|r| !r.ok).count();
    let best = records
        .values()
        .filter(|r| r.objective.is_some_and(f64::is_finite))
        .min_by(|a, b| {
            a.objective
                .partial_cmp(&b.objective)
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.index.cmp(&b.index))
        })
        .cloned();
    let fragment = match &best {
        Some(b) => Some(write_best(study, &opts.out, b)?),
        None => None,
    };
    Ok(TuneOutcome {
        evaluations: records.len(),
        resumed,
        failed,
        best,
        results,
        fragment,
        seconds: started.elapsed().as_secs_f64(),
        stopped,
    })
}

/// A compass search in the search space (log where asked): poll `x +- step_i` along
/// every parameter (clamped to the bounds; polls whose run values equal `x`'s or an
/// earlier poll's are skipped, which is how Integer targets converge), move to the best
/// poll if it is strictly better (ties: the first), else halve every step. A poll changes
/// one value and keeps the others' exact bits, so the start runs exactly as written.
struct Pattern<'a> {
    budget: usize,
    step: f64,
    min_step: f64,
    lower: &'a [f64],
    upper: &'a [f64],
}

impl Pattern<'_> {
    /// `x`: the start in the search space; `xv`: its exact parameter values.
    fn run(&self, problem: &Problem, mut x: Vec<f64>, mut xv: Vec<f64>) -> String {
        let range: Vec<f64> = self
            .upper
            .iter()
            .zip(self.lower)
            .map(|(u, l)| u - l)
            .collect();
        let mut step: Vec<f64> = range.iter().map(|r| self.step * r).collect();
        let stopped = |p: &Problem| p.state.lock().expect("tune state").fatal.is_some();
        let mut fx = problem.evaluate_generation(std::slice::from_ref(&xv))[0];
        let mut used = 1;
        loop {
            if stopped(problem) {
                return "an evaluation could not be recorded".into();
            }
            if used >= self.budget {
                return format!("the budget of {} evaluations is spent", self.budget);
            }
            if step.iter().zip(&range).all(|(s, r)| *s < self.min_step * r) {
                return format!(
                    "every step is below min_step ({}) of its range, after {used} evaluations",
                    self.min_step
                );
            }
            let mut polls: Vec<(Vec<f64>, Vec<f64>)> = Vec::new();
            for i in 0..x.len() {
                for sign in [1.0, -1.0] {
                    let mut y = x.clone();
                    y[i] = (x[i] + sign * step[i]).clamp(self.lower[i], self.upper[i]);
                    let mut yv = xv.clone();
                    yv[i] = problem.values(&y)[i];
                    if yv != xv && !polls.iter().any(|(_, v)| *v == yv) {
                        polls.push((y, yv));
                    }
                }
            }
            polls.truncate(self.budget - used);
            let best = if polls.is_empty() {
                None
            } else {
                let vals: Vec<Vec<f64>> = polls.iter().map(|(_, v)| v.clone()).collect();
                let costs = problem.evaluate_generation(&vals);
                used += polls.len();
                costs
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| **c < fx)
                    .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
                    .map(|(k, c)| (k, *c))
            };
            match best {
                Some((k, c)) => {
                    (x, xv) = polls.swap_remove(k);
                    fx = c;
                }
                None => step.iter_mut().for_each(|s| *s *= 0.5),
            }
        }
    }
}

/// The values of a record's parameters (from their exact bits).
pub fn record_values(r: &Record) -> Vec<f64> {
    r.params_bits
        .iter()
        .map(|h| f64::from_bits(u64::from_str_radix(h, 16).unwrap_or(0)))
        .collect()
}

fn is_integer(c: &crate::study::Column) -> bool {
    c.write.var_type == crate::runner::VarType::Integer
}

/// A candidate's values as the scenario gets them: whole numbers for Integer targets (so
/// results.csv and best.json show `5`, not `5.0`).
fn json_values(study: &Study, vals: &[f64]) -> Vec<Value> {
    study
        .columns
        .iter()
        .zip(vals)
        .map(|(c, v)| {
            if is_integer(c) {
                json!(*v as i64)
            } else {
                json!(v)
            }
        })
        .collect()
}

fn write_best(study: &Study, out: &Path, best: &Record) -> Result<PathBuf, EngineError> {
    let vals = json_values(study, &record_values(best));
    let mut full = study
        .scenario(&vals)
        .map_err(|(_, m)| EngineError::Output(m))?;
    let frag = fragment(study, &full);
    // best_scenario.json lives in `out`: its FMU paths are made absolute so it runs there.
    let dir = study.base_file.parent().unwrap_or(Path::new("."));
    for f in full
        .get_mut("fmus")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
    {
        if let Some(p) = f.get("path").and_then(Value::as_str) {
            let abs = std::fs::canonicalize(dir.join(p)).unwrap_or_else(|_| dir.join(p));
            f["path"] = json!(abs.display().to_string());
        }
    }
    let io = |p: &Path, e: std::io::Error| {
        EngineError::Output(format!("cannot write {}: {e}", p.display()))
    };
    let fp = out.join("best.json");
    let doc = json!({
        "objective": study.spec.tune.as_ref().map(|t| t.objective.clone()),
        "value": best.objective,
        "index": best.index,
        "generation": best.generation,
        "values": study.columns.iter().zip(&vals).map(|(c, v)| (c.name.clone(), v.clone())).collect::<serde_json::Map<_, _>>(),
        "scenario_fragment": frag,
    });
    std::fs::write(
        &fp,
        serde_json::to_string_pretty(&doc).expect("json") + "\n",
    )
    .map_err(|e| io(&fp, e))?;
    let sp = out.join("best_scenario.json");
    std::fs::write(
        &sp,
        serde_json::to_string_pretty(&full).expect("json") + "\n",
    )
    .map_err(|e| io(&sp, e))?;
    Ok(fp)
}

/// The parts of `full` the tuned targets write, shaped like a scenario: FMU parameters
/// and start values under `fmus` (by name), whole signal and connection entries, other
/// top-level keys as they are.
pub fn fragment(study: &Study, full: &Value) -> Value {
    let mut out = serde_json::Map::new();
    for c in &study.columns {
        for ptr in c.write.pointers() {
            let seg: Vec<&str> = ptr.split('/').skip(1).collect();
            match seg.as_slice() {
                ["fmus", i, section, var, ..] => {
                    let fmu = &full["fmus"][i.parse::<usize>().unwrap_or(0)];
                    let name = fmu["name"].clone();
                    let var = var.replace("~1", "/").replace("~0", "~");
                    let list = out
                        .entry("fmus")
                        .or_insert_with(|| json!([]))
                        .as_array_mut()
                        .expect("list");
                    let pos = list
                        .iter()
                        .position(|f| f["name"] == name)
                        .unwrap_or_else(|| {
                            list.push(json!({"name": name}));
                            list.len() - 1
                        });
                    let entry = list[pos].as_object_mut().expect("object");
                    let sec = entry
                        .entry(section.to_string())
                        .or_insert_with(|| json!({}));
                    sec[&var] = fmu[*section][&var].clone();
                }
                [key @ ("signals" | "connections"), i, ..] => {
                    let item = full[*key][i.parse::<usize>().unwrap_or(0)].clone();
                    let list = out
                        .entry(key.to_string())
                        .or_insert_with(|| json!([]))
                        .as_array_mut()
                        .expect("list");
                    if !list.contains(&item) {
                        list.push(item);
                    }
                }
                [key, ..] => {
                    out.insert(key.to_string(), full[*key].clone());
                }
                [] => {}
            }
        }
    }
    Value::Object(out)
}

/// `name=value` of a record's parameters, for messages.
pub fn describe(study: &Study, r: &Record) -> String {
    study
        .columns
        .iter()
        .zip(json_values(study, &record_values(r)))
        .map(|(c, v)| format!("{}={}", c.name, cell(&v)))
        .collect::<Vec<_>>()
        .join(", ")
}

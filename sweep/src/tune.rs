//! `harness tune`: minimise an objective over bounded parameters with argmin's particle
//! swarm (derivative-free, bounded, population-based). An Integer target is searched as a
//! Real and rounded to the nearest whole number before it is run and recorded. The swarm hands a whole
//! generation to [`argmin::core::CostFunction::bulk_cost`], which evaluates it on the
//! sweep's rayon pool; candidate `k` of generation `g` is evaluation `g * population + k`,
//! so indices, draws (a seeded Xoshiro256++) and results do not depend on `--jobs`. Every
//! evaluation is a record and a row of results.csv like a sweep point; a resumed tune
//! replays the swarm and takes the finished evaluations from their records (matched by
//! the candidates' exact bits).

use crate::engine::{self, EngineError, Options, Record};
use crate::spec::{Scale, SweepError, TuneParam};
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

struct Problem<'a> {
    study: &'a Study,
    runner: &'a dyn Runner,
    opts: &'a Options,
    pool: rayon::ThreadPool,
    /// Per search dimension: log scale?
    log: Vec<bool>,
    /// Per search dimension: an Integer target (rounded)?
    integer: Vec<bool>,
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
            .map(|((x, l), i)| {
                let v = if *l { x.exp() } else { *x };
                if *i {
                    v.round()
                } else {
                    v
                }
            })
            .collect()
    }

    fn evaluate_generation(&self, params: &[&Vec<f64>]) -> Vec<f64> {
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
                .map(|(k, (p, old))| {
                    let index = first + k;
                    let vals = self.values(p);
                    let b = bits(&vals);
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
                            let values = json_values(self.study, &vals);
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
        Ok(self.evaluate_generation(&[p])[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
    {
        let ps: Vec<&Vec<f64>> = params.iter().map(|p| p.borrow()).collect();
        let costs = self.evaluate_generation(&ps);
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
    let total = population * (generations + 1);
    let log: Vec<bool> = t.parameters.iter().map(|p| p.scale == Scale::Log).collect();
    let integer: Vec<bool> = study.columns.iter().map(is_integer).collect();
    // One bound of every parameter, in the space the swarm searches (log for Scale::Log).
    let bounds = |bound: fn(&TuneParam) -> f64| -> Vec<f64> {
        t.parameters
            .iter()
            .zip(&log)
            .map(|(p, &l)| if l { bound(p).ln() } else { bound(p) })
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
        log,
        integer,
        state: Mutex::new(TuneState {
            next_index: 0,
            generation: 0,
            records,
            fatal: None,
        }),
        bar: bar.clone(),
    };
    let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(study.spec.seed);
    let solver = ParticleSwarm::new((lower, upper), population).with_rng_generator(rng);
    let res = Executor::new(problem, solver)
        .configure(|s| s.max_iters(generations as u64))
        .run();
    bar.finish_and_clear();
    let (problem, reason) = match res {
        Ok(r) => {
            let reason = r
                .state()
                .get_termination_reason()
                .map(|r| r.text().to_string());
            (
                r.problem.problem.expect("the executor returns its problem"),
                reason,
            )
        }
        Err(e) => {
            return Err(EngineError::Output(format!("the optimizer stopped: {e}")));
        }
    };
    let _ = reason;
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
    })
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

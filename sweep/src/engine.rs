//! Running a plan: points in parallel on a rayon pool of `--jobs` threads, each finished
//! point written atomically to `DIR/points/<index>.json` (a temporary file renamed into
//! place, so a kill at any moment leaves whole records only), then `DIR/results.csv`
//! assembled from the records sorted by index. A resumed sweep skips the points that have
//! a record; a record of another plan (other fingerprint) is refused.

use crate::spec::SweepError;
use crate::study::Study;
use crate::target::cell;
use crate::Runner;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// What went wrong outside a point.
#[derive(Debug)]
pub enum EngineError {
    /// Bad input found before any run (exit 2).
    BadInput(SweepError),
    /// The results could not be written (exit 1).
    Output(String),
}

impl std::fmt::Display for EngineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EngineError::BadInput(e) => write!(f, "{e}"),
            EngineError::Output(m) => f.write_str(m),
        }
    }
}

impl EngineError {
    pub fn exit_code(&self) -> u8 {
        match self {
            EngineError::BadInput(_) => crate::EXIT_BAD_INPUT,
            EngineError::Output(_) => crate::EXIT_OUTPUT,
        }
    }
}

impl From<SweepError> for EngineError {
    fn from(e: SweepError) -> Self {
        EngineError::BadInput(e)
    }
}

/// One finished point, as stored in `DIR/points/<index>.json`.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Record {
    pub fingerprint: String,
    pub index: usize,
    pub generation: Option<usize>,
    pub ok: bool,
    /// The full results.csv row (strings as written).
    pub row: Vec<String>,
    /// The tuned objective (tune only); failed or missing: null.
    pub objective: Option<f64>,
    /// Exact bits of the candidate (tune only), so a resumed tune recognises its points.
    #[serde(default)]
    pub params_bits: Vec<String>,
    /// Wall time of the run (s); not in results.csv (it is not deterministic).
    pub seconds: f64,
}

#[derive(Debug, Clone)]
pub struct Options {
    pub jobs: usize,
    pub out: PathBuf,
    pub keep_runs: bool,
    /// Draw a progress bar (only on a terminal).
    pub progress: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub total: usize,
    /// Points that had a record already (a resumed sweep).
    pub resumed: usize,
    pub ran: usize,
    pub failed: usize,
    pub results: PathBuf,
    pub seconds: f64,
}

/// Create `out` and `out/points` and prove they can be written (bad input if not).
pub fn prepare_out(out: &Path) -> Result<(), SweepError> {
    let bad = |m: String| SweepError::new(Path::new("--out"), "", m);
    let points = out.join("points");
    std::fs::create_dir_all(&points)
        .map_err(|e| bad(format!("\"{}\" cannot be created: {e}", out.display())))?;
    let probe = points.join(format!(".probe-{}", std::process::id()));
    std::fs::write(&probe, b"probe")
        .map_err(|e| bad(format!("\"{}\" is not writable: {e}", out.display())))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The records already in `out/points` of this study; a foreign one is bad input.
pub fn existing_records(study: &Study, out: &Path) -> Result<BTreeMap<usize, Record>, EngineError> {
    let fp = study.fingerprint();
    let dir = out.join("points");
    let mut map = BTreeMap::new();
    let entries = match std::fs::read_dir(&dir) {
        Ok(e) => e,
        Err(_) => return Ok(map),
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            // A temporary file of an interrupted write: never a finished point.
            let _ = std::fs::remove_file(e.path());
            continue;
        }
        let Some(stem) = name.strip_suffix(".json") else {
            continue;
        };
        let Ok(index) = stem.parse::<usize>() else {
            continue;
        };
        let text = std::fs::read_to_string(e.path()).map_err(|err| {
            EngineError::Output(format!("cannot read {}: {err}", e.path().display()))
        })?;
        let r: Record = serde_json::from_str(&text).map_err(|err| {
            EngineError::BadInput(SweepError::new(
                &e.path(),
                "",
                format!("not a point record: {err}"),
            ))
        })?;
        if r.fingerprint != fp || r.index != index {
            return Err(EngineError::BadInput(SweepError::new(
                Path::new("--out"),
                "",
                format!(
                    "\"{}\" holds results of another sweep plan ({} has fingerprint {}, this plan {fp}); use another --out or remove that folder",
                    out.display(),
                    e.path().display(),
                    r.fingerprint
                ),
            )));
        }
        map.insert(index, r);
    }
    Ok(map)
}

/// Write a record atomically: a temporary file in the same folder, then a rename.
pub fn write_record(out: &Path, r: &Record) -> std::io::Result<()> {
    static SEQ: AtomicUsize = AtomicUsize::new(0);
    let dir = out.join("points");
    let tmp = dir.join(format!(
        ".{}.json.tmp-{}-{}",
        r.index,
        std::process::id(),
        SEQ.fetch_add(1, Ordering::Relaxed)
    ));
    let text = serde_json::to_string_pretty(r).expect("a record serializes") + "\n";
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, dir.join(format!("{}.json", r.index)))
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Run one point and make its record (a failure is a record too).
pub fn evaluate(
    study: &Study,
    runner: &dyn Runner,
    index: usize,
    generation: Option<usize>,
    values: &[Value],
    opts: &Options,
) -> Record {
    let started = Instant::now();
    let keep = opts
        .keep_runs
        .then(|| opts.out.join("runs").join(index.to_string()));
    let result: Result<(Vec<String>, Vec<Option<f64>>), String> = (|| {
        if study.cases.is_empty() {
            let scn = study.scenario(values).map_err(|(_, m)| m)?;
            let summary = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                runner.run(&scn, &study.base_file, keep.as_deref())
            }))
            .map_err(|p| format!("the master panicked: {}", panic_text(p)))??;
            return study.collect(&summary);
        }
        // Every case with the same values, in file order; the first failure is the reason.
        let mut summaries = Vec::with_capacity(study.cases.len());
        for (c, case) in study.cases.iter().enumerate() {
            let scn = study.case_scenario(c, values).map_err(|(_, m)| m)?;
            let dir = keep.as_ref().map(|k| k.join(&case.name));
            let summary = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                runner.run(&scn, &case.base_file, dir.as_deref())
            }))
            .map_err(|p| format!("case {}: the master panicked: {}", case.name, panic_text(p)))?
            .map_err(|m| format!("case {}: {m}", case.name))?;
            summaries.push(summary);
        }
        study.collect_cases(&summaries)
    })();
    let n_out = study.metrics.len() + study.objectives.len();
    let mut row = vec![index.to_string()];
    if study.is_tune() {
        row.push(generation.map(|g| g.to_string()).unwrap_or_default());
    }
    row.extend(values.iter().map(cell));
    let (ok, objective) = match result {
        Ok((cells, numbers)) => {
            row.extend(cells);
            row.push("ok".into());
            row.push(String::new());
            let objective = study.spec.tune.as_ref().and_then(|t| {
                let i = study
                    .metrics
                    .iter()
                    .map(|m| &m.name)
                    .chain(study.objectives.iter().map(|o| &o.name))
                    .position(|n| *n == t.objective)?;
                numbers[i]
            });
            (true, objective)
        }
        Err(reason) => {
            row.extend(std::iter::repeat_n(String::new(), n_out));
            row.push("failed".into());
            // One line per reason, so a row stays one line in a terminal or a grep.
            row.push(reason.replace(['\n', '\r'], " "));
            (false, None)
        }
    };
    Record {
        fingerprint: study.fingerprint(),
        index,
        generation,
        ok,
        row,
        objective,
        params_bits: Vec::new(),
        seconds: started.elapsed().as_secs_f64(),
    }
}

/// Write `out/results.csv` (atomically) from the records, sorted by index.
pub fn assemble(
    study: &Study,
    out: &Path,
    records: &BTreeMap<usize, Record>,
) -> Result<PathBuf, EngineError> {
    let path = out.join("results.csv");
    let tmp = out.join(format!(".results.csv.tmp-{}", std::process::id()));
    let io = |e: &dyn std::fmt::Display| {
        EngineError::Output(format!("cannot write {}: {e}", path.display()))
    };
    {
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_path(&tmp)
            .map_err(|e| io(&e))?;
        w.write_record(study.header()).map_err(|e| io(&e))?;
        for r in records.values() {
            w.write_record(&r.row).map_err(|e| io(&e))?;
        }
        w.flush().map_err(|e| io(&e))?;
    }
    std::fs::rename(&tmp, &path).map_err(|e| io(&e))?;
    Ok(path)
}

/// A progress bar with ETA on stderr (hidden when stderr is not a terminal).
pub fn progress_bar(n: u64, show: bool, what: &str) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b =
        indicatif::ProgressBar::with_draw_target(Some(n), indicatif::ProgressDrawTarget::stderr());
    b.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} [{{bar:40}}] {{pos}}/{{len}} points, {{msg}} {{elapsed}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    b.set_message("0 failed,");
    b
}

pub fn pool(jobs: usize) -> Result<rayon::ThreadPool, EngineError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .thread_name(|i| format!("sweep-{i}"))
        .build()
        .map_err(|e| EngineError::Output(format!("cannot start {jobs} worker threads: {e}")))
}

/// Run the points of `study` that have no record yet (all, or those in `only`), then
/// assemble results.csv (unless `only` is given: a worker of a distributed sweep).
pub fn run_sweep(
    study: &Study,
    runner: &dyn Runner,
    opts: &Options,
    only: Option<&[usize]>,
) -> Result<Outcome, EngineError> {
    let started = Instant::now();
    prepare_out(&opts.out)?;
    if let Some(list) = only {
        if let Some(i) = list.iter().find(|i| **i >= study.points.len()) {
            return Err(EngineError::BadInput(SweepError::new(
                Path::new("--points"),
                "",
                format!(
                    "point {i} does not exist (the plan has {} points, 0..{})",
                    study.points.len(),
                    study.points.len().saturating_sub(1)
                ),
            )));
        }
    }
    let mut records = existing_records(study, &opts.out)?;
    let wanted: Vec<usize> = match only {
        Some(l) => l.to_vec(),
        None => (0..study.points.len()).collect(),
    };
    let todo: Vec<usize> = wanted
        .iter()
        .copied()
        .filter(|i| !records.contains_key(i))
        .collect();
    let resumed = wanted.len() - todo.len();
    let bar = progress_bar(wanted.len() as u64, opts.progress, "sweep");
    bar.set_position(resumed as u64);
    let failed = AtomicUsize::new(0);
    let pool = pool(opts.jobs)?;
    let results: Vec<Result<Record, String>> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .map(|&i| {
                let r = evaluate(study, runner, i, None, &study.points[i], opts);
                write_record(&opts.out, &r)
                    .map_err(|e| format!("cannot write the record of point {i}: {e}"))?;
                if !r.ok {
                    let n = failed.fetch_add(1, Ordering::Relaxed) + 1;
                    bar.set_message(format!("{n} failed,"));
                }
                bar.inc(1);
                Ok(r)
            })
            .collect()
    });
    bar.finish_and_clear();
    let ran = results.len();
    for r in results {
        let r = r.map_err(EngineError::Output)?;
        records.insert(r.index, r);
    }
    let results = if only.is_none() {
        assemble(study, &opts.out, &records)?
    } else {
        opts.out.join("points")
    };
    let failed = wanted
        .iter()
        .filter(|i| records.get(i).is_some_and(|r| !r.ok))
        .count();
    Ok(Outcome {
        total: wanted.len(),
        resumed,
        ran,
        failed,
        results,
        seconds: started.elapsed().as_secs_f64(),
    })
}

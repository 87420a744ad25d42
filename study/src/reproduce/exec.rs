//! Runs the plan on a rayon pool: each job builds its scenario, runs it through the master
//! (`run::run_loaded` on the FMUs), reads back its CSV files and computes the derived
//! metrics. Results are keyed by run name, so the order the jobs finish in never shows.

use super::derived;
use super::plan::{effective_scenario, RunSpec, Source};
use super::traces::{Recorder, Traces};
use cosim::fmi2::ImportCache;
use cosim::run::{self as cosim_run, Options};
use cosim::LoadedScenario;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// What one run left behind.
#[derive(Debug)]
pub struct RunData {
    pub spec: RunSpec,
    /// The master's summary.json, with `scenario` made workspace-relative.
    pub summary: Value,
    /// Metrics the master does not compute (see `derived`).
    pub derived: Value,
    /// The recorded series, for the figures.
    pub traces: Traces,
    pub dir: PathBuf,
    /// CPU-ish seconds of this job (stderr only; never in the report).
    pub seconds: f64,
}

impl RunData {
    pub fn complete(&self) -> bool {
        self.summary["complete"].as_bool() == Some(true)
    }
}

/// Where the base scenario files are.
pub fn scenario_dir(root: &Path) -> PathBuf {
    root.join("scenarios")
}

fn run_one(
    spec: &RunSpec,
    root: &Path,
    runs_dir: &Path,
    quick_stop: Option<f64>,
    fmus: &ImportCache,
) -> Result<RunData, String> {
    let started = Instant::now();
    let sdir = scenario_dir(root);
    let (file, base_text) = match &spec.source {
        Source::File { stem, .. } => {
            let f = sdir.join(format!("{stem}.json"));
            let text = std::fs::read_to_string(&f)
                .map_err(|e| format!("cannot read {}: {e}", f.display()))?;
            (f, Some(text))
        }
        // Not a file on disk: FMU paths resolve against scenarios/ like the files'.
        Source::PlantOnly(_) => (sdir.join(format!("{}.json", spec.name)), None),
    };
    let scenario = effective_scenario(spec, base_text.as_deref(), quick_stop)?;
    let text = serde_json::to_string_pretty(&scenario).expect("scenario serializes");
    let sc = LoadedScenario::parse(&text, &file).map_err(|e| format!("{}: {e}", spec.name))?;
    let dir = runs_dir.join(&spec.name);
    // A copy `harness run` can repeat from anywhere (FMU paths made absolute), written
    // with the results: the master replaces `dir` as a whole.
    let mut runnable = scenario.clone();
    if let Some(fmus) = runnable["fmus"].as_array_mut() {
        for (i, f) in fmus.iter_mut().enumerate() {
            f["path"] = Value::String(sc.fmu_path(i).display().to_string());
        }
    }
    let mut opts = Options::quiet(&dir);
    opts.extra_files.push((
        "scenario.json".into(),
        serde_json::to_string_pretty(&runnable).expect("serializes") + "\n",
    ));

    let slaves =
        cosim_run::load_fmus_with(&sc, Some(fmus)).map_err(|e| format!("{}: {e}", spec.name))?;
    // The series the CSV files get, kept in memory as well (not parsed back from them).
    let recorder = Recorder::default();
    let recorded = recorder.handle();
    let mut observers = crate::run::observers(&sc).map_err(|e| format!("{}: {e}", spec.name))?;
    observers.push(Box::new(recorder));
    let outcome = cosim_run::run_loaded_with(&sc, slaves, &opts, observers)
        .map_err(|e| format!("{}: {e}", spec.name))?;
    let mut summary = outcome.summary;
    // The master names the file it was given (absolute here); the report names the base.
    summary["scenario"] = Value::String(spec.file_label());
    summary["reproduce_changes"] = Value::Array(
        spec.changes()
            .iter()
            .map(|c| Value::String(c.describe()))
            .collect(),
    );
    // No files (nothing kept): no series, as reading them back would give.
    let traces = if outcome.csv_files.is_empty() {
        Traces::default()
    } else {
        recorded
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .take()
            .ok_or_else(|| format!("{}: the run recorded no series", spec.name))?
    };
    let derived = derived::compute(spec, &summary, &traces);
    Ok(RunData {
        spec: spec.clone(),
        summary,
        derived,
        traces,
        dir,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Cost (in [`RunSpec::cost`]'s units) of the job `extra` in [`run_all`]: where it goes
/// in the longest-first order. The damper bench (about 3 s on its own two threads) comes
/// after the 200 s runs and before every 20 s one.
pub const EXTRA_COST: f64 = 2.0;

/// One job of [`run_all`]'s queue.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Job {
    Run(usize),
    Extra,
}

/// The queue of [`run_all`]: every run and `extra`, longest first (by cost; ties in plan
/// order, `extra` before the runs of its cost).
fn queue(specs: &[RunSpec]) -> Vec<Job> {
    let cost = |j: &Job| match j {
        Job::Run(i) => specs[*i].cost,
        Job::Extra => EXTRA_COST,
    };
    let mut jobs: Vec<Job> = std::iter::once(Job::Extra)
        .chain((0..specs.len()).map(Job::Run))
        .collect();
    // Stable: equal costs keep this order.
    jobs.sort_by(|a, b| cost(b).total_cmp(&cost(a)));
    jobs
}

/// Runs every spec and `extra` on the pool's threads; progress on stderr. Any failure to
/// run (not an incomplete simulation, which is a result) is returned with the run's name.
///
/// Each worker takes the next job of one shared queue, longest first, so the long runs
/// start at once on different threads and the short ones fill in after them (a parallel
/// iterator splits the list into halves instead, which can leave the two longest runs
/// one after the other on one thread).
pub fn run_all(
    specs: &[RunSpec],
    root: &Path,
    runs_dir: &Path,
    quick_stop: Option<f64>,
    pool: &rayon::ThreadPool,
    extra: impl FnOnce() -> Result<Value, String> + Send,
) -> Result<(BTreeMap<String, RunData>, Value), String> {
    let jobs = queue(specs);
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let total = specs.len();
    // Each FMU unpacked and loaded once for all the runs (the plant's road tables are then
    // built once per road, not once per run); the folders go when it is dropped.
    let fmus = ImportCache::default();
    let extra = Mutex::new(Some(extra));
    let extra_out: Mutex<Option<Result<Value, String>>> = Mutex::new(None);
    let results: Vec<Mutex<Option<Result<RunData, String>>>> =
        specs.iter().map(|_| Mutex::new(None)).collect();
    let worker = || loop {
        let k = next.fetch_add(1, Ordering::SeqCst);
        let Some(job) = jobs.get(k) else { break };
        match *job {
            Job::Extra => {
                let f = extra.lock().unwrap_or_else(|p| p.into_inner()).take();
                if let Some(f) = f {
                    let r = f();
                    *extra_out.lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
                }
            }
            Job::Run(i) => {
                let r = run_one(&specs[i], root, runs_dir, quick_stop, &fmus);
                let k = done.fetch_add(1, Ordering::SeqCst) + 1;
                match &r {
                    Ok(d) => eprintln!(
                        "reproduce: [{k:>2}/{total}] {:<40} {}{:.2} s",
                        d.spec.name,
                        if d.complete() { "" } else { "INCOMPLETE " },
                        d.seconds
                    ),
                    Err(e) => eprintln!("reproduce: [{k:>2}/{total}] FAILED: {e}"),
                }
                *results[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(r);
            }
        }
    };
    pool.scope(|s| {
        for _ in 0..pool.current_num_threads() {
            s.spawn(|_| worker());
        }
    });
    let mut map = BTreeMap::new();
    for r in results {
        let d = r
            .into_inner()
            .unwrap_or_else(|p| p.into_inner())
            .ok_or("a run of the plan was not run")??;
        map.insert(d.spec.name.clone(), d);
    }
    let extra = extra_out
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .ok_or("the job beside the runs was not run")??;
    Ok((map, extra))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::plan;

    #[test]
    fn the_queue_holds_every_job_once_longest_first() {
        let specs = plan::runs();
        let jobs = queue(&specs);
        assert_eq!(jobs.len(), specs.len() + 1);
        let mut runs: Vec<usize> = jobs
            .iter()
            .filter_map(|j| match j {
                Job::Run(i) => Some(*i),
                Job::Extra => None,
            })
            .collect();
        runs.sort_unstable();
        assert_eq!(runs, (0..specs.len()).collect::<Vec<_>>());
        let cost = |j: &Job| match j {
            Job::Run(i) => specs[*i].cost,
            Job::Extra => EXTRA_COST,
        };
        assert!(jobs.windows(2).all(|w| cost(&w[0]) >= cost(&w[1])));
        // The two 200 s runs first, one per worker of a two-thread pool.
        let first: Vec<&str> = jobs[..2]
            .iter()
            .map(|j| match j {
                Job::Run(i) => specs[*i].name.as_str(),
                Job::Extra => "extra",
            })
            .collect();
        assert_eq!(first, ["drift200_tau3", "drift200_tau3__tuned"]);
        assert_eq!(jobs[2], Job::Extra);
    }
}

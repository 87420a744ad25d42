//! Runs the plan on a rayon pool: each job builds its scenario, runs it through the master
//! (`run::run_loaded` on the FMUs), reads back its CSV files and computes the derived
//! metrics. Results are keyed by run name, so the order the jobs finish in never shows.

use super::derived;
use super::plan::{effective_scenario, RunSpec, Source};
use super::traces::Traces;
use cosim::fmi2::ImportCache;
use cosim::run::{self as cosim_run, Options};
use cosim::LoadedScenario;
use rayon::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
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
    let outcome =
        crate::run::run_loaded(&sc, slaves, &opts).map_err(|e| format!("{}: {e}", spec.name))?;
    let mut summary = outcome.summary;
    // The master names the file it was given (absolute here); the report names the base.
    summary["scenario"] = Value::String(spec.file_label());
    summary["reproduce_changes"] = Value::Array(
        spec.changes()
            .iter()
            .map(|c| Value::String(c.describe()))
            .collect(),
    );
    let traces = Traces::read(&dir, &outcome.csv_files)?;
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

/// Runs every spec on `jobs` threads; progress on stderr. Any failure to run (not an
/// incomplete simulation, which is a result) is returned with the run's name.
pub fn run_all(
    specs: &[RunSpec],
    root: &Path,
    runs_dir: &Path,
    quick_stop: Option<f64>,
    pool: &rayon::ThreadPool,
    extra: impl FnOnce() -> Result<Value, String> + Send,
) -> Result<(BTreeMap<String, RunData>, Value), String> {
    // Long runs first: the pool's last jobs are then short.
    let mut order: Vec<usize> = (0..specs.len()).collect();
    order.sort_by(|&a, &b| specs[b].cost.total_cmp(&specs[a].cost).then(a.cmp(&b)));
    let done = AtomicUsize::new(0);
    let total = specs.len();
    // Each FMU unpacked and loaded once for all the runs (the plant's road tables are then
    // built once per road, not once per run); the folders go when it is dropped.
    let fmus = ImportCache::default();
    let (results, extra) = pool.install(|| {
        rayon::join(
            || {
                order
                    .par_iter()
                    .map(|&i| {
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
                        r
                    })
                    .collect::<Vec<_>>()
            },
            extra,
        )
    });
    let mut map = BTreeMap::new();
    for r in results {
        let d = r?;
        map.insert(d.spec.name.clone(), d);
    }
    Ok((map, extra?))
}
